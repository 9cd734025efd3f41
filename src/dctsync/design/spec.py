"""The sizing-spec file: shifts, temperatures, requirements and design variables (TOML).

Validated like the transmission and study files: every problem is one line naming the field as
written in the file and the allowed range (``requirements.min_blocking_margin = 0.8: must be between
1 and 3``); :func:`load_spec` raises :class:`SpecError` (a ``ValueError``) listing them. The bundled
example is ``data/example_sizing.toml`` (``dctsync size`` without a file).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Literal

from pydantic import Field, PrivateAttr, ValidationError

from dctsync._config import (
    ConfigError,
    echo,
    echo_path,
    pydantic_problems,
    quantity,
    read_toml,
)
from dctsync.design.evaluation import (
    DEFAULT_OUTPUT_SPEED_RPM,
    GEOMETRY,
    MAX_BUMP_ALIGNMENTS,
    SECOND_BUMP_ALIGNMENTS,
    Requirements,
    default_temperatures,
)
from dctsync.sections import _Section
from dctsync.transmission import (
    Transmission,
    TransmissionError,
    reference_transmission,
)

#: Most temperatures and shifts a spec may list (each is a case of the search).
MAX_TEMPERATURES = 12
MAX_SHIFTS = 40
#: Where each design variable lives in the transmission file (``*``: every gear).
FIELD_OF = {"sleeve_force_n": "actuator.sleeve_force_n",
            **{name: f"gears.*.synchroniser.{name}" for name in GEOMETRY}}


class SpecError(ConfigError):
    """A sizing spec that cannot be used; ``problems`` lists ``(path, message)`` pairs, one per line."""


class SizingRequirements(_Section):
    """What every shift at every temperature must meet (see :class:`dctsync.design.Requirements`)."""

    engagement_time_limit_s: float = quantity(0.005, 5.0, "s", "Longest engagement of every shift",
                                              "assumed: a DCT pre-selects within the other clutch's drive, 0.1 s",
                                              default=0.1)
    time_limits_s: dict[str, float] = Field({}, json_schema_extra={"unit": "s"},
                                            description="Longest engagement per shift ('4-3' = 0.08) [s], each 0.005 to 5 s, "
                                                        "overriding engagement_time_limit_s.")
    time_metric: Literal["engagement_time_s", "speed_matching_time_s"] = Field(
        "engagement_time_s", description="Which time the limits bound: the whole engagement or the speed matching.")
    min_blocking_margin: float = quantity(1.0, 3.0, "", "Least T_C / T_I (eq 16; above 1 with margin)",
                                          "assumed: 1.1, a 10 % margin on the friction scatter", default=1.1)
    # Omitted: each synchroniser's cone material's limit (dctsync.thermal), brass's without one.
    specific_friction_work_limit_j_mm2: float | None = quantity(
        1e-4, 10.0, "J/mm²", "Largest specific friction work W / A",
        "Naunheimer et al. as quoted: brass 0.09, molybdenum 0.53, carbon 1.1 J/mm²", default=None)
    mean_friction_power_limit_w_mm2: float | None = quantity(
        1e-3, 50.0, "W/mm²", "Largest mean specific friction power W / (A t_s)",
        "Naunheimer et al. as quoted: brass 0.45, molybdenum 0.84, carbon 1.3 W/mm²", default=None)
    # The second bump: only with dog_contact = "compliant" on every sized synchroniser (a rigid landing has no peak).
    max_dog_peak_contact_force_n: float | None = quantity(
        10.0, 1e6, "N", "Largest peak force of the compliant dog contact (the second bump), the worst of "
        "second_bump_alignments; needs dog_contact = \"compliant\"", default=None)
    max_second_bump_ratio: float | None = quantity(
        0.1, 1000.0, "", "Largest second-bump peak over the synchronising force, the worst of second_bump_alignments; "
        "needs dog_contact = \"compliant\"", default=None)
    second_bump_alignments: list[float] = Field(
        list(SECOND_BUMP_ALIGNMENTS), min_length=1, max_length=MAX_BUMP_ALIGNMENTS, json_schema_extra={"unit": "1"},
        description=f"Dog alignments (each at least 0 and less than 1, 1 to {MAX_BUMP_ALIGNMENTS}) at which the second "
                    "bump is judged, the worst of them counting (the worst of these, not of the gear: the peak grows towards "
                    "the gap window's edge, so list alignments near it); the other requirements are judged at 0.5 "
                    "(tip on tip).")


class Bounds(_Section):
    """A design variable's range; ``low == high`` fixes it."""

    low: float = Field(json_schema_extra={"unit": "the variable's"},
                       description="Lower bound, in the variable's unit (sleeve_force_n [N], n_cones [-], *_mm [mm], *_deg [deg]).")
    high: float = Field(json_schema_extra={"unit": "the variable's"}, description="Upper bound (at least low), in the variable's unit.")


