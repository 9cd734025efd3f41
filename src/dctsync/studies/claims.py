"""The paper's results as declared claims, and the loop that measures ours against each.

Each :class:`Claim` names one result of Walker & Zhang: where the paper states it, what it states,
the simulations it needs, how ours is measured from them and the rule of "agrees". The comparison
of ``dctsync reproduce`` is :func:`evaluate` over :data:`CLAIMS` for each model variant, and a new
claim is one more entry in :data:`CLAIMS`.

A claim's ``measure`` receives an :class:`~dctsync.studies.evidence.Evidence` (one variant's
transmission, its simulations and, when every adjacent shift was run, the classical table) and returns
a :class:`Measure`: our value as text, the difference, a verdict (``agrees``, ``partly``, ``differs`` or
``context``) and the reason where they differ. A claim with ``calibrated_by`` is a calibration target:
while that parameter's provenance reads ``calibrated: ...`` and our value still meets the target within
``CALIBRATION_TOLERANCE``, its verdict is ``calibrated`` (not a prediction).

``needs`` lists the simulations a claim reads (case keys, see :func:`~dctsync.studies.evidence.case_key`);
:data:`ALL_SHIFTS` means every adjacent shift at 40 °C. The robustness study
(:mod:`dctsync.studies.sensitivity`) re-evaluates every claim whose needs are within its cases on each
perturbed transmission.

The simulations and the measurements taken on them are :mod:`dctsync.studies.evidence`; this module
re-exports its names, as they were here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from dctsync.reflection import COMPONENT_LABELS, COMPONENTS
from dctsync.shift import DESIGN_DRAG, ShiftResult
from dctsync.studies.evidence import (  # noqa: F401  (re-exported: the simulations and measures as they were here)
    BEARING_COMPONENTS,
    CASE_LABELS,
    D0,
    D40,
    D60,
    DM20,
    DOWNSHIFT,
    PAPER_UPSHIFT_START_RPM,
    STUDY_TEMPERATURE_C,
    U40,
    U1300,
    UPSHIFT,
    Case,
    Evidence,
    absolute_shares,
    aid_then_resist,
    aiding_share,
    case_key,
    changes_sign,
    component_means,
    cone_direction,
    engagement_ms,
    is_calibrated,
    kind_of,
    opposing,
    run_cases,
    speed_matching_mean_drag,
    speed_matching_rows,
    synchronised,
    time_mean,
)

#: A calibrated result still meets its target within this relative tolerance [-].
CALIBRATION_TOLERANCE = 0.02
ALL_SHIFTS = "every adjacent shift at 40 °C"
VERDICTS = ("agrees", "partly", "differs", "calibrated", "context")


# ----------------------------------------------------------------------------- claims


@dataclass(frozen=True)
class Measure:
    """Our side of one claim on one variant."""

    ours: str
    verdict: str
    difference: str = "–"
    reason: str = ""
    #: The number a calibration target is checked against (same unit as the claim's ``target``).
    value: float = math.nan



@dataclass(frozen=True)
class Claim:
    """One result the paper states, and how ours is measured against it."""

    #: Short stable name (``"cold_engagement"``).
    id: str
    #: What the paper says, as a row title.
    result: str
    #: Where: section and figure (``"§3, Fig 12"``); empty where the title already says it.
    where: str
    #: The paper's statement or value.
    paper: str
    #: Case keys the measure reads, or :data:`ALL_SHIFTS`.
    needs: tuple | str
    #: The rule of "agrees" (for the documentation and the report).
    rule: str
    measure: Callable[[Evidence], Measure]
    #: Parameter fitted to this result (a calibration target), and the target value.
    calibrated_by: str | None = None
    target: float = math.nan

    @property
    def title(self) -> str:
        return f"{self.result} ({self.where})" if self.where else self.result

    def cases(self, evidence: Evidence) -> list[str]:
        if self.needs == ALL_SHIFTS:
            return [case_key(shift, STUDY_TEMPERATURE_C) for shift in evidence.shifts]
        return list(self.needs)


def verdict_of(claim: Claim, evidence: Evidence) -> Measure:
    """The claim measured on one variant's evidence, with the calibration rule applied."""
    measure = claim.measure(evidence)
    if claim.calibrated_by and is_calibrated(evidence.transmission, claim.calibrated_by):
        if _near(measure.value, claim.target, CALIBRATION_TOLERANCE):
            return Measure(measure.ours, "calibrated", measure.difference,
                           f"calibration target: {CALIBRATED_FIELD_NAMES.get(claim.calibrated_by, claim.calibrated_by)} "
                           "was fitted to it, so it is not a prediction", measure.value)
        return Measure(measure.ours, "differs", measure.difference,
                       f"{claim.calibrated_by} is marked calibrated but no longer meets this target: rerun "
                       "`dctsync calibrate` for this transmission", measure.value)
    return measure


