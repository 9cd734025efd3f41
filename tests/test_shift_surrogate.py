"""simulate_shift and the drag surrogate (issue 11 item 4): automatic only where a case repeats."""

from __future__ import annotations

import itertools
import math

import pytest

from dctsync import shift
from dctsync.shift import simulate_shift
from dctsync.surrogate import BUILD_CPU_S
from dctsync.transmission import reference_transmission


@pytest.fixture(scope="module")
def reference(steady_reference):
    """The reference with its open clutches' films steady: this module tests machinery for a drag of the speed alone."""
    return steady_reference



@pytest.fixture
def clock(monkeypatch):
    """``time.process_time`` in shift.py advancing TICK per reading: each exact run then costs TICK."""
    ticks = itertools.count()
    monkeypatch.setattr(shift.time, "process_time", lambda: next(ticks) * TICK)


TICK = 2.0 ** -10  # [s], about 1 ms, exact in binary


def test_a_single_run_and_a_recorded_run_use_the_exact_drag(reference, clock):
    assert simulate_shift(reference, "4-3", 40.0, record=False).drag_surrogate_bound_nm is None
    for _ in range(20):
        assert simulate_shift(reference, "4-3", 40.0, record=True).drag_surrogate_bound_nm is None


def test_a_repeated_case_switches_to_the_surrogate_once_its_runs_cost_one_build(reference, clock):
    exact = simulate_shift(reference, "3-4", 40.0, record=False, surrogate=False)
    bounds = [simulate_shift(reference, "3-4", 40.0, record=False).drag_surrogate_bound_nm for _ in range(12)]
    # TICK per exact run, the first not counted (it may compile): the build pays after BUILD_CPU_S of runs
    switch = bounds.index(next(b for b in bounds if b is not None))
    assert switch == math.ceil(BUILD_CPU_S / TICK) + 1
    assert all(b is None for b in bounds[:switch]) and all(b == bounds[switch] for b in bounds[switch:])
    assert 0.0 < bounds[switch] < 1e-9  # N m, the surrogate's stated bound on the reference transmission
    approximate = simulate_shift(reference, "3-4", 40.0, record=False)
    assert approximate.outcome == exact.outcome and approximate.reason == exact.reason
    for name in ("engagement_time_s", "speed_matching_time_s", "cone_friction_work_j"):
        assert approximate.metrics[name] == pytest.approx(exact.metrics[name], rel=1e-7), name
    assert simulate_shift(reference, "3-4", 40.0, record=False, surrogate=False).drag_surrogate_bound_nm is None


def test_surrogate_true_forces_it_and_other_values_are_refused(reference):
    forced = simulate_shift(reference, "2-3", 40.0, record=False, surrogate=True)
    exact = simulate_shift(reference, "2-3", 40.0, record=False, surrogate=False)
    assert forced.drag_surrogate_bound_nm is not None and exact.drag_surrogate_bound_nm is None
    assert forced.outcome == exact.outcome
    assert forced.metrics["engagement_time_s"] == pytest.approx(exact.metrics["engagement_time_s"], rel=1e-7)
    with pytest.raises(ValueError, match="surrogate = 'yes'"):
        simulate_shift(reference, "2-3", 40.0, surrogate="yes")


def test_a_film_in_time_gets_the_surrogate_of_a_repeated_case(clock):
    # The default reference carries its open clutch's film in time: the surrogate keeps that clutch exact at the film
    # state, and the policy switches to it as for a steady film; the run ends as the exact one does, its metrics and
    # its film at the end within the engine's accuracy (1e-7).
    transmission = reference_transmission()
    exact = simulate_shift(transmission, "4-3", 40.0, record=False, surrogate=False)
    assert exact.drag_surrogate_bound_nm is None and exact.open_clutch["film"] == "dynamic"
    bounds = [simulate_shift(transmission, "4-3", 40.0, record=False).drag_surrogate_bound_nm for _ in range(12)]
    switch = bounds.index(next(b for b in bounds if b is not None))
    assert switch == math.ceil(BUILD_CPU_S / TICK) + 1
    assert 0.0 < bounds[switch] < 1e-9  # N m
    approximate = simulate_shift(transmission, "4-3", 40.0, record=False)
    assert approximate.drag_surrogate_bound_nm == bounds[switch]
    assert approximate.outcome == exact.outcome == "engaged" and approximate.reason == exact.reason
    for name in ("engagement_time_s", "speed_matching_time_s", "cone_friction_work_j", "peak_drag_nm"):
        assert approximate.metrics[name] == pytest.approx(exact.metrics[name], rel=1e-7), name
    end = "oil_fraction_end"
    assert approximate.open_clutch[end] == pytest.approx(exact.open_clutch[end], rel=1e-7)
