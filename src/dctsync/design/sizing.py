"""Synchroniser sizing: the smallest design that meets every requirement with the full drag model.

:func:`evaluate` runs a vector of designs (sleeve force and the target synchroniser's cone and
chamfer geometry, one row each) for one shift and temperature in one call of the sweep batch kernel
(:func:`dctsync.sweep.batch.run_group`); :func:`size` searches the designs of every synchroniser of a
transmission for a set of shifts and temperatures. docs/design.md explains the objective, the
structure the search exploits, and the smoothness of each metric in the design variables.

Objective (lexicographic): the least actuator force (one actuator drives every sleeve, as in
:class:`dctsync.sections.Actuator`), then, at that force, the least cone friction area of each
synchroniser (``n pi d_m 2 L``). Design variables per synchroniser: ``n_cones`` (integer),
``mean_cone_diameter_mm``, ``cone_angle_deg`` and ``chamfer_angle_deg``; a variable without bounds
keeps each synchroniser's own value.

Structure used:

* the blocking margin ``T_C / T_I`` (paper eq 16) does not depend on the force; given the cone, the
  chamfer angle that meets a margin is a closed form (:func:`chamfer_angle_for_margin`), and the
  steepest such chamfer (the largest index torque: fastest unblocking, most resistant to block-out)
  is taken;
* the engagement time falls with the force and the friction power rises with it, so each
  requirement bounds the force on one side: a scan of the force on a log grid followed by a
  bisection finds the least feasible force of each geometry; non-monotone pieces (dog indexing) are
  caught by the scan at its resolution;
* at a given force every requirement is monotone in the mean cone diameter (more torque, more area),
  so the least area is a bisection on the diameter for each number of cones (enumerated) and cone
  angle (a small grid).

Here: :func:`size`, its argument checks, the verification and repair passes, the polish of each force
and the sized transmission. Its rooms, re-exported here: :mod:`dctsync.design.search` (the least force
and the least cone area), :mod:`dctsync.design.sizing_result` (:class:`SizingResult`, its tables and the
feasible region) and :mod:`dctsync.design.evaluation` (evaluating and judging designs).
"""

from __future__ import annotations

import math
import time

import numpy as np

from dctsync import _validation as check
from dctsync.design.evaluation import (  # noqa: F401  (re-exported: evaluating designs was here)
    COLD_TEMPERATURE_C,
    DEFAULT_OUTPUT_SPEED_RPM,
    DEFAULT_TEMPERATURES_C,
    FALLBACK_POWER_LIMIT_W_MM2,
    FALLBACK_WORK_LIMIT_J_MM2,
    GEOMETRY,
    MAX_CONSTANT_DRAG_NM,
    REQUIREMENTS,
    VARIABLES,
    Requirements,
    _check_output_speed,
    blocking_margin,
    blocking_states,
    chamfer_angle_for_margin,
    check_drag,
    default_temperatures,
    design_frame,
    evaluate,
    judge,
    resisting_drag,
)
from dctsync.design.search import (  # noqa: F401  (re-exported: these were dctsync.design.sizing's)
    CONE_ANGLE_POINTS,
    DIAMETER_TOLERANCE_MM,
    FORCE_SCAN_POINTS,
    FORCE_TOLERANCE,
    Case,
    _area,
    _at_force,
    _bisect_force,
    _bounds,
    _chamfer,
    _Counter,
    _designs,
    _each,
    _feasible,
    _frame,
    _geometries,
    _least_area,
    _least_area_design,
    _least_force,
    _Problem,
    _search,
)
from dctsync.design.sizing_result import (  # noqa: F401  (re-exported: these were dctsync.design.sizing's)
    LESS_FORCE,
    REGION_LABELS,
    SizingResult,
    _case_table,
    _design_table,
    comparison_table,
    feasible_region,
)
from dctsync.transmission import Transmission, TransmissionError

#: Most verifications of :func:`size`; between two, the synchronisers that failed are sized again beside the others.
#: The cold unloaded cone films couple the synchronisers (a larger cone drags more on its neighbours' shifts):
#: the bundled spec needs six since the open clutch no longer floods its gaps (issue 20).
MAX_PASSES = 10


