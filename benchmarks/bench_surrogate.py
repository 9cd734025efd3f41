"""The Chebyshev surrogate of the net drag (issue 11 item 4): its cost, its saving and its break-even.

For the reference shifts at 40 °C, 1500 rpm (and ``--temperatures``), prints

- the net drag in a compiled loop (``bench_engine._drag_loop``, 1000 speeds over ±50 % of the locked
  speed within the surrogate's range, cone torque -40 N m, film off): ns per evaluation, exact table and surrogate table;
- the surrogate's build (:func:`dctsync.surrogate.surrogate_model`): CPU µs, exact evaluations, panels,
  stated bound and the worst error measured on 20,001 speeds of its range;
- the compiled kernel (DP5(4), rtol 1e-9, summary only): µs per run on each table, the net-drag
  evaluations per run, the largest event-time difference between the two, and the break-even number of
  uses (build CPU / kernel CPU saved per run).

CPU time (``time.process_time``), best of ``--rounds`` rounds, the two tables run alternately. The
transmission is the reference, its open clutch's film in time (the surrogate keeps that clutch exact).

What a surrogate over a study with a continuous temperature would cost (issue 22 item 2):
``--tolerance`` builds with a looser panel tolerance [N m] (the floor a per-row build cannot go below: one panel
per kink interval), and a break-even below one use is a per-row build that pays within its own run;
``--temperature-degree`` prints instead the Chebyshev degree in the temperature over ``--temperature-range``
that the net drag without the clutch and the mesh needs at fixed speeds to 1e-12 of its scale (a surrogate over speed and
temperature), or "none" where a kink crosses that speed as the oil warms.

    python benchmarks/bench_surrogate.py [--repeats 200] [--rounds 5] [--shifts 4-3,2-1] [--temperatures 40]
    python benchmarks/bench_surrogate.py --shifts 4-3,3-4,2-1 --temperatures=-10,25,60 --tolerance 1e-5
    python benchmarks/bench_surrogate.py --shifts 4-3,2-1 --temperature-degree
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from bench_engine import _drag_loop, case, cpu_per_call
from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.reflection import net_drag
from dctsync.shift import RTOL
from dctsync.surrogate import surrogate_model, surrogate_statistics


@numba.njit
def _errors(speeds, kind, dk, dc, exact, approximate, on_idler, target_cone):
    scratch = np.empty(kind.shape[0])
    worst = 0.0
    for omega in speeds:
        for cone in (-40.0, 0.0, 40.0):
            for film in (False, True):
                worst = max(worst, abs(net_drag(omega, cone, film, np.nan, kind, dk, dc, exact, on_idler, target_cone, scratch)
                                       - net_drag(omega, cone, film, np.nan, kind, dk, dc, approximate, on_idler, target_cone,
                                                  scratch)))
    return worst


def _events(outcome_c):
    outcome, C = outcome_c[0], outcome_c[1]
    times = np.r_[C[hybrid.C_ENTRY_TIME + 1:hybrid.C_ENTRY_TIME + 8], C[hybrid.C_END_TIME]]
    return int(outcome), int(C[hybrid.C_REASON]), times


def temperature_degrees(shift, low_c, high_c, nodes=64):
    """Chebyshev degree in the temperature over ``[low_c, high_c]`` of the net drag without the open clutch and
    the mesh (both exact in the surrogate, outside its series), at fixed target speeds (fractions of the sleeve
    speed): ``[(fraction, degree or None)]``."""
    from numpy.polynomial import chebyshev

    from dctsync.clutch_film import corrected_clutch_row
    from dctsync.drag_table import MESH_TERM
    from dctsync.reflection import RPM, build_drag_model, net_drag_call
    from dctsync.transmission import reference_transmission

    transmission = reference_transmission()
    engaged, target = transmission.shift_pair(shift)
    x = np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)
    models = [build_drag_model(transmission, target, engaged, 1500.0 * RPM, float(t))
              for t in 0.5 * (low_c + high_c) + 0.5 * (high_c - low_c) * x]
    n = models[0].kind.size
    out = []
    for fraction in (0.3, 0.7, 0.95, 1.05, 1.3):
        values = []
        for m in models:
            table = m.table.copy()
            table[corrected_clutch_row(table, n), 0] = 0.0  # (code 0: padding) the clutch stays exact
            table[n + np.flatnonzero(table[n:, 0] == MESH_TERM), 0] = 0.0  # and so does the mesh
            values.append(net_drag_call(fraction * m.sleeve_speed, 0.0, False, np.nan, m.kind, m.dk, m.dc, table,
                                        m.on_idler, m.target_cone, np.empty(n)))
        c = np.abs(chebyshev.chebfit(x, np.array(values), nodes - 1))
        tolerance = 1e-12 * np.abs(values).max() + 1e-12
        out.append((fraction, next((k for k in range(nodes) if np.all(c[k:] < tolerance)), None)))
    return out


def figures(shift, temperature_c, repeats, rounds):
    _, model, P, initial, atol = case(shift, temperature_c)
    surrogate = surrogate_model(model)  # compile
    builds = []
    for _ in range(rounds):
        start = time.process_time()
        for _ in range(max(1, repeats // 20)):
            surrogate = surrogate_model(model)
        builds.append((time.process_time() - start) / max(1, repeats // 20))
    stats = surrogate_statistics(surrogate)
    speeds = np.linspace(max(stats["low"], 0.5 * model.locked_speed), min(stats["high"], 1.5 * model.locked_speed),
                         1000)  # (outside the surrogate's range both tables are the exact terms)
    scratch = np.empty(model.kind.size)
    drag = {}
    kernel = {}
    for _ in range(2):  # alternately
        for label, m in (("exact", model), ("surrogate", surrogate)):
            drag[label] = min(drag.get(label, np.inf), cpu_per_call(
                lambda: _drag_loop(True, speeds, -40.0, False, *m.arrays, scratch), max(1, repeats // 4), rounds)
                / speeds.size * 1e9)
            kernel[label] = min(kernel.get(label, np.inf), cpu_per_call(
                lambda: compiled.simulate(initial, P, m.arrays, RTOL["compiled"], atol, False, 1), repeats, rounds)
                * 1e6)
    exact_run = _events(compiled.simulate(initial, P, model.arrays, RTOL["compiled"], atol, False, 1))
    surrogate_run = _events(compiled.simulate(initial, P, surrogate.arrays, RTOL["compiled"], atol, False, 1))
    entered = (exact_run[2] >= 0.0) | (surrogate_run[2] >= 0.0)
    grid = np.linspace(stats["low"], stats["high"], 20001)
    worst = _errors(grid, model.kind, model.dk, model.dc, model.table, surrogate.table, model.on_idler,
                    model.target_cone)
    saved = kernel["exact"] - kernel["surrogate"]
    return {"drag": drag, "kernel": kernel, "build_us": min(builds) * 1e6, "stats": stats, "worst": worst,
            "same_outcome": exact_run[:2] == surrogate_run[:2],
            "event_dt": float(np.abs(exact_run[2] - surrogate_run[2])[entered].max()),
            "break_even": min(builds) * 1e6 / saved if saved > 0 else np.inf}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--shifts", default="4-3,2-1,5-6")
    parser.add_argument("--temperatures", default="40")
    parser.add_argument("--tolerance", type=float, help="panel tolerance [N m] (default the surrogate's 1e-11)")
    parser.add_argument("--temperature-degree", action="store_true",
                        help="the net drag's Chebyshev degree in the temperature at fixed speeds, instead")
    parser.add_argument("--temperature-range", default="-10,60", help="°C, for --temperature-degree")
    args = parser.parse_args(argv)
    if args.temperature_degree:
        low, high = (float(t) for t in args.temperature_range.split(","))
        for shift in args.shifts.split(","):
            degrees = ", ".join(f"{f:g}: {d if d is not None else 'none'}" for f, d in temperature_degrees(shift, low, high))
            print(f"{shift}, {low:g}...{high:g} °C, degree in T for 1e-12 of the scale, by speed / sleeve speed: {degrees}")
        return
    if args.tolerance is not None:
        from dctsync import surrogate

        surrogate.ABSOLUTE_TOLERANCE, surrogate.RELATIVE_TOLERANCE = args.tolerance, 0.1 * args.tolerance

    print(f"CPU time (time.process_time), best of {args.rounds} rounds; compiled DP5(4) rtol {RTOL['compiled']:g}, "
          "summary only, 1500 rpm")
    for shift in args.shifts.split(","):
        for temperature in (float(t) for t in args.temperatures.split(",")):
            f = figures(shift, temperature, args.repeats, args.rounds)
            s = f["stats"]
            print(f"{shift} at {temperature:g} °C: net drag {f['drag']['exact']:.0f} ns exact, "
                  f"{f['drag']['surrogate']:.0f} ns surrogate ({f['drag']['exact'] / f['drag']['surrogate']:.1f}x)")
            print(f"  build {f['build_us']:.0f} µs, {s['exact_evaluations']} exact evaluations, {s['panels']} panels, "
                  f"stated bound {s['bound_nm']:.2e} N m, worst measured {f['worst']:.2e} N m")
            print(f"  kernel {f['kernel']['exact']:.1f} µs exact, {f['kernel']['surrogate']:.1f} µs surrogate; "
                  f"same outcome {f['same_outcome']}, event times within {f['event_dt']:.1e} s; "
                  f"break-even {f['break_even']:.1f} uses")


if __name__ == "__main__":
    main()
