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
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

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
    chamfer_angle_for_margin,
    check_drag,
    default_temperatures,
    design_frame,
    evaluate,
    judge,
    resisting_drag,
)
from dctsync.reflection import (
    RPM,
    build_drag_model,
)
from dctsync.shift import simulate_shift
from dctsync.transmission import Transmission, TransmissionError

#: Relative width of the final force bracket, and width of the final diameter bracket [mm].
FORCE_TOLERANCE = 0.002
DIAMETER_TOLERANCE_MM = 0.05
#: Force scan points, and the cone angles of the geometry grids (the bounds).
FORCE_SCAN_POINTS = 16
CONE_ANGLE_POINTS = 2
#: The force of the "what fails with less force" check, as a share of the sized force.
LESS_FORCE = 0.99
#: Most verifications of :func:`size`; between two, the synchronisers that failed are sized again beside the others.
#: The cold unloaded cone films couple the synchronisers (a larger cone drags more on its neighbours' shifts):
#: the bundled spec needs six since the open clutch no longer floods its gaps (issue 20).
MAX_PASSES = 10


# ----------------------------------------------------------------------------- the search


@dataclass(frozen=True)
class Case:
    """One shift at one temperature, with its sleeve speed [rpm]."""

    shift: str
    temperature_c: float
    output_speed_rpm: float


@dataclass
class SizingResult:
    """What :func:`size` found (SI inside, units in the column names).

    ``designs`` has one row per synchroniser (reference and sized values side by side),
    ``cases`` one row per shift and temperature (the binding requirement at the sized design,
    verified with :func:`dctsync.shift.simulate_shift`), ``transmission`` the sized transmission,
    ``region`` the feasible region of the force-setting synchroniser for :func:`dctsync.plots.sizing_region`.
    """

    drag: object
    sleeve_force_n: float  # the actuator's: the shared force, or the largest of the per-synchroniser ones
    forces: dict  # {gear: sized force [N]}
    designs: pd.DataFrame
    cases: pd.DataFrame
    transmission: Transmission | None
    requirements: Requirements
    region: dict | None = None
    seconds: float = 0.0
    runs: int = 0
    passes: int = 1

    @property
    def feasible(self) -> bool:
        return bool(self.designs["feasible"].all()) and bool(self.cases["meets_all"].all())


class _Counter:
    """Runs of the batch kernel and progress on stderr (a bar on a terminal, else a line every few seconds)."""

    INTERVAL_S = 5.0

    def __init__(self, enabled: bool, label: str):
        self.runs = 0
        self.enabled = enabled
        self.label = label
        self.live = enabled and sys.stderr.isatty()
        self._bar = None
        self._last = 0.0
        self._stage = ""

    def stage(self, text: str, total: int):
        self._stage = text
        if self.live:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
            )

            if self._bar is None:
                self._bar = Progress(TextColumn("[bold]size"), TextColumn("{task.description}"), BarColumn(),
                                     MofNCompleteColumn(), TimeElapsedColumn(), console=Console(file=sys.stderr))
                self._bar.start()
                self._task = self._bar.add_task(text, total=total)
            else:
                self._bar.reset(self._task, total=total, description=text)
        elif self.enabled:
            print(f"size ({self.label}): {text}", file=sys.stderr, flush=True)
            self._last = time.perf_counter()

    def advance(self, runs: int):
        self.runs += runs
        if self._bar is not None:
            self._bar.advance(self._task)
        elif self.enabled and time.perf_counter() - self._last > self.INTERVAL_S:
            print(f"size ({self.label}): {self._stage}: {self.runs:,} runs so far", file=sys.stderr, flush=True)
            self._last = time.perf_counter()

    def close(self):
        if self._bar is not None:
            self._bar.stop()
            self._bar = None


@dataclass
class _Problem:
    """Everything the search needs about one synchroniser."""

    gear: int
    cases: list
    reference: dict
    bounds: dict  # geometry name -> (low, high), or a fixed value as (v, v)
    thermal_limits: tuple  # (work [J/mm²], mean power [W/mm²])


def _bounds(variables: dict, name: str, default: float) -> tuple[float, float]:
    low, high = variables.get(name, (default, default))
    return float(low), float(high)


