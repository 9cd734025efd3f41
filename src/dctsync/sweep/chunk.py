"""One chunk of a study: its samples checked, simulated with the batch kernel, and returned as one table.

:func:`compute_chunk` computes any chunk from the study alone (what a worker needs is a :class:`Job`), so
that :mod:`dctsync.sweep.runner` can run chunks in any order, on any process, and recompute one on resume.
:func:`warm` compiles (or loads) the kernels a first chunk calls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from dctsync import cone_friction, operating
from dctsync.engine import model as hybrid
from dctsync.reflection import (
    RPM,
    NoEquilibriumError,
    ShiftDragModel,
    build_drag_model,
    solve_free_wheel,
)
from dctsync.shift import metrics_table
from dctsync.surrogate import break_even_uses
from dctsync.sweep import batch, drag_fields
from dctsync.sweep.study import OPERATING_POINTS, SCALAR_FACTORS, Study
from dctsync.thermal import thermal_metrics
from dctsync.transmission import Transmission, TransmissionError
from dctsync.validity import extrapolated

ERROR = "error"


@dataclass(frozen=True)
class Job:
    """What a worker needs to compute any chunk: the study and its resolved transmission."""

    study: Study
    transmission: Transmission


def _check_scalars(samples: dict, transmission: Transmission, fast: dict | None = None) -> np.ndarray:
    """Messages (``""`` when fine) for samples whose scalar factors ``simulate_shift`` would refuse.

    Vectorised per chunk: one numpy range check per factor, a message formatted only for the samples it
    refuses (each names the first refused factor, as the user wrote it, and its range). ``fast`` maps
    the transmission fields that vary per sample (:func:`dctsync.sweep.batch.fast_field`) to their
    ``(section, name, gear)``: their values are checked against the field's type once per distinct value.
    """
    n = samples["sample"].size
    messages = np.full(n, "", dtype=object)
    low_t, high_t = transmission.fluid.valid_range_c
    checks = [
        ("temperature_c", low_t, high_t, "°C (the fluid table's validity range)", False),
        ("output_speed_rpm", 1.0, 20000.0, "rpm", True),  # NaN until an engine or vehicle speed sets it
        ("sleeve_force_n", 1.0, 20000.0, "N", True),
    ]
    for name, low, high, unit, nan_ok in checks:
        values = samples[name]
        bad = ~((values >= low) & (values <= high))
        if nan_ok:
            bad &= ~np.isnan(values)
        bad &= messages == ""
        messages[bad] = [f"{name} = {value!r}: must be between {low:g} and {high:g} {unit}"
                         for value in values[bad].tolist()]
    alignment = samples["dog_alignment"]
    bad = ~((alignment >= 0.0) & (alignment < 1.0)) & (messages == "")
    messages[bad] = [f"dog_alignment = {value!r}: must be in [0, 1), a fraction of the tooth pitch"
                     for value in alignment[bad].tolist()]
    for path, (section, name, _) in (fast or {}).items():
        if _accepts_every_float(section, name):
            continue
        pending = np.flatnonzero(messages == "")
        if pending.size:
            distinct, inverse = np.unique(samples[path][pending], return_inverse=True)
            problems = np.array([_fast_field_message(path, section, name, float(v)) for v in distinct], dtype=object)
            messages[pending] = problems[inverse.ravel()]
    return messages


def _free_wheel_message(transmission, target, engaged, output_speed, temperature):
    try:
        solve_free_wheel(build_drag_model(transmission, target, engaged, output_speed, temperature))
    except NoEquilibriumError as error:
        return str(error)
    return "no free-wheeling speed (the bracket holds no sign change)"  # pragma: no cover


def columns_of(study: Study) -> list[str]:
    """Column order of every chunk table."""
    factors = ["temperature_c", "sleeve_force_n", "output_speed_rpm", "dog_alignment", *_operating_columns(study),
               *study.transmission_fields]
    metrics = [m for m in study.kept_metrics() if m not in factors]  # sleeve_force_n is both
    return ["sample", "shift", *factors, "outcome", "reason", "error", "extrapolated", "thermal_limit_exceeded",
            "thermal_limit", "direct_pass", "apex_crossings", *metrics, "drag_surrogate_bound_nm"]


#: Factors that shape a sample's drag table, besides the transmission fields that rebuild the transmission.
DRAG_FACTORS = ("temperature_c", *OPERATING_POINTS)


def runs_per_drag_case(study: Study) -> int:
    """Runs that one drag case (shift, temperature, operating point, transmission variant) holds in a row of samples.

    The design fixes it: the factors that shape the drag table are :data:`DRAG_FACTORS` and the
    transmission fields outside :func:`dctsync.sweep.batch.fast_field` (which rebuild the
    transmission; some, like a synchroniser's geometry, may leave the drag as it is: counted all the
    same). One drawn from a range or a distribution gives every run its own case (1). Otherwise a
    case holds the samples of a grid cell times the lengths of the grid factors that vary faster
    (listed after the last grid factor of the drag), shared among the combinations of the drag's
    listed values that are drawn (``grid = false`` or a Sobol' design): the expected count.
    """
    drag = [name for name in study.factors
            if name in DRAG_FACTORS or (name not in SCALAR_FACTORS and batch.fast_field(name) is None)]
    if any(study.factors[name].kind != "values" for name in drag):
        return 1
    grid = study.grid_factors
    block = study.samples_per_cell
    for name in grid[max((grid.index(name) + 1 for name in drag if name in grid), default=0):]:
        block *= len(study.factors[name].values)
    drawn = math.prod(len(set(study.factors[name].values)) for name in drag if name not in grid)
    return max(1, block // drawn)


def uses_drag_surrogate(study: Study, model: ShiftDragModel) -> bool:
    """Whether the study's engines on ``model`` (one transmission variant and shift) run on the drag surrogate of
    each case (``design.drag_surrogate``).

    ``"auto"`` applies the rent-or-buy rule of :func:`dctsync.shift.simulate_shift` to
    :func:`runs_per_drag_case`, known before anything runs: a case's build pays from
    :func:`dctsync.surrogate.break_even_uses` of ``model`` exact runs (more where the open clutch's film is in
    time, its term exact). :func:`compute_chunk` then builds a case only where a chunk holds that many of its
    runs (a grid cell that a chunk boundary cuts may leave fewer in one chunk). Both depend on the study and
    the model alone (the chunk size included), so the table is the same whatever the workers and however
    the run is interrupted and resumed.
    """
    if study.design.drag_surrogate != "auto":
        return study.design.drag_surrogate == "on"
    return runs_per_drag_case(study) >= break_even_uses(model)


def _operating_columns(study: Study) -> list[str]:
    """The operating-point factor's column when it is not the output speed (which always has one)."""
    return [] if study.operating_point == "output_speed_rpm" else [study.operating_point]


def _operating_points(study: Study, samples: dict, messages: np.ndarray, variants: dict, variant_key: list,
                      shifts: list[str]) -> None:
    """Each sample's output speed from the study's operating point, per transmission and shift; a point
    that puts the engine outside its range is the sample's error (:func:`dctsync.operating.output_speeds_rpm`)."""
    name = study.operating_point
    pending: dict[tuple, list[int]] = {}
    for i in np.flatnonzero(messages == ""):
        pending.setdefault((variant_key[i], int(samples["shift"][i])), []).append(i)
    for (key, shift_index), members in pending.items():
        rows = np.asarray(members, dtype=np.int64)
        speeds, problems = operating.output_speeds_rpm(variants[key], shifts[shift_index], name, samples[name][rows])
        samples["output_speed_rpm"][rows] = speeds
        messages[rows] = problems


_FIELD_ADAPTERS: dict = {}


def _field_info(section: str, name: str):
    from dctsync.sections import Actuator, Synchroniser

    return (Synchroniser if section == "synchroniser" else Actuator).model_fields[name]


def _accepts_every_float(section: str, name: str) -> bool:
    """Whether the field's type check (:func:`_fast_field_message`) passes every float: a plain float field.

    Its plausible range is checked on the study's spread when the study is loaded, so no sample can
    fail here and the per-value check is skipped.
    """
    info = _field_info(section, name)
    return info.annotation is float and not info.metadata


def _fast_field_message(path: str, section: str, name: str, value: float) -> str:
    """``""`` if ``value`` is allowed for the synchroniser/actuator field ``name``, else the one-line problem."""
    from typing import Annotated

    from pydantic import TypeAdapter, ValidationError

    key = (section, name)
    if key not in _FIELD_ADAPTERS:
        info = _field_info(section, name)
        _FIELD_ADAPTERS[key] = TypeAdapter(Annotated[info.annotation, info])
    try:
        _FIELD_ADAPTERS[key].validate_python(value)
    except ValidationError as error:
        message = error.errors()[0]["msg"].replace("Input should be", "must be")
        return f"{path} = {value!r}: {message}"
    return ""


def _field_value(value):
    """A sample's value of a slow field as the transmission takes it: a float, or a name (a categorical factor)."""
    return value if isinstance(value, str) else float(value)


def _names(mapping: dict, codes: np.ndarray) -> np.ndarray:
    """``mapping[code]`` for each code (an object array), looked up once per distinct code."""
    distinct, inverse = np.unique(codes, return_inverse=True)
    return np.array([mapping[int(c)] for c in distinct], dtype=object)[inverse.ravel()]


def compute_chunk(job: Job, index: int) -> pd.DataFrame:
    """The results table of chunk ``index`` (samples ``index * chunk_size ...``), sorted by sample.

    Samples are grouped by (transmission, shift); each group is one call of the batch kernel, its
    samples at their own output speeds and temperatures (:func:`dctsync.sweep.batch.group_kinematics`).
    Transmission fields that only set the engine's parameters (the friction coefficients, the
    dog-tooth window...: :func:`dctsync.sweep.batch.fast_field`) or only entries of the drag table (the
    clutches' clearance, radii and open flow, the bearings' load, the cone films' gap:
    :func:`dctsync.sweep.drag_fields.drag_field`) vary per sample inside a group; any other field
    builds a transmission per distinct value (slower).
    """
    study, base = job.study, job.transmission
    if study._transmission is None:  # unpickled on a remote worker without the study's files
        study._transmission = base
    start = index * study.chunk_size
    stop = min(start + study.chunk_size, study.n_runs)
    samples = study.samples(start, stop)
    n = stop - start
    shifts = study.shift_list()
    fields = study.transmission_fields
    fast = {path: batch.fast_field(path) for path in fields if batch.fast_field(path) is not None}
    drag = [path for path in fields if path not in fast and drag_fields.drag_field(path) is not None]
    slow = [path for path in fields if path not in fast and path not in drag]
    metrics = [m for m in study.kept_metrics() if m in columns_of(study) and m not in _operating_columns(study)]
    requested_force = samples["sleeve_force_n"]
    samples["sleeve_force_n"] = requested_force.copy()
    messages = _check_scalars(samples, base, fast)

    out = {name: np.full(n, np.nan) for name in metrics}
    outcome = np.full(n, ERROR, dtype=object)
    reason = np.full(n, "", dtype=object)
    direct_pass = np.zeros(n, dtype=bool)
    extrapolated_runs = np.zeros(n, dtype=bool)  # drag outside a model's validity (dctsync.validity)
    apex = np.zeros(n, dtype=np.int64)
    thermal_exceeded = np.zeros(n, dtype=bool)  # a thermal limit of the cone material (dctsync.thermal)
    thermal_limit = np.full(n, "", dtype=object)
    bound = np.full(n, np.nan)  # the drag surrogate's stated error [N m]; NaN: the exact drag
    # "auto" builds only for a case that holds enough of this chunk's runs to pay (a grid cell cut by a
    # chunk boundary may leave a few in one chunk); "on" for every case
    auto = study.design.drag_surrogate == "auto"

    # Transmission variants: one per distinct tuple of the slow fields' values.
    variants: dict[tuple, Transmission | str] = {(): base}
    variant_key = [()] * n
    if slow:
        for i in np.flatnonzero(messages == ""):
            key = tuple(_field_value(samples[f][i]) for f in slow)
            if key not in variants:
                try:
                    variants[key] = base.with_values(dict(zip(slow, key)))
                except TransmissionError as error:
                    variants[key] = "; ".join(str(error).splitlines())
            if isinstance(variants[key], str):
                messages[i] = variants[key]
            else:
                variant_key[i] = key

    if drag:  # checked on each row's variant, as with_values of all the fields would
        by_variant: dict[tuple, list[int]] = {}
        for i in np.flatnonzero(messages == ""):
            by_variant.setdefault(variant_key[i], []).append(i)
        for key, members in by_variant.items():
            rows = np.asarray(members, dtype=np.int64)
            messages[rows] = drag_fields.row_problems(variants[key], {path: samples[path] for path in drag}, rows)

    _operating_points(study, samples, messages, variants, variant_key, shifts)
    groups: dict[tuple, list[int]] = {}
    for i in np.flatnonzero(messages == ""):
        groups.setdefault((variant_key[i], int(samples["shift"][i])), []).append(i)
    for (key, shift_index), members in groups.items():
        transmission = variants[key]
        rows = np.asarray(members, dtype=np.int64)
        engaged, target = transmission.shift_pair(shifts[shift_index])
        target_index = next(k for k, gear in enumerate(transmission.gears) if gear.number == target)
        overrides = {(section, name): samples[path][rows] for path, (section, name, gear) in fast.items()
                     if gear is None or gear == target_index}
        force = requested_force[rows]
        default_force = overrides.get(("actuator", "sleeve_force_n"), np.full(rows.size, transmission.actuator.sleeve_force_n))
        force = np.where(np.isnan(force), default_force, force)
        samples["sleeve_force_n"][rows] = force
        sleeve_speed = samples["output_speed_rpm"][rows] * RPM
        temperatures = samples["temperature_c"][rows]
        alignment = samples["dog_alignment"][rows]
        # one layout for the group; what depends on each sample's speed and oil comes from it per sample
        model = build_drag_model(transmission, target, engaged, float(sleeve_speed[0]), float(temperatures[0]))
        kinematics = batch.group_kinematics(transmission, model, sleeve_speed)
        P = batch.parameter_matrix(transmission, target, sleeve_speed, force, alignment, study.time_limit_s, overrides,
                                   temperatures)
        drawn = {path: samples[path][rows] for path in drag}
        params = _drag_field_parameters(transmission, model, kinematics, temperatures, drawn) if drag else None
        group = batch.simulate_cases(transmission, model, P, temperatures, study.rtol, kinematics,
                                     uses_drag_surrogate(study, model),
                                     break_even_uses(model) if auto else 1, params, tuple(drawn.values()))
        status, initial, code, C, y = group.status, group.initial_speed, group.outcome, group.C, group.y
        bound[rows] = group.drag_surrogate_bound_nm
        ran = status == batch.FREE_WHEEL_OK
        for j in np.flatnonzero(~ran):
            row_transmission = transmission.with_values({path: float(v[j]) for path, v in drawn.items()}) if drag else transmission
            messages[rows[j]] = _free_wheel_message(row_transmission, target, engaged, float(sleeve_speed[j]),
                                                    float(temperatures[j]))
        if not ran.any():
            continue
        good = rows[ran]
        synchroniser = transmission.gear(target).synchroniser
        values = metrics_table(model, synchroniser.cone_area_mm2, P[ran], C[ran], y[ran], code[ran])
        # metrics_table reads the engine speed of the model it is given (sample 0's): each run's own
        values["engine_speed_rpm"] = kinematics.engine[ran] / RPM
        heat = thermal_metrics(synchroniser, values)
        values.update(heat)
        thermal_exceeded[good] = heat["thermal_limit_exceeded"]
        thermal_limit[good] = heat["thermal_limit"]
        for name in metrics:
            out[name][good] = values[name]
        outcome[good] = _names(hybrid.OUTCOMES, code[ran])
        reason[good] = _names(hybrid.REASONS, C[ran, hybrid.C_REASON].astype(np.int64))
        flags = batch.phase_flags(C[ran])
        direct_pass[good] = flags["direct_pass"]
        friction = overrides.get(("synchroniser", "cone_friction"))
        extrapolated_runs[good] = extrapolated(transmission, model, temperatures[ran], initial[ran],
                                               cone_friction=None if friction is None else friction[ran],
                                               kinematics=kinematics.take(ran),
                                               params=None if params is None else params[ran])
        if synchroniser.cone_friction_law != "constant":  # the law's stated range, each run's (validity.friction_law_notes)
            mu = hybrid.P_MU_FIRST
            speeds = np.abs(initial[ran] - sleeve_speed[ran]) * P[ran, mu + cone_friction.RADIUS]
            pressures = P[ran, hybrid.P_FORCE] * P[ran, mu + cone_friction.PRESSURE_PER_NEWTON]
            # and at the ring chamfers' peak force (the compliant contact's first bump; validity.friction_law_peak_notes)
            peaks = np.fmax(C[ran, hybrid.C_RING_PEAK_FORCE], P[ran, hybrid.P_FORCE]) \
                * P[ran, mu + cone_friction.PRESSURE_PER_NEWTON]
            extrapolated_runs[good] |= np.array([bool(cone_friction.law_validity_notes(synchroniser, t, v, p)
                                                      or cone_friction.law_validity_notes(synchroniser, t, v, peak))
                                                 for t, v, p, peak in zip(temperatures[ran].tolist(), speeds.tolist(),
                                                                          pressures.tolist(), peaks.tolist())])
        apex[good] = flags["apex_crossings"]

    table = {"sample": samples["sample"], "shift": np.asarray(shifts, dtype=object)[samples["shift"]]}
    for name in ["temperature_c", "sleeve_force_n", "output_speed_rpm", "dog_alignment", *_operating_columns(study), *fields]:
        table[name] = samples[name]
    table.update({"outcome": outcome, "reason": reason, "error": messages, "extrapolated": extrapolated_runs,
                  "thermal_limit_exceeded": thermal_exceeded, "thermal_limit": thermal_limit,
                  "direct_pass": direct_pass,
                  "apex_crossings": apex})
    table.update(out)
    table["drag_surrogate_bound_nm"] = bound
    frame = pd.DataFrame(table)
    categorical = [name for name in fields if study.factors[name].categorical]
    for name in ("shift", "outcome", "reason", "error", "thermal_limit", *categorical):
        frame[name] = frame[name].astype(str)
    return frame[columns_of(study)]


def _drag_field_parameters(transmission, model, kinematics, temperatures, values) -> np.ndarray:
    """``(n, elements, columns)`` element tables of a group's rows with each row's drag-field ``values``
    written in (:mod:`dctsync.sweep.drag_fields`); where the map is not verified exact for this layout,
    each row's from ``build_drag_model`` on its own transmission (slow, but right)."""
    params = batch.group_parameters(transmission, model, temperatures, kinematics)
    overrides = drag_fields.element_overrides(transmission, model, temperatures, values)
    if overrides is not None:
        drag_fields.apply(params, overrides)
        if drag_fields.verified(transmission, model, values, kinematics.output_speed, temperatures, params):
            return params
    return np.stack([build_drag_model(transmission.with_values({path: float(v[i]) for path, v in values.items()}),
                                      model.target_gear, model.engaged_gear, float(kinematics.output_speed[i]),
                                      float(temperatures[i])).params for i in range(params.shape[0])])


_WARM = False


def warm() -> None:
    """Compile (or load from numba's cache) the kernels of a chunk with a tiny case: the batch kernel,
    the metrics and the thermal rows, so that a first chunk computes and compiles nothing."""
    global _WARM
    if _WARM:
        return
    from dctsync.transmission import reference_transmission

    transmission = reference_transmission()
    model = build_drag_model(transmission, 3, 4, 1500.0 * RPM, 40.0)
    P = batch.parameter_matrix(transmission, 3, 1500.0 * RPM, np.array([400.0]), np.array([0.5]), 0.5)
    P[:, hybrid.P_TIME_LIMIT] = 1e-3
    _, _, outcome, C, y = batch.simulate_group(transmission, model, P, np.array([40.0]), 1e-6)
    synchroniser = transmission.gear(3).synchroniser
    thermal_metrics(synchroniser, metrics_table(model, synchroniser.cone_area_mm2, P, C, y, outcome))
    _WARM = True
