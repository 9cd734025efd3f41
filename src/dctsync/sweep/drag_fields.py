"""Transmission fields that set drag-table entries, varied per sample without a transmission per sample.

A study factor on one of these fields (:func:`drag_field`: the open clutches' clearance, radii, number of
interfaces, contact angle and open flow, the bearings' load and pitch diameter, the cone films' gap) changes only some
``params`` entries of the drag elements :func:`dctsync.reflection.build_drag_model` builds: nothing of
the layout, the kinematics, the engine's ``P``, the cone area or the thermal limits. :func:`element_overrides`
writes those entries for every sample of a group with the expressions of
:func:`dctsync.drag_model._build_drag_model` (the same operations in the same order, so the same bits).
The map is written out per field rather than probed: a probe recognises entries linear in the value,
but the groove factors are not, and the open flow is the value times the cooling law's factor at each
sample's temperature. tests/test_sweep_drag_fields.py checks every field row by row against
``build_drag_model`` on ``Transmission.with_values``, and :func:`verified` checks a group's first row
the same way at run time (a layout the map does not know runs on the slow path).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dctsync._config import checked_value
from dctsync.clutch_sections import MAX_CLEARANCE_PER_BAND_WIDTH
from dctsync.reflection import BEARING, CLUTCH, CONE_FILM, build_drag_model
from dctsync.transmission import CLUTCH_OF_SHAFT, Transmission, TransmissionError

#: Open-clutch fields and the ``params`` column each sets in the pack's CLUTCH row (the groove factors,
#: columns 12-14, follow from the clearance and the radii).
_CLUTCH_COLUMNS = {"inner_radius_mm": 0, "outer_radius_mm": 1, "clearance_mm": 2, "n_interfaces": 3, "contact_angle_deg": 8}
_GROOVE_COLUMNS = (12, 13, 14)
_OPEN_FLOW_COLUMN = 4
#: Bearing fields and their column in the bearing's BEARING row.
_BEARING_COLUMNS = {"pitch_diameter_mm": 1, "load_n": 3}
#: The cone film's gap column in a CONE_FILM row.
_CONE_GAP_COLUMN = 3


@dataclass(frozen=True)
class DragField:
    """Where a field path points: ``section`` ("clutch", "cooling", "bearing", "cone_film"), the item
    (``"odd"``/``"even"``, a list index, or None for ``*``) and the field's name."""

    section: str
    item: str | int | None
    name: str


def drag_field(path: str) -> DragField | None:
    """The :class:`DragField` of a study factor's path when its effect is mapped here, else None."""
    parts = path.split(".")
    if parts[0] == "clutches" and len(parts) in (3, 4) and parts[1] in ("odd", "even", "*"):
        item = None if parts[1] == "*" else parts[1]
        if len(parts) == 3 and parts[2] in _CLUTCH_COLUMNS:
            return DragField("clutch", item, parts[2])
        if len(parts) == 4 and parts[2:] == ["cooling", "open_flow_l_min"]:
            return DragField("cooling", item, parts[3])
    if len(parts) == 3 and parts[0] == "bearings" and parts[2] in _BEARING_COLUMNS and (parts[1] == "*" or parts[1].isdigit()):
        return DragField("bearing", None if parts[1] == "*" else int(parts[1]), parts[2])
    if parts == ["gears", parts[1], "synchroniser", "cone_film_gap_mm"] and (parts[1] == "*" or parts[1].isdigit()):
        return DragField("cone_film", None if parts[1] == "*" else int(parts[1]), parts[3])
    return None


def _items(field: DragField, transmission: Transmission) -> list:
    """The clutch sides, bearing indices or gear indices ``field`` sets."""
    if field.section in ("clutch", "cooling"):
        return ["odd", "even"] if field.item is None else [field.item]
    count = len(transmission.bearings) if field.section == "bearing" else len(transmission.gears)
    return list(range(count)) if field.item is None else [field.item] if field.item < count else []


def _section(transmission: Transmission, field: DragField, item):
    if field.section == "clutch":
        return transmission.clutches[item]
    if field.section == "cooling":
        return transmission.clutches[item].cooling
    if field.section == "bearing":
        return transmission.bearings[item]
    return transmission.gears[item].synchroniser


