"""Drag fields varied per sample (dctsync.sweep.drag_fields) against a transmission per sample, bit for bit.

Each field the map covers, at several values, temperatures and output speeds, on shifts whose open pack
is each of the two: the element table, the folded drag table, the engine's parameters, the validity
flags and the cone area equal those of ``build_drag_model`` on ``Transmission.with_values`` (the slow
path), and each refused value is refused with the slow path's message. A chunk of a study drawing
these fields equals, column by column, the same chunk computed with a transmission per sample.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from dctsync.reflection import RPM, build_drag_model
from dctsync.shift import shift_parameters
from dctsync.sweep import Study, batch, drag_fields, runner
from dctsync.transmission import TransmissionError, reference_transmission
from dctsync.validity import extrapolated, validity_checks

#: Every field the map covers, with values inside its plausible range and the band's cross-check.
FIELDS = {
    "clutches.*.clearance_mm": [0.1, 0.1234567, 0.3, 0.61],
    "clutches.odd.clearance_mm": [0.05, 0.27],
    "clutches.even.inner_radius_mm": [55.0, 61.3],
    "clutches.*.outer_radius_mm": [85.0, 99.7],
    "clutches.*.contact_angle_deg": [0.0, 33.3, 80.0],
    "clutches.odd.n_interfaces": [1.0, 7.0, 40.0],
    "clutches.*.cooling.open_flow_l_min": [0.0, 0.37, 4.2],
    "clutches.even.cooling.open_flow_l_min": [1.1],
    "bearings.*.load_n": [0.0, 123.4, 5e3],
    "bearings.3.pitch_diameter_mm": [25.5, 71.0],
    "gears.*.synchroniser.cone_film_gap_mm": [0.05, 0.1717, 0.4],
    "gears.2.synchroniser.cone_film_gap_mm": [0.3],
}
#: Shifts whose open pack is the odd one (target 3, 5) and the even one (target 4, 2).
SHIFTS = ("4-3", "3-4", "6-5", "1-2")


def _group(transmission, shift, temperatures, speeds_rpm, values):
    """What compute_chunk computes for one group: the model, its kinematics and the rows' element tables."""
    engaged, target = transmission.shift_pair(shift)
    speed = np.asarray(speeds_rpm) * RPM
    model = build_drag_model(transmission, target, engaged, float(speed[0]), float(temperatures[0]))
    kinematics = batch.group_kinematics(transmission, model, speed)
    params = batch.group_parameters(transmission, model, temperatures, kinematics)
    drag_fields.apply(params, drag_fields.element_overrides(transmission, model, temperatures, values))
    return model, kinematics, params


def _clearance_group(shift, temperature, speed_rpm, chosen):
    """A group of rows at one temperature and output speed, one drawn clearance each."""
    n = len(chosen)
    return _group(reference_transmission(), shift, np.full(n, temperature), np.full(n, speed_rpm),
                  {"clutches.*.clearance_mm": np.asarray(chosen)})


@pytest.mark.parametrize("path", list(FIELDS))
def test_every_drag_field_equals_build_drag_model_row_by_row(path):
    transmission = reference_transmission()
    assert drag_fields.drag_field(path) is not None and batch.fast_field(path) is None
    chosen = np.array(FIELDS[path] * 2)
    n = chosen.size
    temperatures = np.linspace(-10.0, 95.0, n)
    speeds_rpm = np.linspace(900.0, 3700.0, n)
    for shift in SHIFTS:
        model, kinematics, params = _group(transmission, shift, temperatures, speeds_rpm, {path: chosen})
        tables = batch.group_tables(transmission, model, temperatures, kinematics, params)
        start = kinematics.sleeve * 0.7  # a start speed below the sleeve's, as a downshift's free wheel
        flags = extrapolated(transmission, model, temperatures, start, kinematics=kinematics, params=params)
        P = batch.parameter_matrix(transmission, model.target_gear, kinematics.sleeve, np.full(n, 400.0),
                                   np.full(n, 0.5), 0.5, temperature_c=temperatures)
        for i in range(n):
            variant = transmission.with_values({path: float(chosen[i])})
            exact = build_drag_model(variant, model.target_gear, model.engaged_gear, float(kinematics.output_speed[i]),
                                     float(temperatures[i]))
            assert np.array_equal(params[i], exact.params), (shift, i)
            assert np.array_equal(tables[i, :exact.table.shape[0]], exact.table), (shift, i)
            assert not tables[i, exact.table.shape[0]:].any()
            assert np.array_equal(kinematics.dc[i], exact.dc)
            assert flags[i] == extrapolated(variant, exact, temperatures[i], start[i])[0], (shift, i)
            expected_P = shift_parameters(variant, model.target_gear, float(kinematics.sleeve[i]), sleeve_force_n=400.0,
                                          dog_alignment=0.5, time_limit_s=0.5, temperature_c=float(temperatures[i]))
            assert np.array_equal(P[i], expected_P)
            # what the metrics and the thermal rows read besides P: the cone area, the model's ratio and variant
            gear = variant.gear(model.target_gear)
            assert gear.synchroniser.cone_area_mm2 == transmission.gear(model.target_gear).synchroniser.cone_area_mm2
            assert (exact.target_ratio, exact.variant) == (model.target_ratio, model.variant)
            assert exact.engine_speed == kinematics.engine[i]
        assert drag_fields.verified(transmission, model, {path: chosen}, kinematics.output_speed, temperatures, params)