def _check_size_arguments(transmission, shifts, temperatures_c, requirements, variables, drag, output_speed_rpm,
                          engine_speed_rpm, time_limit_s, force_sharing, region, progress) -> None:
    """Refuse what a sizing spec file refuses (:class:`dctsync.design.spec.SizingSpec`, the same checks and
    words, the keywords as its fields), and the keywords no file has."""
    import dataclasses

    from dctsync.design.spec import SizingSpec

    if not isinstance(requirements, Requirements):
        raise ValueError(f"requirements = {check.echo(requirements)}: must be a Requirements")
    data = {"requirements": {key: list(value) if isinstance(value, tuple) else value
                             for key, value in dataclasses.asdict(requirements).items() if value is not None},
            "force_sharing": force_sharing}
    if shifts is not None:
        data["shifts"] = list(shifts) if not isinstance(shifts, str) else shifts
    if temperatures_c is not None:
        data["temperatures_c"] = list(np.atleast_1d(temperatures_c).tolist()) if not isinstance(temperatures_c, str) else temperatures_c
    if not isinstance(variables, (dict, type(None))):
        raise ValueError(f"variables = {check.echo(variables)}: must be a mapping {{name: (low, high)}}")
    bounds = {}
    for name, pair in (variables or {}).items():
        if isinstance(pair, str) or not hasattr(pair, "__len__") or len(pair) != 2:
            raise ValueError(f"variables.{name} = {check.echo(pair)}: must be (low, high)")
        bounds[name] = {"low": pair[0], "high": pair[1]}
    data["variables"] = bounds
    if engine_speed_rpm is not None:
        data["engine_speed_rpm"] = engine_speed_rpm
    if isinstance(output_speed_rpm, dict):
        for shift, speed in output_speed_rpm.items():
            _check_output_speed(speed, f"output_speed_rpm.{shift}")
    elif engine_speed_rpm is None or output_speed_rpm != DEFAULT_OUTPUT_SPEED_RPM:
        data["output_speed_rpm"] = output_speed_rpm
    SizingSpec.from_dict(data, transmission=transmission)
    if time_limit_s is not None:
        from dctsync.shift import _within

        _within("time_limit_s", time_limit_s, 1e-3, 10.0, "s")
    check.flag("region", region)
    check.flag("progress", progress)


