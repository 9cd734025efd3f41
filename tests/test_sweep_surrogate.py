"""The sweeps and the drag surrogate (issue 11 item 4): used where a design repeats its drag cases, never otherwise."""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pandas as pd
import pytest

from dctsync.cli import main
from dctsync.reflection import RPM, build_drag_model
from dctsync.shift import simulate_shift
from dctsync.surrogate import BREAK_EVEN_USES, break_even_uses
from dctsync.sweep import Study, batch, load_results, run, runner, store
from dctsync.sweep.study import METRIC_NAMES

# 2 shifts x 2 temperatures (grid) x 12 samples of force and alignment: every drag case holds 12 runs.
GRID = {
    "shifts": ["4-3", "2-3"],
    "metrics": ["all"],
    "chunk_size": 20,  # chunks that split cells: a case may be shared by two chunks, each building its own
    "design": {"grid": True, "samples": 12, "seed": 4},
    "factors": {"temperature_c": {"values": [20.0, 50.0]},
                "sleeve_force_n": {"low": 300.0, "high": 500.0},
                "dog_alignment": {"distribution": "uniform01"}},
}
#: Engine accuracy the tests demand of every metric (tests/test_engine_accuracy.py): within 1e-7 relative of
#: an rtol 1e-12 solution, below 1e-9 absolute. Two runs each that close to it differ by at most twice that.
RELATIVE, FLOOR = 2e-7, 2e-9


@pytest.fixture(scope="module", autouse=True)
def _steady_films(steady_reference, tmp_path_factory):
    """The grid studies run the reference with its films steady (a drag of the target speed alone: the surrogate
    covers every term); test_a_film_in_time_gets_a_surrogate_only_where_it_pays runs the default's film in time."""
    path = tmp_path_factory.mktemp("steady") / "steady.toml"
    steady_reference.to_toml(path)
    GRID["transmission"] = str(path)
    yield
    GRID.pop("transmission")


@pytest.fixture(scope="module")
def reference(steady_reference):
    return steady_reference


def test_a_film_in_time_gets_a_surrogate_only_where_it_pays(builds):
    # The default reference carries its open clutch's film in time: its surrogate keeps that clutch exact and saves
    # less of a run, so "auto" builds none for fewer runs a case than break_even_uses of its model; "on" builds one
    # per case and chunk, within its bound of the exact sweep.
    auto = Study.from_dict({**GRID, "transmission": "reference"})
    on = Study.from_dict({**GRID, "transmission": "reference", "design": {**GRID["design"], "drag_surrogate": "on"}})
    off = Study.from_dict({**GRID, "transmission": "reference", "design": {**GRID["design"], "drag_surrogate": "off"}})
    for shift in auto.shift_list():
        model = shift_model(auto, shift)
        assert runner.runs_per_drag_case(auto) < break_even_uses(model) and not runner.uses_drag_surrogate(auto, model)
        assert runner.uses_drag_surrogate(on, model)
    frame = runner.compute_chunk(runner.Job(auto, auto.load_transmission()), 0)
    assert frame["drag_surrogate_bound_nm"].isna().all() and builds == []
    approximate, exact = sweep(on), sweep(off)
    assert len(builds) == 6  # 4 cases cut by the chunks at 20 and 40: two of them in two chunks
    bound = approximate["drag_surrogate_bound_nm"].to_numpy()
    assert np.all((bound > 0.0) & (bound < 1e-9))  # N m
    assert approximate["outcome"].tolist() == exact["outcome"].tolist() and (exact["outcome"] == "engaged").any()
    assert approximate["reason"].tolist() == exact["reason"].tolist()
    relative = RELATIVE + bound.max() / approximate["cone_torque_nm"].min()
    for name in METRIC_NAMES:
        a, b = approximate[name].to_numpy(dtype=float), exact[name].to_numpy(dtype=float)
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        ok = ~np.isnan(b)
        assert np.all(np.abs(a[ok] - b[ok]) <= relative * np.abs(b[ok]) + FLOOR), name


def shift_model(study: Study, shift: str, temperature_c: float = 20.0):
    """The drag model of one of the study's shifts (its transmission; the speed and oil do not change which
    terms it has)."""
    transmission = study.load_transmission()
    engaged, target = transmission.shift_pair(shift)
    return build_drag_model(transmission, target, engaged, 1500.0 * RPM, temperature_c)


def grid_study(**design) -> Study:
    return Study.from_dict({**GRID, "design": {**GRID["design"], **design}})


@pytest.fixture
def builds(monkeypatch):
    """Count the surrogates the batch path builds."""
    made = []
    build = batch.surrogate_model

    def counted(model):
        made.append(model)
        return build(model)

    monkeypatch.setattr(batch, "surrogate_model", counted)
    return made