def _chamfer(problem: _Problem, sync, geometry: np.ndarray, requirements: Requirements) -> np.ndarray:
    """The chamfer angle of each geometry row: fixed, or the steepest with the required blocking margin."""
    low, high = problem.bounds["chamfer_angle_deg"]
    if low == high:
        return np.full(len(geometry), low)
    needed = chamfer_angle_for_margin(requirements.min_blocking_margin * (1.0 + 1e-6), geometry[:, 0], sync.cone_friction,
                                      geometry[:, 1], geometry[:, 2], sync.chamfer_pitch_diameter_mm, sync.chamfer_friction)
    return np.clip(np.ceil(needed * 100.0) / 100.0, low, high)


def _feasible(transmission, problem, designs: pd.DataFrame, requirements, drag, time_limit_s, counter, detail=False):
    """``ok`` (rows × cases) and, with ``detail``, the judged frames per case."""
    ok = np.ones((len(designs), len(problem.cases)), dtype=bool)
    frames = []
    for k, case in enumerate(problem.cases):
        results = evaluate(transmission, case.shift, case.temperature_c, designs, output_speed_rpm=case.output_speed_rpm,
                           drag=drag, time_limit_s=time_limit_s)
        verdict = judge(results, requirements, case.shift, problem.thermal_limits)
        ok[:, k] = verdict["failed"].to_numpy() == ""
        counter.advance(len(designs))
        if detail:
            frames.append(pd.concat([results, verdict], axis=1))
    return (ok, frames) if detail else ok


def _geometries(problem, sync, requirements, diameters) -> np.ndarray:
    """Rows ``(n, d, psi, zeta)`` over the integer cone counts, the given diameters and the cone-angle grid."""
    n_low, n_high = problem.bounds["n_cones"]
    psi_low, psi_high = problem.bounds["cone_angle_deg"]
    cones = np.arange(int(round(n_low)), int(round(n_high)) + 1)
    angles = np.unique(np.linspace(psi_low, psi_high, CONE_ANGLE_POINTS if psi_high > psi_low else 1))
    grid = np.array([(n, d, psi, 0.0) for n in cones for d in diameters for psi in angles], dtype=float)
    grid[:, 3] = _chamfer(problem, sync, grid, requirements)
    return grid


def _frame(geometry: np.ndarray, force) -> pd.DataFrame:
    frame = pd.DataFrame(geometry, columns=list(GEOMETRY))
    frame.insert(0, "sleeve_force_n", np.broadcast_to(np.asarray(force, dtype=float), len(frame)))
    return frame


def _least_force(transmission, problem, sync, requirements, force_bounds, drag, time_limit_s, counter):
    """Scan the force over a geometry grid: ``(forces, geometry, feasible[g, f])``."""
    d_high = problem.bounds["mean_cone_diameter_mm"][1]
    # The least force is at the largest cone: its torque grows with the diameter, its friction power per
    # area and its blocking margin do not fall (the smaller cones are the area search's business).
    diameters = [d_high]
    geometry = _geometries(problem, sync, requirements, diameters)
    forces = np.unique(np.geomspace(force_bounds[0], force_bounds[1], FORCE_SCAN_POINTS if force_bounds[1] > force_bounds[0] else 1))
    rows = np.repeat(geometry, forces.size, axis=0)
    designs = _frame(rows, np.tile(forces, len(geometry)))
    ok = _feasible(transmission, problem, designs, requirements, drag, time_limit_s, counter)
    return forces, geometry, ok.all(axis=1).reshape(len(geometry), forces.size)


def _bisect_force(transmission, problem, geometry, low, high, requirements, drag, time_limit_s, counter):
    """Least force in ``(low, high]`` at which each geometry row meets every case (``high`` feasible)."""
    low = np.full(len(geometry), float(low))
    high = np.full(len(geometry), float(high))
    while np.any(high / low - 1.0 > FORCE_TOLERANCE):
        middle = np.sqrt(low * high)
        ok = _feasible(transmission, problem, _frame(geometry, middle), requirements, drag, time_limit_s, counter).all(axis=1)
        high = np.where(ok, middle, high)
        low = np.where(ok, low, middle)
    return low, high


