"""One synchroniser engagement: :func:`simulate_shift` and its :class:`ShiftResult`.

The runner turns a transmission and a shift into the engine's parameter vector, runs one of the
two integrators, and turns the result into events, a trace (pandas DataFrame) and metrics,
including the classical Socin & Walters estimate beside the simulation (paper eqs 21–23, with the
½ of eq 23 restored).
"""

from __future__ import annotations

import math
import operator
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numba
import numpy as np
from pydantic import ValidationError

from dctsync import _validation as check
from dctsync import cooling, operating, thermal
from dctsync._config import pydantic_problems
from dctsync._text import NOT_APPLICABLE  # noqa: F401  (where the report finds it beside undefined_reason)
from dctsync._units import with_units
from dctsync.drag_model import _build_drag_model
from dctsync.engine import compiled, reference
from dctsync.engine import model as hybrid
from dctsync.reflection import (
    COMPONENTS,
    RELATIVE_COMPONENTS,
    RPM,
    NoEquilibriumError,
    _breakdown_over_speeds,
    solve_free_wheel,
)
from dctsync.surrogate import should_use_surrogate, surrogate_bound, surrogate_model
from dctsync.synchroniser import _chamfer_force_factors_kernel, _chamfer_torque_kernel, _cone_torque_kernel
from dctsync.transmission import FORCE_PROFILES, Actuator, Transmission, TransmissionError
from dctsync.validity import validity_notes

#: Drag that design handbooks assume when nothing better is known (Lechner & Naunheimer) [N m].
DESIGN_DRAG = 2.0

RTOL = {"compiled": 1e-10, "reference": 1e-10}
#: Speed matching shorter than this [s] (the gear started synchronous) has no meaningful mean
#: drag or power: NaN in both integrators, whose roundoff leaves 0 or ~1e-12 s.
MIN_MATCHING_TIME = 1e-9
MAX_RECORDS = 20_000
#: Most rows a fixed-step trace may have (:meth:`ShiftResult.resample`, ``--dt-ms``): about 380 MB of
#: CSV (833,338 rows measured 317 MB) and some 1 GB of memory while it is built; the finest step on a
#: run to the 0.5 s time limit would otherwise ask for 5,000,000 rows.
MAX_RESAMPLED_ROWS = 1_000_000
#: How far before an event the trace puts the state that precedes it [s] (see :func:`unique_times`):
#: 10 ns, ten times the resolution of pandas timestamps (whose conversion from float seconds can be
#: 1 ns off), so the times stay unique as a ``TimedeltaIndex`` too; 5e-7 of a 20 ms phase.
PRE_EVENT_NUDGE_S = 1e-8


def socin_walters(inertia, speed_change, cone_torque_value, drag_aiding, variant="corrected"):
    """Classical speed-matching time and cone energy with constant torques (paper eqs 21–23).

    ``t_s = I |dw| / (T_C + T_D)`` and ``W = I dw² / 2 - T_D |dw| t_s / 2`` where ``T_D`` is signed
    positive when the drag aids synchronisation. The printed eq 23 drops the ½: under constant
    deceleration the slip angle is ``|dw| t_s / 2``; ``variant="paper"`` keeps eq 23 as printed,
    ``W = I dw² / 2 - T_D |dw| t_s``.

    Parameters
    ----------
    inertia : float
        Reflected inertia [kg m²].
    speed_change : array_like
        Slip to remove [rad/s].
    cone_torque_value : float
        Cone torque [N m].
    drag_aiding : array_like
        Drag [N m], positive when it helps the cone.
    variant : {"corrected", "paper"}
        Slip angle of the drag energy: ½ |dw| t_s, or |dw| t_s as printed (eq 23).

    Returns
    -------
    tuple
        (time [s], energy [J]); NaN where the cone cannot win (``T_C + T_D <= 0``). The arguments are
        checked like every public function's (inertia above 0, cone torque at least 0, all finite).
    """
    if variant not in ("corrected", "paper"):
        raise ValueError(f"variant = {check.echo(variant)}: must be 'corrected' or 'paper'")
    checked = (check.positive("inertia", inertia), check.finite("speed_change", speed_change),
               check.non_negative("cone_torque_value", cone_torque_value), check.finite("drag_aiding", drag_aiding))
    inertia_b, dw, cone, drag = np.broadcast_arrays(*checked)
    time, energy = _socin_walters_over(inertia_b.ravel(), dw.ravel(), cone.ravel(), drag.ravel(), variant == "paper")
    # NaN where the cone cannot win is the answer; an infinite time or energy is an overflow
    check.no_overflow(time, inertia, speed_change, cone_torque_value, drag_aiding,
                      overflowed=np.isinf(time) | np.isinf(energy) | (np.isnan(energy) & ~np.isnan(time)))
    return time.reshape(dw.shape), energy.reshape(dw.shape)


@numba.njit(cache=True, error_model="numpy")
def _socin_walters_kernel(inertia, speed_change, cone_torque_value, drag_aiding, paper):
    """(time [s], energy [J]) of :func:`socin_walters` for floats; ``paper``: eq 23 as printed."""
    dw = abs(speed_change)
    net = cone_torque_value + drag_aiding
    time = inertia * dw / net if net > 0.0 else np.nan
    slip_angle = dw * time if paper else 0.5 * dw * time
    return time, 0.5 * inertia * (dw * dw) - drag_aiding * slip_angle


