"""The metrics of an engagement: one row per run from the engine's records, the classical estimate beside them.

:func:`metrics_table` (and the compiled ``_metrics_rows``/``_engagement_row`` it and :func:`dctsync.shift.simulate_shift`
use) turn the engine's per-phase records into :data:`METRIC_NAMES`: times, the friction work and power, the mean and peak
drag over speed matching, the dog contact, and Socin & Walters' classical time and energy (:func:`socin_walters`).

The compiled rows stay in one module: ``_metrics_rows`` calls ``_metrics_row``, which calls ``_socin_walters_kernel``,
once per run of a batch; numba inlines and caches them together (``cache=True`` does not see edits in callees of
other modules).
"""

from __future__ import annotations

import math
import operator

import numba
import numpy as np

from dctsync import _validation as check
from dctsync import cone_friction as law
from dctsync import thermal
from dctsync._text import NOT_APPLICABLE  # noqa: F401  (where the report finds it beside undefined_reason)
from dctsync.engine import model as hybrid
from dctsync.reflection import (
    RPM,
)

#: Drag that design handbooks assume when nothing better is known (Lechner & Naunheimer) [N m].
DESIGN_DRAG = 2.0


#: Speed matching shorter than this [s] (the gear started synchronous) has no meaningful mean
#: drag or power: NaN in both integrators, whose roundoff leaves 0 or ~1e-12 s.
MIN_MATCHING_TIME = 1e-9


def socin_walters(inertia, speed_change, cone_torque_value, drag_aiding, variant="corrected"):
    """Classical speed-matching time and cone energy with constant torques (paper eqs 21–23).

    ``t_s = I |dw| / (T_C + T_D)`` and ``W = I dw² / 2 - T_D |dw| t_s / 2`` where ``T_D`` is signed
    positive when the drag aids synchronisation. The printed eq 23 drops the ½: under constant
    deceleration the slip angle is ``|dw| t_s / 2``; ``variant="paper"`` keeps eq 23 as printed,
    ``W = I dw² / 2 - T_D |dw| t_s``.

    Parameters
    ----------
    inertia : float
        Reflected inertia [kg m²].
    speed_change : array_like
        Slip to remove [rad/s].
    cone_torque_value : float
        Cone torque [N m].
    drag_aiding : array_like
        Drag [N m], positive when it helps the cone.
    variant : {"corrected", "paper"}
        Slip angle of the drag energy: ½ |dw| t_s, or |dw| t_s as printed (eq 23).

    Returns
    -------
    tuple
        (time [s], energy [J]); NaN where the cone cannot win (``T_C + T_D <= 0``). The arguments are
        checked like every public function's (inertia above 0, cone torque at least 0, all finite).
    """
    if variant not in ("corrected", "paper"):
        raise ValueError(f"variant = {check.echo(variant)}: must be 'corrected' or 'paper'")
    checked = (check.positive("inertia", inertia), check.finite("speed_change", speed_change),
               check.non_negative("cone_torque_value", cone_torque_value), check.finite("drag_aiding", drag_aiding))
    inertia_b, dw, cone, drag = np.broadcast_arrays(*checked)
    time, energy = _socin_walters_over(inertia_b.ravel(), dw.ravel(), cone.ravel(), drag.ravel(), variant == "paper")
    # NaN where the cone cannot win is the answer; an infinite time or energy is an overflow
    check.no_overflow(time, inertia, speed_change, cone_torque_value, drag_aiding,
                      overflowed=np.isinf(time) | np.isinf(energy) | (np.isnan(energy) & ~np.isnan(time)))
    return time.reshape(dw.shape), energy.reshape(dw.shape)


@numba.njit(cache=True, error_model="numpy")
def _socin_walters_kernel(inertia, speed_change, cone_torque_value, drag_aiding, paper):
    """(time [s], energy [J]) of :func:`socin_walters` for floats; ``paper``: eq 23 as printed."""
    dw = abs(speed_change)
    net = cone_torque_value + drag_aiding
    time = inertia * dw / net if net > 0.0 else np.nan
    slip_angle = dw * time if paper else 0.5 * dw * time
    return time, 0.5 * inertia * (dw * dw) - drag_aiding * slip_angle


@numba.njit(cache=True)
def _socin_walters_over(inertia, speed_change, cone_torque_value, drag_aiding, paper):
    time = np.empty(inertia.shape[0])
    energy = np.empty(inertia.shape[0])
    for i in range(inertia.shape[0]):
        time[i], energy[i] = _socin_walters_kernel(inertia[i], speed_change[i], cone_torque_value[i], drag_aiding[i],
                                                   paper)
    return time, energy


#: (label, name) of the phases whose entry times C holds, from phase 1 on (:func:`_events`).
_EVENT_PHASES = tuple((hybrid.PHASE_LABELS[phase], hybrid.PHASE_NAMES[phase]) for phase in range(1, 8))


