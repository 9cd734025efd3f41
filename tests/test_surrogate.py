"""The piecewise Chebyshev surrogate of the net drag (issue 11 item 4) against the exact drag table."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from dctsync.clutch_film import film_term_row, full_film
from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.reflection import RPM, build_drag_model, net_drag, solve_free_wheel
from dctsync.shift import RTOL, shift_parameters
from dctsync.surrogate import (
    should_use_surrogate,
    surrogate_bound,
    surrogate_model,
    surrogate_statistics,
    uses_surrogate,
)
from dctsync.transmission import reference_transmission

# films steady: the surrogate approximates the whole drag, a function of the target speed alone; the default's film in
# time (FILM_IN_TIME) keeps its clutch term exact at the film state passed
TRANSMISSIONS = {variant: reference_transmission().with_values({"model_variant": variant, "clutches.*.film": "steady"})
                 for variant in ("paper", "corrected")}
TRANSMISSIONS["film in time"] = reference_transmission()
SHIFTS = TRANSMISSIONS["corrected"].adjacent_shifts()
CONES = (-60.0, -5.0, 0.0, 5.0, 60.0)


@numba.njit(cache=True)
def _drags(omegas, cones, film, kind, dk, dc, params, on_idler, target_cone, clutch_film=np.nan):
    """Net drag at ``omegas[i]`` for every cone torque of ``cones``: (speeds, cones) [N m]; ``clutch_film`` the open
    clutch's film state r_f^2 [m^2] (NaN: steady)."""
    out = np.empty((omegas.shape[0], cones.shape[0]))
    scratch = np.empty(kind.shape[0])
    for i in range(omegas.shape[0]):
        for j in range(cones.shape[0]):
            out[i, j] = net_drag(omegas[i], cones[j], film, clutch_film, kind, dk, dc, params, on_idler, target_cone,
                                 scratch)
    return out


def _model(variant, shift, temperature_c, output_speed_rpm=1500.0):
    transmission = TRANSMISSIONS[variant]
    engaged, target = transmission.shift_pair(shift)
    return build_drag_model(transmission, target, engaged, output_speed_rpm * RPM, temperature_c)


def _speeds(model, stats, seed):
    """A dense grid of the surrogate's range, random speeds in it, and the kinks with their neighbours."""
    rng = np.random.default_rng(seed)
    kinks = model.kinks
    return np.concatenate([np.linspace(stats["low"], stats["high"], 20001),
                           rng.uniform(stats["low"], stats["high"], 2000),
                           kinks, np.nextafter(kinks, -np.inf), np.nextafter(kinks, np.inf)])


@pytest.mark.parametrize("variant", ["paper", "corrected"])
@pytest.mark.parametrize("shift", SHIFTS)
@pytest.mark.parametrize("temperature_c", [-20.0, 0.0, 40.0, 100.0])
def test_surrogate_is_within_its_stated_bound(variant, shift, temperature_c):
    # Over the whole range (a grid much finer than the build's checks, random speeds, every kink and
    # the doubles either side of it), both film states and cone torques of both signs and zero.
    model = _model(variant, shift, temperature_c)
    surrogate = surrogate_model(model)
    stats = surrogate_statistics(surrogate)
    bound = surrogate_bound(surrogate)
    omegas = _speeds(model, stats, seed=len(shift) + int(temperature_c) + 100)
    cones = np.array(CONES)
    scale = 0.0
    for film in (True, False):
        exact = _drags(omegas, cones, film, *model.arrays)
        approximate = _drags(omegas, cones, film, *surrogate.arrays)
        assert np.abs(approximate - exact).max() <= bound
        scale = max(scale, np.abs(exact).max())
    # the bound is useful: the tolerance of the build (1e-12 of the drag's scale, at least 1e-11 N m),
    # with the safety factor and some room
    assert 0.0 < bound <= 1e-11 * scale + 1e-10
    assert stats["low"] < model.sleeve_speed < stats["high"]


