"""The trace of an engagement: the engine's samples as a table, with unique times, and resampled to a fixed step.

:func:`_trace` builds the DataFrame of :attr:`dctsync.shift.ShiftResult.trace` (speeds in rpm, torques in N m, the
contact forces); :func:`unique_times` nudges the state before each event so the times stay unique;
:func:`resample_trace` is :meth:`ShiftResult.resample` (``--dt-ms``), at most :data:`MAX_RESAMPLED_ROWS` rows.
"""

from __future__ import annotations

import numpy as np

from dctsync._text import NOT_APPLICABLE  # noqa: F401  (where the report finds it beside undefined_reason)
from dctsync._units import with_units
from dctsync.engine import model as hybrid
from dctsync.reflection import (
    COMPONENTS,
    RELATIVE_COMPONENTS,
    RPM,
    _breakdown_over_speeds,
)

#: Most rows a fixed-step trace may have (:meth:`ShiftResult.resample`, ``--dt-ms``): about 380 MB of
#: CSV (833,338 rows measured 317 MB) and some 1 GB of memory while it is built; the finest step on a
#: run to the 0.5 s time limit would otherwise ask for 5,000,000 rows.
MAX_RESAMPLED_ROWS = 1_000_000


#: How far before an event the trace puts the state that precedes it [s] (see :func:`unique_times`):
#: 10 ns, ten times the resolution of pandas timestamps (whose conversion from float seconds can be
#: 1 ns off), so the times stay unique as a ``TimedeltaIndex`` too; 5e-7 of a 20 ms phase.
PRE_EVENT_NUDGE_S = 1e-8


def unique_times(times: np.ndarray) -> np.ndarray:
    """Recorded times made strictly increasing, events kept at their instant.

    At an event the integrator records the state twice at one instant: as the old phase ends and,
    after the transition (which may reset the state: a dog landing's impact), as the new one starts.
    The later row is the event row and keeps the event's time; the earlier one (the left limit of
    the quantities that jump there) moves back by :data:`PRE_EVENT_NUDGE_S`, or by a share of the
    gap to the row before it when that gap is shorter. Deterministic: the same record gives the
    same times. Returns the new times; ``NaN`` marks a row to drop (a duplicate of the first instant,
    which has no time before it).
    """
    out = np.asarray(times, dtype=float).copy()
    start = 0
    while start < out.size:
        end = start
        while end + 1 < out.size and times[end + 1] == times[start]:
            end += 1
        if end > start:
            if start == 0:
                out[:end] = np.nan
            else:
                step = min(PRE_EVENT_NUDGE_S, (times[start] - times[start - 1]) / (end - start + 1))
                out[start:end] = times[start] - step * np.arange(end - start, 0, -1)
        start = end + 1
    return out


def resample_trace(trace, events, dt_s: float):
    """``trace`` on the grid ``k * dt_s`` plus its event rows; see :meth:`ShiftResult.resample`."""
    import pandas as pd
    from scipy.interpolate import CubicHermiteSpline

    times = trace["time_s"].to_numpy()
    event_times = [event["time_s"] for event in events]
    starts = np.flatnonzero(np.isin(times, event_times))  # the rows at which a phase starts, and the end
    if starts.size == 0 or starts[0] != 0:
        starts = np.concatenate([[0], starts])
    end = times[-1]
    grid = np.arange(int(np.floor(end / dt_s + 1e-9)) + 1) * dt_s
    grid = grid[(grid <= end) & ~np.isin(grid, times[starts])]
    numeric = [column for column in trace.columns if column not in ("time_s", "phase")]
    segment_of = np.searchsorted(times[starts], grid, side="right") - 1
    pieces = []
    for number, first in enumerate(starts):
        last = starts[number + 1] if number + 1 < starts.size else times.size
        at = grid[segment_of == number]
        if at.size == 0:
            continue
        # A phase's rows run to the left limit just before the next event; the last phase's to the end row.
        rows = slice(first, last + 1 if last == times.size - 1 else last)
        piece = {"time_s": at}
        for column in numeric:
            piece[column] = np.interp(at, times[rows], trace[column].to_numpy()[rows])
        if times[rows].size > 1:  # the position's rate is in the trace: cubic Hermite, exact for constant acceleration
            position = CubicHermiteSpline(times[rows], trace["sleeve_position_mm"].to_numpy()[rows],
                                          trace["sleeve_velocity_m_s"].to_numpy()[rows] * 1000.0)
            piece["sleeve_position_mm"] = position(at)
        piece["phase"] = trace["phase"].iloc[first]
        pieces.append(pd.DataFrame(piece))
    kept = trace.iloc[starts].assign(event_row=True)
    frame = pd.concat([kept] + [piece.assign(event_row=False) for piece in pieces], ignore_index=True)
    return with_units(frame.sort_values("time_s", kind="stable").reset_index(drop=True)[list(trace.columns) + ["event_row"]])


