"""Compiled integrator: Dormand–Prince 5(4) with guard location, entirely in numba.

It integrates the phases of :mod:`dctsync.engine.model` one after another. After each accepted
step the phase's guards are evaluated; a guard that crossed zero upward is located by the
Illinois (modified regula falsi) method on the step's 4th-order continuous extension for a cheap
estimate, then refined by safeguarded Newton iterations on the length of retaken steps, so the
state at the event is a genuine Runge–Kutta solution within ``EVENT_TIME_TOLERANCE`` past the
crossing. The step loop allocates nothing and makes no array view (numba counts a view's
references with atomic operations, which cost more than a step's arithmetic): the work arrays are
made once per run, and the small helpers are inlined.
"""

from __future__ import annotations

import numba
import numpy as np

from dctsync.engine.model import (
    C_END_TIME,
    C_REASON,
    C_RESOLVING,
    C_STEP_CAP,
    C_THETA_ENTRY,
    DID_NOT_FINISH,
    NEUTRAL,
    N_CONTEXT,
    N_GUARDS,
    N_STATE,
    OMEGA,
    P_SLEEVE_SPEED,
    P_START_TIME,
    SPEED_MATCHING,
    THETA,
    guards,
    observe,
    rhs,
    start,
    transition,
)
from dctsync.engine._trace import record_row
from dctsync.engine.quadrature import speed_matching
from dctsync.reflection import KINKS_PER_TERM, closed_form_kinks

# The model's own rhs, guards and observe, inlined into the step loop by numba (the same Python
# functions, one copy of the model): a call of a compiled function counts a reference of every
# array it passes (atomic operations), and rhs alone passes eleven, six times a step.
# Only the step loop inlines them (rhs in the step, guards and observe after it): at the start, in event location
# and after a transition (a few times a run) the compiled functions are called, since every inlined copy is
# compiled again (issue 22: the inlined copies were most of a first run's compile time).
_rhs = numba.njit(inline="always")(rhs.py_func)
_guards = numba.njit(inline="always")(guards.py_func)
_observe = numba.njit(inline="always")(observe.py_func)

EVENT_TIME_TOLERANCE = 1e-12  # [s]
MAX_STEPS = 200_000
#: Largest growth of the step after an accepted one (Hairer, Nørsett & Wanner, Solving ODEs I, §II.4).
MAX_GROWTH = 5.0
#: A step retried after a rejected one that crossed a drag kink ends this fraction of the rejected step past the
#: kink (the crossing is estimated on the rejected step's continuous extension, whose error in the time of the
#: crossing is far below this): the part past the kink is then too short to carry an error.
KINK_MARGIN = 1e-4

# Dormand–Prince 5(4) tableau.
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
])
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])


# Shampine's continuous extension of Dormand–Prince 5(4) (4th order; scipy's RK45 ``P``): the state at
# a fraction ``theta`` of a step is ``y + h sum_s k[s] sum_j _P[s, j] theta^(j+1)``.
_P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


def _step_body(phase, t, y, h, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, k, stage, f, y_new, error):
    """One Dormand–Prince step of length ``h`` from ``(t, y)`` with ``k[0] = f(t, y)`` given.

    Fills ``y_new``, ``error`` and ``k[6] = f(t + h, y_new)`` (first-same-as-last); returns the
    net drag at ``(t + h, y_new)``. ``stage`` and ``f`` are work arrays: ``rhs`` writes into the whole
    array ``f``, copied into row ``s`` of ``k``, so no array view is made per stage (numba counts a
    view's references, which cost more than this step's arithmetic).
    """
    drag = 0.0
    for s in range(1, 7):
        for i in range(N_STATE):
            acc = y[i]
            for j in range(s):
                acc += h * _A[s, j] * k[j, i]
            stage[i] = acc
        drag = _rhs(phase, t + _C[s] * h, stage, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, f)
        for i in range(N_STATE):
            k[s, i] = f[i]
    for i in range(N_STATE):
        err = 0.0
        for s in range(7):
            err += h * _E[s] * k[s, i]
        y_new[i] = stage[i]  # the 7th stage is the 5th-order solution (_A[6] == _B)
        error[i] = err
    return drag


