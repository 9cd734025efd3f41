"""Building the drag model of one case: which parts turn how fast, and every drag element between them.

:func:`build_drag_model` assembles the element table of a target gear, an engaged gear, a sleeve speed
and a temperature (:class:`ShiftDragModel`, with its folded table and kinks); :func:`part_kinematics` gives
each part's speed as ``k omega + c``. The component names (:data:`COMPONENTS`) and :data:`RPM` live here.
Conventions: :mod:`dctsync.reflection`.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from dctsync import _validation as check
from dctsync.drag.mesh import mesh_mechanical_advantage
from dctsync.drag.variant import PAPER, variant_code
from dctsync.drag.windage import (
    DEFAULT_CRITICAL_REYNOLDS,
    LAMINAR_FREE_DISC_COEFFICIENT,
    PAPER_LAMINAR_COEFFICIENT,
    PAPER_TURBULENT_COEFFICIENT,
    TURBULENT_FREE_DISC_COEFFICIENT,
    _windage_tooth_coefficient_kernel,
)
from dctsync.drag_table import (
    _PARAMETER_COLUMNS,
    ANNULUS,
    BEARING,
    BEARING_RAMP_SPEED,
    CLUTCH,
    CONE_FILM,
    MESH,
    WINDAGE,
    fold_drag_table,
)
from dctsync.kinks import (
    drag_kinks,
)
from dctsync.transmission import (
    CLUTCH_OF_SHAFT,
    INPUT_SHAFTS,
    Transmission,
    TransmissionError,
)

RPM = math.pi / 30.0  # rad/s per rpm




#: Drag components, in the order of every breakdown, table and plot.
COMPONENTS = (
    "open_clutch",
    "concentric_shafts",
    "intershaft_bearings",
    "support_bearings",
    "idler_bearings",
    "tooth_friction",
    "windage",
    "cone_films",
)


RELATIVE_COMPONENTS = ("open_clutch", "concentric_shafts", "intershaft_bearings")


ABSOLUTE_COMPONENTS = tuple(name for name in COMPONENTS if name not in RELATIVE_COMPONENTS)


COMPONENT_LABELS = {
    "open_clutch": "open clutch",
    "concentric_shafts": "concentric shafts",
    "intershaft_bearings": "inter-shaft bearings",
    "support_bearings": "support bearings",
    "idler_bearings": "idler bearings",
    "tooth_friction": "tooth friction",
    "windage": "windage",
    "cone_films": "unloaded cone films",
}


@dataclass
class ShiftDragModel:
    """The element table of one (target, engaged, output speed, temperature) case, SI.

    Attributes hold the arrays the kernels read; ``names``, ``components`` and ``modes`` label the
    elements for breakdowns.
    """

    target_gear: int
    engaged_gear: int
    temperature_c: float
    sleeve_speed: float  # target's output shaft = sleeve [rad/s]
    engine_speed: float  # [rad/s]
    locked_speed: float  # target idler speed with zero clutch slip [rad/s]
    inertia: float  # reflected inertia of the target side [kg m²]
    target_ratio: float  # open shaft speed over target idler speed [-]
    kind: np.ndarray
    dk: np.ndarray
    dc: np.ndarray
    params: np.ndarray
    on_idler: np.ndarray
    target_cone: np.ndarray
    names: list[str] = field(default_factory=list)
    components: list[str] = field(default_factory=list)
    variant: str = "corrected"  # the transmission's model_variant the table was built for
    #: Each element's ``(part A, part B)`` (its ``dc`` is their offsets' difference, linear in the output
    #: speed: :func:`part_kinematics`); ``None`` for a row whose kinematics are fixed (the mesh).
    between: list = field(default_factory=list)
    #: The drag table the kernels read (:func:`fold_drag_table`), folded from the fields above.
    table: np.ndarray = field(init=False, repr=False, compare=False)

    #: Target speeds [rad/s] inside :meth:`equilibrium_bracket` where the drag's slope jumps (:func:`drag_kinks`).
    kinks: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        self._fold()

    def _fold(self):
        """Fold :attr:`table` and find :attr:`kinks` from the element table."""
        self.table = fold_drag_table(self.kind, self.dk, self.dc, np.ascontiguousarray(self.params, dtype=np.float64),
                                     self.on_idler, self.target_cone)
        self.kinks = drag_kinks(self.table, self.kind.shape[0], *self.equilibrium_bracket())

    @property
    def arrays(self):
        """The kernel arguments, in order (``params`` is the drag table)."""
        return self.kind, self.dk, self.dc, self.table, self.on_idler, self.target_cone

    def component_matrix(self) -> np.ndarray:
        """(n_components, n_elements) 0/1 matrix summing element torques into components."""
        matrix = np.zeros((len(COMPONENTS), len(self.names)))
        for e, component in enumerate(self.components):
            matrix[COMPONENTS.index(component), e] = 1.0
        return matrix

    def equilibrium_bracket(self) -> tuple[float, float]:
        """A speed interval certain to hold the free-wheeling speed if one exists [rad/s].

        Every element pulls the target side toward the speed where its own slip vanishes; the
        net drag is positive below the lowest of those speeds and negative above the highest.
        """
        known = self.__dict__.get("_bracket")  # (dk, dc, bracket): the speeds' arrays it was found from
        if known is not None and known[0] is self.dk and known[1] is self.dc:
            return known[2]
        low, high = equilibrium_brackets(self.dk, self.dc[None, :])
        self._bracket = (self.dk, self.dc, (float(low[0]), float(high[0])))
        return self._bracket[2]


def equilibrium_brackets(dk: np.ndarray, dc_rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`ShiftDragModel.equilibrium_bracket` of each row of ``dc_rows`` (one ``dk``) [rad/s]: a
    group of the sweeps' samples at once (their element tables differ only in ``dc``)."""
    moving = dk != 0.0
    zeros = -dc_rows[:, moving] / dk[moving]
    if not zeros.shape[1]:
        zeros = np.zeros((dc_rows.shape[0], 1))  # min(0, none) = max(0, none) = 0
    low = np.minimum(0.0, zeros.min(axis=1))
    high = np.maximum(0.0, zeros.max(axis=1))
    margin = 0.1 * (high - low) + 1.0
    return low - margin, high + margin


