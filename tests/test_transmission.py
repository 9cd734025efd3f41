"""Tests of dctsync.transmission: the bundled reference file, validation, TOML, shift parsing."""

from __future__ import annotations

import json
import re
import tomllib

import numpy as np
import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from dctsync.transmission import (
    Transmission,
    TransmissionError,
    reference_transmission,
    reference_transmission_path,
)

# Paper Table 2 (printed "Table 5") and Table 3 (printed "Table 6"), gears 1..6.
PAPER_RATIOS = (3.45, 2.05, 1.45, 1.08, 1.11, 0.92)
PAPER_INERTIAS = (0.0714, 0.0277, 0.0143, 0.0091, 0.0092, 0.0072)
PAPER_CONES = (3, 3, 2, 1, 1, 1)
PAPER_CHAMFER_ANGLES = (35.0, 35.0, 35.0, 55.0, 55.0, 55.0)

# Fields that identify things rather than carry a physical value: they need no provenance.
IDENTIFIER_FIELDS = {"name", "description", "output_shafts.0.name", "output_shafts.1.name"} | {
    f"gears.{index}.number" for index in range(6)}


def named(path: str) -> str:
    """A file path as a refusal names it: a gear by its number, the reference's gear at place i being gear i + 1
    (``gears.2.ratio`` is refused as ``gears[gear 3].ratio``)."""
    return re.sub(r"^gears\.(\d+)(?=\.|$)", lambda match: f"gears[gear {int(match.group(1)) + 1}]", path)


def _leaf_paths(data, prefix=""):
    """Dotted paths of every value in the file (lists of numbers count as one value)."""
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _leaf_paths(value, f"{prefix}{key}.")
    elif isinstance(data, list) and data and isinstance(data[0], dict):
        for index, value in enumerate(data):
            yield from _leaf_paths(value, f"{prefix}{index}.")
    else:
        yield prefix[:-1]


def _covered(path, provenance):
    pieces = path.split(".")
    return any(".".join(pieces[:end]) in provenance for end in range(1, len(pieces) + 1))


def _refusal(data, tmp_path=None):
    """The TransmissionError a data dict gets (through a TOML file when tmp_path is given)."""
    with pytest.raises(TransmissionError) as caught:
        if tmp_path is None:
            Transmission.from_dict(data)
        else:
            path = tmp_path / "bad.toml"
            path.write_text(tomli_w.dumps(data), encoding="utf-8")
            Transmission.from_toml(path)
    return caught.value


# ----------------------------------------------------------------------------- reference data


def test_reference_loads_with_gears_one_to_six(reference):
    assert sorted(reference.gear_by_number) == [1, 2, 3, 4, 5, 6]
    assert reference_transmission() is reference  # cached, loaded once


def test_reference_gears_match_paper_tables_2_and_3_exactly(reference):
    gears = [reference.gear(number) for number in range(1, 7)]
    assert tuple(gear.ratio for gear in gears) == PAPER_RATIOS  # Table 2
    assert tuple(gear.reflected_inertia_kgm2 for gear in gears) == PAPER_INERTIAS  # Table 2
    assert tuple(gear.synchroniser.n_cones for gear in gears) == PAPER_CONES  # Table 3
    assert tuple(gear.synchroniser.chamfer_angle_deg for gear in gears) == PAPER_CHAMFER_ANGLES  # Table 3


@pytest.mark.parametrize("number", range(1, 7))
def test_reference_common_synchroniser_values_match_paper_table_3(reference, number):
    sync = reference.gear(number).synchroniser
    # Table 3, the same for every gear: 95 mm cone, 7 deg, mu 0.1, 120 mm chamfers, mu_I 0.1.
    assert sync.mean_cone_diameter_mm == 95.0
    assert sync.cone_angle_deg == 7.0
    assert sync.cone_friction == 0.1
    assert sync.chamfer_pitch_diameter_mm == 120.0
    assert sync.chamfer_friction == 0.1
    assert sync.mean_cone_radius == pytest.approx(0.0475, rel=1e-15)  # SI conversion at the edge


