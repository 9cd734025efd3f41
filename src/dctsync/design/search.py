"""The search of :func:`dctsync.design.sizing.size`: the least force, then the least cone area at it.

For one synchroniser (a ``_Problem``: its cases, reference values and bounds) the force is scanned on
a log grid at the largest cone (``_least_force``) and bisected to :data:`FORCE_TOLERANCE`
(``_bisect_force``); at that force the least mean cone diameter of each cone count and cone angle is
bisected to :data:`DIAMETER_TOLERANCE_MM` (``_least_area``), the chamfer the steepest that meets the
blocking margin (``_chamfer``); ``_search`` does this for every synchroniser, the force shared or each
its own. Every design is judged by :func:`dctsync.design.evaluation.evaluate_rows` and
:func:`~dctsync.design.evaluation.meets_all` in batches of arrays (``_feasible``; with ``detail`` by
:func:`~dctsync.design.evaluation.evaluate` and :func:`~dctsync.design.evaluation.judge`, as tables),
counted by ``_Counter``.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import pandas as pd

from dctsync.design.evaluation import (
    DOG_ALIGNMENT,
    GEOMETRY,
    RTOL,
    Requirements,
    _check_output_speed,
    blocking_friction,
    chamfer_angle_for_margin,
    evaluate,
    evaluate_rows,
    judge,
    meets_all,
)

#: Relative width of the final force bracket, and width of the final diameter bracket [mm].
FORCE_TOLERANCE = 0.002
DIAMETER_TOLERANCE_MM = 0.05
#: Force scan points, and the cone angles of the geometry grids (the bounds).
FORCE_SCAN_POINTS = 16
CONE_ANGLE_POINTS = 2


@dataclass(frozen=True)
class Case:
    """One shift at one temperature, with its sleeve speed [rpm]."""

    shift: str
    temperature_c: float
    output_speed_rpm: float


class _Counter:
    """Runs of the batch kernel and progress on stderr (a bar on a terminal, else a line every few seconds)."""

    INTERVAL_S = 5.0

    def __init__(self, enabled: bool, label: str):
        self.runs = 0
        self._lock = threading.Lock()  # the synchronisers' searches advance it from threads (:func:`_each`)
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
        with self._lock:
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


def _workers() -> int:
    """Threads for the synchroniser searches: one per core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _each(function, items) -> list:
    """``[function(item) for item in items]``, the items in threads.

    The batch kernel releases the GIL (``nogil``), so the searches of different synchronisers, which share
    nothing, run their engagements on every core; each result is the one a loop would give, in order.
    """
    items = list(items)
    workers = min(_workers(), len(items))
    if workers <= 1:
        return [function(item) for item in items]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(function, items))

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
    # Under a cone friction law: where each case's ring blocks (evaluation.blocking_states) and the force bounds [N],
    # the states and forces of the closed forms' friction (evaluation.blocking_friction); empty: cone_friction.
    blocking_states: tuple = ()
    force_range: tuple = ()


def _bounds(variables: dict, name: str, default: float) -> tuple[float, float]:
    low, high = variables.get(name, (default, default))
    return float(low), float(high)


def _chamfer(problem: _Problem, sync, geometry: np.ndarray, requirements: Requirements, forces=None) -> np.ndarray:
    """The chamfer angle of each geometry row: fixed, or the steepest with the required blocking margin.

    Under a cone friction law the margin is at the law's friction where the ring blocks, which depends on the
    contact pressure: ``forces`` [N] (one per row) give it; without them the force bounds' (the lower friction).
    """
    low, high = problem.bounds["chamfer_angle_deg"]
    if low == high:
        return np.full(len(geometry), low)
    if forces is None or not problem.blocking_states:
        friction = blocking_friction(sync, geometry, problem.blocking_states, problem.force_range)
    else:
        friction = np.array([blocking_friction(sync, row[None, :], problem.blocking_states, [force])[0]
                             for row, force in zip(geometry, np.broadcast_to(forces, len(geometry)))])
    needed = chamfer_angle_for_margin(requirements.min_blocking_margin * (1.0 + 1e-6), geometry[:, 0], friction,
                                      geometry[:, 1], geometry[:, 2], sync.chamfer_pitch_diameter_mm, sync.chamfer_friction)
    return np.clip(np.ceil(needed * 100.0) / 100.0, low, high)


