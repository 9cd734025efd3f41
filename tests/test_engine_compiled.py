"""The compiled integrator's own contract (:mod:`dctsync.engine.compiled`): where its events end, what a run costs.

The reference 4→3 shift at 40 °C, 1500 rpm (``benchmarks/bench_engine.py``'s case), summary and trace.
"""

from __future__ import annotations

import numpy as np
import pytest

from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.reflection import RPM
from dctsync.shift import RTOL, _drag_model, shift_parameters


@pytest.fixture(scope="module")
def run(reference):
    """(P, outcome, C, trace times, states, phases) of the 4→3 at 40 °C, 1500 rpm, every step recorded."""
    engaged, target = reference.shift_pair("4-3")
    sleeve = 1500.0 * RPM
    model, initial, *_ = _drag_model(reference, target, engaged, sleeve, 40.0)  # initial: the free wheel
    P = shift_parameters(reference, target, sleeve)
    atol = hybrid.absolute_tolerances(sleeve, 0.5 * P[hybrid.P_INERTIA] * (initial - sleeve) ** 2)
    outcome, C, _, times, states, phases, n = compiled.simulate(initial, P, model.arrays, RTOL["compiled"], atol,
                                                                True, 10_000)
    return P, int(outcome), C, times[:n], states[:n], phases[:n]


def test_events_end_a_step_within_the_event_tolerance_past_the_guard_crossing(run):
    """The state at an event is a Runge–Kutta step that ends past its guard's zero by at most
    ``EVENT_TIME_TOLERANCE`` (the guard's distance over its rate): here the sleeve reaching the cone
    (end of I) and full engagement (end of the engagement travel), the guards ``x - station``."""
    P, outcome, C, times, states, phases = run
    assert hybrid.OUTCOMES[outcome] == "engaged"
    for phase, station in ((hybrid.FREE_TRAVEL, P[hybrid.P_X_CONE]), (hybrid.ENGAGEMENT, C[hybrid.C_X_END])):
        last = np.flatnonzero(phases == phase)[-1]  # the event's row, recorded before the transition
        past = states[last, hybrid.X] - station
        speed = states[last, hybrid.V]
        assert speed > 0.0
        assert 0.0 < past <= speed * compiled.EVENT_TIME_TOLERANCE, (phase, past, speed)


def test_the_4_3_takes_few_steps_outside_speed_matching(run):
    """A cost limit, not a time: the trace rows of the 4→3 outside speed matching (phase III, stepped by the ODE
    with the film in time, has its own limit below), one per accepted step and one per event. Measured 40: 34
    accepted steps and 6 events."""
    *_, phases = run
    assert np.count_nonzero(phases != hybrid.SPEED_MATCHING) <= 44


@pytest.mark.parametrize("rate", [50.0, -50.0])
def test_a_step_rejected_across_a_kink_is_retried_to_end_just_past_the_first(rate):
    """``_past_kink`` on a step whose gear speed moves at a constant rate (every stage's derivative ``rate``, so
    the continuous extension is the straight line): the retry ends ``KINK_MARGIN`` of the step past the first
    kink between the step's ends, whichever way the speed moves; a step that crosses none keeps its length."""
    h, start = 0.01, 100.0
    y = np.zeros(hybrid.N_STATE)
    y[hybrid.OMEGA] = start
    y_new = y.copy()
    y_new[hybrid.OMEGA] = start + rate * h
    k = np.full((7, hybrid.N_STATE), rate)
    work = np.empty(hybrid.N_STATE)
    sign = np.sign(rate)
    kinks = start + sign * np.array([0.4, 0.2, 0.8, -0.1, 1.5]) * abs(rate) * h  # crossed at 0.2, 0.4, 0.8 of h
    retry = compiled._past_kink(y, k, h, y_new, kinks, kinks.size, work)
    assert retry / h == pytest.approx(0.2 + compiled.KINK_MARGIN, abs=1e-3 * compiled.KINK_MARGIN)
    assert sign * (start + rate * retry - kinks[1]) > 0.0  # past the kink, not short of it
    assert compiled._past_kink(y, k, h, y_new, kinks[3:], 2, work) == h


def test_the_4_3_crosses_the_drag_kinks_of_phases_iii_and_iv_in_few_steps(run):
    """A cost limit, not a time: the trace rows (accepted steps and events) of the 4→3's phases III and IV, which
    the bearings' thresholds and ramp edges and the zero slip cross. Measured 27 (16 and 9 accepted steps and two
    events); 38 before a step rejected across a kink was retried to end just past it (25 and 11)."""
    *_, phases = run
    assert np.count_nonzero((phases == hybrid.SPEED_MATCHING) | (phases == hybrid.UNBLOCKING)) <= 30
