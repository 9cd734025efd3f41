"""A user's rig measurements as dctsync reads them: three documented layouts, the unit in every header.

Three kinds of file (CSV, or Parquet with the same columns; a CSV may hold ``#`` comment lines, which are
skipped, for example to say where the data come from):

``clutch_drag``: the open pack's drag torque on a clutch rig, one row per steady point
    ``slip_speed_rpm`` (or both ``drum_speed_rpm`` and ``hub_speed_rpm``; the slip is drum minus hub),
    ``temperature_c``, ``drag_torque_nm`` (signed like the slip), ``pack`` (``odd`` or ``even``: the
    transmission's pack the rig carried) and optionally ``supply_flow_l_min`` (the flow the pack got;
    without it the pack's cooling strategy at the row's temperature).
``spin_down``: a coast-down of the target idler after the sleeve is withdrawn, one row per sample
    ``time_s`` (increasing), ``target_speed_rpm`` (the idler), ``output_speed_rpm`` (its output shaft, the
    sleeve, constant within 1 %), ``temperature_c`` (within :data:`TEMPERATURE_SPAN_C` over the file), and
    ``shift`` (``FROM-TO``: the engaged gear whose clutch carries the engine, and the coasting target gear,
    one value for the file).
``shift_trace``: one engagement, one row per sample from the sleeve's start (``time_s`` = 0)
    ``time_s``, ``target_speed_rpm``, ``sleeve_speed_rpm`` (constant within 1 %), ``temperature_c``,
    ``shift`` and optionally ``sleeve_force_n`` (its settled value, the median of the samples above 90 %
    of its largest, sets the actuator's force) and ``sleeve_travel_mm`` (compared with the trace's
    ``sleeve_position_mm``).

A file is validated like every other input: the first problem found gives one bounded line naming the
file, the column as the user wrote it, the row (data rows counted from 1 below the header) and what is
allowed, raised as :class:`MeasurementError` (a :class:`~dctsync._config.ConfigError`: the command line
prints it and exits 2). A column in another unit (``speed_rad_s``, ``temperature_f``) is named as such:
dctsync converts no unit it was not told.
"""

from __future__ import annotations

import io
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dctsync._config import ConfigError, check_regular_file, echo, echo_path, read_text_file
from dctsync._units import unit_of

#: Kinds of measurement file.
KINDS = ("clutch_drag", "spin_down", "shift_trace")
#: Largest measurement file read [bytes], and most data rows: a fit's cost grows with the rows (a million
#: rows of a drag curve take minutes per start and tell no more than a thinned thousand).
MAX_MEASUREMENT_BYTES = 20_000_000
MAX_ROWS = 100_000
#: A number as a measurement file may write it: ASCII decimal, optionally with an exponent (no ``4_0``, no
#: ``0x28``, no ``nan``/``inf``, no digits of other scripts, which Python's float() would all take).
_DECIMAL = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)
#: Largest spread of a spin-down's or shift trace's temperature [K]: the model takes one oil temperature.
TEMPERATURE_SPAN_C = 5.0
#: Largest spread of a file's output or sleeve speed, relative to its mean: the model holds it constant.
CONSTANT_SPEED_SPREAD = 0.01
#: Fewest data rows of each kind.
MIN_ROWS = {"clutch_drag": 3, "spin_down": 5, "shift_trace": 5}


class MeasurementError(ConfigError):
    """A measurement file that cannot be used; one problem, naming the file, the column and the row."""


@dataclass(frozen=True)
class Column:
    """One numeric column of a layout: its header, unit, allowed range and meaning."""

    name: str
    low: float
    high: float
    what: str
    required: bool = True

    @property
    def unit(self) -> str:
        return unit_of(self.name)

    @property
    def stem(self) -> str:
        return self.name[: -len(_suffix(self.name))] if _suffix(self.name) else self.name


def _suffix(name: str) -> str:
    """The unit suffix of a header (``_rpm`` of ``slip_speed_rpm``), longest first; ``""`` if none is known."""
    from dctsync._units import UNIT_SUFFIXES

    lowered = name.lower()
    return next((suffix for suffix in sorted(UNIT_SUFFIXES, key=len, reverse=True) if lowered.endswith(suffix)), "")


_SPEED = (-20000.0, 20000.0)
_TEMPERATURE = (-60.0, 250.0)  # the transmission's fluid range is checked against it later (check_against)

