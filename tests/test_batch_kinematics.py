"""A sweep group at per-sample output speeds: its tables, brackets and runs against the one-shift path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dctsync.engine import model as hybrid
from dctsync.reflection import RPM, build_drag_model, solve_free_wheel
from dctsync.shift import shift_parameters, simulate_shift
from dctsync.sweep import Study, batch, runner
from dctsync.sweep.study import METRIC_NAMES
from dctsync.transmission import reference_transmission

TRANSMISSIONS = {variant: reference_transmission().with_values({"model_variant": variant})
                 for variant in ("corrected", "paper")}
# Output speeds [rpm] and oil temperatures [°C] spread over the ranges a study may draw.
SPEEDS_RPM = np.array([1.0, 37.3, 811.7, 1500.0, 2222.2, 4999.9, 12345.6, 20000.0])
TEMPERATURES_C = np.array([-30.0, -20.0, 0.5, 23.7, 40.0, 61.3, 95.0, 140.0])


@pytest.mark.parametrize("variant", sorted(TRANSMISSIONS))
@pytest.mark.parametrize("shift", ["4-3", "3-4", "2-1", "6-5", "1-2"])
def test_group_tables_equal_build_drag_model_at_each_speed(variant, shift):
    # One group model, built at the first sample's speed and oil; every sample's table, offsets, engine,
    # sleeve and locked speeds and free-wheel bracket are bit-identical to build_drag_model's at its own.
    transmission = TRANSMISSIONS[variant]
    engaged, target = transmission.shift_pair(shift)
    speeds = SPEEDS_RPM * RPM
    model = build_drag_model(transmission, target, engaged, float(speeds[3]), float(TEMPERATURES_C[5]))
    kinematics = batch.group_kinematics(transmission, model, speeds)
    tables = batch.group_tables(transmission, model, TEMPERATURES_C, kinematics)
    for i, (speed, temperature) in enumerate(zip(speeds, TEMPERATURES_C)):
        exact = build_drag_model(transmission, target, engaged, float(speed), float(temperature))
        assert np.array_equal(kinematics.dc[i], exact.dc)
        assert kinematics.engine[i] == exact.engine_speed
        assert kinematics.sleeve[i] == exact.sleeve_speed
        assert kinematics.locked[i] == exact.locked_speed
        assert (kinematics.low[i], kinematics.high[i]) == exact.equilibrium_bracket()
        rows = exact.table.shape[0]
        assert np.array_equal(tables[i, :rows], exact.table)
        assert not tables[i, rows:].any()  # padding: zero rows, which the kernels skip


@pytest.mark.parametrize("variant", sorted(TRANSMISSIONS))
@pytest.mark.parametrize("shift", ["4-3", "5-6"])
def test_group_free_wheel_speed_is_solve_free_wheel_at_each_sample(variant, shift):
    transmission = TRANSMISSIONS[variant]
    engaged, target = transmission.shift_pair(shift)
    speeds = SPEEDS_RPM[1:-1] * RPM
    temperatures = TEMPERATURES_C[1:-1]
    model = build_drag_model(transmission, target, engaged, float(speeds[0]), float(temperatures[0]))
    kinematics = batch.group_kinematics(transmission, model, speeds)
    P = batch.parameter_matrix(transmission, target, speeds, np.full(speeds.size, 400.0), np.full(speeds.size, 0.5))
    P[:, hybrid.P_TIME_LIMIT] = 1e-4  # the free-wheel speed is found before the engagement starts
    status, initial, *_ = batch.simulate_group(transmission, model, P, temperatures, 1e-6, kinematics)
    for i, (speed, temperature) in enumerate(zip(speeds, temperatures)):
        assert status[i] == batch.FREE_WHEEL_OK
        assert initial[i] == solve_free_wheel(build_drag_model(transmission, target, engaged, float(speed),
                                                               float(temperature)))


def _fast_values(transmission, path):
    """Two allowed values of a fast field: its reference value scaled down and up a little."""
    section, name, _ = batch.fast_field(path)
    owner = transmission.gear(3).synchroniser if section == "synchroniser" else transmission.actuator
    value = float(getattr(owner, name))
    if name == "dog_teeth":
        return [value - 2.0, value + 4.0]
    if name in ("dog_window_fraction", "cone_friction", "cone_static_friction"):
        return [value * 0.9, value * 1.05]
    return [value * 0.93, value * 1.07] if value else [0.01, 0.02]


@pytest.mark.parametrize("path", sorted([f"gears.*.synchroniser.{name}" for name in batch.FAST_SYNCHRONISER_FIELDS]
                                        + [f"actuator.{name}" for name in batch.FAST_ACTUATOR_FIELDS
                                           if name != "sleeve_force_n"]))
def test_parameter_matrix_equals_shift_parameters_on_with_values(path):
    # The guarantee the runner once checked per group: each fast field, varied per sample, gives the
    # rows shift_parameters gives on the transmission rebuilt (and validated) with that value;
    # the sleeve speed is per sample too.
    transmission = reference_transmission()
    values = np.array(_fast_values(transmission, path))
    section, name, _ = batch.fast_field(path)
    speeds = np.array([900.0, 2750.5]) * RPM
    forces, alignments = np.array([333.0, 512.5]), np.array([0.05, 0.95])
    P = batch.parameter_matrix(transmission, 3, speeds, forces, alignments, 0.4, {(section, name): values})
    for i in range(2):
        variant = transmission.with_values({path: float(values[i])})
        expected = shift_parameters(variant, 3, float(speeds[i]), sleeve_force_n=float(forces[i]),
                                    dog_alignment=float(alignments[i]), time_limit_s=0.4)
        assert np.array_equal(P[i], expected), path


@pytest.mark.parametrize("point", [("engine_speed_rpm", 1500.0, 3000.0), ("output_speed_rpm", 400.0, 2500.0)])
def test_chunk_rows_at_drawn_speeds_equal_simulate_shift(point):
    # A drawn operating point gives every sample its own output speed, all in one group per shift:
    # each row equals simulate_shift at that sample (outcome, reason, every metric, the flags).
    name, low, high = point
    study = Study.from_dict({"shifts": ["4-3", "2-3"], "metrics": ["all"], "chunk_size": 100,
                             "design": {"grid": False, "samples": 6, "seed": 11},
                             "factors": {"temperature_c": {"low": -15.0, "high": 60.0},
                                         name: {"low": low, "high": high},
                                         "dog_alignment": {"distribution": "uniform01"},
                                         "sleeve_force_n": {"low": 300.0, "high": 500.0},
                                         "gears.*.synchroniser.cone_friction": {"low": 0.08, "high": 0.12}}})
    transmission = study.load_transmission()
    frame = runner.compute_chunk(runner.Job(study, transmission), 0)
    ran = frame[frame["error"] == ""]  # (an output speed may put the engine out of its range)
    assert ran["output_speed_rpm"].nunique() == len(ran) >= 10
    for row in ran.to_dict("records"):
        variant = transmission.with_values({path: row[path] for path in study.transmission_fields})
        result = simulate_shift(variant, row["shift"], row["temperature_c"], row["output_speed_rpm"],
                                sleeve_force_n=row["sleeve_force_n"], dog_alignment=row["dog_alignment"], record=False)
        assert (row["outcome"], row["reason"]) == (result.outcome, result.reason)
        assert row["extrapolated"] == result.extrapolated
        assert row["thermal_limit_exceeded"] == result.metrics["thermal_limit_exceeded"]
        # a drawn engine speed (the factor's column) is the result's to rounding: the output speed is derived from it
        assert row["engine_speed_rpm"] == pytest.approx(result.metrics["engine_speed_rpm"], rel=1e-15)
        for metric in METRIC_NAMES:
            if metric == name:  # the column holds the factor
                continue
            expected, got = float(result.metrics[metric]), float(row[metric])
            assert (math.isnan(got) and math.isnan(expected)) or got == expected, metric
