"""Cone friction laws (dctsync.cone_friction, docs/cone-friction.md): the laws' values, the constant limit to the
bit, the speed matching they give against its analytic integral and the constant bounds, the two engines, and
the schema's refusals."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import tomli_w
from scipy.integrate import quad

from dctsync import cone_friction as law
from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.engine import reference as reference_engine
from dctsync.reflection import RPM
from dctsync.shift import shift_parameters, simulate_shift
from dctsync.transmission import TransmissionError

SYNC = "gears.*.synchroniser."
MU = hybrid.P_MU_FIRST


def _flat_table(transmission):
    """Every gear's table law flat at its own cone_friction (the reference's gears share one value)."""
    mu = transmission.gear(3).synchroniser.cone_friction
    assert all(gear.synchroniser.cone_friction == mu for gear in transmission.gears)
    return transmission.with_values({SYNC + "cone_friction_law": "table",
                                     SYNC + "cone_friction_table_sliding_speeds_m_s": [0.0, 5.0, 20.0],
                                     SYNC + "cone_friction_table": [[mu, mu, mu]]})


def _same(a: dict, b: dict):
    assert a.keys() == b.keys()
    for key in a:
        x, y = a[key], b[key]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), key
        else:
            assert x == y, key  # identical, not merely close


# ----------------------------------------------------------------------------- the laws' values


def test_bundled_laws_at_their_defining_points(reference):
    """Each bundled law gives mu_0 at standstill and mu_d far above v_s at its reference oil and pressure, and
    a dynamic value inside the material's friction range (data/cone_materials.toml) from 0 to 120 °C."""
    from dctsync.thermal import CONE_MATERIALS, cone_material

    for material in CONE_MATERIALS:
        row = law.material_law(material)
        sync = reference.with_values({SYNC + "cone_friction_law": "material",
                                      SYNC + "cone_material": material}).gear(3).synchroniser
        force = row.reference_pressure_mpa * 1e6 / law.pressure_per_newton(sync)  # the force of p_ref
        at_rest = law.friction_coefficients(sync, 0.0, row.reference_temperature_c, force)
        fast = law.friction_coefficients(sync, 100.0 * row.stribeck_speed_m_s, row.reference_temperature_c, force)
        assert at_rest == pytest.approx(row.zero_speed_friction, rel=1e-12)
        assert fast == pytest.approx(row.dynamic_friction, rel=1e-12)
        low, high = cone_material(material).friction_range
        for temperature in (0.0, 40.0, 80.0, 120.0):  # from 5 m/s up (docs/cone-friction.md: slower, warm brass leaves it)
            for speed in (5.0, 20.0):
                dynamic = law.friction_coefficients(sync, speed, temperature, force)
                assert low <= dynamic <= high, (material, temperature, speed)
        # the static value is the law at standstill
        assert law.friction_coefficients(sync, 3.0, 0.0, force, static=True) == law.friction_coefficients(sync, 0.0, 0.0, force)


def test_brass_law_terms(reference):
    """Brass: v_s 1 m/s, delta 1, k_T 0.002/K, k_p 0.03/MPa (data/cone_materials.toml): the closed form."""
    sync = reference.with_values({SYNC + "cone_friction_law": "material"}).gear(3).synchroniser
    assert sync.cone_material == "brass"
    force = 600.0
    pressure_mpa = force * law.pressure_per_newton(sync) / 1e6
    expected = (0.10 + 0.02 * math.exp(-1.5)) * math.exp(0.002 * (0.0 - 80.0)) * math.exp(-0.03 * (pressure_mpa - 2.0))
    assert law.friction_coefficients(sync, 1.5, 0.0, force) == pytest.approx(expected, rel=1e-12)
    # falls with sliding speed, rises with oil temperature, falls with pressure
    speeds = np.linspace(0.0, 10.0, 21)
    assert np.all(np.diff(law.friction_coefficients(sync, speeds, 40.0, force)) < 0.0)
    assert law.friction_coefficients(sync, 2.0, 0.0, force) < law.friction_coefficients(sync, 2.0, 40.0, force)
    assert law.friction_coefficients(sync, 2.0, 40.0, 1200.0) < law.friction_coefficients(sync, 2.0, 40.0, force)