@pytest.mark.parametrize("shift", ["4-3", "2-1", "3-4", "5-6"])
@pytest.mark.parametrize("temperature_c", [-10.0, 40.0, 100.0])
def test_a_film_in_time_keeps_its_clutch_exact_within_the_bound(shift, temperature_c):
    # The default's open clutch carries its film in time: the surrogate approximates every other term and evaluates
    # that clutch at the film state the engine passes (dry, partial, full, steady), within its bound of the exact
    # table at each; the change with the film state is the exact clutch's, to rounding.
    model = _model("film in time", shift, temperature_c)
    n = model.kind.size
    row = film_term_row(model.table, n)
    assert row >= 0
    surrogate = surrogate_model(model)
    stats = surrogate_statistics(surrogate)
    bound = surrogate_bound(surrogate)
    assert 0.0 < bound < 1e-9
    omegas = _speeds(model, stats, seed=len(shift) + int(temperature_c) + 7)[::4]
    cones = np.array(CONES)
    full = full_film(model.table, row)
    changes = []
    for clutch_film in (0.0, 0.3 * full, full, np.nan):
        for film in (True, False):
            exact = _drags(omegas, cones, film, *model.arrays, clutch_film)
            approximate = _drags(omegas, cones, film, *surrogate.arrays, clutch_film)
            assert np.abs(approximate - exact).max() <= bound
            changes.append((exact, approximate))
    (exact_dry, approximate_dry), (exact_full, approximate_full) = changes[0], changes[4]
    scale = np.abs(exact_full).max() + np.abs(exact_dry).max()
    assert np.allclose(approximate_full - approximate_dry, exact_full - exact_dry, rtol=0.0, atol=2 * bound + 1e-14 * scale)
    assert np.abs(exact_full - exact_dry).max() > 1e-3  # N m: the film state matters


def test_mesh_term_is_exact():
    # The cone torque enters only through the mesh, which the surrogate evaluates exactly: once the
    # torque through the mesh keeps its sign, the net drag's change with the cone torque is the exact
    # table's, -sign(omega) m (C1 - C2), to rounding (an approximated mesh would differ by its error).
    model = _model("corrected", "4-3", 40.0)
    surrogate = surrogate_model(model)
    stats = surrogate_statistics(surrogate)
    omegas = np.random.default_rng(3).uniform(stats["low"], stats["high"], 3000)
    cones = np.array([-80.0, -50.0, 50.0, 80.0])  # beyond any idler drag of this case (a few N m)
    for film in (True, False):
        exact = _drags(omegas, cones, film, *model.arrays)
        approximate = _drags(omegas, cones, film, *surrogate.arrays)
        for first, second in ((0, 1), (2, 3)):
            assert np.allclose(approximate[:, first] - approximate[:, second], exact[:, first] - exact[:, second],
                               rtol=0.0, atol=1e-13)
        # and that change is not zero: the mesh acts
        assert np.all(np.abs(exact[:, 3] - exact[:, 2]) > 1e-3)


@pytest.mark.parametrize("variant", ["paper", "corrected"])
def test_outside_its_range_the_table_is_exact(variant):
    # Below and above the equilibrium bracket, and at NaN, the surrogate table evaluates the exact terms
    # it keeps: bit for bit the exact table (no extrapolation of a panel).
    model = _model(variant, "2-1", 0.0)
    surrogate = surrogate_model(model)
    stats = surrogate_statistics(surrogate)
    span = stats["high"] - stats["low"]
    omegas = np.concatenate([np.linspace(stats["low"] - span, np.nextafter(stats["low"], -np.inf), 500),
                             np.linspace(np.nextafter(stats["high"], np.inf), stats["high"] + span, 500)])
    for film in (True, False):
        exact = _drags(omegas, np.array(CONES), film, *model.arrays)
        approximate = _drags(omegas, np.array(CONES), film, *surrogate.arrays)
        assert np.array_equal(approximate, exact)
    assert np.isnan(_drags(np.array([np.nan]), np.array([0.0]), True, *surrogate.arrays)[0, 0])


def test_surrogate_is_flagged_and_never_the_default():
    # build_drag_model is exact; only surrogate_model gives a surrogate, on a copy, and says so.
    model = _model("corrected", "3-4", 40.0)
    table = model.table.copy()
    surrogate = surrogate_model(model)
    assert not uses_surrogate(model) and surrogate_bound(model) == 0.0
    assert uses_surrogate(surrogate) and surrogate_bound(surrogate) > 0.0
    assert np.array_equal(model.table, table)
    assert surrogate_model(surrogate) is surrogate
    assert np.array_equal(surrogate.params, model.params) and np.array_equal(surrogate.kinks, model.kinks)
    assert not should_use_surrogate(1) and not should_use_surrogate(1, exact_cpu_s=1.0)
    assert should_use_surrogate(1000) and should_use_surrogate(2, exact_cpu_s=1.0)
    assert not should_use_surrogate(5, exact_cpu_s=1e-4)