def _contact_forces(model, P, C, times, states, phases):
    """The chamfers' axial force on the sleeve at each recorded row [N] (:func:`hybrid.sleeve_contact_force`), and the
    compliant dog contact's torque on the gear [N m] (0 elsewhere).

    The sleeve's acceleration is the model's own right-hand side at the row, with the chamfer flank of
    the row: in IV the cone's direction (fixed at III's end), in VI the sign of ``v · slip`` (the flank
    constraint ``v = direction · lambda · slip`` holds from each landing on), or with a compliant contact the
    flank under the tooth tip and the tip's sliding there: the sign of its sliding velocity, stuck where that is
    held at zero (below 1e-12 m/s; a slide starts at ``hybrid.SLIDE_START_SPEED``).
    """
    forces = np.zeros(times.size)
    torques = np.zeros(times.size)
    context = C.copy()
    rate = np.empty(hybrid.N_STATE)
    scratch = np.empty(model.kind.size)
    for row in np.flatnonzero(np.isin(phases, (hybrid.SPEED_MATCHING, hybrid.UNBLOCKING, hybrid.DOG_INDEXING))):
        y = np.ascontiguousarray(states[row])
        phase = int(phases[row])
        if phase == hybrid.SPEED_MATCHING and P[hybrid.P_RING_STIFFNESS] > 0.0:  # the compliant ring contact acts
            context[hybrid.C_RING_CONTACT] = 1.0 if y[hybrid.V] != 0.0 else 0.0  # while the sleeve moves (rigid III: v = 0)
        elif phase == hybrid.UNBLOCKING:
            context[hybrid.C_DIRECTION] = C[hybrid.C_CONE_DIRECTION]
        elif phase == hybrid.DOG_INDEXING and P[hybrid.P_DOG_STIFFNESS] > 0.0:  # compliant: the flank under the tip
            context[hybrid.C_DIRECTION] = 1.0 if hybrid._alignment(y, P, C) < 0.5 else -1.0
            sliding = hybrid._slide_rate(y, P, context)
            context[hybrid.C_SLIDE] = 0.0 if abs(sliding) < 1e-12 else np.sign(sliding)
        elif phase == hybrid.DOG_INDEXING:
            along = y[hybrid.V] * (y[hybrid.OMEGA] - P[hybrid.P_SLEEVE_SPEED])
            context[hybrid.C_DIRECTION] = np.sign(along) if along != 0.0 else C[hybrid.C_DIRECTION]
        drag = hybrid.rhs(phase, times[row], y, P, context, *model.arrays, scratch, rate)
        forces[row] = hybrid.sleeve_contact_force(phase, times[row], y, rate, P)
        if phase == hybrid.DOG_INDEXING and P[hybrid.P_DOG_STIFFNESS] > 0.0:
            if context[hybrid.C_SLIDE] > 0.0:  # sliding forward: kappa N
                torques[row] = P[hybrid.P_R_DOG] * P[hybrid.P_B_DOG] / P[hybrid.P_A_DOG] * forces[row]
            else:  # back or stuck: the gear's own balance
                torques[row] = context[hybrid.C_DIRECTION] * (P[hybrid.P_INERTIA] * rate[hybrid.OMEGA] - drag)
    return forces, torques


