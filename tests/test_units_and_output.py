"""Units at the public edges (help texts, CLI tables, data files, API keywords) and what a person sees.

The unit policy (brief, issue 12 item 1): the unit is in the name or the header; rpm for speeds, s
for times in data files, ms only in tables for people, labelled.
"""

from __future__ import annotations

import math
from functools import partial
import re

import numpy as np
import pandas as pd
import pytest

from dctsync import cli
from dctsync.reflection import RPM, breakdown, build_drag_model, drag_at_synchroniser
from dctsync.shift import simulate_shift, undefined_reason
from dctsync.studies.claims import Evidence
from dctsync.studies.reproduce import _classical_table, comparison_markdown, in_seconds

from _cli import run_cli

#: ``dctsync ARGS`` on a 220-column console.
run_wide = partial(run_cli, width=220)

#: A unit or range in brackets as the help strings write them: "[rpm]", "[°C]", "[N m]", "[0, 1)".
BRACKETED = re.compile(r"\[[^\]\[]+[\])]")
NUMBER = r"[+\-−]?(\d+\.?\d*|\.\d+)(e[+\-]?\d+)?"
NUMERIC_CELL = re.compile(rf"^{NUMBER}( / {NUMBER})?$")


def _commands():
    import typer

    group = typer.main.get_command(cli.app)
    return {name: group.commands[name] for name in sorted(group.commands)}


def _squeezed(text: str) -> str:
    return re.sub(r"\s+", "", text)


@pytest.mark.parametrize("name", sorted(_commands()))
def test_every_help_text_keeps_its_bracketed_units(capsys, name):
    # "[rpm]" used to be eaten as a rich markup tag: "Speed of the target's output shaft (sleeve) ."
    command = _commands()[name]
    expected = [token for param in command.params for token in BRACKETED.findall(getattr(param, "help", None) or "")]
    code, out, err = run_wide(capsys, name, "--help")
    assert code == 0, err
    shown = _squeezed(out)
    missing = [token for token in expected if _squeezed(token) not in shown]
    assert not missing, f"dctsync {name} --help lost {missing}"


def test_the_reported_help_lines_show_rpm(capsys):
    assert "(sleeve)[rpm]" in _squeezed(run_wide(capsys, "drag", "--help")[1])
    assert "Targetspeedatstart[rpm](default:free-wheeling)" in _squeezed(run_wide(capsys, "shift", "--help")[1])


def _tables(text: str):
    """Rich box tables of ``text`` as (title, headers, rows); a title is the line above the box."""
    lines = text.splitlines()
    tables = []
    for index, line in enumerate(lines):
        if not line.lstrip().startswith("┏"):
            continue
        title = lines[index - 1].strip() if index and not lines[index - 1].lstrip().startswith(("└", "│")) else ""
        headers, rows = None, []
        for body in lines[index + 1:]:
            stripped = body.strip()
            if stripped.startswith("┃"):
                cells = [cell.strip() for cell in stripped.strip("┃").split("┃")]
                headers = cells if headers is None else [f"{a} {b}".strip() for a, b in zip(headers, cells)]
            elif stripped.startswith("│"):
                rows.append([cell.strip() for cell in stripped.strip("│").split("│")])
            elif stripped.startswith("└"):
                break
        tables.append((title, headers, rows))
    return tables


def _unlabelled_numeric_columns(text: str):
    """Numeric columns whose unit is nowhere: not in the header, not in the title, not in every row's label."""
    problems = []
    for title, headers, rows in _tables(text):
        for column, header in enumerate(headers):
            cells = [row[column] for row in rows if row[column] not in ("", "—")]
            if not cells or not all(NUMERIC_CELL.match(cell) for cell in cells):
                continue
            labelled_rows = all("[" in row[0] for row in rows)
            if "[" not in header and "[" not in title and not labelled_rows:
                problems.append(f"{title!r}: column {header!r}")
    return problems