def test_free_wheel_on_the_surrogate():
    # The free-wheel solver evaluates the table too: its root moves by at most the bound over the slope.
    model = _model("corrected", "4-3", 40.0)
    surrogate = surrogate_model(model)
    exact = solve_free_wheel(model)
    approximate = solve_free_wheel(surrogate)
    h = 1e-3
    slope = abs(_drags(np.array([exact + h]), np.array([0.0]), True, *model.arrays)[0, 0]
                - _drags(np.array([exact - h]), np.array([0.0]), True, *model.arrays)[0, 0]) / (2 * h)
    assert abs(approximate - exact) <= 2.0 * surrogate_bound(surrogate) / slope + 1e-12 * abs(exact)


ENGINE_CASES = [
    ("corrected", "4-3", 40.0, 1500.0, 1000.0), ("corrected", "2-1", -20.0, 800.0, 1500.0),
    ("corrected", "1-2", 100.0, 3000.0, 400.0), ("corrected", "5-6", 0.0, 2500.0, 2000.0),
    ("corrected", "6-5", 40.0, 4000.0, 3000.0), ("corrected", "3-2", 100.0, 1200.0, 60.0),
    ("paper", "4-3", 40.0, 1500.0, 1000.0), ("paper", "2-3", -20.0, 2000.0, 800.0),
    ("paper", "5-4", 100.0, 3500.0, 2500.0), ("paper", "3-4", 0.0, 1000.0, 150.0),
    ("film in time", "4-3", 40.0, 1500.0, 1000.0), ("film in time", "2-1", -10.0, 800.0, 1500.0),
    ("film in time", "3-4", 60.0, 2000.0, 400.0), ("film in time", "6-5", 0.0, 4000.0, 3000.0),
]


@pytest.mark.parametrize("variant, shift, temperature_c, output_speed_rpm, force_n", ENGINE_CASES)
def test_engine_run_on_the_surrogate_matches_the_exact_table(variant, shift, temperature_c, output_speed_rpm,
                                                             force_n):
    # The compiled engine on the surrogate table. At rtol 1e-12 the integrator's own error is far below
    # the surrogate's effect, which is then seen alone: the same outcome and reason, every event time
    # within 1e-9 s of the exact table's (measured: at most 8.4e-12 s). At the engine's rtol 1e-9 a change
    # of the drag at the 1e-11 level can still move an accepted step, so the event times differ by up to
    # the engine's own error: the same outcomes, times within issue 11's accuracy target of 1e-7 of the
    # run's duration (measured: at most 7.3e-8, the 5-4 clash; the exact table's own error against rtol
    # 1e-12 is up to 4.5e-8 here).
    transmission = TRANSMISSIONS[variant]
    engaged, target = transmission.shift_pair(shift)
    sleeve = output_speed_rpm * RPM
    model = build_drag_model(transmission, target, engaged, sleeve, temperature_c)
    surrogate = surrogate_model(model)
    free_wheel = solve_free_wheel(model)
    P = shift_parameters(transmission, target, sleeve, sleeve_force_n=force_n)
    atol = hybrid.absolute_tolerances(sleeve, 0.5 * P[hybrid.P_INERTIA] * (free_wheel - sleeve) ** 2)
    entries = slice(hybrid.C_ENTRY_TIME + 1, hybrid.C_ENTRY_TIME + 8)
    for rtol in (1e-12, RTOL["compiled"]):
        (outcome, C, *_), (outcome_s, C_s, *_) = (compiled.simulate(free_wheel, P, m.arrays, rtol, atol, False, 1)
                                                  for m in (model, surrogate))
        assert outcome == outcome_s and C[hybrid.C_REASON] == C_s[hybrid.C_REASON]
        assert np.array_equal(C[entries] >= 0.0, C_s[entries] >= 0.0)
        times = np.r_[C[entries], C[hybrid.C_END_TIME]]
        times_s = np.r_[C_s[entries], C_s[hybrid.C_END_TIME]]
        tolerance = 1e-9 if rtol == 1e-12 else 1e-7 * C[hybrid.C_END_TIME]
        assert np.abs(times - times_s).max() <= tolerance