def _trace(model, P, C, times, states, phases, constant_drag, clutch_columns=None):
    """The recorded rows as the trace DataFrame; ``clutch_columns(times, states)`` adds the open clutch's columns."""
    import pandas as pd

    # The reference integrator records a phase's last state twice (step end and event): keep one.
    repeated = np.zeros(times.size, dtype=bool)
    repeated[:-1] = (times[1:] == times[:-1]) & (phases[1:] == phases[:-1])
    times, states, phases = times[~repeated], states[~repeated], phases[~repeated]
    integrated = times
    times = unique_times(times)
    keep = ~np.isnan(times)
    times, states, phases, integrated = times[keep], states[keep], phases[keep], integrated[keep]

    omega = states[:, hybrid.OMEGA]
    sleeve = P[hybrid.P_SLEEVE_SPEED]
    fraction = np.array([hybrid.force_fraction(t, P) for t in integrated])
    cone = np.zeros(times.size)
    index = np.zeros(times.size)
    contact_force, contact_torque = _contact_forces(model, P, C, integrated, states, phases)
    for phase in (hybrid.SPEED_MATCHING, hybrid.UNBLOCKING, hybrid.DOG_INDEXING):
        rows = phases == phase
        if phase == hybrid.SPEED_MATCHING:
            pressing = fraction[rows]  # the cone's axial force over the settled one
            if P[hybrid.P_RING_STIFFNESS] > 0.0:  # a compliant ring contact presses it while the sleeve moves
                pressing = np.where(states[rows, hybrid.V] != 0.0, contact_force[rows] / P[hybrid.P_FORCE], pressing)
            cone[rows] = P[hybrid.P_CONE] * C[hybrid.C_CONE_DIRECTION] * pressing  # direction fixed at the entry
            if P[hybrid.P_MU_FIRST] != 0.0:  # a friction law: the mu of each row's slip and force
                cone[rows] *= [hybrid.friction_ratio(w - sleeve, abs(f), P) for w, f in zip(omega[rows], pressing)]
            index[rows] = P[hybrid.P_INDEX] * fraction[rows]
        elif phase == hybrid.UNBLOCKING:
            index[rows] = P[hybrid.P_INDEX] * fraction[rows]
            cone[rows] = np.sign(C[hybrid.C_CONE_DIRECTION]) * index[rows]
        elif P[hybrid.P_DOG_STIFFNESS] > 0.0:  # compliant: the contact's torque on the gear at the row (its sliding's)
            index[rows] = contact_torque[rows]
        else:
            index[rows] = P[hybrid.P_DOG_INDEX] * fraction[rows]
    per_element = np.zeros((times.size, model.kind.size))
    film = np.array([hybrid.phase_film(int(p)) for p in phases], dtype=bool)
    clutch_films = states[:, hybrid.FILM] if C[hybrid.C_FILM_ROW] >= 0.0 else np.full(times.size, np.nan)
    for flag in (True, False):
        rows = film == flag
        if rows.any() and model.kind.size:
            per_element[rows] = _breakdown_over_speeds(np.ascontiguousarray(omega[rows]), np.ascontiguousarray(cone[rows]),
                                                       flag, np.ascontiguousarray(clutch_films[rows]), *model.arrays)
    components = per_element @ model.component_matrix().T
    if constant_drag:
        components[:] = 0.0
        net = np.full(times.size, P[hybrid.P_CONSTANT_DRAG])
    else:
        net = per_element.sum(axis=1)
    data = {
        "time_s": times,
        "phase": [hybrid.PHASE_LABELS[int(p)] for p in phases],
        "sleeve_position_mm": states[:, hybrid.X] * 1000.0,
        "sleeve_velocity_m_s": states[:, hybrid.V],
        "target_speed_rpm": omega / RPM,
        "sleeve_speed_rpm": np.full(times.size, sleeve / RPM),
        "clutch_slip_rpm": (model.engine_speed - model.target_ratio * omega) / RPM,
        "cone_torque_nm": cone,
        "index_torque_nm": index,
        "actuator_force_n": P[hybrid.P_FORCE] * fraction,
        "sleeve_contact_force_n": contact_force,
    }
    for i, name in enumerate(COMPONENTS):
        data[f"{name}_nm"] = components[:, i]
    relative = [COMPONENTS.index(name) for name in RELATIVE_COMPONENTS]
    data["relative_nm"] = components[:, relative].sum(axis=1)
    data["absolute_nm"] = components.sum(axis=1) - data["relative_nm"]
    data["net_drag_nm"] = net
    if clutch_columns is not None:
        data.update(clutch_columns(integrated, states))
    return with_units(pd.DataFrame(data))
