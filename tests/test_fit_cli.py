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


CLUTCH = "slip_speed_rpm,temperature_c,drag_torque_nm,pack\n" + "".join(
    f"{slip},40,{0.5 + slip / 2000:.3f},odd\n" for slip in (100, 300, 500, 800, 1200, 1600))
SPIN = ("time_s,target_speed_rpm,output_speed_rpm,temperature_c,shift\n"
        + "".join(f"{0.1 * k:g},{2500 - 50 * k},1500,40,4-3\n" for k in range(8)))
GOOD = ["--parameter", "clutches.odd.clearance_mm=0.05:0.5"]


def _parquet(frame_columns):
    def write(path):
        import pandas as pd

        pd.DataFrame(frame_columns).to_parquet(path)
    return write


# (name, files to make in the folder, arguments after 'fit', what the one line must hold); --out is the folder's 'out'
REFUSED = [
    ("missing column", {"rig.csv": "\n".join(line.rsplit(",", 2)[0] + "," + line.rsplit(",", 1)[1]
                                             for line in CLUTCH.splitlines())}, GOOD + ["--clutch-drag", "rig.csv"],
     "has no column 'drag_torque_nm'"),
    ("header shorter than rows", {"rig.csv": CLUTCH.replace(",drag_torque_nm", "")}, GOOD + ["--clutch-drag", "rig.csv"],
     "line 2 of the file has 4 values but the header 3 columns: give one value per column in every row"),
    ("speed_rad_s", {"rig.csv": CLUTCH.replace("slip_speed_rpm", "speed_rad_s")}, GOOD + ["--clutch-drag", "rig.csv"],
     "column 'speed_rad_s' is in rad/s"),
    ("temperature_f", {"rig.csv": CLUTCH.replace("temperature_c", "temperature_f")}, GOOD + ["--clutch-drag", "rig.csv"],
     "column 'temperature_f' is in a unit dctsync does not know"),
    ("nan", {"rig.csv": CLUTCH.replace("300,40", "300,nan")}, GOOD + ["--clutch-drag", "rig.csv"],
     "column 'temperature_c' row 2 = 'nan': must be a finite number between -60 and 250 °C"),
    ("inf", {"rig.csv": CLUTCH.replace("300,40", "300,inf")}, GOOD + ["--clutch-drag", "rig.csv"], "row 2 = 'inf'"),
    ("text", {"rig.csv": CLUTCH.replace("300,40", "300,warm")}, GOOD + ["--clutch-drag", "rig.csv"], "row 2 = 'warm'"),
    ("empty", {"rig.csv": ""}, GOOD + ["--clutch-drag", "rig.csv"], "is empty"),
    ("header only", {"rig.csv": CLUTCH.split("\n")[0] + "\n"}, GOOD + ["--clutch-drag", "rig.csv"], "has no data rows"),
    ("repeated time", {"s.csv": SPIN.replace("0.3,2350", "0.2,2350")}, GOOD + ["--spin-down", "s.csv"],
     "column 'time_s' row 4 = 0.2: must be later than row 3"),
    ("time back", {"s.csv": SPIN.replace("0.3,2350", "0.15,2350")}, GOOD + ["--spin-down", "s.csv"], "row 4 = 0.15"),
    ("negative flow", {"rig.csv": CLUTCH.replace("pack\n", "pack,supply_flow_l_min\n").replace("odd\n", "odd,0.3\n")
                       .replace("0.650,odd,0.3", "0.650,odd,-0.3")}, GOOD + ["--clutch-drag", "rig.csv"],
     "column 'supply_flow_l_min' row 2 = -0.3: must be between 0 and 50 L/min"),
    ("duplicated column", {"rig.csv": CLUTCH.replace("pack\n", "pack,temperature_c\n").replace("odd\n", "odd,80\n")},
     GOOD + ["--clutch-drag", "rig.csv"], "column 'temperature_c' appears twice"),
    ("underscore number", {"rig.csv": CLUTCH.replace("300,40", "300,4_0")}, GOOD + ["--clutch-drag", "rig.csv"], "= '4_0'"),
    ("binary", {"rig.csv": bytes(range(256)) * 8}, GOOD + ["--clutch-drag", "rig.csv"], "not UTF-8 text"),
    ("folder", {"rig.csv": None}, GOOD + ["--clutch-drag", "rig.csv"], "is a folder; give a file"),
    ("parquet text dtype", {"rig.parquet": _parquet({"slip_speed_rpm": ["a", "b", "c"], "temperature_c": [40.0] * 3,
                                                      "drag_torque_nm": [1.0] * 3, "pack": ["odd"] * 3})},
     GOOD + ["--clutch-drag", "rig.parquet"], "column 'slip_speed_rpm' row 1 = 'a'"),
    ("parquet bool dtype", {"rig.parquet": _parquet({"slip_speed_rpm": [True, False, True], "temperature_c": [40.0] * 3,
                                                      "drag_torque_nm": [1.0] * 3, "pack": ["odd"] * 3})},
     GOOD + ["--clutch-drag", "rig.parquet"], "row 1 = 'True'"),
    ("unknown path", {"rig.csv": CLUTCH}, ["--parameter", "clutches.odd.nonsense_mm", "--clutch-drag", "rig.csv"],
     "clutches.odd.nonsense_mm: names no numeric field"),
    ("count", {"rig.csv": CLUTCH}, ["--parameter", "clutches.odd.n_interfaces", "--clutch-drag", "rig.csv"],
     "clutches.odd.n_interfaces: a whole number (a count) cannot be fitted"),
    ("low above high", {"rig.csv": CLUTCH}, ["--parameter", "clutches.odd.clearance_mm=0.5:0.1", "--clutch-drag", "rig.csv"],
     "bounds 0.5:0.1: LOW must be less than HIGH, both finite, within 0.01 to 2 mm"),
    ("outside the schema", {"rig.csv": CLUTCH}, ["--parameter", "clutches.odd.clearance_mm=0.05:5", "--clutch-drag", "rig.csv"],
     "bounds 0.05:5: must lie within the schema's plausible range 0.01 to 2 mm"),
    ("no high", {"rig.csv": CLUTCH}, ["--parameter", "clutches.odd.clearance_mm=1:", "--clutch-drag", "rig.csv"],
     "LOW and HIGH must be numbers"),
    ("text bounds", {"rig.csv": CLUTCH}, ["--parameter", "clutches.odd.clearance_mm=a:b", "--clutch-drag", "rig.csv"],
     "LOW and HIGH must be numbers"),
    ("star matches nothing", {"rig.csv": CLUTCH}, ["--parameter", "gears.*.synchroniser.nothing", "--clutch-drag", "rig.csv"],
     "gears.*.synchroniser.nothing: names no numeric field"),
    ("starts 0", {"rig.csv": CLUTCH}, GOOD + ["--starts", "0", "--clutch-drag", "rig.csv"], "starts = 0: must be between 1 and 64"),
    ("starts 10^6", {"rig.csv": CLUTCH}, GOOD + ["--starts", "1000000", "--clutch-drag", "rig.csv"],
     "starts = 1000000: must be between 1 and 64"),
]