LAYOUTS: dict[str, tuple[Column, ...]] = {
    "clutch_drag": (
        Column("slip_speed_rpm", *_SPEED, "slip of the open pack, drum minus hub"),
        Column("drum_speed_rpm", *_SPEED, "speed of the drum (with hub_speed_rpm, instead of slip_speed_rpm)", False),
        Column("hub_speed_rpm", *_SPEED, "speed of the hub (with drum_speed_rpm)", False),
        Column("temperature_c", *_TEMPERATURE, "oil temperature"),
        Column("supply_flow_l_min", 0.0, 50.0, "flow to the pack", False),
        Column("drag_torque_nm", -1000.0, 1000.0, "measured drag torque, signed like the slip"),
    ),
    "spin_down": (
        Column("time_s", 0.0, 3600.0, "time"),
        Column("target_speed_rpm", *_SPEED, "speed of the coasting target idler"),
        Column("output_speed_rpm", -10000.0, 10000.0, "speed of the target gear's output shaft (the sleeve)"),
        Column("temperature_c", *_TEMPERATURE, "oil temperature"),
    ),
    "shift_trace": (
        Column("time_s", 0.0, 10.0, "time from the sleeve's start"),
        Column("target_speed_rpm", *_SPEED, "speed of the target idler"),
        Column("sleeve_speed_rpm", -10000.0, 10000.0, "speed of the sleeve (the output shaft)"),
        Column("temperature_c", *_TEMPERATURE, "oil temperature"),
        Column("sleeve_force_n", 0.0, 20000.0, "actuator force on the sleeve", False),
        Column("sleeve_travel_mm", -1.0, 50.0, "sleeve travel from neutral", False),
    ),
}
#: Text columns of each kind and the values they take (None: checked against the transmission later).
TEXT_COLUMNS = {"clutch_drag": {"pack": ("odd", "even")}, "spin_down": {"shift": None}, "shift_trace": {"shift": None}}
#: The measured quantities compared with the model, by kind (the others are operating conditions).
MEASURED = {"clutch_drag": ("drag_torque_nm",), "spin_down": ("target_speed_rpm",),
            "shift_trace": ("target_speed_rpm", "sleeve_travel_mm")}
#: The column each kind's residuals are ordered along (for the noise estimate and the plots).
ABSCISSA = {"clutch_drag": "slip_speed_rpm", "spin_down": "time_s", "shift_trace": "time_s"}


@dataclass(frozen=True)
class Measurement:
    """One validated measurement file: its kind, path and columns (numeric columns as float arrays, in the
    file's units, by their layout name; text columns as one value per file or per row)."""

    kind: str
    path: Path
    columns: dict
    label: str = ""
    text: dict = field(default_factory=dict)
    origin: str = ""  # how refusals name the file (``--clutch-drag = 'rig.csv'``); its path when empty

    @property
    def rows(self) -> int:
        return len(next(iter(self.columns.values())))

    @property
    def name(self) -> str:
        return self.label or self.path.name

    @property
    def channels(self) -> tuple[str, ...]:
        """The measured columns this file gives (``sleeve_travel_mm`` only when present)."""
        return tuple(name for name in MEASURED[self.kind] if name in self.columns)

    def constant(self, name: str) -> float:
        """The file's value of a column the model holds constant (its mean)."""
        return float(np.mean(self.columns[name]))

    def refuse(self, message: str) -> MeasurementError:
        return MeasurementError([("", f"{self.origin or echo_path(self.path)}: {message}")])

    def check_against(self, transmission) -> None:
        """Refuse what this transmission cannot model: a temperature outside its fluid table's range, a shift
        that is not one of its shifts."""
        low, high = transmission.fluid.valid_range_c
        temperature = self.columns["temperature_c"]
        bad = np.flatnonzero((temperature < low) | (temperature > high))
        if bad.size:
            row = int(bad[0])
            raise self.refuse(f"column 'temperature_c' row {row + 1} = {temperature[row]:g}: must be between {low:g} "
                              f"and {high:g} °C (the transmission's fluid table's validity range)")
        if "shift" in self.text:
            try:
                transmission.shift_pair(self.text["shift"])
            except ConfigError as error:
                shown = echo(self.text["shift"])
                why = error.problems[0][1].removeprefix(f"= {shown}: ")
                raise self.refuse(f"column 'shift' = {shown}: {why}") from None