def sweep(study: Study) -> pd.DataFrame:
    job = runner.Job(study, study.load_transmission())
    return pd.concat([runner.compute_chunk(job, i) for i in range(study.n_chunks)], ignore_index=True)


def test_a_grid_study_runs_on_the_surrogate_within_its_bound_of_the_exact_sweep(builds):
    auto, off = grid_study(), grid_study(drag_surrogate="off")
    assert runner.runs_per_drag_case(auto) == 12 >= BREAK_EVEN_USES
    for shift in auto.shift_list():
        model = shift_model(auto, shift)
        assert break_even_uses(model) == BREAK_EVEN_USES and runner.uses_drag_surrogate(auto, model)
    approximate = sweep(auto)
    # 4 cases of 12 contiguous runs in chunks of 20 (cuts at 20 and 40): a build per case and chunk where the chunk
    # holds at least BREAK_EVEN_USES (8) of its runs; the 4 runs of the second and of the fourth case in chunk 1 are exact
    assert len(builds) == 4
    exact = sweep(off)
    assert len(builds) == 4 and exact["drag_surrogate_bound_nm"].isna().all()
    bound = approximate["drag_surrogate_bound_nm"].to_numpy()
    cut_short = np.zeros(bound.size, dtype=bool)
    cut_short[20:24] = cut_short[36:40] = True
    assert np.isnan(bound[cut_short]).all()
    bound = bound[~cut_short]
    assert np.all((bound > 0.0) & (bound < 1e-9))  # N m: the stated bound on the reference transmission
    assert approximate["outcome"].tolist() == exact["outcome"].tolist()
    assert approximate["reason"].tolist() == exact["reason"].tolist()
    assert set(approximate["outcome"]) == {"engaged"}
    # A drag error of at most `bound` changes the net torque on the idler (cone torque T_C plus the drag) by at most
    # that, so a duration by at most bound / T_C relative: 1e-10 / 10 N m, far below the engine's own accuracy.
    relative = RELATIVE + bound.max() / approximate["cone_torque_nm"].min()
    for name in METRIC_NAMES:
        a, b = approximate[name].to_numpy(dtype=float), exact[name].to_numpy(dtype=float)
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        ok = ~np.isnan(b)
        assert np.all(np.abs(a[ok] - b[ok]) <= relative * np.abs(b[ok]) + FLOOR), name


def test_the_samples_of_a_drag_case_hold_the_same_drag_inputs(reference):
    # drag_cases groups by temperature and output speed: every row's table, offsets and bracket are its case's bits
    model = build_drag_model(reference, 3, 4, 1500.0 * RPM, 20.0)
    temperatures = np.repeat([20.0, 35.0, 50.0], 4)
    speeds = np.tile([1200.0, 1500.0], 6) * RPM
    kinematics = batch.group_kinematics(reference, model, speeds)
    tables = batch.group_tables(reference, model, temperatures, kinematics)
    cases = batch.drag_cases(tables, kinematics.dc, kinematics.locked, kinematics.low, kinematics.high,
                             (temperatures, speeds))
    assert cases.first.size == 6
    for rows, case in ((tables, cases.tables), (kinematics.dc, cases.dc), (kinematics.low, cases.low),
                       (kinematics.high, cases.high), (kinematics.locked, cases.locked)):
        assert np.asarray(rows).tobytes() == np.asarray(case)[cases.which].tobytes()
    # the model a case's surrogate is built from folds the case's table again: the same rows, then padding
    for j, row in enumerate(cases.first):
        case = batch.case_model(model, cases.tables[j], cases.dc[j], temperatures[row], speeds[row],
                                kinematics.engine[row], cases.locked[j])
        rows = case.table.shape[0]
        assert np.array_equal(case.table, cases.tables[j][:rows]) and not cases.tables[j][rows:].any()
        assert case.table.tobytes() == build_drag_model(reference, 3, 4, speeds[row], temperatures[row]).table.tobytes()


def test_a_sweep_run_equals_simulate_shift_on_the_surrogate(reference):
    # The chunk's surrogate is the one simulate_shift(surrogate=True) builds for the same case: the same bits.
    study = grid_study()
    frame = runner.compute_chunk(runner.Job(study, study.load_transmission()), 0)
    for row in frame.iloc[[0, 11, 12, 19]].to_dict("records"):
        result = simulate_shift(reference, row["shift"], row["temperature_c"], row["output_speed_rpm"],
                                sleeve_force_n=row["sleeve_force_n"], dog_alignment=row["dog_alignment"], record=False,
                                surrogate=True)
        assert row["drag_surrogate_bound_nm"] == result.drag_surrogate_bound_nm
        assert (row["outcome"], row["reason"]) == (result.outcome, result.reason)
        for name in METRIC_NAMES:
            expected, got = float(result.metrics[name]), float(row[name])
            assert (math.isnan(got) and math.isnan(expected)) or got == expected, name


