"""The actuator's force law of a shift and the checks of the actuator's inputs.

:func:`force_law` resolves ``force_profile`` (docs/actuator.md) against the transmission's actuator,
:func:`force_law_slots` writes it into the engine's parameter vector, :func:`force_profile_record` is the record a
result carries; :func:`check_sleeve_force` and :func:`check_dog_alignment` check those inputs as the command line does.
"""

from __future__ import annotations

import numpy as np
from pydantic import ValidationError

from dctsync import _validation as check
from dctsync._config import pydantic_problems
from dctsync._text import NOT_APPLICABLE  # noqa: F401  (where the report finds it beside undefined_reason)
from dctsync.engine import model as hybrid
from dctsync.sections import FORCE_PROFILES, Actuator
from dctsync.transmission import Transmission, TransmissionError

#: Where the settled sleeve force's range comes from, named in every refusal of it.
SLEEVE_FORCE_FIELD = "actuator.sleeve_force_n"


#: What ``dog_alignment`` allows, in every refusal of it.
DOG_ALIGNMENT_ALLOWED = "in [0, 1), a fraction of the tooth pitch"


def sleeve_force_allowed() -> str:
    """``between 10 and 20000 N (actuator.sleeve_force_n's range)``: what a sleeve force may be."""
    low, high = Transmission.plausible_range(SLEEVE_FORCE_FIELD)
    return f"between {low:g} and {high:g} N ({SLEEVE_FORCE_FIELD}'s range)"


def check_sleeve_force(value, name: str = "sleeve_force_n") -> float:
    """A settled sleeve force [N] inside the transmission file's range (the API's and the command line's rule)."""
    number = check.one_number(name, value, f"a finite number {sleeve_force_allowed()}")
    low, high = Transmission.plausible_range(SLEEVE_FORCE_FIELD)
    if not low <= number <= high:
        raise ValueError(f"{name} = {number:g}: must be {sleeve_force_allowed()}")
    return number


def check_dog_alignment(value, name: str = "dog_alignment") -> float:
    """A dog-tooth alignment in [0, 1) of the pitch."""
    number = check.one_number(name, value, f"a finite number {DOG_ALIGNMENT_ALLOWED}")
    if not 0.0 <= number < 1.0:
        raise ValueError(f"{name} = {number!r}: must be {DOG_ALIGNMENT_ALLOWED}")
    return number


#: Keys of a ``force_profile`` mapping (:func:`force_law`): the law and the actuator fields it reads.
FORCE_LAW_KEYS = ("law", "dead_time_s", "rise_time_s", "time_constant_s", "force_table_times_s", "force_table_fractions")


def force_law(transmission: Transmission, force_profile=None) -> Actuator:
    """The actuator with the force law of ``force_profile`` (validated like the file's ``[actuator]``).

    ``None``: the transmission's; a name of :data:`dctsync.sections.FORCE_PROFILES`: that law with
    the transmission's time parameters; a mapping: ``{"law": "ramp", "rise_time_s": 0.005, ...}`` with
    keys of :data:`FORCE_LAW_KEYS`, the others the transmission's. A problem is refused naming
    ``force_profile.<key>``.
    """
    actuator = transmission.actuator
    if force_profile is None:
        return actuator
    given = {"law": force_profile} if isinstance(force_profile, str) else force_profile
    if not isinstance(given, dict):
        raise TransmissionError([("force_profile", f"= {force_profile!r}: must be a law ({', '.join(FORCE_PROFILES)}) or a "
                                                   f"mapping with keys {', '.join(FORCE_LAW_KEYS)}")])
    unknown = sorted(set(given) - set(FORCE_LAW_KEYS))
    if unknown:
        raise TransmissionError([(f"force_profile.{unknown[0]}", f"unknown key; use {', '.join(FORCE_LAW_KEYS)}")])
    data = actuator.model_dump()
    data.update({("force_profile" if key == "law" else key): value for key, value in given.items()})
    data = {key: (list(value) if isinstance(value, tuple) else value) for key, value in data.items()}
    rename = lambda path: "force_profile.law" if path == "force_profile" else f"force_profile.{path}"  # noqa: E731
    try:
        chosen = Actuator.model_validate(data)
    except ValidationError as error:
        raise TransmissionError([(rename(path), message) for path, message in pydantic_problems(error)]) from None
    problems = chosen.force_problems(path="")
    if problems:
        raise TransmissionError([(rename(path.lstrip(".")), message) for path, message in problems])
    return chosen


#: The actuator fields each force law reads (docs/actuator.md).
FORCE_LAW_PARAMETERS = {"constant": (), "ramp": ("dead_time_s", "rise_time_s"),
                        "first_order": ("dead_time_s", "time_constant_s"),
                        "table": ("force_table_times_s", "force_table_fractions")}


def force_profile_record(actuator: Actuator) -> dict:
    """The force law of ``actuator`` and the parameters it reads, JSON-ready:
    ``{"law": "ramp", "dead_time_s": 0.0, "rise_time_s": 0.005}``."""
    return {"law": actuator.force_profile} | {
        key: (list(value) if isinstance(value, (list, tuple)) else float(value))
        for key, value in ((key, getattr(actuator, key)) for key in FORCE_LAW_PARAMETERS[actuator.force_profile])}


def force_law_slots(actuator: Actuator, P: np.ndarray) -> None:
    """Write the force law of ``actuator`` into the slots ``P_PROFILE...`` of the rows of ``P``."""
    P[..., hybrid.P_PROFILE] = FORCE_PROFILES.index(actuator.force_profile)
    P[..., hybrid.P_DEAD_TIME] = actuator.dead_time_s
    P[..., hybrid.P_RISE_TIME] = actuator.rise_time_s
    P[..., hybrid.P_TIME_CONSTANT] = actuator.time_constant_s
    points = len(actuator.force_table_times_s)
    P[..., hybrid.P_TABLE_POINTS] = points
    P[..., hybrid.P_TABLE_TIMES:hybrid.P_TABLE_TIMES + points] = actuator.force_table_times_s
    P[..., hybrid.P_TABLE_FRACTIONS:hybrid.P_TABLE_FRACTIONS + points] = actuator.force_table_fractions


def _force_profile_copy(record: dict) -> dict:
    """A fresh :func:`force_profile_record` (callers may edit theirs): only a table law holds lists."""
    if record["law"] != "table":
        return dict(record)
    return {key: (list(value) if isinstance(value, list) else value) for key, value in record.items()}
