"""Throughput and memory of design studies (issue 6).

Prints the rate of summary-only engagements of the reference transmission through the sweep
runner with 1 and 2 worker processes, the rate of a loop of ``simulate_shift(..., record=False)``
with the reference (scipy) and the compiled engine over the same samples, their ratios, the share
of the time spent inside the engine, and the peak resident memory of this process and of its
worker processes. First it prints the CPU per run of a grid study (4 shifts x 3 temperatures x 1
output speed x 200 force and alignment samples) with ``drag_surrogate = "off"`` and ``"auto"``.

    python benchmarks/bench_sweep.py                 # 4,000 runs per sweep
    python benchmarks/bench_sweep.py --runs 1000000  # the 10^6-run memory check
    python benchmarks/bench_sweep.py --grid-only      # a grid study with and without the drag surrogate
    python benchmarks/bench_sweep.py --slow-field     # a drawn clutch clearance: per-sample tables vs a transmission each
    python benchmarks/bench_sweep.py --continuous     # issue 22's continuous study instead of the example

``--continuous`` runs issue 22's continuous-temperature study instead (shifts 4-3, 3-4 and 2-1, temperature
uniform -10...60 °C, sleeve force normal 400 ± 60 N within 200...600 N, dog alignment uniform; targets >= 20,000
runs/s on 2 workers and >= 100x the reference loop on the same rows), without the grid figure.

The study is the bundled example (every adjacent shift, -20...60 °C, scattered force, cone
friction and alignment) resized to ``--runs``; ``--warm`` restricts it to 20...60 °C, where no
run times out. Targets (reported, not asserted): >= 5,000 engagements/s with both cores, >= 20x
the reference loop, peak memory for 10^6 runs < 1 GB.
"""

from __future__ import annotations

import argparse
import math
import resource
import shutil
import tempfile
import time
from importlib import resources
from pathlib import Path

import numpy as np


def _study(runs: int, warm: bool, chunk_size: int):
    from dctsync.sweep import load_study

    study = load_study(resources.files("dctsync") / "data" / "example_study.toml")
    factors = dict(study.factors)
    if warm:
        factors["temperature_c"] = factors["temperature_c"].model_copy(update={"low": 20.0, "high": 60.0})
    per_shift = max(1, math.ceil(runs / len(study.shift_list())))
    return study.model_copy(update={"factors": factors, "chunk_size": chunk_size,
                                    "design": study.design.model_copy(update={"samples": per_shift})})


def continuous_study(runs: int, chunk_size: int):
    """Issue 22's continuous study: 4-3, 3-4, 2-1; -10...60 °C uniform; 400 ± 60 N; alignment uniform."""
    from dctsync.sweep import Study

    return Study.from_dict({"shifts": ["4-3", "3-4", "2-1"], "chunk_size": chunk_size,
                            "design": {"samples": max(1, math.ceil(runs / 3)), "seed": 1},
                            "factors": {"temperature_c": {"low": -10.0, "high": 60.0},
                                        "sleeve_force_n": {"distribution": "normal", "mean": 400.0, "std": 60.0,
                                                           "low": 200.0, "high": 600.0},
                                        "dog_alignment": {"distribution": "uniform01"}}})


def _loop_rate(study, engine: str, count: int) -> float:
    from dctsync.shift import simulate_shift

    samples = study.samples(0, study.n_runs)
    transmission = study.load_transmission()
    shifts = study.shift_list()
    field = "gears.*.synchroniser.cone_friction"
    picks = np.linspace(0, study.n_runs - 1, count).astype(int)  # spread over shifts and temperatures
    start = time.perf_counter()
    for i in picks:
        variant = transmission.with_values({field: float(samples[field][i])}) if field in samples else transmission
        speed = float(samples["output_speed_rpm"][i]) if "output_speed_rpm" in samples else None
        simulate_shift(variant, shifts[samples["shift"][i]], float(samples["temperature_c"][i]),
                       speed, sleeve_force_n=float(samples["sleeve_force_n"][i]),
                       dog_alignment=float(samples["dog_alignment"][i]), engine=engine, record=False)
    return count / (time.perf_counter() - start)


def _engine_share(study) -> tuple[float, float]:
    """(seconds in the numba group kernel, seconds for the whole chunk) for chunk 0, in this process."""
    from dctsync.sweep import batch, runner

    inside = 0.0
    originals = {name: getattr(batch, name) for name in ("_free_wheels", "_simulate_rows")}

    def timed(original):
        def call(*args):
            nonlocal inside
            t = time.perf_counter()
            result = original(*args)
            inside += time.perf_counter() - t
            return result
        return call

    for name, original in originals.items():
        setattr(batch, name, timed(original))
    try:
        start = time.perf_counter()
        runner.compute_chunk(runner.Job(study, study.load_transmission()), 0)
        total = time.perf_counter() - start
    finally:
        for name, original in originals.items():
            setattr(batch, name, original)
    return inside, total


