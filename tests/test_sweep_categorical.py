"""Categorical study factors (a list of names: the cone material, the friction law) and the numeric ones unchanged."""

from __future__ import annotations

import hashlib
import tomllib
from importlib import resources

import numpy as np
import pandas as pd
import pytest

from dctsync.shift import simulate_shift
from dctsync.sweep import Study, StudyError, load_results, report, run
from dctsync.sweep import runner
from dctsync.transmission import IgnoredSettingWarning

MATERIAL = "gears.*.synchroniser.cone_material"
LAW = "gears.*.synchroniser.cone_friction_law"


def _digest(samples: dict) -> str:
    digest = hashlib.sha256()
    for key in sorted(samples):
        digest.update(key.encode())
        digest.update(np.ascontiguousarray(samples[key]).tobytes())
    return digest.hexdigest()


def _numeric_studies():
    yield "example", tomllib.loads((resources.files("dctsync") / "data" / "example_study.toml").read_text())
    yield "grid", {"shifts": ["4-3", "3-4"], "design": {"grid": True, "samples": 3, "seed": 7},
                   "factors": {"temperature_c": {"values": [0.0, 40.0, 80.0]},
                               "gears.*.synchroniser.cone_friction": {"values": [0.08, 0.1]},
                               "dog_alignment": {"distribution": "uniform01"},
                               "gears.*.synchroniser.n_cones": {"low": 1, "high": 3}}}
    yield "drawn", {"shifts": ["4-3"], "design": {"grid": False, "samples": 2500, "seed": 11},
                    "factors": {"sleeve_force_n": {"values": [300.0, 350.0, 400.0]},
                                "gears.*.synchroniser.cone_friction": {"distribution": "normal", "mean": 0.1, "std": 0.01}}}


#: SHA-256 of every sample array (the first 5000 samples) of these studies, as the code before categorical
#: factors drew them (commit 3c293cc): numeric factors keep their samples to the bit.
NUMERIC_DIGESTS = {
    "example": "8b8431d92034cffd30b6f835fd4541d4df7304aa1cd33391f0e0717115b604d3",
    "grid": "da8b0e55740a32b0a2a65e8b2bf2c1427e93c9a47d4759a897223e3428ffef90",
    "drawn": "d95c72c85ec16eea58c3456070ee2fcef3bc1bf67cb6cf37d0a8daf9d07b0021",
}


@pytest.mark.parametrize("name, data", list(_numeric_studies()), ids=[name for name, _ in _numeric_studies()])
def test_numeric_factors_draw_the_samples_they_drew_before(name, data):
    study = Study.from_dict(data)
    samples = study.samples(0, min(study.n_runs, 5000))
    assert all(values.dtype != object for values in samples.values())
    assert _digest(samples) == NUMERIC_DIGESTS[name]


def test_names_are_drawn_like_a_list_of_numbers():
    # the same uniforms pick the same positions: names in place of 0, 1, 2
    names = ["brass", "carbon", "sintered"]
    design = {"grid": False, "samples": 3000, "seed": 4}
    named = Study.from_dict({"shifts": ["4-3"], "design": design, "factors": {MATERIAL: {"values": names}}})
    numbered = Study.from_dict({"shifts": ["4-3"], "design": design,
                                "factors": {"gears.*.synchroniser.cone_friction": {"values": [0.1, 0.11, 0.12]}}})
    drawn = named.samples(0, named.n_runs)[MATERIAL]
    positions = numbered.samples(0, numbered.n_runs)["gears.*.synchroniser.cone_friction"]
    assert drawn.dtype == object
    assert np.array_equal(drawn, np.asarray(names, dtype=object)[np.round((positions - 0.1) / 0.01).astype(int)])
    shares = pd.Series(drawn).value_counts(normalize=True)
    assert set(shares.index) == set(names) and (abs(shares - 1 / 3) < 0.03).all()  # 3000 draws: sd 0.009