def _feasible(transmission, problem, designs, requirements, drag, time_limit_s, counter, detail=False):
    """``ok`` (rows × cases) and, with ``detail``, the judged frames per case.

    ``designs`` is an ``(n, 5)`` array of :data:`~dctsync.design.evaluation.VARIABLES` (:func:`_designs`), or with
    ``detail`` a DataFrame (:func:`_frame`).
    """
    ok = np.ones((len(designs), len(problem.cases)), dtype=bool)
    frames = []
    if problem.blocking_states and problem.bounds["chamfer_angle_deg"][0] != problem.bounds["chamfer_angle_deg"][1]:
        # under a friction law the chamfer that meets the margin follows each design's force (its pressure)
        sync = transmission.gear(problem.gear).synchroniser
        if detail:
            designs = designs.copy()
            designs["chamfer_angle_deg"] = _chamfer(problem, sync, designs[list(GEOMETRY)].to_numpy(float), requirements,
                                                    designs["sleeve_force_n"].to_numpy(float))
        else:
            designs = np.array(designs, dtype=float)
            designs[:, 4] = _chamfer(problem, sync, designs[:, 1:], requirements, designs[:, 0])
    if not detail:
        from dctsync.shift import check_sleeve_force

        for force in np.unique(designs[:, 0]):
            check_sleeve_force(force, "designs.sleeve_force_n")
    for k, case in enumerate(problem.cases):
        if detail:
            results = evaluate(transmission, case.shift, case.temperature_c, designs, output_speed_rpm=case.output_speed_rpm,
                               drag=drag, time_limit_s=time_limit_s, second_bump_alignments=requirements.judged_alignments())
            verdict = judge(results, requirements, case.shift, problem.thermal_limits)
            ok[:, k] = verdict["failed"].to_numpy() == ""
            frames.append(pd.concat([results, verdict], axis=1))
        else:
            results = evaluate_rows(transmission, case.shift, case.temperature_c, designs,
                                    output_speed_rpm=_check_output_speed(case.output_speed_rpm), drag=drag,
                                    time_limit_s=time_limit_s, dog_alignment=DOG_ALIGNMENT, rtol=RTOL["compiled"],
                                    second_bump_alignments=requirements.judged_alignments())
            ok[:, k] = meets_all(results, requirements, case.shift, problem.thermal_limits)
        # each design once, and again at each other alignment its second bump is judged at
        counter.advance(len(designs) * (1 + len(set(requirements.judged_alignments()) - {DOG_ALIGNMENT})))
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


def _designs(geometry: np.ndarray, force) -> np.ndarray:
    """Design rows ``(force, n, d, psi, zeta)``: the columns of :data:`~dctsync.design.evaluation.VARIABLES`."""
    return np.column_stack([np.broadcast_to(np.asarray(force, dtype=float), len(geometry)), geometry])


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
    designs = _designs(rows, np.tile(forces, len(geometry)))
    ok = _feasible(transmission, problem, designs, requirements, drag, time_limit_s, counter)
    return forces, geometry, ok.all(axis=1).reshape(len(geometry), forces.size)


def _bisect_force(transmission, problem, geometry, low, high, requirements, drag, time_limit_s, counter):
    """Least force in ``(low, high]`` at which each geometry row meets every case (``high`` feasible)."""
    low = np.full(len(geometry), float(low))
    high = np.full(len(geometry), float(high))
    while np.any(high / low - 1.0 > FORCE_TOLERANCE):
        middle = np.sqrt(low * high)
        ok = _feasible(transmission, problem, _designs(geometry, middle), requirements, drag, time_limit_s, counter).all(axis=1)
        high = np.where(ok, middle, high)
        low = np.where(ok, low, middle)
    return low, high


