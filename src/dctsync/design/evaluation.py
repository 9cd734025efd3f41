"""Evaluating designs: many synchroniser designs of one shift in one call, judged against the requirements.

:func:`evaluate` runs a vector of designs (sleeve force and the target synchroniser's cone and chamfer
geometry, one row each) for one shift and temperature in one call of the sweep batch kernel
(:func:`dctsync.sweep.batch.run_group`); :func:`judge` says which requirement (:class:`Requirements`) each
fails first. The closed forms of the blocking margin (paper eq 16) and of the chamfer that meets it are here
too. The search over designs that uses them is :mod:`dctsync.design.sizing`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from dctsync import _validation as check
from dctsync import synchroniser as torques
from dctsync._units import with_units
from dctsync.engine import model as hybrid
from dctsync.reflection import (
    RPM,
    NoEquilibriumError,
    build_drag_model,
    fold_drag_tables,
    solve_free_wheel,
)
from dctsync.shift import METRIC_NAMES, RTOL, metrics_table
from dctsync.sweep import batch
from dctsync._config import echo
from dctsync.transmission import IgnoredSettingWarning, Transmission

#: Geometry of the target synchroniser a design may change (fields of ``gears.N.synchroniser``).
GEOMETRY = ("n_cones", "mean_cone_diameter_mm", "cone_angle_deg", "chamfer_angle_deg")
#: Every design variable: the actuator force and the geometry.
VARIABLES = ("sleeve_force_n", *GEOMETRY)
#: Requirements, in the order a failed design is labelled by (the first that fails names it).
REQUIREMENTS = ("blocking_margin", "engaged", "engagement_time", "specific_friction_work", "mean_friction_power",
                "dog_peak_contact_force", "second_bump_ratio")
#: The requirements on the second bump (the compliant dog contact's peak): judged only when a limit is given.
SECOND_BUMP_REQUIREMENTS = ("dog_peak_contact_force", "second_bump_ratio")
#: Dog alignments at which the second bump is judged when the caller names none: the tip-on-tip default and
#: a fall of 0.3 pitch to either side. Not the gear's worst: the peak grows with the fall from the apex up to the
#: gap window's edge, so a caller after the worst lists alignments near it (docs/design.md).
SECOND_BUMP_ALIGNMENTS = (0.2, 0.5, 0.8)
#: Sleeve (output shaft) speed of every shift when the caller names none [rpm] (simulate_shift's default).
DEFAULT_OUTPUT_SPEED_RPM = 1500.0
#: Temperatures of a sizing when the caller names none [°C]; -20 °C is added where the fluid was fitted.
DEFAULT_TEMPERATURES_C = (0.0, 20.0, 40.0, 60.0)
COLD_TEMPERATURE_C = -20.0
#: Fallback thermal limits (special brass; Naunheimer et al., Automotive Transmissions, 2nd ed., as
#: quoted: q = 0.09 J/mm², mean P = 0.45 W/mm²), used when the spec gives none.
FALLBACK_WORK_LIMIT_J_MM2 = 0.09
FALLBACK_POWER_LIMIT_W_MM2 = 0.45
#: Dog-tooth alignment of every design run unless the caller names one (simulate_shift's default).
DOG_ALIGNMENT = 0.5


def blocking_margin(n_cones, cone_friction, mean_cone_diameter_mm, cone_angle_deg, chamfer_pitch_diameter_mm,
                    chamfer_friction, chamfer_angle_deg):
    """Blocking margin ``T_C / T_I`` of a synchroniser, paper eq 16 (the ring blocks while it exceeds 1).

    Both torques are proportional to the sleeve force (eqs 19, 20), so the ratio is a property of
    the geometry alone: ``n mu_C R_C / sin(psi)`` over ``r_I (1 - mu_I tan(zeta)) / (mu_I + tan(zeta))``,
    evaluated with :func:`dctsync.synchroniser.cone_torque` and
    :func:`dctsync.synchroniser.index_torque` at unit force. A self-locking chamfer (``T_I <= 0``)
    has an infinite margin.

    Parameters
    ----------
    n_cones : array_like
        Number of cones [-].
    cone_friction : float
        Dynamic cone friction coefficient [-].
    mean_cone_diameter_mm, chamfer_pitch_diameter_mm : array_like
        Mean cone diameter and blocking-chamfer pitch diameter [mm].
    chamfer_friction : float
        Chamfer friction coefficient [-].
    cone_angle_deg, chamfer_angle_deg : array_like
        Cone half angle and chamfer angle from the shaft axis [deg].

    Returns
    -------
    numpy.ndarray
        ``T_C / T_I`` [-].
    """
    n, d, psi, r_chamfer, zeta = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (
        n_cones, mean_cone_diameter_mm, cone_angle_deg, chamfer_pitch_diameter_mm, chamfer_angle_deg)))
    cone = np.array([torques.cone_torque(1.0, ni, cone_friction, di / 2000.0, math.radians(pi))
                     for ni, di, pi in zip(n.ravel(), d.ravel(), psi.ravel())])
    index = np.array([torques.index_torque(1.0, ri / 2000.0, chamfer_friction, math.radians(zi))
                      for ri, zi in zip(r_chamfer.ravel(), zeta.ravel())])
    with np.errstate(divide="ignore"):
        return np.where(index > 0.0, cone / np.where(index > 0.0, index, 1.0), np.inf).reshape(n.shape)


def chamfer_angle_for_margin(margin, n_cones, cone_friction, mean_cone_diameter_mm, cone_angle_deg,
                             chamfer_pitch_diameter_mm, chamfer_friction):
    """Smallest chamfer angle from the axis [deg] whose blocking margin ``T_C / T_I`` is ``margin``.

    Inverts eq 16: with ``c = T_C / (margin F r_I)``, ``(1 - mu t) / (mu + t) = c`` gives
    ``t = tan(zeta) = (1 - c mu) / (c + mu)``; ``T_I`` falls as ``zeta`` grows, so every steeper
    chamfer blocks with more margin. Where ``c mu >= 1`` every chamfer blocks (0 is returned).

    Parameters
    ----------
    margin : float
        Required ``T_C / T_I`` [-], at least 1.
    n_cones, cone_friction, mean_cone_diameter_mm, cone_angle_deg, chamfer_pitch_diameter_mm, chamfer_friction
        As :func:`blocking_margin`.

    Returns
    -------
    numpy.ndarray
        Chamfer angle [deg].
    """
    n, d, psi, r_chamfer = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (
        n_cones, mean_cone_diameter_mm, cone_angle_deg, chamfer_pitch_diameter_mm)))
    c = n * cone_friction * (d / r_chamfer) / np.sin(np.radians(psi)) / margin
    tangent = (1.0 - c * chamfer_friction) / (c + chamfer_friction)
    return np.degrees(np.arctan(np.maximum(tangent, 0.0)))


def blocking_friction(synchroniser, geometry, states, forces_n) -> np.ndarray | float:
    """The cone friction [-] the closed forms (:func:`blocking_margin`, :func:`chamfer_angle_for_margin`) take.

    The constant law: ``cone_friction``, as always. A friction law: its value where the ring blocks, as the
    engine's eq 16 check takes it (at III's entry), estimated without a run: the sliding speed of each case's
    free-wheeling slip at the row's mean cone radius, the case's oil, and the mean contact pressure of each
    force of ``forces_n`` [N] on the row's cone; the lowest over the cases and forces (the least margin), one
    value per row of ``geometry`` (``n_cones, mean_cone_diameter_mm, cone_angle_deg, ...``). ``states`` are
    ``(|slip| [rad/s], temperature [°C])`` pairs (:func:`blocking_states`).
    """
    if synchroniser.cone_friction_law == "constant" or not states:
        return synchroniser.cone_friction
    from dctsync.cone_friction import friction_coefficients

    geometry = np.atleast_2d(np.asarray(geometry, dtype=float))
    diameter, angle = geometry[:, 1], np.radians(geometry[:, 2])
    area_per_cone = math.pi * diameter * 2.0 * synchroniser.cone_half_generatrix_mm * 1e-6  # [m²]
    lowest = np.full(len(geometry), np.inf)
    for slip, temperature_c in states:
        for force in forces_n:
            mu = friction_coefficients(synchroniser, slip * diameter / 2000.0, temperature_c,
                                       pressure_pa=float(force) / (np.sin(angle) * area_per_cone))
            lowest = np.minimum(lowest, mu)
    return lowest


def blocking_states(transmission: Transmission, cases) -> tuple:
    """``(|slip| [rad/s], temperature [°C])`` of each case (``shift``, ``temperature_c``, ``output_speed_rpm``)
    where its ring blocks, estimated as the free-wheeling slip of the transmission as given (the drag moves the
    gear little in phases I and II); what :func:`blocking_friction` reads."""
    states = []
    for case in cases:
        model = _case(transmission, case.shift, float(case.temperature_c), float(case.output_speed_rpm) * RPM).model
        try:
            start = solve_free_wheel(model)
        except NoEquilibriumError:
            start = model.locked_speed
        states.append((abs(float(start) - float(model.sleeve_speed)), float(case.temperature_c)))
    return tuple(states)


_CACHE_SIZE = 4096
_CHECKED: dict = {}
_CASES: dict = {}


def _checked_geometry(transmission: Transmission, target: int, geometry: tuple) -> None:
    """Refuse a target synchroniser geometry the transmission file would refuse (checked once per geometry, cached).

    A design changes only the target's synchroniser section, so that section is validated alone
    (its ranges and :func:`dctsync.transmission._synchroniser_problems`) instead of a whole
    :class:`Transmission` per design. A geometry that fails is given to
    :meth:`Transmission.with_values`, which raises the file's own error naming the field.
    """
    key = (id(transmission), target, geometry)
    entry = _CHECKED.get(key)
    if entry is not None and entry is transmission:
        return
    from pydantic import ValidationError

    from dctsync.sections import Synchroniser
    from dctsync.transmission import _synchroniser_problems

    index = next(k for k, gear in enumerate(transmission.gears) if gear.number == target)
    values = {name: (int(round(value)) if name == "n_cones" else float(value)) for name, value in zip(GEOMETRY, geometry)}
    data = transmission.gear(target).synchroniser.model_dump(mode="json", exclude_none=True)
    try:
        problems = _synchroniser_problems(Synchroniser.model_validate({**data, **values}), "")
    except ValidationError:
        problems = True
    if problems:
        transmission.with_values({f"gears.{index}.synchroniser.{name}": value for name, value in values.items()})
    if len(_CHECKED) > _CACHE_SIZE:
        _CHECKED.clear()
    _CHECKED[key] = transmission


@dataclass(frozen=True)
class _Case:
    """What every design of one shift, temperature and sleeve speed shares: the drag model at the reference cone."""

    engaged: int
    target: int
    sleeve_speed: float  # [rad/s]
    model: object  # ShiftDragModel of the transmission as given
    cone_row: int  # the target cone film's element row (-1: the model has none; the geometry changes no drag)
    low: float  # the free-wheel bracket [rad/s]
    high: float


def _case(transmission: Transmission, shift: str, temperature_c: float, sleeve_speed: float) -> _Case:
    """The :class:`_Case` of a shift, built once (cached per transmission)."""
    key = (id(transmission), shift, temperature_c, sleeve_speed)
    entry = _CASES.get(key)
    if entry is not None and entry[0] is transmission:
        return entry[1]
    engaged, target = transmission.shift_pair(shift)
    model = build_drag_model(transmission, target, engaged, sleeve_speed, temperature_c)
    rows = np.flatnonzero(model.target_cone)
    low, high = model.equilibrium_bracket() if model.kind.size else (0.0, 0.0)
    case = _Case(engaged, target, sleeve_speed, model, int(rows[0]) if rows.size else -1, float(low), float(high))
    if len(_CASES) > _CACHE_SIZE:
        _CASES.clear()
    _CASES[key] = (transmission, case)
    return case


def _drag_tables(case: _Case, geometry: np.ndarray) -> np.ndarray:
    """The folded drag table of each geometry row: the case's, with the target cone film's count and radius.

    The same numbers :func:`dctsync.reflection.build_drag_model` writes in that row for a transmission with
    the design's cone (``n_cones``, ``mean_cone_diameter_mm / 2000``), folded by the same kernel.
    """
    model = case.model
    params = np.repeat(model.params[None, :, :], len(geometry), axis=0)
    if case.cone_row >= 0:
        params[:, case.cone_row, 0] = geometry[:, 0]
        params[:, case.cone_row, 1] = geometry[:, 1] / 2000.0
    return fold_drag_tables(model.kind, model.dk, model.dc, params, model.on_idler, model.target_cone)


def design_frame(transmission: Transmission, target: int, designs) -> pd.DataFrame:
    """``designs`` with every column of :data:`VARIABLES`, missing ones from the transmission.

    Raises ``ValueError`` for a column that is no design variable.
    """
    frame = pd.DataFrame(designs).reset_index(drop=True)
    unknown = [name for name in frame.columns if name not in VARIABLES]
    if unknown:
        raise ValueError(f"designs.{unknown[0]}: not a design variable; choose from {', '.join(VARIABLES)}")
    sync = transmission.gear(target).synchroniser
    for name in VARIABLES:
        if name not in frame.columns:
            frame[name] = float(transmission.actuator.sleeve_force_n if name == "sleeve_force_n" else getattr(sync, name))
    try:
        frame = frame[list(VARIABLES)].astype(float)
    except (TypeError, ValueError):
        raise ValueError(f"designs: every value must be a number ({', '.join(VARIABLES)})") from None
    if not np.all(frame["n_cones"] == np.round(frame["n_cones"])):
        raise ValueError("designs.n_cones: must be whole numbers")
    from dctsync.shift import check_sleeve_force

    for force in np.unique(frame["sleeve_force_n"].to_numpy()):  # the geometry is checked by the transmission
        check_sleeve_force(force, "designs.sleeve_force_n")
    return frame


#: A constant design drag [N m] a sizing may take instead of the drag model: above 0 and at most this.
MAX_CONSTANT_DRAG_NM = 1000.0


def check_drag(drag, name: str = "drag"):
    """``"model"``, or a constant drag greater than 0 and at most :data:`MAX_CONSTANT_DRAG_NM` [N m] as a float."""
    if isinstance(drag, str) and drag == "model":
        return drag
    allowed = f"greater than 0 and at most {MAX_CONSTANT_DRAG_NM:g} N m"
    if isinstance(drag, str):
        raise ValueError(f"{name} = {check.echo(drag)}: must be 'model' or a constant drag {allowed}")
    value = check.one_number(name, drag, f"a finite number {allowed}")
    if not 0.0 < value <= MAX_CONSTANT_DRAG_NM:
        raise ValueError(f"{name} = {value:g}: must be {allowed}")
    return value


def _check_output_speed(value, name: str = "output_speed_rpm") -> float:
    """A sleeve speed [rpm] a shift may run at (:data:`dctsync.operating.OUTPUT_SPEED_RANGE_RPM`)."""
    from dctsync.operating import OUTPUT_SPEED_RANGE_RPM

    return check.one_number_in_range(name, value, *OUTPUT_SPEED_RANGE_RPM, "rpm")


def resisting_drag(model, magnitude_nm: float) -> float:
    """A constant drag of ``magnitude_nm`` signed to resist synchronisation (the classical design case) [N m].

    Positive accelerates the idler (``simulate_shift(drag=...)``); the target turns from its
    free-wheeling speed toward the sleeve's, and the design drag pulls the other way.
    """
    try:
        start = solve_free_wheel(model)
    except NoEquilibriumError:
        start = model.locked_speed
    return -math.copysign(float(magnitude_nm), model.sleeve_speed - start)


def evaluate(transmission: Transmission, shift: str, temperature_c: float, designs, *,
             output_speed_rpm: float = DEFAULT_OUTPUT_SPEED_RPM, drag="model", time_limit_s: float = 0.5,
             dog_alignment: float = DOG_ALIGNMENT, rtol: float = RTOL["compiled"],
             second_bump_alignments=()) -> pd.DataFrame:
    """Engage a vector of designs for one shift and temperature in one call of the batch kernel.

    Each row of ``designs`` is a design of the *target* synchroniser and the actuator (columns of
    :data:`VARIABLES`; a missing column keeps the transmission's value). The drag table of each
    distinct cone (``n_cones``, ``mean_cone_diameter_mm``: its unloaded film drags) is built by
    :func:`dctsync.reflection.build_drag_model`, the engine parameters by
    :func:`dctsync.sweep.batch.parameter_matrix` and the runs by :func:`dctsync.sweep.batch.run_group`
    (the numba loop of the sweeps); the metrics are those of :func:`dctsync.shift.simulate_shift`.

    Parameters
    ----------
    transmission : Transmission
    shift : str
        ``"FROM-TO"``.
    temperature_c : float
        Oil temperature [°C].
    designs : pandas.DataFrame or dict of arrays
        One design per row.
    output_speed_rpm : float
        Sleeve (output shaft) speed [rpm].
    drag : "model" or float
        The component drag model, or the magnitude of a constant drag that resists synchronisation
        [N m] (:func:`resisting_drag`; 2 N m is the classical design value).
    time_limit_s, dog_alignment, rtol
        As :func:`dctsync.shift.simulate_shift`.
    second_bump_alignments : sequence of float
        Dog alignments in [0, 1) at which each design is also engaged for its second bump; with any, the
        columns ``worst_dog_peak_contact_force_n``, ``worst_second_bump_ratio`` (the largest over them; NaN
        where no alignment lands on a chamfer), ``worst_bump_dog_alignment`` (where the peak is largest) and
        ``bump_not_engaged_dog_alignment`` (the first alignment whose run did not engage, NaN where every one
        did; the second-bump requirements then fail) are added. The other metrics stay those at ``dog_alignment``.

    Returns
    -------
    pandas.DataFrame
        The design columns, ``cone_area_mm2``, ``blocking_margin`` (``T_C / T_I``; under a cone friction law
        with the law's friction where the ring blocks, as ``cone_torque_nm``), ``outcome``, ``reason`` and every
        metric of :data:`dctsync.shift.METRIC_NAMES`, one row per design.
    """
    engaged, target = transmission.shift_pair(shift)
    temperature_c = transmission.check_temperature(temperature_c, one=True)
    output_speed_rpm = _check_output_speed(output_speed_rpm)
    drag = check_drag(drag)
    from dctsync.shift import _within, check_dog_alignment

    time_limit_s = _within("time_limit_s", time_limit_s, 1e-3, 10.0, "s")
    dog_alignment = check_dog_alignment(dog_alignment)
    rtol = _within("rtol", rtol, 1e-12, 1e-3, "")
    second_bump_alignments = check_alignments(second_bump_alignments)
    frame = design_frame(transmission, target, designs)
    columns = evaluate_rows(transmission, shift, temperature_c, frame.to_numpy(), output_speed_rpm=output_speed_rpm,
                            drag=drag, time_limit_s=time_limit_s, dog_alignment=dog_alignment, rtol=rtol,
                            second_bump_alignments=second_bump_alignments)
    return with_units(pd.DataFrame(columns))


#: Most dog alignments a second-bump requirement may name.
MAX_BUMP_ALIGNMENTS = 12


def check_alignments(values, name: str = "second_bump_alignments") -> tuple[float, ...]:
    """Up to :data:`MAX_BUMP_ALIGNMENTS` dog alignments, each in [0, 1), as a tuple (empty: none)."""
    from dctsync.shift import check_dog_alignment

    if isinstance(values, str) or not hasattr(values, "__len__"):
        raise ValueError(f"{name} = {check.echo(values)}: must be a list of dog alignments, each at least 0 and less than 1")
    if len(values) > MAX_BUMP_ALIGNMENTS:
        raise ValueError(f"{name}: {len(values)} alignments: at most {MAX_BUMP_ALIGNMENTS}")
    return tuple(check_dog_alignment(value, f"{name}.{k}") for k, value in enumerate(values))


def evaluate_rows(transmission: Transmission, shift: str, temperature_c: float, designs: np.ndarray, *,
                  output_speed_rpm: float, drag, time_limit_s: float, dog_alignment: float, rtol: float,
                  second_bump_alignments=()) -> dict:
    """:func:`evaluate` on checked arguments, designs as an ``(n, 5)`` array (columns :data:`VARIABLES`): a dict of columns.

    What a sizing calls many times with a few designs each: no DataFrame and no :class:`Transmission`
    per design. Each distinct geometry is checked once (:func:`_checked_geometry`) and its drag table
    is the case's with the target cone's row changed (:func:`_drag_tables`); each distinct geometry's
    free-wheeling speed is solved once. ``second_bump_alignments`` (checked) adds the worst second bump over
    them (:func:`evaluate`): the designs are engaged again at each alignment but ``dog_alignment`` in the same
    call of the batch kernel (only ``P``'s alignment differs).
    """
    designs = np.asarray(designs, dtype=float).reshape(-1, len(VARIABLES))
    n = len(designs)
    sleeve_speed = float(output_speed_rpm) * RPM
    case = _case(transmission, shift, float(temperature_c), sleeve_speed)
    target = case.target
    geometry = designs[:, 1:]
    keys, inverse = np.unique(geometry, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    for key in keys:
        _checked_geometry(transmission, target, tuple(float(v) for v in key))
    model = case.model
    tables = _drag_tables(case, keys)
    overrides = {("synchroniser", name): geometry[:, k] for k, name in enumerate(GEOMETRY)}
    P = batch.parameter_matrix(transmission, target, sleeve_speed, designs[:, 0], np.full(n, float(dog_alignment)),
                               float(time_limit_s), overrides, float(temperature_c))
    if drag != "model":
        P[:, hybrid.P_CONSTANT_FLAG] = 1.0
        # signed from the transmission's own cone: a design's cone film moves the free wheel too little to turn it
        P[:, hybrid.P_CONSTANT_DRAG] = resisting_drag(model, float(drag))
    others = [a for a in dict.fromkeys(second_bump_alignments) if a != float(dog_alignment)]
    runs = P
    if others:  # the same designs at the other alignments, one block of rows each, in the same kernel call
        runs = np.tile(P, (1 + len(others), 1))
        for k, alignment in enumerate(others, start=1):
            runs[k * n:(k + 1) * n, hybrid.P_ALIGNMENT] = alignment
    status, initial, outcome, C, y = batch.run_group(np.ascontiguousarray(runs), tables, model.kind, model.dk, model.dc,
                                                     model.on_idler, model.target_cone, float(model.locked_speed),
                                                     case.low, case.high, float(rtol), which=np.tile(inverse, 1 + len(others)))
    half_generatrix = transmission.gear(target).synchroniser.cone_half_generatrix_mm
    area = geometry[:, 0] * math.pi * geometry[:, 1] * 2.0 * half_generatrix  # Synchroniser.cone_area_mm2
    blocks = [_metric_block(model, area, np.tile(inverse, 1 + len(others))[k * n:(k + 1) * n], len(keys),
                            *(a[k * n:(k + 1) * n] for a in (runs, status, outcome, C, y)))
              for k in range(1 + len(others))]
    table = blocks[0]
    # a run at a judged alignment that did not engage has no second bump to judge: the requirement fails there
    engaged_at = [(status[k * n:(k + 1) * n] == batch.FREE_WHEEL_OK) & (outcome[k * n:(k + 1) * n] == hybrid.ENGAGED)
                  for k in range(1 + len(others))]
    status, outcome, C = status[:n], outcome[:n], C[:n]
    ran = status == batch.FREE_WHEEL_OK
    columns = {name: designs[:, k] for k, name in enumerate(VARIABLES)}
    columns["cone_area_mm2"] = area
    # T_C / T_I (eq 16) with the cone torque of the metrics: under a friction law its mu where the ring blocks
    cone = np.where(np.isnan(table["cone_torque_nm"]), P[:, hybrid.P_CONE], table["cone_torque_nm"])
    columns["blocking_margin"] = cone / P[:, hybrid.P_INDEX]
    columns["outcome"] = np.array([hybrid.OUTCOMES[int(c)] if ok else "error" for c, ok in zip(outcome, ran)], dtype=object)
    columns["reason"] = np.array([hybrid.REASONS[int(r)] if ok else "no free-wheeling speed: the drags have no balance"
                                  for r, ok in zip(np.nan_to_num(C[:, hybrid.C_REASON]), ran)], dtype=object)
    columns.update({name: values for name, values in table.items() if name not in columns})
    if len(second_bump_alignments):
        at = dict(zip([float(dog_alignment), *others], blocks))
        judged = [at[a] for a in dict.fromkeys(second_bump_alignments)]
        peaks = np.array([block["dog_peak_contact_force_n"] for block in judged])
        columns["worst_dog_peak_contact_force_n"] = np.fmax.reduce(peaks, axis=0)
        columns["worst_second_bump_ratio"] = np.fmax.reduce(np.array([block["second_bump_ratio"] for block in judged]), axis=0)
        largest = np.argmax(np.nan_to_num(peaks, nan=-np.inf), axis=0)
        alignments = np.array(list(dict.fromkeys(second_bump_alignments)))
        columns["worst_bump_dog_alignment"] = np.where(np.isnan(columns["worst_dog_peak_contact_force_n"]), np.nan,
                                                       alignments[largest])
        engaged = dict(zip([float(dog_alignment), *others], engaged_at))
        failed = ~np.array([engaged[a] for a in alignments])
        columns["bump_not_engaged_dog_alignment"] = np.where(failed.any(axis=0), alignments[np.argmax(failed, axis=0)],
                                                             np.nan)
    return columns


def _metric_block(model, area, inverse, geometries, P, status, outcome, C, y) -> dict:
    """The metrics of one block of rows (one alignment), each geometry's rows with its cone area; NaN where no run."""
    table = {name: np.full(len(P), np.nan) for name in METRIC_NAMES}
    ran = status == batch.FREE_WHEEL_OK
    for j in range(geometries):
        rows = np.flatnonzero((inverse == j) & ran)
        if rows.size:
            values = metrics_table(model, area[rows[0]], P[rows], C[rows], y[rows], outcome[rows])
            for name in METRIC_NAMES:
                table[name][rows] = values[name]
    return table


@dataclass(frozen=True)
class Requirements:
    """What every shift at every temperature must meet.

    ``engagement_time_limit_s`` applies to every shift unless ``time_limits_s`` names the shift
    (``{"2-1": 0.15}``); ``time_metric`` is ``"engagement_time_s"`` (sleeve fully engaged) or
    ``"speed_matching_time_s"``. The thermal limits are on the specific friction work
    ``W / A`` [J/mm²] and the mean specific friction power ``W / (A t_s)`` [W/mm²]. The second bump
    (the compliant dog contact's peak force ``max_dog_peak_contact_force_n`` [N] and its ratio to the
    synchronising force ``max_second_bump_ratio``) is judged, when a limit is given, at the worst of
    ``second_bump_alignments`` (dog alignments in [0, 1); the worst of these, not of the gear: list alignments
    near the gap window's edge for that); a sized synchroniser must have
    ``dog_contact = "compliant"`` for it.
    """

    engagement_time_limit_s: float = 0.1
    time_limits_s: dict = field(default_factory=dict)
    min_blocking_margin: float = 1.1
    specific_friction_work_limit_j_mm2: float | None = None
    mean_friction_power_limit_w_mm2: float | None = None
    time_metric: str = "engagement_time_s"
    max_dog_peak_contact_force_n: float | None = None
    max_second_bump_ratio: float | None = None
    second_bump_alignments: tuple = SECOND_BUMP_ALIGNMENTS

    def __post_init__(self):
        # alignments away from the default without a limit would be silently unused (no extra run is made)
        # (before any check: a bad value is named where the requirements are checked, not here)
        given = not isinstance(self.second_bump_alignments, (list, tuple)) or \
            tuple(self.second_bump_alignments) != SECOND_BUMP_ALIGNMENTS
        if self.max_dog_peak_contact_force_n is None and self.max_second_bump_ratio is None and given:
            warnings.warn(f"requirements.second_bump_alignments = {echo(list(self.second_bump_alignments))}: has no effect "
                          "without a second-bump limit (give max_dog_peak_contact_force_n or max_second_bump_ratio to "
                          "judge the second bump there, or leave it out)", IgnoredSettingWarning, stacklevel=3)

    def time_limit(self, shift: str) -> float:
        return float(self.time_limits_s.get(shift, self.engagement_time_limit_s))

    def bump_limits(self) -> dict:
        """``{requirement: limit}`` of the second-bump requirements given (empty: the second bump is not judged)."""
        limits = {"dog_peak_contact_force": self.max_dog_peak_contact_force_n, "second_bump_ratio": self.max_second_bump_ratio}
        return {name: float(limit) for name, limit in limits.items() if limit is not None}

    def judged_alignments(self) -> tuple:
        """The dog alignments each design is engaged at for its second bump (none when no bump limit is given)."""
        return tuple(float(a) for a in self.second_bump_alignments) if self.bump_limits() else ()

    def thermal_limits(self, synchroniser) -> tuple[float, float]:
        """``(work [J/mm²], mean power [W/mm²])``: the given limits, else those of the synchroniser's cone material.

        The material's are :func:`dctsync.thermal.cone_material`'s (the limits ``thermal_limit_exceeded``
        judges); a transmission without a material takes brass's (:data:`FALLBACK_WORK_LIMIT_J_MM2`).
        """
        work, power = FALLBACK_WORK_LIMIT_J_MM2, FALLBACK_POWER_LIMIT_W_MM2
        material = getattr(synchroniser, "cone_material", None)
        if material is not None:
            from dctsync import thermal

            row = thermal.cone_material(material)
            work, power = row.specific_friction_work_limit_j_mm2, row.friction_power_limit_w_mm2
        return (float(self.specific_friction_work_limit_j_mm2 if self.specific_friction_work_limit_j_mm2 is not None else work),
                float(self.mean_friction_power_limit_w_mm2 if self.mean_friction_power_limit_w_mm2 is not None else power))


def requirement_margins(results, requirements: Requirements, shift: str, thermal_limits: tuple[float, float]) -> dict:
    """``{requirement: margin}`` of :func:`judge`, for a DataFrame or the dict of columns of :func:`evaluate_rows`.

    The second-bump requirements appear only when a limit is given (:meth:`Requirements.bump_limits`); they
    read the worst over the alignments (``worst_*`` columns). A design whose run at every alignment engaged
    and none landed has no bump (margin 1, the limit untouched); one whose run at any alignment did not engage
    (``bump_not_engaged_dog_alignment`` names the first) fails them (margin -inf).
    """
    def column(name):
        return np.asarray(results[name], dtype=float)

    time_value = column(requirements.time_metric)
    limit = requirements.time_limit(shift)
    engaged = np.asarray(results["outcome"]) == "engaged"
    power = np.nan_to_num(column("mean_friction_power_w_mm2"), nan=0.0)
    work_limit, power_limit = thermal_limits
    margins = {
        "blocking_margin": (column("blocking_margin") - requirements.min_blocking_margin) / requirements.min_blocking_margin,
        "engaged": np.where(engaged, 0.0, -np.inf),
        "engagement_time": np.where(np.isfinite(time_value), (limit - time_value) / limit, -np.inf),
        "specific_friction_work": (work_limit - column("specific_friction_work_j_mm2")) / work_limit,
        "mean_friction_power": (power_limit - power) / power_limit,
    }
    worst = {"dog_peak_contact_force": "worst_dog_peak_contact_force_n", "second_bump_ratio": "worst_second_bump_ratio"}
    for name, bump_limit in requirements.bump_limits().items():
        landed_or_none = np.nan_to_num((bump_limit - column(worst[name])) / bump_limit, nan=1.0)
        margins[name] = np.where(np.isnan(column("bump_not_engaged_dog_alignment")), landed_or_none, -np.inf)
    return margins


def meets_all(results, requirements: Requirements, shift: str, thermal_limits: tuple[float, float]) -> np.ndarray:
    """Whether each design meets every requirement (:func:`judge`'s ``failed == ""``), without a DataFrame."""
    margins = requirement_margins(results, requirements, shift, thermal_limits)
    return np.logical_and.reduce([margins[name] >= 0.0 for name in REQUIREMENTS if name in margins])


def judge(results: pd.DataFrame, requirements: Requirements, shift: str, thermal_limits: tuple[float, float]) -> pd.DataFrame:
    """Each requirement's margin (``(limit - value) / limit``; negative fails) and the first that fails.

    ``thermal_limits`` are the work [J/mm²] and mean power [W/mm²] limits of the synchroniser
    (:meth:`Requirements.thermal_limits`).

    Columns ``margin_<requirement>`` for :data:`REQUIREMENTS` (``engaged``: 0 or -inf) and ``failed``
    (the first failing requirement, ``""`` when the design meets all).
    """
    margins = requirement_margins(results, requirements, shift, thermal_limits)
    out = pd.DataFrame({f"margin_{name}": values for name, values in margins.items()})
    out["failed"] = first_failed(margins)
    return out


def first_failed(margins: dict) -> np.ndarray:
    """The first requirement of :data:`REQUIREMENTS` each design fails (``""`` when it meets all), from its margins."""
    failed = np.full(len(margins[REQUIREMENTS[0]]), "", dtype=object)
    for name in reversed([name for name in REQUIREMENTS if name in margins]):
        failed = np.where(~(margins[name] >= 0.0), name, failed)
    return failed


def default_temperatures(transmission: Transmission) -> list[float]:
    """0, 20, 40 and 60 °C, and -20 °C first where the fluid table was fitted down to it (else it extrapolates)."""
    low, high = transmission.fluid_model.fitted_range_c
    cold = [COLD_TEMPERATURE_C] if low <= COLD_TEMPERATURE_C <= high else []
    return cold + [t for t in DEFAULT_TEMPERATURES_C if transmission.fluid.valid_range_c[0] <= t <= transmission.fluid.valid_range_c[1]]
