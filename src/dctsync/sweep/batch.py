"""The batch kernel: many summary-only engagements per call, without per-shift Python overhead.

One *group* is a set of samples sharing the transmission and the shift: their drag element tables
have one layout (kinds, speed ratios, rows) and differ only in the fluid-dependent columns and in
what is linear in the output speed (each element's offset ``dc``, the clutch drum's engine speed);
their parameter vectors ``P`` differ in the sleeve speed and force, the torques the force sets and
the dog-tooth alignment. For a group

1. the element table is built once (:func:`dctsync.reflection.build_drag_model`); its fluid
   columns are recomputed per sample with numpy (:func:`fluid_properties`, :func:`element_parameters`;
   which column holds which property is found once per process by probing ``build_drag_model``),
   and its speed-dependent entries from :func:`dctsync.reflection.part_kinematics` evaluated on the
   array of output speeds (:func:`group_kinematics`, :func:`group_tables`);
2. ``P`` is built once and its per-sample entries are recomputed (:func:`parameter_matrix`), with
   the same arithmetic as :func:`dctsync.shift.shift_parameters`;
3. the samples at one temperature and output speed form one *drag case* (:func:`drag_cases`: a
   grid study repeats its cases); one numba loop solves each case's free-wheeling speed (the
   search of :func:`dctsync.reflection.solve_free_wheel`), another runs
   :func:`dctsync.engine.compiled.simulate` for each sample without a trace (:func:`run_group`),
   on the case's exact drag table or, when the study's cases repeat enough for it to pay, on its
   Chebyshev surrogate (:func:`simulate_cases`, :mod:`dctsync.surrogate`);
4. the metrics of :class:`dctsync.shift.ShiftResult` are computed for the whole group by the same
   function :func:`dctsync.shift.simulate_shift` uses (:func:`dctsync.shift.metrics_table`).
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from dctsync import cone_friction
from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.reflection import (
    RPM,
    ShiftDragModel,
    build_drag_model,
    equilibrium_brackets,
    fold_drag_tables,
    free_wheel_root,
    net_drag_call,
    part_kinematics,
)

try:  # the free-wheel search solve_free_wheel uses (the stable balance reached from zero clutch slip)
    from dctsync.reflection import stable_free_wheel as _free_wheel
except ImportError:  # pragma: no cover - older reflection: Brent on the whole bracket
    @numba.njit(cache=True)
    def _free_wheel(locked, low, high, kind, dk, dc, params, on_idler, target_cone, scratch):
        if kind.shape[0] == 0 or (net_drag_call(low, 0.0, bool(True), np.nan, kind, dk, dc, params, on_idler, target_cone, scratch) == 0.0
                                  and net_drag_call(high, 0.0, bool(True), np.nan, kind, dk, dc, params, on_idler, target_cone, scratch) == 0.0):
            return locked, 0.0, 3
        return free_wheel_root(low, high, kind, dk, dc, params, on_idler, target_cone, scratch)
from dctsync.shift import shift_parameters
from dctsync.surrogate import surrogate_bound, surrogate_model
from dctsync.synchroniser import _dog_contact_kernel, contact_normal_stiffness
from dctsync.transmission import CLUTCH_OF_SHAFT, Transmission

#: Fluid properties a drag element table reads, in the order of :func:`fluid_properties` columns; the last two
#: are the open flow of each pack's cooling strategy at the temperature [m^3/s] (a ``viscous`` or ``table`` law
#: makes it one).
FLUID_PROPERTIES = ("density", "dynamic_viscosity", "kinematic_viscosity", "surface_tension",
                    "mist_density", "mist_kinematic_viscosity", "odd_open_flow", "even_open_flow")

#: Free-wheel status codes of :func:`run_group` (those of ``free_wheel_root`` plus a residual check).
FREE_WHEEL_OK, FREE_WHEEL_NO_SIGN_CHANGE, FREE_WHEEL_JUMP, FREE_WHEEL_NO_DRAG = 0, 1, 2, 3

#: ``{element kind: ((params column, property index), ...)}`` found by :func:`_probe_fluid_columns`;
#: ``None`` for a kind whose table depends on temperature other than through a raw property.
_FLUID_COLUMNS: dict[int, tuple | None] = {}


def fluid_properties(transmission: Transmission, temperature_c) -> np.ndarray:
    """``(n, 8)`` fluid properties at each temperature, columns :data:`FLUID_PROPERTIES` (SI).

    The oil's from ``transmission.fluid_model.properties``, the gear mist's from
    ``transmission.gear_medium.properties`` and each pack's open flow from its cooling strategy
    (:meth:`dctsync.clutch_sections.CoolingStrategy.open_flow`, the arithmetic of ``build_drag_model``), evaluated
    once for the whole array.
    """
    temperature = np.atleast_1d(np.asarray(temperature_c, dtype=float))
    oil = transmission.fluid_model.properties(temperature)
    mist_density, mist_viscosity = transmission.gear_medium.properties(np.asarray(oil.density))
    flows = [np.broadcast_to(transmission.clutches[name].cooling.open_flow(temperature, transmission.fluid_model)
                             / 60000.0, temperature.shape) for name in ("odd", "even")]
    columns = (oil.density, oil.dynamic_viscosity, oil.kinematic_viscosity, oil.surface_tension,
               mist_density, mist_viscosity, *flows)
    return np.column_stack([np.broadcast_to(np.asarray(c, dtype=float), temperature.shape) for c in columns])


def _probe_fluid_columns(transmission: Transmission, target: int, engaged: int, sleeve_speed: float) -> None:
    """Find which ``params`` columns of each element kind hold which fluid property.

    :func:`dctsync.reflection.build_drag_model` is asked for the table at three temperatures; a
    column that changes must equal one property at all three, else that kind has no fast path.
    The answer depends only on how ``build_drag_model`` lays out its rows, so it is kept per process.
    """
    low, high = transmission.fluid.valid_range_c
    temperatures = [low + 0.31 * (high - low), low + 0.57 * (high - low), low + 0.83 * (high - low)]
    models = [build_drag_model(transmission, target, engaged, sleeve_speed, t) for t in temperatures]
    properties = fluid_properties(transmission, temperatures)
    stacked = np.stack([m.params for m in models])  # (3, elements, columns)
    kinematics_fixed = all(np.array_equal(m.dk, models[0].dk) and np.array_equal(m.dc, models[0].dc) for m in models)
    found: dict[int, tuple | None] = {}
    for e, kind in enumerate(models[0].kind):
        pairs = []
        for column in range(stacked.shape[2]):
            values = stacked[:, e, column]
            if np.all(values == values[0]):
                continue
            matches = [k for k in range(properties.shape[1]) if np.array_equal(values, properties[:, k])]
            if not matches:
                pairs = None
                break
            pairs.append((column, matches[0]))
        kind = int(kind)
        if pairs is None or not kinematics_fixed:
            found[kind] = None
        elif kind in found and found[kind] is not None and tuple(pairs) != found[kind]:
            found[kind] = None  # rows of one kind laid out differently: no fast path
        elif kind not in found:
            found[kind] = tuple(pairs)
    for kind, pairs in found.items():
        _FLUID_COLUMNS.setdefault(kind, pairs)


def element_parameters(transmission: Transmission, model: ShiftDragModel, temperature_c) -> np.ndarray:
    """``(n, elements, columns)`` element tables of ``model`` at each temperature.

    Equals ``build_drag_model(...).params`` at each temperature for the transmission, shift and
    output speed of ``model``: only the fluid columns depend on temperature, and they are filled
    from :func:`fluid_properties` for the whole array at once. A kind whose table depends on
    temperature otherwise is rebuilt by ``build_drag_model`` (slow, but right).
    """
    temperature = np.atleast_1d(np.asarray(temperature_c, dtype=float))
    transmission.check_temperature(temperature)
    if any(int(kind) not in _FLUID_COLUMNS for kind in model.kind):
        _probe_fluid_columns(transmission, model.target_gear, model.engaged_gear, model.sleeve_speed)
    maps = [_FLUID_COLUMNS.get(int(kind)) for kind in model.kind]
    if any(pairs is None for pairs in maps):
        return np.stack([build_drag_model(transmission, model.target_gear, model.engaged_gear, model.sleeve_speed,
                                          float(t)).params for t in temperature])
    properties = fluid_properties(transmission, temperature)
    params = np.repeat(model.params[None, :, :], temperature.size, axis=0)
    # the probe cannot tell the two packs' flows apart where they are equal: a flow column is the open pack's
    open_pack = FLUID_PROPERTIES.index(f"{CLUTCH_OF_SHAFT[transmission.gear(model.target_gear).input_shaft]}_open_flow")
    for e, pairs in enumerate(maps):
        for column, k in pairs:
            params[:, e, column] = properties[:, open_pack if FLUID_PROPERTIES[k].endswith("_open_flow") else k]
    return params


def drag_tables(transmission: Transmission, model: ShiftDragModel, temperature_c) -> np.ndarray:
    """``(n, rows, TABLE_COLUMNS)`` drag tables (:func:`dctsync.reflection.fold_drag_table`) of ``model`` at each temperature."""
    params = np.ascontiguousarray(element_parameters(transmission, model, temperature_c))
    return fold_drag_tables(model.kind, model.dk, model.dc, params, model.on_idler, model.target_cone)


def reparameterise(model: ShiftDragModel, transmission: Transmission, temperature_c: float) -> ShiftDragModel:
    """The element table of ``model`` at another oil temperature (the fast path of the sweeps)."""
    params = element_parameters(transmission, model, [temperature_c])[0]
    return dataclasses.replace(model, temperature_c=float(temperature_c), params=params)


#: ``{element kind: params columns holding the engine speed}`` found by :func:`_probe_speed_columns`;
#: ``None`` for a kind whose table depends on the output speed otherwise.
_ENGINE_COLUMNS: dict[int, tuple | None] = {}


def _probe_speed_columns(transmission: Transmission, model: ShiftDragModel) -> None:
    """Find which ``params`` columns of each element kind hold the engine speed (the clutch drum's).

    :func:`dctsync.reflection.build_drag_model` is asked for the table at a second output speed; a
    column that changes must equal the engine speed at both, else that kind has no fast path. Kept
    per process, like :func:`_probe_fluid_columns`.
    """
    other = build_drag_model(transmission, model.target_gear, model.engaged_gear, 2.0 * model.sleeve_speed + 1.0,
                             model.temperature_c)
    for e, kind in enumerate(model.kind):
        changed = tuple(np.flatnonzero(model.params[e] != other.params[e]).tolist())
        holds_engine = all(model.params[e, c] == model.engine_speed and other.params[e, c] == other.engine_speed
                           for c in changed)
        found = changed if holds_engine else None
        kind = int(kind)
        _ENGINE_COLUMNS[kind] = found if _ENGINE_COLUMNS.get(kind, found) == found else None


@dataclasses.dataclass(frozen=True)
class GroupKinematics:
    """The speed-dependent entries of one group's element tables, one row per sample [rad/s].

    Each equals the same entry of ``build_drag_model(transmission, target, engaged, output_speed[i], ...)``.
    """

    output_speed: np.ndarray  # (n,) the target's output shaft (the argument of build_drag_model)
    dc: np.ndarray  # (n, elements) each element's speed offset
    engine: np.ndarray  # (n,) ShiftDragModel.engine_speed
    sleeve: np.ndarray  # (n,) ShiftDragModel.sleeve_speed
    locked: np.ndarray  # (n,) ShiftDragModel.locked_speed
    low: np.ndarray  # (n,) ShiftDragModel.equilibrium_bracket()
    high: np.ndarray

    def take(self, rows) -> GroupKinematics:
        """These kinematics for ``rows`` (indices or a boolean mask) of the group only."""
        return GroupKinematics(*(getattr(self, f.name)[rows] for f in dataclasses.fields(self)))


def group_kinematics(transmission: Transmission, model: ShiftDragModel, output_speed) -> GroupKinematics:
    """The speed-dependent entries of ``model``'s table at each output speed [rad/s].

    :func:`dctsync.reflection.part_kinematics` is evaluated once on the array of speeds (its
    arithmetic is elementwise, so each row equals a scalar call), and each element's ``dc`` is the
    difference of its parts' offsets (``model.between``) as in ``build_drag_model``. The bracket of
    the free-wheel search is :meth:`ShiftDragModel.equilibrium_bracket` of each row (:func:`dctsync.reflection.equilibrium_brackets`).
    """
    if len(model.between) != model.kind.size:
        raise ValueError("group_kinematics needs a model from build_drag_model (its elements' part pairs)")
    speed = np.atleast_1d(np.asarray(output_speed, dtype=float))
    kinematics, engine, sleeve = part_kinematics(transmission, model.target_gear, model.engaged_gear, speed)
    dc = np.empty((speed.size, model.kind.size))
    for e, between in enumerate(model.between):
        dc[:, e] = model.dc[e] if between is None else kinematics[between[0]][1] - kinematics[between[1]][1]
    locked = engine / transmission.gear(model.target_gear).ratio  # ShiftDragModel.locked_speed (build_drag_model)
    low, high = equilibrium_brackets(model.dk, dc)
    return GroupKinematics(output_speed=speed, dc=dc, engine=np.broadcast_to(engine, speed.shape).copy(),
                           sleeve=np.broadcast_to(sleeve, speed.shape).copy(),
                           locked=np.broadcast_to(locked, speed.shape).copy(), low=low, high=high)



def group_parameters(transmission: Transmission, model: ShiftDragModel, temperature_c, kinematics: GroupKinematics):
    """``(n, elements, columns)`` element tables at each sample's temperature and output speed.

    Row ``i`` is the ``params`` of ``build_drag_model(transmission, target, engaged, output_speed[i],
    temperature_c[i])``: the fluid columns from :func:`element_parameters`, the engine-speed columns
    from ``kinematics``. A layout whose speed dependence the probe does not recognise is rebuilt per
    sample (slow, but right).
    """
    temperature = np.atleast_1d(np.asarray(temperature_c, dtype=float))
    if any(int(kind) not in _ENGINE_COLUMNS for kind in model.kind):
        _probe_speed_columns(transmission, model)
    columns = [_ENGINE_COLUMNS.get(int(kind)) for kind in model.kind]
    if any(c is None for c in columns):
        return np.stack([build_drag_model(transmission, model.target_gear, model.engaged_gear, float(v),
                                          float(t)).params for v, t in zip(kinematics.output_speed, temperature)])
    params = element_parameters(transmission, model, temperature)
    for e, found in enumerate(columns):
        for column in found:
            params[:, e, column] = kinematics.engine
    return params


def group_tables(transmission: Transmission, model: ShiftDragModel, temperature_c, kinematics: GroupKinematics,
                 params=None):
    """``(n, rows, TABLE_COLUMNS)`` drag tables at each sample's temperature and output speed.

    Row ``i`` is the table of ``build_drag_model(transmission, target, engaged, output_speed[i],
    temperature_c[i])`` (padded with zero rows, which the kernels skip), folded from
    :func:`group_parameters` and ``dc`` from ``kinematics``; ``params`` gives the element tables instead
    (a study's drag fields written in: :mod:`dctsync.sweep.drag_fields`).
    """
    if params is None:
        params = group_parameters(transmission, model, temperature_c, kinematics)
    return fold_drag_tables(model.kind, model.dk, kinematics.dc, np.ascontiguousarray(params), model.on_idler,
                            model.target_cone)


#: Synchroniser fields that set only the engine's ``P`` (not the drag table, not a cross-field check of
#: the transmission file): a study varies them per sample without rebuilding the transmission.
FAST_SYNCHRONISER_FIELDS = frozenset({
    "cone_friction", "cone_static_friction", "chamfer_friction", "dog_chamfer_friction", "dog_window_fraction",
    "clash_slip_rpm", "engagement_travel_mm", "dog_chamfer_angle_deg", "dog_teeth", "cone_angle_deg",
    "dog_pitch_diameter_mm", "dog_contact_height_mm", "dog_contact_restitution", "ring_contact_restitution",
})
#: Actuator fields, likewise.
FAST_ACTUATOR_FIELDS = frozenset({"sleeve_mass_kg", "sleeve_damping_n_s_m", "sleeve_force_n", "dead_time_s", "rise_time_s",
                                  "time_constant_s"})


def fast_field(path: str):
    """``("synchroniser" | "actuator", name, gear index or None)`` for a field :func:`parameter_matrix` can vary, else None."""
    parts = path.split(".")
    if len(parts) == 2 and parts[0] == "actuator" and parts[1] in FAST_ACTUATOR_FIELDS:
        return "actuator", parts[1], None
    if (len(parts) == 4 and parts[0] == "gears" and parts[2] == "synchroniser" and parts[3] in FAST_SYNCHRONISER_FIELDS
            and (parts[1] == "*" or parts[1].isdigit())):
        return "synchroniser", parts[3], None if parts[1] == "*" else int(parts[1])
    return None


def _per_value(function, values: np.ndarray) -> np.ndarray:
    """``function`` (a ``math`` function) of each value, evaluated once per distinct value, exactly as in Python."""
    if values.size <= _FEW_VALUES:  # a sizing's few designs: a sort costs more than the calls
        return np.array([function(v) for v in values.tolist()], dtype=float).reshape(values.shape)
    unique, inverse = np.unique(values, return_inverse=True)
    return np.array([function(float(v)) for v in unique])[inverse.reshape(values.shape)]


#: Up to this many values :func:`_per_value` calls the function on each (a sort first pays beyond).
_FEW_VALUES = 64


def parameter_matrix(transmission: Transmission, target: int, sleeve_speed, sleeve_force_n, dog_alignment,
                     time_limit_s: float = 0.5, overrides=None, temperature_c=40.0) -> np.ndarray:
    """``(n, N_PARAMS)`` engine parameter vectors, one per sample.

    ``sleeve_speed`` [rad/s] is one for all samples or one per sample. Row ``i`` equals
    ``shift_parameters(transmission', target, sleeve_speed[i], sleeve_force_n=force[i],
    dog_alignment=alignment[i], time_limit_s=time_limit_s, temperature_c=temperature[i])`` where ``transmission'`` is
    ``transmission`` with the target's synchroniser and the actuator fields of ``overrides``
    (``{("synchroniser" | "actuator", name): values}``) set to sample ``i``'s values. The row of
    ``shift_parameters`` is computed once; the entries that depend on the force, the alignment or
    a :data:`FAST_SYNCHRONISER_FIELDS` / :data:`FAST_ACTUATOR_FIELDS` field are recomputed for
    every sample with the same formulas in the same order of operations, with the trigonometry of
    ``math`` (tests/test_sweep.py checks the rows against ``shift_parameters`` for every field).
    """
    force = np.asarray(sleeve_force_n, dtype=float)
    n = force.size
    overrides = overrides or {}
    gear = transmission.gear(target)

    def value(section, name):
        if (section, name) in overrides:
            return np.asarray(overrides[(section, name)], dtype=float)
        obj = gear.synchroniser if section == "synchroniser" else transmission.actuator
        return np.full(n, float(getattr(obj, name)))

    sync = lambda name: value("synchroniser", name)  # noqa: E731
    radians = math.radians
    ring_angle = _per_value(radians, sync("chamfer_angle_deg"))
    dog_angle = _per_value(radians, sync("dog_chamfer_angle_deg"))
    cone_angle = _per_value(radians, sync("cone_angle_deg"))
    ring_sin, ring_cos, ring_tan = (_per_value(f, ring_angle) for f in (math.sin, math.cos, math.tan))
    dog_sin, dog_cos, dog_tan = (_per_value(f, dog_angle) for f in (math.sin, math.cos, math.tan))
    cone_sin = _per_value(math.sin, cone_angle)
    n_cones = sync("n_cones")
    mean_radius = sync("mean_cone_diameter_mm") / 2000.0
    chamfer_radius = sync("chamfer_pitch_diameter_mm") / 2000.0
    dog_radius = sync("dog_pitch_diameter_mm") / 2000.0
    chamfer_friction, dog_friction = sync("chamfer_friction"), sync("dog_chamfer_friction")

    speeds = np.broadcast_to(np.asarray(sleeve_speed, dtype=float), (n,))
    base = shift_parameters(transmission, target, float(speeds[0]) if n else 0.0, sleeve_force_n=1.0,
                            dog_alignment=0.5, time_limit_s=time_limit_s)
    P = np.repeat(base[None, :], n, axis=0)
    P[:, hybrid.P_SLEEVE_SPEED] = speeds
    P[:, hybrid.P_FORCE] = force
    P[:, hybrid.P_MASS] = value("actuator", "sleeve_mass_kg")
    P[:, hybrid.P_DAMPING] = value("actuator", "sleeve_damping_n_s_m")
    P[:, hybrid.P_DEAD_TIME] = value("actuator", "dead_time_s")  # the force law's times (its kind is the transmission's)
    P[:, hybrid.P_RISE_TIME] = value("actuator", "rise_time_s")
    P[:, hybrid.P_TIME_CONSTANT] = value("actuator", "time_constant_s")
    P[:, hybrid.P_CONE] = n_cones * sync("cone_friction") * force * mean_radius / cone_sin
    P[:, hybrid.P_CONE_STATIC] = n_cones * sync("cone_static_friction") * force * mean_radius / cone_sin
    P[:, hybrid.P_INDEX] = force * chamfer_radius * (1.0 - chamfer_friction * ring_tan) / (chamfer_friction + ring_tan)
    P[:, hybrid.P_TAN_RING] = ring_tan
    P[:, hybrid.P_A_RING] = ring_sin + chamfer_friction * ring_cos
    P[:, hybrid.P_B_RING] = ring_cos - chamfer_friction * ring_sin
    P[:, hybrid.P_R_DOG] = dog_radius
    P[:, hybrid.P_TAN_DOG] = dog_tan
    P[:, hybrid.P_A_DOG] = dog_sin + dog_friction * dog_cos
    P[:, hybrid.P_B_DOG] = dog_cos - dog_friction * dog_sin
    P[:, hybrid.P_DOG_INDEX] = force * dog_radius * (1.0 - dog_friction * dog_tan) / (dog_friction + dog_tan)
    P[:, hybrid.P_PITCH] = 2.0 * math.pi / sync("dog_teeth")
    P[:, hybrid.P_WINDOW_HALF] = 0.5 * sync("dog_window_fraction")
    P[:, hybrid.P_ALIGNMENT] = np.broadcast_to(np.asarray(dog_alignment, dtype=float), (n,))
    P[:, hybrid.P_CLASH_SLIP] = sync("clash_slip_rpm") * RPM
    P[:, hybrid.P_ENGAGE_TRAVEL] = sync("engagement_travel_mm") / 1000.0
    if gear.synchroniser.dog_contact == "compliant":  # its slots per sample (synchroniser.dog_contact_slots)
        normal = contact_normal_stiffness(gear.synchroniser.dog_contact_stiffness_n_um, sync("dog_contact_height_mm"),
                                          sync("dog_teeth"))
        mass, restitution = value("actuator", "sleeve_mass_kg"), sync("dog_contact_restitution")
        for i in range(n):
            P[i, hybrid.P_DOG_STIFFNESS], P[i, hybrid.P_DOG_DAMPING], P[i, hybrid.P_DOG_MAX_STEP] = _dog_contact_kernel(
                float(normal[i]), float(dog_angle[i]), float(dog_friction[i]), float(dog_radius[i]), float(mass[i]),
                float(P[i, hybrid.P_INERTIA]), float(restitution[i]))
    if gear.synchroniser.ring_contact == "compliant":  # its slots per sample (synchroniser.ring_contact_slots)
        normal = contact_normal_stiffness(gear.synchroniser.ring_contact_stiffness_n_um, sync("dog_contact_height_mm"),
                                          sync("dog_teeth"))
        mass, restitution = value("actuator", "sleeve_mass_kg"), sync("ring_contact_restitution")
        for i in range(n):
            P[i, hybrid.P_RING_STIFFNESS], P[i, hybrid.P_RING_DAMPING], P[i, hybrid.P_RING_MAX_STEP] = _dog_contact_kernel(
                float(normal[i]), float(ring_angle[i]), float(chamfer_friction[i]), float(chamfer_radius[i]),
                float(mass[i]), math.inf, float(restitution[i]))
    # the cone friction law's slots that depend on the sample (cone_friction.friction_slots, same order of operations)
    mu = hybrid.P_MU_FIRST
    area_mm2 = n_cones * math.pi * sync("mean_cone_diameter_mm") * 2.0 * sync("cone_half_generatrix_mm")
    P[:, mu + cone_friction.REFERENCE] = sync("cone_friction")
    P[:, mu + cone_friction.STATIC_REFERENCE] = sync("cone_static_friction")
    P[:, mu + cone_friction.TEMPERATURE] = np.broadcast_to(np.asarray(temperature_c, dtype=float), (n,))
    P[:, mu + cone_friction.PRESSURE_PER_NEWTON] = n_cones / (cone_sin * (area_mm2 * 1e-6))
    P[:, mu + cone_friction.RADIUS] = mean_radius
    return P


def run_group(P, params_all, kind, dk, dc, on_idler, target_cone, locked, low, high, rtol, which=None):
    """Free-wheel and simulate every row of ``P`` with its drag table ``params_all[i]`` (no trace).

    ``dc`` is one ``(elements,)`` offset vector for all rows or ``(n, elements)``, one per row;
    ``locked`` (the search's start) and ``low``, ``high`` (its bracket) [rad/s] are scalars or one
    per row. With ``which``, ``params_all`` holds one table per drag case, row ``i`` runs on
    ``params_all[which[i]]`` and each case's free-wheeling speed is solved once (``dc``, ``locked``,
    ``low`` and ``high`` then one for all or one per case). Returns ``(status, initial_speed, outcome,
    C, y)``: ``status`` a FREE_WHEEL_* code (the engagement runs only when it is 0), the engine's
    outcome code, context and final state.
    """
    cases = drag_cases(params_all, dc, locked, low, high)
    if which is not None:
        which = np.ascontiguousarray(which, dtype=np.int64)
        first = np.full(cases.which.size, -1, dtype=np.int64)
        present, rows = np.unique(which, return_index=True)  # each case's first row
        first[present] = rows
        cases = dataclasses.replace(cases, which=which, first=first)
    free_wheels = _free_wheels(cases.tables, kind, dk, cases.dc, on_idler, target_cone, cases.locked, cases.low,
                               cases.high)
    return _run_cases(np.ascontiguousarray(P), cases, free_wheels, kind, dk, on_idler, target_cone, float(rtol), {})


@dataclasses.dataclass(frozen=True)
class DragCases:
    """The drag cases of a group's rows: each one drag table, element offsets and free-wheel start and bracket.

    Row ``i`` of the group has case ``which[i]``; case ``j`` is row ``first[j]``'s.
    """

    which: np.ndarray  # (n,) int64
    first: np.ndarray  # (cases,) int64
    tables: np.ndarray  # (cases, rows, TABLE_COLUMNS)
    dc: np.ndarray  # (cases, elements)
    locked: np.ndarray  # (cases,) [rad/s]
    low: np.ndarray  # (cases,) the free-wheel bracket [rad/s]
    high: np.ndarray  # (cases,) [rad/s]


def drag_cases(tables, dc, locked, low, high, inputs=None, more_inputs=()) -> DragCases:
    """The drag cases of a group's rows (drag table, element offsets, free-wheel start and bracket).

    ``inputs`` is ``(temperature, output speed)`` of each row, from which its drag inputs are
    computed elementwise (:func:`group_tables`, :func:`group_kinematics`), so that rows with equal
    inputs hold the same bits and form one case; without it every row is its own case. The rows of a
    case have the same free-wheeling speed and, in a grid study, share a drag surrogate
    (:func:`simulate_cases`); their engine parameters ``P`` may differ. ``more_inputs`` are further
    per-row values the tables were computed from (a study's drag fields): rows of one case agree in them too.
    """
    n = tables.shape[0]
    columns = [np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=float), (n,))) for v in (locked, low, high)]
    dc = np.asarray(dc, dtype=float)
    dc_all = np.broadcast_to(dc, (n, dc.shape[-1]))
    if inputs is not None:  # one complex number per row: a 1-D sort, equal exactly when both parts are
        temperature, speed = (np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in inputs)
        if len(more_inputs):
            keys = np.column_stack([temperature, speed, *(np.broadcast_to(v, (n,)) for v in more_inputs)])
            _, first, which = np.unique(keys, axis=0, return_index=True, return_inverse=True)
        else:
            _, first, which = np.unique(temperature + 1j * speed, return_index=True, return_inverse=True)
    if inputs is None or first.size == n:
        every = np.arange(n, dtype=np.int64)
        # dc copied: for one row the broadcast is contiguous already, and read-only, which numba compiles as a type
        # of its own (the whole engine again)
        return DragCases(which=every, first=every, tables=np.ascontiguousarray(tables),
                         dc=np.array(dc_all, order="C"), locked=columns[0], low=columns[1], high=columns[2])
    return DragCases(which=which.reshape(-1).astype(np.int64), first=first.astype(np.int64),
                     tables=np.ascontiguousarray(tables[first]), dc=np.ascontiguousarray(dc_all[first]),
                     locked=columns[0][first], low=columns[1][first], high=columns[2][first])


def _run_cases(P, cases: DragCases, free_wheels, kind, dk, on_idler, target_cone, rtol: float, engine_tables: dict):
    """Run every row from its case's free-wheeling speed (:func:`_free_wheels`); case ``j`` in ``engine_tables`` on that table."""
    status_of, speed_of = free_wheels
    n = P.shape[0]
    status, initial = status_of[cases.which], speed_of[cases.which]
    outcome = np.zeros(n, dtype=np.int64)
    contexts = np.full((n, hybrid.N_CONTEXT), np.nan)
    finals = np.full((n, hybrid.N_STATE), np.nan)
    exact = ~np.isin(cases.which, list(engine_tables))
    runs = [(np.flatnonzero(exact), cases.tables, cases.dc, cases.which)]
    for j, table in engine_tables.items():  # a surrogate table is longer than the exact ones: its own call
        runs.append((np.flatnonzero(cases.which == j), table[None], cases.dc[j:j + 1], np.zeros(n, dtype=np.int64)))
    for rows, tables, dc_rows, which in runs:
        rows = rows[status[rows] == FREE_WHEEL_OK]
        if rows.size:
            outcome[rows], contexts[rows], finals[rows] = _simulate_rows(
                np.ascontiguousarray(P[rows]), initial[rows], which[rows], tables, kind, dk, dc_rows, on_idler,
                target_cone, rtol)
    return status, initial, outcome, contexts, finals


@numba.njit(cache=True, nogil=True)  # nogil: a sizing runs its synchronisers' searches in threads
def _free_wheels(tables, kind, dk, dc_rows, on_idler, target_cone, locked, low, high):
    """Status (FREE_WHEEL_*) and free-wheeling speed [rad/s] of each drag case."""
    cases = tables.shape[0]
    status = np.zeros(cases, dtype=np.int64)
    speeds = np.full(cases, np.nan)
    scratch = np.empty(kind.shape[0])
    for j in range(cases):
        speed, residual, code = _free_wheel(locked[j], low[j], high[j], kind, dk, dc_rows[j], tables[j], on_idler,
                                            target_cone, scratch)
        if code == 0 and abs(residual) > 1e-9:
            code = FREE_WHEEL_JUMP
        status[j] = code
        if code == 0:
            speeds[j] = speed
    return status, speeds


@numba.njit(cache=True, nogil=True)
def _simulate_rows(P, initial, which, tables, kind, dk, dc_rows, on_idler, target_cone, rtol):
    """Run row ``i`` of ``P`` from ``initial[i]`` on drag table ``tables[which[i]]`` (no trace)."""
    n = P.shape[0]
    outcome = np.zeros(n, dtype=np.int64)
    contexts = np.full((n, hybrid.N_CONTEXT), np.nan)
    finals = np.full((n, hybrid.N_STATE), np.nan)
    for i in range(n):
        j = which[i]
        speed = initial[i]
        sleeve = P[i, hybrid.P_SLEEVE_SPEED]
        atol = hybrid.absolute_tolerances(sleeve, 0.5 * P[i, hybrid.P_INERTIA] * (speed - sleeve) ** 2)
        result = compiled.simulate(speed, P[i], (kind, dk, dc_rows[j], tables[j], on_idler, target_cone), rtol, atol,
                                   bool(False), int(1))  # not literals: the engine simulate_shift compiles, not another
        outcome[i] = result[0]
        contexts[i] = result[1]
        finals[i] = result[2]
    return outcome, contexts, finals


def simulate_group(transmission: Transmission, model: ShiftDragModel, P: np.ndarray, temperature_c, rtol: float,
                   kinematics: GroupKinematics | None = None):
    """Run one group on the exact drag; ``(status, initial_speed, outcome, C, y)`` as :func:`run_group`.

    Without ``kinematics`` every sample runs at ``model``'s output speed; with it (:func:`group_kinematics`)
    each at its own.
    """
    run = simulate_cases(transmission, model, P, temperature_c, rtol, kinematics, surrogate=False)
    return run.status, run.initial_speed, run.outcome, run.C, run.y


@dataclasses.dataclass(frozen=True)
class GroupRun:
    """What :func:`simulate_cases` returns: :func:`run_group`'s arrays and the surrogates' bounds, one row per sample."""

    status: np.ndarray
    initial_speed: np.ndarray  # [rad/s]
    outcome: np.ndarray
    C: np.ndarray
    y: np.ndarray
    #: Stated error bound of the drag surrogate each sample's engine ran on [N m]; NaN where it ran on the exact drag.
    drag_surrogate_bound_nm: np.ndarray


def simulate_cases(transmission: Transmission, model: ShiftDragModel, P: np.ndarray, temperature_c, rtol: float,
                   kinematics: GroupKinematics | None = None, surrogate: bool = False,
                   min_case_runs: int = 1, params=None, more_inputs=()) -> GroupRun:
    """Run one group (as :func:`simulate_group`); with ``surrogate``, on the drag surrogate of each case
    that holds at least ``min_case_runs`` of the group's rows (fewer: the exact drag).

    The samples are grouped by drag case (:func:`drag_cases`, by temperature and output speed: the
    transmission and the shift are the group's): each case's free-wheeling speed is
    solved once, on its exact table, and with ``surrogate`` one Chebyshev surrogate is built per
    case (:func:`dctsync.surrogate.surrogate_model`), on which all its samples' engagements run as
    ``simulate_shift(..., record=False, surrogate=True)`` runs them. Whether a study's cases repeat
    enough for that to pay is the caller's decision (:func:`dctsync.sweep.runner.uses_drag_surrogate`).
    A case whose terms the surrogate does not cover (it raises ``ValueError``) runs on the exact
    drag; its bound is NaN like every exact run's. With ``kinematics``, ``params``
    (:func:`group_parameters` with a study's drag fields written in) gives each row's element table and
    ``more_inputs`` the per-row values it was computed from besides the temperature and the speed
    (:func:`drag_cases`).
    """
    n = P.shape[0]
    temperature = np.broadcast_to(np.asarray(temperature_c, dtype=float), (n,))
    if kinematics is None:
        low, high = model.equilibrium_bracket() if model.kind.size else (0.0, 0.0)
        tables = drag_tables(transmission, model, temperature_c)
        dc, locked, speeds, engines = model.dc, float(model.locked_speed), model.sleeve_speed, model.engine_speed
    else:
        tables = group_tables(transmission, model, temperature_c, kinematics, params)
        dc, locked, low, high = kinematics.dc, kinematics.locked, kinematics.low, kinematics.high
        speeds, engines = kinematics.sleeve, kinematics.engine
    speeds, engines = (np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in (speeds, engines))
    cases = drag_cases(tables, dc, locked, low, high, (temperature, speeds), more_inputs)
    free_wheels = _free_wheels(cases.tables, model.kind, model.dk, cases.dc, model.on_idler, model.target_cone,
                               cases.locked, cases.low, cases.high)
    engine_tables, bounds = {}, {}
    if surrogate and model.kind.size:
        runs = np.bincount(cases.which, minlength=cases.first.size)
        # a case without a free-wheeling speed does not run; one with too few rows would not pay its build
        for j in np.flatnonzero((free_wheels[0] == FREE_WHEEL_OK) & (runs >= min_case_runs)):
            row = cases.first[j]
            case = case_model(model, cases.tables[j], cases.dc[j], float(temperature[row]), float(speeds[row]),
                              float(engines[row]), float(cases.locked[j]))
            try:
                approximate = surrogate_model(case)
            except ValueError:  # terms the surrogate does not cover: this case stays exact
                continue
            engine_tables[j], bounds[j] = approximate.table, surrogate_bound(approximate)
    status, initial, outcome, C, y = _run_cases(np.ascontiguousarray(P), cases, free_wheels, model.kind, model.dk,
                                                model.on_idler, model.target_cone, float(rtol), engine_tables)
    bound_of = np.full(cases.first.size, np.nan)
    bound_of[list(bounds)] = list(bounds.values())
    return GroupRun(status, initial, outcome, C, y, bound_of[cases.which])


def case_model(model: ShiftDragModel, table: np.ndarray, dc: np.ndarray, temperature_c: float, sleeve_speed: float,
               engine_speed: float, locked_speed: float) -> ShiftDragModel:
    """The drag model of one case of ``model``'s group, its element rows taken from the case's drag table.

    ``table`` is a row of :func:`group_tables` (or :func:`drag_tables`): its first rows are the
    element table, padded to the table's width; the model folds its own table from them again.
    """
    n, columns = model.params.shape
    return dataclasses.replace(model, params=np.array(table[:n, :columns]), dc=np.array(dc),
                               temperature_c=temperature_c, sleeve_speed=sleeve_speed, engine_speed=engine_speed,
                               locked_speed=locked_speed)


def phase_flags(C: np.ndarray) -> dict[str, np.ndarray]:
    """Extra per-run columns: ``direct_pass`` (teeth met a gap, no dog indexing) and ``apex_crossings``."""
    indexing = C[:, hybrid.C_ENTRY_TIME + hybrid.DOG_INDEXING] >= 0.0
    engaging = C[:, hybrid.C_ENTRY_TIME + hybrid.ENGAGEMENT] >= 0.0
    return {"direct_pass": engaging & ~indexing, "apex_crossings": np.nan_to_num(C[:, hybrid.C_CONTACTS]).astype(np.int64)}
