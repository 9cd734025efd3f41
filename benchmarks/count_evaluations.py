"""Drag evaluations and Runge–Kutta steps of one engagement, per phase and call site (issue 22 item 3).

Runs the compiled engine's Python functions (``NUMBA_DISABLE_JIT=1``, set here before numba is imported: the same
arithmetic, uncompiled) with counters around the folded net drag and the step's error norm, and prints, for each
shift and temperature, the drag evaluations by phase and by the function that asked for them (the step, the
step retaken to an event, the stall scan at phase III's entry and the panels of its quadrature, the peak drag, the
transitions; a transition counts in the phase it ends), and the steps tried and rejected by phase (a retake is
not a step tried: its drag evaluations count as "retake").

    python benchmarks/count_evaluations.py [--shifts 4-3 3-4 2-1] [--temperatures 0 40] [--output-speed-rpm 1500]
                                           [--steady-film]
"""

from __future__ import annotations

import os

os.environ["NUMBA_DISABLE_JIT"] = "1"  # before numba is imported

import argparse
import collections
import sys

import numba
import numpy as np


def _plain_njit(*args, **kwargs):
    """numba.njit without the JIT: the function itself, with the ``py_func`` the engine reads to inline it."""
    def decorate(function):
        function.py_func = function
        return function
    if len(args) == 1 and callable(args[0]) and not kwargs:
        return decorate(args[0])
    return decorate


def _plain_vectorize(*args, **kwargs):
    """numba.vectorize without the JIT: numpy's vectorize of the kernel (whose callees are plain functions)."""
    return lambda kernel: np.vectorize(kernel, otypes=[np.float64])


numba.njit, numba.vectorize = _plain_njit, _plain_vectorize  # before the package is imported

import bench_engine
from bench_engine import case  # (a shift's case as the engine benchmark builds it)

from dctsync import drag_table
from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.shift import RTOL

#: Functions that name the site wherever they are on the stack (a transition's stall scan and peak drag are theirs).
_INNER_SITES = {"_stall_speed": "stall scan", "_certain_stall": "stall scan", "_peak_drag": "peak drag",
                "_panel": "quadrature"}
_SITES = {"transition": "transition", "start": "start", "_guard_at_entry": "transition", "_take": "transition"}


def _where():
    """(phase, call site) of the drag evaluation being made, from the Python stack."""
    frame = sys._getframe(2)
    names = []
    while frame is not None and frame.f_code.co_name != "simulate":
        names.append(frame.f_code.co_name)
        frame = frame.f_back
    if frame is None:
        return -1, "outside"
    phase = int(frame.f_locals.get("phase", -1))
    for name in names:
        if name in _INNER_SITES:
            return phase, _INNER_SITES[name]
    for name in reversed(names):  # else the outermost known function below simulate names the site
        if name in _SITES:
            return phase, _SITES[name]
        if name == "_step_body":  # the loop's one step: a step tried, or the step retaken to an event
            return phase, "retake" if frame.f_locals.get("retaking") else "step"
        if name in ("rhs", "_rhs"):
            return phase, "rhs call"
    return phase, "/".join(reversed(names))


def count(shift, temperature_c, output_speed_rpm):
    _, model, P, free_wheel, atol = case(shift, temperature_c, output_speed_rpm)
    drags = collections.Counter()
    steps = collections.Counter()
    rejected = collections.Counter()
    folded, norm = drag_table._folded_net_drag, compiled._error_norm

    def counted_drag(*args):
        drags[_where()] += 1
        return folded(*args)

    def counted_norm(*args):
        value = norm(*args)
        phase = int(sys._getframe(1).f_locals.get("phase", -1))
        steps[phase] += 1
        rejected[phase] += value > 1.0
        return value

    drag_table._folded_net_drag, compiled._error_norm = counted_drag, counted_norm
    try:
        outcome, *_ = compiled.simulate(free_wheel, P, model.arrays, RTOL["compiled"], atol, False, 1)
    finally:
        drag_table._folded_net_drag, compiled._error_norm = folded, norm
    return hybrid.OUTCOMES[int(outcome)], drags, steps, rejected


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shifts", nargs="+", default=["4-3", "3-4", "2-1"])
    parser.add_argument("--temperatures", nargs="+", type=float, default=[0.0, 40.0])
    parser.add_argument("--output-speed-rpm", type=float, default=1500.0)
    parser.add_argument("--steady-film", action="store_true",
                        help='the open clutches\' steady film (clutches.*.film = "steady"): phase III by quadrature')
    args = parser.parse_args(argv)
    if args.steady_film:  # the case builder's transmission, changed
        steady = bench_engine.reference_transmission().with_values({"clutches.*.film": "steady"})
        bench_engine.reference_transmission = lambda: steady
    for shift in args.shifts:
        for temperature in args.temperatures:
            outcome, drags, steps, rejected = count(shift, temperature, args.output_speed_rpm)
            total = sum(drags.values())
            print(f"{shift} at {temperature:g} °C, {args.output_speed_rpm:g} rpm: {outcome}, {total} drag evaluations")
            for phase in sorted({p for p, _ in drags} | set(steps)):
                label = "VII" if phase == 7 else hybrid.PHASE_LABELS.get(phase, str(phase))
                sites = ", ".join(f"{site} {n}" for (p, site), n in sorted(drags.items()) if p == phase)
                print(f"  {label:>4}: {sum(n for (p, _), n in drags.items() if p == phase):4d}  ({sites}); "
                      f"steps tried {steps[phase]}, rejected {rejected[phase]}")
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    raise SystemExit(main())