def part_kinematics(transmission: Transmission, target_gear: int, engaged_gear: int, output_speed: float):
    """``{part: (k, c)}``: each part turns at ``k * omega_target + c`` [rad/s].

    ``output_speed`` is the speed of the target gear's output shaft (the sleeve); the other output
    shaft follows through the final drives, and the engine through the engaged gear.
    """
    target = transmission.gear(target_gear, "target_gear")
    engaged = transmission.gear(engaged_gear, "engaged_gear")
    transmission.check_pair(target.number, engaged.number)
    final = transmission.final_drive
    differential = output_speed / final[target.output_shaft]
    shaft_speed = {name: differential * ratio for name, ratio in final.items()}
    engine = engaged.ratio * shaft_speed[engaged.output_shaft]
    open_shaft = target.input_shaft
    kinematics = {"housing": (0.0, 0.0), "engine": (0.0, engine)}
    for name, speed in shaft_speed.items():
        kinematics[name] = (0.0, speed)
    for shaft in INPUT_SHAFTS:
        kinematics[shaft] = (target.ratio, 0.0) if shaft == open_shaft else (0.0, engine)
    for gear in transmission.gears:
        if gear.input_shaft == open_shaft:
            kinematics[f"idler_{gear.number}"] = (target.ratio / gear.ratio, 0.0)
        else:
            kinematics[f"idler_{gear.number}"] = (0.0, engine / gear.ratio)
    return kinematics, engine, shaft_speed[target.output_shaft]


def _bearing_component(between, open_shaft):
    parts = set(between)
    if "engine" in parts or parts == set(INPUT_SHAFTS):
        return "intershaft_bearings"
    if any(part.startswith("idler_") for part in parts):
        return "idler_bearings"
    return "support_bearings"


def open_clutch_flow(transmission: Transmission, target_gear: int, temperature_c: float) -> float:
    """Flow to the open pack of ``target_gear``'s input shaft at ``temperature_c`` by its cooling strategy [L/min]."""
    clutch = transmission.clutches[CLUTCH_OF_SHAFT[transmission.gear(target_gear).input_shaft]]
    return clutch.cooling.open_flow(float(temperature_c), transmission.fluid_model)


