"""One synchroniser engagement: :func:`simulate_shift` and its :class:`ShiftResult`.

The runner turns a transmission and a shift into the engine's parameter vector, runs one of the
two integrators, and turns the result into events, a trace (pandas DataFrame) and metrics,
including the classical Socin & Walters estimate beside the simulation (paper eqs 21–23, with the
½ of eq 23 restored).

Here: the runner, its argument checks and its caches (:func:`simulate_shift`, ``_prepare``, ``_drag_model``,
:func:`shift_parameters`). Its rooms, re-exported here: :mod:`dctsync.shift_result` (the result and why a metric
is undefined), :mod:`dctsync.metrics` (the metrics rows, the classical estimate), :mod:`dctsync.traces` (the
trace and its resampling), :mod:`dctsync.force_laws` (the actuator's force law and input checks).
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from dctsync import _validation as check
from dctsync import cone_friction, cooling, operating, thermal
from dctsync._text import NOT_APPLICABLE  # noqa: F401  (where the report finds it beside undefined_reason)
from dctsync.drag_model import _build_drag_model, at_temperature, fluid_entries
from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.force_laws import (  # noqa: F401  (re-exported: these were dctsync.shift's)
    DOG_ALIGNMENT_ALLOWED,
    _force_profile_copy,
    check_dog_alignment,
    check_sleeve_force,
    force_law,
    force_law_slots,
    force_profile_record,
    sleeve_force_allowed,
)
from dctsync.metrics import (  # noqa: F401  (re-exported: these were dctsync.shift's)
    _THERMAL_LIMIT_NAMES,
    DESIGN_DRAG,
    DOG_CONTACT_METRICS,
    METRIC_NAMES,
    _engagement_row,
    _events,
    _metrics,
    _metrics_rows,
    metrics_table,
    socin_walters,
)
from dctsync.reflection import (
    RPM,
    NoEquilibriumError,
    solve_free_wheel,
)
from dctsync.shift_result import (  # noqa: F401  (re-exported: these were dctsync.shift's)
    MEASURED_FROM_PHASE,
    ShiftResult,
    _Deferred,
    _within,
    phase_reached,
    undefined_reason,
)
from dctsync.surrogate import should_use_surrogate, surrogate_bound, surrogate_model
from dctsync.synchroniser import (_chamfer_force_factors_kernel, _chamfer_torque_kernel, _cone_torque_kernel,
                                  dog_contact_slots, ring_contact_slots)
from dctsync.traces import (  # noqa: F401  (re-exported: these were dctsync.shift's)
    MAX_RESAMPLED_ROWS,
    PRE_EVENT_NUDGE_S,
    _trace,
    unique_times,
)
from dctsync.sections import Actuator
from dctsync.transmission import Transmission
from dctsync.validity import friction_law_notes, friction_law_peak_notes, validity_plan

RTOL = {"compiled": 1e-10, "reference": 1e-10}
MAX_RECORDS = 20_000


#: Start speeds of the target idler a run accepts [rpm].
INITIAL_SPEED_RANGE_RPM = (-20000.0, 20000.0)


def shift_parameters(transmission: Transmission, target: int, sleeve_speed: float, *, sleeve_force_n=None,
                     dog_alignment=0.5, drag=None, time_limit_s=0.5, actuator: Actuator | None = None,
                     temperature_c: float = 40.0) -> np.ndarray:
    """The engine's parameter vector ``P`` for one engagement (see :mod:`dctsync.engine.model`).

    ``actuator`` (default the transmission's) gives the mass, damping, force and force law; ``temperature_c``
    [°C] is the oil's, which the cone friction law reads (:mod:`dctsync.cone_friction`).
    """
    gear = transmission.gear(target)
    sync = gear.synchroniser
    actuator = transmission.actuator if actuator is None else actuator
    force = actuator.sleeve_force_n if sleeve_force_n is None else sleeve_force_n
    P = np.zeros(hybrid.N_PARAMS)
    ring_angle = math.radians(sync.chamfer_angle_deg)
    dog_angle = math.radians(sync.dog_chamfer_angle_deg)
    a_ring, b_ring = _chamfer_force_factors_kernel(sync.chamfer_friction, ring_angle)
    a_dog, b_dog = _chamfer_force_factors_kernel(sync.dog_chamfer_friction, dog_angle)
    cone_angle = math.radians(sync.cone_angle_deg)
    P[hybrid.P_FORCE] = force
    P[hybrid.P_MASS] = actuator.sleeve_mass_kg
    P[hybrid.P_DAMPING] = actuator.sleeve_damping_n_s_m
    P[hybrid.P_INERTIA] = gear.reflected_inertia_kgm2
    P[hybrid.P_SLEEVE_SPEED] = sleeve_speed
    P[hybrid.P_CONE] = _cone_torque_kernel(force, sync.n_cones, sync.cone_friction, sync.mean_cone_radius, cone_angle)
    P[hybrid.P_CONE_STATIC] = _cone_torque_kernel(force, sync.n_cones, sync.cone_static_friction, sync.mean_cone_radius, cone_angle)
    P[hybrid.P_INDEX] = _chamfer_torque_kernel(force, sync.chamfer_radius, sync.chamfer_friction, ring_angle)
    P[hybrid.P_X_CONE] = sync.cone_contact_mm / 1000.0
    P[hybrid.P_X_CHAMFER] = sync.chamfer_contact
    P[hybrid.P_PLAY] = sync.ring_play_angle
    P[hybrid.P_R_RING] = sync.chamfer_radius
    P[hybrid.P_TAN_RING] = math.tan(ring_angle)
    P[hybrid.P_A_RING], P[hybrid.P_B_RING] = a_ring, b_ring
    P[hybrid.P_X_DOG] = sync.dog_contact_mm / 1000.0
    P[hybrid.P_R_DOG] = sync.dog_radius
    P[hybrid.P_TAN_DOG] = math.tan(dog_angle)
    P[hybrid.P_A_DOG], P[hybrid.P_B_DOG] = a_dog, b_dog
    P[hybrid.P_DOG_INDEX] = _chamfer_torque_kernel(force, sync.dog_radius, sync.dog_chamfer_friction, dog_angle)
    P[hybrid.P_PITCH] = 2.0 * math.pi / sync.dog_teeth
    P[hybrid.P_WINDOW_HALF] = 0.5 * sync.dog_window_fraction
    P[hybrid.P_CLASH_SLIP] = sync.clash_slip_rpm * RPM
    P[hybrid.P_ENGAGE_TRAVEL] = sync.engagement_travel_mm / 1000.0
    force_law_slots(actuator, P)
    cone_friction.friction_slots(sync, temperature_c, P[hybrid.P_MU_FIRST:hybrid.P_MU_FIRST + cone_friction.N_SLOTS])
    P[hybrid.P_DOG_STIFFNESS], P[hybrid.P_DOG_DAMPING], P[hybrid.P_DOG_MAX_STEP] = dog_contact_slots(
        sync, actuator.sleeve_mass_kg, gear.reflected_inertia_kgm2)
    P[hybrid.P_RING_STIFFNESS], P[hybrid.P_RING_DAMPING], P[hybrid.P_RING_MAX_STEP] = ring_contact_slots(
        sync, actuator.sleeve_mass_kg)
    _run_slots(P, dog_alignment, drag, time_limit_s)
    return P


def _run_slots(P: np.ndarray, dog_alignment: float, drag, time_limit_s: float, flow_changes: tuple = (),
               initial_film: float = -1.0) -> None:
    """The slots of ``P`` that neither the transmission nor the actuator fix (:func:`shift_parameters`): the
    run's, and the open clutch's flow schedule and initial film (:func:`dctsync.cooling.film_slots`)."""
    P[hybrid.P_ALIGNMENT] = dog_alignment
    P[hybrid.P_TIME_LIMIT] = time_limit_s
    P[hybrid.P_CONSTANT_FLAG] = 0.0 if drag is None else 1.0
    P[hybrid.P_CONSTANT_DRAG] = 0.0 if drag is None else drag
    cooling.film_slots(P, flow_changes, initial_film)


def simulate_shift(transmission: Transmission, shift: str, temperature_c: float = 40.0,
                   output_speed_rpm: float | None = None, *, engine_speed_rpm=None, vehicle_speed_kmh=None,
                   sleeve_force_n=None, force_profile=None, initial_target_speed_rpm=None, dog_alignment=0.5,
                   drag=None, engine="compiled", record=True, time_limit_s=0.5, surrogate=None,
                   open_flow_l_min=None, flow_changes=(), initial_film="steady") -> ShiftResult:
    """Simulate one synchroniser engagement through phases I–VI.

    The operating point is one of ``output_speed_rpm``, ``engine_speed_rpm`` or ``vehicle_speed_kmh``
    (:func:`dctsync.operating.output_speed_rpm`); none gives a sleeve at 1500 rpm, the paper's, at
    which the reference sleeve force is calibrated. An operating point that puts the engine outside
    ``[engine.idle_speed_rpm, engine.max_speed_rpm]`` before or after the shift is refused.

    Parameters
    ----------
    transmission : Transmission
    shift : str
        ``"FROM-TO"``, e.g. ``"4-3"``: gear 4 engaged, gear 3 synchronised. The two gears must
        sit on different input shafts.
    temperature_c : float
        Oil temperature [°C].
    output_speed_rpm : float, optional
        Speed of the target gear's output shaft, which carries the sleeve [rpm]; constant during
        the engagement (the vehicle's inertia dominates).
    engine_speed_rpm : float, optional
        Engine speed in the engaged gear [rpm], instead of ``output_speed_rpm``.
    vehicle_speed_kmh : float, optional
        Vehicle speed [km/h] (through the tyre's rolling radius and the final drive), instead.
    sleeve_force_n : float, optional
        Settled actuator force [N]; the transmission's when omitted.
    force_profile : str or dict, optional
        The actuator's force law (:func:`force_law`): ``"constant"``, ``"ramp"``, ``"first_order"``,
        ``"table"`` or a mapping such as ``{"law": "ramp", "rise_time_s": 0.005}``; the
        transmission's when omitted (docs/actuator.md).
    initial_target_speed_rpm : float, optional
        Target idler speed when the sleeve starts [rpm]; the free-wheeling speed when omitted.
    dog_alignment : float
        Position of the sleeve tooth relative to the gear's dog-tooth gap centre when its tip
        reaches the chamfer apexes, as a fraction of the tooth pitch in [0, 1): 0 is a gap centre,
        0.5 (default) tip on tip (the flank is then chosen by the way the slip carries the gear).
        It drifts with the slip while the sleeve descends (docs/engine.md).
    drag : float, optional
        A constant drag at the idler [N m] (positive accelerates it) instead of the drag model,
        for verification and the classical comparison.
    engine : {"compiled", "reference"}
        Integrator.
    record : bool
        Keep the trace (a DataFrame); metrics are computed either way.
    time_limit_s : float
        The run ends as ``timeout`` if not engaged by then [s].
    surrogate : bool, optional
        The engine's drag from the piecewise Chebyshev surrogate of the case (:mod:`dctsync.surrogate`,
        error within its stated bound) instead of the exact terms: ``None`` (default) lets the policy
        decide (summary-only compiled runs of a case that has already cost the exact engine one
        surrogate build, :func:`dctsync.surrogate.should_use_surrogate`; never a single run, never a
        recorded one); ``True`` always, ``False`` never. :attr:`ShiftResult.drag_surrogate_bound_nm`
        says whether it was used. An open clutch whose film fills and drains in time (below) stays exact
        in it, at the film state the engine carries.
    open_flow_l_min : float, optional
        Flow to the open pack [L/min] from the start (before any change), its film steady with it and the
        target side free-wheeling; its cooling strategy's at ``temperature_c`` when omitted.
    flow_changes : sequence of (float, float), optional
        Changes of that flow in time: ``(time_s, flow_l_min)`` pairs, times relative to the shift's start
        (the sleeve starts at 0) and increasing, at most 8; a change before 0 starts the run there, the
        sleeve waiting in neutral (phase "0") while the film drains or fills. For example ``[(-0.5, 0.0)]``
        cuts the flow half a second before the shift. The ``corrected`` variant's film only.
    initial_film : {"steady", "full", "empty"}
        The open clutch's film at the start: steady with the open flow at the start speed, or a full or dry
        gap (the film then moves from there: ``corrected`` with ``film = "dynamic"`` only).

    Returns
    -------
    ShiftResult
    """
    key = (id(transmission), shift, temperature_c, output_speed_rpm, engine_speed_rpm, vehicle_speed_kmh,
           sleeve_force_n, force_profile, initial_target_speed_rpm, dog_alignment, drag, engine, time_limit_s,
           open_flow_l_min, initial_film, *(flow_changes if isinstance(flow_changes, tuple) else [flow_changes]))
    try:
        prepared = _PREPARED[key]
    except (KeyError, TypeError):  # TypeError: an unhashable argument (a mapping, an array), never cached
        prepared = None
    if prepared is None or prepared.transmission is not transmission:
        prepared = _prepare(transmission, shift, temperature_c, output_speed_rpm, engine_speed_rpm, vehicle_speed_kmh,
                            sleeve_force_n, force_profile, initial_target_speed_rpm, dog_alignment, drag, engine,
                            time_limit_s, open_flow_l_min, flow_changes, initial_film)
        if _PLAIN_TYPES.issuperset(map(type, key[1:])):
            if len(_PREPARED) >= _PREPARED_SIZE:
                _PREPARED.clear()
            _PREPARED[key] = prepared
    record = check.flag("record", record)
    model, P = prepared.model, prepared.P.copy()  # the entry's stays as built whatever an integrator does
    if engine == "compiled":
        integrator = compiled
    else:  # (scipy.integrate, which the reference engine needs, loads in ~0.5 s: only for it)
        from dctsync.engine import reference as integrator
    if surrogate is not None and not isinstance(surrogate, (bool, np.bool_)):
        raise ValueError(f"surrogate = {check.echo(surrogate)}: must be True, False or None (the policy)")
    use = None
    if engine == "compiled" and drag is None and (surrogate is True or (surrogate is None and not record)):
        use = _surrogate_use(model)
        if surrogate is True and use[3] is None:
            use[3] = surrogate_model(model)
    arrays, bound = prepared.arrays, None
    if use is not None and use[3] is not None:
        arrays, bound = use[3].arrays, surrogate_bound(use[3])
    exact = use is not None and bound is None
    # not the first run's time (it may include compiling the engine): a new case's first run reads no clock
    started = time.process_time() if exact and use[1] else None
    outcome, C, final_state, times, states, phases, n = integrator.simulate(
        prepared.initial_speed, P, arrays, RTOL[engine], prepared.atol, bool(record), MAX_RECORDS)
    if exact:  # rent or buy: build once the exact runs of this case have cost one build
        use[1] += 1
        if started is not None:
            use[2] += time.process_time() - started
        if should_use_surrogate(use[1], exact_cpu_s=use[2]):
            use[3] = surrogate_model(model)
    row = _engagement_row(P, C, final_state, int(outcome), *prepared.row_constants)
    notes = list(prepared.notes)
    synchroniser = prepared.transmission.gear(prepared.target).synchroniser
    if synchroniser.cone_friction_law != "constant":  # the law's range also at the ring chamfers' peak (the first bump)
        notes += friction_law_peak_notes(synchroniser, prepared.temperature_c, prepared.initial_speed,
                                         P[hybrid.P_SLEEVE_SPEED], P[hybrid.P_FORCE], C[hybrid.C_RING_PEAK_FORCE])
    result = ShiftResult(
        shift=prepared.shift, target_gear=prepared.target, engaged_gear=prepared.engaged,
        temperature_c=prepared.temperature_c, engine=engine, outcome=hybrid.OUTCOMES[int(outcome)],
        reason=hybrid.REASONS[int(C[hybrid.C_REASON])], events=_Deferred(_events, C), metrics=_Deferred(_metrics, row),
        extrapolation_reasons=notes, thermal_limit=_THERMAL_LIMIT_NAMES[int(row[-1])],
        force_profile=_force_profile_copy(prepared.force_profile), drag_surrogate_bound_nm=bound,
        final_slip_rpm=float(final_state[hybrid.OMEGA] - P[hybrid.P_SLEEVE_SPEED]) / RPM,
        open_clutch=_Deferred(cooling.film_summary, model, transmission, P, C, prepared.initial_speed, final_state,
                              prepared.open_flow_l_min, prepared.flow_changes),
    )
    if record:
        result.trace = _trace(model, P, C, times[:n], states[:n], phases[:n], drag is not None,
                              lambda at, rows: cooling.film_columns(model, transmission, P, C, at, rows,
                                                                    prepared.open_flow_l_min))
    return result


@dataclass(frozen=True)
class _Prepared:
    """Everything of a :func:`simulate_shift` call that its arguments fix: checked once, kept in :data:`_PREPARED`."""

    transmission: Transmission  # held, so the id in the key cannot be reused while the entry lives
    shift: str
    engaged: int
    target: int
    temperature_c: float
    model: object
    arrays: tuple
    initial_speed: float
    P: np.ndarray
    atol: np.ndarray
    notes: tuple
    force_profile: dict
    #: The scalar arguments of :func:`_engagement_row` after P, C, y and the outcome.
    row_constants: tuple
    open_flow_l_min: float  # the open pack's flow at the start [L/min]
    flow_changes: tuple  # ((time_s, flow_l_min), ...)


#: Prepared calls by their arguments (:func:`simulate_shift`). Only calls whose arguments are all of
#: :data:`_PLAIN_TYPES` are stored; a later call hits an entry only with equal arguments, which every
#: check reads as the same floats (an equal ``numpy.float64`` or ``1`` for ``1.0`` prepares the same run).
_PREPARED: dict = {}
_PREPARED_SIZE = 256
_PLAIN_TYPES = frozenset((str, int, float, type(None)))


#: The temperature-free half of :func:`_prepare`'s checks by its arguments but the temperature (as :data:`_PREPARED`).
_CHECKED: dict = {}


def clear_caches() -> None:
    """Forget every call, model, case and parameter vector :func:`simulate_shift` keeps (a test that patches what
    builds them clears them before and after; results never depend on them)."""
    for cache in (_PREPARED, _CHECKED, _MODELS, _CASES, _SURROGATE_USES):
        cache.clear()


def _check_arguments(transmission, shift, temperature_c, output_speed_rpm, engine_speed_rpm, vehicle_speed_kmh,
                     sleeve_force_n, force_profile, dog_alignment, drag, engine, time_limit_s, open_flow_l_min,
                     flow_changes, initial_film):
    """The checks of :func:`_prepare` that do not depend on the temperature, in its order (the temperature's
    among them, so a call with several bad arguments is refused for the same first one)."""
    engaged, target = transmission.shift_pair(shift)
    transmission.check_temperature(temperature_c, one=True)
    output_speed_rpm = operating._output_speed_rpm(transmission, engaged, target, engine_speed_rpm, vehicle_speed_kmh,
                                                   output_speed_rpm)
    actuator = force_law(transmission, force_profile)
    if sleeve_force_n is not None:
        sleeve_force_n = check_sleeve_force(sleeve_force_n)
    dog_alignment = check_dog_alignment(dog_alignment)
    if drag is not None:
        drag = _within("drag", drag, -1000.0, 1000.0, "N m")
    time_limit_s = _within("time_limit_s", time_limit_s, 1e-3, 10.0, "s")
    if not isinstance(engine, str) or engine not in ("compiled", "reference"):
        raise ValueError(f"engine = {check.echo(engine)}: must be 'compiled' or 'reference'")
    if open_flow_l_min is not None:
        open_flow_l_min = cooling.check_open_flow(open_flow_l_min)
    changes = cooling.flow_schedule(flow_changes)
    dynamic = cooling.film_is_dynamic(transmission, target) and drag is None
    if changes and not dynamic:
        raise ValueError("flow_changes: only a film that fills and drains in time answers a change of the flow "
                         "(model_variant = 'corrected', the open pack's film = 'dynamic', and the drag model's drag)")
    film_start = cooling.initial_film_state(transmission, target, initial_film)
    return (engaged, target, output_speed_rpm, actuator, sleeve_force_n, dog_alignment, drag, time_limit_s,
            open_flow_l_min, changes, dynamic, film_start)


def _prepare(transmission, shift, temperature_c, output_speed_rpm, engine_speed_rpm, vehicle_speed_kmh,
             sleeve_force_n, force_profile, initial_target_speed_rpm, dog_alignment, drag, engine, time_limit_s,
             open_flow_l_min=None, flow_changes=(), initial_film="steady"):
    """Check the arguments of :func:`simulate_shift` (each refusal its own line) and build the run's inputs."""
    arguments = (shift, temperature_c, output_speed_rpm, engine_speed_rpm, vehicle_speed_kmh, sleeve_force_n,
                 force_profile, dog_alignment, drag, engine, time_limit_s, open_flow_l_min, flow_changes, initial_film)
    key = (id(transmission), shift, *arguments[2:-2], initial_film,  # all but the temperature, as simulate_shift's
           *(flow_changes if isinstance(flow_changes, tuple) else [flow_changes]))
    plain = _PLAIN_TYPES.issuperset(map(type, key[1:]))  # (a True is never taken for a stored 1)
    checked = _CHECKED.get(key) if plain else None
    if checked is None or checked[0] is not transmission:
        checked = (transmission, *_check_arguments(transmission, *arguments))
        if plain:
            if len(_CHECKED) >= _PREPARED_SIZE:
                _CHECKED.clear()
            _CHECKED[key] = checked
    (engaged, target, output_speed_rpm, actuator, sleeve_force_n, dog_alignment, drag, time_limit_s, open_flow_l_min,
     changes, _, film_start) = checked[1:]
    temperature_c = transmission.check_temperature(temperature_c, one=True)
    start_flow = (open_flow_l_min if open_flow_l_min is not None
                  else transmission.clutches[cooling.open_pack(transmission, target)[0]].cooling.open_flow(
                      temperature_c, transmission.fluid_model))
    sleeve_speed = output_speed_rpm * RPM
    model, free_wheel, notes, parameters = _drag_model(transmission, target, engaged, sleeve_speed, temperature_c,
                                                       open_flow_l_min)
    if initial_target_speed_rpm is None:
        if isinstance(free_wheel, NoEquilibriumError):
            raise free_wheel
        initial_speed = free_wheel
    else:
        initial_speed = _within("initial_target_speed_rpm", initial_target_speed_rpm, *INITIAL_SPEED_RANGE_RPM, "rpm") * RPM
    P = _parameters(transmission, target, sleeve_speed, sleeve_force_n, float(dog_alignment), drag, time_limit_s,
                    actuator, parameters, temperature_c, changes, film_start)
    energy_scale = 0.5 * P[hybrid.P_INERTIA] * (initial_speed - sleeve_speed) ** 2
    if initial_speed not in notes:  # the fluid and range checks cost more than the engine: once per start speed
        if len(notes) >= _NOTES_PER_MODEL:
            notes.clear()
        notes[initial_speed] = _case(transmission, target, engaged, sleeve_speed, temperature_c,
                                     open_flow_l_min)[4].notes(temperature_c, initial_speed)
    synchroniser = transmission.gear(target).synchroniser
    run_notes = tuple(notes[initial_speed])
    if synchroniser.cone_friction_law != "constant":  # the law's stated range, at this run's slip and force
        run_notes += tuple(friction_law_notes(synchroniser, temperature_c, initial_speed, sleeve_speed, P[hybrid.P_FORCE]))
    row_constants = (float(synchroniser.cone_area_mm2), float(model.engine_speed), model.variant == "paper",
                     float(model.target_ratio), *thermal.thermal_constants(synchroniser))
    return _Prepared(transmission=transmission, shift=f"{engaged}-{target}", engaged=engaged, target=target,
                     temperature_c=temperature_c, model=model, arrays=model.arrays, initial_speed=initial_speed, P=P,
                     atol=hybrid.absolute_tolerances(sleeve_speed, energy_scale), notes=run_notes,
                     force_profile=force_profile_record(actuator), row_constants=row_constants,
                     open_flow_l_min=float(start_flow), flow_changes=changes)


#: Surrogate bookkeeping by drag model: ``id -> [model, exact runs, their kernel CPU after the first [s],
#: surrogate model or None]``.
_SURROGATE_USES: dict = {}


def _surrogate_use(model):
    entry = _SURROGATE_USES.get(id(model))
    if entry is None or entry[0] is not model:
        if len(_SURROGATE_USES) >= _MODEL_CACHE_SIZE:
            _SURROGATE_USES.clear()
        entry = _SURROGATE_USES[id(model)] = [model, 0, 0.0, None]
    return entry


_MODELS = OrderedDict()
_MODEL_CACHE_SIZE = 128
_NOTES_PER_MODEL = 64


def _drag_model(transmission, target, engaged, sleeve_speed, temperature_c, open_flow_l_min=None):
    """The shift's drag model, free-wheeling speed (or the error saying there is none), its validity
    notes by start speed (``{speed: notes}``, filled by :func:`simulate_shift`) and its parameter
    vectors by force (``{force: P}``, filled by :func:`_parameters`), cached.

    Transmissions are immutable, so the key holds the object itself (not only its id).
    """
    key = (id(transmission), target, engaged, sleeve_speed, temperature_c, open_flow_l_min)
    entry = _MODELS.get(key)
    if entry is not None and entry[0] is transmission:
        _MODELS.move_to_end(key)
        return entry[1:]
    # _prepare checked the temperature and the sleeve speed: the unchecked path builds the model
    case = _case(transmission, target, engaged, sleeve_speed, temperature_c, open_flow_l_min)
    template, entries = case[1], case[2]
    if template.temperature_c == temperature_c:
        model = template
    elif entries is None or entries is _UNCHECKED:
        model = _build_drag_model(transmission, target, engaged, sleeve_speed, temperature_c,
                                  open_flow_l_min=open_flow_l_min)
        if entries is _UNCHECKED:  # the case's second temperature: the map is checked on its full build
            case[2] = fluid_entries(transmission, template, model, open_flow_l_min)
    else:
        model = at_temperature(template, transmission, temperature_c, entries, open_flow_l_min)
    try:
        free_wheel = solve_free_wheel(model)
    except NoEquilibriumError as error:
        free_wheel = error
    _MODELS[key] = entry = (transmission, model, free_wheel, {}, case[3])
    if len(_MODELS) > _MODEL_CACHE_SIZE:
        _MODELS.popitem(last=False)
    return entry[1:]


#: What a case fixes whatever the oil's temperature, by ``(id(transmission), target, engaged, sleeve speed, open
#: flow)``: ``[transmission, its first model, that model's temperature entries (:func:`dctsync.drag_model.fluid_entries`;
#: None: no fast path; :data:`_UNCHECKED` until a second temperature's full build checks them, so a case run at one
#: temperature pays no extra build), {force: P at that model's temperature}, its validity plan
#: (:func:`dctsync.validity.validity_plan`)]``.
_CASES = OrderedDict()
_UNCHECKED = object()


def _case(transmission, target, engaged, sleeve_speed, temperature_c, open_flow_l_min):
    key = (id(transmission), target, engaged, sleeve_speed, open_flow_l_min)
    entry = _CASES.get(key)
    if entry is not None and entry[0] is transmission:
        _CASES.move_to_end(key)
        return entry
    model = _build_drag_model(transmission, target, engaged, sleeve_speed, temperature_c, open_flow_l_min=open_flow_l_min)
    _CASES[key] = entry = [transmission, model, _UNCHECKED, {}, validity_plan(transmission, model)]
    if len(_CASES) > _MODEL_CACHE_SIZE:
        _CASES.popitem(last=False)
    return entry


def _parameters(transmission, target, sleeve_speed, sleeve_force_n, dog_alignment, drag, time_limit_s, actuator,
                cache: dict, temperature_c, flow_changes=(), initial_film=-1.0) -> np.ndarray:
    """:func:`shift_parameters`, the slots the transmission and actuator fix kept in ``cache`` (the case's, by
    force) when the actuator is the transmission's; the temperature's slot (the cone friction law's, the only
    one it sets) and the run's slots written afresh."""
    if actuator is not transmission.actuator:
        P = shift_parameters(transmission, target, sleeve_speed, sleeve_force_n=sleeve_force_n,
                             dog_alignment=dog_alignment, drag=drag, time_limit_s=time_limit_s, actuator=actuator,
                             temperature_c=temperature_c)
        _run_slots(P, dog_alignment, drag, time_limit_s, flow_changes, initial_film)
        return P
    if sleeve_force_n not in cache:
        if len(cache) >= _NOTES_PER_MODEL:
            cache.clear()
        cache[sleeve_force_n] = shift_parameters(transmission, target, sleeve_speed, sleeve_force_n=sleeve_force_n,
                                                 actuator=actuator, temperature_c=temperature_c)
    P = cache[sleeve_force_n].copy()
    P[hybrid.P_MU_FIRST + cone_friction.TEMPERATURE] = temperature_c
    _run_slots(P, dog_alignment, drag, time_limit_s, flow_changes, initial_film)
    return P