CALIBRATED_FIELD_NAMES = {"actuator.sleeve_force_n": "the sleeve force"}


def _pct(ours, paper) -> str:
    if not (math.isfinite(ours) and math.isfinite(paper)) or paper == 0:
        return "–"
    return f"{ours - paper:+.1f} ms ({(ours - paper) / paper * 100:+.0f} %)"


def _near(ours, paper, tolerance) -> bool:
    return math.isfinite(ours) and abs(ours - paper) <= tolerance * abs(paper)


def _ms(value_ms: float) -> str:
    return f"{value_ms:.1f} ms" if math.isfinite(value_ms) else "not engaged"


def _arrow(shift: str) -> str:
    return shift.replace("-", "→")


def outcome_text(result: ShiftResult) -> str:
    """``engaged, 37.8 ms`` or ``timeout at 500 ms (reason)``."""
    if result.outcome == "engaged":
        return f"engaged, {result.metrics['engagement_time_s'] * 1e3:.1f} ms"
    return f"{result.outcome} at {result.metrics['end_time_s'] * 1e3:.0f} ms ({result.reason})"


# -- 4→3 at 40 °C


def _speed_matching_40(ev: Evidence) -> Measure:
    t = ev[D40].metrics["speed_matching_time_s"] * 1e3
    ok = _near(t, 20.0, 0.15)
    return Measure(_ms(t), "agrees" if ok else "differs", _pct(t, 20.0),
                   "" if ok else "the sleeve force is not given by the paper (spec §5)", t)


def _after_matching_40(ev: Evidence) -> Measure:
    m = ev[D40].metrics
    after = (m["engagement_time_s"] - m["duration_III_s"] - m["duration_I_s"] - m["duration_II_s"]) * 1e3
    verdict = "agrees" if _near(after, 20.0, 0.15) else ("partly" if _near(after, 20.0, 0.35) else "differs")
    return Measure(_ms(after), verdict, _pct(after, 20.0),
                   "" if verdict == "agrees" else "ring and dog-tooth chamfer geometry, travels and sleeve mass are "
                   "assumed (spec §5); the paper's 'approximately 20 ms' is read off a lost figure")


def _engagement_40(ev: Evidence) -> Measure:
    total = engagement_ms(ev[D40])
    ok = _near(total, 40.0, 0.15)
    return Measure(_ms(total), "agrees" if ok else "differs", _pct(total, 40.0), "" if ok else "see the row above")


def _clutch_grows(ev: Evidence) -> Measure:
    matching = speed_matching_rows(ev[D40].trace)
    slip = matching["clutch_slip_rpm"].abs().to_numpy()
    clutch = matching["open_clutch_nm"].abs().to_numpy()
    falls = clutch[-1] < 0.5 * clutch.max()
    return Measure(
        f"|slip| {slip[0]:.0f} → {slip[-1]:.0f} rpm; |open-clutch drag| {clutch[0]:.2f} → peak {clutch.max():.2f} N m "
        f"at {slip[np.argmax(clutch)]:.0f} rpm slip → {clutch[-1]:.2f} N m at synchronism",
        "partly" if falls else "agrees", "drag falls after its peak" if falls else "–",
        "the open-clutch film collapses at high slip (the centrifugal pressure empties the outer gap), so the drag "
        "peaks and falls while the slip still grows" if falls else "")


def _windage_first(ev: Evidence) -> Measure:
    d = ev.down
    means, shares, ranking = d["means"], d["shares"], d["absolute_ranking"]
    first = ranking[0] == "windage"
    listed = ", ".join(f"{COMPONENT_LABELS[name]} {abs(means[name]):.3f}" for name in ranking[:3])
    return Measure(
        f"{COMPONENT_LABELS[ranking[0]]} (|time-mean| in speed matching, N m: {listed})",
        "agrees" if first else "differs",
        f"windage {shares['windage'] * 100:.1f} % vs tooth friction {shares['tooth_friction'] * 100:.1f} % of all drag",
        "" if first else "our mesh carries the full cone torque (ISO/TR 14179, f = 0.05) while the windage of the gears "
        "in an oil mist with Diab's tooth coefficient is small; the paper gives neither its mesh load nor the medium "
        "around its gears (spec §5)")


def _tooth_second(ev: Evidence) -> Measure:
    ranking = ev.down["absolute_ranking"]
    second = ranking[1:2] == ["tooth_friction"]
    return Measure("second" if second else f"rank {ranking.index('tooth_friction') + 1}",
                   "agrees" if second else "differs", "–",
                   "" if second else f"the absolute ranking is {', '.join(COMPONENT_LABELS[n] for n in ranking[:3])}")