@numba.njit(cache=True)
def _socin_walters_over(inertia, speed_change, cone_torque_value, drag_aiding, paper):
    time = np.empty(inertia.shape[0])
    energy = np.empty(inertia.shape[0])
    for i in range(inertia.shape[0]):
        time[i], energy[i] = _socin_walters_kernel(inertia[i], speed_change[i], cone_torque_value[i], drag_aiding[i],
                                                   paper)
    return time, energy


class _Deferred:
    """A value still to build: ``function(*arguments)``, called once on first access (:class:`_OnAccess`)."""

    __slots__ = ("function", "arguments")

    def __init__(self, function, *arguments):
        self.function, self.arguments = function, arguments

    def __reduce__(self):  # picklable while deferred: the module-level function and its arrays
        return (_Deferred, (self.function, *self.arguments))


class _OnAccess:
    """A dataclass field (list or dict) that may be given as a :class:`_Deferred`, built when first read.

    :func:`simulate_shift` gives its events and metrics so: building their dicts is half of its Python
    time, which a caller that reads neither (a timing loop, a search on the outcome) never pays. Read,
    compared, copied or pickled, the field is the plain value it always was; omitted (or None), an empty one.
    """

    def __init__(self, empty):
        self.empty = empty

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, instance, owner=None):
        if instance is None:
            return None  # the dataclass default: __set__ makes it a new empty value
        value = instance.__dict__[self.name]
        if type(value) is _Deferred:
            value = instance.__dict__[self.name] = value.function(*value.arguments)
        return value

    def __set__(self, instance, value):
        instance.__dict__[self.name] = self.empty() if value is None else value


@dataclass
class ShiftResult:
    """Outcome, events, trace and metrics of one engagement (SI inside, units in names)."""

    shift: str
    target_gear: int
    engaged_gear: int
    temperature_c: float
    engine: str
    outcome: str
    reason: str
    events: list = _OnAccess(list)
    metrics: dict = _OnAccess(dict)
    trace: object = None  # pandas.DataFrame when recorded
    #: Why the drag was computed outside a model's declared validity (dctsync.validity); empty if not.
    extrapolation_reasons: list = field(default_factory=list)
    #: The thermal limit that binds (dctsync.thermal.THERMAL_LIMITS: "specific_friction_work" or
    #: "friction_power"); "" when none applies (no speed matching finished).
    thermal_limit: str = ""
    #: The actuator's force law and the parameters it reads (:func:`force_profile_record`).
    force_profile: dict = field(default_factory=lambda: {"law": "constant"})
    #: The stated error bound of the drag surrogate the engine used [N m] (``simulate_shift(surrogate=)``);
    #: None when the drag was the exact terms'.
    drag_surrogate_bound_nm: float | None = None
    #: The open clutch's oil in this shift (:func:`dctsync.cooling.film_summary`): its pack, film model, flow
    #: at the start and changes, the oil share of its gaps at the start and the end, the film's time constant.
    open_clutch: dict = field(default_factory=dict)

    def resample(self, dt_s: float):
        """The trace on a fixed time step, with the event rows kept (a DataFrame).

        Grid rows sit at exactly ``k * dt_s`` from 0 to the end of the run; each is interpolated
        linearly between the recorded rows of the phase it falls in (never across an event, where
        torques jump). The rows of :attr:`trace` at the events (a phase entered, the end) are kept
        unchanged between them; the ``event_row`` column tells them apart, so
        ``frame[~frame.event_row]`` is strictly fixed-step. Times are unique and increasing.

        Parameters
        ----------
        dt_s : float
            Time step [s], between 1e-7 and 0.01, and such that the trace has at most
            :data:`MAX_RESAMPLED_ROWS` rows (:meth:`resampled_rows`).
        """
        if self.trace is None:
            raise ValueError("resample needs the trace: simulate with record=True")
        dt_s = _within("dt_s", dt_s, 1e-7, 1e-2, "s")
        rows = self.resampled_rows(dt_s)
        if rows > MAX_RESAMPLED_ROWS:
            raise ValueError(f"dt_s = {dt_s:g}: the {self.events[-1]['time_s']:.4g} s run would give {rows:,} rows, more "
                             f"than the {MAX_RESAMPLED_ROWS:,} allowed; use dt_s of at least {self.finest_step_s():.2g} s")
        return resample_trace(self.trace, self.events, dt_s)

    def resampled_rows(self, dt_s: float) -> int:
        """Rows of :meth:`resample` on the step ``dt_s`` [s]: the grid from 0 to the end, and the events."""
        return int(math.floor(self.events[-1]["time_s"] / dt_s)) + 1 + len(self.events)

    def finest_step_s(self) -> float:
        """The smallest step [s] :meth:`resample` takes for this run (:data:`MAX_RESAMPLED_ROWS`), rounded up."""
        step = self.events[-1]["time_s"] / (MAX_RESAMPLED_ROWS - 1 - len(self.events))
        scale = 10.0 ** math.floor(math.log10(step))
        return max(math.ceil(step / scale * 10.0) / 10.0 * scale, 1e-7)

    @property
    def final_phase(self) -> str:
        """Label of the last phase entered before the run ended ("III", "VI", ...)."""
        return self.events[-2]["phase"] if len(self.events) > 1 else hybrid.PHASE_LABELS[1]

    def why_undefined(self, metric: str) -> str:
        """Why ``metrics[metric]`` has no value, for people (see :func:`undefined_reason`); "" when it has one."""
        if math.isfinite(self.metrics.get(metric, math.nan)) and phase_reached(metric, self.final_phase):
            return ""
        indexed = any(event["name"] == hybrid.PHASE_NAMES[hybrid.DOG_INDEXING] for event in self.events)
        return undefined_reason(metric, self.outcome, self.final_phase, self.metrics.get("speed_matching_time_s", math.nan),
                                dog_indexed=indexed)

    @property
    def thermal_limit_exceeded(self) -> bool:
        """Whether the cone material's specific friction work or power limit was exceeded (dctsync.thermal).

        The engagement is simulated to its end either way: :attr:`outcome` is the engine's.
        """
        return bool(self.metrics.get("thermal_limit_exceeded", False))

    @property
    def thermal_margin(self) -> float:
        """Smallest ``(limit - value) / limit`` over the thermal limits (negative: exceeded; NaN: none applies)."""
        return float(self.metrics.get("thermal_margin", math.nan))

    @property
    def extrapolated(self) -> bool:
        """Whether any drag of this shift was computed outside its model's validity range."""
        return bool(self.extrapolation_reasons)

    def to_dict(self) -> dict:
        """Outcome, events and metrics as plain JSON-ready values (no trace)."""
        def clean(value):
            if isinstance(value, float) and not math.isfinite(value):
                return None
            return value

        return {
            "shift": self.shift, "target_gear": self.target_gear, "engaged_gear": self.engaged_gear,
            "temperature_c": self.temperature_c, "engine": self.engine, "outcome": self.outcome,
            "reason": self.reason, "events": self.events,
            "extrapolated": self.extrapolated, "extrapolation_reasons": list(self.extrapolation_reasons),
            "thermal_limit": self.thermal_limit, "force_profile": dict(self.force_profile),
            "open_clutch": {key: (list(value) if isinstance(value, list) else clean(value))
                            for key, value in self.open_clutch.items()},
            "metrics": {key: clean(value) for key, value in self.metrics.items()},
        }


