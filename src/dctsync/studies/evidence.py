"""The simulations the paper's claims read, and what is measured on them.

A :class:`Case` is one simulation of the study, named by :func:`case_key` (``"4-3 @40"``, the keys
:data:`D40`, :data:`U1300`, ...); :func:`run_cases` runs a list of them on one transmission.
:class:`Evidence` holds one variant's results as the claims (:mod:`dctsync.studies.claims`) read them,
with the findings several claims share: the 4→3 downshift's drag at 40 °C and every adjacent shift's.
The functions in between each take one measurement of a result or of its trace (time-means, shares,
signs, the engagement time); the figures (:mod:`dctsync.studies.figures`) and the report use them too.

Time-means of drag are taken over speed matching (phase III) by the trapezoidal rule on the
recorded trace, whose samples are the integrator's steps (not evenly spaced).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pandas as pd

from dctsync.reflection import ABSOLUTE_COMPONENTS, COMPONENTS, RELATIVE_COMPONENTS
from dctsync.shift import ShiftResult, simulate_shift
from dctsync.transmission import Transmission

STUDY_TEMPERATURE_C = 40.0
DOWNSHIFT = "4-3"
UPSHIFT = "3-4"
#: The paper's printed start of 4th gear in the 3→4 upshift (§3, Fig 10) [rpm].
PAPER_UPSHIFT_START_RPM = 1300.0
BEARING_COMPONENTS = ("support_bearings", "idler_bearings", "intershaft_bearings")


def case_key(shift: str, temperature_c: float, start_rpm: float | None = None) -> str:
    """Key of one simulation of the study: ``"4-3 @40"``, ``"3-4 @40 from 1300 rpm"``."""
    key = f"{shift} @{temperature_c:g}"
    return key if start_rpm is None else f"{key} from {start_rpm:g} rpm"


D40, D0, D60, DM20 = (case_key(DOWNSHIFT, t) for t in (40.0, 0.0, 60.0, -20.0))
U40 = case_key(UPSHIFT, 40.0)
U1300 = case_key(UPSHIFT, 40.0, PAPER_UPSHIFT_START_RPM)
CASE_LABELS = {D40: "4→3 at 40 °C", D0: "4→3 at 0 °C", D60: "4→3 at 60 °C", DM20: "4→3 at −20 °C",
               U40: "3→4 at 40 °C", U1300: "3→4 at 40 °C from 1300 rpm"}


# ----------------------------------------------------------------------------- the simulations


@dataclass
class Case:
    """One simulation the claims read."""

    key: str
    shift: str
    temperature_c: float
    initial_target_speed_rpm: float | None = None
    label: str = ""
    #: Key of an earlier case whose starting speed this one reuses (None: own free-wheeling speed).
    start_from: str | None = None


def run_cases(transmission: Transmission, cases, sleeve_speed_rpm: float = 1500.0, on_case=None) -> dict:
    """``{case key: ShiftResult}`` of every case in order (compiled engine, traces kept).

    A case with ``start_from`` starts from that earlier case's initial target speed. ``on_case`` is
    called with each case before it runs (for a progress bar).
    """
    results = {}
    for case in cases:
        if on_case is not None:
            on_case(case)
        start = case.initial_target_speed_rpm
        if case.start_from is not None:
            start = results[case.start_from].metrics["initial_target_speed_rpm"]
        results[case.key] = simulate_shift(transmission, case.shift, case.temperature_c, sleeve_speed_rpm,
                                           initial_target_speed_rpm=start)
    return results


# ----------------------------------------------------------------------------- measures on a trace


def speed_matching_rows(trace: pd.DataFrame) -> pd.DataFrame:
    """The rows of phase III (speed matching) of a trace."""
    return trace[trace["phase"] == "III"]


def time_mean(trace: pd.DataFrame, column: str, phase: str = "III") -> float:
    """Time-mean of ``column`` over ``phase`` by the trapezoidal rule (NaN if it lasts no time)."""
    rows = trace[trace["phase"] == phase]
    if len(rows) < 2:
        return math.nan
    t = rows["time_s"].to_numpy()
    span = t[-1] - t[0]
    if span <= 0.0:
        return math.nan
    return float(np.trapezoid(rows[column].to_numpy(), t) / span)


def component_means(result: ShiftResult, phase: str = "III") -> dict:
    """Time-mean torque of every drag component (and mode, and net) over ``phase`` [N m]."""
    names = list(COMPONENTS) + ["absolute", "relative", "net_drag"]
    return {name: time_mean(result.trace, f"{name}_nm", phase) for name in names}


def absolute_shares(means: dict, components=COMPONENTS) -> dict:
    """Each component's share of the summed |time-mean| of ``components`` [-]."""
    total = sum(abs(means[name]) for name in components)
    return {name: (abs(means[name]) / total if total > 0 else math.nan) for name in components}


def cone_direction(result: ShiftResult) -> float:
    """+1 when the cone accelerates the target gear during speed matching, −1 when it brakes it."""
    return -1.0 if result.metrics["speed_matching_slip_rpm"] > 0 else 1.0


def opposing(result: ShiftResult, torque):
    """A drag at the idler re-signed so that positive resists synchronisation [N m]."""
    return -cone_direction(result) * np.asarray(torque)


def kind_of(shift: str) -> str:
    engaged, target = (int(part) for part in shift.split("-"))
    return "upshift" if target > engaged else "downshift"


def engagement_ms(result: ShiftResult) -> float:
    """Engagement time [ms]; infinite when the shift did not engage."""
    return result.metrics["engagement_time_s"] * 1e3 if result.outcome == "engaged" else math.inf