def test_reference_odd_gears_on_inner_shaft_even_on_hollow(reference):
    # Paper Figure 1 / spec §2: odd clutch -> inner solid shaft (1, 3, 5), even -> hollow (2, 4, 6).
    for gear in reference.gears:
        assert gear.input_shaft == ("input_odd" if gear.number % 2 else "input_even")


def test_reference_overall_ratios_fall_monotonically(reference):
    # Spec §1: 5th's ratio above 4th's is made good by a second final drive.
    overall = [reference.gear(n).ratio * reference.final_drive[reference.gear(n).output_shaft] for n in range(1, 7)]
    assert all(low > high for low, high in zip(overall, overall[1:]))


def test_reference_inertias_fit_a_gamma_squared_plus_b(reference):
    # Spec §1: the inertias fit I ~ a gamma^2 + b for all six gears (within 5 % here).
    gamma = np.array(PAPER_RATIOS)
    inertia = np.array(PAPER_INERTIAS)
    a, b = np.polyfit(gamma ** 2, inertia, 1)
    assert a > 0.0 and b > 0.0
    assert np.all(np.abs(np.polyval([a, b], gamma ** 2) / inertia - 1.0) < 0.05)


def test_reference_fluid_is_paper_table_1(reference):
    assert reference.fluid.temperature_c == [0.0, 40.0, 60.0]
    assert reference.fluid.density_kg_m3 == [881.2, 853.4, 839.4]
    assert reference.fluid.dynamic_viscosity_pa_s == [0.239, 0.029, 0.015]
    assert reference.fluid.surface_tension_n_m == [0.036, 0.033, 0.032]


def test_every_physical_field_has_provenance(reference):
    data = reference.to_dict()
    provenance = data.pop("provenance")
    uncovered = {path for path in _leaf_paths(data) if not _covered(path, provenance)}
    # Only identifiers (names, gear numbers, the description) go without provenance.
    assert uncovered == IDENTIFIER_FIELDS


def test_every_provenance_value_says_paper_assumed_or_calibrated(reference):
    assert reference.provenance
    for key, value in reference.provenance.items():
        assert value.startswith(("paper", "assumed", "calibrated")), f"{key}: {value!r}"


def test_paper_table_values_are_marked_paper(reference):
    for index in range(6):
        assert reference.provenance[f"gears.{index}.ratio"].startswith("paper")
        assert reference.provenance[f"gears.{index}.synchroniser.n_cones"].startswith("paper")


def test_provenance_naming_no_field_refused(reference_dict):
    reference_dict["provenance"]["gears.9.ratio"] = "paper: Table 2"
    error = _refusal(reference_dict)
    assert "provenance.gears.9.ratio" in str(error) and "names no field" in str(error)


# ----------------------------------------------------------------------------- TOML and schema


def _every_path(data, prefix=""):
    """Every table, list item and value path of a dumped file: the plain definition _names_a_field answers."""
    paths = set()
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        path = f"{prefix}{key}"
        paths |= {path} | _every_path(value, path + ".")
    return paths


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from(["gears", "0", "2", "6", "02", "synchroniser", "cone_friction", "clutches", "odd",
                                 "cooling", "provenance", "fluid", "temperature_c", "x", ""]), min_size=1, max_size=5))
def test_a_provenance_key_names_a_field_exactly_when_the_file_has_that_path(parts):
    from dctsync.transmission import _names_a_field, reference_transmission

    data = reference_transmission().to_dict()
    paths = _every_path(data)
    candidate = ".".join(parts)
    assert _names_a_field(data, candidate) == (candidate in paths)
    for path in sorted(paths)[::97]:  # and every kind of real path, dotted provenance keys included
        assert _names_a_field(data, path)


def test_equal_fluid_tables_share_one_fitted_fluid(reference):
    # a design study's variants do not fit their oil again; another table is fitted anew
    variant = reference.with_values({"clutches.*.clearance_mm": 0.21})
    other = reference.with_values({"clutches.*.clearance_mm": 0.22})
    assert variant.fluid_model is other.fluid_model  # (the reference's own may predate the table of fluids kept)
    thinner = reference.with_values({"fluid.dynamic_viscosity_pa_s": [v * 0.9 for v in reference.fluid.dynamic_viscosity_pa_s]})
    assert thinner.fluid_model is not variant.fluid_model
    assert thinner.fluid_model.properties(40.0).dynamic_viscosity == pytest.approx(
        0.9 * variant.fluid_model.properties(40.0).dynamic_viscosity, rel=1e-9)