#: One step, inlined into the step loop at one call site, which both steps and retakes a step to an event: a second
#: site would compile the whole drag again (issue 22: ~10 s of a first run).
_step = numba.njit(inline="always")(_step_body)


@numba.njit(cache=True, inline="always")
def _error_norm(y, y_new, error, rtol, atol, sleeve, theta_entry):
    total = 0.0
    for i in range(N_STATE):
        if i == OMEGA:
            scale = atol[i] + rtol * max(abs(y[i] - sleeve), abs(y_new[i] - sleeve))
        elif i == THETA:
            scale = atol[i] + rtol * max(abs(y[i] - theta_entry), abs(y_new[i] - theta_entry))
        else:
            scale = atol[i] + rtol * max(abs(y[i]), abs(y_new[i]))
        total += (error[i] / scale) ** 2
    return np.sqrt(total / N_STATE)


@numba.njit(cache=True, inline="always")
def _dense(y, k, h, theta, out):
    """The step's continuous extension (:data:`_P`, 4th order) at fraction ``theta``."""
    t2 = theta * theta
    t3 = t2 * theta
    t4 = t3 * theta
    for i in range(N_STATE):
        acc = 0.0
        for s in range(7):
            acc += k[s, i] * (_P[s, 0] * theta + _P[s, 1] * t2 + _P[s, 2] * t3 + _P[s, 3] * t4)
        out[i] = y[i] + h * acc