def _bearings_negligible(ev: Evidence) -> Measure:
    d = ev.down
    shares, share, absolute = d["shares"], d["bearing_share"], d["absolute_bearing_share"]
    ours = (f"support + idler bearings {absolute * 100:.1f} % of the absolute-mode drag; all bearings "
            f"{share * 100:.1f} % of all drag (inter-shaft {shares['intershaft_bearings'] * 100:.1f} %, "
            f"support {shares['support_bearings'] * 100:.1f} %, idler {shares['idler_bearings'] * 100:.1f} %; |time-mean| "
            "in speed matching)")
    if absolute < 0.05 and share < 0.05:
        verdict, reason = "agrees", ""
    elif absolute < 0.05:
        verdict, reason = "partly", ("under 5 % of the absolute drag, but the inter-shaft needle bearings (relative mode, "
                                     "assumed flooded, turning at the full clutch slip) add more; the paper gives no "
                                     "bearing types, sizes or lubrication (spec §5)")
    else:
        verdict, reason = "differs", ("the paper gives no bearing types, sizes or lubrication (spec §5); ours follow "
                                      "Harris's f0 for needle and ball bearings")
    return Measure(ours, verdict, f"support + idler {'under' if absolute < 0.05 else 'above'} 5 % of the absolute drag",
                   reason)


def _clutch_leads_relative(ev: Evidence) -> Measure:
    d = ev.down
    means = d["means"]
    first = d["largest_relative"] == "open_clutch"
    leader = "" if first else f"{COMPONENT_LABELS[d['largest_relative']]} lead; "
    return Measure(f"{leader}open clutch {abs(means['open_clutch']):.3f} N m vs concentric shafts "
                   f"{abs(means['concentric_shafts']):.4f}, inter-shaft bearings {abs(means['intershaft_bearings']):.3f} N m",
                   "agrees" if first else "differs")


def _largest_elsewhere(largest: dict) -> str:
    others = {shift: name for shift, name in largest.items() if name != "open_clutch"}
    if len(set(others.values())) == 1:
        return f"{COMPONENT_LABELS[next(iter(others.values()))]} in {len(others)} of {len(largest)} shifts"
    return ", ".join(f"{_arrow(shift)} {COMPONENT_LABELS[name]}" for shift, name in others.items())


def _clutch_largest(ev: Evidence) -> Measure:
    d, largest = ev.down, ev.every_shift["largest"]
    overall = d["largest_overall"] == "open_clutch"
    count = sum(1 for name in largest.values() if name == "open_clutch")
    everywhere = count == len(largest)
    return Measure(
        f"4→3: {COMPONENT_LABELS[d['largest_overall']]} ({d['shares'][d['largest_overall']] * 100:.0f} % of all drag); "
        f"largest source in {count} of {len(largest)} adjacent shifts",
        "agrees" if overall and everywhere else ("partly" if overall else "differs"), "–",
        "" if everywhere else "the clutch drag changes sign where the gear crosses the clutch's locked speed, and "
        "its size depends on the slip. Largest source elsewhere: " + _largest_elsewhere(largest))


# -- 3→4


def _upshift_times(key: str) -> Callable[[Evidence], Measure]:
    def measure(ev: Evidence) -> Measure:
        m = ev[key].metrics
        total, match = engagement_ms(ev[key]), m["speed_matching_time_s"] * 1e3
        implied = m["reflected_inertia_kgm2"] * abs(m["speed_matching_slip_rpm"]) * math.pi / 30 / 0.055
        ok = _near(match, 55.0, 0.2) and _near(total, 85.0, 0.2)
        return Measure(f"{_ms(match)} / {_ms(total)}", "agrees" if ok else "differs",
                       f"{_pct(match, 55.0)} / {_pct(total, 85.0)}",
                       "" if ok else f"with the sleeve force calibrated on 4→3 the single cone of 4th gives "
                       f"{m['cone_torque_nm']:.1f} N m; 55 ms for this {abs(m['speed_matching_slip_rpm']):.0f} rpm slip "
                       f"(from {m['initial_target_speed_rpm']:.0f} rpm) would need a net {implied:.1f} N m: the paper's "
                       "printed speeds and times do not fit one sleeve force (spec §6)")
    return measure


def _aids_then_resists(key: str) -> Callable[[Evidence], Measure]:
    def measure(ev: Evidence) -> Measure:
        aiding, history = aid_then_resist(ev[key])
        both = "aids" in history and "resists" in history
        exact = history == "aids → resists"
        return Measure(f"{history or '–'} ({aiding * 100:.0f} % of speed matching aiding)" if history else "–",
                       "agrees" if exact else ("partly" if both else "differs"), "–",
                       "" if exact else "the net drag is the small difference of the clutch drag and the absolute "
                       "drags, so its sign history depends on the start speed and the assumed geometry")
    return measure


