"""A validated description of a six-speed wet dual clutch transmission (DCT).

The file format is TOML; its fields carry their unit in their name (``face_width_mm``,
``sleeve_force_n``). Everything downstream works in SI: the sections' properties that the physics
reads (``pitch_radius``, ``mean_cone_radius``...) convert once, where the sections are defined
(:mod:`dctsync.sections`, :mod:`dctsync.clutch_sections`). This module holds the whole:
:class:`Transmission` with its cross-field checks, its loading, saving and overrides, and the bundled
:func:`reference_transmission`; it offers the sections' names too (their import path of earlier versions).

Layout (paper Figure 1, like the common six-speed wet DCTs): the engine drives one clutch drum
carrying two wet multiplate clutches. The ``odd`` clutch drives the inner solid input shaft
``input_odd``, the ``even`` clutch the outer hollow shaft ``input_even``. Each gear is a pinion
fixed on its input shaft meshing with an idler on an output shaft; the idler is locked to its
output shaft by a synchroniser whose sleeve turns with that output shaft. Output shafts drive one
differential through their own final drives.

Parts that bearings and other drag elements may sit between: ``housing``, ``engine`` (the clutch
drum), ``input_odd``, ``input_even``, each output shaft by its name, and ``idler_<gear>``.

A file with problems is refused with every problem listed, each naming its path in the file, a gear
by its number: ``gears[gear 4].face_width_mm = -3: must be between 3 and 100 mm``. Paths a user writes
(study factors, provenance keys, :meth:`Transmission.with_values`) address list items by their place
from 0, as TOML tools do (``gears.3.face_width_mm`` is the fourth ``[[gears]]`` table).
"""

from __future__ import annotations

import json
import math
import re
import warnings
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal, get_args, get_origin

import numpy as np
import tomli_w
from pydantic import BaseModel, Field, ValidationError, model_validator

from dctsync import _validation as check
from dctsync._config import ConfigError, echo, pydantic_problems, quantity, range_text, read_toml
from dctsync.clutch_sections import (  # noqa: F401  (every name of the sections: the import path of earlier versions)
    _COOLING,
    COOLING_LAWS,
    FILM_MODELS,
    MAX_CLEARANCE_PER_BAND_WIDTH,
    MAX_COOLING_TABLE_POINTS,
    Clutch,
    CoolingStrategy,
    Grooves,
)
from dctsync.fluid import Fluid
from dctsync.sections import (  # noqa: F401
    _LECHNER,
    _NAUNHEIMER,
    _PRESSURE_BUILD_UP,
    FORCE_PROFILES,
    MAX_FORCE_TABLE_POINTS,
    Actuator,
    Bearing,
    BearingType,
    ConcentricShafts,
    ConeMaterialName,
    Engine,
    FluidTable,
    Gear,
    GearMedium,
    Lubrication,
    OutputShaft,
    Synchroniser,
    Vehicle,
    _fluid_values,
    _name_field,
    _Section,
)

INPUT_SHAFTS = ("input_odd", "input_even")
CLUTCH_OF_SHAFT = {"input_odd": "odd", "input_even": "even"}


class IgnoredSettingWarning(UserWarning):
    """A transmission field set to a value that has no effect (:meth:`Transmission.ignored_settings`); the CLI
    prints it as one ``warning:`` line."""


class TransmissionError(ConfigError):
    """A transmission description (or a request against it) that cannot be used.

    ``problems`` lists ``(path, message)`` pairs; ``str()`` gives one line per problem.
    """