@pytest.mark.parametrize("files, arguments, expected", [case[1:] for case in REFUSED], ids=[case[0] for case in REFUSED])
def test_every_bad_input_gives_exit_2_one_line_and_writes_nothing(capsys, tmp_path, monkeypatch, files, arguments, expected):
    for name, content in files.items():
        path = tmp_path / name
        if content is None:
            path.mkdir()
        elif callable(content):
            content(path)
        else:
            (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    before = sorted(tmp_path.rglob("*"))
    monkeypatch.chdir(tmp_path)
    code, stdout, stderr = run_cli(capsys, "fit", *arguments, "--out", "out")
    assert code == 2 and stdout == "" and stderr.count("\n") == 1 and len(stderr) < 400, stderr
    assert expected in stderr, stderr
    assert sorted(tmp_path.rglob("*")) == before  # no out folder, no temporary file


def test_an_out_below_a_file_is_refused_before_the_fit(capsys, tmp_path):
    (tmp_path / "notes").write_text("mine")
    code, stdout, stderr = run_cli(capsys, *fit_args(tmp_path / "notes" / "out"))
    assert code == 2 and stdout == "" and stderr.count("\n") == 1 and "is a file, not a folder" in stderr, stderr
    assert (tmp_path / "notes").read_text() == "mine"


@pytest.mark.parametrize("files, arguments, expected", [case[1:] for case in REFUSED], ids=[case[0] for case in REFUSED])
def test_the_api_refuses_the_same_input_with_the_same_words(capsys, tmp_path, monkeypatch, reference, files, arguments,
                                                            expected):
    from dctsync.fit import fit

    test_every_bad_input_gives_exit_2_one_line_and_writes_nothing(capsys, tmp_path, monkeypatch, files, arguments, expected)
    code, _, line = run_cli(capsys, "fit", *arguments, "--out", "out")
    kinds = {"--clutch-drag": "clutch_drag", "--spin-down": "spin_down"}
    options = dict(zip(arguments[::2], arguments[1::2]))
    parameters = [value for option, value in zip(arguments[::2], arguments[1::2]) if option == "--parameter"]
    measurements = [(kinds[option], path) for option, path in options.items() if option in kinds]
    with pytest.raises(ValueError) as error:
        fit(reference, parameters, measurements, starts=int(options.get("--starts", 1)), intervals="wald")
    words = line.removeprefix("error: ").strip()
    for option in kinds:
        words = words.replace(f"{option} = ", "")
    assert str(error.value) == words


@pytest.mark.parametrize("change, expected", [
    ({"transmission": None}, "transmission = None: must be a Transmission"),
    ({"parameters": None}, "parameters = None: must be field paths"),
    ({"parameters": [3]}, "parameters = [3]: must be field paths"),
    ({"parameters": {"clutches.odd.clearance_mm": (0.1,)}}, "clutches.odd.clearance_mm: bounds = (0.1,): must be a pair of numbers"),
    ({"parameters": {"clutches.odd.clearance_mm": "a"}}, "bounds = 'a': must be a pair of numbers"),
    ({"measurements": None}, "measurements = None: must be a list of Measurement objects or (kind, path) pairs"),
    ({"measurements": "rig.csv"}, "measurements = 'rig.csv': must be a list"),
    ({"measurements": [("clutch_drag", None)]}, "must be a Measurement or a (kind, path) pair"),
    ({"progress": 3}, "progress = 3: must be a function"),
])
def test_the_api_refuses_arguments_of_the_wrong_kind_with_a_value_error(reference, change, expected):
    from dctsync.fit import fit

    arguments = {"transmission": reference, "parameters": ["clutches.odd.clearance_mm=0.05:0.5"],
                 "measurements": [("clutch_drag", EXAMPLE / "clutch_drag.csv")], "starts": 1, "intervals": "wald", **change}
    with pytest.raises(ValueError) as error:
        fit(**arguments)
    assert expected in str(error.value) and "\n" not in str(error.value)


def test_save_never_writes_over_a_measurement_file_the_fit_read(reference, tmp_path):
    from dctsync.fit import fit

    data = tmp_path / "rig.csv"
    data.write_bytes((EXAMPLE / "clutch_drag.csv").read_bytes())
    result = fit(reference, ["clutches.odd.clearance_mm=0.05:0.5"], [("clutch_drag", data)], starts=1, intervals="wald")
    with pytest.raises(ValueError, match="is the clutch_drag file this fit read; choose another name"):
        result.save(data)
    with pytest.raises(ValueError, match="is a folder"):
        result.save(tmp_path)
    assert data.read_bytes() == (EXAMPLE / "clutch_drag.csv").read_bytes()
    result.save(tmp_path / "fit.json")
    assert json.loads((tmp_path / "fit.json").read_text())["fit_json_version"] == 1


def _tampered(change):
    def apply(data):
        p = data["parameters"]
        {"parameters missing": lambda: data.pop("parameters"),
         "no parameter": lambda: data.update(parameters=[], covariance_scaled=[]),
         "a path missing": lambda: p[0].pop("path"),
         "value NaN": lambda: p[0].update(value=float("nan")),
         "value changed": lambda: p[0].update(value=p[0]["value"] * 1.5),
         "bounds reversed": lambda: p[0].update(bounds=p[0]["bounds"][::-1]),
         "covariance NaN": lambda: data["covariance_scaled"][0].__setitem__(0, float("nan")),
         "covariance not symmetric": lambda: data["covariance_scaled"][0].__setitem__(1, 1e-3),
         "covariance not positive": lambda: data.update(covariance_scaled=[[1e-6, 1e-3], [1e-3, 1e-6]]),
         "covariance of another size": lambda: data.update(covariance_scaled=[[1e-6]]),
         "another transmission": lambda: data.update(transmission_name="My DCT"),
         "a field it has not": lambda: p[0].update(path="gears.9.synchroniser.cone_friction"),
         "a count": lambda: p[0].update(path="clutches.odd.n_interfaces"),
         }[change]()
    return apply


@pytest.fixture(scope="module")
def a_fit(tmp_path_factory):
    """A fit.json and its fitted transmission (the fast options: one start, Wald intervals)."""
    from dctsync import cli

    out = tmp_path_factory.mktemp("fit") / "out"
    with pytest.raises(SystemExit) as stop:
        cli.main([str(a) for a in fit_args(out)])
    assert stop.value.code == 0
    return out


@pytest.mark.parametrize("change, expected", [
    ("parameters missing", "its parameters are missing"), ("no parameter", "its parameters are missing"),
    ("a path missing", "parameters[0] has no 'path'"), ("value NaN", "parameters[0].value = nan: must be a finite number"),
    ("value changed", "value 0.18"), ("bounds reversed", "must be LOW < HIGH"),
    ("covariance NaN", "covariance_scaled must be a finite 2 x 2 matrix"),
    ("covariance not symmetric", "covariance_scaled is not symmetric"),
    ("covariance not positive", "covariance_scaled is not positive semi-definite (eigenvalue -0.000999)"),
    ("covariance of another size", "covariance_scaled must be a finite 2 x 2 matrix"),
    ("another transmission", "is a fit of the transmission 'My DCT', not of 'dctsync reference DCT"),
    ("a field it has not", "fits 'gears.9.synchroniser.cone_friction', which this transmission cannot take"),
    ("a count", "fits 'clutches.odd.n_interfaces', which this transmission cannot take (a whole number"),
])
def test_shift_refuses_a_tampered_fit_json_or_one_of_another_transmission(capsys, tmp_path, a_fit, change, expected):
    from dctsync.fit.propagation import check_against, engagement_interval, read_fit
    from dctsync.transmission import Transmission

    data = json.loads((a_fit / "fit.json").read_text())
    _tampered(change)(data)
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(data))
    code, stdout, stderr = run_cli(capsys, "shift", "4-3", "--transmission", a_fit / "fitted_transmission.toml",
                                   "--fit", path, "--fit-samples", "5")
    assert code == 2 and stdout == "" and stderr.count("\n") == 1 and stderr.startswith("error: --fit = "), stderr
    assert expected in stderr, stderr
    transmission = Transmission.from_toml(a_fit / "fitted_transmission.toml")
    with pytest.raises(ValueError) as error:  # the API: the same words
        record = read_fit(path)
        check_against(record, transmission)
        engagement_interval(transmission, record, "4-3", 40.0, 1500.0, samples=5)
    assert expected in str(error.value)