#: Metrics measured from a phase on (after unblocking: travel to the dog teeth, V): a run that ended
#: before it has none, though the kernel leaves the 0 it started from (data files keep that 0).
MEASURED_FROM_PHASE = {"max_slip_after_unblocking_rpm": "V", "slip_at_dog_contact_rpm": "V", "slip_at_lock_rpm": "VI"}
_PHASE_ORDER = ("I", "II", "III", "IV", "V", "VI")


def phase_reached(metric: str, final_phase: str) -> bool:
    """Whether a run that ended in ``final_phase`` reached the phase ``metric`` is measured from."""
    start = MEASURED_FROM_PHASE.get(metric)
    if start is None or final_phase not in _PHASE_ORDER:
        return True
    return _PHASE_ORDER.index(final_phase) >= _PHASE_ORDER.index(start)


def undefined_reason(metric: str, outcome: str, final_phase: str, speed_matching_time_s: float,
                     dog_indexed: bool | None = None) -> str:
    """Why a metric of a run is NaN, in words: ``"not reached: timeout at phase III"``.

    NaN in :attr:`ShiftResult.metrics` (and in data files) means the metric does not apply to the
    run: the phase it measures was not reached, the gear started synchronous (no speed matching to
    average over), the classical estimate has no solution because the drag outweighs the cone
    torque (``T_C + T_D <= 0``), or (``dog_indexed`` False) the sleeve teeth passed through the gap
    window without touching a dog chamfer, so there is no dog-chamfer contact to measure.
    """
    if metric in DOG_CONTACT_METRICS and final_phase == "VI" and dog_indexed is False:
        return "no dog-chamfer contact: the sleeve teeth passed through the gap window"
    if not math.isfinite(speed_matching_time_s) or not phase_reached(metric, final_phase):
        return f"not reached: {outcome.replace('_', ' ')} at phase {final_phase}"
    if speed_matching_time_s <= MIN_MATCHING_TIME:
        return "no speed matching to average over: the gear started synchronous"
    if metric.startswith("classical_"):
        return "no classical solution: the drag outweighs the cone torque (T_C + T_D <= 0)"
    return f"not defined: {outcome.replace('_', ' ')} at phase {final_phase}"


def _within(name, value, low, high, unit):
    number = check.one_number(name, value, f"a finite number between {low:g} and {high:g} {unit}")
    return float(check.in_range(name, number, low, high, unit))


#: Where the settled sleeve force's range comes from, named in every refusal of it.
SLEEVE_FORCE_FIELD = "actuator.sleeve_force_n"
#: Start speeds of the target idler a run accepts [rpm].
INITIAL_SPEED_RANGE_RPM = (-20000.0, 20000.0)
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

    ``None``: the transmission's; a name of :data:`dctsync.transmission.FORCE_PROFILES`: that law with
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