class Transmission(_Section):
    """A complete DCT description (see the module docstring for the layout and the parts)."""

    name: str = _name_field(what="Name of the transmission")
    description: str = Field("", max_length=5000, description="Free text (at most 5000 characters).")
    #: Which equations the drag models use (docs/models.md, "Model variants"): ``"paper"`` as
    #: printed, ``"corrected"`` with every erratum fixed and the flow-limited film-plus-mist clutch.
    model_variant: Literal["paper", "corrected"] = Field(
        "corrected", description="Drag equations: 'paper' as printed, 'corrected' with every erratum fixed (docs/models.md).")
    fluid: FluidTable = Field(FluidTable(), description="Transmission fluid properties against temperature (default: paper Table 1).")
    gear_medium: GearMedium = Field(description="The air-oil mist around the gears, which sets windage.")
    mesh_friction_coefficient: float = quantity(0.0, 0.3, "", "Mean tooth friction coefficient of the meshes",
                                                "literature 0.03-0.07 (Changenet et al.; Xu et al.), with margin")
    output_shafts: list[OutputShaft] = Field(min_length=1, description="Output shafts, each with its final drive.")
    gears: list[Gear] = Field(min_length=2, description="Forward gears, on both input shafts.")
    bearings: list[Bearing] = Field([], description="Rolling bearings, each between two parts.")
    clutches: dict[Literal["odd", "even"], Clutch] = Field(description="The two wet clutch packs, odd and even.")
    concentric_shafts: ConcentricShafts = Field(description="The oil annulus between the two input shafts.")
    actuator: Actuator = Field(description="The hydraulic sleeve actuator (the same for every gear).")
    engine: Engine = Field(Engine(), description="The engine's speed range, which every operating point must respect.")
    vehicle: Vehicle = Field(Vehicle(), description="The vehicle's tyres, for operating points given as a vehicle speed.")
    provenance: dict[str, Annotated[str, Field(max_length=5000)]] = Field(
        {}, description="Where each value comes from, by field path (paper:, assumed:, calibrated:); each at most 5000 characters.")

    @model_validator(mode="before")
    @classmethod
    def _earlier_provenance_keys(cls, data):
        """Provenance of ``clutches.<pack>.flow_rate_l_min`` (files before 0.2) names its new field."""
        if isinstance(data, dict) and isinstance(data.get("provenance"), dict) and any(
                isinstance(key, str) and key.endswith(".flow_rate_l_min") for key in data["provenance"]):
            renamed = {re.sub(r"^(clutches\.\w+)\.flow_rate_l_min$", r"\1.cooling.open_flow_l_min", key): value
                       for key, value in data["provenance"].items()}
            if renamed != data["provenance"]:
                data = {**data, "provenance": renamed}
        return data

    # -- loading and saving

    @classmethod
    def from_dict(cls, data: dict) -> "Transmission":
        """Validate ``data`` (the TOML's tables); raise :class:`TransmissionError` listing every problem."""
        try:
            transmission = cls.model_validate(data)
        except ValidationError as error:
            problems = []
            for path, message in pydantic_problems(error):
                extra = cls._range_of(path.rsplit(".", 1)[0] if path.startswith("fluid.") and path[-1].isdigit() else path)
                if extra and message.endswith(("valid number", "valid integer")):
                    message += f" {range_text(extra)}"  # a wrong type is told the range too
                problems.append((path, message))
            raise TransmissionError(_by_gear_number(problems, data)) from None
        problems = transmission._layout_problems()
        if problems:
            raise TransmissionError(_by_gear_number(problems, data))
        for path, message in transmission.ignored_settings():
            warnings.warn(f"{path} {message}", IgnoredSettingWarning, stacklevel=2)
        return transmission

    def ignored_settings(self) -> list[tuple[str, str]]:
        """``(path, message)`` of each field set to a value that has no effect: a compliant contact's fields away
        from their defaults while that contact is ``"rigid"`` (``dog_contact_stiffness_n_um`` and
        ``dog_contact_restitution`` under a rigid ``dog_contact``, ``ring_contact_stiffness_n_um`` and
        ``ring_contact_restitution`` under a rigid ``ring_contact``, ``dog_contact_height_mm``, which both contacts'
        default stiffness reads, while both are rigid). Paths name gears by number."""
        found = []
        fields = Synchroniser.model_fields
        for gear in self.gears:
            sync = gear.synchroniser
            for name, contacts in _COMPLIANT_CONTACT_FIELDS.items():
                if any(getattr(sync, contact) != "rigid" for contact in contacts):
                    continue
                value = getattr(sync, name)
                if value != fields[name].default:
                    which = " and ".join(contacts) + (" are" if len(contacts) > 1 else " is")
                    found.append((f"gears[gear {gear.number}].synchroniser.{name}",
                                  f"= {echo(value)}: has no effect while {which} \"rigid\" (set "
                                  f"{' or '.join(contacts)} = \"compliant\" to use it, or leave it out)"))
        return found

    @classmethod
    def from_toml(cls, path, what: str = "") -> "Transmission":
        """Read and validate a transmission file (``what``, e.g. ``"--transmission"``, names its source in errors)."""
        required = ", ".join(name for name, field in cls.model_fields.items() if field.is_required())
        empty = f"a transmission file needs {required} (dctsync schema; the bundled reference_transmission.toml is an example)"
        return cls.from_dict(read_toml(path, TransmissionError, what, empty))

    def to_dict(self) -> dict:
        return self.model_dump(mode="json", exclude_none=True)

    def to_toml(self, path) -> None:
        """Write the transmission as TOML (whole or not at all: :mod:`dctsync._files`); :meth:`from_toml`
        reads back an equal object."""
        from dctsync import _files

        _files.write_text(path, self.to_toml_string())

    def to_toml_string(self) -> str:
        return tomli_w.dumps(self.to_dict())

    def with_values(self, updates: dict) -> "Transmission":
        """A copy with fields replaced by file path (``"clutches.odd.clearance_mm"``), validated.

        ``*`` in a path stands for every item of a list or table
        (``"gears.*.synchroniser.cone_friction"``).
        """
        data = self.to_dict()
        for path, value in updates.items():
            _assign(data, path.split("."), value, path)
        return Transmission.from_dict(data)

    @classmethod
    def json_schema(cls) -> str:
        return json.dumps(cls.model_json_schema(), indent=2)

    @classmethod
    def plausible_range(cls, path: str) -> tuple[float, float] | None:
        """``(low, high)`` of a numeric field by file path (``"gears.*.synchroniser.cone_friction"``), else None."""
        extra = cls._range_of(path)
        return tuple(extra["plausible_range"]) if extra else None

    @classmethod
    def choices(cls, path: str) -> tuple[str, ...] | None:
        """The names a field by file path may take (``"gears.*.synchroniser.cone_material"``), None unless it takes a name."""
        field = cls._field_of(path)
        if field is None or get_origin(field.annotation) is not Literal:
            return None
        return tuple(str(choice) for choice in get_args(field.annotation))

    @classmethod
    def is_count(cls, path: str) -> bool:
        """Whether the field at a file path holds a whole number (``"gears.*.synchroniser.n_cones"``)."""
        field = cls._field_of(path)
        return field is not None and field.annotation in (int, int | None)

    @classmethod
    def _range_of(cls, path: str) -> dict:
        """The :func:`~dctsync._config.quantity` schema entries of a field by file path (``{}`` if none)."""
        field = cls._field_of(path)
        extra = field.json_schema_extra if field is not None and isinstance(field.json_schema_extra, dict) else {}
        return extra if "plausible_range" in extra else {}

    @classmethod
    def _field_of(cls, path: str):
        """The pydantic field at a file path (list indices, table keys or ``*`` between names), else None."""
        model, field, in_container = cls, None, False
        for key in path.split("."):
            if in_container:  # a list index, a table key or *
                in_container = False
                continue
            field = model.model_fields.get(key) if model is not None else None
            if field is None:
                return None
            annotation = field.annotation
            members = getattr(annotation, "__args__", ())
            nested = [arg for arg in (annotation, *members) if isinstance(arg, type) and issubclass(arg, BaseModel)]
            model = nested[0] if nested else None
            in_container = nested and annotation is not nested[0]
        return field

    def provenance_of(self, path: str) -> str:
        """Provenance of a field path: its own entry, else its nearest parent's, else ``""``."""
        parts = path.split(".")
        return next((self.provenance[".".join(parts[:n])] for n in range(len(parts), 0, -1)
                     if ".".join(parts[:n]) in self.provenance), "")

    def parameter_rows(self) -> list[tuple[str, object, str]]:
        """Every leaf field as ``(path, value, provenance)`` (see :meth:`provenance_of`)."""
        rows = []

        def walk(node, path):
            if isinstance(node, dict):
                for key, value in node.items():
                    walk(value, f"{path}.{key}" if path else key)
            elif isinstance(node, list) and node and isinstance(node[0], (dict, list)):
                for index, value in enumerate(node):
                    walk(value, f"{path}.{index}")
            else:
                rows.append((path, node, self.provenance_of(path)))

        data = self.to_dict()
        data.pop("provenance", None)
        walk(data, "")
        return rows

    # -- lookups

    @cached_property
    def gear_by_number(self) -> dict[int, Gear]:
        return {gear.number: gear for gear in self.gears}

    def gear(self, number: int, field: str = "gear") -> Gear:
        """The gear numbered ``number`` (a whole number: ``3``, ``3.0``; not ``3.5`` or ``True``)."""
        if type(number) is int and number in self.gear_by_number:
            return self.gear_by_number[number]
        known = ", ".join(str(n) for n in sorted(self.gear_by_number))
        try:
            whole = check.whole_number(field, number, f"a gear of the transmission (gears: {known})")
        except ValueError as error:
            raise TransmissionError([(field, str(error).split(" ", 1)[1])]) from None
        if whole not in self.gear_by_number:
            raise TransmissionError([(field, f"= {echo(number)}: is not a gear of this transmission (gears: {known})")])
        return self.gear_by_number[whole]

    @cached_property
    def final_drive(self) -> dict[str, float]:
        return {shaft.name: shaft.final_drive_ratio for shaft in self.output_shafts}

    @cached_property
    def parts(self) -> tuple[str, ...]:
        names = ["housing", "engine", *INPUT_SHAFTS, *self.final_drive]
        names += [f"idler_{gear.number}" for gear in self.gears]
        return tuple(names)

    @cached_property
    def fluid_model(self) -> Fluid:
        return self.fluid.build()

    def check_temperature(self, temperature_c, name: str = "temperature_c", one: bool = False):
        """``temperature_c`` [°C] inside the fluid table's validity range, as floats (one float with ``one``)."""
        low, high = self.fluid.valid_range_c
        if one and type(temperature_c) is float and low <= temperature_c <= high:  # (NaN fails: refused below)
            return temperature_c
        allowed = f"between {low:g} and {high:g} °C (the fluid table's validity range)"
        try:
            values = (check.one_number if one else check.finite)(name, temperature_c, f"a finite number {allowed}")
        except ValueError as error:
            raise TransmissionError([(name, str(error).split(" ", 1)[1])]) from None
        if (np.asarray(values) < low).any() or (np.asarray(values) > high).any():
            raise TransmissionError([(name, f"= {check._describe(temperature_c)}: must be {allowed}")])
        return values

    def shift_pair(self, shift: str) -> tuple[int, int]:
        """Parse ``"4-3"`` (from 4th to 3rd) into ``(engaged, target)`` and check it is a DCT shift."""
        # ASCII digits only: "４-３" or "٤-٣" are not shift names a script or a log can match
        match = re.fullmatch(r"[ \t]*([0-9]{1,2})[ \t]*(?:-|->|→|>)[ \t]*([0-9]{1,2})[ \t]*", str(shift))
        if match is None:
            raise TransmissionError([("shift", f"= {echo(str(shift))}: write it as FROM-TO with ASCII digits, for example '4-3'")])
        engaged, target = (self.gear(int(piece), "shift").number for piece in match.groups())
        self.check_pair(target, engaged)
        return engaged, target

    def check_pair(self, target: int, engaged: int) -> None:
        target_gear, engaged_gear = self.gear(target, "target_gear"), self.gear(engaged, "engaged_gear")
        if target_gear is engaged_gear:
            raise TransmissionError([("shift", f"gear {engaged} to gear {target} is no shift: name two gears, the engaged "
                                               "one and the target")])
        if target_gear.input_shaft == engaged_gear.input_shaft:
            raise TransmissionError([("shift", (
                f"gears {engaged} and {target} are both on {target_gear.input_shaft}: a DCT pre-selects the target "
                "gear on the open input shaft, so only shifts between gears on different input shafts "
                "(odd to even or even to odd) can be synchronised"))])

    def adjacent_shifts(self) -> list[str]:
        """Every up- and downshift between adjacent gears on different input shafts."""
        numbers = sorted(self.gear_by_number)
        shifts = []
        for low, high in zip(numbers, numbers[1:]):
            if self.gear_by_number[low].input_shaft != self.gear_by_number[high].input_shaft:
                shifts += [f"{low}-{high}", f"{high}-{low}"]
        return shifts

    # -- cross-field checks

    def _overall_ratio_problems(self, shafts, numbers) -> list[tuple[str, str]]:
        """Two gears with one overall ratio (ratio x final drive of their output shaft).

        Two such gears turn the engine at the same speed at every vehicle speed: a shift between them
        synchronises nothing and changes nothing (a 4-3 "engaging" with the engine at 1620 rpm before
        and after), and which of them is the lower gear is undefined. Equal gear ratios on output shafts
        with different final drives are distinct gears and pass.
        """
        problems, seen = [], {}
        final = {shaft.name: shaft.final_drive_ratio for shaft in self.output_shafts}
        for index, gear in enumerate(self.gears):
            if gear.output_shaft not in final or numbers.count(gear.number) > 1:
                continue  # refused above
            overall = gear.ratio * final[gear.output_shaft]
            same = next((number for number, value in seen.items() if abs(value / overall - 1.0) <= SAME_RATIO), None)
            if same is not None:
                problems.append((f"gears.{index}.ratio", (
                    f"= {gear.ratio:g}: gives gear {gear.number} the overall ratio of gear {same}, {overall:.4g} (ratio x "
                    f"final_drive_ratio of {gear.output_shaft}): the engine would turn at one speed in both, so a shift "
                    "between them has nothing to synchronise; give each gear its own overall ratio")))
            seen[gear.number] = overall
        return problems

    def _layout_problems(self) -> list[tuple[str, str]]:
        problems = []
        shafts = [shaft.name for shaft in self.output_shafts]
        for index, name in enumerate(shafts):
            if name in ("housing", "engine", *INPUT_SHAFTS) or name.startswith("idler_"):
                problems.append((f"output_shafts.{index}.name", f"= {echo(name)}: a reserved part name"))
            if shafts.count(name) > 1 and shafts.index(name) != index:
                problems.append((f"output_shafts.{index}.name", f"= {echo(name)}: appears twice"))
        numbers = [gear.number for gear in self.gears]
        for index, gear in enumerate(self.gears):
            path = f"gears.{index}"
            if numbers.count(gear.number) > 1 and numbers.index(gear.number) != index:
                first = numbers.index(gear.number)
                problems.append((f"{path}.number", f"gear {gear.number} appears twice (the [[gears]] tables number "
                                                   f"{first + 1} and {index + 1} of the file)"))
            if gear.output_shaft not in shafts:
                problems.append((f"{path}.output_shaft", f"= {echo(gear.output_shaft)}: not an output shaft; must be one of {echo(', '.join(shafts))[1:-1]}"))
            teeth_ratio = gear.wheel_teeth / gear.pinion_teeth
            if abs(teeth_ratio / gear.ratio - 1.0) > 0.05:
                problems.append((f"{path}.wheel_teeth", f"{gear.wheel_teeth}/{gear.pinion_teeth} = {teeth_ratio:.3f} disagrees with ratio = {gear.ratio:g} by more than 5 %"))
            problems += _synchroniser_problems(gear.synchroniser, f"{path}.synchroniser")
        problems += self._overall_ratio_problems(shafts, numbers)
        for shaft in INPUT_SHAFTS:
            if not any(gear.input_shaft == shaft for gear in self.gears):
                problems.append(("gears", f"no gear sits on {shaft}; a DCT needs gears on both input shafts"))
        for side in ("odd", "even"):
            if side not in self.clutches:
                problems.append((f"clutches.{side}", "missing; both clutch packs must be described"))
        for side, clutch in self.clutches.items():
            problems += clutch.geometry_problems(f"clutches.{side}")
        annulus = self.concentric_shafts
        if annulus.outer_radius_mm <= annulus.inner_radius_mm:
            problems.append(("concentric_shafts.outer_radius_mm", f"= {annulus.outer_radius_mm:g}: must be greater than inner_radius_mm = {annulus.inner_radius_mm:g}"))
        parts = set(self.parts) if not problems else set(["housing", "engine", *INPUT_SHAFTS, *shafts] + [f"idler_{n}" for n in numbers])
        for index, bearing in enumerate(self.bearings):
            path = f"bearings.{index}"
            for slot, part in enumerate(bearing.between):
                if part not in parts:
                    problems.append((f"{path}.between.{slot}", f"= {echo(part)}: not a part of this transmission; parts are {', '.join(sorted(parts))}"))
            if bearing.between[0] == bearing.between[1]:
                problems.append((f"{path}.between", "a bearing must sit between two different parts"))
            try:
                bearing.coefficients
            except ValueError as error:
                problems.append((f"{path}.lubrication", str(error).split(": ", 1)[-1]))
        try:
            self.fluid.build()
        except ValueError as error:
            problems.append(_fluid_problem(str(error)))
        problems += self.actuator.force_problems()
        if self.engine.max_speed_rpm <= self.engine.idle_speed_rpm:
            problems.append(("engine.max_speed_rpm", f"= {self.engine.max_speed_rpm:g}: must be greater than "
                             f"idle_speed_rpm = {self.engine.idle_speed_rpm:g}"))
        data = self.to_dict()
        for key in self.provenance:
            if not _names_a_field(data, key):
                problems.append((f"provenance.{echo(key)[1:-1]}", "names no field of this file"))
        return problems


