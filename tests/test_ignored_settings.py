"""A compliant dog contact's fields on a rigid contact warn, naming the field (issue 24 review; docs/engine.md)."""

from __future__ import annotations

import warnings

import pytest

from dctsync.transmission import IgnoredSettingWarning

from _cli import run_cli

SYNC = "gears.2.synchroniser"  # gear 3


@pytest.mark.parametrize("field, value, contacts", [
    ("dog_contact_stiffness_n_um", 50.0, ("dog_contact",)), ("dog_contact_restitution", 0.2, ("dog_contact",)),
    ("ring_contact_stiffness_n_um", 50.0, ("ring_contact",)), ("ring_contact_restitution", 0.2, ("ring_contact",)),
    ("dog_contact_height_mm", 3.0, ("dog_contact", "ring_contact"))])
def test_a_compliant_contact_field_on_a_rigid_contact_warns_naming_it(reference, field, value, contacts):
    with pytest.warns(IgnoredSettingWarning) as caught:
        reference.with_values({f"{SYNC}.{field}": value})
    which = " and ".join(contacts) + (" are" if len(contacts) > 1 else " is")
    assert [str(w.message) for w in caught] == [
        f'gears[gear 3].synchroniser.{field} = {value:g}: has no effect while {which} "rigid" (set '
        f'{" or ".join(contacts)} = "compliant" to use it, or leave it out)']
    with warnings.catch_warnings():
        warnings.simplefilter("error", IgnoredSettingWarning)
        for contact in contacts:  # used by any one compliant contact that reads it: no warning
            reference.with_values({f"{SYNC}.{field}": value, f"{SYNC}.{contact}": "compliant"})
        reference.with_values({f"{SYNC}.{field}": type(reference.gear(3).synchroniser).model_fields[field].default})


def test_the_cli_prints_an_ignored_field_as_one_warning_line(capsys, tmp_path, reference):
    with pytest.warns(IgnoredSettingWarning):
        rigid = reference.with_values({f"{SYNC}.dog_contact_stiffness_n_um": 50.0})
    path = tmp_path / "rigid.toml"
    rigid.to_toml(path)
    code, out, err = run_cli(capsys, "shift", "4-3", "--transmission", path)
    assert code == 0 and "engaged" in out
    assert [line for line in err.splitlines() if line.strip()] == [
        'warning: gears[gear 3].synchroniser.dog_contact_stiffness_n_um = 50: has no effect while dog_contact is '
        '"rigid" (set dog_contact = "compliant" to use it, or leave it out)']


def test_a_study_drawing_an_ignored_field_warns_once_per_field(capsys, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text('shifts = ["4-3"]\nchunk_size = 20\n[design]\nsamples = 20\n'
                     '[factors."gears.2.synchroniser.dog_contact_height_mm"]\nlow = 1.0\nhigh = 3.0\n')
    code, out, err = run_cli(capsys, "sweep", study, "--out", tmp_path / "out")
    assert code == 0
    warned = [line for line in err.splitlines() if line.startswith("warning:")]
    assert len(warned) == 1 and warned[0].startswith("warning: gears[gear 3].synchroniser.dog_contact_height_mm = ")


def test_second_bump_alignments_without_a_bump_limit_warn_naming_the_field(capsys, tmp_path):
    from dctsync import design

    message = ("requirements.second_bump_alignments = [0.1, 0.9]: has no effect without a second-bump limit (give "
               "max_dog_peak_contact_force_n or max_second_bump_ratio to judge the second bump there, or leave it out)")
    with pytest.warns(IgnoredSettingWarning) as caught:
        design.Requirements(second_bump_alignments=(0.1, 0.9))
    assert [str(w.message) for w in caught] == [message]
    with warnings.catch_warnings():
        warnings.simplefilter("error", IgnoredSettingWarning)
        design.Requirements(second_bump_alignments=(0.1, 0.9), max_second_bump_ratio=20.0)  # used: no warning
        design.Requirements(second_bump_alignments=[0.2, 0.5, 0.8])  # the default: nothing set
    spec = tmp_path / "spec.toml"
    spec.write_text('shifts = ["4-3"]\ntemperatures_c = [40.0]\n[requirements]\nsecond_bump_alignments = [0.1, 0.9]\n'
                    '[variables.sleeve_force_n]\nlow = 100.0\nhigh = 3000.0\n', encoding="utf-8")
    code, _, err = run_cli(capsys, "size", spec, "--out", tmp_path / "out")
    warned = [line for line in err.splitlines() if line.startswith("warning:")]
    assert code == 0 and warned == [f"warning: {message}"], err
