"""Issue 23: fits give back known parameters, with intervals that cover them as often as they say, and say when
two parameters cannot be told apart.

The data are the model's own (:mod:`dctsync.fit.predictions`) at stated true values plus Gaussian noise of a
stated standard deviation; the spin-down is integrated by scipy's ``solve_ivp`` from the drag model directly, an
integration independent of the fit's own quadrature. The full coverage count over 200 seeds is the benchmark's
(``python benchmarks/bench_fit.py --coverage 200``, docs/fit.md gives its result); here 20 seeds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dctsync.fit import fit, predictions
from dctsync.fit.fitting import CORRELATION_LIMIT
from dctsync.fit.measurements import Measurement

TRUTH = {"clutches.odd.clearance_mm": 0.12, "clutches.odd.cooling.open_flow_l_min": 0.3}
BOUNDS = {"clutches.odd.clearance_mm": (0.05, 0.5), "clutches.odd.cooling.open_flow_l_min": (0.0, 2.0)}
NOISE_NM = 0.03
SEEDS = 20


def clutch_curve(transmission, temperatures=(20.0, 60.0), points=20, torque=None, flows=None):
    slip = np.tile(np.linspace(50.0, 3000.0, points), len(temperatures))
    columns = {"slip_speed_rpm": slip, "temperature_c": np.repeat(temperatures, points).astype(float),
               "drag_torque_nm": np.zeros_like(slip) if torque is None else torque}
    if flows is not None:
        columns["supply_flow_l_min"] = flows
    m = Measurement("clutch_drag", Path("rig.csv"), columns, text={"pack": np.array(["odd"] * slip.size)})
    return m if torque is not None else predictions.clutch_drag(transmission, m)


@pytest.fixture(scope="module")
def recoveries(reference):
    truth = reference.with_values(TRUTH)
    clean = clutch_curve(truth)
    results = []
    for seed in range(SEEDS):
        noisy = clean + np.random.default_rng(1000 + seed).normal(0.0, NOISE_NM, clean.size)
        results.append(fit(reference, BOUNDS, [clutch_curve(reference, torque=noisy)], starts=1))
    return results


def test_the_95_percent_intervals_cover_the_true_values_about_95_percent_of_the_time(recoveries):
    truth = np.array(list(TRUTH.values()))
    covered = np.array([(r.intervals[:, 0] <= truth) & (truth <= r.intervals[:, 1]) for r in recoveries])
    # 20 draws of a 95 % interval: 16 or fewer covered has probability 1.6 % (binomial), so this fails on a
    # miscalibrated interval (a Wald interval at half the width covers ~67 %), not by chance; and an interval
    # that covers every time is no 95 % interval either when it is much wider than the standard error says
    assert covered.sum(axis=0).min() >= 17, covered.sum(axis=0)
    widths = np.array([r.intervals[:, 1] - r.intervals[:, 0] for r in recoveries])
    se = np.array([r.standard_errors for r in recoveries])
    assert np.allclose(widths / (2.0 * 1.96 * se), 1.0, atol=0.15)  # near-quadratic here: the profile is the Wald width


def test_the_estimates_are_unbiased_and_their_errors_match_their_scatter(recoveries):
    values = np.array([r.values for r in recoveries])
    se = np.array([r.standard_errors for r in recoveries])
    truth = np.array(list(TRUTH.values()))
    assert np.all(np.abs(values.mean(axis=0) - truth) < 3.0 * values.std(axis=0) / np.sqrt(SEEDS))
    ratio = values.std(axis=0, ddof=1) / se.mean(axis=0)
    assert np.all((ratio > 0.6) & (ratio < 1.5)), ratio  # 20 draws: the scatter's own error is ~16 %


def test_the_noise_scale_is_estimated_from_the_data(recoveries):
    scales = np.array([r.problem.scales[0] for r in recoveries])
    assert scales.mean() == pytest.approx(NOISE_NM, rel=0.1)


def test_the_fitted_transmission_says_where_its_values_come_from(recoveries, tmp_path):
    from dctsync.transmission import Transmission

    result = recoveries[0]
    path = tmp_path / "fitted.toml"
    result.transmission.to_toml(path)
    back = Transmission.from_toml(path)
    assert back.clutches["odd"].clearance_mm == pytest.approx(result.values[0], rel=1e-12)
    text = back.provenance["clutches.odd.clearance_mm"]
    assert text.startswith("fitted: rig.csv, 20") and "± " in text and "95 % interval" in text and "profile likelihood" in text
    table = result.table()
    assert list(table["parameter"]) == list(TRUTH) and set(table["unit"]) == {"mm", "L/min"}


def test_clearance_and_oil_viscosity_from_one_drag_curve_are_reported_as_not_identifiable(reference):
    # the film's drag goes as viscosity / clearance: one temperature's curve fixes the ratio, not each
    clean = clutch_curve(reference, temperatures=(40.0,), points=40)
    noisy = clean + np.random.default_rng(5).normal(0.0, 0.01, clean.size)
    result = fit(reference, ["clutches.odd.clearance_mm=0.05:0.5", "fluid.dynamic_viscosity_pa_s.1=0.025:0.035"],
                 [clutch_curve(reference, temperatures=(40.0,), points=40, torque=noisy)], starts=1, intervals="wald")
    pair = [w for w in result.warnings if "not separately identifiable" in w]
    assert len(pair) == 1 and "clutches.odd.clearance_mm and fluid.dynamic_viscosity_pa_s.1" in pair[0]
    # drag ~ viscosity / clearance: a larger clearance is matched by a larger viscosity (docs/fit.md: +0.999)
    assert result.correlation().iloc[0, 1] > 0.995


def test_a_direction_no_pair_shows_is_named_by_the_eigenvalue_and_a_blind_field_by_its_zero_column():
    from dctsync.fit.fitting import SINGULAR_LIMIT, identifiability_warnings

    # three fields, the third acting as the sum of the first two: no pair correlates near 1 (0.71 each with
    # the third), but J^T J is singular along (1, 1, -1); a fourth column of zeros is a field the data do not see
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=50), rng.normal(size=50)
    b -= a * (a @ b) / (a @ a)
    J = np.column_stack([a, b, a + b, np.zeros(50)])
    names = ["x", "y", "z", "blind"]
    live = J[:, :3] / np.linalg.norm(J[:, :3], axis=0)
    assert np.linalg.eigvalsh(live.T @ live).min() < SINGULAR_LIMIT
    warnings = identifiability_warnings(J, names, np.eye(4))  # correlations below the limit: only the eigenvalue sees it
    singular = [w for w in warnings if "near singular" in w]
    assert len(singular) == 1 and singular[0].startswith("z and "), warnings
    assert "blind has no effect on these data" in " ".join(warnings)
    assert identifiability_warnings(J[:, :2], names[:2], np.eye(2)) == []  # two independent fields: nothing to say


def test_clearance_and_flow_from_three_temperatures_are_told_apart(reference):
    # the contrast: the flow sets where the film breaks up, the clearance how much it shears; with the viscous
    # law the flow changes with temperature too, so these curves separate them (no warning)
    truth = reference.with_values(TRUTH)
    clean = clutch_curve(truth, temperatures=(20.0, 40.0, 80.0), points=30)
    noisy = clean + np.random.default_rng(6).normal(0.0, 0.02, clean.size)
    result = fit(reference, BOUNDS, [clutch_curve(reference, (20.0, 40.0, 80.0), 30, torque=noisy)], starts=1,
                 intervals="wald")
    assert not [w for w in result.warnings if "identifiable" in w]
    assert abs(result.correlation().iloc[0, 1]) < CORRELATION_LIMIT


def test_a_field_the_data_do_not_see_is_named(reference):
    # with the supply flow measured, the cooling strategy's flow does not enter the model of this file
    flows = np.full(40, 0.3)
    clean = clutch_curve(reference, flows=flows)
    result = fit(reference, BOUNDS, [clutch_curve(reference, torque=clean + 0.01 * np.sin(np.arange(40)), flows=flows)],
                 starts=1, intervals="wald")
    assert "clutches.odd.cooling.open_flow_l_min has no effect on these data" in " ".join(result.warnings)
    # and it is not reported as known exactly: no standard error, an interval of the whole bounds (it was 0 and
    # a zero-width interval, the pseudo-inverse's variance of an unseen direction)
    table = result.table().set_index("parameter")
    assert np.isnan(table.loc["clutches.odd.cooling.open_flow_l_min", "standard_error"])
    assert tuple(result.intervals[1]) == BOUNDS["clutches.odd.cooling.open_flow_l_min"]
    assert "open_flow_l_min: both ends of the 95 % interval reach the bounds" in " ".join(result.warnings)
    assert np.isfinite(table.loc["clutches.odd.clearance_mm", "standard_error"])


def test_a_count_is_refused_with_a_clear_message(reference):
    from dctsync.fit import ParameterError

    with pytest.raises(ParameterError, match="n_interfaces.*a whole number \\(a count\\) cannot be fitted"):
        fit(reference, ["clutches.odd.n_interfaces"], [clutch_curve(reference, torque=np.ones(40))])


# ----------------------------------------------------------------------------- spin-down


SPIN_TRUTH = {"gears.*.synchroniser.cone_film_gap_mm": 0.3, "gear_medium.oil_volume_fraction": 0.05}


def integrated_spin_down(transmission, times, start_rpm):
    """Target speed [rpm] by solve_ivp of I dw/dt = T(w), T the drag model's (not the fit's quadrature)."""
    from scipy.integrate import solve_ivp

    spin = spin_down_measurement(times, np.zeros_like(times))
    model, _, _ = predictions.spin_down_model(transmission, spin)
    solution = solve_ivp(lambda t, w: predictions.net_drag_nm(model, w) / model.inertia, (times[0], times[-1]),
                         [start_rpm * predictions.RPM], t_eval=times, rtol=1e-11, atol=1e-9, method="LSODA")
    return solution.y[0] / predictions.RPM, model


def spin_down_measurement(times, speeds):
    return Measurement("spin_down", Path("spin.csv"), {"time_s": times, "target_speed_rpm": speeds,
                                                       "output_speed_rpm": np.full(times.size, 1500.0),
                                                       "temperature_c": np.full(times.size, 40.0)}, text={"shift": "4-3"})


def test_the_fits_integration_agrees_with_an_independent_one(reference):
    times = np.linspace(0.0, 4.0, 60)
    speeds, _ = integrated_spin_down(reference, times, 2500.0)
    ours = predictions.spin_down(reference, spin_down_measurement(times, speeds), 2500.0)
    assert np.max(np.abs(ours - speeds)) < 0.05  # rpm, on a 1300 rpm coast-down


def test_a_spin_down_gives_back_the_drag_curve_and_the_parameters(reference):
    truth = reference.with_values(SPIN_TRUTH)
    times = np.linspace(0.0, 4.0, 120)
    speeds, true_model = integrated_spin_down(truth, times, 2500.0)
    noisy = speeds + np.random.default_rng(7).normal(0.0, 1.0, times.size)
    result = fit(reference, list(SPIN_TRUTH), [spin_down_measurement(times, noisy)], starts=2)
    low, high = result.intervals.T
    truth_values = np.array(list(SPIN_TRUTH.values()))
    assert np.all((low <= truth_values) & (truth_values <= high)), (result.values, result.intervals)
    assert np.allclose(result.values, truth_values, rtol=0.05)
    # the drag at the synchroniser over the coast-down's speeds, the fitted model's against the true one
    fitted_model, _, _ = predictions.spin_down_model(result.transmission, spin_down_measurement(times, noisy))
    grid = np.linspace(speeds.min(), speeds.max(), 50) * predictions.RPM
    true_drag, fitted_drag = predictions.net_drag_nm(true_model, grid), predictions.net_drag_nm(fitted_model, grid)
    assert np.max(np.abs(fitted_drag - true_drag)) < 0.01 * np.max(np.abs(true_drag))
    # and that drag is the reflected inertia times the measured deceleration, as the spin-down says
    deceleration = np.gradient(speeds, times) * predictions.RPM
    at = np.interp(speeds[5:-5], np.sort(grid / predictions.RPM), fitted_drag[np.argsort(grid)])
    assert np.allclose(true_model.inertia * deceleration[5:-5], at, rtol=0.02, atol=0.002)
    assert result.nuisance_rows()[0]["value_rpm"] == pytest.approx(2500.0, abs=2.0)


@pytest.mark.parametrize("keywords, message", [
    ({"loss": "l2"}, "loss = 'l2': must be one of huber, soft_l1, cauchy, arctan, linear"),
    ({"starts": 0}, "starts = 0: must be between 1 and 64"),
    ({"starts": 2.5}, "starts = 2.5: must be a whole number"),
    ({"seed": -1}, "seed = -1: must be at least 0"),
    ({"intervals": "bootstrap"}, "intervals = 'bootstrap': must be profile or wald"),
])
def test_the_api_refuses_bad_arguments_naming_them(reference, keywords, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        fit(reference, ["clutches.odd.clearance_mm"], [clutch_curve(reference, torque=np.ones(40))], **keywords)
