"""A validated description of a six-speed wet dual clutch transmission (DCT).

The file format is TOML; its fields carry their unit in their name (``face_width_mm``,
``sleeve_force_n``). Everything downstream works in SI: the properties of these models that the
physics reads (``pitch_radius``, ``mean_cone_radius``...) convert once, here.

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
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError, PydanticUndefined

from dctsync import _validation as check
from dctsync._config import (
    ASSUMED,
    NAME_CHARS,
    ConfigError,
    checked_value,
    echo,
    pydantic_problems,
    quantity,
    range_text,
    read_toml,
)
from dctsync.drag.bearing import harris_coefficients
from dctsync.drag.harris_tables import BEARING_TYPES, LUBRICATION_METHODS
from dctsync.fluid import Fluid, PAPER_TABLE_1, REFERENCE_RANGE_C
from dctsync.thermal import CONE_MATERIALS

INPUT_SHAFTS = ("input_odd", "input_even")
ConeMaterialName = Literal[CONE_MATERIALS]
BearingType = Literal[BEARING_TYPES]
Lubrication = Literal[LUBRICATION_METHODS]
CLUTCH_OF_SHAFT = {"input_odd": "odd", "input_even": "even"}


class TransmissionError(ConfigError):
    """A transmission description (or a request against it) that cannot be used.

    ``problems`` lists ``(path, message)`` pairs; ``str()`` gives one line per problem.
    """


class _Section(BaseModel):
    # strict: a boolean or a quoted number is refused rather than silently converted (true would
    # otherwise be a 1 N force or one cone)
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    @field_validator("*", mode="after")
    @classmethod
    def _plausible(cls, value, info):
        """Every number finite and inside its field's plausible range; no control characters in text."""
        return checked_value(cls.model_fields[info.field_name], value)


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
        return Fluid(self.temperature_c, self.density_kg_m3, self.dynamic_viscosity_pa_s,
                     self.surface_tension_n_m, valid_range_c=self.valid_range_c, name=self.name)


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
    ring_radial_thickness_mm: float = quantity(1.0, 10.0, "mm", "Radial thickness of a ring under its cone, for the derived ring mass",
                                               "car synchroniser rings 2.5-5 mm, with margin; assumed", default=3.5)
    ring_mass_kg: float | None = quantity(0.005, 5.0, "kg", "Mass of the rings on the ring side of all cones (derived from "
                                          "the geometry when omitted)", "car rings 0.03-0.3 kg each, with margin", default=None)
    ring_heat_fraction: float | None = quantity(0.0, 1.0, "", "Share of the friction heat entering the rings (Blok's "
                                                "effusivity partition when omitted)", "a fraction", default=None,
                                                low_open=True, high_open=True)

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


#: Largest clearance of an open clutch gap as a fraction of the friction band's radial width
#: (outer - inner radius). Assumed: the open-clutch drag model shears a thin film (the lubrication
#: approximation, physics.md 5), which needs the gap small against the film's radial length; 1/20
#: keeps h/L at 5 % or less and still admits the schema's 0.6 mm effective gap of grooved plates on a
#: 12 mm band (the reference's bands are 20 and 22 mm, its gaps 0.15 mm: 0.7 % of the width).
MAX_CLEARANCE_PER_BAND_WIDTH = 1.0 / 20.0


#: Temperature laws of a cooling strategy (:class:`CoolingStrategy`).
COOLING_LAWS = ("constant", "viscous", "table")
#: Most points of a cooling strategy's temperature table.
MAX_COOLING_TABLE_POINTS = 16
_COOLING = ("production DCTs meter clutch cooling 'according to demand' (BorgWarner) and schedule it with clutch state "
            "and temperature (BorgWarner US 6,715,597); no flow in L/min could be consulted; plausibility, assumed")