#: The fields only a compliant contact reads, and the contacts that read them (docs/engine.md, "Compliant
#: dog-tooth contact", "Compliant ring-chamfer contact"): the height sets both contacts' default stiffness.
_COMPLIANT_CONTACT_FIELDS = {"dog_contact_stiffness_n_um": ("dog_contact",), "dog_contact_restitution": ("dog_contact",),
                             "dog_contact_height_mm": ("dog_contact", "ring_contact"),
                             "ring_contact_stiffness_n_um": ("ring_contact",), "ring_contact_restitution": ("ring_contact",)}


def _by_gear_number(problems, data) -> list[tuple[str, str]]:
    """``problems`` with each gear's path named by the gear's number, as users count gears.

    A path addresses a gear by its place in the file from 0 (``gears.2.wheel_teeth``, as
    :meth:`Transmission.with_values`, study factors and provenance keys do); a refusal names it
    ``gears[gear 3].wheel_teeth``. A gear whose number is missing, not a whole number or shared
    keeps its place.
    """
    gears = data.get("gears") if isinstance(data, dict) else None
    numbers = [item.get("number") if isinstance(item, dict) else None for item in gears] if isinstance(gears, list) else []
    whole = [n for n in numbers if isinstance(n, int) and not isinstance(n, bool)]

    def named(match):
        index = int(match.group(1))
        number = numbers[index] if index < len(numbers) else None
        if isinstance(number, int) and not isinstance(number, bool) and whole.count(number) == 1:
            return f"gears[gear {number}]"
        return match.group(0)

    return [(re.sub(r"^gears\.(\d+)(?=\.|$)", named, path), message) for path, message in problems]


