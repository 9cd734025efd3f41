"""The sections of a transmission file, each a strict, frozen pydantic model, and the base they share.

:class:`~dctsync.transmission.Transmission` holds them: the fluid (:class:`FluidTable`) and the gear mist
(:class:`GearMedium`); the gear train: :class:`OutputShaft`, :class:`Gear` with its :class:`Synchroniser`,
:class:`Bearing` and the input shafts' annulus (:class:`ConcentricShafts`); and what drives and bounds a shift:
the :class:`Actuator`, the :class:`Engine`'s speed range and the :class:`Vehicle`'s tyres. The clutch packs'
sections are :mod:`dctsync.clutch_sections`'. Each field carries its unit in its name and its plausible range
with the source of that range (:func:`dctsync._config.quantity`); the properties the physics reads convert to
SI once, here. A bearing sits between two parts: ``housing``, ``engine`` (the clutch drum), ``input_odd``,
``input_even``, each output shaft by its name, and ``idler_<gear>``.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator
from pydantic_core import PydanticUndefined

from dctsync._config import ASSUMED, NAME_CHARS, checked_value, quantity
from dctsync.drag.bearing import harris_coefficients
from dctsync.drag.harris_tables import BEARING_TYPES, LUBRICATION_METHODS
from dctsync.fluid import Fluid, PAPER_TABLE_1, REFERENCE_RANGE_C
from dctsync.cone_friction import FRICTION_LAWS, MAX_TABLE_SPEEDS, MAX_TABLE_TEMPERATURES
from dctsync.thermal import CONE_MATERIALS

ConeMaterialName = Literal[CONE_MATERIALS]
BearingType = Literal[BEARING_TYPES]
Lubrication = Literal[LUBRICATION_METHODS]


class _Section(BaseModel):
    # strict: a boolean or a quoted number is refused rather than silently converted (true would
    # otherwise be a 1 N force or one cone)
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    @field_validator("*", mode="after")
    @classmethod
    def _plausible(cls, value, info):
        """Every number finite and inside its field's plausible range; no control characters in text."""
        return checked_value(cls.__pydantic_fields__[info.field_name], value)  # (model_fields: a slower descriptor)


def _name_field(default=PydanticUndefined, what="Name"):
    return Field(default, min_length=1, max_length=NAME_CHARS, description=f"{what} (1-200 printable characters).")


# ----------------------------------------------------------------------------- components

# Ranges are plausibility bounds for passenger-car and light-truck wet DCTs with generous margins
# around the published ranges they name; "plausibility, assumed" where none is published.
_NAUNHEIMER = "Naunheimer et al., Automotive Transmissions: car range {}, with margin"
_LECHNER = "Lechner & Naunheimer, Automotive Transmissions: {}, with margin"


def _fluid_values(low, high, unit, what, source, default, row="at each temperature_c"):
    return Field(default=list(default), min_length=3, title=f"{what} [{unit}]",
                 description=f"{what} {row} [{unit}]; each plausible [{low:g}, {high:g}] {unit} ({source}).",
                 json_schema_extra={"unit": unit, "plausible_range": [low, high], "range_source": source,
                                    "items": {"type": "number", "minimum": low, "maximum": high}})