def size(transmission: Transmission, shifts=None, temperatures_c=None, requirements: Requirements | None = None,
         variables: dict | None = None, *, drag="model", output_speed_rpm=DEFAULT_OUTPUT_SPEED_RPM, engine_speed_rpm=None,
         time_limit_s=None, force_sharing="shared", region=True, progress=False) -> SizingResult:
    """The smallest synchroniser designs and actuator force that meet every requirement.

    Parameters
    ----------
    transmission : Transmission
        The transmission whose synchronisers are sized (its values are the reference design).
    shifts : list of str, optional
        ``"FROM-TO"`` shifts; every adjacent one (:meth:`Transmission.adjacent_shifts`) when omitted.
        Each synchroniser is sized for the shifts that engage its gear.
    temperatures_c : list of float, optional
        Oil temperatures [°C]; :func:`default_temperatures` when omitted.
    requirements : Requirements, optional
    variables : dict, optional
        ``{name: (low, high)}`` for names of :data:`VARIABLES`; a variable not named keeps each
        synchroniser's (or the actuator's) value. Geometry bounds apply to every synchroniser.
    drag : "model" or float
        The component drag model, or a constant drag resisting synchronisation [N m] (2 N m: the
        classical design value).
    output_speed_rpm : float or dict
        Sleeve speed of every shift, or ``{shift: rpm}`` [rpm].
    engine_speed_rpm : float, optional
        The operating point as the engine speed in the engaged gear [rpm], the same for every shift;
        each shift's sleeve speed follows (:func:`dctsync.operating.output_speed_rpm`, which refuses
        an engine outside its range). Replaces ``output_speed_rpm``.
    time_limit_s : float, optional
        Simulated time of a run [s]; 1.5 × the longest engagement-time limit when omitted (a slower run
        fails anyway), at least 0.5 s for a speed-matching limit (the run must still engage).
    force_sharing : {"shared", "per_synchroniser"}
        One actuator force for every sleeve (the least that lets every synchroniser meet its cases), or
        each synchroniser its own least force (actuators, or piston areas, per shift rail).
    region : bool
        Also tabulate the feasible region (force × mean cone diameter) of the synchroniser that sets the force.
    progress : bool
        Report progress on stderr.

    Returns
    -------
    SizingResult
    """
    started = time.perf_counter()
    requirements = requirements or Requirements()
    _check_size_arguments(transmission, shifts, temperatures_c, requirements, variables, drag, output_speed_rpm,
                          engine_speed_rpm, time_limit_s, force_sharing, region, progress)
    drag = check_drag(drag)
    variables = {name: (float(low), float(high)) for name, (low, high) in (variables or {}).items()}
    shifts = list(transmission.adjacent_shifts() if shifts is None else shifts)
    temperatures = [float(t) for t in (default_temperatures(transmission) if temperatures_c is None else temperatures_c)]
    transmission.check_temperature(temperatures)
    pairs = {shift: transmission.shift_pair(shift) for shift in shifts}
    longest = max([requirements.time_limit(s) for s in shifts] + [requirements.engagement_time_limit_s])
    if time_limit_s is None:  # a run slower than the limit fails anyway; a speed-matching limit needs the whole engagement
        time_limit_s = 1.5 * longest if requirements.time_metric == "engagement_time_s" else max(0.5, 3.0 * longest)
    time_limit_s = float(min(10.0, time_limit_s))
    speeds = output_speed_rpm if isinstance(output_speed_rpm, dict) else {}
    default_speed = DEFAULT_OUTPUT_SPEED_RPM if isinstance(output_speed_rpm, dict) else float(output_speed_rpm)
    label = f"constant drag {float(drag):g} N m" if drag != "model" else "component drag"

    def sleeve_speed(shift: str) -> float:
        if engine_speed_rpm is None:
            return float(speeds.get(shift, default_speed))
        from dctsync import operating

        return float(operating.output_speed_rpm(transmission, shift, engine_speed_rpm=float(engine_speed_rpm)))

    counter = _Counter(progress, label)

    problems = []
    force_bounds = _bounds(variables, "sleeve_force_n", transmission.actuator.sleeve_force_n)
    for gear in sorted({target for _, target in pairs.values()}):
        sync = transmission.gear(gear).synchroniser
        reference = {name: float(getattr(sync, name)) for name in GEOMETRY}
        cases = [Case(f"{e}-{t}", temp, sleeve_speed(f"{e}-{t}")) for shift, (e, t) in pairs.items() if t == gear
                 for temp in temperatures]
        bounds = {name: _bounds(variables, name, reference[name]) for name in GEOMETRY}
        law = {} if sync.cone_friction_law == "constant" else {  # where the ring blocks, for the chamfer's closed form
            "blocking_states": blocking_states(transmission, cases), "force_range": tuple(sorted(set(force_bounds)))}
        problems.append(_Problem(gear, cases, reference, bounds, requirements.thermal_limits(sync), **law))
    if force_sharing not in ("shared", "per_synchroniser"):
        raise ValueError(f"force_sharing = {force_sharing!r}: must be 'shared' or 'per_synchroniser'")

    try:
        force, setter, chosen, scans = _search(transmission, problems, requirements, force_bounds, drag, time_limit_s, counter,
                                               force_sharing == "shared")
        sized = _sized_transmission(transmission, force, chosen)
        base = transmission
        for attempt in range(1, MAX_PASSES + 1):
            counter.stage(f"verifying with simulate_shift (pass {attempt})", 1)
            cases = _case_table(transmission, sized, problems, chosen, force, requirements, drag, time_limit_s, setter)
            counter.advance(len(cases))
            failing = set(cases.loc[~cases["meets_all"].astype(bool), "gear"])
            repairable = [p for p in problems if p.gear in failing and chosen[p.gear] is not None]
            if sized is None or not repairable or attempt == MAX_PASSES:
                break
            # The unloaded cones of the other synchronisers drag on each shift (their films), and the search saw
            # them at their reference geometry: size the failing ones again beside the others' sized designs.
            base = sized
            counter.stage("least cone area beside the sized synchronisers", len(repairable))
            chosen.update(zip((p.gear for p in repairable), _each(lambda problem: _least_area_design(
                base, problem, requirements, force[problem.gear], drag, time_limit_s, counter), repairable)))
            lost = [p for p in repairable if chosen[p.gear] is None]
            if lost and force_sharing == "shared":  # the force must rise: search everything again beside the others
                force, setter, chosen, scans = _search(base, problems, requirements, force_bounds, drag, time_limit_s,
                                                       counter, True)
            elif lost:  # each lost synchroniser finds its own force again beside the others
                again = _search(base, lost, requirements, force_bounds, drag, time_limit_s, counter, False)
                force.update(again[0])
                chosen.update(again[2])
                scans.update(again[3])
                setter = max((g for g in chosen if chosen[g] is not None), key=lambda g: force[g], default=None)
            sized = _sized_transmission(transmission, force, chosen)
        if sized is not None and bool(cases["meets_all"].all()):
            force, sized, cases, chosen = _polish(transmission, sized, problems, chosen, force, force_bounds, requirements, drag,
                                          time_limit_s, counter, force_sharing == "shared", setter, cases)
        designs = _design_table(transmission, problems, chosen, force, requirements, scans)
        figure_data = None
        if region and setter is not None and chosen.get(setter) is not None:
            counter.stage("tabulating the feasible region", 1)
            figure_data = feasible_region(base, next(p for p in problems if p.gear == setter), chosen[setter],
                                          force[setter], force_bounds, requirements, drag, time_limit_s, counter)
    finally:
        counter.close()
    used = [force[gear] for gear, geometry in chosen.items() if geometry is not None]
    return SizingResult(drag=drag, sleeve_force_n=max(used) if used else math.nan, forces=force, designs=designs, cases=cases, transmission=sized,
                        requirements=requirements, region=figure_data, seconds=time.perf_counter() - started,
                        runs=counter.runs, passes=attempt)