def _least_area(transmission, problem, sync, requirements, force, drag, time_limit_s, counter):
    """At ``force``, the least diameter of each (cone count, cone angle) that meets every case: ``(geometry, ok)``."""
    d_low, d_high = problem.bounds["mean_cone_diameter_mm"]
    lows = _geometries(problem, sync, requirements, [d_low])
    highs = _geometries(problem, sync, requirements, [d_high])
    at_low = _feasible(transmission, problem, _frame(lows, force), requirements, drag, time_limit_s, counter).all(axis=1)
    at_high = at_low | _feasible(transmission, problem, _frame(highs, force), requirements, drag, time_limit_s, counter).all(axis=1)
    best = np.where(at_low[:, None], lows, highs)
    searching = ~at_low & at_high
    lo, hi = lows[searching, 1].copy(), highs[searching, 1].copy()
    while searching.any() and np.any(hi - lo > DIAMETER_TOLERANCE_MM):
        middle = lows[searching].copy()
        middle[:, 1] = 0.5 * (lo + hi)
        middle[:, 3] = _chamfer(problem, sync, middle, requirements)
        ok = _feasible(transmission, problem, _frame(middle, force), requirements, drag, time_limit_s, counter).all(axis=1)
        hi = np.where(ok, middle[:, 1], hi)
        lo = np.where(ok, lo, middle[:, 1])
    if searching.any():
        found = lows[searching].copy()
        found[:, 1] = hi
        found[:, 3] = _chamfer(problem, sync, found, requirements)
        best[searching] = found
    return best, at_high


def _area(geometry: np.ndarray, half_generatrix_mm: float) -> np.ndarray:
    return geometry[:, 0] * math.pi * geometry[:, 1] * 2.0 * half_generatrix_mm