#: Relative difference below which two overall ratios are one (the rounding of ratio x final drive).
SAME_RATIO = 1e-9


#: The fluid model's argument names and the file's fields they come from.
_FLUID_FIELDS = {"density": "density_kg_m3", "dynamic_viscosity": "dynamic_viscosity_pa_s",
                 "surface_tension": "surface_tension_n_m", "valid_range_c": "valid_range_c", "temperature_c": "temperature_c"}


def _fluid_problem(message: str) -> tuple[str, str]:
    """A refusal of :class:`~dctsync.fluid.Fluid` as ``(fluid.<file field>, message)``.

    A message that names no argument (a failed fit deep inside) is put on the viscosity column, the
    one that is fitted, never on an internal name.
    """
    name, _, rest = message.partition(" ") if message.split(" ", 1)[0].rstrip(":") in _FLUID_FIELDS else ("", "", message)
    key = _FLUID_FIELDS.get(name.rstrip(":"))
    if key is None:
        return "fluid.dynamic_viscosity_pa_s", "no Vogel law passes through these viscosities; give values that fall smoothly with temperature"
    return f"fluid.{key}", rest


def _synchroniser_problems(sync: Synchroniser, path: str) -> list[tuple[str, str]]:
    """What makes a synchroniser impossible though each field is plausible alone.

    The engine (:mod:`dctsync.engine.model`) takes the stations in the order cone contact <
    ring chamfers < past the ring chamfers < dog-chamfer apexes, the ring's blocking position
    within one tooth, the cone inside the ring's teeth, and stiction that holds at least what
    sliding does.
    """
    problems = sync.friction_law_problems(path)
    if sync.cone_static_friction < sync.cone_friction:
        problems.append((f"{path}.cone_static_friction", f"= {sync.cone_static_friction:g}: must be at least "
                         f"cone_friction = {sync.cone_friction:g} (static friction is never below dynamic)"))
    if sync.chamfer_pitch_diameter_mm <= sync.mean_cone_diameter_mm:
        problems.append((f"{path}.chamfer_pitch_diameter_mm", f"= {sync.chamfer_pitch_diameter_mm:g}: must be greater than "
                         f"mean_cone_diameter_mm = {sync.mean_cone_diameter_mm:g} (the blocking teeth sit outside the cone)"))
    half_pitch_mm = math.pi * sync.chamfer_pitch_diameter_mm / sync.dog_teeth / 2.0
    if sync.ring_play_mm >= half_pitch_mm:
        problems.append((f"{path}.ring_play_mm", f"= {sync.ring_play_mm:g}: must be less than half a tooth pitch at the chamfer "
                         f"circle, {half_pitch_mm:.3g} mm = pi chamfer_pitch_diameter_mm / dog_teeth / 2 (else the ring cannot block)"))
    if sync.dog_contact_mm <= sync.unblocked_position * 1000.0:
        problems.append((f"{path}.dog_contact_mm", (
            f"= {sync.dog_contact_mm:g}: must be greater than the sleeve position past the ring chamfers "
            f"({sync.unblocked_position * 1000.0:.3f} mm = cone_contact_mm + presync_travel_mm + ring_play_mm / tan(chamfer_angle))")))
    return problems