def test_table_law_interpolates_linearly_and_holds_its_ends(reference):
    sync = reference.with_values({
        SYNC + "cone_friction_law": "table",
        SYNC + "cone_friction_table_sliding_speeds_m_s": [0.0, 2.0, 6.0],
        SYNC + "cone_friction_table_temperatures_c": [0.0, 80.0],
        SYNC + "cone_friction_table": [[0.08, 0.09, 0.11], [0.12, 0.10, 0.10]]}).gear(3).synchroniser
    mu = law.friction_coefficients(sync, [0.0, 1.0, 4.0, 6.0, 30.0], 0.0, 500.0)
    np.testing.assert_allclose(mu, [0.08, 0.085, 0.10, 0.11, 0.11], rtol=1e-14)
    # 20 °C: a quarter of the way from the 0 °C row to the 80 °C row, at 1 m/s: 0.085 + (0.11 - 0.085) / 4
    assert law.friction_coefficients(sync, 1.0, 20.0, 500.0) == pytest.approx(0.09125, rel=1e-14)
    assert law.friction_coefficients(sync, 1.0, -40.0, 500.0) == pytest.approx(0.085, rel=1e-14)  # held below
    assert law.friction_coefficients(sync, 9.0, 0.0, 500.0, static=True) == sync.cone_static_friction


# ----------------------------------------------------------------------------- the constant limit


@pytest.mark.parametrize("engine", ["compiled", "reference"])
@pytest.mark.parametrize(("shift", "temperature"), [("4-3", 40.0), ("4-3", 0.0), ("2-3", 80.0)])
def test_flat_table_law_is_the_constant_law_to_the_bit(reference, engine, shift, temperature):
    constant = simulate_shift(reference, shift, temperature, engine=engine, record=False)
    flat = simulate_shift(_flat_table(reference), shift, temperature, engine=engine, record=False)
    assert (flat.outcome, flat.reason) == (constant.outcome, constant.reason)
    _same(flat.metrics, constant.metrics)
    assert [e["time_s"] for e in flat.events] == [e["time_s"] for e in constant.events]


@pytest.mark.parametrize("simulate", [compiled.simulate, reference_engine.simulate])
def test_flat_stribeck_law_is_the_constant_law_to_the_bit(reference, simulate):
    """mu_0 = mu_d = cone_friction, no temperature or pressure term: C and y identical to the constant law's
    (the static hold at cone_friction: a transmission whose static friction is its dynamic one)."""
    transmission = reference.with_values({SYNC + "cone_static_friction": reference.gear(3).synchroniser.cone_friction})
    from dctsync.shift import _drag_model

    sleeve = 1500.0 * RPM
    model, free_wheel, _, _ = _drag_model(transmission, 3, 4, sleeve, 40.0)
    P = shift_parameters(transmission, 3, sleeve, temperature_c=40.0)
    flat = P.copy()
    mu = transmission.gear(3).synchroniser.cone_friction
    flat[MU + law.LAW] = law.STRIBECK_LAW
    flat[MU + law.MU_DYNAMIC] = flat[MU + law.MU_ZERO] = mu
    flat[MU + law.STRIBECK_SPEED], flat[MU + law.EXPONENT] = 1.0, 1.0
    atol = hybrid.absolute_tolerances(sleeve, 0.5 * P[hybrid.P_INERTIA] * (free_wheel - sleeve) ** 2)
    runs = [simulate(free_wheel, vector, model.arrays, 1e-10, atol, False, 1) for vector in (P, flat)]
    assert runs[0][0] == runs[1][0] == hybrid.ENGAGED
    np.testing.assert_array_equal(runs[0][1], runs[1][1])  # C
    np.testing.assert_array_equal(runs[0][2], runs[1][2])  # y


# ----------------------------------------------------------------------------- speed matching with a law


def _speed_matching_time(C):
    return C[hybrid.C_ENTRY_TIME + hybrid.UNBLOCKING] - C[hybrid.C_ENTRY_TIME + hybrid.SPEED_MATCHING]


def _stribeck(P, mu_d, mu_0, speed=1.0, exponent=1.0):
    out = P.copy()
    out[MU + law.LAW] = law.STRIBECK_LAW
    out[MU + law.MU_DYNAMIC], out[MU + law.MU_ZERO] = mu_d, mu_0
    out[MU + law.STRIBECK_SPEED], out[MU + law.EXPONENT] = speed, exponent
    return out


