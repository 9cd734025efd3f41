"""The unit a column name carries (docs/outputs.md "Units at every edge").

Every numeric column of a data file or table names its unit as a suffix (``time_s``,
``net_drag_nm``); a dimensionless quantity either ends in one of :data:`DIMENSIONLESS_SUFFIXES`
or is one of :data:`DIMENSIONLESS_NAMES`, and a table header for people writes ``[-]``.
"""

from __future__ import annotations

import functools
import re

#: Name suffix -> unit, longest first where one ends another (``_j_mm2`` before ``_mm2``).
UNIT_SUFFIXES = {
    "_n_s_m": "N s/m", "_n_s": "N s", "_m_s": "m/s", "_kmh": "km/h", "_kg": "kg",
    "_j_mm2": "J/mm²", "_w_mm2": "W/mm²", "_kg_m3": "kg/m³", "_m2_s": "m²/s", "_pa_s": "Pa s", "_l_min": "L/min",
    "_n_m": "N/m", "_kgm2": "kg m²", "_mm2": "mm²", "_rpm": "rpm", "_rad_s": "rad/s", "_deg": "°", "_ms": "ms",
    "_mm": "mm", "_nm": "N m", "_c": "°C", "_k": "K", "_s": "s", "_j": "J", "_n": "N", "_w": "W", "_m": "m",
    "_pct": "%",
}
#: Suffixes of dimensionless quantities: ratios, fractions, probabilities and their bounds, counts.
DIMENSIONLESS_SUFFIXES = ("_ratio", "_fraction", "_count", "_runs", "_index", "_margin", "_probability", "_friction",
                          "_coefficient", "_share", "_low", "_high", "_conf")
#: Whole names of dimensionless columns (probabilities ``p_*`` and Sobol indices ``S1``/``ST``
#: are matched by :data:`DIMENSIONLESS_PATTERN`).
DIMENSIONLESS_NAMES = frozenset({
    "sample", "runs", "count", "engaged_runs", "extrapolated_runs", "spearman", "src", "dog_alignment",
    "speed_matching_progress", "progress", "ratio", "failed", "final_phase_number", "reason_code", "n_runs",
    "blocking_margin", "shift_index", "apex_crossings",
    "n_cones",
})
#: Columns of tables with one perturbed parameter per row (sensitivity.csv): their unit is the unit
#: named by that row's ``factor`` field path (``clutches.*.clearance_mm``: mm).
ROW_UNIT_NAMES = frozenset({"value", "nominal_value"})
#: Statistics of a quantity keep its unit: ``engagement_time_s_p95`` is in s.
STATISTIC = re.compile(r"(?<!_l)_(p\d+|mean|median|std|min|max)$")  # not the "min" of a flow in l_min
DIMENSIONLESS_PATTERN = re.compile(r"^(p_\w+|S1(_conf)?|ST(_conf)?|delta(_conf)?|rank_\w+)$")


@functools.lru_cache(maxsize=4096)  # a sizing asks for the same few dozen names thousands of times
def unit_of(name: str) -> str | None:
    """The unit ``name`` declares: ``"rpm"`` for ``target_speed_rpm`` (and for a statistic of it,
    ``target_speed_rpm_p95``), ``"-"`` for a dimensionless name, None when it declares none."""
    lowered = STATISTIC.sub("", name.lower())
    if lowered in ROW_UNIT_NAMES:
        return "unit of the row's factor"
    if lowered in DIMENSIONLESS_NAMES or DIMENSIONLESS_PATTERN.match(name) or lowered.endswith(DIMENSIONLESS_SUFFIXES):
        return "-"
    for suffix, unit in UNIT_SUFFIXES.items():
        if lowered.endswith(suffix):
            return unit
    return None


def with_units(frame):
    """``frame`` with ``attrs["units"]``: each numeric column's :func:`unit_of` (None where its name
    declares none; boolean flags are not quantities and are left out). Returns the same frame."""
    from pandas.api import types

    # by the columns' dtypes, not frame[column]: a Series per column made this a quarter of a sizing's time
    frame.attrs["units"] = {column: unit_of(column) for column, dtype in frame.dtypes.items()
                            if types.is_numeric_dtype(dtype) and not types.is_bool_dtype(dtype)}
    return frame