def _events(C):
    entered = C[hybrid.C_ENTRY_TIME + 1:hybrid.C_ENTRY_TIME + 8].tolist()
    events = [{"phase": label, "name": name, "time_s": time} for (label, name), time in zip(_EVENT_PHASES, entered)
              if time >= 0.0]
    events.sort(key=_event_time)
    events.append({"phase": "end", "name": "end", "time_s": float(C[hybrid.C_END_TIME])})
    return events


_event_time = operator.itemgetter("time_s")


def _metrics(row):
    """:attr:`ShiftResult.metrics` from a row of :func:`_engagement_row`: :data:`METRIC_NAMES`, the thermal ones, the flag."""
    metrics = _METRICS_TEMPLATE.copy()  # the keys in order, presized: cheaper than a dict built from nothing
    metrics.update(zip(_ROW_NAMES, row.tolist()))
    metrics["thermal_limit_exceeded"] = metrics["thermal_margin"] < 0.0
    return metrics


#: The metrics of the compiled row (:func:`metrics_table`), in its order; :attr:`ShiftResult.metrics`
#: holds them, then :data:`dctsync.thermal.THERMAL_METRIC_NAMES` and ``THERMAL_FLAG_NAMES``.
METRIC_NAMES = (
    "initial_target_speed_rpm", "sleeve_speed_rpm", "engine_speed_rpm", "sleeve_force_n", "cone_torque_nm",
    "index_torque_nm", "dog_index_torque_nm", "reflected_inertia_kgm2",
    "duration_I_s", "duration_II_s", "duration_III_s", "duration_IV_s", "duration_V_s", "duration_VI_s",
    "speed_matching_slip_rpm", "speed_matching_time_s", "engagement_time_s", "end_time_s",
    "cone_friction_work_j", "specific_friction_work_j_mm2", "mean_friction_power_w_mm2",
    "peak_friction_power_w_mm2", "cone_area_mm2", "mean_drag_nm", "peak_drag_nm", "drag_work_sleeve_frame_j",
    "max_slip_after_unblocking_rpm", "slip_at_dog_contact_rpm", "slip_at_lock_rpm",
    "dog_landing_impact_energy_j", "dog_lock_impact_energy_j",
    "classical_design_time_s", "classical_design_energy_j", "classical_mean_drag_time_s",
    "classical_mean_drag_energy_j", "classical_design_time_ratio", "classical_mean_drag_time_ratio",
    "classical_design_energy_ratio", "classical_mean_drag_energy_ratio",
    "engine_speed_after_shift_rpm", "ring_impact_energy_j", "synchronising_force_n", "dog_peak_contact_force_n",
    "second_bump_ratio", "dog_contact_impulse_n_s", "dog_speed_kick_rpm", "dog_contact_count", "dog_bounce_count",
    "ring_peak_contact_force_n", "first_bump_ratio", "ring_bounce_count",
)


#: Metrics of the dog-chamfer contact (phase VI): undefined when the teeth passed through the gap window.
DOG_CONTACT_METRICS = ("dog_peak_contact_force_n", "second_bump_ratio", "dog_contact_impulse_n_s", "dog_speed_kick_rpm")
#: Columns of the metrics rows that the thermal limits and the engagement row read.
_WORK, _SPECIFIC_WORK, _MEAN_POWER, _PEAK_POWER, _MATCHING = (METRIC_NAMES.index(name) for name in (
    "cone_friction_work_j", "specific_friction_work_j_mm2", "mean_friction_power_w_mm2", "peak_friction_power_w_mm2",
    "speed_matching_time_s"))


def metrics_table(model, area_mm2: float, P: np.ndarray, C: np.ndarray, y: np.ndarray,
                  outcome: np.ndarray) -> dict[str, np.ndarray]:
    """Every metric of :data:`METRIC_NAMES` for rows of engagements, one array per name.

    ``P``, ``C`` and ``y`` hold one engagement per row (parameters, final context and final state
    of :func:`dctsync.engine.compiled.simulate`), the sweeps' many. Each row is computed by one
    compiled function (:func:`_metrics_row`), so one engagement costs microseconds, not the ~100
    numpy calls of a vectorised table; :func:`simulate_shift` calls it with the thermal row in one
    compiled call (:func:`_engagement_row`).
    """
    table = _metrics_rows(np.ascontiguousarray(P, dtype=float), np.ascontiguousarray(C, dtype=float),
                          np.ascontiguousarray(y, dtype=float), np.ascontiguousarray(outcome, dtype=np.int64), float(area_mm2), float(model.engine_speed),
                          model.variant == "paper", float(model.target_ratio))
    return {name: table[:, k] for k, name in enumerate(METRIC_NAMES)}