def read_measurement(path, kind: str, what: str = "", label: str = "") -> Measurement:
    """Read and validate a measurement file of ``kind`` (:data:`KINDS`); raise :class:`MeasurementError`.

    ``what`` (``"--clutch-drag"``) names where the path came from in a refusal.
    """
    if kind not in KINDS:
        raise ValueError(f"kind = {echo(kind)}: must be one of {', '.join(KINDS)}")
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"path = {echo(path)}: must be the path of a CSV or Parquet file")
    path = Path(path)
    name = f"{what} = {echo_path(path)}" if what else echo_path(path)
    frame = _read_frame(path, name)
    return _validated(frame, kind, path, name, label)


def _read_frame(path: Path, name: str):
    import pandas as pd

    check_regular_file(path, MeasurementError, name, MAX_MEASUREMENT_BYTES, _THIN)
    if path.suffix.lower() in (".parquet", ".pq"):
        try:
            return pd.read_parquet(path)
        except Exception as error:  # pyarrow raises its own classes for a file that is not Parquet
            raise MeasurementError([("", f"{name}: not a readable Parquet file ({echo(str(error), 120)[1:-1]})")]) from None
    text = read_text_file(path, MeasurementError, name, MAX_MEASUREMENT_BYTES, _THIN).removeprefix("\ufeff")
    if not text.strip() or all(not line.strip() or line.lstrip().startswith("#") for line in text.splitlines()):
        raise MeasurementError([("", f"{name}: is empty; give a header line and at least one data row")])
    try:
        # header=None: the header line as written (pandas would rename a repeated column 'x' to 'x.1')
        raw = pd.read_csv(io.StringIO(text), comment="#", dtype=str, skipinitialspace=True, keep_default_na=False,
                          header=None)
    except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as error:
        ragged = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(error))
        if ragged:  # pandas counts the file's lines, comments and blank lines included
            header, line, found = ragged.groups()
            raise MeasurementError([("", f"{name}: line {line} of the file has {found} values but the header {header} "
                                         "columns: give one value per column in every row")]) from None
        raise MeasurementError([("", f"{name}: not readable as CSV ({echo(str(error), 120)[1:-1]})")]) from None
    frame = raw.iloc[1:].reset_index(drop=True)
    frame.columns = list(raw.iloc[0])
    return frame