def shift_parameters(transmission: Transmission, target: int, sleeve_speed: float, *, sleeve_force_n=None,
                     dog_alignment=0.5, drag=None, time_limit_s=0.5, actuator: Actuator | None = None) -> np.ndarray:
    """The engine's parameter vector ``P`` for one engagement (see :mod:`dctsync.engine.model`).

    ``actuator`` (default the transmission's) gives the mass, damping, force and force law.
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
        says whether it was used. A film that fills and drains in time (below) is never a surrogate's.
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
    integrator = compiled if engine == "compiled" else reference
    if surrogate is not None and not isinstance(surrogate, (bool, np.bool_)):
        raise ValueError(f"surrogate = {check.echo(surrogate)}: must be True, False or None (the policy)")
    use = None
    if (engine == "compiled" and drag is None and not prepared.film_dynamic
            and (surrogate is True or (surrogate is None and not record))):
        use = _surrogate_use(model)
        if surrogate is True and use[3] is None:
            use[3] = surrogate_model(model)
    arrays, bound = prepared.arrays, None
    if use is not None and use[3] is not None:
        arrays, bound = use[3].arrays, surrogate_bound(use[3])
    started = time.process_time() if use is not None and bound is None else None
    outcome, C, final_state, times, states, phases, n = integrator.simulate(
        prepared.initial_speed, P, arrays, RTOL[engine], prepared.atol, bool(record), MAX_RECORDS)
    if started is not None:  # rent or buy: build once the exact runs of this case have cost one build
        use[1] += 1
        if use[1] > 1:  # not the first run's time: it may include compiling the engine
            use[2] += time.process_time() - started
        if should_use_surrogate(use[1], exact_cpu_s=use[2]):
            use[3] = surrogate_model(model)
    row = _engagement_row(P, C, final_state, int(outcome), *prepared.row_constants)
    result = ShiftResult(
        shift=prepared.shift, target_gear=prepared.target, engaged_gear=prepared.engaged,
        temperature_c=prepared.temperature_c, engine=engine, outcome=hybrid.OUTCOMES[int(outcome)],
        reason=hybrid.REASONS[int(C[hybrid.C_REASON])], events=_Deferred(_events, C), metrics=_Deferred(_metrics, row),
        extrapolation_reasons=list(prepared.notes), thermal_limit=_THERMAL_LIMIT_NAMES[int(row[-1])],
        force_profile=_force_profile_copy(prepared.force_profile), drag_surrogate_bound_nm=bound,
        open_clutch=cooling.film_summary(model, transmission, P, C, prepared.initial_speed, final_state,
                                         prepared.open_flow_l_min, prepared.flow_changes),
    )
    if record:
        result.trace = _trace(model, P, C, times[:n], states[:n], phases[:n], drag is not None,
                              lambda at, rows: cooling.film_columns(model, transmission, P, C, at, rows,
                                                                    prepared.open_flow_l_min))
    return result


def _force_profile_copy(record: dict) -> dict:
    """A fresh :func:`force_profile_record` (callers may edit theirs): only a table law holds lists."""
    if record["law"] != "table":
        return dict(record)
    return {key: (list(value) if isinstance(value, list) else value) for key, value in record.items()}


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
    film_dynamic: bool  # the engine integrates the open clutch's film (no surrogate)


#: Prepared calls by their arguments (:func:`simulate_shift`). Only calls whose arguments are all of
#: :data:`_PLAIN_TYPES` are stored; a later call hits an entry only with equal arguments, which every
#: check reads as the same floats (an equal ``numpy.float64`` or ``1`` for ``1.0`` prepares the same run).
_PREPARED: dict = {}
_PREPARED_SIZE = 256
_PLAIN_TYPES = frozenset((str, int, float, type(None)))


def _prepare(transmission, shift, temperature_c, output_speed_rpm, engine_speed_rpm, vehicle_speed_kmh,
             sleeve_force_n, force_profile, initial_target_speed_rpm, dog_alignment, drag, engine, time_limit_s,
             open_flow_l_min=None, flow_changes=(), initial_film="steady"):
    """Check the arguments of :func:`simulate_shift` (each refusal its own line) and build the run's inputs."""
    engaged, target = transmission.shift_pair(shift)
    temperature_c = transmission.check_temperature(temperature_c, one=True)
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
                    actuator, parameters, changes, film_start)
    energy_scale = 0.5 * P[hybrid.P_INERTIA] * (initial_speed - sleeve_speed) ** 2
    if initial_speed not in notes:  # the fluid and range checks cost more than the engine: once per start speed
        if len(notes) >= _NOTES_PER_MODEL:
            notes.clear()
        notes[initial_speed] = validity_notes(transmission, model, initial_speed)
    synchroniser = transmission.gear(target).synchroniser
    row_constants = (float(synchroniser.cone_area_mm2), float(model.engine_speed), model.variant == "paper",
                     float(model.target_ratio), *thermal.thermal_constants(synchroniser))
    return _Prepared(transmission=transmission, shift=f"{engaged}-{target}", engaged=engaged, target=target,
                     temperature_c=temperature_c, model=model, arrays=model.arrays, initial_speed=initial_speed, P=P,
                     atol=hybrid.absolute_tolerances(sleeve_speed, energy_scale), notes=tuple(notes[initial_speed]),
                     force_profile=force_profile_record(actuator), row_constants=row_constants,
                     open_flow_l_min=float(start_flow), flow_changes=changes, film_dynamic=dynamic)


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
    model = _build_drag_model(transmission, target, engaged, sleeve_speed, temperature_c, open_flow_l_min=open_flow_l_min)
    try:
        free_wheel = solve_free_wheel(model)
    except NoEquilibriumError as error:
        free_wheel = error
    _MODELS[key] = entry = (transmission, model, free_wheel, {}, {})
    if len(_MODELS) > _MODEL_CACHE_SIZE:
        _MODELS.popitem(last=False)
    return entry[1:]