def build_drag_model(transmission: Transmission, target_gear: int, engaged_gear: int, output_speed: float,
                     temperature_c: float, components=None, open_flow_l_min: float | None = None) -> ShiftDragModel:
    """Assemble the element table for one case.

    Parameters
    ----------
    transmission : Transmission
    target_gear, engaged_gear : int
        Gear being synchronised and gear whose clutch is engaged (on the other input shaft).
    output_speed : float
        Speed of the target gear's output shaft, which carries the sleeve [rad/s].
    temperature_c : float
        Oil temperature [°C], inside the fluid's validity range.
    components : iterable of str, optional
        Only these components (names of :data:`COMPONENTS`); all when omitted.
    open_flow_l_min : float, optional
        Flow to the open pack [L/min]; its cooling strategy's at ``temperature_c`` when omitted
        (:func:`open_clutch_flow`).
    """
    output_speed = check.one_number("output_speed", output_speed)
    temperature_c = transmission.check_temperature(temperature_c, one=True)
    return _build_drag_model(transmission, target_gear, engaged_gear, output_speed, temperature_c, components,
                             open_flow_l_min)


def _build_drag_model(transmission: Transmission, target_gear: int, engaged_gear: int, output_speed: float,
                      temperature_c: float, components=None, open_flow_l_min: float | None = None) -> ShiftDragModel:
    """:func:`build_drag_model` for callers that have checked ``output_speed`` and ``temperature_c`` where they
    entered (:func:`dctsync.shift.simulate_shift`, :func:`dctsync.reflection.drag_at_synchroniser`): both floats,
    the temperature inside the fluid's validity range. Each input is checked once."""
    selected = _components(components)
    kinematics, engine, sleeve = part_kinematics(transmission, target_gear, engaged_gear, output_speed)
    target = transmission.gear(target_gear)
    open_shaft = target.input_shaft
    fluid = _fluid_values(transmission, target_gear, temperature_c, open_flow_l_min)
    variant = variant_code(transmission.model_variant)
    face_constants = ((PAPER_LAMINAR_COEFFICIENT, PAPER_TURBULENT_COEFFICIENT) if variant == PAPER
                      else (LAMINAR_FREE_DISC_COEFFICIENT, TURBULENT_FREE_DISC_COEFFICIENT))
    rows, names, labels, idler_flags, target_flags, pairs = [], [], [], [], [], []

    def add(name, component, kind, between, params, on_idler=False, target_cone=False):
        (ka, ca), (kb, cb) = kinematics[between[0]], kinematics[between[1]]
        if ka - kb == 0.0 or component not in selected:
            return
        row = np.zeros(_PARAMETER_COLUMNS)
        row[: len(params)] = params
        rows.append((kind, ka - kb, ca - cb, row))
        names.append(name)
        labels.append(component)
        idler_flags.append(on_idler)
        target_flags.append(target_cone)
        pairs.append(tuple(between))

    target_idler = f"idler_{target.number}"
    clutch = transmission.clutches[CLUTCH_OF_SHAFT[open_shaft]]
    pumping, shear, capacity = clutch.groove_factors()
    dynamic = 1.0 if clutch.film == "dynamic" and variant != PAPER else 0.0
    add("open clutch", "open_clutch", CLUTCH, (open_shaft, "engine"), (
        clutch.inner_radius_mm / 1000, clutch.outer_radius_mm / 1000, clutch.clearance_mm / 1000,
        clutch.n_interfaces, fluid["open_flow"], fluid["density"], fluid["dynamic_viscosity"],
        fluid["surface_tension"], math.radians(clutch.contact_angle_deg), transmission.gear_medium.dynamic_viscosity,
        engine, variant, pumping, shear, capacity, dynamic))  # the drum turns with the engine: the slip is measured from it
    annulus = transmission.concentric_shafts
    add("concentric shafts", "concentric_shafts", ANNULUS, ("input_even", "input_odd"), (
        annulus.inner_radius_mm / 1000, annulus.outer_radius_mm / 1000, annulus.length_mm / 1000,
        fluid["dynamic_viscosity"], variant))
    for bearing in transmission.bearings:
        f0, f1 = bearing.coefficients
        add(bearing.name, _bearing_component(bearing.between, open_shaft), BEARING, bearing.between,
            (fluid["kinematic_viscosity"], bearing.pitch_diameter_mm / 1000, f0, bearing.load_n, f1, BEARING_RAMP_SPEED),
            on_idler=target_idler in bearing.between)
    for gear in transmission.gears:
        if gear.input_shaft != open_shaft:
            continue
        idler = f"idler_{gear.number}"
        alpha = gear.transverse_pressure_angle
        face_width = gear.face_width_mm / 1000
        for label, part, radius, teeth, addendum in (
            ("pinion", open_shaft, gear.pinion_pitch_radius, gear.pinion_teeth, gear.pinion_addendum_coefficient),
            ("wheel", idler, gear.wheel_pitch_radius, gear.wheel_teeth, gear.wheel_addendum_coefficient),
        ):
            tooth_term = _windage_tooth_coefficient_kernel(radius, face_width, float(teeth), alpha, addendum,
                                                           transmission.gear_medium.windage_tooth_coefficient)
            add(f"windage G{gear.number} {label}", "windage", WINDAGE, (part, "housing"), (
                radius, fluid["mist_density"], fluid["mist_viscosity"], tooth_term, DEFAULT_CRITICAL_REYNOLDS,
                *face_constants, variant), on_idler=part == target_idler)
        sync = gear.synchroniser
        add(f"cone film G{gear.number}", "cone_films", CONE_FILM, (idler, gear.output_shaft), (
            sync.n_cones, sync.mean_cone_radius, sync.cone_half_generatrix_mm / 1000,
            sync.cone_film_gap_mm / 1000, fluid["dynamic_viscosity"]),
            on_idler=idler == target_idler, target_cone=gear.number == target.number)
    if "tooth_friction" in selected:
        small, large = sorted(((gear_radius, tip) for gear_radius, tip in (
            (target.pinion_pitch_radius, target.pinion_tip_radius), (target.wheel_pitch_radius, target.wheel_tip_radius))))
        advantage = mesh_mechanical_advantage(
            gear_ratio=large[0] / small[0], pressure_angle=target.transverse_pressure_angle,
            pinion_tip_radius=small[1], pinion_pitch_radius=small[0],
            gear_tip_radius=large[1], gear_pitch_radius=large[0], variant=transmission.model_variant)
        # Mesh loss at the idler: the pinion torque is the idler torque over the ratio, and the
        # pinion's loss comes back to the idler times the ratio (params[3]).
        rows.append((MESH, 1.0, 0.0, np.array([transmission.mesh_friction_coefficient,
                                               math.radians(target.helix_angle_deg), advantage, target.ratio]
                                              + [0.0] * (_PARAMETER_COLUMNS - 4))))
        names.append(f"tooth friction G{target.number}")
        labels.append("tooth_friction")
        idler_flags.append(False)
        target_flags.append(False)
        pairs.append(None)

    count = len(rows)
    return ShiftDragModel(
        target_gear=target.number, engaged_gear=int(engaged_gear), temperature_c=float(temperature_c),
        sleeve_speed=sleeve, engine_speed=engine, locked_speed=engine / target.ratio,
        inertia=target.reflected_inertia_kgm2, target_ratio=target.ratio,
        kind=np.array([row[0] for row in rows], dtype=np.int64),
        dk=np.array([row[1] for row in rows], dtype=np.float64),
        dc=np.array([row[2] for row in rows], dtype=np.float64),
        params=np.array([row[3] for row in rows], dtype=np.float64).reshape(count, _PARAMETER_COLUMNS),
        on_idler=np.array(idler_flags, dtype=np.bool_),
        target_cone=np.array(target_flags, dtype=np.bool_),
        names=names, components=labels, variant=transmission.model_variant, between=pairs,
    )


