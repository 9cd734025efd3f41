"""What a run reports under a cone friction law (issue 24 review): the cone torque, the Socin & Walters estimate and
the sizing's blocking margin at the law's friction where the ring blocks; the law's stated range in the validity
notes; the friction range over the slips a stalled speed matching covered (docs/cone-friction.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dctsync import cone_friction, design
from dctsync.engine import model as hybrid
from dctsync.metrics import DESIGN_DRAG, socin_walters
from dctsync.reflection import RPM
from dctsync.shift import shift_parameters, simulate_shift
from dctsync.synchroniser import cone_torque
from dctsync.sweep import Study, load_results, run

SYNC = "gears.2.synchroniser"  # gear 3, the target of the 4-3


@pytest.fixture(scope="module")
def brass(reference):
    return reference.with_values({f"{SYNC}.cone_friction_law": "material", f"{SYNC}.cone_material": "brass"})


def _at_blocking(transmission, result):
    """mu where the ring blocks, from the law's own function: III's entry slip, the case's oil, the entry's force."""
    sync = transmission.gear(result.target_gear).synchroniser
    m = result.metrics
    entry = next(e["time_s"] for e in result.events if e["name"] == "speed matching")
    P = shift_parameters(transmission, result.target_gear, m["sleeve_speed_rpm"] * RPM, sleeve_force_n=m["sleeve_force_n"],
                         temperature_c=result.temperature_c)
    fraction = hybrid.force_fraction(entry, P)
    slip = abs(m["speed_matching_slip_rpm"]) * RPM * sync.mean_cone_radius
    return cone_friction.friction_coefficients(sync, slip, result.temperature_c, m["sleeve_force_n"] * fraction)


# ----------------------------------------------------------------------------- item 3: the friction of the moment


def test_the_constant_law_reports_the_cone_torque_and_estimate_of_before_bit_for_bit(reference):
    result = simulate_shift(reference, "4-3", 40.0, record=False)
    m = result.metrics
    sync = reference.gear(3).synchroniser
    nominal = cone_torque(m["sleeve_force_n"], sync.n_cones, sync.cone_friction, sync.mean_cone_radius,
                          math.radians(sync.cone_angle_deg))
    assert m["cone_torque_nm"] == nominal  # to the bit: cone_friction's torque, as before
    time, energy = socin_walters(m["reflected_inertia_kgm2"], m["speed_matching_slip_rpm"] * RPM, nominal, -DESIGN_DRAG)
    assert m["classical_design_time_s"] == time and m["classical_design_energy_j"] == energy
    frame = design.evaluate(reference, "4-3", 40.0, {"sleeve_force_n": [300.0, 500.0]})
    P = shift_parameters(reference, 3, 1500.0 * RPM, sleeve_force_n=300.0)
    assert frame["blocking_margin"][0] == P[hybrid.P_CONE] / P[hybrid.P_INDEX]


def test_under_a_law_the_cone_torque_and_the_classical_estimate_take_its_mu_where_the_ring_blocks(reference, brass):
    for temperature in (0.0, 40.0):
        result = simulate_shift(brass, "4-3", temperature, record=False)
        m = result.metrics
        sync = brass.gear(3).synchroniser
        mu = _at_blocking(brass, result)
        assert abs(mu - sync.cone_friction) > 1e-3  # the law is away from the nominal 0.1 here (0.093, 0.098)
        nominal = cone_torque(m["sleeve_force_n"], sync.n_cones, sync.cone_friction, sync.mean_cone_radius,
                              math.radians(sync.cone_angle_deg))
        assert m["cone_torque_nm"] == pytest.approx(nominal * mu / sync.cone_friction, rel=1e-12)
        time, energy = socin_walters(m["reflected_inertia_kgm2"], m["speed_matching_slip_rpm"] * RPM, m["cone_torque_nm"],
                                     -DESIGN_DRAG)
        assert m["classical_design_time_s"] == pytest.approx(time, rel=1e-12)
        assert m["classical_design_energy_j"] == pytest.approx(energy, rel=1e-12)


def test_the_reported_blocking_margin_is_the_engines_no_blocking_test(brass):
    # a chamfer whose margin is above 1 at cone_friction and below it at the brass law's lower mu: the engine refuses
    # blocking (eq 16 at the mu of the moment), and the metrics' T_C / T_I says why (it said > 1 before)
    sync = brass.gear(3).synchroniser
    engaged = simulate_shift(brass, "4-3", 0.0, record=False)
    ratio = _at_blocking(brass, engaged) / sync.cone_friction
    assert ratio < 0.95  # 0.934: brass in 0 °C oil
    # T_I = T_C at the nominal margin 1 / sqrt(ratio): between the two
    target = 1.0 / math.sqrt(ratio)
    zeta = float(design.chamfer_angle_for_margin(target, sync.n_cones, sync.cone_friction, sync.mean_cone_diameter_mm,
                                                 sync.cone_angle_deg, sync.chamfer_pitch_diameter_mm, sync.chamfer_friction))
    steep = brass.with_values({f"{SYNC}.chamfer_angle_deg": zeta})
    result = simulate_shift(steep, "4-3", 0.0, record=False)
    m = result.metrics
    assert result.outcome == "no_blocking"
    assert m["cone_torque_nm"] / m["index_torque_nm"] < 1.0
    nominal = cone_torque(m["sleeve_force_n"], sync.n_cones, sync.cone_friction, sync.mean_cone_radius,
                          math.radians(sync.cone_angle_deg))
    assert nominal / m["index_torque_nm"] > 1.0
    # the sizing's margin column is the same ratio
    frame = design.evaluate(steep, "4-3", 0.0, {"sleeve_force_n": [m["sleeve_force_n"]]})
    assert frame["blocking_margin"][0] == pytest.approx(m["cone_torque_nm"] / m["index_torque_nm"], rel=1e-9)


def test_a_sizing_under_a_law_sets_the_chamfer_to_the_margin_at_the_laws_mu(reference, brass):
    requirements = design.Requirements(engagement_time_limit_s=0.08, min_blocking_margin=1.8,
                                       specific_friction_work_limit_j_mm2=10.0, mean_friction_power_limit_w_mm2=50.0)
    variables = {"sleeve_force_n": (100.0, 4000.0), "chamfer_angle_deg": (25.0, 65.0)}
    result = design.size(brass, ["4-3"], [0.0, 40.0], requirements, variables, region=False)
    constant = design.size(reference, ["4-3"], [0.0, 40.0], requirements, variables, region=False)
    assert result.feasible and constant.feasible
    margins = result.cases.set_index("temperature_c")["blocking_margin"]
    # verified by simulate_shift: the chamfer is the steepest that meets 1.8 at the law's mu where the ring blocks, in
    # the case of least mu (0 °C oil); at cone_friction's closed form (the constant law's chamfer) it would not
    assert margins[0.0] == pytest.approx(1.8, rel=1e-4) and margins[40.0] > 1.85
    zeta = result.designs["chamfer_angle_deg_sized"][0]
    assert zeta > constant.designs["chamfer_angle_deg_sized"][0] + 1.0
    assert result.transmission.gear(3).synchroniser.chamfer_angle_deg == zeta
    # the design table's margin is the closed form at the law's mu, the free-wheeling slip standing for III's entry
    assert result.designs["blocking_margin_sized"][0] == pytest.approx(margins[0.0], rel=1e-4)


# ----------------------------------------------------------------------------- item 4: the law's stated range


def _law_notes(result):
    return [note for note in result.extrapolation_reasons if note.startswith("cone friction:")]


def test_a_material_law_outside_its_stated_range_says_so_and_inside_does_not(reference, brass):
    inside = simulate_shift(brass, "4-3", 40.0, record=False)
    assert _law_notes(inside) == []
    cold = simulate_shift(brass, "4-3", -30.0, record=False)  # the fluid table reaches -40 °C, the law -20 °C
    assert _law_notes(cold) == ["cone friction: the brass material law run with oil outside -20 to 120 °C, outside its "
                                "stated validity (docs/cone-friction.md): the exponentials extrapolate"]
    pressed = simulate_shift(brass, "4-3", 40.0, sleeve_force_n=3000.0, record=False)
    sync = brass.gear(3).synchroniser
    assert 3000.0 * cone_friction.pressure_per_newton(sync) > 5e6
    assert any("mean contact pressure above 5 MPa" in note for note in _law_notes(pressed))
    assert _law_notes(simulate_shift(reference, "4-3", -30.0, record=False)) == []  # the constant law claims no range


def test_a_table_law_beyond_its_last_speed_says_so(reference):
    table = {f"{SYNC}.cone_friction_law": "table", f"{SYNC}.cone_static_friction": 0.12,
             f"{SYNC}.cone_friction_table_sliding_speeds_m_s": [0.0, 1.0], f"{SYNC}.cone_friction_table": [[0.11, 0.1]]}
    short = reference.with_values(table)
    result = simulate_shift(short, "4-3", 40.0, record=False)
    slip = abs(result.metrics["initial_target_speed_rpm"] - result.metrics["sleeve_speed_rpm"]) * RPM
    assert slip * short.gear(3).synchroniser.mean_cone_radius > 1.0
    assert _law_notes(result) == ["cone friction: the table law run with sliding speed above the table's last, 1 m/s, "
                                  "outside its points: the value is held from the nearest point"]
    long = reference.with_values({**table, f"{SYNC}.cone_friction_table_sliding_speeds_m_s": [0.0, 1.0, 20.0],
                                  f"{SYNC}.cone_friction_table": [[0.11, 0.1, 0.09]]})
    assert _law_notes(simulate_shift(long, "4-3", 40.0, record=False)) == []


# ----------------------------------------------------------------------------- item 6: the range a run covered


def test_a_stalled_run_samples_the_friction_only_over_the_slips_it_covered(brass):
    from dctsync.cli.shift import cone_friction_used

    sync = brass.gear(3).synchroniser
    cone = simulate_shift(brass, "4-3", 40.0, record=False).metrics["cone_torque_nm"]
    stalled = simulate_shift(brass, "4-3", 40.0, drag=-1.5 * cone, record=False)
    assert stalled.outcome == "no_synchronisation"
    m = stalled.metrics
    # stalled at the ring's blocking: the run ended at the slip speed matching started from
    assert stalled.final_slip_rpm == pytest.approx(m["speed_matching_slip_rpm"], rel=1e-9)
    used = cone_friction_used(stalled, sync)
    at_start = cone_friction.friction_coefficients(sync, abs(m["speed_matching_slip_rpm"]) * RPM * sync.mean_cone_radius,
                                                   40.0, m["sleeve_force_n"])
    assert used["lowest_friction"] == pytest.approx(at_start, rel=1e-9)
    assert used["highest_friction"] == pytest.approx(at_start, rel=1e-6)
    # brass falls with speed: zero slip, never reached, would have raised the top of the range
    assert cone_friction.friction_coefficients(sync, 0.0, 40.0, m["sleeve_force_n"]) > used["highest_friction"] + 0.005
    engaged = simulate_shift(brass, "4-3", 40.0, record=False)
    low, high = cone_friction.speed_matching_range(sync, 40.0, engaged.metrics, engaged.final_slip_rpm)
    assert high == pytest.approx(cone_friction.friction_coefficients(sync, 0.0, 40.0, engaged.metrics["synchronising_force_n"]))


def test_the_sweeps_flag_a_table_law_run_beyond_its_points(reference, tmp_path):
    table = {f"{SYNC}.cone_friction_law": "table", f"{SYNC}.cone_static_friction": 0.12}
    flags = {}
    for name, speeds, values in (("short", [0.0, 1.0], [0.11, 0.1]), ("long", [0.0, 1.0, 20.0], [0.11, 0.1, 0.09])):
        transmission = reference.with_values({**table, f"{SYNC}.cone_friction_table_sliding_speeds_m_s": speeds,
                                              f"{SYNC}.cone_friction_table": [values]})
        path = tmp_path / f"{name}.toml"
        transmission.to_toml(path)
        alone = simulate_shift(transmission, "4-3", 40.0, record=False)
        study = Study.from_dict({"shifts": ["4-3"], "transmission": str(path), "design": {"grid": True, "samples": 1},
                                 "factors": {"temperature_c": {"values": [40.0]}}})
        run(study, tmp_path / f"out_{name}", workers=1, progress=False)
        flags[name] = (bool(load_results(tmp_path / f"out_{name}")["extrapolated"].iloc[0]), alone.extrapolated)
    assert flags == {"short": (True, True), "long": (False, False)}


def test_a_law_driven_out_of_its_pressure_range_by_the_ring_contacts_first_bump_says_so(brass, tmp_path):
    # the settled 4-3 at 40 °C is inside brass's range (above); the compliant ring's first bump presses the cones
    # with many times the sleeve force (measured by the review: a mean pressure of 59.5 MPa against 0.5-5 MPa)
    compliant = brass.with_values({f"{SYNC}.ring_contact": "compliant"})
    result = simulate_shift(compliant, "4-3", 40.0, record=False)
    sync = compliant.gear(3).synchroniser
    peak = result.metrics["ring_peak_contact_force_n"]
    assert peak * cone_friction.pressure_per_newton(sync) > 5e6 > result.metrics["sleeve_force_n"] * \
        cone_friction.pressure_per_newton(sync)
    assert _law_notes(result) == [f"cone friction: the brass material law run with mean contact pressure above 5 MPa, "
                                  f"outside its stated validity (docs/cone-friction.md): the exponentials extrapolate "
                                  f"(at the ring chamfers' peak force, {peak:.0f} N)"]
    assert result.extrapolated
    flags = {}
    for name, transmission in (("rigid", brass), ("compliant", compliant)):
        path = tmp_path / f"{name}.toml"
        transmission.to_toml(path)
        study = Study.from_dict({"shifts": ["4-3"], "transmission": str(path), "design": {"grid": True, "samples": 1},
                                 "factors": {"temperature_c": {"values": [40.0]}}})
        run(study, tmp_path / f"out_{name}", workers=1, progress=False)
        flags[name] = bool(load_results(tmp_path / f"out_{name}")["extrapolated"].iloc[0])
    assert flags == {"rigid": False, "compliant": True}
