"""Speed matching (phase III) by adaptive quadrature in the gear's speed (issue 11, item 2).

In phase III the sleeve stands still on the ring chamfers and, with a force fraction ``f`` that is
constant over the phase, the torque on the gear, ``N(ω) = T_C(ω) + T_D(ω)`` with ``T_C`` the cone torque
of :func:`dctsync.engine.model.cone_and_index` (its friction law a function of the slip, the oil temperature and
the force's pressure, all but the slip constant over the phase) and ``T_D`` the drag of
:func:`dctsync.engine.model.drag_torque`, depends on its speed alone: the speed is a one-dimensional
autonomous motion ``I dω/dt = N(ω)``. Its time is then a quadrature, ``dt = I dω / N(ω)``, from the
entry speed to the sleeve's (synchronism), and so is every other state the model integrates in III:

- ``θ = ∫ slip dt``, the angle of the gear relative to the sleeve [rad];
- the cone work ``∫ T_C,0 f |slip| dt`` [J], ``∫ T_D dt`` [N m s] and ``∫ slip T_D dt`` [J];

all five as ``∫ g(ω) I / N(ω) dω`` sharing each drag evaluation. The integrals are adaptive
Gauss–Kronrod (7/15, and 10/21 on wide panels) over panels whose edges are the drag's kinks that the
drag table lists in closed form (every term's zero slip, the bearings' ramp edge and Harris threshold,
the windage transition, the mesh's sign at standstill: :func:`dctsync.reflection.closed_form_kinks`);
the clutch's branch changes are left to the subdivision. Where the quadrature cannot go, the phase is
integrated by the ODE as before (:func:`speed_matching` returns it untouched): a force that changes over
the phase (a ramp still rising, a table that changes, any first-order law), the time limit reached
inside the phase, a net torque toward synchronism near zero somewhere (a stall or near-stall: the ODE's
own stall test decides), or no convergence. At the located event the state is set exactly as the ODE's
would be there, and the model's own :func:`~dctsync.engine.model.observe` and
:func:`~dctsync.engine.model.transition` end the phase (unblocking test, peak drag), so the exit is the
model's code.
"""

from __future__ import annotations

import numba
import numpy as np

from dctsync.engine._trace import record_row
from dctsync.engine.model import (
    C_CONE_DIRECTION,
    C_FILM_ROW,
    C_GUARD_OFFSET,
    C_RING_CONTACT,
    CONSTANT_FORCE,
    DRAG_INT,
    N_GUARDS,
    N_STATE,
    OMEGA,
    P_CONE,
    P_INERTIA,
    P_PROFILE,
    P_SLEEVE_SPEED,
    P_TABLE_FRACTIONS,
    P_TABLE_POINTS,
    P_TABLE_TIMES,
    P_TIME_LIMIT,
    RAMP_FORCE,
    SLIP_DRAG_INT,
    SPEED_MATCHING,
    STALL_FRACTION,
    TABLE_FORCE,
    THETA,
    WORK,
    cone_torque_at,
    drag_torque,
    force_fraction,
    friction_ratio,
    observe,
    rhs,
    transition,
)
from dctsync.reflection import KINKS_PER_TERM, closed_form_kinks

#: Relative tolerance of each panel's Gauss–Kronrod error estimate ``|K - G|``, against the integral of
#: the integrand's magnitude over the whole phase shared out by panel width. ``|K - G|`` is the error of
#: the Gauss rule; the Kronrod result kept is far more accurate on smooth panels.
PANEL_TOLERANCE = 1e-10
#: A panel wider than this fraction of the phase's speed interval gets Gauss–Kronrod 10/21 (21 nodes),
#: a narrower one 7/15 (15 nodes). Over 106 speed-matching phases of the example study, 10/21 on the
#: wide panels passes most of those that 7/15 splits in two (15 + 2 × 15 nodes), for 13 % fewer drag
#: evaluations at the same error against QUADPACK (median 3e-16, worst 8e-14 relative); on every
#: panel it costs more (the narrow ones pass with 7/15).
WIDE_PANEL = 0.2
#: Most panels evaluated in one phase before giving up (then the ODE integrates it).
MAX_PANELS = 200
#: Quadratures: time, θ, cone work, ∫ drag dt, ∫ slip drag dt.
N_INTEGRALS = 5
#: Trace rows at least recorded over phase III by the quadrature (``record``): the accepted panels
#: are split for the trace only, so a recorded run has the same result as a summary one.
TRACE_ROWS = 48
#: A phase whose end the quadrature puts within this fraction of its duration before the time limit
#: is left to the ODE, which decides between the limit and synchronism itself.
TIME_LIMIT_MARGIN = 1e-8