#: The ``params`` entries of each element kind :func:`_build_drag_model` fills from :func:`_fluid_values`:
#: ``{kind: ((column, value name), ...)}``. Nothing else in a case's table depends on the temperature, which
#: :func:`fluid_entries` checks per case (:func:`at_temperature` then rewrites only these).
_FLUID_ENTRIES = {
    CLUTCH: ((4, "open_flow"), (5, "density"), (6, "dynamic_viscosity"), (7, "surface_tension")),
    ANNULUS: ((3, "dynamic_viscosity"),),
    BEARING: ((0, "kinematic_viscosity"),),
    WINDAGE: ((1, "mist_density"), (2, "mist_viscosity")),
    CONE_FILM: ((4, "dynamic_viscosity"),),
}


def _fluid_values(transmission: Transmission, target_gear: int, temperature_c: float,
                  open_flow_l_min: float | None = None) -> dict:
    """The temperature's entries of a case's element table: the oil's properties (SI), the gear mist's density
    [kg/m³] and kinematic viscosity [m²/s], and the open pack's flow [m³/s] (``open_flow_l_min`` [L/min], or its
    cooling strategy's at ``temperature_c`` when None)."""
    oil = transmission.fluid_model.properties(float(temperature_c))
    mist_density, mist_viscosity = transmission.gear_medium.properties(oil.density)
    flow = open_clutch_flow(transmission, target_gear, temperature_c) if open_flow_l_min is None else open_flow_l_min
    return {"open_flow": flow / 60000.0, "density": oil.density, "dynamic_viscosity": oil.dynamic_viscosity,
            "kinematic_viscosity": oil.kinematic_viscosity, "surface_tension": oil.surface_tension,
            "mist_density": mist_density, "mist_viscosity": mist_viscosity}