class FluidTable(_Section):
    """Properties of the transmission fluid at three or more temperatures (default: paper Table 1)."""

    name: str = _name_field("ATF (Kemp & Linden, paper Table 1)", "Name of the fluid")
    temperature_c: list[float] = _fluid_values(-60.0, 250.0, "°C", "Temperature of each row", ASSUMED, PAPER_TABLE_1["temperature_c"],
                                               row="of the table, rising from row to row")
    density_kg_m3: list[float] = _fluid_values(600.0, 1200.0, "kg/m³", "Density", "ATF 820-900 kg/m³ (paper Table 1), with margin",
                                               PAPER_TABLE_1["density_kg_m3"])
    dynamic_viscosity_pa_s: list[float] = _fluid_values(1e-4, 50.0, "Pa s", "Dynamic viscosity",
                                                        "ATF 0.002 Pa s hot to about 20 Pa s at -40 °C (Brookfield limits), with margin",
                                                        PAPER_TABLE_1["dynamic_viscosity_pa_s"])
    surface_tension_n_m: list[float] = _fluid_values(0.01, 0.1, "N/m", "Surface tension", "oils 0.02-0.04 N/m (paper Table 1), with margin",
                                                     PAPER_TABLE_1["surface_tension_n_m"])
    valid_range_c: tuple[float, float] = Field(default=REFERENCE_RANGE_C, strict=False, title="Validity range [°C]",
                                               description="Temperatures [°C] (low, high) the table may be used between; each plausible "
                                                           "[-60, 250] °C (plausibility, assumed).",
                                               json_schema_extra={"unit": "°C", "plausible_range": [-60.0, 250.0],
                                                                  "range_source": ASSUMED})

    def build(self) -> Fluid:
        """The :class:`~dctsync.fluid.Fluid` of this table, fitted once per distinct table (a design study's
        transmission variants share their oil; a Fluid is immutable but for its memo of properties)."""
        key = (tuple(self.temperature_c), tuple(self.density_kg_m3), tuple(self.dynamic_viscosity_pa_s),
               tuple(self.surface_tension_n_m), tuple(self.valid_range_c), self.name)
        fluid = _FLUIDS.get(key)
        if fluid is None:
            fluid = Fluid(self.temperature_c, self.density_kg_m3, self.dynamic_viscosity_pa_s,
                          self.surface_tension_n_m, valid_range_c=self.valid_range_c, name=self.name)
            if len(_FLUIDS) >= _FLUIDS_KEPT:
                _FLUIDS.clear()
            _FLUIDS[key] = fluid
        return fluid


#: Fluids built from tables, by table (:meth:`FluidTable.build`).
_FLUIDS: dict = {}
_FLUIDS_KEPT = 64


class GearMedium(_Section):
    """The air–oil mist around the gears (spray lubrication), which sets gear windage.

    Density is the volume-weighted mean of oil and air; viscosity is air's raised by Einstein's
    dilute-suspension factor ``1 + 2.5 phi`` (droplets do not shear like a continuous oil film).
    ``windage_tooth_coefficient`` is Diab's empirical xi of the tooth term (eq 8). The same mist
    fills the collapsed region of an open clutch's gaps in the ``corrected`` clutch model.
    """

    oil_volume_fraction: float = quantity(0.0, 0.2, "", "Oil volume fraction of the mist",
                                          "spray-lubricated gearboxes 1-5 %, with margin; dilute-suspension limit")
    windage_tooth_coefficient: float = quantity(0.0, 100.0, "", "Diab's tooth windage coefficient xi (eq 8)",
                                                "no published value; plausibility, assumed", default=1.0)
    air_density_kg_m3: float = quantity(0.5, 2.0, "kg/m³", "Air density", "air at 1 bar from -40 to 150 °C: 0.83-1.52 kg/m³, with margin",
                                        default=1.2)
    air_dynamic_viscosity_pa_s: float = quantity(1e-5, 3e-5, "Pa s", "Air dynamic viscosity",
                                                 "air from -40 to 150 °C: 1.5e-5 to 2.4e-5 Pa s, with margin", default=1.8e-5)

    @property
    def dynamic_viscosity(self):
        """Dynamic viscosity of the mist [Pa s] (independent of the oil's temperature)."""
        return self.air_dynamic_viscosity_pa_s * (1.0 + 2.5 * self.oil_volume_fraction)

    def properties(self, oil_density):
        """Density [kg/m³] and kinematic viscosity [m²/s] of the mist."""
        phi = self.oil_volume_fraction
        density = phi * oil_density + (1.0 - phi) * self.air_density_kg_m3
        return density, self.dynamic_viscosity / density


class OutputShaft(_Section):
    name: str = _name_field(what="Name of the output shaft, used in gears.*.output_shaft and bearings.*.between")
    final_drive_ratio: float = quantity(1.0, 10.0, "", "Final drive ratio of this output shaft",
                                        _NAUNHEIMER.format("2.5-5"))


