"""Speed matching by quadrature in the gear's speed (``dctsync.engine.quadrature``, issue 11 item 2).

The quadrature against an independent one (scipy's QUADPACK), against the compiled engine's own ODE
at rtol 1e-12, against the closed form of a constant drag, and its fallbacks to the ODE (force not
constant over the phase, the time limit inside the phase, a net torque near zero) against the ODE.

The ODE path of the same engine is forced with a first-order force law of time constant 1e-300 s
and dead time -1 s: its force fraction is exactly 1.0 at every t >= 0 (the constant law's), so the
physics is bit for bit the constant law's, but the quadrature never applies to a first-order law.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.engine import quadrature
from dctsync.reflection import RPM
from dctsync.shift import RTOL, _drag_model, shift_parameters

SPREAD = [(shift, temperature, speed) for shift in ("4-3", "3-4", "2-1", "5-6", "1-2", "6-5")
          for temperature, speed in ((40.0, 1500.0), (80.0, 3000.0))]

@pytest.fixture(scope="module")
def reference(steady_reference):
    """The reference with its open clutches' films steady: this module tests machinery for a drag of the speed alone."""
    return steady_reference



def case(reference, shift, temperature_c, output_speed_rpm=1500.0, **options):
    """(drag model, P, start speed, atol) as ``simulate_shift`` builds them."""
    engaged, target = reference.shift_pair(shift)
    sleeve = output_speed_rpm * RPM
    model, free_wheel, *_ = _drag_model(reference, target, engaged, sleeve, temperature_c)
    P = shift_parameters(reference, target, sleeve, **options)
    atol = hybrid.absolute_tolerances(sleeve, 0.5 * P[hybrid.P_INERTIA] * (free_wheel - sleeve) ** 2)
    return model, P, free_wheel, atol


def by_ode(P):
    """``P`` with a force law the quadrature leaves to the ODE and the constant law's force, exactly."""
    forced = P.copy()
    forced[hybrid.P_PROFILE] = hybrid.FIRST_ORDER_FORCE
    forced[hybrid.P_TIME_CONSTANT] = 1e-300
    forced[hybrid.P_DEAD_TIME] = -1.0
    assert hybrid.force_fraction(0.0, forced) == 1.0 and not quadrature.constant_force_from(0.0, forced)
    return forced


def run(model, P, start, atol, rtol=RTOL["compiled"]):
    return compiled.simulate(start, P, model.arrays, rtol, atol, True, 20_000)


def speed_matching_exit(result):
    """(duration of III [s], state at its exit event) from a recorded run."""
    _, C, _, times, states, phases, n = result
    last = np.flatnonzero(phases[:n] == hybrid.SPEED_MATCHING)[-1]
    return times[last] - C[hybrid.C_ENTRY_TIME + hybrid.SPEED_MATCHING], states[last]


def speed_matching_entry(result):
    """State at the entry of III from a recorded run."""
    _, _, _, _, states, phases, n = result
    return states[np.flatnonzero(phases[:n] == hybrid.SPEED_MATCHING)[0]]


@pytest.mark.parametrize(("shift", "temperature", "speed"), SPREAD)
def test_quadrature_matches_quadpack_on_the_drag_model(reference, shift, temperature, speed):
    # The five integrals of phase III against scipy's adaptive QUADPACK at epsrel 2e-14 with the
    # model's kinks as break points: the same integrands, an independent rule and subdivision.
    model, P, start, atol = case(reference, shift, temperature, speed)
    C = run(model, P, start, atol)[1]
    sleeve = P[hybrid.P_SLEEVE_SPEED]
    entry = C[hybrid.C_SLIP_MATCH_START] + sleeve
    cone = C[hybrid.C_CONE_DIRECTION] * P[hybrid.P_CONE]
    totals, accepted = np.empty(quadrature.N_INTEGRALS), np.empty(quadrature.MAX_PANELS + 1)
    scratch = np.empty(model.kind.size)
    assert quadrature._integrate(entry, sleeve, cone, 1.0, P, *model.arrays, scratch, totals, accepted) > 0

    inertia = P[hybrid.P_INERTIA]

    def drag(w):
        return hybrid.drag_torque(w, cone, False, np.nan, P, *model.arrays, scratch)

    integrands = (lambda w: inertia / (cone + drag(w)),
                  lambda w: (w - sleeve) * inertia / (cone + drag(w)),
                  lambda w: P[hybrid.P_CONE] * abs(w - sleeve) * inertia / (cone + drag(w)),
                  lambda w: drag(w) * inertia / (cone + drag(w)),
                  lambda w: (w - sleeve) * drag(w) * inertia / (cone + drag(w)))
    low, high = sorted((entry, sleeve))
    kinks = [k for k in model.kinks if low < k < high] or None
    for j, integrand in enumerate(integrands):
        value, _ = quad(integrand, low, high, points=kinks, epsabs=0.0, epsrel=2e-14, limit=500)
        assert totals[j] == pytest.approx(value if entry < sleeve else -value, rel=1e-12, abs=0.0), j


