"""The input box of an FMU's drag table and the error bound its refinement meets.

:class:`Grid` is the ``--grid`` file (box and refinement, all optional), :func:`input_box` fills its
defaults from the transmission into a :class:`Box`; the bound at a temperature is
``max(tolerance_fraction * peak(T), tolerance_floor_nm)`` (:func:`error_bound_nm`), ``peak(T)`` the
largest net drag on a :data:`PEAK_SCAN` lattice of the box (:func:`peak_drag_nm`), shared between the
slip rows (:data:`SLIP_SHARE`) and the temperature cells (:data:`TEMPERATURE_SHARE`). The table built
in this box is :mod:`dctsync.fmu.table`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from dctsync._config import ConfigError, echo, pydantic_problems, read_toml
from dctsync.reflection import (
    RPM,
    SLEEVE_SPEED_RANGE_RPM,
    TARGET_SPEED_RANGE_RPM,
    breakdown,
    build_drag_model,
    part_kinematics,
)
from dctsync.transmission import Transmission

#: (sleeve speeds, target speeds) of the lattice on which ``peak(T)`` is taken.
PEAK_SCAN = (17, 129)
#: Shares of the error bound: slip interpolation at the nodes, and the whole error mid-cell.
SLIP_SHARE, TEMPERATURE_SHARE = 0.4, 0.8
#: The most temperature nodes a table holds.
_MAX_TEMPERATURE_NODES = 400


#: What a grid's box may span, per axis (low, high, unit): the speeds ``drag_at_synchroniser`` evaluates
#: (:data:`dctsync.reflection.TARGET_SPEED_RANGE_RPM`, :data:`~dctsync.reflection.SLEEVE_SPEED_RANGE_RPM`)
#: and the temperatures a fluid table may hold (the fluid's own validity range is checked per transmission).
GRID_RANGES = {"target_speed_rpm": (*TARGET_SPEED_RANGE_RPM, "rpm"), "sleeve_speed_rpm": (*SLEEVE_SPEED_RANGE_RPM, "rpm"),
               "temperature_c": (-60.0, 250.0, "°C")}


class GridError(ConfigError):
    """A grid description that cannot be used (each problem names its field)."""


class GridTooLarge(GridError):
    """A grid whose table would be larger than allowed (or whose bound the table cannot meet)."""


class Grid(BaseModel):
    """The input box and the refinement of an FMU's table (a ``--grid`` TOML file, all optional).

    Ranges default to: sleeve speed from 0 to the speed at which the engaged gear turns the engine
    at ``max_engine_speed_rpm``; target speed from 0 to 5 % above both that sleeve speed and the
    target's locked speed there; temperature the fluid table's validity range.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    target_speed_rpm: tuple[float, float] | None = Field(
        default=None, strict=False, json_schema_extra={"unit": "rpm"},
        description="Target idler speeds (low, high) the table covers [rpm]; default 0 to 5 % above both the highest "
                    "sleeve speed and the target's locked speed there.")
    sleeve_speed_rpm: tuple[float, float] | None = Field(
        default=None, strict=False, json_schema_extra={"unit": "rpm"},
        description="Sleeve (target output shaft) speeds (low, high) the table covers [rpm]; default 0 to the speed at "
                    "which the engaged gear turns the engine at max_engine_speed_rpm.")
    temperature_c: tuple[float, float] | None = Field(
        default=None, strict=False, json_schema_extra={"unit": "°C"},
        description="Oil temperatures (low, high) the table covers [°C], inside the fluid table's valid_range_c; default "
                    "that whole range.")
    max_engine_speed_rpm: float = Field(default=7000.0, gt=0.0, le=30000.0, json_schema_extra={"unit": "rpm"},
                                        description="Engine speed that sets the default sleeve speed range [rpm].")
    tolerance_fraction: float = Field(default=0.01, gt=0.0, le=0.5, json_schema_extra={"unit": "1"},
                                      description="Interpolation error bound as a fraction of the peak net drag at each "
                                                  "temperature [-] (docs/fmu.md, Error bound).")
    tolerance_floor_nm: float = Field(default=0.01, gt=0.0, le=100.0, json_schema_extra={"unit": "N m"},
                                      description="Smallest interpolation error bound [N m].")
    anchors: int = Field(default=5, ge=2, le=41, json_schema_extra={"unit": "1"},
                         description="Anchor speeds per axis at which the table reproduces drag_at_synchroniser to rounding [-].")
    initial_temperature_step_c: float = Field(default=10.0, gt=0.0, le=200.0, json_schema_extra={"unit": "K"},
                                              description="Spacing of the temperature nodes before refinement [K].")

    @field_validator("target_speed_rpm", "sleeve_speed_rpm", "temperature_c", mode="before")
    @classmethod
    def _range_pair(cls, value, info):
        """Two numbers, low below high, inside what the drag code evaluates (:data:`GRID_RANGES`)."""
        if value is None:
            return value
        low_limit, high_limit, unit = GRID_RANGES[info.field_name]
        allowed = f"(low, high): two numbers from {low_limit:g} to {high_limit:g} {unit}, low below high"
        items = list(value) if isinstance(value, (list, tuple)) else None
        if items is None or len(items) != 2 or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in items):
            raise ValueError(f"= {echo(value)}: must be {allowed}")
        low, high = (float(v) for v in items)
        if not (math.isfinite(low) and math.isfinite(high) and low_limit <= low < high <= high_limit):
            raise ValueError(f"= [{low:g}, {high:g}]: must be {allowed}")
        return (low, high)

    @classmethod
    def from_toml(cls, path, what: str = "") -> "Grid":
        """Read and validate a grid file (``what``, e.g. ``"--grid"``, names its source in errors)."""
        empty = "leave out --grid for the default grid, or give its fields (dctsync schema --file fmu-grid)"
        try:
            return cls.model_validate(read_toml(path, GridError, what, empty))
        except ValidationError as error:
            raise GridError(pydantic_problems(error)) from None