@pytest.mark.parametrize("simulate", [compiled.simulate, reference_engine.simulate])
def test_stribeck_speed_matching_against_its_integral_and_the_constant_bounds(reference, simulate):
    """With a constant drag of 0 the speed matching time is ``I / K * int_0^slip dw / mu(w R)`` (K the cone torque
    per unit friction); a law falling from mu_0 = 1.3 mu_d to mu_d takes longer than the constant mu_0 and less
    long than the constant mu_d at the same force (mu_d <= mu <= mu_0 throughout)."""
    from dctsync.shift import _drag_model

    sleeve = 1500.0 * RPM
    model, free_wheel, _, _ = _drag_model(reference, 3, 4, sleeve, 40.0)
    start = free_wheel + 400.0 * RPM  # a clear slip
    P = shift_parameters(reference, 3, sleeve, drag=0.0)
    mu_d = reference.gear(3).synchroniser.cone_friction
    falling = _stribeck(P, mu_d, 1.3 * mu_d, speed=0.8, exponent=1.5)
    static_constant = P.copy()
    static_constant[hybrid.P_CONE] *= 1.3
    atol = hybrid.absolute_tolerances(sleeve, 0.5 * P[hybrid.P_INERTIA] * (start - sleeve) ** 2)
    times = {}
    for name, vector in (("dynamic", P), ("law", falling), ("static", static_constant)):
        outcome, C, *_ = simulate(start, vector, model.arrays, 1e-10, atol, False, 1)
        assert outcome == hybrid.ENGAGED, name
        times[name] = _speed_matching_time(C)
        slip = C[hybrid.C_SLIP_MATCH_START]
    assert times["static"] < times["law"] < times["dynamic"]
    per_mu = P[hybrid.P_CONE] / mu_d
    radius = reference.gear(3).synchroniser.mean_cone_radius

    def mu(w):
        return mu_d + 0.3 * mu_d * math.exp(-(w * radius / 0.8) ** 1.5)

    expected = P[hybrid.P_INERTIA] / per_mu * quad(lambda w: 1.0 / mu(w), 0.0, abs(slip), epsabs=0.0, epsrel=1e-12)[0]
    assert times["law"] == pytest.approx(expected, rel=1e-7)


def test_work_and_eq_16_take_the_mu_of_the_moment(reference):
    """The cone work of a Stribeck law over speed matching is ``int T_C(w) |w| dt = I |slip0|^2 / 2`` with no drag
    (all the kinetic energy of the slip goes into the cone), and eq 16 refuses blocking when the law's mu at the
    entry slip brings the cone torque below the index torque, though cone_friction's would block."""
    from dctsync.shift import _drag_model

    sleeve = 1500.0 * RPM
    model, free_wheel, _, _ = _drag_model(reference, 3, 4, sleeve, 40.0)
    start = free_wheel + 400.0 * RPM
    P = shift_parameters(reference, 3, sleeve, drag=0.0)
    mu_d = reference.gear(3).synchroniser.cone_friction
    atol = hybrid.absolute_tolerances(sleeve, 0.5 * P[hybrid.P_INERTIA] * (start - sleeve) ** 2)
    outcome, C, y, *_ = compiled.simulate(start, _stribeck(P, mu_d, 1.3 * mu_d), model.arrays, 1e-10, atol, False, 1)
    assert outcome == hybrid.ENGAGED
    energy = 0.5 * P[hybrid.P_INERTIA] * C[hybrid.C_SLIP_MATCH_START] ** 2
    assert y[hybrid.WORK] == pytest.approx(energy, rel=1e-8)
    ratio = P[hybrid.P_INDEX] / P[hybrid.P_CONE]  # cone_friction blocks: T_I < T_C
    assert ratio < 1.0
    weak = _stribeck(P, 0.5 * ratio * mu_d, 0.5 * ratio * mu_d)  # a lining at half the blocking friction
    outcome, C, *_ = compiled.simulate(start, weak, model.arrays, 1e-10, atol, False, 1)
    assert hybrid.OUTCOMES[outcome] == "no_blocking"


# ----------------------------------------------------------------------------- the two engines


def test_engines_agree_on_a_random_sample_of_shifts_with_material_laws(reference):
    rng = np.random.default_rng(24)
    shifts = reference.adjacent_shifts()
    for _ in range(6):
        shift = shifts[int(rng.integers(len(shifts)))]
        material = ("brass", "carbon", "sintered", "steel_molybdenum")[int(rng.integers(4))]
        temperature = float(rng.uniform(0.0, 80.0))
        transmission = reference.with_values({SYNC + "cone_friction_law": "material", SYNC + "cone_material": material})
        ours = simulate_shift(transmission, shift, temperature, engine="compiled", record=False)
        theirs = simulate_shift(transmission, shift, temperature, engine="reference", record=False)
        case = (shift, material, temperature)
        assert (ours.outcome, ours.reason) == (theirs.outcome, theirs.reason), case
        for name in ("speed_matching_time_s", "engagement_time_s", "cone_friction_work_j", "peak_friction_power_w_mm2"):
            a, b = ours.metrics[name], theirs.metrics[name]
            assert math.isnan(a) == math.isnan(b), (case, name)
            if not math.isnan(a):
                assert a == pytest.approx(b, rel=1e-5), (case, name)