@pytest.mark.parametrize("args", [
    ("shift", "4-3"), ("shift", "3-4", "--temperature", "0"), ("fluid",), ("drag", "--all", "--temperature", "40"),
    ("drag", "--target", "3", "--engaged", "4"), ("components",), ("calibrate",),
])
def test_every_numeric_column_of_a_cli_table_names_its_unit(capsys, args):
    code, out, err = run_wide(capsys, *args)
    assert code == 0, err
    tables = _tables(out)
    assert tables, out
    assert not _unlabelled_numeric_columns(out)


def test_the_column_check_fails_on_a_column_without_unit():
    # The check above could be false: a bare "time" column of numbers is reported.
    text = "  Timeline\n┏━━━━━━┳━━━━━━┓\n┃ case ┃ time ┃\n┡━━━━━━╇━━━━━━┩\n│ a    │ 20.0 │\n└──────┴──────┘\n"
    assert _unlabelled_numeric_columns(text) == ["'Timeline': column 'time'"]


def test_shift_tables_show_the_units_the_issue_found_missing(capsys):
    out = run_wide(capsys, "shift", "4-3")[1]
    for label in ("from [ms]", "duration [ms]", "speed-matching time [ms]", "engagement time [ms]",
                  "largest |slip| after unblocking [rpm]", "time [ms]"):
        assert label in out, label
    fluid = run_wide(capsys, "fluid")[1]
    assert "[kg/m³]" in fluid and "ν [m²/s]" in fluid
    assert "free-wheel [rpm]" in run_wide(capsys, "drag", "--all", "--temperature", "40")[1]


def test_data_files_carry_times_in_seconds():
    # fig08's CSV had time_ms while the trace and `shift --csv` have time_s; a column whose _s
    # twin is there (summary.csv's speed_matching_time_ms) is dropped, not duplicated.
    frame = pd.DataFrame({"time_ms": [0.0, 20.0, 37.76], "phase": ["I", "III", "VI"],
                          "speed_matching_time_ms": [20.0, np.nan, 1.0], "speed_matching_time_s": [0.02, np.nan, 0.001],
                          "simulated_time_ms": [55.0, 1.0, 2.0], "sleeve_position_mm": [0.0, 1.0, 2.0]})
    written = in_seconds(frame)
    assert list(written.columns) == ["time_s", "phase", "speed_matching_time_s", "simulated_time_s", "sleeve_position_mm"]
    np.testing.assert_allclose(written["time_s"], [0.0, 0.020, 0.03776], rtol=1e-15)
    np.testing.assert_allclose(written["simulated_time_s"], [0.055, 0.001, 0.002], rtol=1e-15)
    np.testing.assert_array_equal(written["sleeve_position_mm"], frame["sleeve_position_mm"])
    assert "time_ms" in frame.columns  # the caller's table is not changed


def test_drag_at_synchroniser_takes_rpm_by_keyword(reference):
    # The issue: rpm passed where rad/s was expected gave -31.37 N m instead of -1.16 N m, silently.
    target_rpm, sleeve_rpm = 1300.0, 1500.0
    public = drag_at_synchroniser(reference, 3, 4, target_speed_rpm=target_rpm, output_speed_rpm=sleeve_rpm,
                                  temperature_c=40.0)
    inside = breakdown(build_drag_model(reference, 3, 4, sleeve_rpm * RPM, 40.0), target_rpm * RPM)
    assert public.total_nm == pytest.approx(inside.total_nm, rel=1e-12)
    assert public.to_frame()["target_speed_rpm"].iloc[0] == pytest.approx(target_rpm, rel=1e-12)
    with pytest.raises(TypeError):  # the old positional rad/s call no longer runs
        drag_at_synchroniser(reference, 3, 4, target_rpm * RPM, sleeve_rpm * RPM, 40.0)


# ----------------------------------------------------------------------------- no NaN shown to a person

NAN_WORD = re.compile(r"\bnan\b", re.IGNORECASE)


def test_a_shift_that_times_out_shows_dashes_with_the_reason_not_nan(capsys):
    # The issue: "speed-matching time nan" and a row of nan at 5 N (the smallest force is 1 N).
    code, out, err = run_wide(capsys, "shift", "4-3", "--sleeve-force-n", "10")
    assert code == 0, err
    assert "timeout" in out
    assert not NAN_WORD.search(out)
    metrics = {title: rows for title, _, rows in _tables(out)}["Metrics"]
    values = {row[0]: row[1] for row in metrics}
    assert values["speed-matching time [ms]"] == "— (not reached: timeout at phase III)"
    assert values["engagement time [ms]"] == "— (not reached: timeout at phase III)"
    assert values["cone friction work [J]"] != "—"  # the cone did work while it slipped
    assert "—: not reached: timeout at phase III" in out  # the classical table's dashes explained