def test_toml_round_trip_is_exact(reference, tmp_path):
    first = tmp_path / "first.toml"
    reference.to_toml(first)
    again = Transmission.from_toml(first)
    assert again == reference
    assert again.to_dict() == reference.to_dict()
    second = tmp_path / "second.toml"
    again.to_toml(second)
    assert second.read_text(encoding="utf-8") == first.read_text(encoding="utf-8")


def test_toml_round_trip_keeps_optional_fields(reference, tmp_path):
    # static_load_ratio is set on two bearings and absent (None) on the others.
    path = tmp_path / "t.toml"
    reference.to_toml(path)
    again = Transmission.from_toml(path)
    assert [b.static_load_ratio for b in again.bearings] == [b.static_load_ratio for b in reference.bearings]
    assert sum(b.static_load_ratio is not None for b in again.bearings) == 2


def test_json_schema_validates_the_reference_file():
    jsonschema = pytest.importorskip("jsonschema", reason="jsonschema not installed (add it to the test extra)")
    schema = json.loads(Transmission.json_schema())
    data = tomllib.loads(reference_transmission_path().read_text(encoding="utf-8"))
    validator = jsonschema.Draft202012Validator(schema)  # pydantic v2 emits JSON Schema 2020-12
    assert list(validator.iter_errors(data)) == []
    # ... and is not vacuous: it refuses a non-positive ratio and an unknown field.
    data["gears"][0]["ratio"] = 0.0
    data["gears"][1]["colour"] = "red"
    assert len(list(validator.iter_errors(data))) == 2


# ----------------------------------------------------------------------------- refusals


def _set(data, path, value):
    *parents, last = path.split(".")
    node = data
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    if value is _DELETE:
        del node[last]
    else:
        node[last] = value


_DELETE = object()

BAD_FILES = [
    # (field path changed, new value, path the error must name, a word the message must carry)
    ("actuator.sleeve_force_n", _DELETE, "actuator.sleeve_force_n", "missing"),
    ("gears.0.ratio", 0.0, "gears.0.ratio", "between 0.2 and 10"),
    ("gears.0.ratio", -3.45, "gears.0.ratio", "between 0.2 and 10"),
    ("gears.3.face_width_mm", -3.0, "gears.3.face_width_mm = -3", "between 3 and 100 mm"),
    ("gears.2.pinion_addendum_coefficient", -1.0, "gears.2.pinion_addendum_coefficient", "greater than -1"),
    ("gears.4.wheel_addendum_coefficient", -1.5, "gears.4.wheel_addendum_coefficient", "greater than -1"),
    ("gears.2.output_shaft", "output_3", "gears.2.output_shaft", "output_3"),
    ("bearings.0.between", ["input_odd", "idler_9"], "bearings.0.between.1", "idler_9"),
    ("bearings.3.between", ["housing", "planet_carrier"], "bearings.3.between.1", "planet_carrier"),
    ("clutches.odd.outer_radius_mm", 76.0, "clutches.odd.outer_radius_mm = 76", "inner_radius_mm"),
    ("clutches.even.outer_radius_mm", 50.0, "clutches.even.outer_radius_mm = 50", "inner_radius_mm"),
    ("gears.1.colour", "red", "gears.1.colour", "unknown field"),
    ("actuator.sleeve_forse_n", 400.0, "actuator.sleeve_forse_n", "unknown field"),
]


@pytest.mark.parametrize("field, value, path, word", BAD_FILES, ids=[f"{row[0]}={row[1]!r}" for row in BAD_FILES])
def test_bad_file_refused_naming_the_path(reference_dict, tmp_path, field, value, path, word):
    _set(reference_dict, field, value)
    error = _refusal(reference_dict, tmp_path)
    assert isinstance(error, ValueError)  # Python callers may catch ValueError (style.md)
    text = str(error)
    assert named(path) in text and word in text
    assert any(problem_path.startswith(named(field.rsplit(".", 1)[0])) for problem_path, _ in error.problems)