# Gauss–Kronrod rules on [-1, 1] (QUADPACK's qk15 and qk21: R. Piessens, E. de Doncker-Kapenga,
# C. W. Überhuber, D. K. Kahaner, QUADPACK, Springer 1983): the Kronrod nodes x[0] (centre) .. x[n-1]
# (each also at -x), their Kronrod weights, and the Gauss weights at the same nodes (0 where a node is
# Kronrod's only). 7/15: the Gauss nodes are x[0], x[2], x[4], x[6].
_XK15 = np.array([0.0, 0.207784955007898467600689403773245, 0.405845151377397166906606412076961,
                  0.586087235467691130294144845693013, 0.741531185599394439863864773280788,
                  0.864864423359769072789712788640926, 0.949107912342758524526189684047851,
                  0.991455371120812639206854697526329])
_WK15 = np.array([0.209482141084727828012999174891714, 0.204432940075298892414161999234649,
                  0.190350578064785409913256402421014, 0.169004726639267902826583426598550,
                  0.140653259715525918745189590510238, 0.104790010322250183839876322541518,
                  0.063092092629978553290700663189204, 0.022935322010529224963732008058970])
_WG7 = np.array([0.417959183673469387755102040816327, 0.0, 0.381830050505118944950369775488975, 0.0,
                 0.279705391489276667901467771423780, 0.0, 0.129484966168869693270611432679082, 0.0])
# 10/21: the Gauss nodes are x[1], x[3], .., x[9] (not the centre).
_XK21 = np.array([0.0, 0.148874338981631210884826001129720, 0.294392862701460198131126603103866,
                  0.433395394129247190799265943165784, 0.562757134668604683339000099272694,
                  0.679409568299024406234327365114874, 0.780817726586416897063717578345042,
                  0.865063366688984510732096688423493, 0.930157491355708226001207180059508,
                  0.973906528517171720077964012084452, 0.995657163025808080735527280689003])
_WK21 = np.array([0.149445554002916905664936468389821, 0.147739104901338491374841515972068,
                  0.142775938577060080797094273138717, 0.134709217311473325928054001771707,
                  0.123491976262065851077208175584460, 0.109387158802297641899210590325805,
                  0.093125454583697605535065465083366, 0.075039674810919952767043140916190,
                  0.054755896574351996031381300244580, 0.032558162307964727478818972459390,
                  0.011694638867371874278064396062192])
_WG10 = np.array([0.0, 0.295524224714752870173892994651146, 0.0, 0.269266719309996355091226921569469, 0.0,
                  0.219086362515982043995534934228163, 0.0, 0.149451349150580593145776339657697, 0.0,
                  0.066671344308688137593568809893332, 0.0])
#: Rows of the node table of one panel (the larger rule's nodes).
_MAX_NODES = 2 * _XK21.size - 1


@numba.njit(cache=True)
def constant_force_from(t, P):
    """Whether the force fraction stays at its value of time ``t`` [s] for the rest of the run.

    The constant law; a ramp whose rise has ended; a table whose later points all hold the fraction of
    ``t``. Never the first-order law, which tends to 1 without reaching it.
    """
    profile = P[P_PROFILE]
    if profile == CONSTANT_FORCE:
        return True
    fraction = force_fraction(t, P)
    if profile == RAMP_FORCE:
        return fraction == 1.0
    if profile == TABLE_FORCE:
        for k in range(int(P[P_TABLE_POINTS])):
            if P[P_TABLE_TIMES + k] > t and P[P_TABLE_FRACTIONS + k] != fraction:
                return False
        return True
    return False


