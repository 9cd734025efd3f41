"""The transmission fields a fit moves: their paths, bounds, units and the scaled coordinates the fit works in.

A parameter is a numeric field of the transmission file by its path (``clutches.odd.clearance_mm``,
``gears.*.synchroniser.cone_friction``: ``*`` sets every item to one value, ``fluid.dynamic_viscosity_pa_s.1``
one item of a list), written ``PATH`` or ``PATH=LOW:HIGH``. Its bounds default to the schema's plausible range
(:meth:`~dctsync.transmission.Transmission.plausible_range`); a whole-number field
(:meth:`~dctsync.transmission.Transmission.is_count`: a number of interfaces, of cones) is refused, since a
least-squares fit moves values continuously.

The fit works in scaled coordinates ``u`` in [0, 1] so that one finite-difference step means the same for every
parameter: logarithmic (``u = log(v / low) / log(high / low)``) when the bounds are positive and span a factor of
:data:`LOG_SPAN` to :data:`MAX_LOG_SPAN` (a clearance, a viscosity), linear in the range otherwise (a friction coefficient from 0).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from dctsync._config import ConfigError, echo

#: Bounds spanning at least this factor (both positive) are scaled logarithmically.
LOG_SPAN = 10.0
#: ... and at most this factor (a range from 0, nudged off it, is scaled linearly).
MAX_LOG_SPAN = 1e6


class ParameterError(ConfigError):
    """A parameter a fit cannot move (unknown path, a count, bounds outside the schema's range)."""


@dataclass(frozen=True)
class FitParameter:
    """One fitted field: its path, bounds [its unit], unit and scale (``"log"`` or ``"linear"``)."""

    path: str
    low: float
    high: float
    unit: str
    scale: str

    def to_scaled(self, value: float) -> float:
        if self.scale == "log":
            return math.log(value / self.low) / math.log(self.high / self.low)
        return (value - self.low) / (self.high - self.low)

    def from_scaled(self, u: float) -> float:
        if self.scale == "log":
            return self.low * math.exp(u * math.log(self.high / self.low))
        return self.low + u * (self.high - self.low)

    def slope(self, u: float) -> float:
        """d value / d u at ``u`` [unit]: turns a scaled standard error into one in the field's unit."""
        if self.scale == "log":
            return self.from_scaled(u) * math.log(self.high / self.low)
        return self.high - self.low

    def concrete_paths(self, transmission) -> list[str]:
        """The file paths ``path`` names in ``transmission`` (``*`` expanded), for provenance."""
        return [path for path, _ in _leaves(transmission.to_dict(), self.path.split("."), "")]

    def current_value(self, transmission) -> float:
        """The field's value in ``transmission`` (the mean over the items of a ``*`` path)."""
        values = [value for _, value in _leaves(transmission.to_dict(), self.path.split("."), "")]
        return float(sum(values) / len(values))


def _leaves(node, keys, prefix):
    key, rest = keys[0], keys[1:]
    if isinstance(node, list):
        items = list(enumerate(node)) if key == "*" else [(int(key), node[int(key)])] if key.isdigit() and int(key) < len(node) else []
    elif isinstance(node, dict):
        items = list(node.items()) if key == "*" else [(key, node[key])] if key in node else []
    else:
        items = []
    for name, child in items:
        path = f"{prefix}{name}"
        if rest:
            yield from _leaves(child, rest, path + ".")
        else:
            yield path, child


_SPEC = re.compile(r"^\s*([^=\s]+)\s*(?:=\s*([^:]*?)\s*:\s*(.*?)\s*)?$")


def parse_parameter(text: str, what: str = "--parameter") -> tuple[str, tuple[float, float] | None]:
    """``"PATH"`` or ``"PATH=LOW:HIGH"`` as ``(path, (low, high) or None)``."""
    match = _SPEC.match(str(text))
    if match is None:
        raise ParameterError([(what, f"= {echo(text)}: write PATH or PATH=LOW:HIGH, for example clutches.odd.clearance_mm=0.05:0.4")])
    path, low, high = match.groups()
    if low is None:
        return path, None
    try:
        bounds = (float(low), float(high))
    except ValueError:
        raise ParameterError([(what, f"= {echo(text)}: LOW and HIGH must be numbers (PATH=LOW:HIGH)")]) from None
    return path, bounds


def _named(where: str, path: str, message: str) -> str:
    """``message``, after the path as written unless ``where`` already is that path (named once, not twice)."""
    return message if where == path else f"= {echo(path)}: {message}"


def fit_parameter(transmission, path: str, bounds=None, what: str = "") -> FitParameter:
    """The checked :class:`FitParameter` for ``path`` in ``transmission`` with ``bounds`` or the schema's range."""
    from dctsync._units import unit_of
    from dctsync.transmission import Transmission

    where = what or path
    schema_path = path
    schema = Transmission.plausible_range(schema_path)
    if schema is None and path.rsplit(".", 1)[-1].isdigit():  # one item of a list of numbers (a fluid column)
        schema_path = path.rsplit(".", 1)[0]
        schema = Transmission.plausible_range(schema_path)
    if Transmission.is_count(schema_path):
        raise ParameterError([(where, _named(where, path, "a whole number (a count) cannot be fitted by least squares; "
                                      "fit it by comparing fits at each count, or fit a continuous field"))])
    if schema is None:
        raise ParameterError([(where, _named(where, path, "names no numeric field with a plausible range in the transmission "
                                      "schema (dctsync schema lists them; a list item by its place from 0, * for every item)"))])
    values = [value for _, value in _leaves(transmission.to_dict(), path.split("."), "")]
    if not values or not all(isinstance(value, (int, float)) and not isinstance(value, bool) for value in values):
        raise ParameterError([(where, _named(where, path, "names no numeric field of this transmission file"))])
    if bounds is not None and not (isinstance(bounds, (tuple, list)) and len(bounds) == 2 and all(
            isinstance(end, (int, float)) and not isinstance(end, bool) for end in bounds)):
        raise ParameterError([(where, f"bounds = {echo(bounds)}: must be a pair of numbers (LOW, HIGH)")])
    extra = Transmission._range_of(schema_path)
    unit = extra.get("unit", "1") if extra else "1"
    unit = "-" if unit == "1" else unit
    unit = unit if unit != "-" else (unit_of(path.rsplit(".", 1)[-1]) or "-")
    shown = "" if unit == "-" else f" {unit}"
    low, high = (float(schema[0]), float(schema[1])) if bounds is None else (float(bounds[0]), float(bounds[1]))
    if not (math.isfinite(low) and math.isfinite(high)) or not low < high:
        raise ParameterError([(where, f"bounds {low:g}:{high:g}: LOW must be less than HIGH, both finite, within "
                                      f"{schema[0]:g} to {schema[1]:g}{shown}")])
    if low < schema[0] or high > schema[1]:
        raise ParameterError([(where, f"bounds {low:g}:{high:g}: must lie within the schema's plausible range "
                                      f"{schema[0]:g} to {schema[1]:g}{shown}")])
    if extra.get("exclusiveMinimum") is not None and low <= schema[0]:
        low = schema[0] + 1e-9 * (schema[1] - schema[0])  # an open end: the bound itself is not allowed
    if extra.get("exclusiveMaximum") is not None and high >= schema[1]:
        high = schema[1] - 1e-9 * (schema[1] - schema[0])
    # an end nudged off an open 0, or narrowed towards a refused 0, is no scale: a range from 0 is linear
    scale = "log" if low > 0.0 and LOG_SPAN <= high / low <= MAX_LOG_SPAN else "linear"
    return FitParameter(path=path, low=low, high=high, unit=unit, scale=scale)


__all__ = ["FitParameter", "ParameterError", "fit_parameter", "parse_parameter", "LOG_SPAN"]