def test_the_bundled_example_is_what_its_generator_writes(tmp_path):
    # docs/fit.md: "python examples/fit_synthetic_data.py (seed 23; the same bytes every time)"; a change of the
    # model's predictions must regenerate the bundled files (the review found spin_down.csv 0.17 rpm off)
    import runpy

    generator = runpy.run_path(str(Path(__file__).resolve().parents[1] / "examples" / "fit_synthetic_data.py"))
    written = generator["main"](tmp_path)
    assert sorted(Path(path).name for path in written.values()) == sorted(path.name for path in EXAMPLE.glob("*.csv"))
    for path in written.values():
        assert Path(path).read_bytes() == (EXAMPLE / Path(path).name).read_bytes(), Path(path).name


def test_a_field_the_data_do_not_see_is_shown_undefined_and_its_fit_not_sampled(capsys, tmp_path):
    import pandas as pd

    data = pd.read_csv(EXAMPLE / "clutch_drag.csv", comment="#")
    data["supply_flow_l_min"] = 0.3  # measured: the cooling strategy's flow then has no effect
    data.to_csv(tmp_path / "rig.csv", index=False)
    out = tmp_path / "out"
    code, stdout, stderr = run_cli(capsys, "fit", "--parameter", "clutches.odd.clearance_mm=0.05:0.5", "--parameter",
                                   "clutches.odd.cooling.open_flow_l_min=0:2", "--clutch-drag", tmp_path / "rig.csv",
                                   *FAST, "--out", out, width=200)
    assert code == 0, stderr
    assert "nan" not in stdout.lower() and "inf" not in stdout.replace("information", "")
    assert "undefined" in stdout and "0 to 2" in stdout
    code, stdout, stderr = run_cli(capsys, "shift", "4-3", "--transmission", out / "fitted_transmission.toml",
                                   "--fit", out / "fit.json")
    assert code == 2 and "('clutches.odd.cooling.open_flow_l_min') has no standard error" in stderr, stderr
