"""What :func:`dctsync.shift.simulate_shift` returns, and why a metric has no value.

:class:`ShiftResult`: the outcome and its reason, the metrics, the trace (built on first access), the thermal limit
and the extrapolation reasons. :func:`undefined_reason` and :func:`phase_reached` say why a metric is undefined for a
run (the words every table and report shows instead of NaN).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from dctsync import _validation as check
from dctsync._text import NOT_APPLICABLE  # noqa: F401  (where the report finds it beside undefined_reason)
from dctsync.engine import model as hybrid
from dctsync.metrics import (
    DOG_CONTACT_METRICS,
    MIN_MATCHING_TIME,
)
from dctsync.traces import (
    MAX_RESAMPLED_ROWS,
    resample_trace,
)


class _Deferred:
    """A value still to build: ``function(*arguments)``, called once on first access (:class:`_OnAccess`)."""

    __slots__ = ("function", "arguments")

    def __init__(self, function, *arguments):
        self.function, self.arguments = function, arguments

    def __reduce__(self):  # picklable while deferred: the module-level function and its arrays
        return (_Deferred, (self.function, *self.arguments))


class _OnAccess:
    """A dataclass field (list or dict) that may be given as a :class:`_Deferred`, built when first read.

    :func:`simulate_shift` gives its events, metrics and open-clutch summary so: building their dicts is
    most of its Python time, which a caller that reads none (a timing loop, a search on the outcome) never pays. Read,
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
    open_clutch: dict = _OnAccess(dict)
    #: The slip (target gear's speed minus the sleeve's) where the run ended [rpm]: where a speed matching that did
    #: not finish (a stall) stopped (:func:`dctsync.cone_friction.speed_matching_range`).
    final_slip_rpm: float = math.nan

    def __getstate__(self):
        # the open-clutch summary is built before pickling: deferred, it would carry the transmission and the
        # drag model it reads (tens of kB each) into every pickled result
        self.open_clutch
        return self.__dict__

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
MEASURED_FROM_PHASE = {"max_slip_after_unblocking_rpm": "V", "slip_at_dog_contact_rpm": "V", "slip_at_lock_rpm": "VI",
                       "dog_contact_count": "V", "dog_bounce_count": "V", "ring_bounce_count": "III"}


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