class Synchroniser(_Section):
    """Cone synchroniser of one gear (paper Table 3 and the geometry it omits).

    Sleeve stations are axial positions from neutral: the cone is loaded from
    ``cone_contact_mm`` (the paper's X_s >= 2 mm, eq 20), the sleeve meets the ring chamfers
    ``presync_travel_mm`` further, its tooth tips reach the apexes of the dog-tooth chamfers
    at ``dog_contact_mm``, and is fully engaged ``engagement_travel_mm`` past the point where its
    teeth line up with the gaps.
    """

    n_cones: int = quantity(1, 4, "", "Number of cones (friction surfaces)", "single, double and triple cones; plausibility, assumed")
    mean_cone_diameter_mm: float = quantity(20.0, 250.0, "mm", "Mean cone diameter", "paper Table 3: 95 mm; plausibility, assumed")
    cone_angle_deg: float = quantity(3.0, 20.0, "deg", "Cone half angle",
                                     _LECHNER.format("6-8 deg, above the self-locking angle of the cone friction"))
    cone_friction: float = quantity(0.0, 0.5, "", "Dynamic cone friction coefficient",
                                    _LECHNER.format("brass 0.08-0.12, carbon 0.1-0.15"), low_open=True)
    cone_static_friction: float = quantity(0.0, 0.5, "", "Static cone friction coefficient (at least the dynamic one)",
                                           _LECHNER.format("1.1-1.3 x dynamic"), low_open=True)
    cone_film_gap_mm: float = quantity(0.005, 2.0, "mm", "Normal oil-film gap of the unloaded cone in neutral", ASSUMED)
    cone_half_generatrix_mm: float = quantity(1.0, 30.0, "mm", "Half the cone's friction width along its generatrix",
                                              "cone widths 6-12 mm for 95 mm cones, with margin")
    chamfer_pitch_diameter_mm: float = quantity(20.0, 300.0, "mm", "Pitch diameter of the blocking-ring chamfers",
                                                "paper Table 3: 120 mm; plausibility, assumed")
    chamfer_angle_deg: float = quantity(10.0, 80.0, "deg", "Blocking chamfer angle from the axis",
                                        "paper Table 3: 35 and 55 deg; plausibility, assumed")
    chamfer_friction: float = quantity(0.0, 0.5, "", "Blocking chamfer friction coefficient", "paper Table 3: 0.1, with margin")
    ring_play_mm: float = quantity(0.05, 10.0, "mm", "Tangential ring play at the chamfer pitch circle", ASSUMED)
    dog_pitch_diameter_mm: float = quantity(20.0, 300.0, "mm", "Pitch diameter of the dog teeth", ASSUMED)
    dog_teeth: int = quantity(6, 200, "", "Number of dog teeth", "30-45 for 120 mm sleeves, with margin")
    dog_chamfer_angle_deg: float = quantity(10.0, 80.0, "deg", "Dog-tooth chamfer angle from the axis", "50-65 deg typical, with margin")
    dog_chamfer_friction: float = quantity(0.0, 0.5, "", "Dog-tooth chamfer friction coefficient", ASSUMED)
    dog_window_fraction: float = quantity(0.0, 0.9, "", "Fraction of the tooth pitch a sleeve tooth passes without touching a chamfer",
                                          ASSUMED)
    # Dog-tooth contact (docs/engine.md, "Compliant dog-tooth contact"): rigid and plastic, or a spring-damper.
    dog_contact: Literal["rigid", "compliant"] = Field("rigid", description=(
        "Contact of the sleeve teeth on the dog chamfers: rigid (plastic impacts, the default) or compliant (a "
        "spring-damper of dog_contact_stiffness_n_um and dog_contact_restitution: force peak, bounces, speed kick)."))
    dog_contact_stiffness_n_um: float | None = quantity(
        1.0, 1.0e5, "N/µm", "Normal stiffness of the compliant dog-chamfer contact, all teeth together (derived "
        "from the teeth when omitted: 14 N/(mm µm) x dog_contact_height_mm x dog_teeth)",
        "ISO 6336-1 single tooth-pair stiffness 14 N/(mm um) over 0.5-20 mm and 6-200 teeth, with margin",
        default=None)
    dog_contact_height_mm: float = quantity(0.2, 20.0, "mm", "Radial height of the line contact of a sleeve tooth "
                                            "on a dog chamfer", ASSUMED, default=2.0)
    dog_contact_restitution: float = quantity(0.0, 1.0, "", "Coefficient of restitution of the compliant "
                                              "dog-chamfer contact (1 elastic, 0 critically damped)",
                                              "a fraction; 0.5 assumed for oiled steel teeth", default=0.5)
    # Ring-chamfer contact (docs/engine.md, "Compliant ring-chamfer contact"): the sleeve's arrival on the blocked ring.
    ring_contact: Literal["rigid", "compliant"] = Field("rigid", description=(
        "Contact of the sleeve teeth on the blocking ring's chamfers at speed matching's start: rigid (a plastic stop, "
        "the default) or compliant (a spring-damper of ring_contact_stiffness_n_um and ring_contact_restitution: the "
        "first force peak, bounces; the cone is pressed by the contact force until it settles)."))
    ring_contact_stiffness_n_um: float | None = quantity(
        10.0, 1.0e5, "N/µm", "Normal stiffness of the compliant ring-chamfer contact, all teeth together (derived "
        "from the teeth when omitted: 14 N/(mm µm) x dog_contact_height_mm x dog_teeth)",
        "ISO 6336-1 single tooth-pair stiffness 14 N/(mm um) over 0.5-20 mm and 6-200 teeth, with margin; at least "
        "10 N/um: softer, the sleeve's penetration under a few kN nears the chamfer's depth (about 1.4 mm on the reference)",
        default=None)
    ring_contact_restitution: float = quantity(0.0, 1.0, "", "Coefficient of restitution of the compliant "
                                               "ring-chamfer contact (1 elastic, 0 critically damped)",
                                               "a fraction; 0.5 assumed for oiled steel on brass", default=0.5)
    clash_slip_rpm: float = quantity(1.0, 5000.0, "rpm", "Slip at dog-tooth contact above which the teeth clash", ASSUMED)
    cone_contact_mm: float = quantity(0.1, 20.0, "mm", "Sleeve travel from neutral to cone contact",
                                      "paper eq 20: 2 mm; plausibility, assumed")
    presync_travel_mm: float = quantity(0.01, 10.0, "mm", "Sleeve travel from cone contact to the ring chamfers",
                                        "strut detent travel 0.2-0.5 mm, with margin")
    dog_contact_mm: float = quantity(0.5, 50.0, "mm", "Sleeve travel from neutral to the dog-chamfer apexes", ASSUMED)
    engagement_travel_mm: float = quantity(0.5, 30.0, "mm", "Tooth overlap from alignment to full engagement", ASSUMED)
    # Thermal load (dctsync.thermal, docs/thermal.md): material limits and heat capacity of the rings.
    cone_material: ConeMaterialName = Field("brass", description=(
        "Friction material of the rings (data/cone_materials.toml): brass, steel_molybdenum, carbon or sintered; "
        "sets the permissible specific friction work and power and the thermal properties."))
    # Cone friction law (dctsync.cone_friction, docs/cone-friction.md).
    cone_friction_law: Literal[FRICTION_LAWS] = Field("constant", description=(
        "Cone friction law: constant (cone_friction, cone_static_friction), material (the Stribeck-type law of "
        "cone_material over sliding speed, oil temperature and contact pressure) or table (cone_friction_table)."))
    cone_friction_table_sliding_speeds_m_s: list[float] = Field(
        default=[], max_length=MAX_TABLE_SPEEDS, title="Sliding speeds of the cone friction table [m/s]",
        description=f"Sliding speeds at the mean cone radius [m/s] of the table law, strictly increasing from 0; 2 to "
                    f"{MAX_TABLE_SPEEDS} points; each plausible [0, 50] m/s (plausibility, assumed).",
        json_schema_extra={"unit": "m/s", "plausible_range": [0.0, 50.0], "range_source": ASSUMED})
    cone_friction_table_temperatures_c: list[float] = Field(
        default=[], max_length=MAX_TABLE_TEMPERATURES, title="Oil temperatures of the cone friction table [°C]",
        description=f"Oil temperatures [°C] of the table's rows, strictly increasing; none (one row for every "
                    f"temperature) to {MAX_TABLE_TEMPERATURES}; each plausible [-60, 250] °C (plausibility, assumed).",
        json_schema_extra={"unit": "°C", "plausible_range": [-60.0, 250.0], "range_source": ASSUMED})
    cone_friction_table: list[list[float]] = Field(
        default=[], max_length=MAX_TABLE_TEMPERATURES, title="Cone friction table [-]",
        description="Dynamic cone friction coefficient at each sliding speed, one row per table temperature (one row "
                    "when there are none); linear between the points, held beyond the ends; each plausible (0, 0.5] "
                    "(the range of cone_friction). The static value is cone_static_friction.",
        json_schema_extra={"unit": "1", "plausible_range": [0.0, 0.5], "exclusiveMinimum": 0.0,
                           "range_source": _LECHNER.format("brass 0.08-0.12, carbon 0.1-0.15")})
    ring_radial_thickness_mm: float = quantity(1.0, 10.0, "mm", "Radial thickness of a ring under its cone, for the derived ring mass",
                                               "car synchroniser rings 2.5-5 mm, with margin; assumed", default=3.5)
    ring_mass_kg: float | None = quantity(0.005, 5.0, "kg", "Mass of the rings on the ring side of all cones (derived from "
                                          "the geometry when omitted)", "car rings 0.03-0.3 kg each, with margin", default=None)
    ring_heat_fraction: float | None = quantity(0.0, 1.0, "", "Share of the friction heat entering the rings (Blok's "
                                                "effusivity partition when omitted)", "a fraction", default=None,
                                                low_open=True, high_open=True)

    def friction_law_problems(self, path: str) -> list[tuple[str, str]]:
        """What makes the cone friction table unusable though each number is plausible alone."""
        speeds, temperatures, rows = (self.cone_friction_table_sliding_speeds_m_s, self.cone_friction_table_temperatures_c,
                                      self.cone_friction_table)
        if self.cone_friction_law != "table" and not speeds and not temperatures and not rows:
            return []
        problems = []
        if self.cone_friction_law != "table":
            return [(f"{path}.cone_friction_law", f"= {self.cone_friction_law!r}: must be 'table' when a "
                     "cone_friction_table is given (or leave the table out)")]
        if not 2 <= len(speeds) <= MAX_TABLE_SPEEDS:
            problems.append((f"{path}.cone_friction_table_sliding_speeds_m_s", f"has {len(speeds)} points: a table "
                             f"friction law needs 2 to {MAX_TABLE_SPEEDS}"))
        if speeds and speeds[0] != 0.0:
            problems.append((f"{path}.cone_friction_table_sliding_speeds_m_s.0", f"= {speeds[0]:g}: must be 0 (the "
                             "table starts at standstill)"))
        for name, values in (("cone_friction_table_sliding_speeds_m_s", speeds),
                             ("cone_friction_table_temperatures_c", temperatures)):
            for index in range(1, len(values)):
                if not values[index] > values[index - 1]:
                    problems.append((f"{path}.{name}.{index}", f"= {values[index]:g}: must be greater than the value "
                                     f"before it ({values[index - 1]:g}); the points increase strictly"))
                    break
        n_rows = max(len(temperatures), 1)
        if len(rows) != n_rows:
            problems.append((f"{path}.cone_friction_table", f"has {len(rows)} rows: must have one per "
                             f"cone_friction_table_temperatures_c ({n_rows})"))
        for r, row in enumerate(rows):
            if len(row) != len(speeds):
                problems.append((f"{path}.cone_friction_table.{r}", f"has {len(row)} values: must have one per "
                                 f"cone_friction_table_sliding_speeds_m_s ({len(speeds)})"))
                continue
            for k, value in enumerate(row):
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < value <= 0.5:
                    problems.append((f"{path}.cone_friction_table.{r}.{k}", f"= {value!r}: must be a number greater "
                                     "than 0 and at most 0.5"))
                    break
            else:
                if row and row[0] > self.cone_static_friction:  # the hold at synchronism is the static value
                    problems.append((f"{path}.cone_friction_table.{r}.0", f"= {row[0]:g}: must be at most "
                                     f"cone_static_friction = {self.cone_static_friction:g} (static friction holds at "
                                     "least what sliding does at standstill)"))
        return problems

    @property
    def mean_cone_radius(self):
        return self.mean_cone_diameter_mm / 2000.0

    @property
    def chamfer_radius(self):
        return self.chamfer_pitch_diameter_mm / 2000.0

    @property
    def dog_radius(self):
        return self.dog_pitch_diameter_mm / 2000.0

    @property
    def ring_play_angle(self):
        """Ring rotation from neutral to its blocking position [rad]."""
        return self.ring_play_mm / 1000.0 / self.chamfer_radius

    @property
    def chamfer_contact(self):
        """Sleeve position where its chamfers meet the ring's [m]."""
        return (self.cone_contact_mm + self.presync_travel_mm) / 1000.0

    @property
    def unblocked_position(self):
        """Sleeve position once past the ring chamfers [m]."""
        return self.chamfer_contact + (self.ring_play_mm / 1000.0) / math.tan(math.radians(self.chamfer_angle_deg))

    @property
    def cone_area_mm2(self):
        """Friction area of all cones: n * pi * d_m * (2 L) [mm²]."""
        return self.n_cones * math.pi * self.mean_cone_diameter_mm * 2.0 * self.cone_half_generatrix_mm