#: Phases of each reported duration (the engagement travel counts in VI).
_DURATION_MEMBERS = ((1, 0), (2, 0), (3, 0), (4, 0), (5, 0), (6, 7))


@numba.njit(cache=True)
def _metrics_rows(P, C, y, outcome, area_mm2, engine_speed, paper, target_ratio):
    out = np.empty((P.shape[0], len(METRIC_NAMES)))
    for i in range(P.shape[0]):
        _metrics_row(P, C, y, i, outcome[i], area_mm2, engine_speed, paper, target_ratio, out)
    return out


@numba.njit(cache=True)
def _blocking_friction_ratio(P, C, y, i):
    """A friction law's ``mu / cone_friction`` [-] where the ring blocks: at III's entry, the slip and force of that
    moment and the case's oil (the state of the engine's eq 16 check); without a III, at the run's end (where a
    ``no_blocking`` run's ring failed to block)."""
    slip = C[i, hybrid.C_SLIP_MATCH_START]
    t = C[i, hybrid.C_ENTRY_TIME + hybrid.SPEED_MATCHING]
    if not np.isfinite(slip):
        slip = y[i, hybrid.OMEGA] - P[i, hybrid.P_SLEEVE_SPEED]
        t = C[i, hybrid.C_END_TIME]
    return hybrid.friction_ratio(slip, hybrid.force_fraction(t, P[i]), P[i])


@numba.njit(cache=True, error_model="numpy")
def _metrics_row(P, C, y, i, outcome, area_mm2, engine_speed, paper, target_ratio, out):
    """Row ``i`` of :func:`metrics_table`, columns in the order of :data:`METRIC_NAMES`."""
    nan = np.nan
    end = C[i, hybrid.C_END_TIME]
    durations = np.zeros(6)
    for label in range(6):
        first = np.inf
        stop = nan
        for p in _DURATION_MEMBERS[label]:
            if p == 0 or C[i, hybrid.C_ENTRY_TIME + p] < 0.0:
                continue
            first = min(first, C[i, hybrid.C_ENTRY_TIME + p])
            later = end  # the next phase entered after p (the last entered member's)
            for q in range(p + 1, 8):
                entered = C[i, hybrid.C_ENTRY_TIME + q]
                if entered >= 0.0 and entered < later:
                    later = entered
            stop = later
        durations[label] = stop - first if np.isfinite(first) else 0.0
    reason = C[i, hybrid.C_REASON]
    matched = C[i, hybrid.C_ENTRY_TIME + hybrid.UNBLOCKING] >= 0.0 or reason == 2 or reason == 3
    t_match = durations[2] if matched else nan
    inertia = P[i, hybrid.P_INERTIA]
    cone = P[i, hybrid.P_CONE]
    if P[i, hybrid.P_MU_FIRST + law.LAW] != law.CONSTANT_LAW:  # the constant law's torque untouched, bit for bit
        cone = cone * _blocking_friction_ratio(P, C, y, i)
    slip0 = C[i, hybrid.C_SLIP_MATCH_START]
    has_slip = np.isfinite(slip0)
    direction = C[i, hybrid.C_CONE_DIRECTION] if has_slip else nan
    work = y[i, hybrid.WORK]
    positive_match = matched and t_match > MIN_MATCHING_TIME
    mean_drag = y[i, hybrid.DRAG_INT] / t_match if positive_match else nan
    synchronising = nan
    if positive_match:
        entered = C[i, hybrid.C_ENTRY_TIME + hybrid.SPEED_MATCHING]
        impulse = (hybrid.force_fraction_integral(entered + t_match, P[i])
                   - hybrid.force_fraction_integral(entered, P[i]))
        synchronising = P[i, hybrid.P_FORCE] * (impulse / t_match) if P[i, hybrid.P_PROFILE] != 0.0 else P[i, hybrid.P_FORCE]
    # Socin & Walters assume a constant cone torque: under a force law, the one of the mean force in III
    # (the cone torque is linear in the force); the settled one, untouched, under a constant force.
    classical_cone = cone
    if P[i, hybrid.P_PROFILE] != 0.0 and np.isfinite(synchronising):
        classical_cone = cone * (synchronising / P[i, hybrid.P_FORCE])
    t_design, w_design = _socin_walters_kernel(inertia, slip0, classical_cone, -DESIGN_DRAG, paper)
    t_mean, w_mean = _socin_walters_kernel(inertia, slip0, classical_cone, direction * mean_drag, paper)
    row = out[i]
    row[0] = C[i, hybrid.C_SHIFT_START_SPEED] / RPM  # when the sleeve starts (after any wait in phase 0)
    row[1] = P[i, hybrid.P_SLEEVE_SPEED] / RPM
    row[2] = engine_speed / RPM
    row[3] = P[i, hybrid.P_FORCE]
    row[4] = cone
    row[5] = P[i, hybrid.P_INDEX]
    row[6] = P[i, hybrid.P_DOG_INDEX]
    row[7] = inertia
    for label in range(6):
        row[8 + label] = durations[label]
    row[14] = slip0 / RPM
    row[15] = t_match
    row[16] = end if outcome == hybrid.ENGAGED else nan
    row[17] = end
    row[18] = work
    row[19] = work / area_mm2
    row[20] = work / t_match / area_mm2 if positive_match else nan
    row[21] = C[i, hybrid.C_PEAK_POWER] / area_mm2 if has_slip else nan
    row[22] = area_mm2
    row[23] = mean_drag
    row[24] = C[i, hybrid.C_PEAK_DRAG] if has_slip else nan
    row[25] = y[i, hybrid.SLIP_DRAG_INT]
    row[26] = C[i, hybrid.C_MAX_SLIP_AFTER] / RPM
    row[27] = C[i, hybrid.C_SLIP_DOG] / RPM
    row[28] = C[i, hybrid.C_SLIP_LOCK] / RPM
    row[29] = C[i, hybrid.C_LANDING_ENERGY]
    row[30] = C[i, hybrid.C_LOCK_ENERGY]
    row[31] = t_design
    row[32] = w_design
    row[33] = t_mean
    row[34] = w_mean
    time_ok = positive_match and t_match != 0.0 and not np.isnan(t_match)
    energy_ok = positive_match and work != 0.0 and not np.isnan(work)
    row[35] = t_design / t_match if time_ok else nan
    row[36] = t_mean / t_match if time_ok else nan
    row[37] = w_design / work if energy_ok else nan
    row[38] = w_mean / work if energy_ok else nan
    row[39] = P[i, hybrid.P_SLEEVE_SPEED] * target_ratio / RPM
    row[40] = C[i, hybrid.C_RING_IMPACT_ENERGY]
    row[41] = synchronising
    row[42] = C[i, hybrid.C_DOG_PEAK_FORCE]
    row[43] = row[42] / synchronising
    row[44] = C[i, hybrid.C_DOG_IMPULSE]
    row[45] = C[i, hybrid.C_DOG_KICK] / RPM
    reached = C[i, hybrid.C_DOG_CONTACT_SEEN] != 0.0  # the tooth tips reached the dog chamfers' apexes
    row[46] = C[i, hybrid.C_DOG_LANDINGS] if reached else nan
    row[47] = C[i, hybrid.C_DOG_BOUNCES] if reached else nan
    # The ring chamfers' largest force in III (the compliant contact's first bump; with the rigid stop, an impulse, the
    # actuator's force it carries) over the sleeve force, and the sleeve's bounces off them (NaN before III).
    blocked = C[i, hybrid.C_ENTRY_TIME + hybrid.SPEED_MATCHING] >= 0.0
    row[48] = C[i, hybrid.C_RING_PEAK_FORCE] if blocked else nan
    row[49] = row[48] / P[i, hybrid.P_FORCE]
    row[50] = C[i, hybrid.C_RING_BOUNCES] if blocked else nan