@numba.njit(cache=True)
def panel_edges(low, high, n_elements, params, edges):
    """Fill ``edges`` with ``low``, the drag's kinks inside ``(low, high)`` in order, and ``high``.

    The kinks are the drag table's closed-form ones (:func:`dctsync.reflection.closed_form_kinks`:
    each term's zero slip, a bearing term's Harris threshold and ramp edge, a windage term's
    transition, the target speed 0 for the mesh loss's sign); the clutch's branch changes are left
    to the adaptive subdivision. ``edges`` must hold ``3 + KINKS_PER_TERM * (params.shape[0] - n_elements)``.
    Returns the number of edges written [-].
    """
    kinks = np.empty(1 + KINKS_PER_TERM * (params.shape[0] - n_elements))
    n_kinks = closed_form_kinks(params, n_elements, low, high, kinks)
    edges[0] = low
    count = 1
    for i in range(n_kinks):
        if low < kinks[i] < high:
            edges[count] = kinks[i]
            count += 1
    for i in range(2, count):  # insertion sort of the interior edges
        value = edges[i]
        j = i - 1
        while j >= 1 and edges[j] > value:
            edges[j + 1] = edges[j]
            j -= 1
        edges[j + 1] = value
    unique = 1
    for i in range(1, count):
        if edges[i] > edges[unique - 1]:
            edges[unique] = edges[i]
            unique += 1
    edges[unique] = high
    return unique + 1


@numba.njit(cache=True, inline="always")
def _integrands(omega, cone, fraction, P, kind, dk, dc, params, on_idler, target_cone, scratch, out, row):
    """The five integrands ``g(ω) I / N(ω)`` at ``omega`` into ``out[row, :5]``; returns the net torque
    toward synchronism ``direction N(ω)`` [N m] (the drag evaluated once, as in the model's rhs). ``cone`` is the
    signed cone torque at ``cone_friction``; at ``omega`` it takes the friction of its slip (the model's
    :func:`~dctsync.engine.model.cone_torque_at`), a function of ω alone at a constant force."""
    slip = omega - P[P_SLEEVE_SPEED]
    torque = cone_torque_at(cone, slip, fraction, P)
    drag = drag_torque(omega, torque, False, np.nan, P, kind, dk, dc, params, on_idler, target_cone, scratch)
    net = torque + drag
    dt = P[P_INERTIA] / net
    out[row, 0] = dt
    out[row, 1] = slip * dt
    out[row, 2] = P[P_CONE] * fraction * friction_ratio(slip, fraction, P) * abs(slip) * dt
    out[row, 3] = drag * dt
    out[row, 4] = slip * drag * dt
    return -net if cone < 0.0 else net


@numba.njit(cache=True)
def _panel(a, b, wide, cone, fraction, P, kind, dk, dc, params, on_idler, target_cone, scratch, nodes, result, slot):
    """Gauss–Kronrod of the five integrands over ``[a, b]`` (``b < a`` allowed) [rad/s]: 10/21 if ``wide``, else 7/15.

    ``result[slot]``: the Kronrod sums (0..4), ``|K - G|`` (5..9), the Kronrod sums of the
    magnitudes (10..14). Returns the least net torque toward synchronism at the nodes [N m]
    (not positive or not finite: the quadrature cannot go on).
    """
    if wide:
        xk, wk, wg = _XK21, _WK21, _WG10
    else:
        xk, wk, wg = _XK15, _WK15, _WG7
    centre = 0.5 * (a + b)
    half = 0.5 * (b - a)
    # One call site of the inlined integrands (each site compiles the whole drag): node 0 the centre, then
    # centre - offset_i and centre + offset_i for i = 1, 2, ... in that order, as rows 2i - 1 and 2i.
    least = np.inf
    for row in range(2 * xk.size - 1):
        i = (row + 1) // 2
        omega = centre if row == 0 else (centre - half * xk[i] if row % 2 == 1 else centre + half * xk[i])
        value = _integrands(omega, cone, fraction, P, kind, dk, dc, params, on_idler, target_cone, scratch, nodes, row)
        least = value if row == 0 else min(least, value)
    for j in range(N_INTEGRALS):
        kronrod = wk[0] * nodes[0, j]
        magnitude = wk[0] * abs(nodes[0, j])
        gauss = wg[0] * nodes[0, j]
        for i in range(1, xk.size):
            pair = nodes[2 * i - 1, j] + nodes[2 * i, j]
            kronrod += wk[i] * pair
            magnitude += wk[i] * (abs(nodes[2 * i - 1, j]) + abs(nodes[2 * i, j]))
            if wg[i] != 0.0:
                gauss += wg[i] * pair
        result[slot, j] = half * kronrod
        result[slot, N_INTEGRALS + j] = abs(half * (kronrod - gauss))
        result[slot, 2 * N_INTEGRALS + j] = abs(half) * magnitude
    return least