def _upshift_slip_greater(ev: Evidence) -> Measure:
    up, down = ev[U40].trace, ev[D40].trace
    up_mean = time_mean(up.assign(s=up["clutch_slip_rpm"].abs()), "s")
    down_mean = time_mean(down.assign(s=down["clutch_slip_rpm"].abs()), "s")
    up_max = speed_matching_rows(up)["clutch_slip_rpm"].abs().max()
    down_max = speed_matching_rows(down)["clutch_slip_rpm"].abs().max()
    ok = up_mean > down_mean
    return Measure(f"time-mean |slip| in speed matching: 3→4 {up_mean:.0f} rpm, 4→3 {down_mean:.0f} rpm "
                   f"(max {up_max:.0f} / {down_max:.0f} rpm)", "agrees" if ok else "differs", "–",
                   "" if ok else "both end at the same slip at synchronism; ours starts the upshift above the sleeve speed")


def _not_synchronised(ev: Evidence, keys) -> Measure | None:
    """A ``differs`` measure naming the shifts of ``keys`` that never synchronise, or None if all do."""
    stalled = [key for key in keys if not synchronised(ev[key])]
    if not stalled:
        return None
    return Measure("; ".join(f"{CASE_LABELS.get(key, key)} never synchronises ({outcome_text(ev[key])})" for key in stalled),
                   "differs", "–", "the drag outweighs the cone torque before synchronism")


def _downshift_matching_shorter(ev: Evidence) -> Measure:
    stalled = _not_synchronised(ev, (D40, U40, U1300))
    if stalled:
        return stalled
    dm, um, upm = ev[D40].metrics, ev[U40].metrics, ev[U1300].metrics
    ratio = dm["speed_matching_time_s"] / um["speed_matching_time_s"]
    return Measure(
        f"{dm['speed_matching_time_s'] * 1e3:.1f} vs {um['speed_matching_time_s'] * 1e3:.1f} ms ({ratio:.2f} ×); "
        f"from 1300 rpm {upm['speed_matching_time_s'] * 1e3:.1f} ms",
        "agrees" if ratio < 0.6 else ("partly" if ratio < 1 else "differs"), "–",
        "" if ratio < 0.6 else f"4→3: {dm['cone_torque_nm']:.1f} N m of cone torque (double cone) on "
        f"{dm['reflected_inertia_kgm2']:.4f} kg m² over {abs(dm['speed_matching_slip_rpm']):.0f} rpm; 3→4: "
        f"{um['cone_torque_nm']:.1f} N m (single cone) on {um['reflected_inertia_kgm2']:.4f} kg m² over "
        f"{abs(um['speed_matching_slip_rpm']):.0f} rpm: the paper's 3→4 is slower than one sleeve force gives (rows above)")


def _unblocking_similar(ev: Evidence) -> Measure:
    stalled = _not_synchronised(ev, (D40, U40))
    if stalled:
        return stalled
    dm, um = ev[D40].metrics, ev[U40].metrics
    down_after = dm["duration_IV_s"] + dm["duration_V_s"] + dm["duration_VI_s"]
    up_after = um["duration_IV_s"] + um["duration_V_s"] + um["duration_VI_s"]
    similar = abs(down_after - up_after) <= 0.3 * max(down_after, up_after)
    return Measure(f"4→3 {down_after * 1e3:.1f} ms, 3→4 {up_after * 1e3:.1f} ms", "agrees" if similar else "differs",
                   f"{(up_after - down_after) * 1e3:+.1f} ms")


# -- temperature


def _under_40_ms(key: str) -> Callable[[Evidence], Measure]:
    def measure(ev: Evidence) -> Measure:
        total = engagement_ms(ev[key])
        ok = total < 40.0
        return Measure(outcome_text(ev[key]), "agrees" if ok else "differs",
                       f"{total - 40.0:+.1f} ms from the bound" if math.isfinite(total) else "–",
                       "" if ok else "the 40 °C time rests on the calibrated speed matching and the assumed dog geometry")
    return measure


def _cold_engagement(ev: Evidence) -> Measure:
    total = engagement_ms(ev[D0])
    ok = _near(total, 70.0, 0.15)
    return Measure(outcome_text(ev[D0]), "agrees" if ok else "differs", _pct(total, 70.0),
                   "" if ok else "a prediction: at 0 °C the open-clutch drag approaches the cone torque, so the time "
                   "depends steeply on the clutch clearance, plate count and sleeve force (see the robustness table)")


def _cold_over_warm(ev: Evidence) -> Measure:
    ratio = engagement_ms(ev[D0]) / engagement_ms(ev[D40])
    ok = ratio >= 1.5
    return Measure(f"{ratio:.2f} ×" if math.isfinite(ratio) else "0 °C does not engage (slower without bound)",
                   "agrees" if ok else "differs")