#: The values :func:`_engagement_row` returns, in order (its last value is the binding limit's code).
_ROW_NAMES = METRIC_NAMES + thermal.THERMAL_METRIC_NAMES


_METRICS_TEMPLATE = dict.fromkeys(_ROW_NAMES + ("thermal_limit_exceeded",), math.nan)


_THERMAL_LIMIT_NAMES = tuple(thermal._BINDING_NAMES)


@numba.njit(cache=True)
def _engagement_row(P, C, y, outcome, area_mm2, engine_speed, paper, target_ratio, fraction, mass,
                    body_specific_heat, effusivity_sum, work_limit, power_limit):
    """One run's :func:`metrics_table` row and :func:`dctsync.thermal.thermal_metrics` in one compiled call:
    the values of :data:`_ROW_NAMES`, then the binding limit's code (``thermal._BINDING_NAMES``)."""
    n = len(METRIC_NAMES)
    out = np.empty((1, n + 10))
    _metrics_row(P.reshape((1, P.size)), C.reshape((1, C.size)), y.reshape((1, y.size)), int(0), outcome,
                 area_mm2, engine_speed, paper, target_ratio, out)
    row = out[0]
    (row[n], row[n + 1], row[n + 2], row[n + 3], row[n + 4], row[n + 5], row[n + 6], row[n + 7], row[n + 8],
     binding) = thermal._thermal_row(row[_WORK], row[_SPECIFIC_WORK], row[_MEAN_POWER], row[_PEAK_POWER], row[_MATCHING],
                                     fraction, mass, body_specific_heat, effusivity_sum, work_limit, power_limit)
    row[n + 9] = binding
    return row