@pytest.mark.parametrize(("shift", "temperature", "speed"), SPREAD)
def test_quadrature_matches_the_ode_at_rtol_1e12(reference, shift, temperature, speed):
    # Phase III by quadrature at the engine's rtol 1e-10 against the same phase by the compiled ODE at
    # rtol 1e-12 (absolute tolerances 1e-3 of the engine's): time within 5e-9 relative, θ within 1e-9 of its
    # turn, the cone work too; the drag integrals, which can nearly cancel, within 1e-9 of their scales (the
    # cone torque times the duration, the cone work). Measured worst time: 1.9e-9 (3->4 at 40 °C), 8e-10
    # before the fluid's Vogel constant moved by 14 ulps (its closed form): at this level the difference
    # follows the last digits of the drag, so the bound leaves a factor of 2.5 (the engine's own target is 1e-7).
    model, P, start, atol = case(reference, shift, temperature, speed)
    fast, exact = run(model, P, start, atol), run(model, by_ode(P), start, atol * 1e-3, rtol=1e-12)
    assert fast[0] == exact[0] == hybrid.ENGAGED
    (duration, state), (duration_ode, state_ode) = speed_matching_exit(fast), speed_matching_exit(exact)
    assert duration == pytest.approx(duration_ode, rel=5e-9)
    turned = state_ode[hybrid.THETA] - speed_matching_entry(exact)[hybrid.THETA]
    assert state[hybrid.THETA] == pytest.approx(state_ode[hybrid.THETA], abs=1e-9 * abs(turned))
    assert state[hybrid.WORK] == pytest.approx(state_ode[hybrid.WORK], rel=1e-9)
    assert state[hybrid.DRAG_INT] == pytest.approx(state_ode[hybrid.DRAG_INT], abs=1e-9 * P[hybrid.P_CONE] * duration)
    assert state[hybrid.SLIP_DRAG_INT] == pytest.approx(state_ode[hybrid.SLIP_DRAG_INT], abs=1e-9 * state[hybrid.WORK])
    # the exit is the model's transition either way: same outcome, reason and peak drag of III
    assert fast[1][hybrid.C_REASON] == exact[1][hybrid.C_REASON]
    # (sampled up to the exit speed, which the ODE's event puts just past synchronism)
    assert fast[1][hybrid.C_PEAK_DRAG] == pytest.approx(exact[1][hybrid.C_PEAK_DRAG], rel=1e-9)
    assert fast[1][hybrid.C_PEAK_POWER] == pytest.approx(exact[1][hybrid.C_PEAK_POWER], rel=1e-9)


@pytest.mark.parametrize("drag", [2.0, -1.5])
def test_constant_drag_has_the_closed_form(reference, drag):
    # T_D constant: the speed is linear in time, t = I |slip0| / |T_C + T_D| toward synchronism (Socin &
    # Walters), theta = slip0 t / 2, the cone work W = T_C |slip0| t / 2 = ½ I slip0² + T_D slip0 t / 2,
    # ∫ T_D dt = T_D t. The integrands are linear in ω, so Gauss-Kronrod is exact to rounding.
    model, P, start, atol = case(reference, "4-3", 40.0, drag=drag)
    assert P[hybrid.P_CONSTANT_FLAG] == 1.0
    result = run(model, P, start, atol)
    duration, state = speed_matching_exit(result)
    C = result[1]
    slip = C[hybrid.C_SLIP_MATCH_START]
    net = C[hybrid.C_CONE_DIRECTION] * P[hybrid.P_CONE] + P[hybrid.P_CONSTANT_DRAG]
    expected = -P[hybrid.P_INERTIA] * slip / net
    assert duration == pytest.approx(expected, rel=1e-12)
    turned = state[hybrid.THETA] - speed_matching_entry(result)[hybrid.THETA]
    assert turned == pytest.approx(0.5 * slip * expected, rel=1e-12)
    work = 0.5 * P[hybrid.P_INERTIA] * slip ** 2 + P[hybrid.P_CONSTANT_DRAG] * 0.5 * slip * expected
    assert state[hybrid.WORK] == pytest.approx(work, rel=1e-12)
    assert state[hybrid.WORK] == pytest.approx(P[hybrid.P_CONE] * abs(slip) * 0.5 * expected, rel=1e-12)
    assert state[hybrid.DRAG_INT] == pytest.approx(P[hybrid.P_CONSTANT_DRAG] * expected, rel=1e-12)
    assert state[hybrid.SLIP_DRAG_INT] == pytest.approx(P[hybrid.P_CONSTANT_DRAG] * 0.5 * slip * expected, rel=1e-12)