def _warm_not_slower(ev: Evidence) -> Measure:
    warm, at_40 = engagement_ms(ev[D60]), engagement_ms(ev[D40])
    ok = warm <= at_40 * 1.001
    return Measure(f"{_ms(warm)} vs {_ms(at_40)}", "agrees" if ok else "differs", "–",
                   "" if ok else "the thinner oil at 60 °C lowers the drag; where that drag aids part of the engagement, "
                   "less of it slows it")


def _cold_inflection(ev: Evidence) -> Measure:
    cold = ev[D0]
    matching = speed_matching_rows(cold.trace)
    if len(matching) < 2 or not synchronised(cold):
        return Measure(f"no inflection to compare: the gear never synchronises at 0 °C ({outcome_text(cold)})", "differs",
                       "–", "the open-clutch drag at 0 °C outweighs the cone torque before synchronism")
    t_peak = float(matching["time_s"].to_numpy()[np.argmax(matching["net_drag_nm"].abs().to_numpy())]) * 1e3
    ok = abs(t_peak - 45.0) <= 10.0
    return Measure(f"|net drag| peaks at {t_peak:.0f} ms ({cold.metrics['peak_drag_nm']:.1f} N m) and falls as the "
                   "clutch film collapses", "agrees" if ok else "differs", f"{t_peak - 45.0:+.0f} ms")


def _cold_desynchronises(ev: Evidence) -> Measure:
    cold, warm = ev[D0], ev[D40]
    if not synchronised(cold):
        return Measure(f"the ring never unblocks at 0 °C ({outcome_text(cold)})", "differs", "–",
                       "the gear stalls before synchronism, so there is no engagement to de-synchronise")
    cold_slip = cold.metrics["max_slip_after_unblocking_rpm"]
    warm_slip = warm.metrics["max_slip_after_unblocking_rpm"]
    ok = cold_slip > warm_slip
    return Measure(f"largest slip after unblocking {cold_slip:.0f} rpm at 0 °C vs {warm_slip:.0f} rpm at 40 °C; "
                   f"outcome {cold.outcome}", "agrees" if ok else "differs", "–",
                   "" if ok else "in our model the ring's index torque acts through the cone while it unblocks and "
                   "overshoots the gear at every temperature; the larger cold drag reduces that overshoot instead of "
                   "pulling the gear out of synchronism")


def _cold_drag_higher(ev: Evidence) -> Measure:
    cold, warm = abs(speed_matching_mean_drag(ev[D0])), abs(speed_matching_mean_drag(ev[D40]))
    what, note = "mean |drag| in speed matching", ""
    if not math.isfinite(cold):
        # the 0 °C run stalled when the ring blocked (no phase III to average over): compare the
        # peak |drag| over the speeds speed matching would cover, which the stall check samples
        cold, warm = ev[D0].metrics["peak_drag_nm"], ev[D40].metrics["peak_drag_nm"]
        what, note = "peak |drag| over the speed-matching range", " (the 0 °C run stalls when the ring blocks)"
    ok = cold > 3 * warm
    return Measure(f"{what} {cold:.2f} N m at 0 °C vs {warm:.2f} N m at 40 °C ({cold / warm:.0f} ×){note}",
                   "agrees" if ok else "differs")


def _frozen(ev: Evidence) -> Measure:
    frozen = ev[DM20]
    ours = outcome_text(frozen)
    if frozen.outcome == "no_synchronisation" and frozen.trace is not None and len(speed_matching_rows(frozen.trace)) > 1:
        ours = (f"−20 °C: no synchronisation, not engaged in {frozen.metrics['end_time_s'] * 1e3:.0f} ms (stalls at "
                f"{float(frozen.trace['target_speed_rpm'].iloc[-1]):.0f} rpm)")
    return Measure(ours, "context", "–",
                   "extrapolated viscosity (Vogel fit below the 0 °C table point); shows the failure the paper's "
                   "conclusion anticipates")


# -- every shift (the classical comparison, Figs 3-7)


def _classical_agrees(ev: Evidence) -> Measure:
    c = ev.classical
    time, energy = c["classical_design_time_ratio"], c["classical_design_energy_ratio"]
    agree = bool(time.between(0.8, 1.25).all() and energy.between(0.8, 1.25).all())
    worst = c.loc[(time - 1.0).abs().idxmax()]
    return Measure(f"classical/simulated: time {time.min():.2f}–{time.max():.2f}, energy {energy.min():.2f}–{energy.max():.2f}",
                   "agrees" if agree else "partly", "–",
                   "" if agree else f"worst {_arrow(worst['shift'])} (time ratio {worst['classical_design_time_ratio']:.2f}), "
                   f"whose simulated mean drag is {worst['mean_opposing_nm']:+.2f} N m (positive resisting) instead of the "
                   "assumed +2 N m")


