"""How long a sizing takes: ``dctsync size`` on the bundled spec, and where the time goes.

Prints the median wall time of ``dctsync size`` (the bundled ``example_sizing.toml``, component drag)
in fresh processes on a warm numba cache, then, in this process, ``dctsync.design.size`` on the same
spec with one thread and with one thread per core (the synchronisers' searches run in threads; the
batch kernel releases the GIL), with the share of the time the batch kernel's engagements take.
Issue 22's target: the bundled spec sizes in under 10 s on 2 cores (warm compile cache).

Run: ``python benchmarks/bench_size.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

SIZE = [sys.executable, "-m", "dctsync.cli", "size"]


def wall_time(command) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def in_process(repeats: int) -> None:
    from dctsync import design
    from dctsync.design import search
    from dctsync.design.spec import example_spec_path, load_spec
    from dctsync.sweep import batch

    spec = load_spec(example_spec_path())
    transmission = spec.load_transmission()
    options = dict(shifts=spec.shift_list(), temperatures_c=spec.temperatures(), requirements=spec.to_requirements(),
                   variables=spec.bounds(), force_sharing=spec.force_sharing, **spec.operating_point())
    engine = batch._simulate_rows
    spent = [0.0]

    def timed(*args):
        start = time.perf_counter()
        try:
            return engine(*args)
        finally:
            spent[0] += time.perf_counter() - start

    batch._simulate_rows = timed
    threads = search._workers
    result = design.size(transmission, region=False, **options)  # loads the kernels
    for label, workers in (("1 thread", lambda: 1), (f"{threads()} threads", threads)):
        search._workers = workers
        walls, kernel = [], []
        for _ in range(repeats):
            spent[0] = 0.0
            start = time.perf_counter()
            design.size(transmission, region=False, **options)
            walls.append(time.perf_counter() - start)
            kernel.append(spent[0])
        wall = statistics.median(walls)
        print(f"  design.size, {label:10s} {wall:6.2f} s   ({result.runs:,} engagements, {wall / result.runs * 1e6:.0f} µs "
              f"each; the batch kernel's engagements {statistics.median(kernel):.2f} s summed over threads)")
    search._workers = threads
    batch._simulate_rows = engine


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    subprocess.run(SIZE, check=True, capture_output=True)  # fills the cache
    print(f"bundled sizing spec, warm numba cache (load average {os.getloadavg()[0]:.1f}, {os.cpu_count()} cores)")
    samples = [wall_time(SIZE) for _ in range(args.repeats)]
    print(f"  dctsync size (fresh process)  {statistics.median(samples):6.2f} s   (min {min(samples):.2f} s)")
    in_process(args.repeats)


if __name__ == "__main__":
    main()