def row_problems(transmission: Transmission, values: dict[str, np.ndarray], rows: np.ndarray) -> np.ndarray:
    """``""`` for each of ``rows`` whose drag-field values ``transmission.with_values`` accepts, else its message.

    ``values`` maps each path (:func:`drag_field`) to the sample values. A value is checked as the
    transmission's validators check it: the field's plausible range (:func:`dctsync._config.checked_value`)
    and, for a clutch, the pack's cross-checks (:meth:`dctsync.clutch_sections.Clutch.geometry_problems`,
    on a copy holding the row's values); the cone gap and the bearing fields have none. A row refused
    there gets its message from ``with_values`` itself, word for word what the slow path says.
    """
    messages = np.full(rows.size, "", dtype=object)
    fields = {path: drag_field(path) for path in values}
    clutch_sides = sorted({side for path, f in fields.items() if f.section == "clutch" for side in _items(f, transmission)})
    infos = {path: type(_section(transmission, f, _items(f, transmission)[0])).model_fields[f.name]
             for path, f in fields.items() if _items(f, transmission)}
    columns = {path: values[path][rows].tolist() for path in values}
    # a pack whose drawn fields are only its clearance: its cross-checks reduce to the clearance's limit
    # (geometry_problems: the band, the grooves and the cooling table are the transmission's, which passed)
    clearance_only = {side for side in clutch_sides if all(f.name == "clearance_mm" for f in fields.values()
                                                           if f.section == "clutch" and side in _items(f, transmission))}
    over_limit = np.zeros(rows.size, dtype=bool)
    for side in clearance_only:
        clutch = transmission.clutches[side]
        path = [path for path, f in fields.items() if f.section == "clutch" and side in _items(f, transmission)][-1]
        limit = MAX_CLEARANCE_PER_BAND_WIDTH * (clutch.outer_radius_mm - clutch.inner_radius_mm)
        over_limit |= ~(np.asarray(values[path][rows], dtype=float) <= limit)  # NaN: refused too
    copied = [side for side in clutch_sides if side not in clearance_only]
    for j in range(rows.size):
        refused = bool(over_limit[j])
        for path, info in infos.items():
            if refused:
                break
            value = columns[path][j]
            if info.annotation is int:  # a count: a whole number (with_values makes it an int), else refused
                if not float(value).is_integer():
                    refused = True
                    break
                value = int(value)
            try:
                checked_value(info, value)
            except ValueError:
                refused = True
        if not refused and copied:
            refused = any(_clutch_copy(transmission, side, fields, columns, j).geometry_problems(f"clutches.{side}")
                          for side in copied)
        if refused:
            try:
                transmission.with_values({path: columns[path][j] for path in values})
            except TransmissionError as error:
                messages[j] = "; ".join(str(error).splitlines())
            else:  # pragma: no cover - a check above stricter than the transmission's
                raise AssertionError(f"row {j}: refused here but accepted by the transmission")
    return messages


def _clutch_copy(transmission: Transmission, side: str, fields: dict, columns: dict, j: int):
    """The clutch ``side`` with row ``j``'s values (unvalidated: what its cross-checks read)."""
    clutch = transmission.clutches[side]
    updates = {f.name: columns[path][j] for path, f in fields.items() if f.section == "clutch" and side in _items(f, transmission)}
    return clutch.model_copy(update=updates) if updates else clutch