def _classical_over(ev: Evidence) -> Measure:
    c = ev.classical
    time = c["classical_design_time_ratio"]
    over = int((time > 1.0).sum())
    every = over == len(c)
    exceptions = ", ".join(_arrow(s) for s in c.loc[time <= 1.0, "shift"]) or "none"
    return Measure(f"{over} of {len(c)} shifts (exceptions: {exceptions})", "agrees" if every else "partly", "–",
                   "" if every else "where the simulated drag resists by more than the assumed 2 N m the simulation is "
                   "slower than the classical estimate: " + ", ".join(
                       f"{_arrow(r['shift'])} {r['mean_opposing_nm']:+.2f} N m" for _, r in c[time <= 1.0].iterrows()))


def _mean_below_design(ev: Evidence) -> Measure:
    c = ev.classical
    magnitude = c["mean_opposing_nm"].abs()
    below = int((magnitude < DESIGN_DRAG).sum())
    every = below == len(c)
    return Measure(f"|mean drag| below 2 N m in {below} of {len(c)} shifts (largest {magnitude.max():.2f} N m, "
                   f"{_arrow(c.loc[magnitude.idxmax(), 'shift'])})", "agrees" if every else "partly", "–",
                   "" if every else "the large ratios of the lowest gears multiply the reflected drag: " + ", ".join(
                       f"{_arrow(r['shift'])} {r['mean_opposing_nm']:+.2f} N m" for _, r in c[magnitude >= DESIGN_DRAG].iterrows()))


def _peak_above_mean(ev: Evidence) -> Measure:
    c = ev.classical
    ratio = c["peak_drag_nm"] / c["mean_opposing_nm"].abs()
    every = bool((c["peak_drag_nm"] > c["mean_opposing_nm"].abs()).all())
    return Measure(f"peak |drag| exceeds |mean| in {int((ratio > 1).sum())} of {len(c)} shifts (peak/mean "
                   f"{ratio.min():.1f}–{ratio.max():.1f} ×); peak above 2 N m in {int((c['peak_drag_nm'] > DESIGN_DRAG).sum())}",
                   "agrees" if every else "differs")


def _lowest_gears_largest(ev: Evidence) -> Measure:
    peaks = ev.every_shift["peaks"]
    lowest = [s for s in ("1-2", "2-1") if s in peaks]
    others = {s: p for s, p in peaks.items() if s not in lowest}
    if not (lowest and others):
        return Measure("no 1↔2 pair in this transmission", "context")
    best_low = max(lowest, key=lambda s: peaks[s])
    top_other = max(others, key=others.get)
    both = all(peaks[s] > others[top_other] for s in lowest)
    either = peaks[best_low] > others[top_other]
    kind_wise = all(peaks[s] >= max(p for o, p in peaks.items() if kind_of(o) == kind_of(s)) for s in lowest)
    return Measure(
        f"peak |drag|: 2→1 {peaks.get('2-1', math.nan):.2f}, 1→2 {peaks.get('1-2', math.nan):.2f} N m; largest other "
        f"{_arrow(top_other)} {others[top_other]:.2f} N m; "
        f"{'each is the largest of its kind' if kind_wise else 'not each the largest of its kind'}",
        "agrees" if both else ("partly" if either else "differs"), "–",
        "" if both else f"{_arrow(best_low)} is the largest of all; the other shift of the pair is below "
        f"{_arrow(top_other)}: the 1↔2 pair's upshift and downshift see different slips")


def _downshifts_resisted(ev: Evidence) -> Measure:
    opposing_means = ev.every_shift["opposing_means"]
    downs = [s for s in opposing_means if kind_of(s) == "downshift"]
    resisted = [s for s in downs if opposing_means[s] > 0]
    return Measure(f"mean drag resists in {len(resisted)} of {len(downs)} downshifts",
                   "agrees" if len(resisted) == len(downs) else "differs")


def _clutch_always_resists(ev: Evidence) -> Measure:
    clutch = ev.every_shift["clutch_opposing"]
    resists = sum(1 for value in clutch.values() if value > 0)
    every = resists == len(clutch)
    return Measure(f"open-clutch mean resists in {resists} of {len(clutch)} adjacent shifts", "agrees" if every else "partly",
                   "–", "" if every else "where the target gear must cross the clutch's locked speed the clutch drag aids first")


def _printed_start(ev: Evidence) -> Measure:
    return Measure(f"free-wheeling {ev[D40].metrics['initial_target_speed_rpm']:.0f} rpm (used)", "context", "–",
                   "4400 rpm does not fit the other printed numbers under one sleeve force (spec §6); we start from the "
                   "free-wheeling speed the drag balance gives")