def _parameters(transmission, target, sleeve_speed, sleeve_force_n, dog_alignment, drag, time_limit_s, actuator,
                cache: dict, flow_changes=(), initial_film=-1.0) -> np.ndarray:
    """:func:`shift_parameters`, the slots the transmission and actuator fix kept in ``cache`` (the model
    cache entry's, by force) when the actuator is the transmission's; the run's slots written afresh."""
    if actuator is not transmission.actuator:
        P = shift_parameters(transmission, target, sleeve_speed, sleeve_force_n=sleeve_force_n,
                             dog_alignment=dog_alignment, drag=drag, time_limit_s=time_limit_s, actuator=actuator)
        _run_slots(P, dog_alignment, drag, time_limit_s, flow_changes, initial_film)
        return P
    if sleeve_force_n not in cache:
        if len(cache) >= _NOTES_PER_MODEL:
            cache.clear()
        cache[sleeve_force_n] = shift_parameters(transmission, target, sleeve_speed, sleeve_force_n=sleeve_force_n,
                                                 actuator=actuator)
    P = cache[sleeve_force_n].copy()
    _run_slots(P, dog_alignment, drag, time_limit_s, flow_changes, initial_film)
    return P


#: (label, name) of the phases whose entry times C holds, from phase 1 on (:func:`_events`).
_EVENT_PHASES = tuple((hybrid.PHASE_LABELS[phase], hybrid.PHASE_NAMES[phase]) for phase in range(1, 8))


def _events(C):
    entered = C[hybrid.C_ENTRY_TIME + 1:hybrid.C_ENTRY_TIME + 8].tolist()
    events = [{"phase": label, "name": name, "time_s": time} for (label, name), time in zip(_EVENT_PHASES, entered)
              if time >= 0.0]
    events.sort(key=_event_time)
    events.append({"phase": "end", "name": "end", "time_s": float(C[hybrid.C_END_TIME])})
    return events


_event_time = operator.itemgetter("time_s")


def _metrics(row):
    """:attr:`ShiftResult.metrics` from a row of :func:`_engagement_row`: :data:`METRIC_NAMES`, the thermal ones, the flag."""
    metrics = _METRICS_TEMPLATE.copy()  # the keys in order, presized: cheaper than a dict built from nothing
    metrics.update(zip(_ROW_NAMES, row.tolist()))
    metrics["thermal_limit_exceeded"] = metrics["thermal_margin"] < 0.0
    return metrics


#: The metrics of the compiled row (:func:`metrics_table`), in its order; :attr:`ShiftResult.metrics`
#: holds them, then :data:`dctsync.thermal.THERMAL_METRIC_NAMES` and ``THERMAL_FLAG_NAMES``.
METRIC_NAMES = (
    "initial_target_speed_rpm", "sleeve_speed_rpm", "engine_speed_rpm", "sleeve_force_n", "cone_torque_nm",
    "index_torque_nm", "dog_index_torque_nm", "reflected_inertia_kgm2",
    "duration_I_s", "duration_II_s", "duration_III_s", "duration_IV_s", "duration_V_s", "duration_VI_s",
    "speed_matching_slip_rpm", "speed_matching_time_s", "engagement_time_s", "end_time_s",
    "cone_friction_work_j", "specific_friction_work_j_mm2", "mean_friction_power_w_mm2",
    "peak_friction_power_w_mm2", "cone_area_mm2", "mean_drag_nm", "peak_drag_nm", "drag_work_sleeve_frame_j",
    "max_slip_after_unblocking_rpm", "slip_at_dog_contact_rpm", "slip_at_lock_rpm",
    "dog_landing_impact_energy_j", "dog_lock_impact_energy_j",
    "classical_design_time_s", "classical_design_energy_j", "classical_mean_drag_time_s",
    "classical_mean_drag_energy_j", "classical_design_time_ratio", "classical_mean_drag_time_ratio",
    "classical_design_energy_ratio", "classical_mean_drag_energy_ratio",
    "engine_speed_after_shift_rpm", "ring_impact_energy_j", "synchronising_force_n", "dog_peak_contact_force_n",
    "second_bump_ratio", "dog_contact_impulse_n_s",
)
#: Metrics of the dog-chamfer contact (phase VI): undefined when the teeth passed through the gap window.
DOG_CONTACT_METRICS = ("dog_peak_contact_force_n", "second_bump_ratio", "dog_contact_impulse_n_s")


def metrics_table(model, area_mm2: float, P: np.ndarray, C: np.ndarray, y: np.ndarray,
                  outcome: np.ndarray) -> dict[str, np.ndarray]:
    """Every metric of :data:`METRIC_NAMES` for rows of engagements, one array per name.

    ``P``, ``C`` and ``y`` hold one engagement per row (parameters, final context and final state
    of :func:`dctsync.engine.compiled.simulate`), the sweeps' many. Each row is computed by one
    compiled function (:func:`_metrics_row`), so one engagement costs microseconds, not the ~100
    numpy calls of a vectorised table; :func:`simulate_shift` calls it with the thermal row in one
    compiled call (:func:`_engagement_row`).
    """
    table = _metrics_rows(np.ascontiguousarray(P, dtype=float), np.ascontiguousarray(C, dtype=float),
                          np.ascontiguousarray(y, dtype=float), np.ascontiguousarray(outcome, dtype=np.int64), float(area_mm2), float(model.engine_speed),
                          model.variant == "paper", float(model.target_ratio))
    return {name: table[:, k] for k, name in enumerate(METRIC_NAMES)}


#: Phases of each reported duration (the engagement travel counts in VI).
_DURATION_MEMBERS = ((1, 0), (2, 0), (3, 0), (4, 0), (5, 0), (6, 7))