def _check_size_arguments(transmission, shifts, temperatures_c, requirements, variables, drag, output_speed_rpm,
                          engine_speed_rpm, time_limit_s, force_sharing, region, progress) -> None:
    """Refuse what a sizing spec file refuses (:class:`dctsync.design.spec.SizingSpec`, the same checks and
    words, the keywords as its fields), and the keywords no file has."""
    import dataclasses

    from dctsync.design.spec import SizingSpec

    if not isinstance(requirements, Requirements):
        raise ValueError(f"requirements = {check.echo(requirements)}: must be a Requirements")
    data = {"requirements": {key: value for key, value in dataclasses.asdict(requirements).items() if value is not None},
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
    for gear in sorted({target for _, target in pairs.values()}):
        sync = transmission.gear(gear).synchroniser
        reference = {name: float(getattr(sync, name)) for name in GEOMETRY}
        cases = [Case(f"{e}-{t}", temp, sleeve_speed(f"{e}-{t}")) for shift, (e, t) in pairs.items() if t == gear
                 for temp in temperatures]
        bounds = {name: _bounds(variables, name, reference[name]) for name in GEOMETRY}
        problems.append(_Problem(gear, cases, reference, bounds, requirements.thermal_limits(sync)))
    force_bounds = _bounds(variables, "sleeve_force_n", transmission.actuator.sleeve_force_n)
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
            for problem in repairable:
                chosen[problem.gear] = _least_area_design(base, problem, requirements, force[problem.gear], drag,
                                                          time_limit_s, counter)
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
            force, sized, cases = _polish(transmission, sized, problems, chosen, force, force_bounds, requirements, drag,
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
    verification with simulate_shift still meets every case.
    """
    counter.stage("least force of the sized designs", len(problems))
    lower = dict(force)
    for problem in problems:
        geometry = chosen[problem.gear]
        if geometry is None:
            continue
        low = max(force_bounds[0], force[problem.gear] / 1.5)
        if _feasible(sized, problem, _frame(geometry[None, :], low), requirements, drag, time_limit_s, counter).all():
            lower[problem.gear] = low
        else:
            lower[problem.gear] = float(_bisect_force(sized, problem, geometry[None, :], low, force[problem.gear],
                                                      requirements, drag, time_limit_s, counter)[1][0])
    if shared_force:
        largest = max(lower[p.gear] for p in problems if chosen[p.gear] is not None)
        lower = {gear: largest for gear in lower}
    if all(lower[gear] >= force[gear] for gear in force if chosen[gear] is not None):
        return force, sized, cases
    polished = _sized_transmission(transmission, lower, chosen)
    checked = _case_table(transmission, polished, problems, chosen, lower, requirements, drag, time_limit_s, setter)
    counter.advance(len(checked))
    if not bool(checked["meets_all"].all()):
        return force, sized, cases
    return lower, polished, checked


def _search(base, problems, requirements, force_bounds, drag, time_limit_s, counter, shared_force=True):
    """The least force (scan, then bisection), shared or per synchroniser, then each one's least cone area at it.

    Returns ``({gear: force}, gear that sets the largest, {gear: (n, d, psi, zeta) or None}, scans)``.
    """
    scans = {}
    counter.stage("scanning force and geometry", sum(len(p.cases) for p in problems))
    for problem in problems:
        scans[problem.gear] = _least_force(base, problem, base.gear(problem.gear).synchroniser, requirements,
                                           force_bounds, drag, time_limit_s, counter)
    forces = next(iter(scans.values()))[0]
    possible = {gear: scan[2].any(axis=0) for gear, scan in scans.items()}  # per force: some geometry works
    sizable = [p for p in problems if possible[p.gear].any()]
    force = {problem.gear: math.nan for problem in problems}
    setter = None
    shared = np.logical_and.reduce([possible[p.gear] for p in sizable]) if sizable else np.zeros(forces.size, bool)
    if shared_force and not shared.any():
        sizable = []  # no one force suits them all
    counter.stage("bisecting the force", len(sizable))
    for problem in sizable:
        first = int(np.argmax(shared if shared_force else possible[problem.gear]))
        force[problem.gear] = float(forces[first])
        if first > 0:
            _, geometry, feasible = scans[problem.gear]
            _, high = _bisect_force(base, problem, geometry[feasible[:, first]], forces[first - 1], forces[first],
                                    requirements, drag, time_limit_s, counter)
            force[problem.gear] = float(high.min())
    if sizable:
        setter = max(sizable, key=lambda p: force[p.gear]).gear
        if shared_force:
            force = {gear: force[setter] for gear in force}
    counter.stage("least cone area at the force", len(problems))
    chosen = {problem.gear: _least_area_design(base, problem, requirements, force[problem.gear], drag, time_limit_s, counter)
              if problem in sizable else None for problem in problems}
    return force, setter, chosen, scans


def _least_area_design(base, problem, requirements, force, drag, time_limit_s, counter):
    """``(n, d, psi, zeta)`` of least cone area (then fewest cones) meeting every case at ``force``, else None."""
    sync = base.gear(problem.gear).synchroniser
    geometry, ok = _least_area(base, problem, sync, requirements, force, drag, time_limit_s, counter)
    if not ok.any():
        return None
    areas = np.where(ok, _area(geometry, sync.cone_half_generatrix_mm), np.inf)
    return geometry[np.lexsort((geometry[:, 0], areas))[0]]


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


def _design_table(transmission, problems, chosen, force, requirements, scans) -> pd.DataFrame:
    rows = []
    for problem in problems:
        sync = transmission.gear(problem.gear).synchroniser
        geometry = chosen[problem.gear]
        row = {"gear": problem.gear, "shifts": " ".join(sorted({c.shift for c in problem.cases})),
               "feasible": geometry is not None}
        reference_margin = float(blocking_margin(sync.n_cones, sync.cone_friction, sync.mean_cone_diameter_mm,
                                                 sync.cone_angle_deg, sync.chamfer_pitch_diameter_mm, sync.chamfer_friction,
                                                 sync.chamfer_angle_deg))
        row["sleeve_force_n_reference"] = transmission.actuator.sleeve_force_n
        row["sleeve_force_n_sized"] = force[problem.gear] if geometry is not None else math.nan
        for k, name in enumerate(GEOMETRY):
            row[f"{name}_reference"] = getattr(sync, name)
            row[f"{name}_sized"] = geometry[k] if geometry is not None else math.nan
        row["cone_area_mm2_reference"] = sync.cone_area_mm2
        row["cone_area_mm2_sized"] = (float(_area(geometry[None, :], sync.cone_half_generatrix_mm)[0])
                                      if geometry is not None else math.nan)
        row["blocking_margin_reference"] = reference_margin
        row["blocking_margin_sized"] = (float(blocking_margin(geometry[0], sync.cone_friction, geometry[1], geometry[2],
                                                              sync.chamfer_pitch_diameter_mm, sync.chamfer_friction,
                                                              geometry[3])) if geometry is not None else math.nan)
        if geometry is None:
            feasible = scans[problem.gear][2]
            row["why_infeasible"] = ("no geometry within the bounds meets every case at any force of the bounds"
                                     if not feasible.any() else "no one force suits every synchroniser: size with "
                                     "force_sharing = 'per_synchroniser'" if not math.isfinite(force[problem.gear])
                                     else "no geometry meets every case at the force")
        else:
            row["why_infeasible"] = ""
        rows.append(row)
    return pd.DataFrame(rows)


def _case_table(transmission, sized, problems, chosen, force, requirements, drag, time_limit_s, setter) -> pd.DataFrame:
    """Per shift and temperature: the sized design verified with simulate_shift, each margin and the binding one."""
    shared = len({value for value in force.values() if math.isfinite(value)}) <= 1
    rows = []
    chamfer_fixed = {p.gear: p.bounds["chamfer_angle_deg"][0] == p.bounds["chamfer_angle_deg"][1] for p in problems}
    for problem in problems:
        geometry = chosen[problem.gear]
        for case in problem.cases:
            row = {"shift": case.shift, "gear": problem.gear, "temperature_c": case.temperature_c,
                   "output_speed_rpm": case.output_speed_rpm}
            if geometry is None or sized is None:
                trial = force[problem.gear] if math.isfinite(force[problem.gear]) else transmission.actuator.sleeve_force_n
                probe = evaluate(transmission, case.shift, case.temperature_c, {"sleeve_force_n": [trial]},
                                 output_speed_rpm=case.output_speed_rpm, drag=drag, time_limit_s=time_limit_s)
                verdict = judge(probe, requirements, case.shift, problem.thermal_limits)
                fluid = transmission.fluid_model  # no design was run: the fluid is what this case is known to extrapolate
                notes = [fluid.extrapolation_reason()] if fluid.properties(case.temperature_c).extrapolated else []
                row.update({"outcome": probe["outcome"][0], "meets_all": False, "binding_requirement": "",
                            "failed_requirement": verdict["failed"][0] or "", "extrapolated": bool(notes),
                            "extrapolation_reasons": " | ".join(notes)})
                rows.append(row)
                continue
            constant = None
            if drag != "model":
                engaged, target = sized.shift_pair(case.shift)
                constant = resisting_drag(build_drag_model(sized, target, engaged, case.output_speed_rpm * RPM,
                                                           case.temperature_c), float(drag))
            result = simulate_shift(sized, case.shift, case.temperature_c, case.output_speed_rpm, drag=constant,
                                    sleeve_force_n=force[problem.gear], record=False, time_limit_s=time_limit_s)
            metrics = dict(result.metrics)
            sync = sized.gear(problem.gear).synchroniser
            frame = pd.DataFrame([{**metrics, "outcome": result.outcome,
                                   "blocking_margin": metrics["cone_torque_nm"] / metrics["index_torque_nm"]}])
            verdict = judge(frame, requirements, case.shift, problem.thermal_limits).iloc[0]
            margins = {name: float(verdict[f"margin_{name}"]) for name in REQUIREMENTS if name != "engaged"}
            # A free chamfer is set to meet the blocking margin exactly: it is active by construction, so the
            # requirement that binds the force or the cone is the tightest of the others.
            candidates = [name for name in margins if name != "blocking_margin" or chamfer_fixed[problem.gear]]
            binding = min(candidates, key=margins.get)
            values = {"blocking_margin": metrics["cone_torque_nm"] / metrics["index_torque_nm"],
                      "engagement_time": metrics[requirements.time_metric],
                      "specific_friction_work": metrics["specific_friction_work_j_mm2"],
                      "mean_friction_power": metrics["mean_friction_power_w_mm2"]}
            limits = {"blocking_margin": requirements.min_blocking_margin, "engagement_time": requirements.time_limit(case.shift),
                      "specific_friction_work": problem.thermal_limits[0], "mean_friction_power": problem.thermal_limits[1]}
            row.update({
                "sleeve_force_n": force[problem.gear], "outcome": result.outcome, "meets_all": verdict["failed"] == "",
                "failed_requirement": verdict["failed"], "binding_requirement": binding,
                "binding_value": values[binding], "binding_limit": limits[binding], "binding_margin": margins[binding],
                "chamfer_set_by_blocking_margin": not chamfer_fixed[problem.gear],
                "engagement_time_s": metrics["engagement_time_s"], "speed_matching_time_s": metrics["speed_matching_time_s"],
                "specific_friction_work_j_mm2": metrics["specific_friction_work_j_mm2"],
                "mean_friction_power_w_mm2": metrics["mean_friction_power_w_mm2"],
                "blocking_margin": values["blocking_margin"], "mean_drag_nm": metrics["mean_drag_nm"],
                "peak_drag_nm": metrics["peak_drag_nm"], "cone_area_mm2": sync.cone_area_mm2,
                "extrapolated": result.extrapolated, "extrapolation_reasons": " | ".join(result.extrapolation_reasons),
            })
            for name, margin in margins.items():
                row[f"margin_{name}"] = margin
            # What the force is held up by: the requirement that fails with 1 % less force ("" if none does).
            weaker = evaluate(sized, case.shift, case.temperature_c, {"sleeve_force_n": [LESS_FORCE * force[problem.gear]]},
                              output_speed_rpm=case.output_speed_rpm, drag=drag, time_limit_s=time_limit_s)
            failed = judge(weaker, requirements, case.shift, problem.thermal_limits)["failed"][0]
            row["fails_with_less_force"] = failed + (f" ({weaker['outcome'][0]})" if failed == "engaged" else "")
            rows.append(row)
    table = pd.DataFrame(rows)
    if "binding_margin" in table:
        # The force is set where 1 % less fails (the setter's case, or each synchroniser's with its own force);
        # the cone of the others by their tightest case.
        table.insert(table.columns.get_loc("binding_requirement"), "sets", "")
        for gear, members in table[table["binding_margin"].notna()].groupby("gear"):
            if gear == setter or not shared:
                held = members[members["fails_with_less_force"] != ""]
                table.loc[held.index[:1] if len(held) else members["binding_margin"].idxmin(), "sets"] = \
                    "force" if len(held) else "force bound"
            else:
                table.loc[members["binding_margin"].idxmin(), "sets"] = "cone area"
    return table


#: Labels of a design point in :func:`feasible_region`: feasible, or the first requirement it fails.
REGION_LABELS = ("feasible", *REQUIREMENTS)


def feasible_region(transmission, problem, geometry, force, force_bounds, requirements, drag, time_limit_s, counter,
                    points=(24, 14)) -> dict:
    """Which requirement fails over sleeve force × mean cone diameter, the other variables at the optimum.

    Returns ``{"sleeve_force_n", "mean_cone_diameter_mm" (grids), "label" (index into
    REGION_LABELS, shape (diameters, forces)), "optimum": (force, diameter), "gear", "n_cones",
    "cone_angle_deg", "chamfer_angle_deg"}``. The chamfer follows the diameter as in the search.
    """
    sync = transmission.gear(problem.gear).synchroniser
    d_low, d_high = problem.bounds["mean_cone_diameter_mm"]
    if d_high == d_low:
        d_low, d_high = 0.8 * d_low, min(1.2 * d_high, sync.chamfer_pitch_diameter_mm - 1.0)
    f_low, f_high = (max(force_bounds[0], force / 3.0), min(force_bounds[1], 3.0 * force)) \
        if force_bounds[1] > force_bounds[0] else (0.5 * force, 2.0 * force)
    forces = np.geomspace(f_low, f_high, points[0])
    diameters = np.linspace(d_low, d_high, points[1])
    rows = np.array([(geometry[0], d, geometry[2], 0.0) for d in diameters])
    rows[:, 3] = _chamfer(problem, sync, rows, requirements) if problem.bounds["chamfer_angle_deg"][0] != problem.bounds["chamfer_angle_deg"][1] else geometry[3]
    designs = _frame(np.repeat(rows, forces.size, axis=0), np.tile(forces, diameters.size))
    _, frames = _feasible(transmission, problem, designs, requirements, drag, time_limit_s, counter, detail=True)
    label = np.zeros(len(designs), dtype=int)
    for frame in frames:  # the first case that fails names the failure
        failed = frame["failed"].to_numpy()
        new = (label == 0) & (failed != "")
        label[new] = [REGION_LABELS.index(name) for name in failed[new]]
    return {"sleeve_force_n": forces, "mean_cone_diameter_mm": diameters, "label": label.reshape(diameters.size, forces.size),
            "optimum": (force, float(geometry[1])), "gear": problem.gear, "n_cones": int(geometry[0]),
            "cone_angle_deg": float(geometry[2]), "chamfer_angle_deg": float(geometry[3]),
            "shifts": sorted({c.shift for c in problem.cases}), "temperatures_c": sorted({c.temperature_c for c in problem.cases})}


def comparison_table(component: SizingResult, constant: SizingResult) -> pd.DataFrame:
    """The sized designs with the component drag and with a constant drag, side by side, per synchroniser."""
    keep = ["sleeve_force_n_sized", *[f"{name}_sized" for name in GEOMETRY], "cone_area_mm2_sized"]
    left = component.designs[["gear", "shifts", *[f"{name}_reference" for name in GEOMETRY], "cone_area_mm2_reference", *keep]]
    right = constant.designs[["gear", *keep]]
    suffix = f"_{float(constant.drag):g}nm".replace(".", "p")
    merged = left.rename(columns={c: c.replace("_sized", "_component_drag") for c in keep}).merge(
        right.rename(columns={c: c.replace("_sized", f"_constant{suffix}") for c in keep}), on="gear")
    return merged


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