class Gear(_Section):
    """One forward gear: a pinion on an input shaft meshing with an idler on an output shaft.

    ``ratio`` (pinion speed over idler speed, the wheel's teeth over the pinion's; paper Table 2)
    sets the kinematics; the tooth counts
    and module set the geometry of windage and tooth friction, and must agree with the ratio
    within 5 %.
    """

    number: int = quantity(1, 12, "", "Gear number", "forward gears of a DCT; plausibility, assumed")
    ratio: float = quantity(0.2, 10.0, "", "Gear ratio, pinion speed over idler speed; wheel_teeth / pinion_teeth must agree with "
                            "it within 5 %", "paper Table 2: 0.92-3.45; car and light-truck "
                            "gears 0.5-6 (Naunheimer et al.), with margin")
    reflected_inertia_kgm2: float = quantity(1e-5, 1.0, "kg m²", "Inertia of the target side reflected to the synchroniser",
                                             "paper Table 2: 0.0072-0.0714 kg m²; plausibility, assumed")
    input_shaft: Literal["input_odd", "input_even"] = Field(description="Input shaft carrying the pinion: input_odd (inner) or input_even (hollow).")
    output_shaft: str = Field(min_length=1, max_length=NAME_CHARS, description="Name of the output shaft carrying the idler (one of output_shafts.*.name).")
    pinion_teeth: int = quantity(6, 200, "", "Pinion tooth count (wheel_teeth / pinion_teeth within 5 % of ratio)", ASSUMED)
    wheel_teeth: int = quantity(6, 300, "", "Wheel (idler) tooth count (wheel_teeth / pinion_teeth within 5 % of ratio)", ASSUMED)
    normal_module_mm: float = quantity(0.5, 10.0, "mm", "Normal module", _NAUNHEIMER.format("1.75-3 mm"))
    helix_angle_deg: float = quantity(0.0, 45.0, "deg", "Helix angle", _NAUNHEIMER.format("20-35 deg"), high_open=True)
    pressure_angle_deg: float = quantity(10.0, 35.0, "deg", "Normal pressure angle", "ISO 53: 20 deg; 14.5-30 deg in use, with margin")
    face_width_mm: float = quantity(3.0, 100.0, "mm", "Face width", "car DCT range 12-25 mm, with margin")
    pinion_addendum_coefficient: float = quantity(-1.0, 1.0, "", "Pinion addendum modification (tip above the pitch circle)",
                                                  "tip radius above the pitch radius needs more than -1; shifts -0.5 to 0.8 in use",
                                                  low_open=True)
    wheel_addendum_coefficient: float = quantity(-1.0, 1.0, "", "Wheel addendum modification (tip above the pitch circle)",
                                                 "tip radius above the pitch radius needs more than -1; shifts -0.5 to 0.8 in use",
                                                 low_open=True)
    synchroniser: Synchroniser = Field(description="The cone synchroniser that locks this gear's idler to its output shaft.")

    def _pitch_radius(self, teeth):
        return teeth * self.normal_module_mm / (2000.0 * math.cos(math.radians(self.helix_angle_deg)))

    @property
    def pinion_pitch_radius(self):
        return self._pitch_radius(self.pinion_teeth)

    @property
    def wheel_pitch_radius(self):
        return self._pitch_radius(self.wheel_teeth)

    @property
    def pinion_tip_radius(self):
        return self.pinion_pitch_radius + self.normal_module_mm / 1000.0 * (1.0 + self.pinion_addendum_coefficient)

    @property
    def wheel_tip_radius(self):
        return self.wheel_pitch_radius + self.normal_module_mm / 1000.0 * (1.0 + self.wheel_addendum_coefficient)

    @property
    def transverse_pressure_angle(self):
        return math.atan(math.tan(math.radians(self.pressure_angle_deg)) / math.cos(math.radians(self.helix_angle_deg)))