def grid_study(temperatures=(0.0, 20.0, 40.0), samples=200, drag_surrogate="auto", chunk_size=1000):
    """A grid study: 4 shifts x the temperatures x one output speed x ``samples`` force and alignment draws."""
    from dctsync.sweep import Study

    return Study.from_dict({"shifts": ["4-3", "3-2", "2-1", "3-4"], "chunk_size": chunk_size,
                            "design": {"grid": True, "samples": samples, "seed": 1, "drag_surrogate": drag_surrogate},
                            "factors": {"temperature_c": {"values": list(temperatures)},
                                        "output_speed_rpm": {"values": [1500.0]},
                                        "sleeve_force_n": {"low": 300.0, "high": 500.0},
                                        "dog_alignment": {"distribution": "uniform01"}}})


def grid_cpu_per_run(study, rounds: int) -> tuple[float, object]:
    """Best over ``rounds`` of the CPU time per run of every chunk of ``study`` in this process [s], and the table."""
    import pandas as pd

    from dctsync.sweep import runner

    job = runner.Job(study, study.load_transmission())
    best, frames = math.inf, None
    for _ in range(rounds):
        start = time.process_time()
        frames = [runner.compute_chunk(job, index) for index in range(study.n_chunks)]
        best = min(best, (time.process_time() - start) / study.n_runs)
    return best, pd.concat(frames, ignore_index=True)


def grid_figure(rounds: int) -> None:
    """CPU per run of a grid study with drag_surrogate "off" and "auto", and the largest metric difference."""
    from dctsync.sweep.study import METRIC_NAMES

    cpu, tables = {}, {}
    for mode in ("off", "auto"):
        cpu[mode], tables[mode] = grid_cpu_per_run(grid_study(drag_surrogate=mode), rounds)
    off, auto = tables["off"], tables["auto"]
    worst = 0.0
    for name in METRIC_NAMES:
        if name in off:
            a, b = auto[name].to_numpy(dtype=float), off[name].to_numpy(dtype=float)
            ok = ~np.isnan(b)
            worst = max(worst, float(np.max(np.abs(a[ok] - b[ok]) / np.maximum(np.abs(b[ok]), 1e-2), initial=0.0)))
    study = grid_study()
    print(f"grid study ({study.n_runs:,} runs: 4 shifts x 3 temperatures x 1 speed x 200 force/alignment samples, "
          f"chunk_size {study.chunk_size}), CPU per run in this process, best of {rounds}:")
    print(f"  drag_surrogate = \"off\":  {cpu['off'] * 1e6:7.1f} µs")
    print(f"  drag_surrogate = \"auto\": {cpu['auto'] * 1e6:7.1f} µs  ({cpu['off'] / cpu['auto']:.2f}x; "
          f"bound <= {auto['drag_surrogate_bound_nm'].max():.1e} N m; outcomes identical: "
          f"{auto['outcome'].tolist() == off['outcome'].tolist()}; worst metric difference {worst:.1e} relative, of max(|x|, 1e-2))")


def slow_field_study(samples=200, chunk_size=400):
    """Shifts 4-3 and 3-4; temperature 0-60 °C, force 300-500 N and both clutches' clearance 0.1-0.3 mm drawn."""
    from dctsync.sweep import Study

    return Study.from_dict({"shifts": ["4-3", "3-4"], "chunk_size": chunk_size,
                            "design": {"samples": samples, "seed": 1},
                            "factors": {"temperature_c": {"low": 0.0, "high": 60.0},
                                        "sleeve_force_n": {"low": 300.0, "high": 500.0},
                                        "clutches.*.clearance_mm": {"low": 0.1, "high": 0.3}}})