@numba.njit(cache=True)
def _integrate(omega_start, omega_end, cone, fraction, P, kind, dk, dc, params, on_idler, target_cone, scratch,
               totals, accepted):
    """Adaptive Gauss–Kronrod of the five integrals from ``omega_start`` to ``omega_end`` into ``totals``.

    The accepted panels' ends, in order from ``omega_start``, go to ``accepted`` (their count is
    returned). Returns -1 where it cannot: a net torque toward synchronism at a node below
    ``STALL_FRACTION`` of the cone torque, a non-finite value, or more than ``MAX_PANELS`` panels.
    """
    low, high = min(omega_start, omega_end), max(omega_start, omega_end)
    edges = np.empty(3 + KINKS_PER_TERM * (params.shape[0] - kind.shape[0]))
    n_edges = panel_edges(low, high, kind.shape[0], params, edges)
    nodes = np.empty((_MAX_NODES, N_INTEGRALS))
    # a stack of evaluated panels, the next one in speed order on top
    size = MAX_PANELS + 2
    stack_a = np.empty(size)
    stack_b = np.empty(size)
    stack = np.empty((size, 3 * N_INTEGRALS))
    floor = STALL_FRACTION * abs(cone)
    scale = np.zeros(N_INTEGRALS)
    evaluated = 0
    top = 0
    rising = omega_end > omega_start
    span = high - low
    for p in range(n_edges - 2, -1, -1):  # panel p in the order of travel; pushed from the far end
        if rising:
            a, b = edges[p], edges[p + 1]
        else:
            a, b = edges[n_edges - 1 - p], edges[n_edges - 2 - p]
        stack_a[top], stack_b[top] = a, b
        least = _panel(a, b, abs(b - a) > WIDE_PANEL * span, cone, fraction, P, kind, dk, dc, params, on_idler,
                       target_cone, scratch, nodes, stack, int(top))  # int(): numba may type top as Literal[int](0)
        evaluated += 1
        if not least > floor:
            return -1
        for j in range(N_INTEGRALS):
            scale[j] += stack[top, 2 * N_INTEGRALS + j]
        top += 1
    for j in range(N_INTEGRALS):
        totals[j] = 0.0
    n_accepted = 0
    while top > 0:
        top -= 1
        a, b = stack_a[top], stack_b[top]
        share = abs(b - a) / span
        converged = True
        for j in range(N_INTEGRALS):
            if not stack[top, N_INTEGRALS + j] <= PANEL_TOLERANCE * scale[j] * share:
                converged = False
        if converged:
            for j in range(N_INTEGRALS):
                totals[j] += stack[top, j]
            accepted[n_accepted] = b
            n_accepted += 1
            continue
        if evaluated + 2 > MAX_PANELS:
            return -1
        middle = 0.5 * (a + b)
        wide = abs(middle - a) > WIDE_PANEL * span
        for lo, hi in ((middle, b), (a, middle)):  # the far half first: the near one ends on top
            stack_a[top], stack_b[top] = lo, hi
            least = _panel(lo, hi, wide, cone, fraction, P, kind, dk, dc, params, on_idler, target_cone, scratch, nodes,
                           stack, int(top))
            evaluated += 1
            if not least > floor:
                return -1
            top += 1
    return n_accepted


