"""The drag table an FMU interpolates, generated from the drag elements of :mod:`dctsync.reflection`.

Why per element and not one (target speed, sleeve speed, temperature) grid
-------------------------------------------------------------------------
The net drag has kinks along *slanted* lines of the (target speed, sleeve speed) plane: every
element turns at its own slip ``dk * omega + dc``, and ``dc`` is proportional to the sleeve speed
(the engine follows the sleeve through the engaged gear). The idler bearings' smooth steps lie on
``omega = sleeve speed``, the inter-shaft bearings' on the locked speed, and the open clutch's
sharpest feature, the slip at which its film starts to recede, on lines parallel to the locked
speed: past it the clutch drag falls by a factor of 50 within 50 rad/s of slip at -40 °C, and at
40 °C it peaks there (225 rpm of slip). No grid line of a tensor grid can follow these lines;
cells of a few tens of rpm over the whole box at every temperature would take some 10^7 values.
In each element's own slip the same features are points, so each element's torque
is tabulated against its slip at every temperature node, with a grid line at each kink:

* bearings: zero slip, the ends of the smooth step (``BEARING_RAMP_SPEED``) and Harris's
  ``nu n = VISCOUS_THRESHOLD`` branch switch;
* the open clutch: zero slip, the slip where the film starts to recede (``r_eff < r_o``) and the
  Reynolds number of the switch of the centrifugal coefficient;
* windage: zero speed and the free disc's transition (``Re = critical Reynolds``);
* the annulus and the cone films are linear in slip (no kink but zero).

The FMU then does what :func:`dctsync.reflection.reflected_element_torques` does: the reflected
torque of an element is ``-torque(slip) * dk``; the target mesh's tooth friction is exact,
``mesh_loss_per_torque * |cone torque + drags on the target idler|`` against the idler's motion
(it is linear in the torque through the mesh, ISO/TR 14179-1, so it needs no table). Every
tabulated torque is computed by the kernels the Python API and the compiled engine use.

Grid points and error
---------------------
A lattice of *anchor* speeds (target x sleeve, ``anchors`` per axis) is put into every element's
slip grid, so at an anchor and a temperature node the FMU reproduces
:func:`dctsync.reflection.drag_at_synchroniser` to rounding. Between them the slip grids are
refined by bisection and temperature nodes are added until the interpolation error stays below

    bound(T) = max(tolerance_fraction * peak(T), tolerance_floor_nm),

``peak(T)`` the largest net drag magnitude (no cone torque, target cones unloaded) on a
:data:`PEAK_SCAN` lattice of the speed box at that temperature. The error of the sum is bounded
by the sum of the elements' errors times ``|dk|``; the refinement keeps that sum below the bound
at each slip grid and at the middle of each temperature cell, and :func:`measure_error` checks
the FMU itself against the drag code at random points.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from dctsync._config import ConfigError, echo, pydantic_problems, read_toml
from dctsync.drag.bearing import VISCOUS_THRESHOLD
from dctsync.drag.clutch_flow_limited import _clutch_film_radius_flow_limited_kernel
from dctsync.drag.clutch_yuan import (
    F_SWITCH_REYNOLDS,
    PAPER_F_SWITCH_REYNOLDS,
    _clutch_effective_radius_yuan_kernel,
)
from dctsync.drag.mesh import _mesh_drag_iso14179_kernel
from dctsync.drag.variant import PAPER
from dctsync.reflection import (
    ANNULUS,
    BEARING,
    CLUTCH,
    COMPONENTS,
    CONE_FILM,
    MESH,
    RELATIVE_COMPONENTS,
    RPM,
    SLEEVE_SPEED_RANGE_RPM,
    TARGET_SPEED_RANGE_RPM,
    WINDAGE,
    _element_torque,
    breakdown,
    build_drag_model,
    part_kinematics,
)
from dctsync.transmission import Transmission
from dctsync.validity import element_speed_limit

#: (sleeve speeds, target speeds) of the lattice on which ``peak(T)`` is taken.
PEAK_SCAN = (17, 129)
#: Shares of the error bound: slip interpolation at the nodes, and the whole error mid-cell.
SLIP_SHARE, TEMPERATURE_SHARE = 0.4, 0.8
_MAX_BISECTIONS = 40
_MAX_TEMPERATURE_NODES = 400
_MAX_SLEEVE_NODES = 200
#: The most (slip, torque) pairs a table may hold unless asked for (``allow_large``, ``--allow-large``):
#: about 3.4 times the 591,771 of the default grid on the reference transmission (docs/fmu.md), a C
#: header of about 90 MB and some ten minutes of tabulating on one core.
MAX_TABLE_PAIRS = 2_000_000
#: The most it may hold even when asked for: a header of about 900 MB, more than a C compiler builds
#: in reasonable memory.
HARD_TABLE_PAIRS = 20_000_000
#: Bytes of the generated C header per pair (26 MB for 591,771), and of memory while the table is built
#: and its header written (measured: 297 for 239,898 pairs; the C compiler's own memory not counted).
HEADER_BYTES_PER_PAIR = 44
MEMORY_BYTES_PER_PAIR = 300
#: A temperature cell whose error, once halved, is still above this share of its parent's has stopped
#: converging: the slip or sleeve tables, not the temperature nodes, set it (linear blending divides
#: it by about four per halving).
STALL_RATIO = 0.75
#: Seconds between two progress reports of a long build.
PROGRESS_INTERVAL_S = 5.0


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


@dataclass
class Box:
    """The input box [rpm, rpm, °C]."""

    target_speed_rpm: tuple[float, float]
    sleeve_speed_rpm: tuple[float, float]
    temperature_c: tuple[float, float]


@dataclass
class DragTable:
    """Everything the generated C header holds, in SI (slips in rad/s, torques in N m)."""

    shift: str
    transmission_name: str
    target_gear: int
    engaged_gear: int
    box: Box
    grid: Grid
    valid_temperature_c: tuple[float, float]
    temperatures_c: np.ndarray
    names: list[str]
    components: list[str]
    speed_ratio: np.ndarray  # dk: slip per target speed
    sleeve_ratio: np.ndarray  # dc per sleeve speed
    on_target_idler: np.ndarray
    is_target_cone: np.ndarray
    nodes: list[list[ElementNode]]  # [element][temperature node]: slip tables per sleeve node
    valid_slip: list[list[tuple[float, float]]]  # [element][temperature node]
    mesh_loss_per_torque: float | None  # None: no target mesh
    reflected_inertia_kgm2: float
    anchors_target_speed_rpm: np.ndarray
    anchors_sleeve_speed_rpm: np.ndarray

    @property
    def n_values(self) -> int:
        """Tabulated (slip, torque) pairs."""
        return sum(x.size for row in self.nodes for node in row for x in node.slips)

    def n_values_of(self, element: int) -> int:
        """Tabulated (slip, torque) pairs of one element."""
        return sum(x.size for node in self.nodes[element] for x in node.slips)

    def token(self) -> str:
        """A digest of the table (the FMI GUID / instantiation token)."""
        digest = hashlib.sha256()
        for row in self.nodes:
            for node in row:
                for values in [node.sleeve, *node.slips, *node.torques, *node.features]:
                    digest.update(np.ascontiguousarray(values).tobytes())
        digest.update(self.temperatures_c.tobytes())
        digest.update(np.concatenate([self.speed_ratio, self.sleeve_ratio, [self.mesh_loss_per_torque or 0.0]]).tobytes())
        text = digest.hexdigest()
        return "{" + f"{text[:8]}-{text[8:12]}-{text[12:16]}-{text[16:20]}-{text[20:32]}" + "}"

    def error_bound_nm(self, transmission: Transmission, temperature_c: float) -> float:
        """The documented error bound at ``temperature_c`` [N m] (see the module docstring)."""
        peak = peak_drag_nm(transmission, self.target_gear, self.engaged_gear, temperature_c, self.box)
        return float(error_bound_nm(self.grid, peak))


def error_bound_nm(grid: Grid, peak_nm):
    return np.maximum(grid.tolerance_fraction * np.asarray(peak_nm), grid.tolerance_floor_nm)


# ----------------------------------------------------------------------------- model validity


def element_validity(model, element: int) -> tuple[float, float]:
    """Slip range [rad/s] inside which element ``element`` of a built model is valid.

    The drag modules' ``VALIDITY`` declarations at the model's temperature
    (:func:`dctsync.validity.element_speed_limit`): the open clutch's slip and gap Reynolds
    limits, a gear's windage speed; every other element is valid at any slip.
    """
    limit = element_speed_limit(model, element)
    return -limit, limit


# ----------------------------------------------------------------------------- building


@numba.njit(cache=True)
def _element_torques(kind, slips, params):
    out = np.empty(slips.shape[0])
    for i in range(slips.shape[0]):
        out[i] = _element_torque(kind, slips[i], params)
    return out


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


def _first_slip_where(predicate, low: float, high: float) -> float:
    """Smallest slip of [low, high] [rad/s] at which ``predicate`` holds (``high`` if it never does),
    located on a scan and refined by bisection. The clutch's film radius falls with the slip over
    the slips a DCT's open clutch reaches (the drum's pumping speed w_p grows with the slip), so
    each film state begins once."""
    scan = np.linspace(low, high, 257)
    hits = [i for i, slip in enumerate(scan) if predicate(slip)]
    if not hits:
        return high
    if hits[0] == 0:
        return low
    a, b = scan[hits[0] - 1], scan[hits[0]]
    for _ in range(60):
        middle = 0.5 * (a + b)
        a, b = (a, middle) if predicate(middle) else (middle, b)
    return a  # the last slip of the earlier state: its grid line sits just before the change


def _clutch_kinks(params: np.ndarray, low: float, high: float) -> list[float]:
    """Kinks of the open clutch's torque against slip [rad/s] at the drum speed in ``params``.

    ``corrected`` (the pack kernel's flow-limited film, each gap carrying its share of the pack
    flow): the slips where the full film stops filling the gap (r_q < r_o) and where it has
    shrunk to the inner radius (r_q = r_i), and the switch of Yuan's f (eq 12) at
    ``F_SWITCH_REYNOLDS``. ``paper`` (Yuan as printed, one gap carrying the pack flow): the slip
    where Yuan's film starts to recede and the printed switch ``PAPER_F_SWITCH_REYNOLDS``.
    """
    (inner, outer, clearance, n_interfaces, flow, density, viscosity, tension, angle, _, drum, variant,
     pumping) = params[:13]
    per_reynolds = viscosity / (density * inner * clearance)  # slip per unit Re_h at r_i
    if variant == PAPER:
        def recedes(slip):
            return _clutch_effective_radius_yuan_kernel(slip, inner, outer, clearance, flow, density, viscosity,
                                                        tension, angle, variant) < outer
        onsets = [_first_slip_where(recedes, low, high)]
        switch = PAPER_F_SWITCH_REYNOLDS * per_reynolds
    else:
        def film(slip):
            return _clutch_film_radius_flow_limited_kernel(slip, inner, outer, clearance, flow / n_interfaces,
                                                           density, viscosity, drum, pumping)
        onsets = [_first_slip_where(lambda slip: film(slip) < outer, low, high),
                  _first_slip_where(lambda slip: film(slip) <= inner, low, high)]
        switch = F_SWITCH_REYNOLDS * per_reynolds
    return onsets + [switch, -switch]


def _features(kind: int, params: np.ndarray, low: float, high: float) -> np.ndarray:
    """Kinks of an element's torque against slip [rad/s], from the models' own constants.

    The count depends only on the kind (and the variant), never on temperature, drum speed or
    slip range, so the features of neighbouring nodes pair up one to one (sorted, clipped into
    [low, high]; a kink outside the range sits at its end):

    * bearing: the ends of the smooth step, Harris's branch switch ``nu n = VISCOUS_THRESHOLD``;
    * clutch: :func:`_clutch_kinks`;
    * windage: the free disc's transition ``Re = critical Reynolds``.
    """
    kinks = [0.0]
    if kind == BEARING:
        kinks += [sign * m for m in (params[5], VISCOUS_THRESHOLD / params[0] * RPM) for sign in (1.0, -1.0)]
    elif kind == WINDAGE:
        m = params[4] * params[2] / params[0] ** 2
        kinks += [m, -m]
    elif kind == CLUTCH:
        kinks += _clutch_kinks(params, low, high)
    return np.sort(np.clip(np.array([low, high] + kinks, dtype=float), low, high))


def aligned_interpolation(slips, features_low, evaluate_low, features_high, evaluate_high, weight):
    """Value at ``slips`` between two nodes, ``weight`` of the way to the upper one.

    The features are blended, a slip's fraction within its blended feature interval is taken to
    the same fraction of that interval at each node, and the two node values (``evaluate_low``,
    ``evaluate_high``: functions of slip) are blended: a kink (the clutch film's onset) moves with
    temperature or drum speed instead of being smeared. This is ``blend_positions`` in
    ``c/drag_core.c``, here for the refinement's checks.
    """
    features = (1.0 - weight) * features_low + weight * features_high
    k = np.clip(np.searchsorted(features, slips, side="right") - 1, 0, features.size - 2)
    width = features[k + 1] - features[k]
    fraction = np.where(width > 0.0, (slips - features[k]) / np.where(width > 0.0, width, 1.0), 0.0)
    at_low = features_low[k] + fraction * (features_low[k + 1] - features_low[k])
    at_high = features_high[k] + fraction * (features_high[k + 1] - features_high[k])
    return (1.0 - weight) * evaluate_low(at_low) + weight * evaluate_high(at_high)


@dataclass
class ElementNode:
    """One element's table at one temperature node: a slip table per drum (sleeve) node.

    Elements whose torque does not depend on the sleeve speed beyond their slip have one sleeve
    node (its value unused); the corrected open clutch, whose drum turns with the engine, has
    several, each with its own slip range and kinks.
    """

    sleeve: np.ndarray  # [rad/s]
    features: list[np.ndarray]
    slips: list[np.ndarray]
    torques: list[np.ndarray]

    def at(self, sleeve: float):
        """(features, torque as a function of slip) at a sleeve speed [rad/s], as ``node_torque`` in C."""
        if self.sleeve.size == 1:
            return self.features[0], lambda x: np.interp(x, self.slips[0], self.torques[0])
        k = int(np.clip(np.searchsorted(self.sleeve, sleeve, side="right") - 1, 0, self.sleeve.size - 2))
        u = (sleeve - self.sleeve[k]) / (self.sleeve[k + 1] - self.sleeve[k])
        features = (1.0 - u) * self.features[k] + u * self.features[k + 1]

        def evaluate(x):
            return aligned_interpolation(x, self.features[k], lambda y: np.interp(y, self.slips[k], self.torques[k]),
                                         self.features[k + 1],
                                         lambda y: np.interp(y, self.slips[k + 1], self.torques[k + 1]), u)
        return features, evaluate


def element_table_torque(low: ElementNode, high: ElementNode, weight: float, sleeve: float, slips):
    """An element's tabulated torque at ``slips`` [N m], ``weight`` of the way from temperature
    node ``low`` to ``high``, at a sleeve speed [rad/s]: what ``element_torque`` in C computes."""
    features_low, evaluate_low = low.at(sleeve)
    features_high, evaluate_high = high.at(sleeve)
    return aligned_interpolation(np.asarray(slips, dtype=float), features_low, evaluate_low, features_high,
                                 evaluate_high, weight)


class _OverBudget(Exception):
    """A slip row grew past the pairs the table has left (:attr:`_Elements.budget`)."""


class _Unreachable(Exception):
    """At a temperature node, the sleeve blend of an element at :data:`_MAX_SLEEVE_NODES` alone errs by
    more than the midpoint check allows: no temperature refinement can meet the bound."""

    def __init__(self, temperature_c, element, error, bound, peak):
        super().__init__(element)
        self.temperature_c, self.element, self.error, self.bound, self.peak = temperature_c, element, error, bound, peak


def _refine(kind, params, nodes, tolerance, max_points=math.inf):
    """Bisect the intervals of ``nodes`` until linear interpolation is within ``tolerance``
    (:class:`_OverBudget` once the row holds more than ``max_points``)."""
    x = np.unique(np.asarray(nodes, dtype=float))
    y = _element_torques(kind, x, params)
    for _ in range(_MAX_BISECTIONS):
        if x.size > max_points:
            raise _OverBudget
        left, width = x[:-1], np.diff(x)
        probes = left[:, None] + width[:, None] * np.array([0.25, 0.5, 0.75])
        exact = _element_torques(kind, probes.ravel(), params).reshape(probes.shape)
        linear = y[:-1, None] + (y[1:] - y[:-1])[:, None] * np.array([0.25, 0.5, 0.75])
        coarse = np.abs(exact - linear).max(axis=1) > tolerance
        if not coarse.any():
            break
        x = np.concatenate([x, probes[coarse, 1]])
        y = np.concatenate([y, exact[coarse, 1]])
        order = np.argsort(x, kind="stable")
        x, y = x[order], y[order]
    return x, y


def _check_slips(features_a, slips_a, features_b, slips_b, features_mid):
    """Slips at which to compare a blend with the drag code: both nodes' grids carried to the
    blended features, and the midpoints between them."""
    x = np.unique(np.concatenate([np.interp(slips_a, features_a, features_mid),
                                  np.interp(slips_b, features_b, features_mid)]))
    return np.unique(np.concatenate([x, 0.5 * (x[1:] + x[:-1])]))


def peak_drag_nm(transmission: Transmission, target: int, engaged: int, temperature_c: float, box: Box) -> float:
    """Largest |net drag| [N m] on the :data:`PEAK_SCAN` lattice of the speed box (no cone torque,
    target cones unloaded), by :func:`dctsync.reflection.breakdown` on a model built at each
    sleeve speed of the lattice (the clutch drum's speed enters the clutch's parameters)."""
    targets = np.linspace(*box.target_speed_rpm, PEAK_SCAN[1]) * RPM
    return max(float(np.abs(breakdown(build_drag_model(transmission, target, engaged, sleeve, temperature_c),
                                      targets).total_nm).max())
               for sleeve in np.linspace(*box.sleeve_speed_rpm, PEAK_SCAN[0]) * RPM)


class _Elements:
    """The element table of one shift: kinematics fixed, parameters per temperature (and, for an
    element whose drum turns with the engine, per sleeve speed)."""

    def __init__(self, transmission, target, engaged, box, grid):
        self.transmission, self.target, self.engaged, self.box, self.grid = transmission, target, engaged, box, grid
        reference = build_drag_model(transmission, target, engaged, 1.0, box.temperature_c[0])
        doubled = build_drag_model(transmission, target, engaged, 2.0, box.temperature_c[0])
        if not np.allclose(doubled.dc, 2.0 * reference.dc, rtol=1e-12, atol=0.0):
            raise RuntimeError("the element slips no longer scale with the sleeve speed; the FMU table assumes they do")
        # parameters that follow the sleeve speed (the clutch drum's speed): they must scale with it
        self.sleeve_columns = doubled.params != reference.params
        if not np.allclose(doubled.params[self.sleeve_columns], 2.0 * reference.params[self.sleeve_columns],
                           rtol=1e-12, atol=0.0):
            raise RuntimeError("an element parameter follows the sleeve speed non-linearly; the FMU table assumes "
                               "it scales with it")
        keep = reference.kind != MESH
        self.reference = reference
        self.rows = np.flatnonzero(keep)
        self.kind = reference.kind[keep]
        self.speed_ratio = reference.dk[keep]
        self.sleeve_ratio = reference.dc[keep]  # per rad/s of sleeve speed
        self.names = [n for n, k in zip(reference.names, keep) if k]
        self.components = [c for c, k in zip(reference.components, keep) if k]
        self.on_target_idler = reference.on_idler[keep]
        self.is_target_cone = reference.target_cone[keep]
        mesh = np.flatnonzero(reference.kind == MESH)
        self.mesh_loss_per_torque = None
        if mesh.size:
            f, helix, advantage, ratio = reference.params[mesh[0], :4]
            # the loss at the idler, kernel(|T| / ratio) * ratio, is linear in |T|: its slope
            self.mesh_loss_per_torque = float(_mesh_drag_iso14179_kernel(1.0 / ratio, f, helix, advantage) * ratio)
        anchors_target = np.linspace(*box.target_speed_rpm, grid.anchors)
        anchors_sleeve = np.linspace(*box.sleeve_speed_rpm, grid.anchors)
        self.anchors = (anchors_target, anchors_sleeve)
        self.anchor_omega = anchors_target * RPM
        self.anchor_sleeve = anchors_sleeve * RPM
        self.target_range = np.array(box.target_speed_rpm) * RPM
        self.sleeve_range = np.array(box.sleeve_speed_rpm) * RPM
        self.slip_range = []
        for dk, dc in zip(self.speed_ratio, self.sleeve_ratio):
            corners = (dk * self.target_range[:, None] + dc * self.sleeve_range[None, :]).ravel()
            self.slip_range.append((float(corners.min()), float(corners.max())))
        # error of the sum <= sum of |dk| (1 + mesh slope on the idler) x element error
        self.weights = np.abs(self.speed_ratio) * (1.0 + (self.mesh_loss_per_torque or 0.0) * self.on_target_idler)
        self.weight_sum = float(self.weights.sum())
        self._nodes = {}
        self.pairs = 0  # (slip, torque) pairs of every slip row built
        self.budget = math.inf  # the most the rows may hold (build_table raises past it)
        self.worst = ("", 0.0)  # the element that set the last midpoint error, and its share

    def params_at(self, params: np.ndarray, e: int, sleeve: float) -> np.ndarray:
        """Element ``e``'s parameters (a row of a model built at unit sleeve speed) at ``sleeve`` [rad/s]."""
        row = params.copy()
        columns = self.sleeve_columns[self.rows[e]]
        row[columns] *= sleeve
        return row

    def _depends_on_sleeve(self, e: int, params: np.ndarray) -> bool:
        """Whether the torque at a given slip changes with the sleeve speed at this temperature
        (the corrected clutch's drum pumping does, unless the supply fills the gap at every slip,
        as in cold oil; the paper's clutch ignores the drum)."""
        if not self.sleeve_columns[self.rows[e]].any():
            return False
        slips = np.linspace(*self.slip_range[e], 257)
        at_rest = _element_torques(self.kind[e], slips, self.params_at(params, e, 0.0))
        at_top = _element_torques(self.kind[e], slips, self.params_at(params, e, float(self.sleeve_range[1])))
        return not np.array_equal(at_rest, at_top)

    def _slip_row(self, e, params, sleeve, tolerance):
        """(features, slips, torques) of element ``e`` at one sleeve speed [rad/s], or at every
        sleeve speed (the whole slip range) when ``sleeve`` is None."""
        kind, dk, dc = self.kind[e], self.speed_ratio[e], self.sleeve_ratio[e]
        if sleeve is not None:
            ends = np.sort(dk * self.target_range + dc * sleeve)
            low, high = float(ends[0]), float(ends[1])
            row = self.params_at(params, e, sleeve)
            anchors = dk * self.anchor_omega + dc * sleeve
        else:
            low, high = self.slip_range[e]
            row = params
            anchors = (dk * self.anchor_omega[:, None] + dc * self.anchor_sleeve[None, :]).ravel()
        kinks = _features(kind, row, low, high)
        base = kinks if kind in (ANNULUS, CONE_FILM) else np.linspace(low, high, 9)
        x, y = _refine(kind, row, np.concatenate([base, kinks, anchors]), tolerance, self.budget - self.pairs)
        self.pairs += x.size
        return kinks, x, y

    def _sleeve_probe_error(self, e, params, node: ElementNode, k: int, u: float) -> float:
        """Largest |blend - drag code| of element ``e`` between sleeve nodes k and k + 1 at fraction u [N m]."""
        sleeve = (1.0 - u) * node.sleeve[k] + u * node.sleeve[k + 1]
        features, evaluate = node.at(sleeve)
        x = _check_slips(node.features[k], node.slips[k], node.features[k + 1], node.slips[k + 1], features)
        exact = _element_torques(self.kind[e], x, self.params_at(params, e, sleeve))
        return float(np.abs(evaluate(x) - exact).max())

    def _element_node(self, e, params, tolerance) -> tuple[ElementNode, float]:
        """Element ``e``'s table at one temperature: sleeve nodes bisected (probes at a quarter,
        half and three quarters of each cell) until the sleeve blend is within ``tolerance``; and the
        largest probe error left where the bisection stopped at :data:`_MAX_SLEEVE_NODES` (0 if none)."""
        if not self._depends_on_sleeve(e, params):
            features, x, y = self._slip_row(e, params, None, tolerance)
            return ElementNode(np.zeros(1), [features], [x], [y]), 0.0
        rows = {float(s): self._slip_row(e, params, float(s), tolerance)
                for s in np.unique(np.concatenate([self.anchor_sleeve, np.linspace(*self.sleeve_range, 9)]))}
        settled = set()
        left = 0.0
        for _ in range(_MAX_BISECTIONS):
            sleeves = sorted(rows)
            node = ElementNode(np.array(sleeves), *([rows[s][i] for s in sleeves] for i in range(3)))
            errors = {k: max(self._sleeve_probe_error(e, params, node, k, u) for u in (0.25, 0.5, 0.75))
                      for k, (a, b) in enumerate(zip(sleeves, sleeves[1:])) if (a, b) not in settled}
            coarse = [k for k, error in errors.items() if error > tolerance]
            settled |= {(a, b) for k, (a, b) in enumerate(zip(sleeves, sleeves[1:])) if k not in coarse}
            if not coarse:
                break
            if len(rows) >= _MAX_SLEEVE_NODES:
                left = max(errors[k] for k in coarse)
                break
            for k in coarse:
                middle = 0.5 * (sleeves[k] + sleeves[k + 1])
                rows[middle] = self._slip_row(e, params, middle, tolerance)
        return node, left

    def node(self, temperature_c: float):
        """(peak, [ElementNode per element], validity) at one temperature node, cached."""
        if temperature_c not in self._nodes:
            model = build_drag_model(self.transmission, self.target, self.engaged, 1.0, temperature_c)
            params = model.params[self.rows]
            peak = peak_drag_nm(self.transmission, self.target, self.engaged, temperature_c, self.box)
            tolerance = SLIP_SHARE * float(error_bound_nm(self.grid, peak)) / self.weight_sum
            built = [self._element_node(e, params[e], tolerance) for e in range(len(self.names))]
            tables = [node for node, _ in built]
            left = [self.weights[e] * error for e, (_, error) in enumerate(built)]
            bound = float(error_bound_nm(self.grid, peak))
            if sum(left) > TEMPERATURE_SHARE * bound:  # no temperature cell beside this node can meet the bound
                raise _Unreachable(temperature_c, self.names[int(np.argmax(left))], sum(left), bound, peak)
            validity = [element_validity(model, int(row)) for row in self.rows]
            self._nodes[temperature_c] = (peak, tables, validity)
        return self._nodes[temperature_c]

    def midpoint_error_nm(self, low_c: float, high_c: float) -> tuple[float, float]:
        """(bound on the error of the sum, error bound) at the middle of a temperature cell.

        A sleeve-dependent element is checked at its sleeve nodes of both temperature nodes and
        the midpoints between them.
        """
        middle = 0.5 * (low_c + high_c)
        _, tables_low, _ = self.node(low_c)
        _, tables_high, _ = self.node(high_c)
        peak = peak_drag_nm(self.transmission, self.target, self.engaged, middle, self.box)
        model = build_drag_model(self.transmission, self.target, self.engaged, 1.0, middle)
        params = model.params[self.rows]
        total = 0.0
        for e, kind in enumerate(self.kind):
            low, high = tables_low[e], tables_high[e]
            sleeves = np.unique(np.concatenate([low.sleeve, high.sleeve]))
            if sleeves.size > 1:
                sleeves = np.unique(np.concatenate([sleeves, 0.5 * (sleeves[1:] + sleeves[:-1])]))
            worst = 0.0
            for sleeve in sleeves:
                features_low, _ = low.at(sleeve)
                features_high, _ = high.at(sleeve)
                k_low = min(np.searchsorted(low.sleeve, sleeve), low.sleeve.size - 1)
                k_high = min(np.searchsorted(high.sleeve, sleeve), high.sleeve.size - 1)
                x = _check_slips(features_low, low.slips[k_low], features_high, high.slips[k_high],
                                 0.5 * (features_low + features_high))
                blended = element_table_torque(low, high, 0.5, sleeve, x)
                exact = _element_torques(kind, x, self.params_at(params[e], e, sleeve))
                worst = max(worst, float(np.abs(blended - exact).max()))
            total += self.weights[e] * worst
            if self.weights[e] * worst > self.worst[1] or e == 0:
                self.worst = (self.names[e], self.weights[e] * worst)
        return total, float(error_bound_nm(self.grid, peak))


# ----------------------------------------------------------------------------- the size of a table

#: The estimate's lattices: points along a slip range, sleeve speeds, temperatures, and fractions of
#: a slip range (where an element is followed across sleeve speeds and temperatures).
_ESTIMATE_SLIPS, _ESTIMATE_SLEEVES, _ESTIMATE_TEMPERATURES, _ESTIMATE_FRACTIONS = 2049, 65, 17, 129
#: Bisection places more points than the equidistributed ideal the estimate counts: factors measured
#: on the reference transmission's tables (slip rows; sleeve nodes, where the blend must also absorb
#: each row's own slip error; temperature nodes). With them the estimate over the built table was
#: 0.97 for the default grid, 0.77 for 40-100 °C and 1.54 for the tests' coarse grid; tables of a few
#: thousand pairs are overestimated up to 4 times (docs/fmu.md).
_SLIP_OVERHEAD, _SLEEVE_OVERHEAD, _TEMPERATURE_OVERHEAD = 1.0, 3.5, 1.3


@dataclass
class TableEstimate:
    """What a grid asks for, estimated before anything is tabulated (:func:`estimate_table`)."""

    pairs: int
    temperature_nodes: int
    #: The most sleeve nodes an element needs at one temperature (1: no element depends on the drum).
    sleeve_nodes: int

    @property
    def header_bytes(self) -> int:
        return self.pairs * HEADER_BYTES_PER_PAIR

    @property
    def memory_bytes(self) -> int:
        return self.pairs * MEMORY_BYTES_PER_PAIR

    def text(self) -> str:
        """``about 1,200,000 (slip, torque) pairs at about 80 temperature nodes (a 53 MB C header, 0.5 GB of memory)``."""
        return (f"about {_round(self.pairs):,} (slip, torque) pairs at about {self.temperature_nodes:,} temperature nodes "
                f"(a {_size(self.header_bytes)} C header, {_size(self.memory_bytes)} of memory to build it)")


def _round(count: float) -> int:
    """``count`` to two significant digits (an estimate claims no more)."""
    if count < 100:
        return int(round(count))
    scale = 10 ** (int(math.log10(count)) - 1)
    return int(round(count / scale) * scale)


def _size(count: float) -> str:
    return f"{count / 1e9:.1f} GB" if count >= 1e9 else f"{max(count / 1e6, 0.1):.1f} MB" if count < 1e8 else f"{count / 1e6:.0f} MB"


def _points_needed(values: np.ndarray, tolerance: float) -> float:
    """Interpolation points a linear table of ``values`` (a smooth function on an even lattice) needs to
    stay within ``tolerance``: the equidistribution sum of sqrt(|f''| h² / 8 tol), one term per lattice
    point (the error of linear interpolation over a step h is h² |f''| / 8)."""
    second = np.abs(values[:-2] - 2.0 * values[1:-1] + values[2:])
    return float(np.sqrt(second / (8.0 * tolerance)).sum())


def estimate_table(transmission: Transmission, shift: str, grid: Grid | None = None) -> TableEstimate:
    """The size of the table :func:`build_table` would build, from the drag code on coarse lattices (about a second).

    At :data:`_ESTIMATE_TEMPERATURES` temperatures of the box it counts, per element, the points a
    slip row needs for its share of the bound (:func:`_points_needed` on each element's torque
    against slip) and, for an element that depends on the drum, the sleeve nodes; the temperature
    nodes come from the same sum over the elements' torques against temperature (at fixed fractions
    of their slip ranges), starting from the initial nodes. Each count is capped as the build caps it.
    """
    grid = grid or Grid()
    engaged, target = transmission.shift_pair(shift)
    box = input_box(transmission, target, engaged, grid)
    elements = _Elements(transmission, target, engaged, box, grid)
    low_c, high_c = box.temperature_c
    initial = len(_initial_nodes(transmission, box, grid))
    fractions = np.linspace(0.0, 1.0, _ESTIMATE_FRACTIONS)
    sleeves = np.linspace(*elements.sleeve_range, _ESTIMATE_SLEEVES)
    temperatures = np.linspace(low_c, high_c, _ESTIMATE_TEMPERATURES)
    per_node, bounds, curves, most_sleeve_nodes = [], [], [], 1

    def row(e, params, sleeve):
        """(slip lattice values, start points) of element e's row at a sleeve speed (None: its whole range)."""
        kind, dk, dc = elements.kind[e], elements.speed_ratio[e], elements.sleeve_ratio[e]
        if sleeve is None:
            low, high = elements.slip_range[e]
            anchors = grid.anchors ** 2
        else:
            low, high = np.sort(dk * elements.target_range + dc * sleeve)
            params = elements.params_at(params, e, float(sleeve))
            anchors = grid.anchors
        kinks = _features(kind, params, float(low), float(high)).size
        start = kinks + anchors + (0 if kind in (ANNULUS, CONE_FILM) else 9)
        return _element_torques(kind, np.linspace(low, high, _ESTIMATE_SLIPS), params), start, (low, high), params

    for temperature in temperatures:
        model = build_drag_model(transmission, target, engaged, 1.0, float(temperature))
        params = model.params[elements.rows]
        bound = float(error_bound_nm(grid, peak_drag_nm(transmission, target, engaged, float(temperature), box)))
        tolerance = SLIP_SHARE * bound / elements.weight_sum
        pairs, at_fractions = 0.0, []
        for e in range(len(elements.names)):
            kind = elements.kind[e]
            if not elements._depends_on_sleeve(e, params[e]):
                values, start, (low, high), _ = row(e, params[e], None)
                pairs += start + _SLIP_OVERHEAD * _points_needed(values, tolerance)
                at_fractions.append(_element_torques(kind, low + fractions * (high - low), params[e]))
                continue
            across = []  # [sleeve, fraction]: the element followed across sleeve speeds
            for sleeve in sleeves:
                ends = np.sort(elements.speed_ratio[e] * elements.target_range + elements.sleeve_ratio[e] * sleeve)
                across.append(_element_torques(kind, ends[0] + fractions * (ends[1] - ends[0]),
                                               elements.params_at(params[e], e, float(sleeve))))
            across = np.array(across)
            needed = max(_points_needed(across[:, j], tolerance) for j in range(fractions.size))
            nodes = min(float(_MAX_SLEEVE_NODES), grid.anchors + 9 + _SLEEVE_OVERHEAD * needed)
            most_sleeve_nodes = max(most_sleeve_nodes, int(math.ceil(nodes)))
            rows = []
            for sleeve in np.linspace(*elements.sleeve_range, 5):
                values, start, _, _ = row(e, params[e], sleeve)
                rows.append(start + _SLIP_OVERHEAD * _points_needed(values, tolerance))
            pairs += nodes * float(np.mean(rows))
            at_fractions.append(across[-1])
        per_node.append(pairs)
        bounds.append(bound)
        curves.append(at_fractions)
    curves = np.array(curves)  # [temperature, element, fraction]
    second = np.abs(curves[:-2] - 2.0 * curves[1:-1] + curves[2:]).max(axis=2)  # [temperature, element]
    share = (TEMPERATURE_SHARE - SLIP_SHARE) * np.array(bounds[1:-1])
    density = np.sqrt((second * elements.weights[None, :]).sum(axis=1) / (8.0 * share))  # nodes per lattice cell
    nodes = min(float(_MAX_TEMPERATURE_NODES), initial + _TEMPERATURE_OVERHEAD * float(density.sum()))
    weights = np.concatenate([density[:1], density, density[-1:]]) + 1.0 / _ESTIMATE_TEMPERATURES
    mean_pairs = float(np.dot(per_node, weights) / weights.sum())  # where the nodes crowd
    return TableEstimate(pairs=int(math.ceil(nodes * mean_pairs)), temperature_nodes=int(math.ceil(nodes)),
                         sleeve_nodes=most_sleeve_nodes)


def _initial_nodes(transmission: Transmission, box: Box, grid: Grid) -> list[float]:
    low, high = box.temperature_c
    count = max(2, int(math.ceil((high - low) / grid.initial_temperature_step_c)) + 1)
    nodes = set(np.linspace(low, high, count).tolist())
    nodes |= {float(t) for t in transmission.fluid.temperature_c if low < t < high}
    return sorted(nodes)


def _stalled(elements: "_Elements", low_c: float, high_c: float, error: float, bound: float, before: float) -> str:
    """Why a temperature cell's error stopped falling when it was halved: the slip or sleeve tables set it."""
    name, share = elements.worst
    return (f"the table cannot meet its error bound: at {low_c:g}–{high_c:g} °C its error stays at {error:.3g} N m "
            f"({error / bound:.1f} times the bound {bound:.3g} N m; {before:.3g} N m before the cell was halved), "
            f"most of it ({share:.3g} N m) from the {name}'s table, whose slip rows and sleeve nodes get no closer; "
            f"raise tolerance_floor_nm to at least {_round_up(1.5 * error):g} (or tolerance_fraction), or narrow the box")


def _unreachable(grid: Grid, why: _Unreachable) -> str:
    """The refusal of a bound the sleeve nodes cannot meet, with the bound that can be met."""
    # the error left at the cap does not grow with a looser bound; it must fit the blends' share
    needed = why.error / (TEMPERATURE_SHARE - SLIP_SHARE)
    if grid.tolerance_fraction * why.peak >= grid.tolerance_floor_nm:
        field, value = "tolerance_fraction", f"{grid.tolerance_fraction:g}"
        advice = f"raise tolerance_fraction to at least {_round_up(needed / why.peak):g}"
    else:
        field, value = "tolerance_floor_nm", f"{grid.tolerance_floor_nm:g}"
        advice = f"raise tolerance_floor_nm to at least {_round_up(needed):g}"
    return (f"{field} = {value}: the table cannot meet its error bound of {why.bound:.3g} N m at {why.temperature_c:g} °C: "
            f"the {why.element}'s table, at its limit of {_MAX_SLEEVE_NODES} sleeve nodes, still errs by {why.error:.3g} N m "
            f"({why.error / why.bound:.1f} times the bound); {advice}, or narrow sleeve_speed_rpm")


def _round_up(value: float) -> float:
    """``value`` rounded up to two significant digits."""
    scale = 10 ** (math.floor(math.log10(value)) - 1)
    return math.ceil(value / scale) * scale


def _shrink(allowed: bool) -> str:
    ask = "" if allowed else f"pass --allow-large (allow_large=True) for up to {HARD_TABLE_PAIRS:,}, or "
    return (f"{ask}raise tolerance_fraction or tolerance_floor_nm, or narrow the box (temperature_c, target_speed_rpm, "
            "sleeve_speed_rpm)")


def _too_large(estimate: TableEstimate, limit: int, allowed: bool) -> str:
    return f"the grid asks for {estimate.text()}, more than the {limit:,} allowed; {_shrink(allowed)}"


def build_table(transmission: Transmission, shift: str, grid: Grid | None = None, allow_large: bool = False,
                progress=None) -> DragTable:
    """Tabulate the drag at the target synchroniser of ``shift`` (``"4-3"``: from 4th to 3rd).

    Temperature nodes start every ``grid.initial_temperature_step_c`` (and at the fluid table's
    temperatures) and are bisected until the midpoint error of every cell is within
    :data:`TEMPERATURE_SHARE` of the bound; each node's slip grids (and a sleeve-dependent
    element's sleeve nodes) are refined to :data:`SLIP_SHARE` of it.

    The work is bounded: the table's size is estimated first (:func:`estimate_table`) and a grid
    asking for more than :data:`MAX_TABLE_PAIRS` pairs (:data:`HARD_TABLE_PAIRS` with
    ``allow_large``) is refused (:class:`GridTooLarge`, the estimate in its message) before any
    tabulating; the build stops the same way if the table grows past twice that limit, and when a
    temperature cell stops converging (the bound cannot be met: :data:`STALL_RATIO`).
    ``progress``, a function of one line of text, hears the estimate and then every
    :data:`PROGRESS_INTERVAL_S` seconds how far the build is.
    """
    grid = grid or Grid()
    engaged, target = transmission.shift_pair(shift)
    box = input_box(transmission, target, engaged, grid)
    estimate = estimate_table(transmission, shift, grid)
    limit = HARD_TABLE_PAIRS if allow_large else MAX_TABLE_PAIRS
    if estimate.pairs > limit:
        raise GridTooLarge([("", _too_large(estimate, limit, allow_large))])
    say = progress or (lambda line: None)
    say(f"tabulating {estimate.text()} (estimate)")
    started = reported = time.monotonic()
    elements = _Elements(transmission, target, engaged, box, grid)
    elements.budget = 2 * limit
    nodes = _initial_nodes(transmission, box, grid)
    settled, parent = set(), {}

    def report(force=False):
        nonlocal reported
        now = time.monotonic()
        if force or now - reported >= PROGRESS_INTERVAL_S:
            say(f"{len(elements._nodes):,} temperature nodes, {elements.pairs:,} (slip, torque) pairs, "
                f"{now - started:.0f} s (estimated {_round(estimate.pairs):,} pairs)")
            reported = now

    try:
        while True:
            todo = [(a, b) for a, b in zip(nodes, nodes[1:]) if (a, b) not in settled]
            if not todo:
                break
            for a, b in todo:
                error, bound = elements.midpoint_error_nm(a, b)
                report()
                if error <= TEMPERATURE_SHARE * bound:
                    settled.add((a, b))
                    continue
                if (a, b) in parent and error > STALL_RATIO * parent[(a, b)]:
                    raise GridTooLarge([("", _stalled(elements, a, b, error, bound, parent[(a, b)]))])
                if len(nodes) >= _MAX_TEMPERATURE_NODES:
                    raise GridTooLarge([("", f"the table's error at {a:g}–{b:g} °C is {error:.3g} N m, above the "
                                             f"bound {bound:.3g} N m, at {_MAX_TEMPERATURE_NODES} temperature nodes (the "
                                             "most a table holds); raise tolerance_fraction or tolerance_floor_nm, or "
                                             "narrow temperature_c")])
                middle = 0.5 * (a + b)
                nodes.append(middle)
                parent[(a, middle)] = parent[(middle, b)] = error
            nodes = sorted(nodes)
    except _Unreachable as why:
        raise GridTooLarge([("", _unreachable(grid, why))]) from None
    except _OverBudget:
        raise GridTooLarge([("", f"the table passed {elements.budget:,} (slip, torque) pairs at "
                                 f"{len(elements._nodes):,} temperature nodes, though it was estimated at "
                                 f"{_round(estimate.pairs):,}; {_shrink(allow_large)}")]) from None
    per_node = [elements.node(t) for t in nodes]
    report(force=True)
    n_elements = len(elements.names)
    return DragTable(
        shift=f"{engaged}-{target}", transmission_name=transmission.name, target_gear=target, engaged_gear=engaged,
        box=box, grid=grid, valid_temperature_c=tuple(float(v) for v in transmission.fluid_model.fitted_range_c),
        temperatures_c=np.array(nodes),
        names=elements.names, components=elements.components,
        speed_ratio=elements.speed_ratio, sleeve_ratio=elements.sleeve_ratio,
        on_target_idler=elements.on_target_idler, is_target_cone=elements.is_target_cone,
        nodes=[[p[1][e] for p in per_node] for e in range(n_elements)],
        valid_slip=[[p[2][e] for p in per_node] for e in range(n_elements)],
        mesh_loss_per_torque=elements.mesh_loss_per_torque,
        reflected_inertia_kgm2=float(elements.reference.inertia),
        anchors_target_speed_rpm=elements.anchors[0], anchors_sleeve_speed_rpm=elements.anchors[1],
    )


# ----------------------------------------------------------------------------- the C header


def _c_array(ctype: str, name: str, values, per_line: int = 6) -> str:
    if ctype == "double":
        text = ["HUGE_VAL" if v == math.inf else "-HUGE_VAL" if v == -math.inf else repr(float(v)) for v in values]
    else:
        text = [str(int(v)) for v in values]
    lines = [", ".join(text[i:i + per_line]) for i in range(0, len(text), per_line)]
    return f"static const {ctype} {name}[{len(text)}] = {{\n    " + ",\n    ".join(lines) + "\n};\n"


def table_header(table: DragTable) -> str:
    """The generated C header ``drag_table.h`` (every number round-trips exactly).

    Rows: one slip table per (element, temperature node, sleeve node); ``DCTSYNC_NODE_ROW_OFFSET``
    indexes the rows of (element, temperature node) and ``DCTSYNC_SLEEVE_NODES`` holds each row's
    sleeve speed [rad/s] (unused where an element has one row per temperature node).
    """
    n_t = table.temperatures_c.size
    node_rows, sleeves, offsets, slips, torques, valid_low, valid_high = [0], [], [0], [], [], [], []
    feature_counts, feature_offsets, features = [], [], []
    for e in range(len(table.names)):
        feature_counts.append(table.nodes[e][0].features[0].size)
        for j in range(n_t):
            node = table.nodes[e][j]
            node_rows.append(node_rows[-1] + node.sleeve.size)
            for k in range(node.sleeve.size):
                assert node.features[k].size == feature_counts[-1]
                sleeves.append(node.sleeve[k])
                feature_offsets.append(len(features))
                features.extend(node.features[k])
                slips.extend(node.slips[k])
                torques.extend(node.torques[k])
                offsets.append(offsets[-1] + node.slips[k].size)
            valid_low.append(table.valid_slip[e][j][0])
            valid_high.append(table.valid_slip[e][j][1])
    lines = [
        f"/* Generated by dctsync.fmu from {table.transmission_name}, shift {table.shift} "
        f"(gear {table.target_gear} synchronised, gear {table.engaged_gear} engaged). Do not edit. */",
        "#ifndef DCTSYNC_DRAG_TABLE_H", "#define DCTSYNC_DRAG_TABLE_H", "#include <math.h>",
        f'#define DCTSYNC_INSTANTIATION_TOKEN "{table.token()}"',
        f"#define DCTSYNC_N_ELEMENTS {len(table.names)}",
        f"#define DCTSYNC_N_TEMPERATURES {n_t}",
        f"#define DCTSYNC_RAD_S_PER_RPM {RPM!r}",
        f"#define DCTSYNC_HAS_MESH {int(table.mesh_loss_per_torque is not None)}",
        f"#define DCTSYNC_MESH_LOSS_PER_TORQUE {float(table.mesh_loss_per_torque or 0.0)!r}",
        f"#define DCTSYNC_TOOTH_FRICTION_COMPONENT {COMPONENTS.index('tooth_friction')}",
        f"#define DCTSYNC_REFLECTED_INERTIA_KGM2 {table.reflected_inertia_kgm2!r}",
        f"#define DCTSYNC_START_TARGET_SPEED_RPM {0.5 * sum(table.box.target_speed_rpm)!r}",
        f"#define DCTSYNC_START_SLEEVE_SPEED_RPM {0.5 * sum(table.box.sleeve_speed_rpm)!r}",
        f"#define DCTSYNC_START_OIL_TEMPERATURE_C {float(np.clip(40.0, *table.box.temperature_c))!r}",
        "",
        _c_array("double", "DCTSYNC_TARGET_SPEED_RPM_RANGE", table.box.target_speed_rpm),
        _c_array("double", "DCTSYNC_SLEEVE_SPEED_RPM_RANGE", table.box.sleeve_speed_rpm),
        _c_array("double", "DCTSYNC_TEMPERATURE_C_RANGE", table.box.temperature_c),
        _c_array("double", "DCTSYNC_VALID_TEMPERATURE_C", table.valid_temperature_c),
        _c_array("int", "DCTSYNC_COMPONENT_IS_RELATIVE", [name in RELATIVE_COMPONENTS for name in COMPONENTS]),
        f"/* elements: {'; '.join(table.names)} */",
        _c_array("int", "DCTSYNC_ELEMENT_COMPONENT", [COMPONENTS.index(c) for c in table.components]),
        _c_array("double", "DCTSYNC_ELEMENT_SPEED_RATIO", table.speed_ratio),
        _c_array("double", "DCTSYNC_ELEMENT_SLEEVE_RATIO", table.sleeve_ratio),
        _c_array("int", "DCTSYNC_ELEMENT_ON_TARGET_IDLER", table.on_target_idler),
        _c_array("int", "DCTSYNC_ELEMENT_IS_TARGET_CONE", table.is_target_cone),
        _c_array("double", "DCTSYNC_TEMPERATURE_NODES_C", table.temperatures_c),
        f"#define DCTSYNC_MAX_FEATURES {max(feature_counts)}",
        _c_array("int", "DCTSYNC_FEATURE_COUNT", feature_counts, per_line=12),
        _c_array("int", "DCTSYNC_NODE_ROW_OFFSET", node_rows, per_line=12),
        _c_array("double", "DCTSYNC_SLEEVE_NODES", sleeves),
        _c_array("int", "DCTSYNC_ROW_FEATURE_OFFSET", feature_offsets, per_line=12),
        _c_array("double", "DCTSYNC_FEATURES", features),
        _c_array("int", "DCTSYNC_TABLE_OFFSET", offsets, per_line=12),
        _c_array("double", "DCTSYNC_VALID_SLIP_LOW", valid_low),
        _c_array("double", "DCTSYNC_VALID_SLIP_HIGH", valid_high),
        _c_array("double", "DCTSYNC_TABLE_SLIP", slips),
        _c_array("double", "DCTSYNC_TABLE_TORQUE", torques),
        "#endif",
    ]
    return "\n".join(lines) + "\n"


def read_grid(path: Path | None) -> Grid:
    return Grid() if path is None else Grid.from_toml(path, what="--grid")


__all__ = ["Grid", "GridError", "GridTooLarge", "DragTable", "ElementNode", "TableEstimate", "build_table", "estimate_table",
           "table_header", "peak_drag_nm", "element_validity", "element_table_torque"]
