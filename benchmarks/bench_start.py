"""How long a person waits before dctsync answers: each command timed in a fresh process.

Prints the median wall time of ``import dctsync``, ``dctsync --version``, ``dctsync --help`` and a warm
``dctsync shift 4-3 --temperature-c 40`` (numba's cache filled by a first run), and with ``--cold``
the first run of that shift on an empty cache (``NUMBA_CACHE_DIR`` pointed at a new folder, so the
real cache is untouched), which compiles what the command needs. Issue 22's targets: ``--version``
< 0.3 s, a warm shift < 1 s, a first run < 30 s.

Run: ``python benchmarks/bench_start.py [--repeats N] [--cold]``.
"""

from __future__ import annotations

import argparse
import os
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


def wall_time(command, env=None) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cold", action="store_true", help="also time a first run on an empty numba cache")
    args = parser.parse_args()
    subprocess.run(COMMANDS["dctsync shift 4-3 (warm)"], check=True, capture_output=True)  # fills the cache
    print(f"median wall time of {args.repeats} fresh processes (load average {os.getloadavg()[0]:.1f})")
    for label, command in COMMANDS.items():
        samples = [wall_time(command) for _ in range(args.repeats)]
        print(f"  {label:28s} {statistics.median(samples):7.2f} s   (min {min(samples):.2f} s)")
    if args.cold:
        folder = tempfile.mkdtemp(prefix="dctsync-numba-")
        try:
            env = dict(os.environ, NUMBA_CACHE_DIR=folder)
            print(f"  {'dctsync shift 4-3 (cold)':28s} {wall_time(COMMANDS['dctsync shift 4-3 (warm)'], env):7.1f} s   "
                  "(empty numba cache: compiles what the command needs)")
        finally:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