def slow_field_figure(rounds: int) -> None:
    """CPU per run of :func:`slow_field_study` with the clearance written into each sample's drag table
    (dctsync.sweep.drag_fields) and with a transmission built per sample (as before), and whether the tables agree."""
    from unittest import mock

    from dctsync.sweep import drag_fields

    study = slow_field_study()
    fast, fast_table = grid_cpu_per_run(study, rounds)
    with mock.patch.object(drag_fields, "drag_field", lambda path: None):  # every field rebuilds the transmission
        slow, slow_table = grid_cpu_per_run(study, rounds)
    print(f"slow-field study ({study.n_runs:,} runs: 4-3 and 3-4, 0-60 °C, 300-500 N, clutches.*.clearance_mm "
          f"0.1-0.3 mm, chunk_size {study.chunk_size}), CPU per run in this process, best of {rounds}:")
    print(f"  a transmission per sample:        {slow * 1e6:7.1f} µs")
    print(f"  the clearance in each drag table: {fast * 1e6:7.1f} µs  ({slow / fast:.1f}x; tables identical: "
          f"{fast_table.equals(slow_table)})")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=4000, help="runs per sweep (default 4000)")
    parser.add_argument("--reference-runs", type=int, default=30, help="runs of the reference-engine loop")
    parser.add_argument("--chunk-size", type=int, default=500)
    parser.add_argument("--warm", action="store_true", help="20...60 °C only (no timeouts)")
    parser.add_argument("--workers", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--grid-only", action="store_true",
                        help="only the grid study's CPU per run with and without the drag surrogate")
    parser.add_argument("--slow-field", action="store_true",
                        help="only the CPU per run of a study drawing a clutch clearance, with and without per-sample tables")
    parser.add_argument("--continuous", action="store_true",
                        help="issue 22's continuous-temperature study instead of the example (no grid figure)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of the grid figure (the best is kept)")
    args = parser.parse_args(argv)

    from dctsync.sweep import load_results, run, runner

    runner.warm()
    if args.slow_field:
        slow_field_figure(args.rounds)
        return
    if args.continuous:
        study = continuous_study(args.runs, args.chunk_size)
        print(f"continuous study: {study.n_runs:,} runs (4-3, 3-4, 2-1; -10...60 °C uniform; 400 ± 60 N), "
              f"chunk_size {study.chunk_size}, rtol {study.rtol:g}, drag_surrogate {study.design.drag_surrogate}")
    else:
        grid_figure(args.rounds)
        if args.grid_only:
            return
        study = _study(args.runs, args.warm, args.chunk_size)
        print(f"study: {study.n_runs:,} runs ({len(study.shift_list())} shifts, "
              f"{'20...60' if args.warm else '-20...60'} °C), chunk_size {study.chunk_size}, rtol {study.rtol:g}")
    rates = {}
    root = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    try:
        for workers in args.workers:
            out = root / f"w{workers}"
            summary = run(study, out, workers=workers, progress=False)
            rates[workers] = summary["runs_per_s"]
            outcomes = ", ".join(f"{k} {v}" for k, v in sorted(summary["outcomes"].items()))
            print(f"sweep, {workers} worker(s): {summary['runs_per_s']:8.0f} engagements/s "
                  f"({summary['elapsed_s']:.1f} s; {outcomes})")
        sizes = sum(p.stat().st_size for p in runner.chunk_files(root / f"w{args.workers[-1]}"))
        print(f"results on disk: {sizes / 1e6:.1f} MB ({sizes / study.n_runs:.0f} bytes per run)")
        if len(args.workers) > 1 and study.n_runs <= 20_000:  # (loading everything is not what a big study does)
            first = load_results(root / f"w{args.workers[0]}")
            last = load_results(root / f"w{args.workers[-1]}")
            print(f"tables identical across worker counts: {first.equals(last)}")
    finally:
        shutil.rmtree(root, ignore_errors=True)

    reference = _loop_rate(study, "reference", args.reference_runs)
    compiled = _loop_rate(study, "compiled", max(args.reference_runs * 5, 100))
    print(f"loop of simulate_shift(engine='reference', record=False): {reference:8.1f} engagements/s")
    print(f"loop of simulate_shift(engine='compiled', record=False):  {compiled:8.1f} engagements/s")
    best = max(rates.values())
    print(f"ratio, best sweep / reference loop: {best / reference:6.1f}x   "
          f"(target >= {100 if args.continuous else 20}x)")
    print(f"ratio, best sweep / compiled loop:  {best / compiled:6.2f}x")
    if len(rates) > 1:
        print(f"scaling, {max(rates)} workers / 1 worker: {rates[max(rates)] / rates[min(rates)]:.2f}x")
    inside, total = _engine_share(study)
    print(f"chunk 0 in one process: {total:.2f} s, of which {inside / total:.0%} inside the numba kernel "
          f"(free wheel + engine); the sweep's own overhead is {(total - inside) / study.chunk_size * 1e6:.0f} µs per run")
    target = 20_000 if args.continuous else 5000
    print(f"target >= {target:,} engagements/s with both cores: {'met' if best >= target else 'NOT met'} ({best:.0f}/s)")
    self_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    children_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"peak resident memory: this process {self_mb:.0f} MB, largest worker {children_mb:.0f} MB "
          f"(sum over 2 workers + parent {self_mb + 2 * children_mb:.0f} MB; target < 1 GB for 10^6 runs)")


if __name__ == "__main__":
    main()