@numba.njit(cache=True)
def _record_trace(t, y, omega_start, accepted, n_accepted, cone, fraction, P, kind, dk, dc, params, on_idler,
                  target_cone, scratch, times, states, phases, n_records):
    """Trace rows over phase III from its entry ``(t, y)``: the accepted panels, each split into equal
    parts with one Gauss–Kronrod 7/15 rule each, so that at least ``TRACE_ROWS`` rows are written (extra
    drag evaluations for the trace only: the phase's result is the quadrature's)."""
    parts = max(1, -(-TRACE_ROWS // max(n_accepted, 1)))
    nodes = np.empty((_MAX_NODES, N_INTEGRALS))
    result = np.empty((1, 3 * N_INTEGRALS))
    row = y.copy()
    n_records = record_row(t, row, int(SPEED_MATCHING), times, states, phases, n_records)
    time = t
    a = omega_start
    for p in range(n_accepted):
        b = accepted[p]
        for part in range(parts):
            lo = a + (b - a) * part / parts
            hi = b if part == parts - 1 else a + (b - a) * (part + 1) / parts
            _panel(lo, hi, bool(False), cone, fraction, P, kind, dk, dc, params, on_idler, target_cone, scratch,
                   nodes, result, int(0))  # bool(), int(): a literal argument would compile _panel again
            time += result[0, 0]
            row[OMEGA] = hi
            row[THETA] += result[0, 1]
            row[WORK] += result[0, 2]
            row[DRAG_INT] += result[0, 3]
            row[SLIP_DRAG_INT] += result[0, 4]
            if not (p == n_accepted - 1 and part == parts - 1):  # the exit row is the event's own
                n_records = record_row(time, row, int(SPEED_MATCHING), times, states, phases, n_records)
        a = b
    return n_records


@numba.njit(cache=True)
def speed_matching(t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, record, times, states, phases,
                   n_records):
    """Phase III from its entry at ``(t, y)`` by quadrature in ω, and its exit transition.

    Returns ``(next phase or minus an outcome, time [s], trace rows)``. Where the quadrature does not
    apply (see the module) it returns ``(SPEED_MATCHING, t, n_records)`` with nothing changed, and the
    caller integrates the phase. Else the state at synchronism is the ODE's at its located guard
    (ω at the sleeve speed, θ and the integrals advanced, the sleeve at rest on the chamfers), and the
    model observes it and takes the transition; with ``record`` the phase's rows go to the trace.
    """
    omega_start = y[OMEGA]
    omega_end = P[P_SLEEVE_SPEED]
    if omega_start == omega_end or not constant_force_from(t, P) or C[C_FILM_ROW] >= 0.0 or C[C_RING_CONTACT] != 0.0:
        return SPEED_MATCHING, t, n_records  # (a clutch film in time: the drag is not a function of ω alone; a
        # compliant ring contact: the sleeve moves, until it has settled)
    for i in range(N_GUARDS):  # a guard armed at the entry: left to the ODE
        if C[C_GUARD_OFFSET + i] != 0.0:
            return SPEED_MATCHING, t, n_records
    fraction = force_fraction(t, P)
    cone = C[C_CONE_DIRECTION] * P[P_CONE] * fraction  # at cone_friction: the integrands take the friction of each speed
    if cone == 0.0 or (omega_end - omega_start) * C[C_CONE_DIRECTION] <= 0.0:
        return SPEED_MATCHING, t, n_records
    totals = np.empty(N_INTEGRALS)
    accepted = np.empty(MAX_PANELS + 1)
    n_accepted = _integrate(omega_start, omega_end, cone, fraction, P, kind, dk, dc, params, on_idler, target_cone,
                            scratch, totals, accepted)
    if n_accepted < 0:
        return SPEED_MATCHING, t, n_records
    duration = totals[0]
    if not (duration > 0.0 and t + duration * (1.0 + TIME_LIMIT_MARGIN) < P[P_TIME_LIMIT]):
        return SPEED_MATCHING, t, n_records
    for j in range(N_INTEGRALS):
        if not np.isfinite(totals[j]):
            return SPEED_MATCHING, t, n_records
    if record:
        n_records = _record_trace(t, y, omega_start, accepted, n_accepted, cone, fraction, P, kind, dk, dc, params,
                                  on_idler, target_cone, scratch, times, states, phases, n_records)
    t += duration
    y[OMEGA] = omega_end
    y[THETA] += totals[1]
    y[WORK] += totals[2]
    y[DRAG_INT] += totals[3]
    y[SLIP_DRAG_INT] += totals[4]
    rate = np.empty(N_STATE)
    phase = int(SPEED_MATCHING)  # int(): a constant (Literal[int]) argument would compile rhs and transition again
    drag = rhs(phase, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, rate)
    observe(phase, t, y, rate, drag, P, C)
    if record:
        n_records = record_row(t, y, phase, times, states, phases, n_records)
    return transition(phase, int(1), t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch), t, n_records