def fluid_entries(transmission: Transmission, model: ShiftDragModel, built: ShiftDragModel,
                  open_flow_l_min: float | None = None):
    """``((element, column, value name), ...)`` of ``model``'s temperature-dependent entries (:data:`_FLUID_ENTRIES`),
    or None where the map does not describe the case: ``built``, the same case built in full at another temperature
    (:func:`_build_drag_model`), must be what :func:`at_temperature` makes of ``model`` there, every entry, the table
    and the kinks bit for bit (a layout the map does not know then takes :func:`_build_drag_model` every time)."""
    entries = tuple((e, column, name) for e, kind in enumerate(model.kind.tolist())
                    for column, name in _FLUID_ENTRIES.get(kind, ()))
    moved = at_temperature(model, transmission, built.temperature_c, entries, open_flow_l_min)
    same = all(getattr(built, name).tobytes() == getattr(moved, name).tobytes() and
               getattr(built, name).shape == getattr(moved, name).shape
               for name in ("kind", "dk", "dc", "params", "on_idler", "target_cone", "table", "kinks"))
    return entries if same and built.names == moved.names else None


def at_temperature(model: ShiftDragModel, transmission: Transmission, temperature_c: float, entries,
                   open_flow_l_min: float | None = None) -> ShiftDragModel:
    """``model`` (a full case, every component) at another oil temperature [°C] (checked by the caller), bit for bit
    what :func:`_build_drag_model` builds: only ``entries`` (:func:`fluid_entries`) are rewritten, from the same
    :func:`_fluid_values`; the table and kinks are folded afresh."""
    fluid = _fluid_values(transmission, model.target_gear, temperature_c, open_flow_l_min)
    moved = copy.copy(model)  # shares the layout, the speeds and their bracket
    moved.params = model.params.copy()
    for e, column, name in entries:
        moved.params[e, column] = fluid[name]
    moved.temperature_c = float(temperature_c)
    moved._fold()
    return moved


def _components(components) -> set:
    """The names of ``components`` (an iterable of :data:`COMPONENTS`' names; None for all), checked."""
    if components is None:
        return set(COMPONENTS)
    if isinstance(components, (str, bytes)) or not hasattr(components, "__iter__"):
        raise TransmissionError([("components", f"= {check.echo(components)}: must be a list of component names "
                                                f"({', '.join(COMPONENTS)}) or None for all")])
    selected = set(components)
    unknown = selected - set(COMPONENTS)
    if unknown:
        raise TransmissionError([("components", f"{sorted(map(str, unknown))} unknown; choose from {', '.join(COMPONENTS)}")])
    return selected


#: Sleeve (target output shaft) speeds the drag is evaluated at [rpm]: from rest (whose drag is
#: defined, 0 from every speed-driven source; the FMU's box starts there) to the engine's limit.
SLEEVE_SPEED_RANGE_RPM = (0.0, 20000.0)


def check_sleeve_speed_rpm(value, name: str = "output_speed_rpm") -> float:
    """A sleeve speed [rpm] inside :data:`SLEEVE_SPEED_RANGE_RPM` (the drag's rule, the command line's too)."""
    return check.one_number_in_range(name, value, *SLEEVE_SPEED_RANGE_RPM, "rpm")
