"""The first run compiles the engine for minutes: the commands say so first and leave that time out
of their rates (issue 25, a newcomer's first stumble)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from dctsync import _compiling
from dctsync.sweep import load_study, run
from dctsync.sweep import runner
from _cli import run_cli

SRC = str(Path(__file__).resolve().parents[1] / "src")

STUDY = textwrap.dedent("""\
    shifts = ["4-3"]
    chunk_size = 4
    [design]
    samples = 8
    seed = 5
    [factors.temperature_c]
    low = 30.0
    high = 60.0
""")


def test_an_empty_numba_cache_is_cold_for_every_kind_and_the_check_compiles_nothing(tmp_path):
    # A fresh install: numba's cache (NUMBA_CACHE_DIR, read at import) holds nothing. The check reads
    # index files only: afterwards no engine kernel has been written to the cache.
    probe = ("import json; from dctsync import _compiling; "
             "print(json.dumps({kind: _compiling.is_cold(kind) for kind in _compiling.KINDS}))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONPATH": SRC, "NUMBA_CACHE_DIR": str(tmp_path)})
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == {"batch": True, "sizing": True, "compiled": True, "reference": True}
    written = [path.name for path in tmp_path.rglob("*.nbi")]
    assert not [name for name in written if name.startswith(("compiled.", "batch.", "model."))], written


def test_after_a_run_the_cache_is_warm():
    from dctsync.shift import simulate_shift
    from dctsync.transmission import reference_transmission

    simulate_shift(reference_transmission(), "4-3", 40.0)  # compiles, or loads from the cache
    runner.warm()
    assert not _compiling.is_cold("compiled") and not _compiling.is_cold("batch")
    assert all(_compiling.in_cache(kernel) for kernel in _compiling._kernels("compiled"))


def test_warm_up_says_the_notice_first_when_cold_late_when_slow_and_never_when_it_only_loads(monkeypatch):
    said, ran = [], []
    monkeypatch.setattr(_compiling, "_warm", lambda kind: (ran.append(kind), time.sleep(0.2)))
    monkeypatch.setattr(_compiling, "is_cold", lambda *kinds: False)
    assert _compiling.warm_up(("batch", "compiled"), said.append) == 0.0  # loaded: quick, nothing to say
    assert said == [] and ran == ["batch", "compiled"]
    monkeypatch.setattr(_compiling, "SLOW_S", 0.1)  # a warm-looking index, but the run compiles
    seconds = _compiling.warm_up(("batch",), said.append)
    assert said == [_compiling.notice(("batch",))] and seconds >= 0.2
    said.clear()
    monkeypatch.setattr(_compiling, "SLOW_S", 20.0)
    monkeypatch.setattr(_compiling, "is_cold", lambda *kinds: True)
    seconds = _compiling.warm_up(("sizing", "compiled"), said.append)
    assert said == [_compiling.notice(("sizing", "compiled"))] and seconds >= 0.4
    assert said[0] == "compiling the engine (once per install, about 5 min; later runs start at once)..."
    assert _compiling.compiled_note(0.0) == "" and _compiling.compiled_note(212.4) == \
        " (after 212 s compiling the engine, once per install)"


def test_a_cold_sweep_says_it_compiles_before_its_progress_and_leaves_it_out_of_the_rate(tmp_path, monkeypatch, capsys):
    # The issue: "0 of 200 runs (0.0 %)" for minutes, then "1 runs/s" where the progress said 68/s.
    # A stand-in for compiling (a pause in the warm-up) must appear in compile_s, not in the rate.
    study_file = tmp_path / "study.toml"
    study_file.write_text(STUDY, encoding="utf-8")
    runner.warm()
    monkeypatch.setattr(_compiling, "is_cold", lambda *kinds: True)
    monkeypatch.setattr(_compiling, "_warm", lambda kind: time.sleep(1.0))
    summary = run(load_study(study_file), tmp_path / "runs", workers=1, progress=True)
    err = capsys.readouterr().err.splitlines()
    assert err[0] == f"sweep: {_compiling.notice(('batch',))}"
    assert err[1] == "sweep: 0 of 8 runs (0.0 %)"
    assert summary["compiled"] and summary["compile_s"] >= 1.0 and summary["elapsed_s"] > summary["compile_s"]
    computing = summary["elapsed_s"] - summary["compile_s"]
    assert summary["runs_per_s"] == pytest.approx(8 / computing, rel=1e-12)
    text = runner.format_summary(summary)
    assert f"8 runs computed in {computing:.1f} s, {summary['runs_per_s']:,.0f} runs/s (2 chunks), after " in text
    assert "s compiling the engine (once per install)" in text


def test_a_warm_sweep_names_no_compiling(tmp_path, capsys):
    study_file = tmp_path / "study.toml"
    study_file.write_text(STUDY, encoding="utf-8")
    runner.warm()
    summary = run(load_study(study_file), tmp_path / "runs", workers=1, progress=True)
    err = capsys.readouterr().err
    assert not summary["compiled"] and "compiling" not in err and "compiling" not in runner.format_summary(summary)
    assert summary["runs_per_s"] == pytest.approx(8 / (summary["elapsed_s"] - summary["compile_s"]), rel=1e-12)


@pytest.mark.parametrize("cold", [True, False])
def test_shift_says_it_compiles_on_stderr_only_when_cold(capsys, monkeypatch, cold):
    monkeypatch.setattr(_compiling, "is_cold", lambda *kinds: cold)
    code, out, err = run_cli(capsys, "shift", "4-3", "--json")
    assert code == 0, err
    assert json.loads(out)["outcome"] == "engaged"  # stdout stays strict JSON
    assert (f"shift: {_compiling.notice(('compiled',))}" in err) is cold


def test_calibrate_says_it_compiles_when_cold(capsys, monkeypatch):
    asked = []
    monkeypatch.setattr(_compiling, "is_cold", lambda *kinds: asked.append(kinds) or True)
    from dctsync.studies import calibration

    monkeypatch.setattr(calibration, "calibrate", lambda transmission: {})
    code, _, err = run_cli(capsys, "calibrate", "--json")
    assert code == 0 and f"calibrate: {_compiling.notice(('compiled',))}" in err and asked == [("compiled",)]
