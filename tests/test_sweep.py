"""Design studies: the batch kernel against the single-shift runner, determinism, resume, Dask, errors."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pandas as pd
import pytest

from dctsync.reflection import RPM, build_drag_model
from dctsync.shift import shift_parameters, simulate_shift
from dctsync.sweep import Study, StudyError, load_results, load_study, report, run
from dctsync.sweep import batch, runner
from dctsync.sweep.report import wilson_interval
from dctsync.sweep.study import BLOCK, METRIC_NAMES
from dctsync.thermal import THERMAL_FLAG_NAMES
from dctsync.transmission import reference_transmission

# Warm oil, 4-3 and 3-4: every run engages in a few milliseconds of compute.
SMALL = {
    "shifts": ["4-3", "3-4"],
    "factors": {
        "temperature_c": {"low": 30.0, "high": 60.0},
        "dog_alignment": {"distribution": "uniform01"},
        "sleeve_force_n": {"values": [350.0, 450.0]},
    },
    "design": {"grid": True, "samples": 6, "seed": 7},
    "chunk_size": 5,
}


def small_study(**changes) -> Study:
    data = {**SMALL, **changes}
    return Study.from_dict(data)


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """The small study run in this process, one chunk at a time."""
    out = tmp_path_factory.mktemp("baseline")
    run(small_study(), out, workers=1, progress=False)
    return out, load_results(out)


# ----------------------------------------------------------------------------- the fast paths


@pytest.mark.parametrize("temperature_c", [-35.0, -20.0, 0.0, 23.7, 40.0, 95.0, 150.0])
@pytest.mark.parametrize("shift", [(3, 4), (2, 1), (6, 5)])
def test_fluid_reparameterisation_equals_build_drag_model(temperature_c, shift):
    transmission = reference_transmission()
    target, engaged = shift
    built_elsewhere = build_drag_model(transmission, target, engaged, 1800.0 * RPM, 40.0)
    fast = batch.reparameterise(built_elsewhere, transmission, temperature_c)
    exact = build_drag_model(transmission, target, engaged, 1800.0 * RPM, temperature_c)
    scale = np.maximum(np.abs(exact.params), 1e-300)
    assert np.max(np.abs(fast.params - exact.params) / scale) <= 1e-12
    assert np.array_equal(fast.dk, exact.dk) and np.array_equal(fast.dc, exact.dc)


def test_parameter_matrix_equals_shift_parameters():
    transmission = reference_transmission()
    forces = np.array([150.0, 399.9, 400.0, 812.5])
    alignments = np.array([0.0, 0.25, 0.5, 0.999])
    P = batch.parameter_matrix(transmission, 5, 2100.0 * RPM, forces, alignments, time_limit_s=0.3)
    for row, force, alignment in zip(P, forces, alignments):
        expected = shift_parameters(transmission, 5, 2100.0 * RPM, sleeve_force_n=force, dog_alignment=alignment,
                                    time_limit_s=0.3)
        assert np.array_equal(row, expected)


def test_metric_names_are_those_of_simulate_shift():
    # every metric a study may keep, then the thermal verdict (a bool: a sweep column of its own)
    result = simulate_shift(reference_transmission(), "4-3", record=False)
    assert tuple(result.metrics) == METRIC_NAMES + THERMAL_FLAG_NAMES[:1]


def test_batch_metrics_equal_simulate_shift():
    # Every metric of the chunk path against simulate_shift(record=False) for the same sample,
    # including timeouts (cold oil), a field varied per sample inside the kernel's group (cone
    # friction), one written into each sample's drag table (the cone film gap: dctsync.sweep.drag_fields)
    # and one that rebuilds the transmission (the concentric shafts' length).
    study = Study.from_dict({"shifts": ["4-3", "3-2", "2-1"], "metrics": ["all"], "chunk_size": 100,
                             "design": {"grid": False, "samples": 5, "seed": 2},
                             "factors": {"temperature_c": {"values": [-10.0, 20.0, 55.0]},
                                         "dog_alignment": {"distribution": "uniform01"},
                                         "sleeve_force_n": {"low": 300.0, "high": 500.0},
                                         "gears.*.synchroniser.cone_friction": {"low": 0.08, "high": 0.12},
                                         "gears.*.synchroniser.cone_film_gap_mm": {"values": [0.2, 0.24]},
                                         "concentric_shafts.length_mm": {"values": [120.0, 150.0]}}})
    transmission = study.load_transmission()
    frame = runner.compute_chunk(runner.Job(study, transmission), 0)
    assert set(frame["outcome"]) >= {"engaged", "timeout"}
    for row in frame.to_dict("records"):
        variant = transmission.with_values({path: row[path] for path in study.transmission_fields})
        result = simulate_shift(variant, row["shift"], row["temperature_c"], row["output_speed_rpm"],
                                sleeve_force_n=row["sleeve_force_n"], dog_alignment=row["dog_alignment"], record=False)
        assert row["outcome"] == result.outcome
        assert row["reason"] == result.reason
        for name in METRIC_NAMES:
            expected, got = float(result.metrics[name]), float(row[name])
            if math.isnan(expected):
                assert math.isnan(got), name
            else:
                assert got == pytest.approx(expected, rel=1e-9, abs=1e-300), name


def test_parameter_matrix_varies_synchroniser_fields_like_with_values():
    transmission = reference_transmission()
    values = {"cone_friction": [0.07, 0.12], "dog_chamfer_angle_deg": [55.0, 61.5], "dog_teeth": [30.0, 40.0],
              "dog_window_fraction": [0.05, 0.4], "chamfer_friction": [0.08, 0.12]}
    overrides = {("synchroniser", name): np.array(v) for name, v in values.items()}
    overrides[("actuator", "sleeve_damping_n_s_m")] = np.array([10.0, 90.0])
    P = batch.parameter_matrix(transmission, 4, 1700.0 * RPM, np.array([380.0, 420.0]), np.array([0.1, 0.9]), 0.5, overrides)
    for i in range(2):
        updates = {f"gears.*.synchroniser.{name}": v[i] for name, v in values.items()}
        updates["actuator.sleeve_damping_n_s_m"] = overrides[("actuator", "sleeve_damping_n_s_m")][i]
        expected = shift_parameters(transmission.with_values(updates), 4, 1700.0 * RPM, sleeve_force_n=[380.0, 420.0][i],
                                    dog_alignment=[0.1, 0.9][i])
        assert np.array_equal(P[i], expected)


# ----------------------------------------------------------------------------- determinism


def test_samples_do_not_depend_on_how_they_are_split():
    study = Study.from_dict({"shifts": ["4-3"], "design": {"grid": False, "samples": 3 * BLOCK + 17, "seed": 3},
                             "factors": {"temperature_c": {"distribution": "normal", "mean": 40, "std": 10, "low": 0, "high": 80},
                                         "sleeve_force_n": {"values": [300, 400, 500]}}})
    whole = study.samples(0, study.n_runs)
    cuts = [0, 5, BLOCK - 1, BLOCK + 1, 2 * BLOCK + 600, study.n_runs]
    pieces = [study.samples(a, b) for a, b in zip(cuts, cuts[1:])]
    for name, values in whole.items():
        assert np.array_equal(values, np.concatenate([piece[name] for piece in pieces]))
    assert (whole["temperature_c"] >= 0).all() and (whole["temperature_c"] <= 80).all()
    assert set(np.unique(whole["sleeve_force_n"])) == {300.0, 400.0, 500.0}


def test_results_identical_across_workers_and_chunk_sizes(baseline, tmp_path):
    _, expected = baseline
    assert len(expected) == 2 * 2 * 6 and expected["sample"].tolist() == list(range(24))
    assert (expected["outcome"] == "engaged").all()
    for workers, chunk_size in ((2, 5), (2, 7), (1, 24)):
        out = tmp_path / f"w{workers}c{chunk_size}"
        run(small_study(chunk_size=chunk_size), out, workers=workers, progress=False)
        pd.testing.assert_frame_equal(load_results(out), expected, check_exact=True)


def test_interrupted_study_resumes_without_redoing_or_duplicating(baseline, tmp_path):
    _, expected = baseline
    out = tmp_path / "interrupted"
    first = run(small_study(), out, workers=1, progress=False, max_chunks=2)
    assert first["chunks_run"] == 2 and not first["complete"]
    with pytest.raises(StudyError, match="resume"):
        run(small_study(), out, workers=1, progress=False)
    files = runner.chunk_files(out)
    stamps = {p.name: p.stat().st_mtime_ns for p in files}
    second = run(small_study(), out, workers=2, progress=False, resume=True)
    assert second["chunks_run"] == small_study().n_chunks - 2 and second["complete"]
    assert {p.name: p.stat().st_mtime_ns for p in files} == stamps  # finished chunks untouched
    # A chunk lost (a worker killed before its rename leaves only a temporary file) is redone.
    runner.chunk_files(out)[1].unlink()
    (out / "chunks" / ".chunk_000001.parquet.tmp-123-4").write_bytes(b"partial")
    third = run(small_study(), out, workers=1, progress=False, resume=True)
    assert third["chunks_run"] == 1
    results = load_results(out)
    assert not results["sample"].duplicated().any()
    pd.testing.assert_frame_equal(results, expected, check_exact=True)


def test_resume_refuses_a_different_study(baseline, tmp_path):
    out = tmp_path / "other"
    run(small_study(), out, workers=1, progress=False, max_chunks=1)
    with pytest.raises(StudyError, match="different study"):
        run(small_study(design={"grid": True, "samples": 6, "seed": 8}), out, workers=1, progress=False, resume=True)


def test_dask_local_cluster_gives_the_local_table(baseline, tmp_path):
    distributed = pytest.importorskip("distributed")
    _, expected = baseline
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            run(small_study(), tmp_path / "dask", scheduler=client, progress=False)
    pd.testing.assert_frame_equal(load_results(tmp_path / "dask"), expected, check_exact=True)


# ----------------------------------------------------------------------------- outcomes


def test_direct_pass_fraction_equals_the_dog_window_fraction(tmp_path):
    # The samples differ only in the alignment at the apex station, so every tooth tip follows the
    # same drift (the slip left by unblocking) while the sleeve descends to the overlap depth. A
    # tooth meets a gap (direct pass, no indexing) when that drifted alignment lies in the window:
    # one arc of width w of the circle of alignments, probability w for alignment ~ U[0, 1).
    w, n = 0.3, 300
    study = Study.from_dict({"shifts": ["4-3"], "chunk_size": 100, "design": {"grid": False, "samples": n, "seed": 11},
                             "factors": {"dog_alignment": {"distribution": "uniform01"},
                                         "gears.*.synchroniser.dog_window_fraction": {"values": [w]}}})
    run(study, tmp_path / "window", workers=1, progress=False)
    results = load_results(tmp_path / "window")
    assert (results["outcome"] == "engaged").all()
    fraction = results["direct_pass"].mean()
    assert abs(fraction - w) <= 4.0 * math.sqrt(w * (1 - w) / n)
    # the direct passes form one arc no wider than the window (plus one sample spacing)
    passing = np.sort(results.loc[results["direct_pass"], "dog_alignment"].to_numpy())
    gaps = np.diff(np.concatenate([passing, passing[:1] + 1.0]))
    assert 1.0 - gaps.max() <= w + 8.0 / n
    assert (results.loc[results["direct_pass"], "apex_crossings"] == 0).all()


def test_error_row_carries_its_message_and_the_study_continues(tmp_path):
    study = Study.from_dict({"shifts": ["4-3"], "chunk_size": 10, "design": {"grid": False, "samples": 20, "seed": 5},
                             "factors": {"clutches.*.clearance_mm": {"distribution": "normal", "mean": 0.05, "std": 0.1}}})
    summary = run(study, tmp_path / "errors", workers=1, progress=False)
    results = load_results(tmp_path / "errors")
    bad = results["clutches.*.clearance_mm"] < 0.01  # below the plausible range of a clearance
    assert bad.any() and (~bad).any() and summary["complete"]
    assert (results.loc[bad, "outcome"] == "error").all()
    assert results.loc[bad, "error"].str.contains(r"clutches\.(?:odd|even)\.clearance_mm = -?[0-9.e-]+: must be between 0.01 and 2 mm").all()
    assert (results.loc[~bad, "outcome"] != "error").all() and (results.loc[~bad, "error"] == "").all()


# ----------------------------------------------------------------------------- the study file


def test_bad_study_file_is_refused_with_field_paths(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(textwrap.dedent("""
        shifts = ["4-3", "4-2"]
        metrics = ["engagement_time_s", "engagment_time_s"]
        [factors.temperature_c]
        low = -60.0
        high = 40.0
        [factors.sleeve_force_n]
        distribution = "normal"
        mean = 400.0
        [factors."gears.*.synchroniser.cone_frictio"]
        values = [0.1]
        [factors."clutches.*.clearance_mm"]
        values = [0.1, -0.2]
        [design]
        samples = 0
        colour = "red"
    """))
    with pytest.raises(ValueError) as caught:
        load_study(path)
    text = str(caught.value)
    for expected in ("design.samples = 0:", "design.colour: unknown field"):
        assert expected in text
    # The type errors come first; fix them and the remaining problems are all listed.
    path.write_text(path.read_text().replace("samples = 0", "samples = 2").replace('colour = "red"', ""))
    with pytest.raises(ValueError) as caught:
        load_study(path)
    text = str(caught.value)
    for expected in ("factors.temperature_c.low = -60.0: must be between -40 and 150 °C",
                     "factors.sleeve_force_n.std: missing",
                     "factors.gears.*.synchroniser.cone_frictio: names no factor",
                     "factors.clutches.*.clearance_mm.values.1 = -0.2: the transmission refuses it",
                     "shifts.1 = '4-2':",
                     "metrics.1 = 'engagment_time_s': not a metric"):
        assert expected in text


def test_example_study_loads():
    from importlib import resources

    study = load_study(resources.files("dctsync") / "data" / "example_study.toml")
    assert study.n_runs == 100_000 and len(study.shift_list()) == 10


# ----------------------------------------------------------------------------- the report


def test_wilson_interval_matches_the_formula():
    # k = 3 of n = 10, z = 1.96: (0.3 + 0.19208 -/+ 1.96 sqrt(0.021 + 0.009604)) / 1.38416
    low, high = wilson_interval(3, 10, z=1.96)
    assert float(low) == pytest.approx((0.3 + 0.19208 - 1.96 * math.sqrt(0.021 + 0.009604)) / 1.38416, rel=1e-12)
    assert float(high) == pytest.approx((0.3 + 0.19208 + 1.96 * math.sqrt(0.021 + 0.009604)) / 1.38416, rel=1e-12)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0


def test_report_writes_tables_and_plots(baseline, tmp_path):
    out, results = baseline
    written = report(out, tmp_path / "report")
    for key in ("report", "outcome_probabilities", "percentiles", "sensitivity", "failure_heatmap", "histograms",
                "sensitivity_plot"):
        assert (tmp_path / "report" / written[key].split("/")[-1]).stat().st_size > 0
    by_shift = pd.read_csv(written["outcome_probabilities_by_shift"])
    assert by_shift.set_index("shift").loc["4-3", "runs"] == (results["shift"] == "4-3").sum()
    assert (by_shift["p_engaged"] == 1.0).all()
    percentiles = pd.read_csv(written["percentiles"])
    engaged = results[(results["shift"] == "4-3")]
    assert percentiles.query("shift == '4-3'")["engagement_time_s_p50"].between(
        engaged["engagement_time_s"].min(), engaged["engagement_time_s"].max()).all()
    assert "sleeve_force_n" in set(pd.read_csv(written["sensitivity"])["factor"])
