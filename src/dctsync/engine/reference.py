"""Reference integrator: each phase on ``scipy.integrate.solve_ivp`` (DOP853) with terminal events.

It calls the same right-hand side, guards and transitions as the compiled integrator
(:mod:`dctsync.engine.model`); only the time stepping and the event location differ (scipy
locates events with Brent's method on its dense output).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from dctsync.engine.model import (
    C_END_TIME,
    C_REASON,
    C_RESOLVING,
    C_STEP_CAP,
    DID_NOT_FINISH,
    DOG_INDEXING,
    NEUTRAL,
    N_CONTEXT,
    N_GUARDS,
    N_STATE,
    P_DOG_MAX_STEP,
    P_START_TIME,
    P_TIME_LIMIT,
    guards,
    observe,
    rhs,
    start,
    transition,
)

#: Phases a run may enter; a compliant dog contact enters two per bounce (the compliant contact and the flight).
MAX_PHASES = 1024


def simulate(initial_speed, P, drag_arrays, rtol, atol, record, max_records=None, method="DOP853"):
    """Run one engagement; same return value as :func:`dctsync.engine.compiled.simulate`.

    ``method`` is the ``solve_ivp`` method: DOP853 for the reference results, RK45 (the compiled
    engine's Dormand–Prince pair) for like-for-like timings (``benchmarks/bench_engine.py``).
    """
    kind, dk, dc, params, on_idler, target_cone = drag_arrays
    scratch = np.empty(kind.shape[0])
    C = np.empty(N_CONTEXT)
    y = np.empty(N_STATE)
    phase = start(y, P, C, float(initial_speed), params, kind.shape[0])
    derivative = np.empty(N_STATE)
    guard_values = np.empty(N_GUARDS)
    times, states, phases = [], [], []
    t = min(float(P[P_START_TIME]), 0.0)

    def finish(outcome, reason=None):
        if reason is not None:
            C[C_END_TIME] = t
            C[C_REASON] = reason
        return (outcome, C, y, np.array(times), np.array(states).reshape(-1, N_STATE), np.array(phases, dtype=np.int64),
                len(times))

    if phase < 0:
        return finish(-phase)

    def right_hand_side(time, state):
        rhs(phase, time, state, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, derivative)
        if not np.isfinite(derivative).all():
            raise FloatingPointError("non-finite right-hand side")
        return derivative.copy()

    def make_event(index):
        def event(time, state):
            guards(phase, time, state, P, C, guard_values)
            return guard_values[index]

        event.terminal = True
        event.direction = 1.0
        return event

    events = [make_event(index) for index in range(N_GUARDS)]
    time_limit = float(P[P_TIME_LIMIT])
    for _ in range(MAX_PHASES):
        waiting = phase == NEUTRAL  # the wait before the shift ends at a known time, t = 0: integrated to it
        # a compliant contact's impact (dog or ring), until it has settled: the steps resolve its force (as the compiled engine's)
        max_step = float(C[C_STEP_CAP]) if C[C_RESOLVING] != 0.0 else np.inf
        # the settled contact starts from that step (scipy's first guess overshoots the stiff contact: a non-finite drag)
        settled = phase == DOG_INDEXING and P[P_DOG_MAX_STEP] > 0.0 and C[C_RESOLVING] == 0.0
        first_step = float(P[P_DOG_MAX_STEP]) if settled else None
        try:
            solution = solve_ivp(right_hand_side, (t, 0.0 if waiting else time_limit + 1.0), y.copy(), method=method,
                                 rtol=rtol, atol=atol, events=None if waiting else events, max_step=max_step,
                                 first_step=first_step)
        except FloatingPointError:
            return finish(DID_NOT_FINISH, 10)
        if waiting:
            if solution.status != 0:
                return finish(DID_NOT_FINISH, 10)
            first, t = 1, 0.0
            y[:] = solution.y[:, -1]
        else:
            fired = [index for index in range(N_GUARDS) if solution.t_events[index].size]
            if not fired:  # the solver failed (a vanishing step) before any guard or the time limit
                return finish(DID_NOT_FINISH, 10)
            first = min(fired, key=lambda index: solution.t_events[index][0])
            t = float(solution.t_events[first][0])
            y[:] = solution.y_events[first][0]
        for column in range(solution.t.size):
            state = np.ascontiguousarray(solution.y[:, column])
            drag = rhs(phase, solution.t[column], state, P, C, kind, dk, dc, params, on_idler, target_cone,
                       scratch, derivative)
            observe(phase, solution.t[column], state, derivative, drag, P, C)
            if record:
                times.append(solution.t[column])
                states.append(state)
                phases.append(phase)
        drag = rhs(phase, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, derivative)
        observe(phase, t, y, derivative, drag, P, C)
        if record:
            times.append(t)
            states.append(y.copy())
            phases.append(phase)
        nxt = transition(phase, first, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch)
        if nxt < 0:
            return finish(-nxt)
        phase = nxt
    return finish(DID_NOT_FINISH, 14)