def test_face_width_message_follows_house_style(reference_dict):
    # style.md's form "gears.3.face_width_mm = -3: must be greater than 0", naming the plausible range and the
    # gear by its number (issue 25: the fourth [[gears]] table is gear 4, not "gears.3")
    reference_dict["gears"][3]["face_width_mm"] = -3
    assert str(_refusal(reference_dict)) == "gears[gear 4].face_width_mm = -3: must be between 3 and 100 mm"


def test_several_field_problems_all_listed(reference_dict):
    reference_dict["gears"][0]["ratio"] = 0.0
    reference_dict["gears"][3]["face_width_mm"] = -3.0
    reference_dict["gears"][1]["colour"] = "red"
    del reference_dict["actuator"]["sleeve_mass_kg"]
    error = _refusal(reference_dict)
    paths = {path for path, _ in error.problems}
    assert paths == {"gears[gear 1].ratio", "gears[gear 4].face_width_mm", "gears[gear 2].colour", "actuator.sleeve_mass_kg"}
    assert len(str(error).splitlines()) == 4  # one line per problem


def test_several_layout_problems_all_listed(reference_dict):
    reference_dict["gears"][2]["output_shaft"] = "output_3"
    reference_dict["bearings"][0]["between"] = ["input_odd", "idler_9"]
    reference_dict["clutches"]["odd"]["outer_radius_mm"] = 70.0
    reference_dict["concentric_shafts"]["outer_radius_mm"] = 10.0
    error = _refusal(reference_dict)
    paths = {path for path, _ in error.problems}
    assert paths == {"gears[gear 3].output_shaft", "bearings.0.between.1", "clutches.odd.outer_radius_mm",
                     "concentric_shafts.outer_radius_mm"}


def test_same_input_shaft_for_all_gears_refused(reference_dict):
    for gear in reference_dict["gears"]:
        gear["input_shaft"] = "input_odd"
    assert "input_even" in str(_refusal(reference_dict))


def test_unreadable_and_invalid_toml_files_refused_naming_the_file(tmp_path):
    missing = tmp_path / "nowhere.toml"
    with pytest.raises(TransmissionError, match="nowhere.toml"):
        Transmission.from_toml(missing)
    broken = tmp_path / "broken.toml"
    broken.write_text("name = \n", encoding="utf-8")
    with pytest.raises(TransmissionError, match="broken.toml.*not valid TOML"):
        Transmission.from_toml(broken)


# ----------------------------------------------------------------------------- with_values


def test_with_values_wildcard_sets_every_gear(reference):
    changed = reference.with_values({"gears.*.synchroniser.cone_friction": 0.12, "clutches.odd.clearance_mm": 0.15})
    assert [gear.synchroniser.cone_friction for gear in changed.gears] == [0.12] * 6
    assert changed.clutches["odd"].clearance_mm == 0.15
    assert changed.clutches["even"].clearance_mm == reference.clutches["even"].clearance_mm
    # The original is untouched (frozen models, copy semantics).
    assert [gear.synchroniser.cone_friction for gear in reference.gears] == [0.1] * 6


def test_with_values_wildcard_over_a_table(reference):
    changed = reference.with_values({"clutches.*.n_interfaces": 6})
    assert {side: clutch.n_interfaces for side, clutch in changed.clutches.items()} == {"odd": 6, "even": 6}


def test_with_values_wildcard_invalid_value_lists_every_item(reference):
    with pytest.raises(TransmissionError) as caught:
        reference.with_values({"gears.*.ratio": -1.0})
    assert {path for path, _ in caught.value.problems} >= {f"gears[gear {index + 1}].ratio" for index in range(6)}


@pytest.mark.parametrize("path", ["gears.9.ratio", "clutch.odd.clearance_mm", "gears.x.ratio"])
def test_with_values_unknown_path_refused_naming_it(reference, path):
    with pytest.raises(TransmissionError, match=path.replace(".", r"\.")):
        reference.with_values({path: 1.0})