def _assign(node, keys, value, path):
    key, rest = keys[0], keys[1:]
    if isinstance(node, list):
        indices = range(len(node)) if key == "*" else [int(key)] if key.isdigit() and int(key) < len(node) else None
    elif isinstance(node, dict):
        indices = list(node) if key == "*" else [key] if (key in node or not rest) else None
    else:
        indices = None
    if indices is None:
        raise TransmissionError([(path, "names no field of the transmission file")])
    for index in indices:
        if rest:
            _assign(node[index], rest, value, path)
        else:
            current = node[index] if (isinstance(node, list) or index in node) else None
            # a whole number given as a float (a sweep's factor values) for an integer field
            whole = isinstance(value, float) and value.is_integer()
            node[index] = int(value) if whole and isinstance(current, int) and not isinstance(current, bool) else value


def _names_a_field(node, path: str) -> bool:
    """Whether ``path`` (``"gears.2.synchroniser.cone_friction"``) names a table, list item or value of ``node``.

    A table key may hold dots itself (the provenance table's keys): each key that starts the path is tried.
    """
    if isinstance(node, list):
        first, dot, rest = path.partition(".")
        if not (first.isdigit() and str(int(first)) == first and int(first) < len(node)):
            return False
        return not dot or _names_a_field(node[int(first)], rest)
    if not isinstance(node, dict):
        return False
    if path in node:
        return True
    first, dot, rest = path.partition(".")
    if dot and first in node and _names_a_field(node[first], rest):
        return True
    return any(path.startswith(key + ".") and _names_a_field(node[key], path[len(key) + 1:]) for key in node
               if isinstance(key, str) and "." in key)


def reference_transmission_path() -> Path:
    """Path of the bundled reference transmission file."""
    return Path(str(resources.files("dctsync") / "data" / "reference_transmission.toml"))


_REFERENCE = None


def reference_transmission() -> Transmission:
    """The bundled reference transmission: the paper's six gears (Tables 1–3) and assumed geometry."""
    global _REFERENCE
    if _REFERENCE is None:
        _REFERENCE = Transmission.from_toml(reference_transmission_path())
    return _REFERENCE