@numba.njit(cache=True, inline="always")
def _locate(phase, t, y, k, h, guard, g_start, g_end, P, C, work, g_work):
    """Fraction of the step where ``guard`` crosses zero, on the step's continuous extension (Illinois)."""
    lo, hi = 0.0, 1.0
    f_lo, f_hi = g_start, g_end
    side = 0
    for _ in range(200):
        if (hi - lo) * h <= EVENT_TIME_TOLERANCE:
            break
        mid = hi - f_hi * (hi - lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
        if not (lo < mid < hi):
            mid = 0.5 * (lo + hi)
        _dense(y, k, h, mid, work)
        guards(phase, t + mid * h, work, P, C, g_work)
        f_mid = g_work[guard]
        if f_mid > 0.0:
            hi, f_hi = mid, f_mid
            if side == 1:
                f_lo *= 0.5
            side = 1
        else:
            lo, f_lo = mid, f_mid
            if side == -1:
                f_hi *= 0.5
            side = -1
    return hi


@numba.njit(cache=True)
def _past_kink(y, k, h, y_new, kinks, n_kinks, work):
    """Length of a step from ``y`` that ends just past the first drag kink the rejected step ``h`` crossed, or ``h``.

    The drag's slope jumps at its kinks (``kinks``: the target speeds of the table's closed-form kinks), and a step
    across one carries an error that shrinking the step by the controller's ``norm^-1/5`` barely reduces (the
    error is not of the 5th order there): four to six rejections a kink. A step that ends on the kink, then one
    from it, are smooth. The crossing is located by Illinois on the gear speed of the rejected step's continuous
    extension (no drag evaluation; ``work`` holds the extension's state).
    """
    start = y[OMEGA]
    end = y_new[OMEGA]
    low = min(start, end)
    high = max(start, end)
    kink = start
    distance = np.inf
    for i in range(n_kinks):
        if low < kinks[i] < high and abs(kinks[i] - start) < distance:
            kink = kinks[i]
            distance = abs(kinks[i] - start)
    if distance == np.inf:
        return h
    lo, hi = 0.0, 1.0
    f_lo, f_hi = start - kink, end - kink
    side = 0
    for _ in range(50):
        if (hi - lo) < 1e-3 * KINK_MARGIN:
            break
        mid = hi - f_hi * (hi - lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
        if not (lo < mid < hi):
            mid = 0.5 * (lo + hi)
        _dense(y, k, h, mid, work)
        f_mid = work[OMEGA] - kink
        if (f_mid > 0.0) == (f_hi > 0.0):
            hi, f_hi = mid, f_mid
            if side == 1:
                f_lo *= 0.5
            side = 1
        else:
            lo, f_lo = mid, f_mid
            if side == -1:
                f_hi *= 0.5
            side = -1
    return min(hi + KINK_MARGIN, 1.0) * h


@numba.njit(cache=True)
def simulate(initial_speed, P, drag_arrays, rtol, atol, record, max_records):
    """Run one engagement.

    Returns ``(outcome, C, y, times, states, phases, n_records)``: ``outcome`` is a positive code
    of :data:`dctsync.engine.model.OUTCOMES`, ``y`` the final state. With ``record`` every
    accepted step is stored.

    A guard that crosses zero inside an accepted step is first estimated on the step's continuous
    extension, then located by Newton iterations on the length of a retaken step, so the state at
    the event is a Runge–Kutta solution just past the crossing. A step rejected across a kink of the
    drag known in closed form (:func:`closed_form_kinks`) is retried to end :data:`KINK_MARGIN` of the step
    past the first kink it crossed (:func:`_past_kink`), the step after it free to grow. Every work array is
    allocated here, once per run: the step loop allocates nothing and passes no array view.
    """
    kind, dk, dc, params, on_idler, target_cone = drag_arrays
    scratch = np.empty(kind.shape[0])
    C = np.empty(N_CONTEXT)
    y = np.empty(N_STATE)
    phase = start(y, P, C, initial_speed, params, kind.shape[0])
    capacity = max_records if record else 1
    times = np.empty(capacity)
    states = np.empty((capacity, N_STATE))
    phases = np.empty(capacity, dtype=np.int64)
    n_records = 0
    if phase < 0:
        return -phase, C, y, times, states, phases, n_records
    k = np.empty((7, N_STATE))
    f = np.empty(N_STATE)  # every rhs writes here; at the top of the loop it holds k[0]
    stage = np.empty(N_STATE)
    y_new = np.empty(N_STATE)
    error = np.empty(N_STATE)
    work = np.empty(N_STATE)
    g_old = np.empty(N_GUARDS)
    g_new = np.empty(N_GUARDS)
    g_work = np.empty(N_GUARDS)
    kinks = np.empty(1 + KINKS_PER_TERM * (params.shape[0] - kind.shape[0]))
    n_kinks = closed_form_kinks(params, kind.shape[0], -np.inf, np.inf, kinks)
    t = min(P[P_START_TIME], 0.0)
    h = 1e-4
    drag = rhs(phase, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, f)
    for i in range(N_STATE):
        k[0, i] = f[i]
    for _ in range(MAX_STEPS):
        _observe(phase, t, y, f, drag, P, C)
        if record:
            n_records = record_row(t, y, phase, times, states, phases, n_records)
        _guards(phase, t, y, P, C, g_old)
        growth = MAX_GROWTH
        if phase == NEUTRAL:  # the wait before the shift ends at a known time: stepped to it, not located
            h = min(h, -t)
        elif C[C_RESOLVING] != 0.0:  # a compliant contact's impact (dog or ring): steps resolve its force
            h = min(h, C[C_STEP_CAP])
        fired = -1
        retaking = False  # after a step that crossed a guard: the same step retaken, `length` long, to the event
        length = h
        lo, hi, attempts = 0.0, h, 0
        while True:  # k[0] = f(t, y) throughout: a step writes only k[1:]
            drag_new = _step(phase, t, y, length, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, k, stage,
                             f, y_new, error)
            if retaking:
                # Newton on the length of a retaken exact step, started from the continuous extension's estimate and
                # kept inside the bracket [lo, hi] (bisection when it would leave it). The guard's rate comes from the
                # derivative at the step's end (first-same-as-last), so a retake costs one step. Each try aims half
                # the tolerance past the estimated crossing, and a step that ends past the crossing by at most
                # EVENT_TIME_TOLERANCE is taken: the 4th-order estimate is usually that close already, so one retake
                # locates most events; after 60 the step is taken to the bracket's end, past the zero.
                guards(phase, t + length, y_new, P, C, g_work)
                value = g_work[fired]
                if value > 0.0:
                    hi = length
                else:
                    lo = length
                attempts += 1
                if hi - lo <= EVENT_TIME_TOLERANCE or attempts >= 60:
                    if value > 0.0 or attempts > 60:
                        break  # this step ends past the zero (after the last retake: the bracket's end, stepped)
                    length = hi  # bracketed, or out of retakes: step to the end known to lie past the zero
                else:
                    probe = 1e-9 * h
                    for i in range(N_STATE):
                        work[i] = y_new[i] + probe * f[i]
                    guards(phase, t + length + probe, work, P, C, g_work)
                    rate = (g_work[fired] - value) / probe
                    if value > 0.0 and rate > 0.0 and value / rate <= EVENT_TIME_TOLERANCE:
                        break  # the crossing lies within the tolerance before this step's end
                    candidate = length - value / rate + 0.5 * EVENT_TIME_TOLERANCE if rate != 0.0 else 0.5 * (lo + hi)
                    if not (lo < candidate < hi) and not (candidate == hi and value <= 0.0):
                        candidate = 0.5 * (lo + hi)
                    length = candidate
                continue
            norm = _error_norm(y, y_new, error, rtol, atol, P[P_SLEEVE_SPEED], C[C_THETA_ENTRY])
            if norm <= 1.0:  # accepted (a NaN norm is not): an event inside it is located by retaking it
                _guards(phase, t + h, y_new, P, C, g_new)
                best = 2.0
                for g in range(N_GUARDS):
                    if g_old[g] <= 0.0 and g_new[g] > 0.0:
                        fraction = _locate(phase, t, y, k, h, g, g_old[g], g_new[g], P, C, work, g_work)
                        if fraction < best:
                            best = fraction
                            fired = g
                if fired < 0:
                    break
                retaking = True
                lo, hi = 0.0, h
                length = min(best * h + 0.5 * EVENT_TIME_TOLERANCE, h)
                continue
            growth = 1.0  # no growth right after a rejection (Hairer's DOPRI5): it would be rejected again
            if not np.isfinite(norm) or h < 1e-14 * max(1.0, t):
                C[C_END_TIME] = t
                C[C_REASON] = 10
                return DID_NOT_FINISH, C, y, times, states, phases, n_records
            past_kink = _past_kink(y, k, h, y_new, kinks, n_kinks, work)
            if past_kink < 0.99 * h:  # it crossed a kink: ended just past it, the step may grow after
                h = past_kink
                growth = MAX_GROWTH
            else:
                h *= max(0.2, 0.9 * norm ** -0.2)
            length = h
        if fired < 0:
            t += h
            for i in range(N_STATE):
                y[i] = y_new[i]
                k[0, i] = k[6, i]  # (= f, the last stage)
            drag = drag_new
            h *= min(growth, 0.9 * max(norm, 1e-10) ** -0.2)
            if phase != NEUTRAL or t < 0.0:
                continue
            t = 0.0  # (t + (-t) is 0 exactly; this only says so)
            observe(phase, t, y, f, drag, P, C)
            if record:
                n_records = record_row(t, y, phase, times, states, phases, n_records)
            phase = transition(phase, int(1), t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch)
            if phase < 0:
                return -phase, C, y, times, states, phases, n_records
            drag = rhs(phase, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, f)
            for i in range(N_STATE):
                k[0, i] = f[i]
            h = min(h, 1e-4)
            continue
        t += length
        for i in range(N_STATE):
            y[i] = y_new[i]
        observe(phase, t, y, f, drag_new, P, C)
        if record:
            n_records = record_row(t, y, phase, times, states, phases, n_records)
        nxt = transition(phase, int(fired), t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch)
        if nxt < 0:
            return -nxt, C, y, times, states, phases, n_records
        phase = nxt
        if phase == SPEED_MATCHING:  # by quadrature in the speed where it applies, else by the steps below
            phase, t, n_records = speed_matching(t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch,
                                                 record, times, states, phases, n_records)
            if phase < 0:
                return -phase, C, y, times, states, phases, n_records
        drag = rhs(phase, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, f)
        for i in range(N_STATE):
            k[0, i] = f[i]
        h = min(h, 1e-4)
    C[C_END_TIME] = t
    C[C_REASON] = 14
    return DID_NOT_FINISH, C, y, times, states, phases, n_records