@numba.njit(cache=True)
def _metrics_rows(P, C, y, outcome, area_mm2, engine_speed, paper, target_ratio):
    out = np.empty((P.shape[0], len(METRIC_NAMES)))
    for i in range(P.shape[0]):
        _metrics_row(P, C, y, i, outcome[i], area_mm2, engine_speed, paper, target_ratio, out)
    return out


@numba.njit(cache=True, error_model="numpy")
def _metrics_row(P, C, y, i, outcome, area_mm2, engine_speed, paper, target_ratio, out):
    """Row ``i`` of :func:`metrics_table`, columns in the order of :data:`METRIC_NAMES`."""
    nan = np.nan
    end = C[i, hybrid.C_END_TIME]
    durations = np.zeros(6)
    for label in range(6):
        first = np.inf
        stop = nan
        for p in _DURATION_MEMBERS[label]:
            if p == 0 or C[i, hybrid.C_ENTRY_TIME + p] < 0.0:
                continue
            first = min(first, C[i, hybrid.C_ENTRY_TIME + p])
            later = end  # the next phase entered after p (the last entered member's)
            for q in range(p + 1, 8):
                entered = C[i, hybrid.C_ENTRY_TIME + q]
                if entered >= 0.0 and entered < later:
                    later = entered
            stop = later
        durations[label] = stop - first if np.isfinite(first) else 0.0
    reason = C[i, hybrid.C_REASON]
    matched = C[i, hybrid.C_ENTRY_TIME + hybrid.UNBLOCKING] >= 0.0 or reason == 2 or reason == 3
    t_match = durations[2] if matched else nan
    inertia = P[i, hybrid.P_INERTIA]
    cone = P[i, hybrid.P_CONE]
    slip0 = C[i, hybrid.C_SLIP_MATCH_START]
    has_slip = np.isfinite(slip0)
    direction = C[i, hybrid.C_CONE_DIRECTION] if has_slip else nan
    work = y[i, hybrid.WORK]
    positive_match = matched and t_match > MIN_MATCHING_TIME
    mean_drag = y[i, hybrid.DRAG_INT] / t_match if positive_match else nan
    synchronising = nan
    if positive_match:
        entered = C[i, hybrid.C_ENTRY_TIME + hybrid.SPEED_MATCHING]
        impulse = (hybrid.force_fraction_integral(entered + t_match, P[i])
                   - hybrid.force_fraction_integral(entered, P[i]))
        synchronising = P[i, hybrid.P_FORCE] * (impulse / t_match) if P[i, hybrid.P_PROFILE] != 0.0 else P[i, hybrid.P_FORCE]
    # Socin & Walters assume a constant cone torque: under a force law, the one of the mean force in III
    # (the cone torque is linear in the force); the settled one, untouched, under a constant force.
    classical_cone = cone
    if P[i, hybrid.P_PROFILE] != 0.0 and np.isfinite(synchronising):
        classical_cone = cone * (synchronising / P[i, hybrid.P_FORCE])
    t_design, w_design = _socin_walters_kernel(inertia, slip0, classical_cone, -DESIGN_DRAG, paper)
    t_mean, w_mean = _socin_walters_kernel(inertia, slip0, classical_cone, direction * mean_drag, paper)
    row = out[i]
    row[0] = C[i, hybrid.C_SHIFT_START_SPEED] / RPM  # when the sleeve starts (after any wait in phase 0)
    row[1] = P[i, hybrid.P_SLEEVE_SPEED] / RPM
    row[2] = engine_speed / RPM
    row[3] = P[i, hybrid.P_FORCE]
    row[4] = cone
    row[5] = P[i, hybrid.P_INDEX]
    row[6] = P[i, hybrid.P_DOG_INDEX]
    row[7] = inertia
    for label in range(6):
        row[8 + label] = durations[label]
    row[14] = slip0 / RPM
    row[15] = t_match
    row[16] = end if outcome == hybrid.ENGAGED else nan
    row[17] = end
    row[18] = work
    row[19] = work / area_mm2
    row[20] = work / t_match / area_mm2 if positive_match else nan
    row[21] = C[i, hybrid.C_PEAK_POWER] / area_mm2 if has_slip else nan
    row[22] = area_mm2
    row[23] = mean_drag
    row[24] = C[i, hybrid.C_PEAK_DRAG] if has_slip else nan
    row[25] = y[i, hybrid.SLIP_DRAG_INT]
    row[26] = C[i, hybrid.C_MAX_SLIP_AFTER] / RPM
    row[27] = C[i, hybrid.C_SLIP_DOG] / RPM
    row[28] = C[i, hybrid.C_SLIP_LOCK] / RPM
    row[29] = C[i, hybrid.C_LANDING_ENERGY]
    row[30] = C[i, hybrid.C_LOCK_ENERGY]
    row[31] = t_design
    row[32] = w_design
    row[33] = t_mean
    row[34] = w_mean
    time_ok = positive_match and t_match != 0.0 and not np.isnan(t_match)
    energy_ok = positive_match and work != 0.0 and not np.isnan(work)
    row[35] = t_design / t_match if time_ok else nan
    row[36] = t_mean / t_match if time_ok else nan
    row[37] = w_design / work if energy_ok else nan
    row[38] = w_mean / work if energy_ok else nan
    row[39] = P[i, hybrid.P_SLEEVE_SPEED] * target_ratio / RPM
    row[40] = C[i, hybrid.C_RING_IMPACT_ENERGY]
    row[41] = synchronising
    row[42] = C[i, hybrid.C_DOG_PEAK_FORCE]
    row[43] = row[42] / synchronising
    row[44] = C[i, hybrid.C_DOG_IMPULSE]