def synchronised(result: ShiftResult) -> bool:
    """Whether speed matching ended (the ring unblocked): phase IV was entered."""
    return any(event["phase"] == "IV" for event in result.events)


def speed_matching_mean_drag(result: ShiftResult) -> float:
    """Time-mean net drag over speed matching [N m]; for a shift that stalls, over the phase III it spent."""
    mean = result.metrics["mean_drag_nm"]
    if math.isfinite(mean) or result.trace is None:
        return mean
    return time_mean(result.trace, "net_drag_nm")


def changes_sign(result: ShiftResult) -> bool:
    """Whether the net drag changes sign (beyond 2 % of its largest magnitude) during speed matching."""
    rows = speed_matching_rows(result.trace)
    if len(rows) < 2:
        return False
    drag = rows["net_drag_nm"].to_numpy()
    significant = drag[np.abs(drag) > 0.02 * np.max(np.abs(drag))]
    return bool(significant.size and significant.min() < 0.0 < significant.max())


def aiding_share(t, resist) -> float:
    """Share of ``[t[0], t[-1]]`` over which the drag aids synchronisation (``resist < 0``) [-].

    ``resist`` [N m] is taken linear between the rows at times ``t`` [s] (the trace's own
    interpolation): an interval whose ends differ in sign aids from its aiding end to the zero
    crossing inside it, so the share does not depend on how finely the trace is sampled where the sign
    changes. An exact zero neither aids nor resists. NaN when the rows span no time.
    """
    t, resist = np.asarray(t, dtype=float), np.asarray(resist, dtype=float)
    if not t[-1] > t[0]:  # no time to share out (NaN: does not apply)
        return math.nan
    start, end = resist[:-1], resist[1:]
    share = np.where((start < 0.0) & (end < 0.0), 1.0, 0.0)  # of each interval
    rising = (start < 0.0) & (end >= 0.0)  # aids until the crossing
    falling = (start >= 0.0) & (end < 0.0)  # aids from the crossing
    share[rising] = start[rising] / (start[rising] - end[rising])
    share[falling] = end[falling] / (end[falling] - start[falling])
    return float(np.sum(np.diff(t) * share) / (t[-1] - t[0]))


def aid_then_resist(result: ShiftResult):
    """Sign history of the drag in speed matching: fraction of the time aiding, and the history text."""
    rows = speed_matching_rows(result.trace)
    if len(rows) < 2:
        return math.nan, ""
    resist = opposing(result, rows["net_drag_nm"].to_numpy())
    aiding = aiding_share(rows["time_s"].to_numpy(), resist)
    significant = np.abs(resist) > 0.02 * np.max(np.abs(resist))
    signs = np.where(resist[significant] < 0.0, "aids", "resists")
    changes = [signs[0]] + [s for previous, s in zip(signs[:-1], signs[1:]) if s != previous] if signs.size else []
    return aiding, " → ".join(changes)


def is_calibrated(transmission: Transmission, path: str) -> bool:
    """Whether the provenance of ``path`` says it was calibrated against one of the paper's results."""
    return transmission.provenance_of(path).strip().lower().startswith("calibrated")


# ----------------------------------------------------------------------------- one variant's evidence


@dataclass
class Evidence:
    """One variant's simulations, as the claims read them."""

    transmission: Transmission
    results: dict
    classical: pd.DataFrame | None = None
    _means: dict = field(default_factory=dict, repr=False)

    def __getitem__(self, key: str) -> ShiftResult:
        return self.results[key]

    def means(self, key: str) -> dict:
        """Time-means over speed matching of every component of case ``key`` (cached) [N m]."""
        if key not in self._means:
            self._means[key] = component_means(self.results[key])
        return self._means[key]

    @cached_property
    def shifts(self) -> list[str]:
        return self.transmission.adjacent_shifts()

    @cached_property
    def down(self) -> dict:
        """The 4→3 downshift's drag findings at 40 °C (Fig 9)."""
        means = self.means(D40)
        absolute = {name: means[name] for name in ABSOLUTE_COMPONENTS}
        relative = {name: means[name] for name in RELATIVE_COMPONENTS}
        shares = absolute_shares(means)
        return {
            "means": means, "shares": shares,
            "bearing_share": sum(shares[name] for name in BEARING_COMPONENTS),
            "absolute_bearing_share": sum(absolute_shares(means, ABSOLUTE_COMPONENTS)[name]
                                          for name in BEARING_COMPONENTS if name in ABSOLUTE_COMPONENTS),
            "absolute_ranking": sorted(absolute, key=lambda name: -abs(absolute[name])),
            "largest_relative": max(relative, key=lambda name: abs(relative[name])),
            "largest_overall": max(COMPONENTS, key=lambda name: abs(means[name])),
        }

    @cached_property
    def every_shift(self) -> dict:
        """Per adjacent shift at 40 °C: peak, mean, opposing mean, clutch opposing mean, largest component."""
        results = {shift: self.results[case_key(shift, STUDY_TEMPERATURE_C)] for shift in self.shifts}
        means = {shift: self.means(case_key(shift, STUDY_TEMPERATURE_C)) for shift in self.shifts}
        return {
            "peaks": {shift: result.metrics["peak_drag_nm"] for shift, result in results.items()},
            "opposing_means": {shift: float(opposing(result, result.metrics["mean_drag_nm"])) for shift, result in results.items()},
            "clutch_opposing": {shift: float(opposing(results[shift], means[shift]["open_clutch"])) for shift in self.shifts},
            "largest": {shift: max(COMPONENTS, key=lambda name: abs(means[shift][name])) for shift in self.shifts},
        }