def test_a_carbon_lining_matches_the_speeds_faster_than_brass_in_cold_oil(reference):
    """Carbon runs at 0.12-0.13, brass at 0.085-0.10 in 0 °C oil (data/cone_materials.toml): a shorter phase III."""
    times = {}
    for material in ("brass", "carbon"):
        transmission = reference.with_values({SYNC + "cone_friction_law": "material", SYNC + "cone_material": material})
        times[material] = simulate_shift(transmission, "4-3", 0.0, record=False).metrics["speed_matching_time_s"]
    assert times["carbon"] < times["brass"]


# ----------------------------------------------------------------------------- refusals


@pytest.mark.parametrize(("updates", "field", "text"), [
    ({"cone_friction_law": "stribeck"}, "cone_friction_law", "constant"),
    ({"cone_friction_law": "table", "cone_friction_table_sliding_speeds_m_s": [0.0, 2.0, 2.0],
      "cone_friction_table": [[0.1, 0.1, 0.1]]}, "cone_friction_table_sliding_speeds_m_s.2", "increase strictly"),
    ({"cone_friction_law": "table", "cone_friction_table_sliding_speeds_m_s": [0.0, 2.0],
      "cone_friction_table": [[0.1, 0.7]]}, "cone_friction_table.0.1", "greater than 0 and at most 0.5"),
    ({"cone_friction_law": "table", "cone_friction_table_sliding_speeds_m_s": [0.5, 2.0],
      "cone_friction_table": [[0.1, 0.1]]}, "cone_friction_table_sliding_speeds_m_s.0", "must be 0"),
    ({"cone_friction_law": "table", "cone_friction_table_sliding_speeds_m_s": [0.0, 2.0],
      "cone_friction_table_temperatures_c": [0.0, 80.0], "cone_friction_table": [[0.1, 0.1]]},
     "cone_friction_table", "one per cone_friction_table_temperatures_c"),
    ({"cone_friction_table_sliding_speeds_m_s": [0.0, 2.0], "cone_friction_table": [[0.1, 0.1]]},
     "cone_friction_law", "must be 'table'"),
    ({"cone_friction_law": "table"}, "cone_friction_table_sliding_speeds_m_s", "needs 2 to 12"),
    ({"cone_friction_law": "table", "cone_friction_table_sliding_speeds_m_s": [0.0, 80.0],
      "cone_friction_table": [[0.1, 0.1]]}, "cone_friction_table_sliding_speeds_m_s.1", "between 0 and 50 m/s"),
])
def test_bad_friction_laws_are_refused_naming_the_field(reference, updates, field, text):
    with pytest.raises(TransmissionError) as caught:
        reference.with_values({SYNC + key: value for key, value in updates.items()})
    problems = caught.value.problems
    assert any(path.endswith(f"synchroniser.{field}") and text in message for path, message in problems), problems
    for line in str(caught.value).splitlines():
        assert len(line) < 400


# ----------------------------------------------------------------------------- the trace and the command line


def _brass(reference):
    return reference.with_values({SYNC + "cone_friction_law": "material"})


def test_trace_cone_torque_is_the_law_at_each_row(reference):
    """Phase III's cone_torque_nm column: the torque at cone_friction times mu / cone_friction, mu the law at the
    row's slip and force (the kernel the engine integrates with)."""
    transmission = _brass(reference)
    result = simulate_shift(transmission, "4-3", 0.0, record=True)
    rows = result.trace[result.trace.phase == "III"]
    sync = transmission.gear(3).synchroniser
    slip = (rows.target_speed_rpm - rows.sleeve_speed_rpm).abs().to_numpy() * RPM
    mu = law.friction_coefficients(sync, slip * sync.mean_cone_radius, 0.0, rows.actuator_force_n.to_numpy())
    assert mu.max() > mu.min() * 1.05  # the friction moves along the engagement
    P = shift_parameters(transmission, 3, result.metrics["sleeve_speed_rpm"] * RPM, temperature_c=0.0)
    np.testing.assert_allclose(rows.cone_torque_nm.abs().to_numpy(),
                               P[hybrid.P_CONE] * mu / sync.cone_friction, rtol=1e-13)
    # the metric is the law's torque at the first row of III (where the ring blocks), not cone_friction's
    assert result.metrics["cone_torque_nm"] == pytest.approx(P[hybrid.P_CONE] * mu[0] / sync.cone_friction, rel=1e-12)