def test_data_keep_nan_where_people_read_a_reason(reference):
    result = simulate_shift(reference, "4-3", 40.0, sleeve_force_n=10.0, record=False)
    assert result.outcome == "timeout" and math.isnan(result.metrics["speed_matching_time_s"])
    assert result.why_undefined("speed_matching_time_s") == "not reached: timeout at phase III"
    assert result.why_undefined("cone_friction_work_j") == ""
    engaged = simulate_shift(reference, "4-3", 40.0, record=False)
    assert all(engaged.why_undefined(name) == "" for name in ("speed_matching_time_s", "engagement_time_s", "mean_drag_nm"))


def test_undefined_reason_names_the_case():
    assert undefined_reason("engagement_time_s", "dog_clash", "VI", 0.02) == "not defined: dog clash at phase VI"
    assert "started synchronous" in undefined_reason("mean_drag_nm", "engaged", "VI", 0.0)
    assert "T_C + T_D <= 0" in undefined_reason("classical_design_time_s", "engaged", "VI", 0.02)


def test_comparison_classical_table_shows_a_reason_for_a_shift_that_never_matched(reference):
    # comparison.md printed "timeout, nan ms": the 4-3 here times out at 10 N (the least force the schema allows), the others engage.
    results = {f"{shift} @40": simulate_shift(reference, shift, 40.0, sleeve_force_n=10.0 if shift == "4-3" else None,
                                              record=False) for shift in reference.adjacent_shifts()}
    evidence = Evidence(reference, results, _classical_table(reference, results))
    text = comparison_markdown([], {"paper": evidence, "corrected": evidence})
    assert not NAN_WORD.search(text)
    row = next(line for line in text.splitlines() if line.startswith("| 4→3 |"))
    assert "— (not reached: timeout at phase III)" in row
    engaged = next(line for line in text.splitlines() if line.startswith("| 3→4 |"))
    assert "—" not in engaged


def _check_units_attrs(frame):
    """Every numeric column of ``frame`` has its unit in attrs["units"], the one its name's suffix says."""
    from dctsync._units import unit_of

    units = frame.attrs["units"]
    numeric = [c for c in frame.columns if pd.api.types.is_numeric_dtype(frame[c]) and not pd.api.types.is_bool_dtype(frame[c])]
    assert numeric
    for column in numeric:
        assert units.get(column) is not None, column
        assert units[column] == unit_of(column), column


def test_every_dataframe_out_carries_its_units_in_attrs(reference):
    result = simulate_shift(reference, "4-3", 40.0)
    _check_units_attrs(result.trace)
    assert result.trace.attrs["units"]["time_s"] == "s" and result.trace.attrs["units"]["target_speed_rpm"] == "rpm"
    resampled = result.resample(1e-4)
    _check_units_attrs(resampled)
    assert resampled.attrs["units"]["sleeve_contact_force_n"] == "N"
    frame = drag_at_synchroniser(reference, 3, 4, target_speed_rpm=1300.0, output_speed_rpm=1500.0,
                                 temperature_c=40.0).to_frame()
    _check_units_attrs(frame)
    assert frame.attrs["units"]["total_nm"] == "N m"


def test_the_units_attrs_check_fails_on_a_column_without_unit():
    from dctsync._units import with_units

    with pytest.raises(AssertionError):
        _check_units_attrs(with_units(pd.DataFrame({"time_s": [0.0], "speed": [1.0]})))


def test_the_design_evaluation_frame_carries_its_units_in_attrs(reference):
    from dctsync import design

    frame = design.evaluate(reference, "4-3", 40.0, {"sleeve_force_n": [300.0, 378.12]})
    _check_units_attrs(frame)
    assert frame.attrs["units"]["n_cones"] == "-" and frame.attrs["units"]["sleeve_force_n"] == "N"