def test_force_constant_over_the_phase_only_for_the_laws_that_hold_it():
    P = np.zeros(hybrid.N_PARAMS)
    assert quadrature.constant_force_from(0.0, P)  # the constant law
    P[hybrid.P_PROFILE], P[hybrid.P_DEAD_TIME], P[hybrid.P_RISE_TIME] = hybrid.RAMP_FORCE, 0.01, 0.02
    assert not quadrature.constant_force_from(0.02, P) and quadrature.constant_force_from(0.04, P)
    P[hybrid.P_PROFILE], P[hybrid.P_TIME_CONSTANT] = hybrid.FIRST_ORDER_FORCE, 0.01
    assert not quadrature.constant_force_from(10.0, P)
    P[hybrid.P_PROFILE], P[hybrid.P_TABLE_POINTS] = hybrid.TABLE_FORCE, 3
    P[hybrid.P_TABLE_TIMES:hybrid.P_TABLE_TIMES + 3] = (0.0, 0.05, 0.1)
    P[hybrid.P_TABLE_FRACTIONS:hybrid.P_TABLE_FRACTIONS + 3] = (0.5, 1.0, 1.0)
    assert not quadrature.constant_force_from(0.04, P)
    assert quadrature.constant_force_from(0.05, P) and quadrature.constant_force_from(0.2, P)
    P[hybrid.P_TABLE_FRACTIONS + 2] = 0.8  # falls again after 0.05 s
    assert not quadrature.constant_force_from(0.07, P) and quadrature.constant_force_from(0.1, P)


def _same_run(a, b):
    """Two compiled runs bit for bit alike: outcome, context, final state and trace."""
    assert a[0] == b[0] and a[6] == b[6]
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[2], b[2])
    np.testing.assert_array_equal(a[3][:a[6]], b[3][:b[6]])
    np.testing.assert_array_equal(a[4][:a[6]], b[4][:b[6]])


def test_time_limit_inside_speed_matching_falls_back_to_the_ode(reference):
    model, P, start, atol = case(reference, "4-3", 40.0)
    C = run(model, P, start, atol)[1]
    entry, exit_ = C[hybrid.C_ENTRY_TIME + 3], C[hybrid.C_ENTRY_TIME + 4]
    P[hybrid.P_TIME_LIMIT] = 0.5 * (entry + exit_)
    result = run(model, P, start, atol)
    assert result[0] == hybrid.TIMEOUT and result[1][hybrid.C_REASON] == 8
    assert result[1][hybrid.C_END_TIME] == pytest.approx(P[hybrid.P_TIME_LIMIT], abs=1e-12)
    _same_run(result, run(model, by_ode(P), start, atol))


@pytest.mark.parametrize("margin", [0.005, 0.02])
def test_net_torque_near_zero_falls_back_to_the_ode(reference, margin):
    # A constant drag that leaves a net torque toward synchronism of `margin` of the cone torque: below
    # STALL_FRACTION (1 %) the quadrature leaves the phase to the ODE, which decides (here the time
    # limit, 2 s, with a stalled gear: reason 9), bit for bit as without the quadrature; above it the
    # quadrature takes the phase and the closed form holds.
    model, P, start, atol = case(reference, "4-3", 40.0, drag=2.0, time_limit_s=2.0)
    cone = P[hybrid.P_CONE]
    slip = start - P[hybrid.P_SLEEVE_SPEED]
    P[hybrid.P_CONSTANT_DRAG] = np.sign(slip) * (1.0 - margin) * cone  # against the cone, which opposes the slip
    fast, ode = run(model, P, start, atol), run(model, by_ode(P), start, atol)
    assert fast[0] == ode[0] and fast[1][hybrid.C_REASON] == ode[1][hybrid.C_REASON]
    if margin < hybrid.STALL_FRACTION:
        _same_run(fast, ode)
        assert fast[1][hybrid.C_REASON] == 9
    else:
        duration, _ = speed_matching_exit(fast)
        entry_slip = fast[1][hybrid.C_SLIP_MATCH_START]  # the constant drag acts in I and II too
        assert duration == pytest.approx(P[hybrid.P_INERTIA] * abs(entry_slip) / (margin * cone), rel=1e-12)


@pytest.mark.parametrize("law", [{"law": "ramp", "rise_time_s": 0.001, "dead_time_s": 0.0005},
                                 {"law": "table", "force_table_times_s": [0.0, 0.001, 0.002],
                                  "force_table_fractions": [0.3, 1.2, 0.9]}])