def read_grid(path: Path | None) -> Grid:
    """The grid of a ``--grid`` file, or the default grid when ``path`` is None."""
    return Grid() if path is None else Grid.from_toml(path, what="--grid")


@dataclass
class Box:
    """The input box [rpm, rpm, °C]."""

    target_speed_rpm: tuple[float, float]
    sleeve_speed_rpm: tuple[float, float]
    temperature_c: tuple[float, float]


def input_box(transmission: Transmission, target: int, engaged: int, grid: Grid) -> Box:
    """The box of the grid, its defaults filled from the transmission; refuses an empty range."""
    _, engine, _ = part_kinematics(transmission, target, engaged, 1.0)
    locked_per_sleeve = engine / transmission.gear(target).ratio
    sleeve_high = grid.max_engine_speed_rpm / engine
    valid = tuple(float(v) for v in transmission.fluid.valid_range_c)
    box = Box(
        target_speed_rpm=grid.target_speed_rpm or (0.0, 1.05 * sleeve_high * max(1.0, locked_per_sleeve)),
        sleeve_speed_rpm=grid.sleeve_speed_rpm or (0.0, sleeve_high),
        temperature_c=grid.temperature_c or valid,
    )
    problems = []
    for name in ("target_speed_rpm", "sleeve_speed_rpm", "temperature_c"):
        low, high = getattr(box, name)
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            problems.append((name, f"= [{low:g}, {high:g}]: the low end must be below the high end"))
    low, high = box.temperature_c
    if low < valid[0] or high > valid[1]:
        problems.append(("temperature_c", f"= [{low:g}, {high:g}]: must lie inside the fluid's validity range "
                                          f"{valid[0]:g} to {valid[1]:g} °C"))
    elif low < high and (high - low) / grid.initial_temperature_step_c >= _MAX_TEMPERATURE_NODES:
        problems.append(("initial_temperature_step_c", f"= {grid.initial_temperature_step_c:g}: gives more than "
                                                       f"{_MAX_TEMPERATURE_NODES} temperature nodes over {low:g} to "
                                                       f"{high:g} °C, the most a table holds; use at least "
                                                       f"{_round_up((high - low) / (_MAX_TEMPERATURE_NODES - 1)):g} °C"))
    if problems:
        raise GridError(problems)
    return box


def _initial_nodes(transmission: Transmission, box: Box, grid: Grid) -> list[float]:
    low, high = box.temperature_c
    count = max(2, int(math.ceil((high - low) / grid.initial_temperature_step_c)) + 1)
    nodes = set(np.linspace(low, high, count).tolist())
    nodes |= {float(t) for t in transmission.fluid.temperature_c if low < t < high}
    return sorted(nodes)


def _round_up(value: float) -> float:
    """``value`` rounded up to two significant digits."""
    scale = 10 ** (math.floor(math.log10(value)) - 1)
    return math.ceil(value / scale) * scale


def error_bound_nm(grid: Grid, peak_nm):
    """The error bound [N m] at a peak net drag ``peak_nm`` [N m]: ``max(tolerance_fraction * peak, tolerance_floor_nm)``."""
    return np.maximum(grid.tolerance_fraction * np.asarray(peak_nm), grid.tolerance_floor_nm)


def peak_drag_nm(transmission: Transmission, target: int, engaged: int, temperature_c: float, box: Box) -> float:
    """Largest |net drag| [N m] on the :data:`PEAK_SCAN` lattice of the speed box (no cone torque,
    target cones unloaded), by :func:`dctsync.reflection.breakdown` on a model built at each
    sleeve speed of the lattice (the clutch drum's speed enters the clutch's parameters)."""
    targets = np.linspace(*box.target_speed_rpm, PEAK_SCAN[1]) * RPM
    return max(float(np.abs(breakdown(build_drag_model(transmission, target, engaged, sleeve, temperature_c),
                                      targets).total_nm).max())
               for sleeve in np.linspace(*box.sleeve_speed_rpm, PEAK_SCAN[0]) * RPM)