def test_shift_prints_the_friction_range_it_used(reference, tmp_path, capsys):
    from _cli import run_cli

    transmission = _brass(reference)
    path = tmp_path / "brass.toml"
    transmission.to_toml(path)
    code, out, _ = run_cli(capsys, "shift", "4-3", "--temperature-c", "0", "--transmission", path, width=200)
    assert code == 0
    m = simulate_shift(transmission, "4-3", 0.0, record=False).metrics
    low, high = law.friction_range(transmission.gear(3).synchroniser, 0.0, m["speed_matching_slip_rpm"],
                                   m["synchronising_force_n"])
    assert f"cone friction: material law (brass), mu {low:.4f} to {high:.4f} over speed matching" in out
    code, out, _ = run_cli(capsys, "shift", "4-3", "--temperature-c", "0", width=200)
    assert code == 0 and "cone friction:" not in out  # the constant law: the T_C of the line above
    # --json carries the same range, and the constant law's single value
    code, out, _ = run_cli(capsys, "shift", "4-3", "--temperature-c", "0", "--transmission", path, "--json")
    assert code == 0
    P = shift_parameters(transmission, 3, m["sleeve_speed_rpm"] * RPM, temperature_c=0.0)
    assert json.loads(out)["cone_friction_used"] == {"law": "material", "cone_material": "brass", "lowest_friction": low,
                                                     "highest_friction": high, "over": "speed matching",
                                                     "nominal_cone_friction": 0.1,
                                                     "blocking_friction": pytest.approx(0.1 * m["cone_torque_nm"] / P[
                                                         hybrid.P_CONE], rel=1e-12)}
    # where the ring blocks (III's entry) the slip is the largest: brass's falling law is at its lowest there
    assert json.loads(out)["cone_friction_used"]["blocking_friction"] == pytest.approx(low, abs=2e-4)
    assert 0.09 < low < high < 0.12
    code, out, _ = run_cli(capsys, "shift", "4-3", "--temperature-c", "0", "--json")
    used = json.loads(out)["cone_friction_used"]
    assert (used["law"], used["cone_material"], used["lowest_friction"], used["highest_friction"]) == ("constant", None, 0.1, 0.1)


def test_friction_coefficients_refuse_bad_arguments(reference):
    sync = _brass(reference).gear(3).synchroniser
    with pytest.raises(ValueError, match="sliding_speed_m_s"):
        law.friction_coefficients(sync, -1.0, 40.0, 500.0)
    with pytest.raises(ValueError, match="temperature_c"):
        law.friction_coefficients(sync, 1.0, math.nan, 500.0)


def test_a_bad_table_in_a_file_exits_2_with_one_line(reference, tmp_path, capsys):
    from _cli import run_cli

    data = reference.to_dict()
    index = next(i for i, gear in enumerate(reference.gears) if gear.number == 3)
    data["gears"][index]["synchroniser"].update(cone_friction_law="table", cone_friction_table=[[0.1, 0.1, 0.1]],
                                                cone_friction_table_sliding_speeds_m_s=[0.0, 3.0, 2.0])
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    code, out, err = run_cli(capsys, "shift", "4-3", "--transmission", path)
    assert code == 2 and out == ""
    assert err.strip().splitlines() == ["error: gears[gear 3].synchroniser.cone_friction_table_sliding_speeds_m_s.2 = 2: "
                                        "must be greater than the value before it (3); the points increase strictly"]


def test_a_table_above_the_static_friction_at_standstill_is_refused(reference):
    # the hold at synchronism is cone_static_friction: a table that slides at standstill with more is no synchroniser
    from dctsync.transmission import TransmissionError

    with pytest.raises(TransmissionError, match=r"cone_friction_table\.0\.0 = 0\.3: must be at most cone_static_friction = 0\.12"):
        reference.with_values({SYNC + "cone_friction_law": "table",
                               SYNC + "cone_friction_table_sliding_speeds_m_s": [0.0, 5.0],
                               SYNC + "cone_friction_table": [[0.3, 0.1]]})