class CoolingStrategy(_Section):
    """The oil a clutch pack gets: when open, and when engaged or slipping, against the oil temperature.

    ``open_flow_l_min`` is what an open pack (between slip events: the open clutch of a shift) gets and
    ``slipping_flow_l_min`` what an engaged or slipping pack gets for cooling, each at
    ``reference_temperature_c``; ``temperature_law`` scales both with the oil temperature: ``constant``
    (the same at every temperature), ``viscous`` (times mu(reference) / mu(T): oil metered through a fixed
    restriction at a regulated pressure flows laminar, as 1/viscosity) or ``table`` (times the factor of
    ``table_factors`` at ``table_temperatures_c``, linear between the points, held beyond them).
    """

    open_flow_l_min: float = quantity(0.0, 50.0, "L/min", "Supply to the open pack at the reference temperature", _COOLING)
    slipping_flow_l_min: float = quantity(0.0, 100.0, "L/min", "Cooling flow of the engaged or slipping pack at the "
                                          "reference temperature", _COOLING, default=8.0)
    temperature_law: Literal[COOLING_LAWS] = Field("viscous", description=(
        "How the flows change with the oil temperature: constant, viscous (as 1/viscosity) or table."))
    reference_temperature_c: float = quantity(-40.0, 150.0, "°C", "Oil temperature the flows are given at",
                                              "plausibility, assumed", default=40.0)
    table_temperatures_c: list[float] = Field(
        default=[], max_length=MAX_COOLING_TABLE_POINTS, title="Temperatures of the flow table [°C]",
        description=f"Oil temperatures of the table law [°C], strictly increasing; 2 to {MAX_COOLING_TABLE_POINTS} "
                    "points; each plausible [-60, 250] °C (plausibility, assumed).",
        json_schema_extra={"unit": "°C", "plausible_range": [-60.0, 250.0], "range_source": ASSUMED})
    table_factors: list[float] = Field(
        default=[], max_length=MAX_COOLING_TABLE_POINTS, title="Flow factors of the table [-]",
        description="Factor on both flows at each table temperature; each plausible [0, 10] (plausibility, assumed).",
        json_schema_extra={"unit": "1", "plausible_range": [0.0, 10.0], "range_source": ASSUMED})

    def flow_factor(self, temperature_c, fluid):
        """The law's factor on both flows at ``temperature_c`` [-] (``fluid`` a :class:`~dctsync.fluid.Fluid`);
        elementwise for an array of temperatures, each element what a scalar call gives."""
        if self.temperature_law == "constant":
            return 1.0
        if self.temperature_law == "viscous":
            return (fluid.properties(self.reference_temperature_c).dynamic_viscosity
                    / fluid.properties(temperature_c).dynamic_viscosity)
        return float(np.interp(temperature_c, self.table_temperatures_c, self.table_factors))

    def open_flow(self, temperature_c, fluid):
        """Flow to the open pack at ``temperature_c`` [L/min] (elementwise for an array)."""
        return self.open_flow_l_min * self.flow_factor(temperature_c, fluid)

    def slipping_flow(self, temperature_c, fluid):
        """Cooling flow of the engaged or slipping pack at ``temperature_c`` [L/min] (elementwise for an array)."""
        return self.slipping_flow_l_min * self.flow_factor(temperature_c, fluid)

    def table_problems(self, path: str) -> list[tuple[str, str]]:
        """What makes the table law unusable though each number is plausible alone."""
        times, factors = self.table_temperatures_c, self.table_factors
        if self.temperature_law != "table" and not times and not factors:
            return []
        problems = []
        if len(times) != len(factors):
            problems.append((f"{path}.table_factors", f"has {len(factors)} points: must have as many as "
                             f"table_temperatures_c ({len(times)})"))
        if self.temperature_law == "table" and len(times) < 2:
            problems.append((f"{path}.table_temperatures_c", f"has {len(times)} points: a table law needs 2 to "
                             f"{MAX_COOLING_TABLE_POINTS}"))
        for index in range(1, len(times)):
            if not times[index] > times[index - 1]:
                problems.append((f"{path}.table_temperatures_c.{index}", f"= {times[index]:g}: must be greater than "
                                 f"the temperature before it ({times[index - 1]:g} °C); temperatures increase strictly"))
                break
        return problems