@settings(max_examples=25, deadline=None)
@given(st.floats(min_value=0.01, max_value=0.5, allow_nan=False))
def test_with_values_then_round_trip_keeps_the_value(clearance_mm):
    reference = reference_transmission()
    changed = reference.with_values({"clutches.even.clearance_mm": clearance_mm})
    again = Transmission.from_dict(tomllib.loads(changed.to_toml_string()))
    assert again.clutches["even"].clearance_mm == clearance_mm
    assert again == changed


# ----------------------------------------------------------------------------- shifts


@pytest.mark.parametrize("text, pair", [("4-3", (4, 3)), ("3-4", (3, 4)), ("2-1", (2, 1)), ("5-6", (5, 6)),
                                        (" 4 - 3 ", (4, 3)), ("4->3", (4, 3)), ("4→3", (4, 3))])
def test_shift_pair_parses_from_to(reference, text, pair):
    assert reference.shift_pair(text) == pair


@pytest.mark.parametrize("text", ["4-2", "1-3", "6-4", "3-5"])
def test_same_input_shaft_shift_refused_saying_why(reference, text):
    with pytest.raises(TransmissionError) as caught:
        reference.shift_pair(text)
    message = str(caught.value)
    assert "both on input_" in message and "different input shafts" in message


@pytest.mark.parametrize("text", ["43", "x-y", "4-", "-4-3", "4-3-", "4--3", "", "4-3-2"])
def test_malformed_shift_refused(reference, text):
    with pytest.raises(TransmissionError, match="FROM-TO"):
        reference.shift_pair(text)


@pytest.mark.parametrize("text", ["7-3", "4-0", "9-8"])
def test_shift_to_unknown_gear_refused_listing_gears(reference, text):
    with pytest.raises(TransmissionError, match=r"is not a gear .*gears: 1, 2, 3, 4, 5, 6"):
        reference.shift_pair(text)


def test_adjacent_shifts_are_all_valid_dct_shifts(reference):
    shifts = reference.adjacent_shifts()
    assert shifts == ["1-2", "2-1", "2-3", "3-2", "3-4", "4-3", "4-5", "5-4", "5-6", "6-5"]
    for shift in shifts:
        engaged, target = reference.shift_pair(shift)
        assert reference.gear(engaged).input_shaft != reference.gear(target).input_shaft


@pytest.mark.parametrize("temperature_c", [-41.0, 151.0, float("nan")])
def test_check_temperature_refuses_outside_fluid_range(reference, temperature_c):
    with pytest.raises(TransmissionError, match=r"temperature_c.*-40 and 150"):
        reference.check_temperature(temperature_c)


# ----------------------------------------------------------------------------- plausible ranges and the schema


def _schema_properties():
    schema = json.loads(Transmission.json_schema())
    for section, definition in [("Transmission", schema), *schema["$defs"].items()]:
        for name, prop in definition.get("properties", {}).items():
            yield section, name, prop


def _numeric_file_paths(data, prefix=""):
    """``(path, value)`` of every number in the file, list items by index."""
    if isinstance(data, dict):
        for key, value in data.items():
            if key != "provenance":
                yield from _numeric_file_paths(value, f"{prefix}{key}.")
    elif isinstance(data, (list, tuple)):
        for index, value in enumerate(data):
            yield from _numeric_file_paths(value, f"{prefix}{index}.")
    elif isinstance(data, (int, float)) and not isinstance(data, bool):
        yield prefix[:-1], data


def test_every_schema_property_has_a_description_and_every_number_a_unit_and_a_range():
    properties = list(_schema_properties())
    assert len(properties) > 66
    for section, name, prop in properties:
        assert prop.get("description"), f"{section}.{name}"
        numeric = prop.get("type") in ("number", "integer") or prop.get("items", {}).get("type") == "number" or \
            any(member.get("type") == "number" for member in prop.get("anyOf", []))
        if numeric:
            assert prop["unit"] and len(prop["plausible_range"]) == 2, f"{section}.{name}"
            assert prop["range_source"], f"{section}.{name}"
            # the description carries the unit and the range: what `dctsync schema` documents
            assert "plausible" in prop["description"], f"{section}.{name}"


