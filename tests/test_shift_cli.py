"""Tests of ``dctsync shift`` (dctsync.cli) and the input checks of simulate_shift behind it."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from _cli import run_cli
from dctsync.reflection import COMPONENTS
from dctsync.shift import simulate_shift

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TRACE_COLUMNS = (["time_s", "phase", "sleeve_position_mm", "sleeve_velocity_m_s", "target_speed_rpm",
                  "sleeve_speed_rpm", "clutch_slip_rpm", "cone_torque_nm", "index_torque_nm"]
                 + [f"{name}_nm" for name in COMPONENTS] + ["absolute_nm", "relative_nm", "net_drag_nm"])


def test_shift_json_parses_and_reports_an_engaged_4_3(capsys, reference):
    code, out, err = run_cli(capsys, "shift", "4-3", "--temperature", "40", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["outcome"] == "engaged"
    assert (data["engaged_gear"], data["target_gear"]) == (4, 3)
    assert data["temperature_c"] == 40.0
    assert data["events"][-1]["name"] == "end"
    metrics = data["metrics"]
    # The same numbers as the Python call (the CLI adds nothing of its own).
    python = simulate_shift(reference, "4-3", 40.0, record=False).metrics
    assert metrics["speed_matching_time_s"] == pytest.approx(python["speed_matching_time_s"], rel=1e-12)
    assert metrics["engagement_time_s"] == pytest.approx(python["engagement_time_s"], rel=1e-12)
    assert 0.0 < metrics["speed_matching_time_s"] < metrics["engagement_time_s"]


def test_shift_json_turns_nan_metrics_into_null(capsys):
    # A timeout has no speed-matching time: JSON has no NaN, so it must be null.
    code, out, _ = run_cli(capsys, "shift", "4-3", "--sleeve-force-n", "10", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["outcome"] == "timeout"
    assert data["metrics"]["speed_matching_time_s"] is None
    assert "NaN" not in out


def test_shift_summary_names_the_outcome(capsys):
    code, out, _ = run_cli(capsys, "shift", "3-4")
    assert code == 0
    assert "engaged" in out and "Socin" in out


@pytest.mark.parametrize(("args", "expected"), [
    (["shift", "43"], "FROM-TO"),
    (["shift", "a-b"], "FROM-TO"),
    (["shift", "9-3"], "not a gear"),
    (["shift", "4-2"], "input shaft"),
    (["shift", "4-3", "--sleeve-force-n", "-5"], "--sleeve-force-n"),
    (["shift", "4-3", "--sleeve-force-n", "1e6"], "--sleeve-force-n"),
    (["shift", "4-3", "--temperature", "500"], "temperature"),
    (["shift", "4-3", "--dog-alignment", "1.0"], "--dog-alignment"),
    (["shift", "4-3", "--engine", "fortran"], "engine"),
])
def test_bad_input_exits_2_with_one_line(capsys, args, expected):
    code, out, err = run_cli(capsys, *args)
    assert code == 2
    assert "Traceback" not in err and "Traceback" not in out
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error:")
    assert expected in lines[0]


@pytest.mark.parametrize("args", [
    ["shift", "4-3", "--temperature", "warm"],
    ["shift", "4-3", "--bogus"],
    ["shift"],
])
def test_usage_errors_exit_2_with_one_line(capsys, args):
    code, out, err = run_cli(capsys, *args)
    assert code == 2
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err


def test_same_shaft_message_says_why(capsys):
    _, _, err = run_cli(capsys, "shift", "4-2")
    assert "both on input_even" in err
    assert "different input shafts" in err


def test_plot_writes_a_non_blank_png(capsys, tmp_path):
    import matplotlib.image

    path = tmp_path / "shift.png"
    code, _, err = run_cli(capsys, "shift", "4-3", "--plot", str(path))
    assert code == 0, err
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    pixels = matplotlib.image.imread(path)
    assert pixels.ndim == 3 and pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert float(np.std(pixels)) > 0.0


def test_csv_writes_the_trace(capsys, tmp_path):
    path = tmp_path / "trace.csv"
    code, _, err = run_cli(capsys, "shift", "4-3", "--csv", str(path))
    assert code == 0, err
    frame = pd.read_csv(path)
    assert set(TRACE_COLUMNS) <= set(frame.columns)
    assert len(frame) > 10
    assert np.all(np.diff(frame["time_s"].to_numpy()) >= 0.0)
    assert set(frame["phase"]) == {"I", "II", "III", "IV", "V", "VI"}
    np.testing.assert_allclose(frame[[f"{name}_nm" for name in COMPONENTS]].sum(axis=1), frame["net_drag_nm"],
                               rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("options", [
    {"sleeve_force_n": -5.0},
    {"sleeve_force_n": 1e6},
    {"dog_alignment": 1.0},
    {"time_limit_s": 0.0},
    {"engine": "fortran"},
])
def test_simulate_shift_refuses_out_of_range_options(reference, options):
    with pytest.raises(ValueError, match="must"):
        simulate_shift(reference, "4-3", 40.0, **options)


@pytest.mark.parametrize("option, name", [("--plot", "missing/shift.png"), ("--plot", "shift.bmp"), ("--csv", "missing/trace.csv")])
def test_bad_output_paths_are_refused_before_anything_is_written(capsys, tmp_path, option, name):
    kept = tmp_path / "trace.csv"
    kept.write_text("keep", encoding="utf-8")
    code, out, err = run_cli(capsys, "shift", "4-3", "--csv", str(kept), option, str(tmp_path / name))
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and option in err and "Traceback" not in err
    assert kept.read_text(encoding="utf-8") == "keep"  # the valid output was not overwritten either
    assert out == ""


def test_json_stays_parseable_when_files_are_written(capsys, tmp_path):
    code, out, err = run_cli(capsys, "shift", "4-3", "--json", "--plot", str(tmp_path / "s.png"), "--csv", str(tmp_path / "s.csv"))
    assert code == 0
    assert json.loads(out)["outcome"] == "engaged"
    assert "wrote" in err


# ----------------------------------------------------------------------------- generic input and output checks


def _one_line_refusal(capsys, *args):
    code, out, err = run_cli(capsys, *args)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in out + err
    return lines[0]


@pytest.mark.parametrize("name", ["４-３", "٤-٣"])
def test_shift_names_with_non_ascii_digits_are_refused(capsys, name):
    assert "ASCII digits" in _one_line_refusal(capsys, "shift", name)


def test_api_keywords_never_reach_the_command_line(capsys):
    line = _one_line_refusal(capsys, "shift", "4-3", "--initial-speed-rpm", "1e9")
    assert line.startswith("error: --initial-speed-rpm = ") and "initial_target_speed_rpm" not in line
    line = _one_line_refusal(capsys, "drag", "--target", "3", "--engaged", "5")
    assert line.startswith("error: --engaged: ") and "input shafts" in line


def test_an_output_that_is_the_input_file_is_refused_and_left_alone(capsys, tmp_path, reference):
    own = tmp_path / "mine.csv"  # a transmission TOML whose name ends in .csv
    own.write_text(reference.to_toml_string(), encoding="utf-8")
    before = own.read_bytes()
    assert "is the --transmission input file" in _one_line_refusal(
        capsys, "shift", "4-3", "--transmission", str(own), "--csv", str(own))
    link = tmp_path / "link.csv"
    link.symlink_to(own)
    assert "is the --transmission input file" in _one_line_refusal(
        capsys, "shift", "4-3", "--transmission", str(own), "--csv", str(link))
    assert own.read_bytes() == before


@pytest.mark.parametrize("args", [["reproduce", "--out", ""], ["reproduce", "--out="], ["shift", "4-3", "--csv", ""],
                                  ["sweep", "study.toml", "--out", " "]])
def test_an_empty_path_option_is_refused_not_taken_as_the_current_folder(capsys, tmp_path, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    line = _one_line_refusal(capsys, *args)
    assert line.startswith("error: --") and "empty" in line
    assert list(tmp_path.iterdir()) == []


def test_an_os_error_while_writing_names_the_option(capsys, tmp_path, monkeypatch):
    def refuse(self, path, **_):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(pd.DataFrame, "to_csv", refuse)
    line = _one_line_refusal(capsys, "shift", "4-3", "--csv", str(tmp_path / "trace.csv"))
    assert line == f"error: --csv: cannot write {str(tmp_path / 'trace.csv')!r}: Permission denied"


def test_names_from_a_file_are_not_rich_markup(capsys, tmp_path, reference):
    name = "[link=file:///etc/passwd]click[/link] [bold red]X"
    own = tmp_path / "t.toml"
    own.write_text(reference.to_toml_string().replace(reference.fluid.name, name, 1), encoding="utf-8")
    code, out, err = run_cli(capsys, "fluid", "--transmission", str(own))
    assert code == 0, err
    assert name in out  # printed literally, not as a hyperlink and colour


def test_json_ready_maps_non_finite_values_to_null():
    from dctsync.cli import json_ready

    cleaned = json_ready({"a": float("inf"), "b": [float("nan"), 1.5], "c": np.float64("-inf"), "d": np.int64(3)})
    assert cleaned == {"a": None, "b": [None, 1.5], "c": None, "d": 3}
    json.dumps(cleaned, allow_nan=False)


@pytest.mark.parametrize("args", [["components", "--json"], ["fluid", "--json"], ["drag", "--all", "-t", "40", "--json"]])
def test_every_json_output_is_strict_json(capsys, args):
    code, out, err = run_cli(capsys, *args)
    assert code == 0, err

    def refuse(constant):
        raise AssertionError(f"{constant} in JSON")

    json.loads(out, parse_constant=refuse)


# ----------------------------------------------------------------------------- scripts and logs (issue 12)


def test_output_to_a_pipe_is_neither_wrapped_nor_cut(capsys):
    """Captured stdout is not a terminal: the first line of ``shift`` (about 60 characters, plus the
    reason) stays one line, and no header of ``drag --all`` is cut with an ellipsis."""
    code, out, err = run_cli(capsys, "shift", "4-3")
    assert code == 0, err
    first, second = out.splitlines()[:2]
    assert first == "4-3 at 40 °C: engaged — the sleeve reached full engagement"
    assert second.startswith("target gear from ") and second.rstrip().endswith("N m"), second
    code, out, err = run_cli(capsys, "drag", "--all", "--temperature", "40")
    assert code == 0, err
    assert "…" not in out
    assert "mean drag, free-wheel→sync [N m]" in out and "peak |drag| [N m]" in out


def test_help_gives_every_command_a_whole_summary(capsys):
    code, out, err = run_cli(capsys, "--help")
    assert code == 0, err
    summaries = [line for line in out.split("Commands:")[1].splitlines() if line.strip()]
    assert len(summaries) >= 10
    for line in summaries:
        assert not line.rstrip().endswith(("e.g.", "...")), line


@pytest.mark.parametrize("args, starts", [
    # two operating points: the options, never the API keywords
    (["--vehicle-speed-kmh", "50", "--engine-speed-rpm", "2000"],
     "error: --engine-speed-rpm: one operating point only: --engine-speed-rpm, --vehicle-speed-kmh were given"),
    # a huge number is echoed short (%g), not as 300 digits
    (["--engine-speed-rpm", "1e308"], "error: --engine-speed-rpm = 1e+308: puts the engine at 1e+308 rpm"),
    # not a finite number: the range is named, in the words of simulate_shift (issue 25: the API and the CLI agree)
    (["--engine-speed-rpm", "nan"], "error: --engine-speed-rpm = nan: contains NaN; must be a finite number between "
                                    "engine.idle_speed_rpm = 750 and engine.max_speed_rpm = 7000 rpm"),
    (["--temperature", "inf"], "error: --temperature = inf: must be a finite number between -40 and 150 °C"),
    (["--engine-speed-rpm", "abc"], "error: --engine-speed-rpm = 'abc': must be a number between engine.idle_speed_rpm = 750"),
    (["--sleeve-force-n="], "error: --sleeve-force-n = '': must be a number between 10 and 20000 N"),
    # the schema's range of actuator.sleeve_force_n (10-20000 N), not 1 N
    (["--sleeve-force-n", "5"], "error: --sleeve-force-n = 5: must be between 10 and 20000 N (actuator.sleeve_force_n's range)"),
    # a time option the force law would ignore
    (["--rise-time-s", "0.01"], "error: --rise-time-s: is used only by the ramp force law, not by the transmission's force law, constant"),
    (["--force-profile", "constant", "--dead-time-s", "0.01"],
     "error: --dead-time-s: is used only by the ramp and first_order force laws, not by --force-profile constant"),
    (["--force-profile", "ramp", "--time-constant-s", "0.01"], "error: --time-constant-s: is used only by the first_order force law"),
    # a table law without a table says where the table comes from
    (["--force-profile", "table"], "error: --force-profile = 'table': the table comes from actuator.force_table_times_s and "
                                   "actuator.force_table_fractions in the --transmission file, 2 to 16 points; it has 0"),
])
def test_shift_refuses_in_one_line_with_the_option_and_its_range(capsys, args, starts):
    code, out, err = run_cli(capsys, "shift", "4-3", *args)
    assert code == 2
    assert out == ""
    assert err.startswith(starts), err
    assert err.count("\n") == 1 and len(err) < 300, err
    assert "_rpm," not in err and "_kmh " not in err  # no API keyword


def test_time_options_of_the_chosen_law_are_accepted(capsys):
    code, out, err = run_cli(capsys, "shift", "4-3", "--force-profile", "first_order", "--dead-time-s", "0.002",
                             "--time-constant-s", "0.003", "--json")
    assert code == 0, err
    assert json.loads(out)["outcome"] == "engaged"


@pytest.mark.parametrize("args, line", [
    (["sweep", "study.toml", "--out", "runs", "--workers", "abc"], "error: --workers = 'abc': must be a whole number between 1 and 256"),
    (["sweep", "study.toml", "--out", "runs", "--workers=2.5"], "error: --workers = '2.5': must be a whole number between 1 and 256"),
    (["drag", "--target", "three", "--engaged", "4"], "error: --target = 'three': must be a whole number: a gear of the transmission"),
    (["fmu", "4-3", "--out", "drag.fmu", "--fmi", "x"], "error: --fmi = 'x': must be 2 or 3"),
])
def test_a_whole_number_option_refuses_other_text_with_what_it_allows(capsys, tmp_path, monkeypatch, args, line):
    monkeypatch.chdir(tmp_path)  # nothing may be written, wherever the command would have written
    code, out, err = run_cli(capsys, *args)
    assert (code, out) == (2, "")
    assert err.startswith(line), err
    assert err.count("\n") == 1 and len(err) < 300, err
    assert list(tmp_path.iterdir()) == []


def test_the_ring_contact_row_is_shown_only_for_the_compliant_ring(capsys, tmp_path, reference):
    # a force table that overshoots carries 1.3 F onto the rigid ring (first_bump_ratio 1.3): still no contact of its own
    overshoot = {"actuator.force_profile": "table", "actuator.force_table_times_s": [0.0, 0.2],
                 "actuator.force_table_fractions": [1.3, 1.3]}
    shown = {}
    for contact in ("rigid", "compliant"):
        transmission = reference.with_values({**overshoot, "gears.2.synchroniser.ring_contact": contact})
        if contact == "rigid":
            assert simulate_shift(transmission, "4-3", 40.0, record=False).metrics["first_bump_ratio"] > 1.2
        path = tmp_path / f"{contact}.toml"
        transmission.to_toml(path)
        code, out, err = run_cli(capsys, "shift", "4-3", "--transmission", path)
        assert code == 0, err
        shown[contact] = "peak ring-chamfer force" in out
    assert shown == {"rigid": False, "compliant": True}
