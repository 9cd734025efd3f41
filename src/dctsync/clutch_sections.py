"""The sections of a transmission file that describe a wet clutch pack: :class:`Clutch` with its
:class:`CoolingStrategy` (the oil it gets, open and slipping, against temperature) and its :class:`Grooves`.

The drag of the open pack is :mod:`dctsync.drag.clutch`'s; these sections hold its geometry and supply and
refuse what the model cannot use (a clearance too large for the band, a groove pattern without its
dimensions, an unusable cooling table).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator
from pydantic_core import PydanticCustomError

from dctsync._config import ASSUMED, quantity
from dctsync.sections import _Section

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