def _polish(transmission, sized, problems, chosen, force, force_bounds, requirements, drag, time_limit_s, counter,
            shared_force, setter, cases):
    """Lower each force to the least its final geometry needs beside the others' final designs.

    The search fixed the force on the scanned geometries with the other synchronisers at their
    reference cones; the final geometry, beside the final others, may need less. Kept only if the
    verification with simulate_shift still meets every case. Returns ``(force, sized, cases, chosen)``.
    """
    counter.stage("least force of the sized designs", len(problems))
    lower = dict(force)

    def least_force(problem):
        geometry = chosen[problem.gear]
        low = max(force_bounds[0], force[problem.gear] / 1.5)
        if _feasible(sized, problem, _designs(geometry[None, :], low), requirements, drag, time_limit_s, counter).all():
            return low
        return float(_bisect_force(sized, problem, geometry[None, :], low, force[problem.gear], requirements, drag,
                                   time_limit_s, counter)[1][0])

    placed = [problem for problem in problems if chosen[problem.gear] is not None]
    lower.update(zip((p.gear for p in placed), _each(least_force, placed)))
    if shared_force:
        largest = max(lower[p.gear] for p in problems if chosen[p.gear] is not None)
        lower = {gear: largest for gear in lower}
    if all(lower[gear] >= force[gear] for gear in force if chosen[gear] is not None):
        return force, sized, cases, chosen
    original = chosen
    chosen = {gear: (geometry if geometry is None else _at_force(
        next(p for p in problems if p.gear == gear), transmission.gear(gear).synchroniser, geometry, requirements,
        lower[gear])) for gear, geometry in chosen.items()}  # a friction law's chamfer follows the force
    polished = _sized_transmission(transmission, lower, chosen)
    checked = _case_table(transmission, polished, problems, chosen, lower, requirements, drag, time_limit_s, setter)
    counter.advance(len(checked))
    if not bool(checked["meets_all"].all()):
        return force, sized, cases, original
    return lower, polished, checked, chosen


def _sized_transmission(transmission, force, chosen) -> Transmission | None:
    """The transmission with the sized geometry; its actuator force the largest sized force (None if none)."""
    used = [force[gear] for gear, geometry in chosen.items() if geometry is not None]
    if not used:
        return None
    updates = {"actuator.sleeve_force_n": float(max(used))}
    for index, gear in enumerate(transmission.gears):
        geometry = chosen.get(gear.number)
        if geometry is not None:
            for name, value in zip(GEOMETRY, geometry):
                updates[f"gears.{index}.synchroniser.{name}"] = int(round(value)) if name == "n_cones" else float(value)
    try:
        return transmission.with_values(updates)
    except TransmissionError:  # pragma: no cover - every geometry was validated by evaluate
        return None


__all__ = [
    "GEOMETRY",
    "REQUIREMENTS",
    "MAX_CONSTANT_DRAG_NM",
    "VARIABLES",
    "Requirements",
    "SizingResult",
    "blocking_margin",
    "chamfer_angle_for_margin",
    "check_drag",
    "comparison_table",
    "default_temperatures",
    "evaluate",
    "feasible_region",
    "judge",
    "resisting_drag",
    "size",
]
