"""Issue 23: measurement files are validated like every other input, one bounded line naming file, column and row."""

from __future__ import annotations

import pytest

from dctsync._config import MESSAGE_CHARS
from dctsync.fit.measurements import MeasurementError, read_measurement

CLUTCH = "slip_speed_rpm,temperature_c,drag_torque_nm,pack\n100,40,1.5,odd\n500,40,2.5,odd\n1000,40,1.8,odd\n"
SPIN = ("time_s,target_speed_rpm,output_speed_rpm,temperature_c,shift\n"
        + "".join(f"{0.1 * k:g},{2500 - 50 * k},1500,40,4-3\n" for k in range(6)))


def refusal(tmp_path, text, kind="clutch_drag", name="rig.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    with pytest.raises(MeasurementError) as error:
        read_measurement(path, kind, what="--clutch-drag")
    line = str(error.value)
    assert "\n" not in line and len(line) <= MESSAGE_CHARS, line  # one bounded line
    assert "rig.csv" in line  # the file, named
    return line


def test_a_good_file_reads_with_its_columns_in_the_files_units(tmp_path):
    path = tmp_path / "rig.csv"
    path.write_text("# synthetic\n" + CLUTCH, encoding="utf-8")
    m = read_measurement(path, "clutch_drag")
    assert m.rows == 3 and list(m.columns["slip_speed_rpm"]) == [100.0, 500.0, 1000.0]
    assert list(m.text["pack"]) == ["odd"] * 3 and m.channels == ("drag_torque_nm",)


def test_drum_and_hub_speeds_give_the_slip(tmp_path):
    path = tmp_path / "rig.csv"
    path.write_text("drum_speed_rpm,hub_speed_rpm,temperature_c,drag_torque_nm,pack\n"
                    "1000,100,40,1,odd\n2000,100,40,1,odd\n3000,100,40,1,even\n", encoding="utf-8")
    assert list(read_measurement(path, "clutch_drag").columns["slip_speed_rpm"]) == [900.0, 1900.0, 2900.0]


def test_a_missing_column_is_named_with_what_the_kind_needs(tmp_path):
    line = refusal(tmp_path, CLUTCH.replace("drag_torque_nm", "something_else"))
    assert "has no column 'drag_torque_nm'" in line and "slip_speed_rpm, temperature_c, drag_torque_nm, pack" in line


@pytest.mark.parametrize("header, unit", [("slip_speed_rad_s", "rad/s"), ("speed_rad_s", "rad/s"),
                                          ("temperature_f", "'f'"), ("drag_torque_n_m", "N/m")])
def test_a_column_in_another_unit_is_named_as_such(tmp_path, header, unit):
    column = {"slip_speed_rad_s": "slip_speed_rpm", "speed_rad_s": "slip_speed_rpm", "temperature_f": "temperature_c",
              "drag_torque_n_m": "drag_torque_nm"}[header]
    line = refusal(tmp_path, CLUTCH.replace(column, header))
    assert f"column {header!r} is in" in line and unit in line and f"{column!r}" in line and "convert" in line


def test_a_column_without_a_unit_is_told_its_name(tmp_path):
    line = refusal(tmp_path, CLUTCH.replace("temperature_c", "temperature"))
    assert "column 'temperature' gives no unit: name it 'temperature_c'" in line


def test_nan_and_text_name_the_column_and_the_row(tmp_path):
    line = refusal(tmp_path, CLUTCH.replace("500,40,2.5", "500,40,nan"))
    assert "column 'drag_torque_nm' row 2 = 'nan': must be a finite number between -1000 and 1000 N m" in line
    assert "row 3 empty" in refusal(tmp_path, CLUTCH.replace("1000,40,1.8", "1000,,1.8"))
    assert "row 1 = 'fast'" in refusal(tmp_path, CLUTCH.replace("100,40", "fast,40"))


def test_a_value_out_of_range_is_given_the_range(tmp_path):
    line = refusal(tmp_path, CLUTCH.replace("500,40,2.5", "500,400,2.5"))
    assert "column 'temperature_c' row 2 = 400: must be between -60 and 250 °C" in line


def test_a_wrong_pack_name_is_given_the_choices(tmp_path):
    assert "column 'pack' row 3 = 'third': must be one of odd, even" in refusal(tmp_path, CLUTCH.replace("1.8,odd", "1.8,third"))


def test_time_must_increase_strictly(tmp_path):
    text = SPIN.replace("0.3,2350", "0.2,2350")
    line = refusal(tmp_path, text, "spin_down")
    assert "column 'time_s' row 4 = 0.2: must be later than row 3 (0.2 s); times must increase strictly" in line


@pytest.mark.parametrize("text, expected", [("", "is empty"), ("# only a comment\n\n", "is empty"),
                                            ("slip_speed_rpm,temperature_c,drag_torque_nm,pack\n", "has no data rows"),
                                            (CLUTCH.rsplit("\n", 2)[0] + "\n", "has 2 data rows: a clutch_drag file needs at least 3")])
def test_an_empty_or_too_short_file_is_refused(tmp_path, text, expected):
    assert expected in refusal(tmp_path, text)


def test_a_spin_down_holds_one_shift_and_one_temperature(tmp_path):
    assert "column 'shift' row 2 = '5-3': must be '4-3' like row 1" in refusal(
        tmp_path, SPIN.replace("0.1,2450,1500,40,4-3", "0.1,2450,1500,40,5-3"), "spin_down")
    assert "column 'temperature_c' spans 20 K: must stay within 5 K" in refusal(
        tmp_path, SPIN.replace("0.1,2450,1500,40", "0.1,2450,1500,60"), "spin_down")


def test_a_shift_the_transmission_cannot_make_is_refused_against_it(tmp_path, reference):
    path = tmp_path / "rig.csv"
    path.write_text(SPIN.replace("4-3", "5-3"), encoding="utf-8")
    m = read_measurement(path, "spin_down")
    with pytest.raises(MeasurementError, match=r"rig.csv'?: column 'shift' = '5-3': gears 5 and 3 are both on input_odd"):
        m.check_against(reference)


@pytest.mark.parametrize("path", [None, 3, b"rig.csv"])
def test_a_path_that_is_no_path_is_a_value_error(path):
    with pytest.raises(ValueError, match="must be the path of a CSV or Parquet file"):
        read_measurement(path, "clutch_drag")


def test_a_folder_or_a_missing_file_is_refused(tmp_path):
    with pytest.raises(MeasurementError, match="is a folder"):
        read_measurement(tmp_path, "clutch_drag")
    with pytest.raises(MeasurementError, match="cannot be read"):
        read_measurement(tmp_path / "absent.csv", "clutch_drag")


def test_parquet_reads_like_csv(tmp_path):
    import pandas as pd

    frame = pd.DataFrame({"slip_speed_rpm": [100.0, 500.0, 1000.0], "temperature_c": [40.0] * 3,
                          "drag_torque_nm": [1.5, 2.5, float("nan")], "pack": ["odd"] * 3})
    frame.to_parquet(tmp_path / "rig.parquet")
    with pytest.raises(MeasurementError, match="column 'drag_torque_nm' row 3 = 'nan'"):
        read_measurement(tmp_path / "rig.parquet", "clutch_drag")


# -- found by fuzzing the reader (s29 review): each refused with one line naming the column, row or limit

@pytest.mark.parametrize("text, expected", [
    (CLUTCH.replace("pack\n", "pack,temperature_c\n").replace("odd\n", "odd,80\n"),
     "column 'temperature_c' appears twice (columns 2 and 5): give each column once"),
    (CLUTCH.replace("pack\n", "pack, temperature_c\n").replace("odd\n", "odd,40\n"), "column 'temperature_c' appears twice"),
    (CLUTCH.replace("pack\n", "pack,pack\n").replace("odd\n", "odd,even\n"), "column 'pack' appears twice (columns 4 and 5)"),
    (CLUTCH.replace("500,40", "500,4_0"), "column 'temperature_c' row 2 = '4_0': must be a finite number between -60 and 250"),
    (CLUTCH.replace("500,40", "500,0x28"), "column 'temperature_c' row 2 = '0x28': must be a finite number"),
    (CLUTCH.replace("500,40", "500,\u0664\u0660"), "column 'temperature_c' row 2 = '\u0664\u0660': must be a finite number"),
    (CLUTCH.replace("500,40", "500,infinity"), "column 'temperature_c' row 2 = 'infinity': must be a finite number"),
    (CLUTCH.replace("500,40", "500,1e400"), "column 'temperature_c' row 2 = '1e400': must be a finite number"),
    (CLUTCH.replace(",", ";"), "its header is one column 'slip_speed_rpm;temperature_c;drag_torque_nm;pack': separate the "
                               "columns with commas, not ';'"),
    (CLUTCH.replace(",", "\t"), "separate the columns with commas, not a tab"),
])
def test_repeated_columns_numbers_python_would_take_and_other_separators_are_refused(tmp_path, text, expected):
    assert expected in refusal(tmp_path, text)


def test_unnamed_trailing_columns_of_a_spreadsheet_are_ignored(tmp_path):
    path = tmp_path / "rig.csv"
    path.write_text(CLUTCH.replace("\n", ",,\n"), encoding="utf-8")
    assert list(read_measurement(path, "clutch_drag").columns["slip_speed_rpm"]) == [100.0, 500.0, 1000.0]


def test_a_number_as_a_file_writes_it_still_reads(tmp_path):
    path = tmp_path / "rig.csv"
    path.write_text(CLUTCH.replace("100,40,1.5", "+1e2,40.,.15e1").replace("500,40,2.5", "500, -0.0e0,2.5"), encoding="utf-8")
    m = read_measurement(path, "clutch_drag")
    assert list(m.columns["slip_speed_rpm"]) == [100.0, 500.0, 1000.0] and m.columns["drag_torque_nm"][0] == 1.5


def test_a_file_too_large_or_with_too_many_rows_is_refused_with_the_limit(tmp_path, monkeypatch):
    from dctsync.fit import measurements

    monkeypatch.setattr(measurements, "MAX_MEASUREMENT_BYTES", 60)
    line = refusal(tmp_path, CLUTCH)
    assert "larger than the 0 MB a measurement file may have: thin the samples" in line
    monkeypatch.setattr(measurements, "MAX_MEASUREMENT_BYTES", 20_000_000)
    monkeypatch.setattr(measurements, "MAX_ROWS", 2)
    assert "has 3 data rows, more than the 2 a measurement file may have" in refusal(tmp_path, CLUTCH)


def test_the_limits_refuse_a_50_mb_file_and_keep_a_long_trace():
    from dctsync.fit import measurements

    # a 10 kHz spin-down of 10 s (100 000 rows of about 30 bytes) is read; 50 MB is refused before reading
    assert measurements.MAX_ROWS >= 100_000 and 100_000 * 40 < measurements.MAX_MEASUREMENT_BYTES < 50_000_000


def test_a_refusal_against_the_transmission_names_the_option_and_the_reason_once(tmp_path, reference):
    path = tmp_path / "rig.csv"
    path.write_text(SPIN.replace("4-3", "x"), encoding="utf-8")
    m = read_measurement(path, "spin_down", what="--spin-down")
    with pytest.raises(MeasurementError) as error:
        m.check_against(reference)
    assert str(error.value).startswith("--spin-down = ") and str(error.value).count("= 'x'") == 1, str(error.value)
    path.write_text(CLUTCH.replace("500,40", "500,-50"), encoding="utf-8")
    with pytest.raises(MeasurementError, match=r"^--clutch-drag = .*rig.csv'?: column 'temperature_c' row 2 = -50: "
                                               r"must be between -40 and 150 °C"):
        read_measurement(path, "clutch_drag", what="--clutch-drag").check_against(reference)