def test_the_validity_flags_follow_each_rows_clearance():
    # a wide gap breaks the gap Reynolds limit at 90 °C and 2000 rpm where a narrow one does not: every reason's
    # flag must come from each row's clearance, not the group's first
    transmission, chosen, temperatures = reference_transmission(), [0.1, 0.9, 0.1, 0.9], np.full(4, 90.0)
    model, kinematics, params = _clearance_group("4-3", 90.0, 2000.0, chosen)
    checks = validity_checks(transmission, model, temperatures, np.zeros(4), kinematics=kinematics, params=params)
    reynolds = next(reason for reason in checks if "gap Reynolds" in reason)
    assert list(checks[reynolds]) == [False, True, False, True]
    for i, value in enumerate(chosen):
        variant = transmission.with_values({"clutches.*.clearance_mm": float(value)})
        expected = validity_checks(variant, build_drag_model(variant, model.target_gear, model.engaged_gear,
                                                             2000.0 * RPM, 90.0), 90.0, 0.0)
        assert {reason: bool(flags[i]) for reason, flags in checks.items()} == {
            reason: bool(flags[0]) for reason, flags in expected.items()}


def test_a_refused_value_gets_the_message_of_with_values():
    transmission = reference_transmission()
    values = {"clutches.*.clearance_mm": np.array([0.15, 0.001, 1.5, 0.3, np.nan, 0.2]),
              "clutches.even.inner_radius_mm": np.array([60.0, 60.0, 60.0, 79.0, 60.0, 90.0]),
              "bearings.*.load_n": np.array([1.0, 1.0, 1.0, 1.0, 1.0, -3.0]),
              "clutches.odd.n_interfaces": np.array([8.0, 8.0, 8.0, 8.0, 8.0, 8.5])}
    rows = np.arange(6)
    messages = drag_fields.row_problems(transmission, values, rows)
    for i in rows:
        try:
            transmission.with_values({path: float(v[i]) for path, v in values.items()})
            expected = ""
        except TransmissionError as error:
            expected = "; ".join(str(error).splitlines())
        assert messages[i] == expected, i
    assert messages[0] == "" and all(messages[1:])  # out of range, over 1/20 of the band, the band inverted, NaN


def test_rows_alike_but_for_a_drag_field_are_different_drag_cases():
    # one temperature and speed for all: only the clearance tells the rows' drag apart
    transmission, chosen, temperatures = reference_transmission(), np.array([0.1, 0.3, 0.1, 0.3]), np.full(4, 40.0)
    model, kinematics, params = _clearance_group("4-3", 40.0, 2000.0, chosen)
    tables = batch.group_tables(transmission, model, temperatures, kinematics, params)
    cases = batch.drag_cases(tables, kinematics.dc, kinematics.locked, kinematics.low, kinematics.high,
                             (temperatures, kinematics.sleeve), (chosen,))
    assert list(cases.which) == [0, 1, 0, 1]
    assert np.array_equal(cases.tables[0], tables[0]) and np.array_equal(cases.tables[1], tables[1])


def _slow_chunk(monkeypatch, job):
    with monkeypatch.context() as patch:
        patch.setattr(drag_fields, "drag_field", lambda path: None)  # every field rebuilds the transmission
        return runner.compute_chunk(job, 0)


def test_a_chunk_drawing_drag_fields_equals_a_transmission_per_sample(monkeypatch):
    study = Study.from_dict({
        "shifts": ["4-3", "3-4"], "chunk_size": 60, "metrics": ["all"],
        "design": {"grid": False, "samples": 30, "seed": 3},
        "factors": {"temperature_c": {"values": [-5.0, 40.0]},  # repeated: cases told apart by the fields only
                    "sleeve_force_n": {"low": 300.0, "high": 500.0},
                    "clutches.*.clearance_mm": {"distribution": "normal", "mean": 0.15, "std": 0.1},
                    "clutches.odd.cooling.open_flow_l_min": {"low": 0.0, "high": 3.0},
                    "bearings.*.load_n": {"low": 0.0, "high": 400.0},
                    "clutches.even.n_interfaces": {"low": 6, "high": 12},
                    "clutches.odd.outer_radius_mm": {"low": 95.0, "high": 101.0},
                    "clutches.*.contact_angle_deg": {"low": 10.0, "high": 40.0},
                    "gears.*.synchroniser.cone_film_gap_mm": {"low": 0.1, "high": 0.3},
                    "gears.*.synchroniser.cone_friction": {"low": 0.08, "high": 0.12},
                    "concentric_shafts.length_mm": {"values": [120.0, 150.0]}}})  # a slow field beside them
    job = runner.Job(study, study.load_transmission())
    fast = runner.compute_chunk(job, 0)
    slow = _slow_chunk(monkeypatch, job)
    assert (fast["outcome"] == "error").any() and (fast["outcome"] == "engaged").any()  # a clearance below 0.01 mm
    assert fast["extrapolated"].any()  # cold oil
    pd.testing.assert_frame_equal(fast, slow, check_exact=True)