_WITHIN_15 = "agrees within ±15 %"

#: Every result of the paper the comparison reports, in the order of the table.
CLAIMS: tuple[Claim, ...] = (
    Claim("speed_matching_40c", "4→3 downshift, 40 °C: speed-matching time", "§3, Fig 8", "≈ 20 ms", (D40,),
          _WITHIN_15, _speed_matching_40, calibrated_by="actuator.sleeve_force_n", target=20.0),
    Claim("unblocking_indexing_40c", "4→3, 40 °C: unblocking and indexing (phases IV–VI)", "", "≈ 20 ms", (D40,),
          "agrees within ±15 %, partly within ±35 %", _after_matching_40),
    Claim("engagement_40c", "4→3, 40 °C: whole engagement", "", "≈ 40 ms (20 + 20)", (D40,), _WITHIN_15, _engagement_40),
    Claim("clutch_drag_grows", "4→3: clutch slip and its drag grow as the gear synchronises", "Fig 8b",
          "slip and drag grow", (D40,), "agrees when the drag at synchronism is at least half its peak, else partly",
          _clutch_grows),
    Claim("windage_first", "4→3: the largest absolute (speed-driven) drag is windage", "Fig 9a", "windage", (D40,),
          "agrees when windage has the largest |time-mean| of the absolute drags", _windage_first),
    Claim("tooth_friction_second", "4→3: tooth friction is the second absolute drag", "Fig 9a", "second", (D40,),
          "agrees when tooth friction ranks second", _tooth_second),
    Claim("bearings_negligible", "4→3: bearings are negligible", "Fig 9a", "insignificant", (D40,),
          "agrees under 5 % of all drag; partly under 5 % of the absolute drag only", _bearings_negligible),
    Claim("clutch_leads_relative", "4→3: the clutch dominates the relative (slip) drags", "Fig 9b", "open clutch", (D40,),
          "agrees when the open clutch has the largest |time-mean| of the relative drags", _clutch_leads_relative),
    Claim("clutch_largest_source", "The multi-plate clutch is the largest source of drag", "§4", "open clutch", ALL_SHIFTS,
          "agrees when it is the largest in 4→3 and in every adjacent shift; partly in 4→3 only", _clutch_largest),
    Claim("upshift_times_free_wheeling", "3→4 upshift, 40 °C, from its free-wheeling speed: speed matching / total",
          "Fig 10", "55 ms / 85 ms", (U40,), "agrees when both are within ±20 %", _upshift_times(U40)),
    Claim("upshift_times_1300rpm", "3→4 upshift, 40 °C, from the paper's 1300 rpm: speed matching / total", "Fig 10",
          "55 ms / 85 ms", (U1300,), "agrees when both are within ±20 %", _upshift_times(U1300)),
    Claim("upshift_aids_then_resists_free_wheeling", "3→4 (free-wheeling start): the drag first aids, then resists "
          "synchronisation", "Fig 11", "aids → resists", (U40,), "agrees on exactly that sign history; partly when both "
          "signs occur", _aids_then_resists(U40)),
    Claim("upshift_aids_then_resists_1300rpm", "3→4 (1300 rpm start): the drag first aids, then resists synchronisation",
          "Fig 11", "aids → resists", (U1300,), "agrees on exactly that sign history; partly when both signs occur",
          _aids_then_resists(U1300)),
    Claim("upshift_slip_greater", "The clutch slip is greater in the 3→4 upshift than in the 4→3 downshift", "§3",
          "upshift > downshift", (U40, D40), "agrees when the time-mean |slip| is greater", _upshift_slip_greater),
    Claim("downshift_matching_shorter", "4→3 speed matching is much shorter than 3→4's", "§3", "20 vs 55 ms (0.36 ×)",
          (D40, U40, U1300), "agrees below 0.6 ×, partly below 1 ×", _downshift_matching_shorter),
    Claim("unblocking_similar", "Unblocking and indexing are similar in the up- and the downshift", "§3", "similar",
          (D40, U40), "agrees when they differ by at most 30 %", _unblocking_similar),
    Claim("under_40ms_at_40c", "4→3 at 40 °C: engaged in under 40 ms", "Fig 12", "< 40 ms", (D40,), "agrees below 40 ms",
          _under_40_ms(D40)),
    Claim("under_40ms_at_60c", "4→3 at 60 °C: engaged in under 40 ms", "Fig 12", "< 40 ms", (D60,), "agrees below 40 ms",
          _under_40_ms(D60)),
    Claim("cold_engagement", "4→3 at 0 °C, from the 40 °C start speed: engagement ≈ 70 ms", "Fig 12", "≈ 70 ms", (D0,),
          _WITHIN_15, _cold_engagement),
    Claim("cold_over_warm", "0 °C engagement against 40 °C", "Fig 12", "≈ 70 / < 40 ms (> 1.75 ×)", (D0, D40),
          "agrees at 1.5 × or more (a stall counts as slower)", _cold_over_warm),
    Claim("warm_not_slower", "60 °C is not slower than 40 °C", "Fig 12", "both < 40 ms", (D60, D40),
          "agrees when 60 °C engages no later than 40 °C (0.1 %)", _warm_not_slower),
    Claim("cold_inflection", "0 °C: the drag shows an inflection at about 45 ms", "§3", "≈ 45 ms", (D0,),
          "agrees when |net drag| peaks within ±10 ms of 45 ms", _cold_inflection),
    Claim("cold_desynchronises", "0 °C: de-synchronisation late in the engagement", "§3, §6",
          "de-synchronises after speed matching", (D0, D40),
          "agrees when the largest slip after unblocking is larger at 0 °C than at 40 °C", _cold_desynchronises),
    Claim("cold_drag_higher", "Drag is much higher at low temperature", "§4", "significantly higher", (D0, D40),
          "agrees above 3 × the 40 °C mean |drag|", _cold_drag_higher),
    Claim("cold_start", "Cold start at −20 °C (beyond the paper; §4: failure becomes likely at low temperature)", "",
          "not simulated (0, 40, 60 °C only)", (DM20,), "context", _frozen),
    Claim("classical_agrees", "The classical estimate (2 N m) agrees with the simulated times and energies", "Figs 3–4",
          "very reasonable agreement", ALL_SHIFTS, "agrees when every ratio is within 0.8–1.25, else partly",
          _classical_agrees),
    Claim("classical_over", "Simulated times are below the classical (2 N m) ones", "§3: 'consistently underestimate'",
          "every shift", ALL_SHIFTS, "agrees in every shift, else partly", _classical_over),
    Claim("mean_below_design", "Opposing drag sources reduce the net mean drag below the assumption", "Fig 5",
          "mean below 2 N m", ALL_SHIFTS, "agrees in every shift, else partly", _mean_below_design),
    Claim("peak_above_mean", "The classical method under-estimates peak drag", "Fig 5, §4", "peak > mean", ALL_SHIFTS,
          "agrees when the peak exceeds the mean in every shift", _peak_above_mean),
    Claim("lowest_gears_largest", "The lowest gears see the largest reflected drag", "Figs 6–7", "1↔2 largest", ALL_SHIFTS,
          "agrees when both 1↔2 shifts exceed every other; partly when one does", _lowest_gears_largest),
    Claim("downshifts_resisted", "Drag resists downshifts", "§2.4", "every downshift", ALL_SHIFTS,
          "agrees when the mean drag resists in every downshift", _downshifts_resisted),
    Claim("clutch_always_resists", "The clutch drag always resists synchronisation in a DCT", "§4", "always", ALL_SHIFTS,
          "agrees in every adjacent shift, else partly", _clutch_always_resists),
    Claim("printed_start_4400rpm", "4→3 printed starting speed 4400 rpm", "§3", "4400 rpm", (D40,), "context",
          _printed_start),
)


