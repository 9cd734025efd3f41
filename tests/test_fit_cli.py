"""Issue 23: ``dctsync fit`` writes its files whole, refuses bad input with exit 2 and nothing written, never
overwrites a file it was given, and its output feeds ``dctsync shift --transmission ... --fit ...``."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import pytest

from _cli import run_cli

EXAMPLE = Path(str(resources.files("dctsync") / "data" / "fit_example"))
FAST = ["--intervals", "wald", "--starts", "1"]


def fit_args(out, *extra):
    return ["fit", "--parameter", "clutches.odd.clearance_mm=0.05:0.5", "--parameter",
            "clutches.odd.cooling.open_flow_l_min=0:2", "--clutch-drag", EXAMPLE / "clutch_drag.csv", *FAST,
            "--out", out, *extra]


def test_fit_writes_the_fitted_transmission_the_json_the_tables_and_the_figures(capsys, tmp_path):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli(capsys, *fit_args(out))
    assert code == 0, stderr
    names = sorted(path.name for path in out.iterdir())
    assert names == ["fit.json", "fit_clutch_drag_drag_torque_nm.png", "fit_correlation.csv", "fit_table.csv",
                     "fitted_transmission.toml"]
    assert not [name for name in names if name.startswith(".")]  # no temporary file left
    data = json.loads((out / "fit.json").read_text())
    values = {p["path"]: p["value"] for p in data["parameters"]}
    # the bundled synthetic data were made with 0.12 mm and 0.3 L/min (examples/fit_synthetic_data.py)
    assert values["clutches.odd.clearance_mm"] == pytest.approx(0.12, rel=0.02)
    assert values["clutches.odd.cooling.open_flow_l_min"] == pytest.approx(0.3, rel=0.03)
    assert "clutches.odd.clearance_mm" in stdout and "95 % interval" in stdout
    import pandas as pd

    table = pd.read_csv(out / "fit_table.csv")
    assert list(table.columns[:7]) == ["parameter", "unit", "value", "standard_error", "interval_low_95",
                                       "interval_high_95", "lower_bound"]
    # the fitted file is a valid --transmission, and shift --fit carries the uncertainty into an interval
    code, stdout, stderr = run_cli(capsys, "shift", "4-3", "--transmission", out / "fitted_transmission.toml",
                                   "--fit", out / "fit.json", "--fit-samples", "40", "--json")
    assert code == 0, stderr
    interval = json.loads(stdout)["fit_interval"]
    assert interval["samples"] == 40 and interval["engagement_time_runs"] == 40
    assert interval["engagement_time_low_s"] <= json.loads(stdout)["metrics"]["engagement_time_s"] <= interval["engagement_time_high_s"] * 1.001
    assert interval["engagement_time_low_s"] < interval["engagement_time_high_s"]
    assert "interval is drawn about the fit's values" not in stderr
    code, _, stderr = run_cli(capsys, "shift", "4-3", "--fit", out / "fit.json", "--fit-samples", "5")
    assert code == 0 and "the --transmission file has clutches.odd.clearance_mm = 0.15" in stderr  # the reference's


def test_a_bad_measurement_file_gives_one_line_exit_2_and_nothing_written(capsys, tmp_path):
    bad = tmp_path / "rig.csv"
    bad.write_text("slip_speed_rad_s,temperature_c,drag_torque_nm,pack\n10,40,1,odd\n20,40,1,odd\n30,40,1,odd\n")
    out = tmp_path / "out"
    code, stdout, stderr = run_cli(capsys, "fit", "--parameter", "clutches.odd.clearance_mm", "--clutch-drag", bad,
                                   "--out", out)
    assert code == 2 and stdout == ""
    assert stderr.count("\n") == 1 and stderr.startswith("error: --clutch-drag = ")
    assert "column 'slip_speed_rad_s' is in rad/s" in stderr
    assert not out.exists()


@pytest.mark.parametrize("arguments, message", [
    (["--parameter", "clutches.odd.n_interfaces"], "a whole number (a count) cannot be fitted"),
    (["--parameter", "clutches.odd.clearance_mm=0.5:0.1"], "LOW must be less than HIGH"),
    (["--parameter", "clutches.odd.clearance_mm=0.001:0.5"], "must lie within the schema's plausible range 0.01 to 2"),
    (["--parameter", "clutches.odd.colour"], "names no numeric field"),
    ([], "no --parameter"),
])
def test_bad_parameters_are_refused_before_any_fit(capsys, tmp_path, arguments, message):
    out = tmp_path / "out"
    code, _, stderr = run_cli(capsys, "fit", *arguments, "--clutch-drag", EXAMPLE / "clutch_drag.csv", "--out", out)
    assert code == 2 and message in stderr and stderr.count("\n") == 1, stderr
    assert not out.exists()


def test_an_input_file_is_never_overwritten_and_a_full_folder_needs_force(capsys, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    mine = out / "fit.json"
    mine.write_text("my own notes")
    code, _, stderr = run_cli(capsys, *fit_args(out))
    assert code == 2 and "is not empty" in stderr and "--force" in stderr
    data = out / "fit_table.csv"  # the user's measurements, under the name of a table the fit writes
    data.write_bytes((EXAMPLE / "clutch_drag.csv").read_bytes())
    code, _, stderr = run_cli(capsys, "fit", "--parameter", "clutches.odd.clearance_mm", "--clutch-drag", data,
                              "--out", out, "--overwrite")
    assert code == 2 and "would overwrite the --clutch-drag file" in stderr
    assert mine.read_text() == "my own notes" and data.read_bytes() == (EXAMPLE / "clutch_drag.csv").read_bytes()
    data.unlink()
    code, _, stderr = run_cli(capsys, *fit_args(out, "--overwrite"))
    assert code == 0, stderr
    assert json.loads(mine.read_text())["fit_json_version"] == 1


def test_no_measurement_file_is_refused(capsys):
    code, _, stderr = run_cli(capsys, "fit", "--parameter", "clutches.odd.clearance_mm")
    assert code == 2 and "no measurement file" in stderr