class Grooves(_Section):
    """Grooves in the friction faces of a pack (:func:`dctsync.drag.clutch_groove_factors`).

    ``pattern`` is ``none`` (smooth plates), ``radial``, ``waffle`` (a square grid) or ``spiral``; the grooves
    are ``depth_mm`` deep below the lands and ``width_mm`` wide, ``count`` of them (radial, spiral) or on a
    ``pitch_mm`` grid (waffle). ``area_fraction`` (the share of the face they take) may be given instead of the
    count or pitch; otherwise it follows from them.
    """

    pattern: Literal["none", "radial", "waffle", "spiral"] = Field("none", description=(
        "Groove pattern of the friction faces: none (smooth), radial, waffle or spiral."))
    depth_mm: float = quantity(0.0, 2.0, "mm", "Depth of the grooves below the lands",
                               "paper linings 0.4-0.8 mm thick, grooves pressed into them; plausibility, assumed", default=0.0)
    width_mm: float = quantity(0.0, 10.0, "mm", "Width of one groove", "plausibility, assumed", default=0.0)
    count: int = quantity(0, 400, "", "Number of radial or spiral grooves per face", "plausibility, assumed", default=0)
    pitch_mm: float = quantity(0.0, 50.0, "mm", "Pitch of a waffle grid", "plausibility, assumed", default=0.0)
    spiral_angle_deg: float = quantity(0.0, 80.0, "deg", "Angle of spiral grooves from the radial direction",
                                       "plausibility, assumed", default=0.0)
    area_fraction: float | None = quantity(0.0, 0.8, "", "Share of the friction face taken by grooves",
                                           "plausibility, assumed: lands must carry the clamp load", default=None)

    def share(self, inner_radius_mm: float, outer_radius_mm: float) -> float:
        """Share of the friction face the grooves take [-]."""
        if self.pattern == "none":
            return 0.0
        if self.area_fraction is not None:
            return self.area_fraction
        if self.pattern == "waffle":
            ratio = self.width_mm / self.pitch_mm
            return 2.0 * ratio - ratio * ratio
        # N strips of width b across the band, over its area: N b / (pi (r_i + r_o)), longer by 1/cos for spirals
        spiral = 1.0 / math.cos(math.radians(self.spiral_angle_deg)) if self.pattern == "spiral" else 1.0
        return self.count * self.width_mm * spiral / (math.pi * (inner_radius_mm + outer_radius_mm))

    def factors(self, clearance_mm: float, inner_radius_mm: float, outer_radius_mm: float) -> tuple[float, float, float]:
        """``(pumping E, shear S, capacity H)`` of :func:`dctsync.drag.clutch_groove_factors` for this pack."""
        from dctsync.drag.clutch_grooves import clutch_groove_factors

        return clutch_groove_factors(self.pattern, clearance_mm / 1000.0, self.depth_mm / 1000.0,
                                     self.share(inner_radius_mm, outer_radius_mm), math.radians(self.spiral_angle_deg))

    def groove_problems(self, path: str, inner_radius_mm: float, outer_radius_mm: float) -> list[tuple[str, str]]:
        """A grooved pattern without the dimensions that define it, or grooves taking too much of the face."""
        if self.pattern == "none":
            return []
        problems = []
        if self.depth_mm <= 0.0:
            problems.append((f"{path}.depth_mm", f"= {self.depth_mm:g}: a {self.pattern} pattern needs grooves deeper than 0"))
        if self.area_fraction is None:
            needs = ("pitch_mm",) if self.pattern == "waffle" else ("count",)
            for name in ("width_mm", *needs):
                if getattr(self, name) <= 0:
                    problems.append((f"{path}.{name}", f"= {getattr(self, name):g}: a {self.pattern} pattern needs it "
                                     "greater than 0 (or give area_fraction)"))
            if self.pattern == "waffle" and 0 < self.pitch_mm <= self.width_mm:
                problems.append((f"{path}.pitch_mm", f"= {self.pitch_mm:g}: must be greater than width_mm = "
                                 f"{self.width_mm:g} (a grid needs lands between its grooves)"))
        if not problems:
            share = self.share(inner_radius_mm, outer_radius_mm)
            if not share <= 0.8:
                problems.append((path, f"the grooves take {share:.0%} of the friction face: at most 80 % "
                                 "(lands must carry the clamp load)"))
        return problems


#: Film models of an open pack: integrated in time by the engine, or held at its steady state.
FILM_MODELS = ("dynamic", "steady")