def evaluate(claims, evidence: Evidence) -> dict:
    """Every claim measured on one variant: ``{claim id: Measure}``."""
    return {claim.id: verdict_of(claim, evidence) for claim in claims}


def evaluable(claim: Claim, cases) -> bool:
    """Whether the claim reads only simulations among ``cases``."""
    return claim.needs != ALL_SHIFTS and set(claim.needs) <= set(cases)


def variant_change_explanation(claim: Claim, by_variant: dict) -> str:
    """Why a claim's verdict differs between variants: the drag that differs most between them.

    ``by_variant`` maps each variant to its :class:`Evidence`. Over the claim's cases (every adjacent
    shift for a claim about all of them), the case and component whose |time-mean| over speed
    matching differs most between the variants.
    """
    paper, corrected = by_variant["paper"], by_variant["corrected"]
    best = None
    for key in claim.cases(paper):
        if paper[key].trace is None or corrected[key].trace is None:
            continue
        a, b = paper.means(key), corrected.means(key)
        for name in COMPONENTS:
            if math.isfinite(a[name]) and math.isfinite(b[name]):
                gap = abs(abs(a[name]) - abs(b[name]))
                if best is None or gap > best[0]:
                    best = (gap, key, name, abs(a[name]), abs(b[name]))
    if best is None:
        return ""
    _, key, name, a, b = best
    label = CASE_LABELS.get(key) or f"{_arrow(key.split(' @')[0])} at {key.split(' @')[1]} °C"
    return (f"the variants differ most in the {COMPONENT_LABELS[name]} drag of the {label}: {a:.2f} N m (paper) "
            f"against {b:.2f} N m (corrected), |time-mean| over speed matching (docs/models.md, model variants)")