def test_force_law_constant_from_the_entry_on_matches_the_reference_at_rtol_1e12(reference, law):
    # A ramp that has risen, or a table that holds its last value, before the ring blocks: the force
    # fraction is constant over III (0.9 for the table), so the quadrature takes it; against the
    # reference integrator (DOP853) at rtol 1e-12, within 1e-9 as against the compiled ODE. Measured: 5e-11
    # (time), 9e-11 (work and drag integrals).
    from dctsync.engine import reference as reference_engine
    from dctsync.shift import force_law

    actuator = force_law(reference, law)
    model, P, start, atol = case(reference, "4-3", 40.0, actuator=actuator)
    fast = run(model, P, start, atol)
    entry = fast[1][hybrid.C_ENTRY_TIME + hybrid.SPEED_MATCHING]
    assert quadrature.constant_force_from(entry, P)
    exact = reference_engine.simulate(start, P, model.arrays, 1e-12, atol * 1e-3, True)
    assert fast[0] == exact[0] == hybrid.ENGAGED and fast[1][hybrid.C_REASON] == exact[1][hybrid.C_REASON]
    (duration, state), (duration_ode, state_ode) = speed_matching_exit(fast), speed_matching_exit(exact)
    assert duration == pytest.approx(duration_ode, rel=1e-9)
    assert state[hybrid.WORK] == pytest.approx(state_ode[hybrid.WORK], rel=1e-9)
    assert state[hybrid.DRAG_INT] == pytest.approx(state_ode[hybrid.DRAG_INT], abs=1e-9 * P[hybrid.P_CONE] * duration)
    assert state[hybrid.SLIP_DRAG_INT] == pytest.approx(state_ode[hybrid.SLIP_DRAG_INT], abs=1e-9 * state[hybrid.WORK])


@pytest.mark.parametrize(("shift", "temperature", "speed"), SPREAD)
def test_peak_drag_of_speed_matching_is_the_model_rule_in_both_engines(reference, shift, temperature, speed):
    # The peak drag of III is _peak_drag's 65 samples from the entry speed to the exit speed, at the cone torque
    # of the exit. The quadrature's exit is the sleeve speed exactly, with the entry's cone torque (constant
    # force): its peak is the stall scan's (C_SCAN_PEAK), bit for bit the rule recomputed. The compiled ODE's
    # exit is just past synchronism (its Newton aims past the crossing): the rule evaluated there; the
    # reference engine's is wherever scipy's root finder puts it: either way the rule, bit for bit.
    from dctsync.engine import reference as reference_engine

    model, P, start, atol = case(reference, shift, temperature, speed)
    scratch = np.empty(model.kind.size)
    fast, ode = run(model, P, start, atol), run(model, by_ode(P), start, atol)
    scipy_run = reference_engine.simulate(start, P, model.arrays, RTOL["reference"], atol, True)
    sleeve = P[hybrid.P_SLEEVE_SPEED]
    exits = [speed_matching_exit(result)[1][hybrid.OMEGA] for result in (fast, ode, scipy_run)]
    assert exits[0] == sleeve and exits[1] != sleeve
    for result, exit_speed in zip((fast, ode, scipy_run), exits):
        C = result[1]
        cone = C[hybrid.C_CONE_DIRECTION] * P[hybrid.P_CONE]
        assert C[hybrid.C_SCAN_CONE] == cone
        peak = hybrid._peak_drag(C[hybrid.C_SLIP_MATCH_START] + sleeve, exit_speed, cone, 1.0, P, *model.arrays,
                                 scratch)  # the constant force: fraction 1
        assert C[hybrid.C_PEAK_DRAG] == peak
    assert fast[1][hybrid.C_SCAN_PEAK] == fast[1][hybrid.C_PEAK_DRAG]


@pytest.mark.parametrize(("shift", "temperature", "speed"), SPREAD)
def test_panel_edges_are_the_closed_form_kinks_of_drag_kinks(reference, shift, temperature, speed):
    # One rule for the kinks: the quadrature's interior panel edges are the closed-form kinks strictly inside
    # the interval, sorted and distinct, and each is one of the model's kinks (drag_kinks, which adds the clutch's
    # scanned branch changes over the equilibrium bracket).
    from dctsync.reflection import KINKS_PER_TERM, closed_form_kinks

    model, P, start, atol = case(reference, shift, temperature, speed)
    table, n = model.table, model.kind.size
    low, high = model.equilibrium_bracket()
    edges = np.empty(3 + KINKS_PER_TERM * (table.shape[0] - n))
    count = quadrature.panel_edges(low, high, n, table, edges)
    kinks = np.empty(1 + KINKS_PER_TERM * (table.shape[0] - n))
    closed = kinks[:closed_form_kinks(table, n, low, high, kinks)]
    interior = np.unique(closed[(closed > low) & (closed < high)])
    assert interior.size >= 3  # zero slips, bearing thresholds, windage transitions
    np.testing.assert_array_equal(edges[:count], np.concatenate([[low], interior, [high]]))