#: The values :func:`_engagement_row` returns, in order (its last value is the binding limit's code).
_ROW_NAMES = METRIC_NAMES + thermal.THERMAL_METRIC_NAMES
_METRICS_TEMPLATE = dict.fromkeys(_ROW_NAMES + ("thermal_limit_exceeded",), math.nan)
_THERMAL_LIMIT_NAMES = tuple(thermal._BINDING_NAMES)
_WORK, _SPECIFIC_WORK, _MEAN_POWER, _PEAK_POWER, _MATCHING = (METRIC_NAMES.index(name) for name in (
    "cone_friction_work_j", "specific_friction_work_j_mm2", "mean_friction_power_w_mm2", "peak_friction_power_w_mm2",
    "speed_matching_time_s"))


@numba.njit(cache=True)
def _engagement_row(P, C, y, outcome, area_mm2, engine_speed, paper, target_ratio, fraction, mass,
                    body_specific_heat, effusivity_sum, work_limit, power_limit):
    """One run's :func:`metrics_table` row and :func:`dctsync.thermal.thermal_metrics` in one compiled call:
    the values of :data:`_ROW_NAMES`, then the binding limit's code (``thermal._BINDING_NAMES``)."""
    n = len(METRIC_NAMES)
    out = np.empty((1, n + 10))
    _metrics_row(P.reshape((1, P.size)), C.reshape((1, C.size)), y.reshape((1, y.size)), 0, outcome,
                 area_mm2, engine_speed, paper, target_ratio, out)
    row = out[0]
    (row[n], row[n + 1], row[n + 2], row[n + 3], row[n + 4], row[n + 5], row[n + 6], row[n + 7], row[n + 8],
     binding) = thermal._thermal_row(row[_WORK], row[_SPECIFIC_WORK], row[_MEAN_POWER], row[_PEAK_POWER], row[_MATCHING],
                                     fraction, mass, body_specific_heat, effusivity_sum, work_limit, power_limit)
    row[n + 9] = binding
    return row


def unique_times(times: np.ndarray) -> np.ndarray:
    """Recorded times made strictly increasing, events kept at their instant.

    At an event the integrator records the state twice at one instant: as the old phase ends and,
    after the transition (which may reset the state: a dog landing's impact), as the new one starts.
    The later row is the event row and keeps the event's time; the earlier one (the left limit of
    the quantities that jump there) moves back by :data:`PRE_EVENT_NUDGE_S`, or by a share of the
    gap to the row before it when that gap is shorter. Deterministic: the same record gives the
    same times. Returns the new times; ``NaN`` marks a row to drop (a duplicate of the first instant,
    which has no time before it).
    """
    out = np.asarray(times, dtype=float).copy()
    start = 0
    while start < out.size:
        end = start
        while end + 1 < out.size and times[end + 1] == times[start]:
            end += 1
        if end > start:
            if start == 0:
                out[:end] = np.nan
            else:
                step = min(PRE_EVENT_NUDGE_S, (times[start] - times[start - 1]) / (end - start + 1))
                out[start:end] = times[start] - step * np.arange(end - start, 0, -1)
        start = end + 1
    return out


def resample_trace(trace, events, dt_s: float):
    """``trace`` on the grid ``k * dt_s`` plus its event rows; see :meth:`ShiftResult.resample`."""
    import pandas as pd
    from scipy.interpolate import CubicHermiteSpline

    times = trace["time_s"].to_numpy()
    event_times = [event["time_s"] for event in events]
    starts = np.flatnonzero(np.isin(times, event_times))  # the rows at which a phase starts, and the end
    if starts.size == 0 or starts[0] != 0:
        starts = np.concatenate([[0], starts])
    end = times[-1]
    grid = np.arange(int(np.floor(end / dt_s + 1e-9)) + 1) * dt_s
    grid = grid[(grid <= end) & ~np.isin(grid, times[starts])]
    numeric = [column for column in trace.columns if column not in ("time_s", "phase")]
    segment_of = np.searchsorted(times[starts], grid, side="right") - 1
    pieces = []
    for number, first in enumerate(starts):
        last = starts[number + 1] if number + 1 < starts.size else times.size
        at = grid[segment_of == number]
        if at.size == 0:
            continue
        # A phase's rows run to the left limit just before the next event; the last phase's to the end row.
        rows = slice(first, last + 1 if last == times.size - 1 else last)
        piece = {"time_s": at}
        for column in numeric:
            piece[column] = np.interp(at, times[rows], trace[column].to_numpy()[rows])
        if times[rows].size > 1:  # the position's rate is in the trace: cubic Hermite, exact for constant acceleration
            position = CubicHermiteSpline(times[rows], trace["sleeve_position_mm"].to_numpy()[rows],
                                          trace["sleeve_velocity_m_s"].to_numpy()[rows] * 1000.0)
            piece["sleeve_position_mm"] = position(at)
        piece["phase"] = trace["phase"].iloc[first]
        pieces.append(pd.DataFrame(piece))
    kept = trace.iloc[starts].assign(event_row=True)
    frame = pd.concat([kept] + [piece.assign(event_row=False) for piece in pieces], ignore_index=True)
    return with_units(frame.sort_values("time_s", kind="stable").reset_index(drop=True)[list(trace.columns) + ["event_row"]])