class SizingSpec(_Section):
    """A sizing problem (see the module docstring)."""

    name: str = Field("", max_length=200, description="Name of the sizing (at most 200 characters).")
    description: str = Field("", max_length=5000, description="Free text (at most 5000 characters).")
    transmission: str = Field("reference", max_length=4096, description="'reference' or a transmission TOML, relative to the spec.")
    shifts: list[str] | Literal["adjacent"] = Field("adjacent", description=f"Shifts 'FROM-TO' (at most {MAX_SHIFTS}), or "
                                                    "'adjacent' for every shift between neighbouring gears.")
    temperatures_c: list[float] | None = Field(None, min_length=1, max_length=MAX_TEMPERATURES, json_schema_extra={"unit": "°C"},
                                               description=f"Oil temperatures of every shift [°C], 1 to {MAX_TEMPERATURES}, inside the "
                                                           "fluid table's valid_range_c; default 0, 20, 40, 60 °C (and -20 °C "
                                                           "where the fluid table reaches it).")
    output_speed_rpm: float | None = quantity(1.0, 20000.0, "rpm", "Sleeve (output shaft) speed of every shift",
                                              "simulate_shift's default 1500 rpm", default=None)
    engine_speed_rpm: float | None = quantity(1.0, 20000.0, "rpm", "Engine speed in the engaged gear at every shift "
                                              "(the operating point; the engine's own range is checked per shift)",
                                              "engine.idle_speed_rpm to engine.max_speed_rpm of the transmission", default=None)
    force_sharing: Literal["shared", "per_synchroniser"] = Field(
        "shared", description="One actuator force for every sleeve, or each synchroniser its own.")
    requirements: SizingRequirements = Field(SizingRequirements(), description="What every shift at every temperature must meet.")
    variables: dict[Literal["sleeve_force_n", "n_cones", "mean_cone_diameter_mm", "cone_angle_deg", "chamfer_angle_deg"],
                    Bounds] = Field({}, description="Free design variables and their bounds; others keep the transmission's values.")

    _base_dir: Path = PrivateAttr(default_factory=Path.cwd)
    _transmission: Transmission | None = PrivateAttr(default=None)

    @classmethod
    def from_dict(cls, data: dict, base_dir=None, transmission: Transmission | None = None) -> SizingSpec:
        """Validate ``data``; raise :class:`SpecError` naming every bad field. ``transmission`` replaces the spec's."""
        try:
            spec = cls.model_validate(data)
        except ValidationError as error:
            raise SpecError(pydantic_problems(error)) from None
        spec._base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
        spec._transmission = transmission
        problems = spec._problems()
        if problems:
            raise SpecError(problems)
        return spec

    def load_transmission(self) -> Transmission:
        if self._transmission is None:
            if self.transmission == "reference":
                self._transmission = reference_transmission()
            else:
                path = Path(self.transmission)
                self._transmission = Transmission.from_toml(path if path.is_absolute() else self._base_dir / path)
        return self._transmission

    def shift_list(self) -> list[str] | None:
        """The shifts (``None``: every adjacent one)."""
        return None if self.shifts == "adjacent" else list(self.shifts)

    def temperatures(self) -> list[float]:
        return list(self.temperatures_c) if self.temperatures_c is not None else default_temperatures(self.load_transmission())

    def to_requirements(self) -> Requirements:
        r = self.requirements
        return Requirements(engagement_time_limit_s=r.engagement_time_limit_s, time_limits_s=dict(r.time_limits_s),
                            min_blocking_margin=r.min_blocking_margin,
                            specific_friction_work_limit_j_mm2=r.specific_friction_work_limit_j_mm2,
                            mean_friction_power_limit_w_mm2=r.mean_friction_power_limit_w_mm2, time_metric=r.time_metric,
                            max_dog_peak_contact_force_n=r.max_dog_peak_contact_force_n,
                            max_second_bump_ratio=r.max_second_bump_ratio,
                            second_bump_alignments=tuple(r.second_bump_alignments))

    def operating_point(self) -> dict:
        """The keywords of :func:`dctsync.design.size` that set each shift's sleeve speed."""
        if self.engine_speed_rpm is not None:
            return {"engine_speed_rpm": self.engine_speed_rpm}
        return {"output_speed_rpm": DEFAULT_OUTPUT_SPEED_RPM if self.output_speed_rpm is None else self.output_speed_rpm}

    def bounds(self) -> dict:
        return {name: (b.low, b.high) for name, b in self.variables.items()}

    # -- validation beyond types

    def _problems(self) -> list[tuple[str, str]]:
        try:
            transmission = self.load_transmission()
        except TransmissionError as error:
            return [("transmission", f"= {echo_path(self.transmission)}: {line}") for line in str(error).splitlines()[:5]]
        problems = []
        if self.output_speed_rpm is not None and self.engine_speed_rpm is not None:
            problems.append(("engine_speed_rpm", "one operating point only: give engine_speed_rpm or output_speed_rpm, not both"))
        if self.engine_speed_rpm is not None:
            from dctsync import operating

            for shift in (transmission.adjacent_shifts() if self.shifts == "adjacent" else self.shifts[:MAX_SHIFTS]):
                try:
                    operating.output_speed_rpm(transmission, shift, engine_speed_rpm=self.engine_speed_rpm)
                except TransmissionError as error:
                    problems.append(("engine_speed_rpm", f"{error.problems[0][1]} (shift {shift})"))
                    break
        if self.shifts != "adjacent":
            if not self.shifts:
                problems.append(("shifts", "empty; list shifts such as '4-3' or write \"adjacent\""))
            if len(self.shifts) > MAX_SHIFTS:
                problems.append(("shifts", f"{len(self.shifts)} shifts: at most {MAX_SHIFTS}"))
            for i, shift in enumerate(self.shifts[:MAX_SHIFTS]):
                try:
                    transmission.shift_pair(shift)
                except TransmissionError as error:
                    problems.append((f"shifts.{i}", f"= {echo(shift)}: {error.problems[0][1]}"))
        low_t, high_t = transmission.fluid.valid_range_c
        for i, value in enumerate(self.temperatures_c or []):
            if not (math.isfinite(value) and low_t <= value <= high_t):
                problems.append((f"temperatures_c.{i}", f"= {echo(value)}: must be between {low_t:g} and {high_t:g} °C "
                                                        "(the fluid table's validity range)"))
        for shift, value in self.requirements.time_limits_s.items():
            path = f"requirements.time_limits_s.{shift}"
            try:
                transmission.shift_pair(shift)
            except TransmissionError as error:
                problems.append((path, f"names no shift of the transmission ({error.problems[0][1]})"))
            if not (math.isfinite(value) and 0.005 <= value <= 5.0):
                problems.append((path, f"= {echo(value)}: must be between 0.005 and 5 s"))
        for name, bounds in self.variables.items():
            problems += _bound_problems(transmission, name, bounds)
        return problems + self._bump_problems(transmission)

    def _bump_problems(self, transmission: Transmission) -> list[tuple[str, str]]:
        """A second-bump limit needs the compliant dog contact on every synchroniser it sizes; alignments in [0, 1)."""
        r = self.requirements
        problems = [(f"requirements.second_bump_alignments.{k}", f"= {echo(value)}: must be at least 0 and less than 1")
                    for k, value in enumerate(r.second_bump_alignments) if not (math.isfinite(value) and 0.0 <= value < 1.0)]
        given = [(name, value) for name, value in (("max_dog_peak_contact_force_n", r.max_dog_peak_contact_force_n),
                                                   ("max_second_bump_ratio", r.max_second_bump_ratio)) if value is not None]
        if not given:
            return problems
        try:
            shifts = transmission.adjacent_shifts() if self.shifts == "adjacent" else self.shifts[:MAX_SHIFTS]
            targets = sorted({transmission.shift_pair(shift)[1] for shift in shifts})
        except TransmissionError:
            return problems  # a bad shift is named by its own problem
        for index, gear in enumerate(transmission.gears):
            if gear.number in targets and gear.synchroniser.dog_contact != "compliant":
                name, value = given[0]
                problems.append((f"requirements.{name}", f"= {echo(value)}: the second bump is the compliant dog contact's peak "
                                                         f"and gears.{index}.synchroniser.dog_contact is "
                                                         f"\"{gear.synchroniser.dog_contact}\" (gear {gear.number}); set it to "
                                                         "\"compliant\" or leave the limit out"))
                break
        return problems


