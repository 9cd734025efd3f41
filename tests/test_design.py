"""Tests of synchroniser sizing (dctsync.design) and of ``dctsync size``."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from dctsync import design
from dctsync.reflection import RPM
from dctsync.cooling import FIRST_REPRODUCTION_CLUTCHES
from dctsync.shift import shift_parameters, simulate_shift
from dctsync.sweep import batch

from _cli import run_cli

#: Thermal limits far above any engagement here: only the time decides the force.
LOOSE_THERMAL = {"specific_friction_work_limit_j_mm2": 10.0, "mean_friction_power_limit_w_mm2": 50.0}
FORCE_ONLY = {"sleeve_force_n": (100.0, 4000.0)}


def gear_3_designs():
    return pd.DataFrame({"sleeve_force_n": [300.0, 700.0, 1200.0], "n_cones": [1, 2, 3],
                         "mean_cone_diameter_mm": [70.0, 95.0, 105.0], "cone_angle_deg": [7.0, 8.0, 9.0],
                         "chamfer_angle_deg": [30.0, 40.0, 60.0]})


def with_design(transmission, gear, row):
    index = next(k for k, g in enumerate(transmission.gears) if g.number == gear)
    return transmission.with_values({f"gears.{index}.synchroniser.{name}": (int(row[name]) if name == "n_cones" else float(row[name]))
                                     for name in design.GEOMETRY})


# ----------------------------------------------------------------------------- one call, many designs


def test_parameter_matrix_with_geometry_overrides_equals_shift_parameters(reference):
    # The batch kernel's parameters for designs that change the cone and the chamfer are shift_parameters' on
    # the transmission with those values (the chamfer's tangent included, which the sweeps never varied).
    designs = gear_3_designs()
    overrides = {("synchroniser", name): designs[name].to_numpy(float) for name in design.GEOMETRY}
    sleeve = 1500.0 * RPM
    P = batch.parameter_matrix(reference, 3, sleeve, designs["sleeve_force_n"].to_numpy(), np.full(3, 0.5), 0.5, overrides)
    for i, row in designs.iterrows():
        expected = shift_parameters(with_design(reference, 3, row), 3, sleeve, sleeve_force_n=row["sleeve_force_n"])
        np.testing.assert_allclose(P[i], expected, rtol=1e-14, atol=0.0)


def test_evaluate_gives_simulate_shifts_results_for_each_design(reference):
    designs = gear_3_designs()
    results = design.evaluate(reference, "4-3", 20.0, designs)
    assert len(results) == 3
    for i, row in designs.iterrows():
        alone = simulate_shift(with_design(reference, 3, row), "4-3", 20.0, sleeve_force_n=row["sleeve_force_n"], record=False)
        assert results["outcome"][i] == alone.outcome
        # the batch path's fluid properties (vectorised) and folded drag tables differ from simulate_shift's by
        # ~1e-12 relative; the rtol-1e-9 integration carries that to a few 1e-9 of the event times
        for metric in ("engagement_time_s", "specific_friction_work_j_mm2", "mean_drag_nm", "cone_area_mm2"):
            assert results[metric][i] == pytest.approx(alone.metrics[metric], rel=1e-7, nan_ok=True), metric


def test_a_designs_drag_table_is_build_drag_model_on_the_transmission_with_that_cone(reference):
    # evaluate builds no Transmission per design: the target cone film's row is changed in the case's table.
    # Bit-identical to the table of the transmission that carries the design (the sizing's results stay the same).
    from dctsync.design import evaluation
    from dctsync.reflection import build_drag_model

    designs = gear_3_designs()
    case = evaluation._case(reference, "4-3", 20.0, 1500.0 * RPM)
    tables = evaluation._drag_tables(case, designs[list(design.GEOMETRY)].to_numpy(float))
    for i, row in designs.iterrows():
        expected = build_drag_model(with_design(reference, 3, row), 3, 4, 1500.0 * RPM, 20.0).table
        assert np.array_equal(tables[i], expected), row.to_dict()


def test_a_design_the_transmission_refuses_is_refused_by_evaluate_naming_the_field(reference):
    # 3 x 130 mm cones inside 120 mm chamfers: every field is in range, the synchroniser is impossible
    with pytest.raises(ValueError, match=r"gears\[gear 3\]\.synchroniser\.chamfer_pitch_diameter_mm = 120: must be greater than"):
        design.evaluate(reference, "4-3", 20.0, {"mean_cone_diameter_mm": [130.0]})
    with pytest.raises(ValueError, match=r"gears\[gear 3\]\.synchroniser\.mean_cone_diameter_mm = 260"):
        design.evaluate(reference, "4-3", 20.0, {"mean_cone_diameter_mm": [260.0]})


def test_meets_all_is_judges_verdict(reference):
    designs = gear_3_designs()
    results = design.evaluate(reference, "4-3", 0.0, designs)
    requirements = design.Requirements(engagement_time_limit_s=0.08)
    limits = requirements.thermal_limits(reference.gear(3).synchroniser)
    verdict = design.judge(results, requirements, "4-3", limits)
    ok = evaluation_meets_all(results, requirements, limits)
    assert list(ok) == list(verdict["failed"] == "")
    assert ok.any() and not ok.all()  # the designs span the limit, so the comparison could fail


def evaluation_meets_all(results, requirements, limits):
    from dctsync.design.evaluation import meets_all

    return meets_all({name: results[name].to_numpy() for name in results.columns}, requirements, "4-3", limits)


def test_sizing_in_threads_is_the_sizing_of_one_thread(reference, monkeypatch):
    # The synchronisers' searches run in threads (the batch kernel releases the GIL); each is independent,
    # so the result is the one loop's, bit for bit.
    from dctsync.design import search

    requirements = design.Requirements(engagement_time_limit_s=0.1)
    variables = {"sleeve_force_n": (100.0, 3000.0), "mean_cone_diameter_mm": (70.0, 110.0)}
    results = []
    for workers in (1, 2):
        monkeypatch.setattr(search, "_workers", lambda: workers)
        results.append(design.size(reference, ["4-3", "3-4", "2-1"], [20.0], requirements, variables, region=False))
    one, two = results
    pd.testing.assert_frame_equal(one.designs, two.designs, check_exact=True)
    pd.testing.assert_frame_equal(one.cases, two.cases, check_exact=True)
    assert one.runs == two.runs and one.sleeve_force_n == two.sleeve_force_n


# ----------------------------------------------------------------------------- closed forms


def test_blocking_margin_closed_form_is_where_simulate_shift_stops_blocking(reference):
    # eq 16 at unit margin: a chamfer a little flatter than the closed form lets the sleeve pass the
    # unsynchronised ring (no_blocking), a little steeper blocks and engages.
    sync = reference.gear(3).synchroniser
    angle = float(design.chamfer_angle_for_margin(1.0, sync.n_cones, sync.cone_friction, sync.mean_cone_diameter_mm,
                                                  sync.cone_angle_deg, sync.chamfer_pitch_diameter_mm, sync.chamfer_friction))
    margin = design.blocking_margin(sync.n_cones, sync.cone_friction, sync.mean_cone_diameter_mm, sync.cone_angle_deg,
                                    sync.chamfer_pitch_diameter_mm, sync.chamfer_friction, angle)
    assert float(margin) == pytest.approx(1.0, rel=1e-12)
    outcomes = {}
    for offset in (-0.2, 0.2):
        variant = reference.with_values({"gears.2.synchroniser.chamfer_angle_deg": angle + offset})
        outcomes[offset] = simulate_shift(variant, "4-3", 40.0, record=False).outcome
    assert outcomes == {-0.2: "no_blocking", 0.2: "engaged"}


def test_blocking_margin_of_table_3_gears_is_above_one(reference):
    # Paper Table 3: every gear blocks (T_C > T_I) with its chamfer measured from the axis.
    for gear in reference.gears:
        sync = gear.synchroniser
        margin = design.blocking_margin(sync.n_cones, sync.cone_friction, sync.mean_cone_diameter_mm, sync.cone_angle_deg,
                                        sync.chamfer_pitch_diameter_mm, sync.chamfer_friction, sync.chamfer_angle_deg)
        assert 1.0 < float(margin) < 2.0


# ----------------------------------------------------------------------------- the search


def force_sizing(reference, shift, temperature_c, limit_s, drag="model", metric="engagement_time_s"):
    requirements = design.Requirements(engagement_time_limit_s=limit_s, time_metric=metric, min_blocking_margin=1.0,
                                       **LOOSE_THERMAL)
    return design.size(reference, [shift], [temperature_c], requirements, FORCE_ONLY, drag=drag, region=False)


def test_sized_force_meets_the_time_and_three_percent_less_does_not(reference):
    result = force_sizing(reference, "4-3", 40.0, 0.05)
    force = result.sleeve_force_n
    assert 100.0 < force < 4000.0
    case = result.cases.iloc[0]
    assert case["meets_all"] and case["binding_requirement"] == "engagement_time"
    assert case["engagement_time_s"] <= 0.05
    weaker = design.evaluate(reference, "4-3", 40.0, {"sleeve_force_n": [0.97 * force]}, time_limit_s=0.075)
    assert not (weaker["outcome"][0] == "engaged" and weaker["engagement_time_s"][0] <= 0.05)


def test_constant_drag_force_matches_the_socin_walters_inversion(reference):
    # With a constant 2 N m resisting drag and a constant cone torque, speed matching takes
    # t = I |dw| / (T_C - T_D) (eq 21); so T_C = I |dw| / t + T_D and F = T_C sin(psi) / (n mu R_C).
    limit = 0.03
    result = force_sizing(reference, "4-3", 40.0, limit, drag=2.0, metric="speed_matching_time_s")
    force = result.sleeve_force_n
    run = design.evaluate(reference, "4-3", 40.0, {"sleeve_force_n": [force]}, drag=2.0)
    sync = reference.gear(3).synchroniser
    slip = abs(run["speed_matching_slip_rpm"][0]) * RPM
    cone_torque = reference.gear(3).reflected_inertia_kgm2 * slip / limit + 2.0
    analytic = cone_torque * math.sin(math.radians(sync.cone_angle_deg)) / (sync.n_cones * sync.cone_friction * sync.mean_cone_radius)
    assert force == pytest.approx(analytic, rel=design.sizing.FORCE_TOLERANCE + 1e-3)


def test_cold_component_drag_needs_more_force_than_warm(reference):
    # Published trend (paper §3, spec §6): the drag is much higher in cold oil, so the same engagement time
    # needs a larger sleeve force at 0 °C than at 40 °C where the drag resists synchronisation: an upshift (the
    # unloaded cone films and bearings hold the open shaft back), and the paper's 4-3 on its flooded open clutch
    # (the first reproduction's steady 1 L/min). With cooling on demand the cold open pack is nearly dry and the
    # cold drag aids the 4-3 (docs/models.md, cold oil).
    cold = force_sizing(reference, "4-5", 0.0, 0.1).sleeve_force_n
    warm = force_sizing(reference, "4-5", 40.0, 0.1).sleeve_force_n
    assert cold > 1.5 * warm
    flooded = reference.with_values(FIRST_REPRODUCTION_CLUTCHES)
    assert force_sizing(flooded, "4-3", 0.0, 0.1).sleeve_force_n > 1.5 * force_sizing(flooded, "4-3", 40.0, 0.1).sleeve_force_n


def test_a_shared_force_is_the_largest_of_the_synchronisers_own_least_forces(reference):
    requirements = design.Requirements(engagement_time_limit_s=0.06, min_blocking_margin=1.0, **LOOSE_THERMAL)
    own = design.size(reference, ["4-3", "3-4"], [40.0], requirements, FORCE_ONLY, force_sharing="per_synchroniser", region=False)
    alone = design.size(reference, ["4-3"], [40.0], requirements, FORCE_ONLY, region=False)
    shared = design.size(reference, ["4-3", "3-4"], [40.0], requirements, FORCE_ONLY, region=False)
    assert own.forces[3] == pytest.approx(alone.sleeve_force_n, rel=1e-12)
    assert own.forces[3] != pytest.approx(own.forces[4], rel=0.01)
    assert shared.sleeve_force_n == pytest.approx(max(own.forces.values()), rel=design.sizing.FORCE_TOLERANCE)
    assert set(shared.cases["sleeve_force_n"]) == {shared.sleeve_force_n}


def test_size_verifies_a_geometry_sizing_and_never_loses_to_the_reference(reference):
    requirements = design.Requirements(engagement_time_limit_s=0.1)
    variables = {"sleeve_force_n": (100.0, 4000.0), "n_cones": (1, 3), "mean_cone_diameter_mm": (60.0, 110.0),
                 "cone_angle_deg": (7.0, 9.0), "chamfer_angle_deg": (25.0, 65.0)}
    result = design.size(reference, ["4-3", "2-3"], [20.0, 40.0], requirements, variables, region=True)
    assert result.feasible
    row = result.designs.iloc[0]
    assert row["gear"] == 3 and row["blocking_margin_sized"] >= 1.1
    # The reference (378 N, 2 x 95 mm) meets these cases too, so the least force is not above it.
    reference_runs = [design.evaluate(reference, shift, t, {"sleeve_force_n": [reference.actuator.sleeve_force_n]})
                      for shift in ("4-3", "2-3") for t in (20.0, 40.0)]
    if all(r["outcome"][0] == "engaged" and r["engagement_time_s"][0] <= 0.1 for r in reference_runs):
        assert result.sleeve_force_n <= reference.actuator.sleeve_force_n
    assert (result.cases["binding_margin"] >= 0.0).all()
    labels = result.region["label"]
    assert (labels == 0).any() and (labels != 0).any()  # the plot shows a boundary


# ----------------------------------------------------------------------------- the command


SMALL_SPEC = """
shifts = ["4-3"]
temperatures_c = [40.0]
[requirements]
engagement_time_limit_s = 0.06
[variables.sleeve_force_n]
low = 100.0
high = 3000.0
"""


@pytest.mark.parametrize("edit, field, allowed", [
    ("[requirements]\nmin_blocking_margin = 0.8", "requirements.min_blocking_margin", "between 1 and 3"),
    ("[variables.mean_cone_diameter_mm]\nlow = 60.0\nhigh = 400.0", "variables.mean_cone_diameter_mm.high", "between 20 and 250"),
    ("[variables.cone_angle_deg]\nlow = 6.0\nhigh = 9.0", "variables.cone_angle_deg.low", "self-locks"),
    ("temperatures_c = [-60.0]", "temperatures_c.0", "between -40 and 150"),
])
def test_invalid_spec_field_is_one_line_naming_it_and_exit_2(capsys, tmp_path, edit, field, allowed):
    spec = tmp_path / "spec.toml"
    spec.write_text(edit + "\n", encoding="utf-8")
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "size", spec, "--out", out)
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and field in lines[0] and allowed in lines[0], err
    assert not out.exists()


def test_out_folder_policy_refuses_a_non_empty_folder_unless_forced(capsys, tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SMALL_SPEC, encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    mine = out / "notes.txt"
    mine.write_text("keep me", encoding="utf-8")
    code, _, err = run_cli(capsys, "size", spec, "--out", out)
    assert code == 2 and "not empty" in err and "--force" in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    code, _, err = run_cli(capsys, "size", spec, "--out", out, "--force", "--plot", tmp_path / "region.png")
    assert code == 0, err
    designs = pd.read_csv(out / "sizing_designs.csv")
    assert "sleeve_force_n_sized" in designs and designs["feasible"].all()
    assert (out / "sized_transmission.toml").is_file() and (tmp_path / "region.png").read_bytes()[:4] == b"\x89PNG"
    assert mine.read_text(encoding="utf-8") == "keep me"
    assert "next: dctsync shift 4-3 --temperature-c 40 --output-speed-rpm 1500.0" in err
    # the docstring's example: the figure inside an --out folder the command creates
    fresh = tmp_path / "fresh"
    code, _, err = run_cli(capsys, "size", spec, "--out", fresh, "--plot", fresh / "region.png")
    assert code == 0, err
    assert (fresh / "region.png").read_bytes()[:4] == b"\x89PNG" and (fresh / "sizing_cases.csv").is_file()
    # a figure in a folder that neither exists nor is created is refused before any work
    code, _, err = run_cli(capsys, "size", spec, "--plot", tmp_path / "missing" / "region.png")
    assert code == 2 and "does not exist" in err and not (tmp_path / "missing").exists()


def test_default_temperatures_add_minus_20_only_where_the_fluid_was_fitted(reference):
    # The reference ATF is fitted over 0-60 °C (paper Table 1): -20 °C would be an extrapolation.
    assert design.default_temperatures(reference) == [0.0, 20.0, 40.0, 60.0]
    colder = reference.with_values({"fluid.temperature_c": [-20.0, 40.0, 60.0]})
    assert design.default_temperatures(colder) == [-20.0, 0.0, 20.0, 40.0, 60.0]
