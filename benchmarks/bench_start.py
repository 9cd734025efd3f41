"""How long a person waits before dctsync answers: each command timed in a fresh process.

Prints the median wall time of ``import dctsync``, ``dctsync --version``, ``dctsync --help`` and a warm
``dctsync shift 4-3 --temperature-c 40`` (numba's cache filled by a first run), and with ``--cold``
the first run of that shift on an empty cache (``NUMBA_CACHE_DIR`` pointed at a new folder, so the
real cache is untouched), which compiles what the command needs. Issue 22's targets: ``--version``
< 0.3 s, a warm shift < 1 s, a first run < 30 s.

The processes run as an installed package does, with Python's bytecode cache (pip compiles it at install): a
``PYTHONDONTWRITEBYTECODE`` in the environment is left out, else every process would compile dctsync's modules
from source (~0.2 s of CPU); ``--no-bytecode`` keeps it. Each line gives the CPU time (user + system) beside the
wall time: on a shared machine the load stretches the wall time, the CPU time much less.
Run: ``python benchmarks/bench_start.py [--repeats N] [--cold] [--no-bytecode]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

DCTSYNC = [sys.executable, "-m", "dctsync.cli"]
COMMANDS = {
    "import dctsync": [sys.executable, "-c", "import dctsync"],
    "dctsync --version": [*DCTSYNC, "--version"],
    "dctsync --help": [*DCTSYNC, "--help"],
    "dctsync shift 4-3 (warm)": [*DCTSYNC, "shift", "4-3", "--temperature-c", "40"],
}


def timed(command, env=None) -> tuple[float, float]:
    """Wall time and CPU time (user + system) of one fresh process of ``command`` [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cold", action="store_true", help="also time a first run on an empty numba cache")
    parser.add_argument("--no-bytecode", action="store_true",
                        help="keep PYTHONDONTWRITEBYTECODE if set: each process compiles dctsync's modules from source")
    args = parser.parse_args()
    base = dict(os.environ)
    if not args.no_bytecode and base.pop("PYTHONDONTWRITEBYTECODE", None) is not None:
        print("(PYTHONDONTWRITEBYTECODE left out: the processes use and write Python's bytecode cache, as an install does)")
    subprocess.run(COMMANDS["dctsync shift 4-3 (warm)"], check=True, capture_output=True, env=base)  # fills the caches
    print(f"median wall time of {args.repeats} fresh processes (load average {os.getloadavg()[0]:.1f})")
    for label, command in COMMANDS.items():
        samples = [timed(command, base) for _ in range(args.repeats)]
        walls, cpus = [wall for wall, _ in samples], [cpu for _, cpu in samples]
        print(f"  {label:28s} {statistics.median(walls):7.2f} s   (min {min(walls):.2f} s; CPU {statistics.median(cpus):.2f} s)")
    if args.cold:
        folder = tempfile.mkdtemp(prefix="dctsync-numba-")
        try:
            env = dict(base, NUMBA_CACHE_DIR=folder)
            wall, cpu = timed(COMMANDS["dctsync shift 4-3 (warm)"], env)
            print(f"  {'dctsync shift 4-3 (cold)':28s} {wall:7.1f} s   (CPU {cpu:.1f} s; empty numba cache: compiles what the "
                  f"command needs; load average {os.getloadavg()[0]:.1f} after)")
        finally:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