def _validated(frame, kind: str, path: Path, name: str, label: str) -> Measurement:
    layout = LAYOUTS[kind]
    headers = {str(header).strip(): header for header in frame.columns}
    wanted = {column.name for column in layout} | set(TEXT_COLUMNS[kind])

    def refuse(message):
        return MeasurementError([("", f"{name}: {message}")])

    written = [str(header).strip() for header in frame.columns]
    for number, header in enumerate(written):
        if header and written.index(header) != number:  # unnamed columns (a spreadsheet's trailing commas) are ignored
            raise refuse(f"column {echo(header)} appears twice (columns {written.index(header) + 1} and {number + 1}): "
                         "give each column once")
    if len(written) == 1 and any(mark in written[0] for mark in (";", "\t")):
        separator = "';'" if ";" in written[0] else "a tab"
        raise refuse(f"its header is one column {echo(written[0])}: separate the columns with commas, not {separator}")
    for header in headers:
        if header not in wanted:
            problem = _wrong_unit(header, layout, headers)
            if problem:
                raise refuse(problem)
    required = [column.name for column in layout if column.required]
    if kind == "clutch_drag" and "slip_speed_rpm" not in headers and {"drum_speed_rpm", "hub_speed_rpm"} <= set(headers):
        required.remove("slip_speed_rpm")
    for column in required + list(TEXT_COLUMNS[kind]):
        if column not in headers:
            extra = " (or both drum_speed_rpm and hub_speed_rpm)" if column == "slip_speed_rpm" else ""
            raise refuse(f"has no column {column!r}{extra}; a {kind} file needs {', '.join(_needed(kind))} "
                         "(docs/fit.md, 'Measurement files')")
    if len(frame) < MIN_ROWS[kind]:
        held = "no data rows" if len(frame) == 0 else f"{len(frame)} data row{'s' if len(frame) != 1 else ''}"
        raise refuse(f"has {held}: a {kind} file needs at least {MIN_ROWS[kind]}")
    if len(frame) > MAX_ROWS:
        raise refuse(f"has {len(frame)} data rows, more than the {MAX_ROWS} {_THIN}")
    columns = {}
    for column in layout:
        if column.name not in headers:
            continue
        raw = frame[headers[column.name]]
        values = np.empty(len(raw))
        for row, item in enumerate(raw):
            number = _number(item)
            allowed = f"a finite number between {column.low:g} and {column.high:g} {column.unit}"
            if number is None or not math.isfinite(number):
                shown = "empty" if str(item).strip() == "" else f"= {echo(str(item).strip())}"
                raise refuse(f"column {column.name!r} row {row + 1} {shown}: must be {allowed}")
            if not column.low <= number <= column.high:
                raise refuse(f"column {column.name!r} row {row + 1} = {number:g}: must be between {column.low:g} "
                             f"and {column.high:g} {column.unit} ({column.what})")
            values[row] = number
        columns[column.name] = values
    if kind == "clutch_drag" and "slip_speed_rpm" not in columns:
        columns["slip_speed_rpm"] = columns["drum_speed_rpm"] - columns["hub_speed_rpm"]
    if "time_s" in columns:
        times = columns["time_s"]
        steps = np.flatnonzero(np.diff(times) <= 0.0)
        if steps.size:
            row = int(steps[0]) + 1
            raise refuse(f"column 'time_s' row {row + 1} = {times[row]:g}: must be later than row {row} "
                         f"({times[row - 1]:g} s); times must increase strictly")
    text = {}
    for column, choices in TEXT_COLUMNS[kind].items():
        values = [str(item).strip() for item in frame[headers[column]]]
        for row, value in enumerate(values):
            if choices is not None and value not in choices:
                raise refuse(f"column {column!r} row {row + 1} = {echo(value)}: must be one of {', '.join(choices)}")
            if choices is None and value != values[0]:
                raise refuse(f"column {column!r} row {row + 1} = {echo(value)}: must be {echo(values[0])} like row 1 "
                             "(one shift per file)")
        text[column] = np.array(values) if choices is not None else values[0]
    if kind != "clutch_drag":
        temperature = columns["temperature_c"]
        if np.ptp(temperature) > TEMPERATURE_SPAN_C:
            raise refuse(f"column 'temperature_c' spans {np.ptp(temperature):.3g} K: must stay within "
                         f"{TEMPERATURE_SPAN_C:g} K over a {kind} (the model takes one oil temperature, the mean)")
        speed_name = "output_speed_rpm" if kind == "spin_down" else "sleeve_speed_rpm"
        speeds = columns[speed_name]
        spread = np.ptp(speeds) / max(abs(float(np.mean(speeds))), 1.0)
        if spread > CONSTANT_SPEED_SPREAD:
            raise refuse(f"column {speed_name!r} spreads {100 * spread:.3g} % about its mean: must stay within "
                         f"{100 * CONSTANT_SPEED_SPREAD:g} % (the model holds it constant)")
    return Measurement(kind=kind, path=path, columns=columns, label=label, text=text, origin=name)


def _needed(kind: str) -> list[str]:
    return [column.name for column in LAYOUTS[kind] if column.required] + list(TEXT_COLUMNS[kind])


#: What a refusal of a too large file advises.
_THIN = "a measurement file may have: thin the samples (every k-th row) or cut the file; a fit needs hundreds to thousands of rows"


def _number(item):
    """A cell as a float (None if it is not a number as :data:`_DECIMAL` writes one, or a numeric Parquet value)."""
    if isinstance(item, (int, float, np.integer, np.floating)) and not isinstance(item, (bool, np.bool_)):
        return float(item)
    text = str(item).strip()
    return float(text) if _DECIMAL.fullmatch(text) else None


def _wrong_unit(header: str, layout, headers) -> str | None:
    """The refusal of a header that names a layout's quantity in another unit (``speed_rad_s``,
    ``temperature_f``, ``temperature``), else None (an extra column is allowed and ignored)."""
    lowered = header.lower()
    known = _suffix(lowered)
    stem, unit = (lowered[: -len(known)], unit_of(lowered)) if known else (
        (lowered.rsplit("_", 1)[0], lowered.rsplit("_", 1)[1]) if "_" in lowered else (lowered, None))
    for column in layout:
        if column.name in headers:
            continue
        last = column.stem.rsplit("_", 1)[-1]
        if lowered == column.stem or lowered == last:
            return f"column {header!r} gives no unit: name it {column.name!r} with the values in {column.unit}"
        if (stem == column.stem or stem.endswith("_" + last) or stem == last) and unit != column.unit:
            given = f"in {unit}" if known else f"in a unit dctsync does not know ({unit!r})"
            return (f"column {header!r} is {given}: dctsync reads the {column.what} as {column.name!r} in "
                    f"{column.unit}; convert the values (dctsync does not guess units)")
    return None


__all__ = ["KINDS", "LAYOUTS", "MEASURED", "Measurement", "MeasurementError", "read_measurement"]