def test_a_random_design_and_off_build_none(builds):
    # Temperatures drawn from a range: every sample has its own drag table.
    random = Study.from_dict({**GRID, "factors": {**GRID["factors"], "temperature_c": {"low": 20.0, "high": 50.0}}})
    assert runner.runs_per_drag_case(random) == 1 and not runner.uses_drag_surrogate(random, shift_model(random, "4-3"))
    assert sweep(random)["drag_surrogate_bound_nm"].isna().all()
    assert sweep(grid_study(drag_surrogate="off"))["drag_surrogate_bound_nm"].isna().all()
    assert builds == []
    # "on" builds one per case even when no case repeats
    forced = sweep(Study.from_dict({**GRID, "design": {**GRID["design"], "samples": 2, "drag_surrogate": "on"}}))
    assert len(builds) == 4 and forced["drag_surrogate_bound_nm"].notna().all()


@pytest.mark.parametrize("changes, expected", [
    ({}, 12),
    # the force as a grid after the temperature varies faster: a case holds 3 cells of 12
    ({"factors": {"temperature_c": {"values": [20.0, 50.0]}, "sleeve_force_n": {"values": [300.0, 400.0, 500.0]}}}, 36),
    # ... listed before it, slower: its cells of a case are apart, 12 in a row
    ({"factors": {"sleeve_force_n": {"values": [300.0, 400.0, 500.0]}, "temperature_c": {"values": [20.0, 50.0]}}}, 12),
    # drawn from the list (grid = false): 12 samples shared among 2 temperatures
    ({"design": {"grid": False, "samples": 12}}, 6),
    # a transmission field that rebuilds the transmission shapes the drag; one the engine's P holds does not
    ({"factors": {"clutches.*.clearance_mm": {"low": 0.15, "high": 0.25}}}, 1),
    ({"factors": {"gears.*.synchroniser.cone_friction": {"low": 0.08, "high": 0.12}}}, 12),
    ({"factors": {"engine_speed_rpm": {"values": [1500.0, 2500.0]}}}, 12),
    ({"factors": {"vehicle_speed_kmh": {"low": 20.0, "high": 60.0}}}, 1),
])
def test_runs_per_drag_case_follow_from_the_design(changes, expected):
    data = {**GRID, **changes}
    if "factors" in changes and "sleeve_force_n" not in changes["factors"]:
        data["factors"] = {**GRID["factors"], **changes["factors"]}
    if "design" in changes:
        data["design"] = {**GRID["design"], **changes["design"]}
    assert runner.runs_per_drag_case(Study.from_dict(data)) == expected


def test_a_bad_drag_surrogate_is_refused_in_one_line(tmp_path, capsys):
    path = tmp_path / "study.toml"
    path.write_text('shifts = ["4-3"]\n[design]\ndrag_surrogate = "always"\n')
    with pytest.raises(SystemExit) as stop:
        main(["sweep", str(path), "--out", str(tmp_path / "runs")])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "design.drag_surrogate = 'always': must be one of auto, off, on" in err
    assert not (tmp_path / "runs").exists()


def test_a_folder_written_before_the_option_resumes(tmp_path):
    # An older dctsync wrote no bound column and no design.drag_surrogate: the default ("auto") keeps the
    # fingerprint, and the chunks it computes on resume add the column (NaN in the older rows: exact runs).
    study = grid_study()
    older = {"study": study.to_dict(), "transmission": study.load_transmission().to_dict()}  # what it hashed
    del older["study"]["transmission"], older["study"]["design"]["drag_surrogate"]
    assert study.fingerprint() == hashlib.sha256(json.dumps(older, sort_keys=True).encode()).hexdigest()
    assert grid_study(drag_surrogate="off").fingerprint() != study.fingerprint()  # a choice made is part of the study
    out = tmp_path / "runs"
    run(study, out, workers=1, progress=False, max_chunks=1)
    manifest = json.loads((out / "manifest.json").read_text())
    path = out / "chunks" / store.chunk_name(0, manifest["format"])
    old = store.read_chunk(path).drop(columns="drag_surrogate_bound_nm")
    record = store.write_chunk(old, str(path))
    manifest["chunks"]["0"] = record
    manifest["columns"].remove("drag_surrogate_bound_nm")
    (out / "manifest.json").write_text(json.dumps(manifest))
    summary = run(study, out, workers=1, progress=False, resume=True)
    assert summary["complete"] and summary["chunks_run"] == study.n_chunks - 1
    table = load_results(out)
    assert len(table) == study.n_runs
    bound = table["drag_surrogate_bound_nm"].to_numpy()
    assert np.isnan(bound[:study.chunk_size]).all()
    # the later chunks on the surrogate, but for the cells they cut short (4 runs of a cell in chunk 1)
    assert np.isnan(bound[20:24]).all() and np.isnan(bound[36:40]).all()
    assert (bound[24:36] > 0.0).all() and (bound[40:] > 0.0).all()