def test_a_grid_crosses_names_with_numbers():
    study = Study.from_dict({"shifts": ["4-3"], "design": {"grid": True, "samples": 2},
                             "factors": {MATERIAL: {"values": ["brass", "carbon"]}, "temperature_c": {"values": [0.0, 40.0]}}})
    samples = study.samples(0, study.n_runs)
    assert study.n_runs == 8
    assert list(zip(samples[MATERIAL], samples["temperature_c"])) == [
        ("brass", 0.0), ("brass", 0.0), ("brass", 40.0), ("brass", 40.0),
        ("carbon", 0.0), ("carbon", 0.0), ("carbon", 40.0), ("carbon", 40.0)]


@pytest.mark.parametrize("factors, expected", [
    ({MATERIAL: {"values": ["brass", "bronze"]}},
     f"factors.{MATERIAL}.values.1 = 'bronze': must be one of brass, steel_molybdenum, carbon, sintered"),
    ({MATERIAL: {"values": [0.1, 0.2]}},
     f"factors.{MATERIAL}.values.0 = 0.1: cone_material takes a name; give values = [...] of brass, steel_molybdenum, "
     "carbon, sintered"),
    ({LAW: {"low": 0.0, "high": 1.0}},
     f"factors.{LAW}.low = 0.0: cone_friction_law takes a name; give values = [...] of constant, material, table"),
    ({"gears.*.synchroniser.cone_friction": {"values": ["brass"]}},
     "factors.gears.*.synchroniser.cone_friction.values = ['brass']: cone_friction is a number; names are for a field "
     "that takes a name (such as gears.*.synchroniser.cone_material)"),
    ({"temperature_c": {"values": ["cold"]}}, "factors.temperature_c.values = ['cold']: temperature_c is a number; give numbers"),
    ({MATERIAL: {"values": ["brass", 1]}},
     f"factors.{MATERIAL}.values = ['brass', 1]: mixes numbers and names; give numbers (a quantity) or names (a field "
     "that takes a name, such as cone_material)"),
])
def test_bad_names_are_refused_in_one_line_with_the_allowed_values(factors, expected):
    with pytest.raises(StudyError) as caught:
        Study.from_dict({"shifts": ["4-3"], "factors": factors})
    assert str(caught.value) == expected


def test_a_name_the_transmission_refuses_is_refused_before_anything_runs():
    # the table law needs a table, which the reference transmission does not give
    with pytest.raises(StudyError, match=rf"^factors\.{LAW.replace('*', '[*]')}\.values\.1 = 'table': the transmission refuses it"):
        Study.from_dict({"shifts": ["4-3"], "factors": {LAW: {"values": ["material", "table"]}}})


@pytest.fixture(scope="module")
def linings(tmp_path_factory):
    """Two linings on their material laws and on the constant law, cold and warm, 4-3: a grid of 8 cells."""
    study = Study.from_dict({"shifts": ["4-3"], "chunk_size": 3, "metrics": ["all"],
                             "design": {"grid": True, "samples": 1},
                             "factors": {MATERIAL: {"values": ["brass", "carbon"]},
                                         LAW: {"values": ["constant", "material"]},
                                         "temperature_c": {"values": [0.0, 40.0]}}})
    out = tmp_path_factory.mktemp("linings")
    run(study, out, workers=1, progress=False)
    return study, out, load_results(out)


def test_a_chunk_of_names_equals_simulate_shift_of_each_transmission(linings):
    study, _, frame = linings
    transmission = study.load_transmission()
    assert frame[MATERIAL].tolist() == ["brass"] * 4 + ["carbon"] * 4
    assert frame[MATERIAL].map(type).eq(str).all() and frame[LAW].map(type).eq(str).all()
    for row in frame.to_dict("records"):
        variant = transmission.with_values({MATERIAL: row[MATERIAL], LAW: row[LAW]})
        result = simulate_shift(variant, "4-3", row["temperature_c"], record=False)
        assert row["outcome"] == result.outcome == "engaged"
        for name in ("speed_matching_time_s", "engagement_time_s", "cone_friction_work_j", "specific_friction_work_j_mm2"):
            assert float(row[name]) == pytest.approx(float(result.metrics[name]), rel=1e-9), name
    # the constant law ignores the material's friction (its thermal limits only); the material laws differ
    times = frame.set_index([MATERIAL, LAW, "temperature_c"])["speed_matching_time_s"]
    for temperature in (0.0, 40.0):
        assert times["brass", "constant", temperature] == times["carbon", "constant", temperature]
        assert times["carbon", "material", temperature] < times["brass", "material", temperature]  # carbon grips more