def element_overrides(transmission: Transmission, model, temperature_c, values: dict[str, np.ndarray]) -> list:
    """``[(element, column, per-sample values)]``: the drag-table entries the drag fields set, one value per sample.

    ``model`` is a group's :class:`dctsync.reflection.ShiftDragModel` (built on ``transmission``), ``values``
    each path's values for the group's samples, ``temperature_c`` theirs. Each entry is what
    ``build_drag_model(transmission.with_values(row's values), ...)`` puts there.
    """
    temperature = np.asarray(temperature_c, dtype=float)
    n = temperature.size
    fields = {path: drag_field(path) for path in values}
    overrides = []
    side = CLUTCH_OF_SHAFT[transmission.gear(model.target_gear).input_shaft]  # the open pack of the shift
    clutch_rows = [e for e, kind in enumerate(model.kind) if kind == CLUTCH]
    clutch_values = {f.name: np.asarray(values[path], dtype=float) for path, f in fields.items()
                     if f.section == "clutch" and side in _items(f, transmission)}
    if clutch_rows and clutch_values:
        e = clutch_rows[0]
        clutch = transmission.clutches[side]
        for name, v in clutch_values.items():
            column = _CLUTCH_COLUMNS[name]
            if name == "contact_angle_deg":  # math.radians per value, as build_drag_model converts the angle
                v = np.array([math.radians(a) for a in v.tolist()])
            elif name != "n_interfaces":  # a count goes in as it is
                v = v / 1000
            overrides.append((e, column, v))
        geometry = [clutch_values.get(name, np.full(n, float(getattr(clutch, name))))
                    for name in ("clearance_mm", "inner_radius_mm", "outer_radius_mm")]
        if clutch.grooves.pattern == "none":  # smooth plates: the factors do not depend on the geometry
            factors = np.broadcast_to(np.array(clutch.groove_factors(), dtype=float), (n, 3))
        else:
            keys = np.column_stack(geometry)
            distinct, inverse = np.unique(keys, axis=0, return_inverse=True)
            factors = np.array([clutch.grooves.factors(*map(float, key)) for key in distinct],
                               dtype=float)[inverse.reshape(-1)]
        for k, column in enumerate(_GROOVE_COLUMNS):
            overrides.append((e, column, np.ascontiguousarray(factors[:, k])))
    flow_paths = [path for path, f in fields.items() if f.section == "cooling" and side in _items(f, transmission)]
    if clutch_rows and flow_paths:
        cooling = transmission.clutches[side].cooling
        open_flow = np.asarray(values[flow_paths[-1]], dtype=float)  # the last path given wins, as in with_values
        if cooling.temperature_law == "table":  # its factor is a scalar interpolation (flow_factor)
            factor = np.array([cooling.flow_factor(t, transmission.fluid_model) for t in temperature.tolist()])
        else:
            factor = np.broadcast_to(np.asarray(cooling.flow_factor(temperature, transmission.fluid_model), dtype=float), (n,))
        overrides.append((clutch_rows[0], _OPEN_FLOW_COLUMN, open_flow * factor / 60000.0))
    for path, f in fields.items():
        if f.section == "bearing":
            for index in _items(f, transmission):
                name = transmission.bearings[index].name
                if sum(bearing.name == name for bearing in transmission.bearings) > 1:
                    return None  # its drag row is found by name: two bearings of one name are the slow path's
                for e in (e for e, kind in enumerate(model.kind) if kind == BEARING and model.names[e] == name):
                    v = np.asarray(values[path], dtype=float)
                    overrides.append((e, _BEARING_COLUMNS[f.name], v / 1000 if f.name == "pitch_diameter_mm" else v))
        elif f.section == "cone_film":
            for index in _items(f, transmission):
                name = f"cone film G{transmission.gears[index].number}"
                for e in (e for e, kind in enumerate(model.kind) if kind == CONE_FILM and model.names[e] == name):
                    overrides.append((e, _CONE_GAP_COLUMN, np.asarray(values[path], dtype=float) / 1000))
    return overrides


def apply(params: np.ndarray, overrides: list) -> np.ndarray:
    """``params`` (``(n, elements, columns)``) with each override's entries written, in order (in place)."""
    for e, column, v in overrides:
        params[:, e, column] = v
    return params


#: ``{(id of transmission, target, engaged, paths): (transmission, exact)}``: what :func:`verified` found (the
#: transmission kept so that its id is not another's; at most :data:`_MAX_VERIFIED` entries).
_VERIFIED: dict[tuple, tuple] = {}
_MAX_VERIFIED = 256


def verified(transmission: Transmission, model, values: dict[str, np.ndarray], output_speed: np.ndarray,
             temperature_c: np.ndarray, params: np.ndarray) -> bool:
    """Whether the map's element tables ``params`` equal ``build_drag_model`` on ``transmission.with_values`` of
    each sample's values, bit for bit, checked on two samples: the first and the one whose values differ from it in
    the most paths (the first alone may hold the transmission's own values, which a wrong map writes right). The
    verdict is kept per transmission, shift and set of paths in a process only when that second sample differs from
    the first in every path (a layout the map does not know gives False: the slow path)."""
    key = (id(transmission), model.target_gear, model.engaged_gear, tuple(values))
    known = _VERIFIED.get(key)
    if known is not None and known[0] is transmission:
        return known[1]
    columns = list(values.values())
    differ = np.sum([np.asarray(v) != np.asarray(v)[0] for v in columns], axis=0)
    other = int(np.argmax(differ))
    same = True
    for row in dict.fromkeys((0, other)):
        variant = transmission.with_values({path: float(v[row]) for path, v in values.items()})
        exact = build_drag_model(variant, model.target_gear, model.engaged_gear, float(output_speed[row]),
                                 float(temperature_c[row]))
        same = same and (exact.params.shape == params[row].shape and np.array_equal(exact.params, params[row])
                         and np.array_equal(exact.kind, model.kind) and exact.names == model.names)
    if not same or differ[other] == len(columns):
        if len(_VERIFIED) >= _MAX_VERIFIED:
            _VERIFIED.clear()
        _VERIFIED[key] = (transmission, bool(same))
    return same