def test_the_fluid_columns_take_the_open_packs_flow_when_the_packs_differ():
    # the probe runs where both packs get the same flow (the reference): the flow column must still be the open
    # pack's where they differ (it was the odd pack's for both before)
    transmission = reference_transmission()
    batch.element_parameters(transmission, build_drag_model(transmission, 3, 4, 200.0, 40.0), [40.0])  # probe
    variant = transmission.with_values({"clutches.odd.cooling.open_flow_l_min": 2.5})
    for target, engaged in ((3, 4), (4, 3)):
        model = build_drag_model(variant, target, engaged, 200.0, 40.0)
        params = batch.element_parameters(variant, model, [-5.0, 40.0, 70.0])
        for row, temperature in zip(params, (-5.0, 40.0, 70.0)):
            assert np.array_equal(row, build_drag_model(variant, target, engaged, 200.0, temperature).params)


def test_a_grid_of_drag_field_values_shares_surrogates_as_a_transmission_per_value_does(monkeypatch):
    # each (temperature, clearance) cell is one drag case: its surrogate is built on that cell's table
    study = Study.from_dict({
        "shifts": ["4-3"], "chunk_size": 48,
        "design": {"grid": True, "samples": 12, "seed": 4, "drag_surrogate": "on"},
        "factors": {"temperature_c": {"values": [20.0, 50.0]},
                    "output_speed_rpm": {"values": [1500.0]},
                    "clutches.*.clearance_mm": {"values": [0.1, 0.3]},
                    "sleeve_force_n": {"low": 300.0, "high": 500.0}}})
    # a steady film: the surrogate covers every term (a film in time keeps its clutch exact)
    steady = study.load_transmission().with_values({"clutches.*.film": "steady"})
    job = runner.Job(study, steady)
    fast = runner.compute_chunk(job, 0)
    slow = _slow_chunk(monkeypatch, job)
    assert fast["drag_surrogate_bound_nm"].notna().all()
    assert fast.groupby(["temperature_c", "clutches.*.clearance_mm"])["drag_surrogate_bound_nm"].nunique().eq(1).all()
    assert fast["drag_surrogate_bound_nm"].nunique() == 4
    pd.testing.assert_frame_equal(fast, slow, check_exact=True)


def test_a_map_that_misses_the_exact_table_falls_back_to_a_transmission_per_sample(monkeypatch):
    study = Study.from_dict({"shifts": ["3-4"], "chunk_size": 8, "design": {"grid": False, "samples": 8, "seed": 6},
                             "factors": {"clutches.*.clearance_mm": {"low": 0.1, "high": 0.3}}})
    job = runner.Job(study, study.load_transmission())
    slow = _slow_chunk(monkeypatch, job)
    with monkeypatch.context() as patch:
        patch.setattr(drag_fields, "element_overrides", lambda *args: [])  # a map that writes nothing
        patch.setattr(drag_fields, "_VERIFIED", {})
        fallback = runner.compute_chunk(job, 0)
        assert next(iter(drag_fields._VERIFIED.values()))[1] is False
    pd.testing.assert_frame_equal(fallback, slow, check_exact=True)


def test_two_bearings_of_one_name_take_the_slow_path_and_a_first_row_at_the_files_values_proves_nothing():
    # a bearing's drag row is found by its name: with two of one name the drawn load would reach both rows, so the
    # map declines; and the run-time check compares a sample that differs from the first, not the first alone
    from dctsync.reflection import RPM, build_drag_model

    twin = reference_transmission().with_values({"bearings.1.name": "inter-shaft needle 1"})
    model = build_drag_model(twin, 3, 4, 1500.0 * RPM, 40.0)
    values = {"bearings.0.load_n": np.array([0.0, 100.0])}
    assert drag_fields.element_overrides(twin, model, np.full(2, 40.0), values) is None
    # a wrong map (the load written into every bearing row) is caught though its first row holds the file's value
    transmission = reference_transmission()
    model = build_drag_model(transmission, 3, 4, 1500.0 * RPM, 40.0)
    params = np.repeat(model.params[None], 2, axis=0)
    bearing_rows = [e for e, name in enumerate(model.names) if name.startswith("inter-shaft")]
    params[1, bearing_rows, 3] = 100.0
    drag_fields._VERIFIED.clear()
    assert not drag_fields.verified(transmission, model, values, np.full(2, 1500.0 * RPM), np.full(2, 40.0), params)