def _bound_problems(transmission: Transmission, name: str, bounds: Bounds) -> list[tuple[str, str]]:
    """A variable's bounds: ordered, inside the field's plausible range, and accepted by every synchroniser."""
    path = f"variables.{name}"
    problems = []
    if not bounds.low <= bounds.high:
        return [(f"{path}.high", f"= {echo(bounds.high)}: must be at least low = {echo(bounds.low)}")]
    low, high = Transmission.plausible_range(FIELD_OF[name])
    for key in ("low", "high"):
        value = getattr(bounds, key)
        if not (math.isfinite(value) and low <= value <= high):
            problems.append((f"{path}.{key}", f"= {echo(value)}: must be between {low:g} and {high:g}"
                                              f"{_unit(name)} (the plausible range of {FIELD_OF[name]})"))
        elif name == "n_cones" and value != int(value):
            problems.append((f"{path}.{key}", f"= {echo(value)}: must be a whole number of cones"))
    if problems:
        return problems
    if name == "cone_angle_deg":  # a cone at or below its friction angle locks and does not release
        locking = max(math.degrees(math.atan(gear.synchroniser.cone_static_friction)) for gear in transmission.gears)
        if bounds.low <= locking:
            problems.append((f"{path}.low", f"= {echo(bounds.low)}: must be greater than {locking:.2f} deg, the friction "
                                            "angle atan(cone_static_friction) below which the cone self-locks"))
    for key in ("low", "high"):
        value = getattr(bounds, key)
        value = int(value) if name == "n_cones" else float(value)
        try:  # every synchroniser at once; only a refusal needs the one that refuses
            transmission.with_values({FIELD_OF[name]: value})
            continue
        except TransmissionError:
            pass
        for index in range(len(transmission.gears)):
            field = FIELD_OF[name].replace("*", str(index))
            try:
                transmission.with_values({field: value})
            except TransmissionError as error:
                problems.append((f"{path}.{key}", f"= {echo(value)}: the transmission refuses it "
                                                  f"({'; '.join(str(error).splitlines())})"))
                break
    return problems


def _unit(name: str) -> str:
    return {"sleeve_force_n": " N", "mean_cone_diameter_mm": " mm", "cone_angle_deg": " deg", "chamfer_angle_deg": " deg"}.get(name, "")


def example_spec_path() -> Path:
    """The bundled example spec (``data/example_sizing.toml``)."""
    return Path(str(resources.files("dctsync") / "data" / "example_sizing.toml"))


def load_spec(path=None, transmission: Transmission | None = None, what: str = "") -> SizingSpec:
    """Read and validate a sizing spec (the bundled example when ``path`` is None); ``what`` (``"SPEC"``)
    names where the path came from in a refusal of the file."""
    path = example_spec_path() if path is None else Path(path)
    empty = ("a sizing spec says what to size: its shifts, temperatures_c, requirements and variables (dctsync schema "
             "--file sizing); leave SPEC out for the bundled example")
    return SizingSpec.from_dict(read_toml(path, SpecError, what, empty), base_dir=path.resolve().parent, transmission=transmission)
