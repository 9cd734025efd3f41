"""Issue 21: one unit convention at every public edge, the unit in every name.

The test walks the public face (``dctsync.__all__``): each function's keywords, the fields of the
results they return, the columns of their tables, the command line's options and the keys of every
``--json`` document, and fails on a speed, torque, force, time, temperature (or another dimensioned
quantity) whose name does not end in its unit. SI stays inside: the model functions of
:mod:`dctsync.drag`, the engine and the drag model object (:class:`dctsync.reflection.ShiftDragModel`)
are documented in SI and are not public edges.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import warnings

import pytest
import typer.main
from typer.testing import CliRunner

import dctsync
from dctsync import reflection
from dctsync._deprecation import renamed_keywords
from dctsync.cli import app
from dctsync.drag_model import RPM

from _cli import run_cli

#: Words that name a dimensioned quantity, and the unit tokens a name may end in.
QUANTITY_WORDS = {"speed", "omega", "slip", "torque", "drag", "force", "time", "duration", "temperature", "energy",
                  "work", "power", "inertia", "flow", "radius", "diameter", "clearance", "impulse", "lead", "step"}
UNITS = ("rpm", "nm", "n", "s", "ms", "c", "j", "w", "kgm2", "mm", "mm2", "m", "l_min", "kmh", "n_s", "j_mm2",
         "w_mm2", "deg", "percent", "kg", "k", "hz")
#: Names with a quantity word that are not a dimensioned value, and why.
NOT_QUANTITIES = {
    "drag": "the drag *model* selector of size/evaluate: 'model' or a constant magnitude (its unit, N m, in the docs)",
    "force": "the command line's --force: overwrite, a flag",
    "force_profile": "the actuator's force law (a name or a mapping of laws), not a force",
    "force_sharing": "'shared' or 'per_synchroniser'",
    "target_cone_film": "a flag: whether the target's own cones drag",
    "drag_surrogate": "'auto', 'off' or 'on'",
    "time_metric": "the name of the metric a time limit applies to",
    "dominant_drags": "a list of {component, drag_nm}",
    "flow_changes": "a list of {time_s, flow_l_min}",
    "flow_cut_applies": "a flag",
    "slip_direction": "the sign of a slip: 'gear faster' or 'sleeve faster'",
    "thermal_limit": "the thermal verdict: a text",
    "time_limit_exceeded": "a flag",
    "clutch_drag": "dctsync fit's --clutch-drag: a measurement file (its columns carry their units)",
}


def unit_missing(name: str) -> bool:
    key = name.lstrip("-").replace("-", "_").lower()
    if key in NOT_QUANTITIES or key.endswith(("_count", "_fraction", "_ratio", "_margin", "_reason", "_reasons")):
        return False
    words = set(key.split("_"))
    if not words & QUANTITY_WORDS:
        return False
    return not any(key.endswith("_" + unit) for unit in UNITS)


def test_the_rule_is_a_real_check():
    assert unit_missing("output_speed") and unit_missing("total") is False and unit_missing("cone_torque")
    assert not unit_missing("output_speed_rpm") and not unit_missing("mean_drag_nm") and not unit_missing("time_s")
    assert unit_missing("sleeve_force") and not unit_missing("sleeve_force_n") and unit_missing("temperature")


def public_callables():
    for name in dctsync.__all__:
        value = getattr(dctsync, name)
        if inspect.isclass(value):
            for attribute, member in vars(value).items():
                if not attribute.startswith("_") and callable(member):
                    yield f"{name}.{attribute}", member
        elif callable(value):
            yield name, value


def test_every_public_keyword_carries_its_unit():
    checked = [(owner, parameter) for owner, function in public_callables()
               for parameter in inspect.signature(function).parameters]
    assert len(checked) > 100 and ("simulate_shift", "temperature_c") in checked  # the walk reaches the face
    assert [f"{owner}({parameter})" for owner, parameter in checked if unit_missing(parameter)] == []


# ----------------------------------------------------------------------------- the old names


def test_the_old_free_wheel_speed_warns_names_its_replacement_and_still_gives_rad_s(reference):
    rpm = dctsync.free_wheel_speed_rpm(reference, 3, 4, output_speed_rpm=1500.0, temperature_c=40.0)
    with pytest.warns(DeprecationWarning, match="free_wheel_speed_rpm"):
        rad_s = reflection.free_wheel_speed(reference, 3, 4, 1500.0 * RPM, 40.0)
    assert rad_s == pytest.approx(rpm * RPM, rel=1e-15)
    assert 0.0 < rpm < 20000.0 and rad_s != pytest.approx(rpm)  # the two units differ 9.5x: that was the trap


def test_the_old_breakdown_fields_warn_and_still_read(reference):
    drag = dctsync.drag_at_synchroniser(reference, 3, 4, target_speed_rpm=1200.0, output_speed_rpm=1500.0,
                                        temperature_c=40.0)
    for old, new in (("total", "total_nm"), ("components", "components_nm"), ("modes", "modes_nm"),
                     ("elements", "elements_nm")):
        with pytest.warns(DeprecationWarning, match=f"DragBreakdown.{new}"):
            assert getattr(drag, old) is getattr(drag, new)


def test_renamed_keywords_warn_map_and_refuse_both():
    @renamed_keywords(output_speed="output_speed_rpm")
    def speed(*, output_speed_rpm):
        return output_speed_rpm

    with pytest.warns(DeprecationWarning, match=r"speed\(output_speed_rpm=...\)"):
        assert speed(output_speed=3.0) == 3.0
    with pytest.raises(TypeError, match="both"):
        speed(output_speed=1.0, output_speed_rpm=2.0)


@pytest.mark.parametrize("spelling", ["--temperature-c", "--temperature", "-t"])
def test_the_temperature_option_keeps_its_old_spellings_and_refuses_in_the_one_written(capsys, spelling):
    code, out, _ = run_cli(capsys, "fluid", spelling, "40", "--json")
    assert code == 0 and json.loads(out)[0]["temperature_c"] == 40.0
    code, out, err = run_cli(capsys, "shift", "4-3", spelling, "200")
    assert code == 2 and err.startswith(f"error: {spelling} = 200.0: must be between -40 and 150 °C"), err


@pytest.fixture(scope="module")
def reference():
    return dctsync.reference_transmission()


@pytest.fixture(scope="module")
def shift(reference):
    return dctsync.simulate_shift(reference, "4-3", temperature_c=40.0)


def test_the_shift_results_fields_metrics_events_and_trace_carry_their_units(shift):
    names = [f.name for f in dataclasses.fields(shift)] + list(shift.metrics) + list(shift.trace.columns)
    names += sorted({key for event in shift.events for key in event})
    names += list(shift.open_clutch or {})
    assert [name for name in names if unit_missing(name)] == []


def test_the_drag_breakdown_and_its_table_carry_their_units(reference):
    speed = dctsync.free_wheel_speed_rpm(reference, 3, 4, output_speed_rpm=1500.0, temperature_c=40.0)
    drag = dctsync.drag_at_synchroniser(reference, 3, 4, target_speed_rpm=speed, output_speed_rpm=1500.0,
                                        temperature_c=40.0)
    names = [f.name for f in dataclasses.fields(drag)] + list(drag.to_frame().columns)
    assert [name for name in names if unit_missing(name)] == []


def test_the_design_table_and_the_idle_load_carry_their_units(reference):
    table = dctsync.evaluate(reference, "4-3", 40.0, {"sleeve_force_n": [346.0]})
    idle = dctsync.idle_drag(reference, 0.0)
    assert [name for name in list(table.columns) + list(idle) if unit_missing(name)] == []


def cli_options():
    command = typer.main.get_command(app)
    for name, sub in command.commands.items():
        for parameter in sub.params:
            if parameter.param_type_name == "option":
                yield name, parameter.opts[0]


def test_every_command_line_option_carries_its_unit():
    options = list(cli_options())
    assert len(options) > 50  # the walk reaches every command
    assert [f"{command} {option}" for command, option in options if unit_missing(option)] == []


def json_keys(document, found=None):
    found = set() if found is None else found
    if isinstance(document, dict):
        for key, value in document.items():
            found.add(key)
            json_keys(value, found)
    elif isinstance(document, list):
        for item in document:
            json_keys(item, found)
    return found


@pytest.mark.parametrize("arguments", [
    ["shift", "4-3", "--temperature-c", "40", "--json"],
    ["shift", "2-1", "--temperature-c", "-20", "--json"],
    ["drag", "--target", "3", "--engaged", "4", "--temperature-c", "40", "--json"],
    ["drag", "--idle", "--temperature-c", "0", "--json"],
    ["fluid", "--temperature-c", "0", "40", "--json"],
], ids=lambda arguments: " ".join(arguments[:2]))
def test_every_json_key_carries_its_unit(arguments):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        result = CliRunner().invoke(app, arguments)
    assert result.exit_code == 0, result.output
    keys = json_keys(json.loads(result.stdout))
    assert [key for key in sorted(keys) if unit_missing(key)] == []
