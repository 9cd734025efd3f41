"""Sizing against the second bump (issue 24 item 3): the compliant dog contact's peak as a requirement.

docs/design.md ("The second bump"): the peak and its ratio to the synchronising force are judged at the worst
of ``second_bump_alignments``; the other requirements at 0.5, as before.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from dctsync import design
from dctsync.design.evaluation import evaluate_rows, requirement_margins
from dctsync.shift import RTOL, simulate_shift

from _cli import run_cli

SYNC = "gears.2.synchroniser"  # gear 3, the target of the 4-3
LOOSE = {"specific_friction_work_limit_j_mm2": 10.0, "mean_friction_power_limit_w_mm2": 50.0, "min_blocking_margin": 1.0}
FORCE_ONLY = {"sleeve_force_n": (100.0, 4000.0)}
ALIGNMENTS = (0.2, 0.5, 0.8)


@pytest.fixture(scope="module")
def compliant(reference):
    # the 50 N/µm stand-in for a shift train in series (docs/engine.md): a short contact, a cheap run
    return reference.with_values({f"{SYNC}.dog_contact": "compliant", f"{SYNC}.dog_contact_stiffness_n_um": 50.0})


def _loop(transmission, force, alignments=ALIGNMENTS, temperature_c=40.0):
    # exact drag, as the sizing's kernel: a repeated case would otherwise switch to the surrogate after a few calls
    runs = [simulate_shift(transmission, "4-3", temperature_c, sleeve_force_n=force, record=False, dog_alignment=a,
                           surrogate=False).metrics for a in alignments]
    return (max(m["dog_peak_contact_force_n"] for m in runs), max(m["second_bump_ratio"] for m in runs),
            alignments[int(np.argmax([m["dog_peak_contact_force_n"] for m in runs]))])


def test_the_fast_path_gives_the_worst_second_bump_of_a_loop_of_simulate_shift(compliant):
    forces = [300.0, 600.0, 1200.0]
    sync = compliant.gear(3).synchroniser
    designs = [[f, sync.n_cones, sync.mean_cone_diameter_mm, sync.cone_angle_deg, sync.chamfer_angle_deg] for f in forces]
    columns = evaluate_rows(compliant, "4-3", 40.0, np.array(designs), output_speed_rpm=1500.0, drag="model",
                            time_limit_s=0.5, dog_alignment=0.5, rtol=RTOL["compiled"],
                            second_bump_alignments=ALIGNMENTS)
    peaks = []
    for i, force in enumerate(forces):
        peak, ratio, where = _loop(compliant, force)
        peaks.append(peak)
        # the batch path's drag tables differ from simulate_shift's by ~1e-12 relative (test_design.py)
        assert columns["worst_dog_peak_contact_force_n"][i] == pytest.approx(peak, rel=1e-6)
        assert columns["worst_second_bump_ratio"][i] == pytest.approx(ratio, rel=1e-6)
        assert columns["worst_bump_dog_alignment"][i] == where
    # the peak is the approach's: more force, a faster sleeve at the flank, a larger peak (docs/engine.md)
    assert peaks[0] < peaks[1] < peaks[2]
    # the metrics other than the bump stay those at 0.5, bit for bit against the call without alignments
    plain = evaluate_rows(compliant, "4-3", 40.0, np.array(designs), output_speed_rpm=1500.0, drag="model",
                          time_limit_s=0.5, dog_alignment=0.5, rtol=RTOL["compiled"])
    assert "worst_dog_peak_contact_force_n" not in plain
    for name in ("engagement_time_s", "dog_peak_contact_force_n", "specific_friction_work_j_mm2"):
        np.testing.assert_array_equal(plain[name], columns[name])


def _bump_sizing(transmission, **limits):
    requirements = design.Requirements(engagement_time_limit_s=0.06, **LOOSE, **limits)
    return design.size(transmission, ["4-3"], [40.0], requirements, FORCE_ONLY, region=False)


def test_a_second_bump_ratio_limit_raises_the_force_and_binds(compliant):
    # the ratio falls as the force rises (the peak grows as the approach speed, slower than the force): a ratio
    # limit below the time-sized design's sets a larger force, and 1 % less fails it
    free = _bump_sizing(compliant)
    force = free.sleeve_force_n
    _, ratio, _ = _loop(free.transmission, force)
    assert "worst_second_bump_ratio" not in free.cases  # no limit: the cases as before
    bound = _bump_sizing(compliant, max_second_bump_ratio=0.9 * ratio)
    case = bound.cases.iloc[0]
    assert bound.feasible and bound.sleeve_force_n > 1.05 * force
    assert case["binding_requirement"] == "second_bump_ratio" and case["fails_with_less_force"] == "second_bump_ratio"
    # the verification is a loop of simulate_shift over the alignments on the sized transmission
    peak, worst_ratio, where = _loop(bound.transmission, bound.sleeve_force_n)
    assert case["worst_second_bump_ratio"] == worst_ratio <= 0.9 * ratio
    assert case["worst_dog_peak_contact_force_n"] == peak and case["worst_bump_dog_alignment"] == where
    assert case["binding_limit"] == pytest.approx(0.9 * ratio) and 0.0 <= case["binding_margin"] < 0.01


def test_a_peak_force_limit_below_the_least_forces_peak_leaves_the_shift_unsized(compliant):
    free = _bump_sizing(compliant)
    peak, _, _ = _loop(free.transmission, free.sleeve_force_n)
    tight = _bump_sizing(compliant, max_dog_peak_contact_force_n=0.8 * peak)
    assert not tight.feasible and math.isnan(tight.sleeve_force_n)
    assert tight.cases.iloc[0]["failed_requirement"] in ("engagement_time", "dog_peak_contact_force")
    loose = _bump_sizing(compliant, max_dog_peak_contact_force_n=1.5 * peak)
    assert loose.feasible and loose.sleeve_force_n == free.sleeve_force_n


RIGID_SPEC = """
shifts = ["4-3"]
temperatures_c = [40.0]
[requirements]
max_second_bump_ratio = 50.0
[variables.sleeve_force_n]
low = 100.0
high = 3000.0
"""


def test_a_second_bump_limit_on_a_rigid_contact_is_one_line_and_exit_2(capsys, tmp_path, reference):
    spec = tmp_path / "spec.toml"
    spec.write_text(RIGID_SPEC, encoding="utf-8")
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "size", spec, "--out", out)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert "requirements.max_second_bump_ratio" in lines[0] and 'gears.2.synchroniser.dog_contact is "rigid"' in lines[0]
    assert not out.exists()
    with pytest.raises(ValueError) as error:
        design.size(reference, ["4-3"], [40.0], design.Requirements(max_second_bump_ratio=50.0), FORCE_ONLY, region=False)
    assert 'requirements.max_second_bump_ratio = 50: the second bump is the compliant dog contact' in str(error.value)
    assert 'gears.2.synchroniser.dog_contact is "rigid"' in str(error.value)


def test_second_bump_alignments_are_checked_naming_the_entry(capsys, tmp_path, compliant):
    with pytest.raises(ValueError, match=r"second_bump_alignments.1 = 1(\.0)?: must be at least 0 and less than 1"):
        design.size(compliant, ["4-3"], [40.0], design.Requirements(max_second_bump_ratio=50.0,
                                                                    second_bump_alignments=(0.2, 1.0)), FORCE_ONLY)


def test_a_run_that_did_not_engage_at_another_alignment_fails_the_second_bump(compliant):
    # measured (600 N, 4-3, 40 °C): engaged at 0.5 in 25.7 ms, at 0.8 in 33.3 ms; a 30 ms limit times 0.8 out
    sync = compliant.gear(3).synchroniser
    design_row = [[600.0, sync.n_cones, sync.mean_cone_diameter_mm, sync.cone_angle_deg, sync.chamfer_angle_deg]]
    columns = evaluate_rows(compliant, "4-3", 40.0, np.array(design_row), output_speed_rpm=1500.0, drag="model",
                            time_limit_s=0.03, dog_alignment=0.5, rtol=RTOL["compiled"], second_bump_alignments=ALIGNMENTS)
    assert columns["outcome"][0] == "engaged" and columns["bump_not_engaged_dog_alignment"][0] == 0.8
    lenient = design.Requirements(engagement_time_limit_s=1.0, max_dog_peak_contact_force_n=1e6, max_second_bump_ratio=1e3)
    margins = requirement_margins(columns, lenient, "4-3", (10.0, 50.0))
    assert margins["engaged"][0] == 0.0
    assert margins["dog_peak_contact_force"][0] == -np.inf and margins["second_bump_ratio"][0] == -np.inf
    # every alignment engaged: the same limits pass
    columns = evaluate_rows(compliant, "4-3", 40.0, np.array(design_row), output_speed_rpm=1500.0, drag="model",
                            time_limit_s=0.5, dog_alignment=0.5, rtol=RTOL["compiled"], second_bump_alignments=ALIGNMENTS)
    assert math.isnan(columns["bump_not_engaged_dog_alignment"][0])
    assert requirement_margins(columns, lenient, "4-3", (10.0, 50.0))["dog_peak_contact_force"][0] > 0.9


def test_no_landing_passes_only_where_the_run_engaged():
    # margin 1 (no bump) where every alignment engaged without a landing; -inf where one did not engage
    results = {"outcome": np.array(["engaged", "engaged"], dtype=object), "blocking_margin": np.array([2.0, 2.0]),
               "engagement_time_s": np.array([0.05, 0.05]), "specific_friction_work_j_mm2": np.array([0.01, 0.01]),
               "mean_friction_power_w_mm2": np.array([0.1, 0.1]),
               "worst_dog_peak_contact_force_n": np.array([np.nan, np.nan]),
               "worst_second_bump_ratio": np.array([np.nan, np.nan]),
               "bump_not_engaged_dog_alignment": np.array([np.nan, 0.2])}
    requirements = design.Requirements(max_dog_peak_contact_force_n=5000.0)
    margins = requirement_margins(results, requirements, "4-3", (0.09, 0.45))
    np.testing.assert_array_equal(margins["dog_peak_contact_force"], [1.0, -np.inf])
    assert list(design.judge(pd.DataFrame(results), requirements, "4-3", (0.09, 0.45))["failed"]) == \
        ["", "dog_peak_contact_force"]


def test_the_default_alignments_are_not_the_gears_worst_and_the_docs_say_so(compliant):
    # docs/design.md ("Which alignment"): the peak grows towards the gap window's edge (600 N, 50 N/µm: 10.8 kN at 0.8,
    # 11.6 kN at 0.9, 12.3 kN at 0.0), so the defaults' worst is only the worst of the listed alignments
    from dctsync.design.evaluation import SECOND_BUMP_ALIGNMENTS
    from dctsync.design.spec import SizingSpec

    sync = compliant.gear(3).synchroniser
    row = np.array([[600.0, sync.n_cones, sync.mean_cone_diameter_mm, sync.cone_angle_deg, sync.chamfer_angle_deg]])
    worst = {}
    for name, alignments in (("default", SECOND_BUMP_ALIGNMENTS), ("near the edge", (*SECOND_BUMP_ALIGNMENTS, 0.9, 0.0))):
        columns = evaluate_rows(compliant, "4-3", 40.0, row, output_speed_rpm=1500.0, drag="model", time_limit_s=0.5,
                                dog_alignment=0.5, rtol=RTOL["compiled"], second_bump_alignments=alignments)
        worst[name] = (columns["worst_dog_peak_contact_force_n"][0], columns["worst_bump_dog_alignment"][0])
    assert worst["default"][1] == 0.8 and worst["near the edge"][1] == 0.0
    assert worst["near the edge"][0] > 1.1 * worst["default"][0]
    description = SizingSpec.model_json_schema()["$defs"]["SizingRequirements"]["properties"]["second_bump_alignments"]["description"]
    assert "not of the gear" in description and "near it" in description