def test_schema_titles_read_as_words_with_units():
    titles = {(section, name): prop.get("title") for section, name, prop in _schema_properties()}
    assert titles[("Actuator", "sleeve_damping_n_s_m")] == "Viscous damping of the sleeve's motion [N s/m]"
    assert titles[("Synchroniser", "mean_cone_diameter_mm")] == "Mean cone diameter [mm]"


def test_bearing_type_and_lubrication_are_the_enums_the_loader_knows():
    from dctsync.drag.harris_tables import BEARING_TYPES, LUBRICATION_METHODS

    bearing = json.loads(Transmission.json_schema())["$defs"]["Bearing"]["properties"]
    assert tuple(bearing["type"]["enum"]) == BEARING_TYPES and len(BEARING_TYPES) == 12
    assert tuple(bearing["lubrication"]["enum"]) == LUBRICATION_METHODS


def test_every_reference_value_lies_inside_its_plausible_range(reference):
    checked = 0
    for path, value in _numeric_file_paths(reference.to_dict()):
        plausible = Transmission.plausible_range(path.rsplit(".", 1)[0] if path.startswith("fluid.") and path[-1].isdigit() else path)
        assert plausible is not None, path
        assert plausible[0] <= value <= plausible[1], path
        checked += 1
    assert checked > 200


@pytest.mark.parametrize("value", [float("inf"), float("-inf"), float("nan"), 1e308])
def test_every_numeric_field_refuses_non_finite_and_absurd_values_naming_its_path(reference, value):
    data = reference.to_dict()
    for path, _ in _numeric_file_paths(data):
        changed = json.loads(json.dumps(data))  # deep copy
        *parents, last = path.split(".")
        node = changed
        for key in parents:
            node = node[int(key)] if isinstance(node, list) else node[key]
        node[int(last) if isinstance(node, list) else last] = value
        error = _refusal(changed)
        shown = path if path.endswith(".number") else named(path)  # a gear without a valid number keeps its place
        assert [problem for problem, _ in error.problems] == [shown], path
        line = str(error)
        assert line.startswith(shown + " = ") and len(line) <= 390, line
        assert "finite" in line or "between" in line or "at most" in line or "less than" in line, line


def test_a_huge_value_is_not_echoed_whole(reference_dict):
    reference_dict["gears"][2]["synchroniser"]["cone_angle_deg"] = "9" * 100_000
    line = str(_refusal(reference_dict))
    assert line.startswith("gears[gear 3].synchroniser.cone_angle_deg = '999") and "100002 chars" in line
    assert len(line) < 200


@pytest.mark.parametrize("path, value, other", [
    ("gears.2.synchroniser.cone_static_friction", 0.08, "cone_friction = 0.1"),
    ("gears.2.synchroniser.chamfer_pitch_diameter_mm", 90.0, "mean_cone_diameter_mm = 95"),
    ("gears.2.synchroniser.ring_play_mm", 6.0, "half a tooth pitch"),
    ("gears.2.synchroniser.dog_contact_mm", 3.0, "past the ring chamfers"),
    ("clutches.odd.outer_radius_mm", 70.0, "inner_radius_mm = 76"),
    ("concentric_shafts.outer_radius_mm", 14.0, "inner_radius_mm = 15"),
])
def test_cross_field_checks_name_the_field_and_what_it_must_exceed(reference_dict, path, value, other):
    _set(reference_dict, path, value)
    error = _refusal(reference_dict)
    lines = [line for line in str(error).splitlines() if line.startswith(named(path) + " = ")]
    assert len(lines) == 1 and other in lines[0]


def test_an_unknown_bearing_type_lists_the_known_ones(reference_dict):
    reference_dict["bearings"][0]["type"] = "square_roller"
    line = str(_refusal(reference_dict))
    assert line.startswith("bearings.0.type = 'square_roller': must be one of deep_groove_ball,") and len(line) < 390


@pytest.mark.parametrize("name", ["evil\x1b]8;;http://x\x07name", "two\nlines", "nul\x00"])
def test_names_with_control_characters_or_line_breaks_are_refused(reference_dict, name):
    reference_dict["name"] = name
    assert "control characters" in str(_refusal(reference_dict))