class Clutch(_Section):
    """One open wet multiplate clutch pack; its drag model follows ``model_variant`` (docs/models.md).

    ``cooling`` says how much oil the pack gets (:class:`CoolingStrategy`); the ``corrected`` model shares
    the open pack's flow among the ``n_interfaces`` wetted gaps, the ``paper`` variant shears one gap with
    all of it. ``grooves`` describes the friction faces (smooth by default; the ``corrected`` model only).
    ``film`` says whether the oil film of the open pack fills and drains in time (``dynamic``, a state of
    the engagement) or answers every change at once (``steady``, the limit of long times).
    ``clearance_mm`` is at most :data:`MAX_CLEARANCE_PER_BAND_WIDTH` of the band's radial width
    (``outer_radius_mm - inner_radius_mm``): a thicker film is outside the drag model's thin-film
    assumption. A file of an earlier version giving ``flow_rate_l_min`` loads as a ``constant`` strategy
    with that open flow.
    """

    inner_radius_mm: float = quantity(20.0, 250.0, "mm", "Inner radius of the friction ring", "car DCT clutches 60-100 mm, with margin")
    outer_radius_mm: float = quantity(20.0, 250.0, "mm", "Outer radius of the friction ring", "car DCT clutches 60-100 mm, with margin")
    clearance_mm: float = quantity(0.01, 2.0, "mm", "Clearance of one open gap",
                                   "0.1-0.2 mm common (physics.md 5); an effective gap of grooved plates up to about 0.6 mm, with margin")
    n_interfaces: int = quantity(1, 40, "", "Number of wetted friction interfaces", "car DCT packs 4-20 faces, with margin")
    contact_angle_deg: float = quantity(0.0, 90.0, "deg", "Contact angle of the ATF on the plates", "wetting fluid: below 90 deg",
                                        high_open=True)
    cooling: CoolingStrategy = Field(description="The oil the pack gets, open and slipping, against temperature.")
    grooves: Grooves = Field(Grooves(), description="Grooves of the friction faces (smooth by default).")
    film: Literal[FILM_MODELS] = Field("dynamic", description=(
        "The open pack's oil film: dynamic (fills and drains in time) or steady (answers at once)."))

    @model_validator(mode="before")
    @classmethod
    def _earlier_flow_field(cls, data):
        """``flow_rate_l_min`` (files before 0.2): a constant open flow; refused beside ``cooling``."""
        if isinstance(data, dict) and "flow_rate_l_min" in data:
            data = dict(data)
            flow = data.pop("flow_rate_l_min")
            if "cooling" in data:
                raise PydanticCustomError("flow_and_cooling", "give cooling.open_flow_l_min, not flow_rate_l_min beside "
                                          "cooling (flow_rate_l_min is the earlier name of a constant open flow)")
            data["cooling"] = {"open_flow_l_min": flow, "temperature_law": "constant"}
        return data

    def geometry_problems(self, path: str) -> list[tuple[str, str]]:
        """The radii out of order, a clearance too large for the friction band, unusable grooves or cooling table."""
        width = self.outer_radius_mm - self.inner_radius_mm
        if width <= 0.0:
            return [(f"{path}.outer_radius_mm", f"= {self.outer_radius_mm:g}: must be greater than inner_radius_mm = {self.inner_radius_mm:g}")]
        limit = MAX_CLEARANCE_PER_BAND_WIDTH * width
        if self.clearance_mm > limit:
            return [(f"{path}.clearance_mm", f"= {self.clearance_mm:g}: must be at most {limit:.3g} mm, 1/20 of the "
                     f"friction band's radial width (outer_radius_mm - inner_radius_mm = {width:g} mm; thin-film drag model)")]
        return (self.grooves.groove_problems(f"{path}.grooves", self.inner_radius_mm, self.outer_radius_mm)
                + self.cooling.table_problems(f"{path}.cooling"))

    def groove_factors(self) -> tuple[float, float, float]:
        """``(pumping E, shear S, capacity H)`` of the pack's grooves (1, 1, 1 for smooth plates)."""
        return self.grooves.factors(self.clearance_mm, self.inner_radius_mm, self.outer_radius_mm)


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


# ----------------------------------------------------------------------------- transmission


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
        if isinstance(data, dict) and isinstance(data.get("provenance"), dict):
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
        return transmission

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
        fields = _field_paths(self.to_dict())
        for key in self.provenance:
            if key not in fields:
                problems.append((f"provenance.{echo(key)[1:-1]}", "names no field of this file"))
        return problems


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
    problems = []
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


def _field_paths(data, prefix="") -> set[str]:
    paths = set()
    if isinstance(data, dict):
        for key, value in data.items():
            path = f"{prefix}{key}"
            paths.add(path)
            paths |= _field_paths(value, path + ".")
    elif isinstance(data, list):
        for index, value in enumerate(data):
            path = f"{prefix}{index}"
            paths.add(path)
            paths |= _field_paths(value, path + ".")
    return paths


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