def _least_area(transmission, problem, sync, requirements, force, drag, time_limit_s, counter):
    """At ``force``, the least diameter of each (cone count, cone angle) that meets every case: ``(geometry, ok)``."""
    d_low, d_high = problem.bounds["mean_cone_diameter_mm"]
    lows = _geometries(problem, sync, requirements, [d_low])
    highs = _geometries(problem, sync, requirements, [d_high])
    at_low = _feasible(transmission, problem, _designs(lows, force), requirements, drag, time_limit_s, counter).all(axis=1)
    at_high = at_low | _feasible(transmission, problem, _designs(highs, force), requirements, drag, time_limit_s, counter).all(axis=1)
    best = np.where(at_low[:, None], lows, highs)
    searching = ~at_low & at_high
    lo, hi = lows[searching, 1].copy(), highs[searching, 1].copy()
    while searching.any() and np.any(hi - lo > DIAMETER_TOLERANCE_MM):
        middle = lows[searching].copy()
        middle[:, 1] = 0.5 * (lo + hi)
        middle[:, 3] = _chamfer(problem, sync, middle, requirements)
        ok = _feasible(transmission, problem, _designs(middle, force), requirements, drag, time_limit_s, counter).all(axis=1)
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


def _search(base, problems, requirements, force_bounds, drag, time_limit_s, counter, shared_force=True):
    """The least force (scan, then bisection), shared or per synchroniser, then each one's least cone area at it.

    Returns ``({gear: force}, gear that sets the largest, {gear: (n, d, psi, zeta) or None}, scans)``.
    """
    counter.stage("scanning force and geometry", sum(len(p.cases) for p in problems))
    scans = dict(zip((p.gear for p in problems), _each(lambda problem: _least_force(
        base, problem, base.gear(problem.gear).synchroniser, requirements, force_bounds, drag, time_limit_s, counter),
        problems)))
    forces = next(iter(scans.values()))[0]
    possible = {gear: scan[2].any(axis=0) for gear, scan in scans.items()}  # per force: some geometry works
    sizable = [p for p in problems if possible[p.gear].any()]
    force = {problem.gear: math.nan for problem in problems}
    setter = None
    shared = np.logical_and.reduce([possible[p.gear] for p in sizable]) if sizable else np.zeros(forces.size, bool)
    if shared_force and not shared.any():
        sizable = []  # no one force suits them all
    counter.stage("bisecting the force", len(sizable))

    def least_force(problem):
        first = int(np.argmax(shared if shared_force else possible[problem.gear]))
        if first == 0:
            return float(forces[first])
        _, geometry, feasible = scans[problem.gear]
        _, high = _bisect_force(base, problem, geometry[feasible[:, first]], forces[first - 1], forces[first],
                                requirements, drag, time_limit_s, counter)
        return float(high.min())

    force.update(zip((p.gear for p in sizable), _each(least_force, sizable)))
    if sizable:
        setter = max(sizable, key=lambda p: force[p.gear]).gear
        if shared_force:
            force = {gear: force[setter] for gear in force}
    counter.stage("least cone area at the force", len(problems))
    designs = _each(lambda problem: _least_area_design(base, problem, requirements, force[problem.gear], drag, time_limit_s,
                                                       counter), sizable)
    chosen = {problem.gear: None for problem in problems}
    chosen.update(zip((p.gear for p in sizable), designs))
    return force, setter, chosen, scans


def _least_area_design(base, problem, requirements, force, drag, time_limit_s, counter):
    """``(n, d, psi, zeta)`` of least cone area (then fewest cones) meeting every case at ``force``, else None."""
    sync = base.gear(problem.gear).synchroniser
    geometry, ok = _least_area(base, problem, sync, requirements, force, drag, time_limit_s, counter)
    if not ok.any():
        return None
    areas = np.where(ok, _area(geometry, sync.cone_half_generatrix_mm), np.inf)
    return _at_force(problem, sync, geometry[np.lexsort((geometry[:, 0], areas))[0]], requirements, force)


def _at_force(problem, sync, geometry: np.ndarray, requirements, force: float) -> np.ndarray:
    """``geometry`` with the chamfer that :func:`_feasible` judged it with at ``force`` (a friction law's: it
    follows the force); unchanged under the constant law."""
    if not problem.blocking_states or problem.bounds["chamfer_angle_deg"][0] == problem.bounds["chamfer_angle_deg"][1]:
        return geometry
    geometry = np.array(geometry, dtype=float)
    geometry[3] = _chamfer(problem, sync, geometry[None, :], requirements, [force])[0]
    return geometry