def test_plausible_range_by_file_path():
    assert Transmission.plausible_range("gears.*.synchroniser.cone_angle_deg") == (3.0, 20.0)
    assert Transmission.plausible_range("clutches.odd.clearance_mm") == (0.01, 2.0)
    assert Transmission.plausible_range("gears.0.synchroniser") is None
    assert Transmission.plausible_range("gears.0.colour") is None


# ----------------------------------------------------------------------------- what may be read


def _read_refusal(path):
    with pytest.raises(TransmissionError) as caught:
        Transmission.from_toml(path, what="--transmission")
    lines = str(caught.value).splitlines()
    assert len(lines) == 1 and lines[0].startswith("--transmission = ")
    return lines[0]


def test_only_regular_files_are_read(tmp_path):
    import os

    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    assert "not a regular file" in _read_refusal(fifo)  # and it returns: no blocking open
    assert "not a regular file" in _read_refusal("/dev/zero")
    assert "is a folder" in _read_refusal(tmp_path)


def test_a_file_above_the_size_cap_is_refused_before_reading(tmp_path, monkeypatch):
    import dctsync._config as config

    big = tmp_path / "big.toml"
    big.write_text("# comment\n" * 2000, encoding="utf-8")
    monkeypatch.setattr(config, "MAX_FILE_BYTES", 10_000)
    assert "larger than" in _read_refusal(big)


@pytest.mark.parametrize("text", ["x = " + "[" * 20_000 + "]" * 20_000, "x = " + "{a = " * 20_000 + "1" + "}" * 20_000,
                                  "x = " + "[" * 40 + "]" * 40])
def test_deep_nesting_is_refused_in_one_line(tmp_path, text):
    deep = tmp_path / "deep.toml"
    deep.write_text(text + "\n", encoding="utf-8")
    assert "nested" in _read_refusal(deep)


def test_non_utf8_bytes_are_refused_naming_the_line(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b'name = "ok"\ndescription = "caf\xe9"\n')
    assert "not UTF-8 text (byte 0xe9 on line 2)" in _read_refusal(bad)


@pytest.mark.parametrize("shift", ["４-３", "٤-٣", "३-४"])
def test_shift_names_take_ascii_digits_only(reference, shift):
    with pytest.raises(TransmissionError, match="ASCII digits"):
        reference.shift_pair(shift)


def test_a_non_finite_number_is_refused_with_the_allowed_range():
    from dctsync import _validation as check

    for value in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match=r"^x = (nan|inf): .*must be a finite number between 0 and 1 m$"):
            check.in_range("x", value, 0.0, 1.0, "m")
        with pytest.raises(ValueError, match=r"must be a finite number strictly between 0 and 2$"):
            check.open_interval("y", value, 0.0, 2.0)


def test_clutch_clearance_is_refused_above_a_twentieth_of_the_band_width():
    """The odd pack's band is 98 - 76 = 22 mm: 1.1 mm is the largest gap the thin-film drag model
    is taken to hold (MAX_CLEARANCE_PER_BAND_WIDTH, assumed); 1.9 mm is refused in one named line,
    1.1 mm (and the reference's 0.15 mm) are kept."""
    from dctsync.transmission import MAX_CLEARANCE_PER_BAND_WIDTH, TransmissionError

    reference = reference_transmission()
    width = reference.clutches["odd"].outer_radius_mm - reference.clutches["odd"].inner_radius_mm
    assert width == 22.0
    assert reference.with_values({"clutches.odd.clearance_mm": MAX_CLEARANCE_PER_BAND_WIDTH * width}).clutches["odd"].clearance_mm == 1.1
    with pytest.raises(TransmissionError) as refused:
        reference.with_values({"clutches.odd.clearance_mm": 1.9})
    assert refused.value.problems == [("clutches.odd.clearance_mm", "= 1.9: must be at most 1.1 mm, 1/20 of the friction "
                                       "band's radial width (outer_radius_mm - inner_radius_mm = 22 mm; thin-film drag model)")]