def _contact_forces(model, P, C, times, states, phases):
    """The chamfers' axial force on the sleeve at each recorded row [N] (:func:`hybrid.sleeve_contact_force`).

    The sleeve's acceleration is the model's own right-hand side at the row, with the chamfer flank of
    the row: in IV the cone's direction (fixed at III's end), in VI the sign of ``v · slip`` (the flank
    constraint ``v = direction · lambda · slip`` holds from each landing on).
    """
    forces = np.zeros(times.size)
    context = C.copy()
    rate = np.empty(hybrid.N_STATE)
    scratch = np.empty(model.kind.size)
    for row in np.flatnonzero(np.isin(phases, (hybrid.SPEED_MATCHING, hybrid.UNBLOCKING, hybrid.DOG_INDEXING))):
        y = np.ascontiguousarray(states[row])
        phase = int(phases[row])
        if phase == hybrid.UNBLOCKING:
            context[hybrid.C_DIRECTION] = C[hybrid.C_CONE_DIRECTION]
        elif phase == hybrid.DOG_INDEXING:
            along = y[hybrid.V] * (y[hybrid.OMEGA] - P[hybrid.P_SLEEVE_SPEED])
            context[hybrid.C_DIRECTION] = np.sign(along) if along != 0.0 else C[hybrid.C_DIRECTION]
        hybrid.rhs(phase, times[row], y, P, context, *model.arrays, scratch, rate)
        forces[row] = hybrid.sleeve_contact_force(phase, times[row], y, rate, P)
    return forces


def _trace(model, P, C, times, states, phases, constant_drag, clutch_columns=None):
    """The recorded rows as the trace DataFrame; ``clutch_columns(times, states)`` adds the open clutch's columns."""
    import pandas as pd

    # The reference integrator records a phase's last state twice (step end and event): keep one.
    repeated = np.zeros(times.size, dtype=bool)
    repeated[:-1] = (times[1:] == times[:-1]) & (phases[1:] == phases[:-1])
    times, states, phases = times[~repeated], states[~repeated], phases[~repeated]
    integrated = times
    times = unique_times(times)
    keep = ~np.isnan(times)
    times, states, phases, integrated = times[keep], states[keep], phases[keep], integrated[keep]

    omega = states[:, hybrid.OMEGA]
    sleeve = P[hybrid.P_SLEEVE_SPEED]
    fraction = np.array([hybrid.force_fraction(t, P) for t in integrated])
    cone = np.zeros(times.size)
    index = np.zeros(times.size)
    for phase in (hybrid.SPEED_MATCHING, hybrid.UNBLOCKING, hybrid.DOG_INDEXING):
        rows = phases == phase
        if phase == hybrid.SPEED_MATCHING:
            cone[rows] = P[hybrid.P_CONE] * C[hybrid.C_CONE_DIRECTION] * fraction[rows]  # fixed at the phase's entry
            index[rows] = P[hybrid.P_INDEX] * fraction[rows]
        elif phase == hybrid.UNBLOCKING:
            index[rows] = P[hybrid.P_INDEX] * fraction[rows]
            cone[rows] = np.sign(C[hybrid.C_CONE_DIRECTION]) * index[rows]
        else:
            index[rows] = P[hybrid.P_DOG_INDEX] * fraction[rows]
    per_element = np.zeros((times.size, model.kind.size))
    film = np.array([hybrid.phase_film(int(p)) for p in phases], dtype=bool)
    clutch_films = states[:, hybrid.FILM] if C[hybrid.C_FILM_ROW] >= 0.0 else np.full(times.size, np.nan)
    for flag in (True, False):
        rows = film == flag
        if rows.any() and model.kind.size:
            per_element[rows] = _breakdown_over_speeds(np.ascontiguousarray(omega[rows]), np.ascontiguousarray(cone[rows]),
                                                       flag, np.ascontiguousarray(clutch_films[rows]), *model.arrays)
    components = per_element @ model.component_matrix().T
    if constant_drag:
        components[:] = 0.0
        net = np.full(times.size, P[hybrid.P_CONSTANT_DRAG])
    else:
        net = per_element.sum(axis=1)
    data = {
        "time_s": times,
        "phase": [hybrid.PHASE_LABELS[int(p)] for p in phases],
        "sleeve_position_mm": states[:, hybrid.X] * 1000.0,
        "sleeve_velocity_m_s": states[:, hybrid.V],
        "target_speed_rpm": omega / RPM,
        "sleeve_speed_rpm": np.full(times.size, sleeve / RPM),
        "clutch_slip_rpm": (model.engine_speed - model.target_ratio * omega) / RPM,
        "cone_torque_nm": cone,
        "index_torque_nm": index,
        "actuator_force_n": P[hybrid.P_FORCE] * fraction,
        "sleeve_contact_force_n": _contact_forces(model, P, C, integrated, states, phases),
    }
    for i, name in enumerate(COMPONENTS):
        data[f"{name}_nm"] = components[:, i]
    relative = [COMPONENTS.index(name) for name in RELATIVE_COMPONENTS]
    data["relative_nm"] = components[:, relative].sum(axis=1)
    data["absolute_nm"] = components.sum(axis=1) - data["relative_nm"]
    data["net_drag_nm"] = net
    if clutch_columns is not None:
        data.update(clutch_columns(integrated, states))
    return with_units(pd.DataFrame(data))