def test_a_chunk_of_names_is_recognised_as_the_studys_samples(linings):
    study, out, _ = linings
    chunk = runner.read_chunk(runner.chunk_files(out)[0])
    assert runner._holds_samples(study, 0, chunk) == ""
    chunk[MATERIAL] = chunk[MATERIAL].replace({"brass": "sintered"})
    assert runner._holds_samples(study, 0, chunk) == f"its {MATERIAL} values are not the study's samples"


def test_the_report_gives_failure_and_medians_by_name_and_leaves_names_out_of_rank_correlations(linings, tmp_path):
    _, out, frame = linings
    written = report(out, tmp_path / "report")
    by_factor = pd.read_csv(written["failure_by_factor"])
    assert set(by_factor.loc[by_factor["factor"] == MATERIAL, "bin"]) == {"brass", "carbon"}
    named = pd.read_csv(written["by_named_factor"]).set_index(["factor", "value"])
    assert set(named.index) == {(MATERIAL, "brass"), (MATERIAL, "carbon"), (LAW, "constant"), (LAW, "material")}
    assert (named["runs"] == 4).all() and (named["p_failure"] == 0.0).all()
    carbon = frame[frame[MATERIAL] == "carbon"]["engagement_time_s"]
    assert named.loc[(MATERIAL, "carbon"), "engagement_time_s_p50"] == pytest.approx(carbon.median(), rel=1e-12)
    factors = set(pd.read_csv(written["sensitivity"])["factor"])
    assert "temperature_c" in factors and not factors & {MATERIAL, LAW}
    text = (tmp_path / "report" / "report.md").read_text()
    assert "## Named factors" in text and "has no order" in text
    assert named["specific_friction_work_j_mm2_p50"].notna().all()


DOG = "gears.*.synchroniser.dog_contact"


@pytest.mark.filterwarnings("ignore::dctsync.transmission.IgnoredSettingWarning")  # asserted where the sweep runs
def test_the_dog_contact_and_the_alignment_drawn_equal_simulate_shift_per_row(tmp_path):
    # issue 24 item 3: the sweep draws the dog contact (a name) and the alignment (a number) together
    study = Study.from_dict({"shifts": ["4-3"], "chunk_size": 4, "metrics": ["all"],
                             "design": {"grid": False, "samples": 6, "seed": 3},
                             "factors": {DOG: {"values": ["rigid", "compliant"]},
                                         "dog_alignment": {"low": 0.2, "high": 0.9},
                                         "gears.*.synchroniser.dog_contact_stiffness_n_um": {"values": [50.0]}}})
    out = tmp_path / "dog"
    with pytest.warns(IgnoredSettingWarning, match="dog_contact_stiffness_n_um = 50: has no effect"):
        run(study, out, workers=1, progress=False)  # the rigid rows' transmission: the stiffness is not read
    frame = load_results(out)
    assert set(frame[DOG]) == {"rigid", "compliant"} and frame[DOG].map(type).eq(str).all()
    transmission = study.load_transmission()
    for row in frame.to_dict("records"):
        variant = transmission.with_values({DOG: row[DOG], "gears.*.synchroniser.dog_contact_stiffness_n_um": 50.0})
        result = simulate_shift(variant, "4-3", row["temperature_c"], record=False, dog_alignment=row["dog_alignment"])
        assert row["outcome"] == result.outcome
        for name in ("engagement_time_s", "dog_speed_kick_rpm", "dog_peak_contact_force_n", "second_bump_ratio",
                     "dog_contact_count", "dog_bounce_count"):
            expected = float(result.metrics[name])
            assert float(row[name]) == pytest.approx(expected, rel=1e-6, nan_ok=True), name
    landed = frame[frame["dog_contact_count"] > 0]
    # the compliant contact's peak is an impact's, many times the synchronising force; the rigid landing's force is
    # the slide along the flank, below it (docs/engine.md, the second bump's table: ratio 0.96-0.98)
    assert (landed.loc[landed[DOG] == "compliant", "second_bump_ratio"] > 5.0).all()
    assert (landed.loc[landed[DOG] == "rigid", "second_bump_ratio"] < 1.0).all()