class Bearing(_Section):
    """A rolling bearing between two parts (its speed is their relative speed)."""

    name: str = _name_field(what="Name of the bearing")
    type: BearingType = Field(description="Bearing type, a row of Harris (2001) Table 14.1.")
    lubrication: Lubrication = Field(description="Method of lubrication, a column of Harris (2001) Table 14.1 "
                                                 "(oil_jet: oil bath with vertical shaft, or oil jet).")
    pitch_diameter_mm: float = quantity(5.0, 300.0, "mm", "Pitch diameter d_m", "car transmission bearings 15-150 mm, with margin")
    load_n: float = quantity(0.0, 1e5, "N", "Load F_beta on which Harris's f1 acts", ASSUMED, default=0.0)
    static_load_ratio: float | None = quantity(0.0, 1.0, "", "Static load over basic static rating F_s/C_s (ball bearings)",
                                               "Harris Table 14.2: a ratio up to 1", default=None, low_open=True)
    between: tuple[str, str] = Field(strict=False, description="The two parts the bearing sits between (see the module docstring).")

    @property
    def coefficients(self) -> tuple[float, float]:
        """Harris's (f0, f1) for this bearing's type and lubrication."""
        return harris_coefficients(self.type, self.lubrication, self.static_load_ratio)


class ConcentricShafts(_Section):
    """The oil annulus between the inner and the hollow input shaft."""

    inner_radius_mm: float = quantity(2.0, 100.0, "mm", "Radius of the inner (solid) input shaft", "car DCT inner shafts 12-25 mm, with margin")
    outer_radius_mm: float = quantity(2.0, 100.0, "mm", "Bore radius of the hollow input shaft", "car DCT bores 15-30 mm, with margin")
    length_mm: float = quantity(10.0, 1000.0, "mm", "Wetted length of the annulus", ASSUMED)


#: Force laws of the actuator (docs/actuator.md); their codes in the engine's parameter vector.
FORCE_PROFILES = ("constant", "ramp", "first_order", "table")
#: Most points of a force table (the engine keeps them in its flat parameter vector).
MAX_FORCE_TABLE_POINTS = 16
_PRESSURE_BUILD_UP = "hydraulic shift actuators build pressure in a few to about 50 ms; plausibility, assumed"


class Actuator(_Section):
    """Hydraulic sleeve actuator: its force on the sleeve against time (docs/actuator.md).

    ``sleeve_force_n`` is the force the actuator settles at; ``force_profile`` says how it gets
    there from the start of the shift: ``constant`` (at once, the paper's §2.3), ``ramp`` (linear over
    ``rise_time_s`` after ``dead_time_s``), ``first_order`` (``1 - exp(-(t - dead_time_s) /
    time_constant_s)``, a pressure build-up) or ``table`` (linear between ``force_table_times_s`` and
    ``force_table_fractions`` of ``sleeve_force_n``, held before the first and after the last point).
    """

    sleeve_force_n: float = quantity(10.0, 20000.0, "N", "Actuator force on the sleeve", "hydraulic DCT actuators 300-1500 N, with margin")
    sleeve_mass_kg: float = quantity(0.05, 5.0, "kg", "Mass of sleeve, fork and piston", ASSUMED)
    sleeve_damping_n_s_m: float = quantity(0.0, 10000.0, "N s/m", "Viscous damping of the sleeve's motion", ASSUMED)
    force_profile: Literal[FORCE_PROFILES] = Field("constant", description=(
        "Force law: constant, ramp, first_order or table (docs/actuator.md)."))
    dead_time_s: float = quantity(0.0, 0.1, "s", "Delay before the force starts to build (ramp, first_order)",
                                  "solenoid-valve and line delays of a few ms; plausibility, assumed", default=0.0)
    rise_time_s: float = quantity(0.0, 0.2, "s", "Time of the ramp from zero to sleeve_force_n", _PRESSURE_BUILD_UP, default=0.005)
    time_constant_s: float = quantity(1e-4, 0.2, "s", "Time constant of the first-order pressure build-up", _PRESSURE_BUILD_UP,
                                      default=0.005)
    force_table_times_s: list[float] = Field(
        default=[], max_length=MAX_FORCE_TABLE_POINTS, title="Times of the force table [s]",
        description=f"Times of the force table [s], strictly increasing from 0; 2 to {MAX_FORCE_TABLE_POINTS} points; "
                    "each plausible [0, 1] s (plausibility, assumed).",
        json_schema_extra={"unit": "s", "plausible_range": [0.0, 1.0], "range_source": ASSUMED})
    force_table_fractions: list[float] = Field(
        default=[], max_length=MAX_FORCE_TABLE_POINTS, title="Forces of the force table [-]",
        description="Force at each table time as a fraction of sleeve_force_n; each plausible [0, 1.5] "
                    "(a pressure overshoot of up to 50 %; plausibility, assumed).",
        json_schema_extra={"unit": "1", "plausible_range": [0.0, 1.5], "range_source": ASSUMED})

    def force_problems(self, path: str = "actuator") -> list[tuple[str, str]]:
        """What makes the force table unusable though each number is plausible alone."""
        times, fractions = self.force_table_times_s, self.force_table_fractions
        if self.force_profile != "table" and not times and not fractions:
            return []
        problems = []
        if len(times) != len(fractions):
            problems.append((f"{path}.force_table_fractions", f"has {len(fractions)} points: must have as many as "
                             f"force_table_times_s ({len(times)})"))
        if self.force_profile == "table" and len(times) < 2:
            problems.append((f"{path}.force_table_times_s", f"has {len(times)} points: a table force law needs 2 to "
                             f"{MAX_FORCE_TABLE_POINTS}"))
        if times and times[0] != 0.0:
            problems.append((f"{path}.force_table_times_s.0", f"= {times[0]:g}: must be 0 (the table starts with the shift)"))
        for index in range(1, len(times)):
            if not times[index] > times[index - 1]:
                problems.append((f"{path}.force_table_times_s.{index}", f"= {times[index]:g}: must be greater than the "
                                 f"time before it ({times[index - 1]:g} s); times increase strictly"))
                break
        if fractions and max(fractions) == 0.0:
            problems.append((f"{path}.force_table_fractions", "are all 0: the sleeve would never move"))
        return problems


class Engine(_Section):
    """The engine's speed range: a shift's operating point must keep the engine inside it.

    Before the shift the engine turns with the engaged gear's input shaft (its clutch closed), after
    it with the target gear's; below idle the engaged clutch would slip and the kinematics of the
    model (a closed engaged clutch) would not hold; above the maximum the engine cannot run.
    """

    idle_speed_rpm: float = quantity(300.0, 1500.0, "rpm", "Idle speed, the lowest engine speed of a shift",
                                     "car engines idle at 600-1000 rpm, with margin", default=600.0)
    max_speed_rpm: float = quantity(1500.0, 20000.0, "rpm", "Highest engine speed (rev limit)",
                                    "car petrol engines 6000-7500 rpm, diesels 4500-5500 rpm, electric machines up to "
                                    "about 20000 rpm", default=8000.0)


class Vehicle(_Section):
    """What turns a vehicle speed into the output shaft's speed: the tyre's rolling radius."""

    tyre_rolling_radius_mm: float = quantity(150.0, 600.0, "mm", "Dynamic rolling radius of the driven tyres",
                                             "car tyres 14-21 in: about 270-380 mm, with margin", default=310.0)
