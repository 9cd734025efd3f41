"""Where a first run's compile time goes: numba's compile events of one command on an empty cache.

Runs ``simulate_shift`` (``--what shift``, the compiled engine, as ``dctsync shift`` does) or one sweep
chunk's batch kernel (``--what batch``) in a fresh process whose ``NUMBA_CACHE_DIR`` is an empty folder,
records numba's ``numba:compile`` events and prints, per compiled function, the time spent compiling it
exclusive of the callees it compiled meanwhile (CPU seconds of the compiling thread, which a shared machine's
load inflates less than wall time), the number of specialisations, and the totals (wall and CPU). Run:
``python benchmarks/compile_profile.py [--what shift|batch] [--top 25]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import collections, json, sys, time
from numba.core import event

what = sys.argv[1]
starts, exclusive, count, stack = {}, collections.Counter(), collections.Counter(), []

class Listener(event.Listener):
    def on_start(self, ev):
        stack.append([ev.data["dispatcher"].py_func.__module__ + "." + ev.data["dispatcher"].py_func.__qualname__,
                      time.thread_time(), 0.0])
    def on_end(self, ev):
        name, t0, inner = stack.pop()
        spent = time.thread_time() - t0
        exclusive[name] += spent - inner
        count[name] += 1
        if stack:
            stack[-1][2] += spent

t0, cpu0 = time.perf_counter(), time.process_time()
with event.install_listener("numba:compile", Listener()):
    from dctsync import reference_transmission, simulate_shift
    transmission = reference_transmission()
    if what == "shift":
        simulate_shift(transmission, "4-3", temperature_c=40.0, record=False)
    else:
        from dctsync import _compiling
        _compiling._warm("batch")
total, cpu = time.perf_counter() - t0, time.process_time() - cpu0
print(json.dumps({"total_s": total, "cpu_s": cpu, "exclusive_s": exclusive, "count": count}))
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--what", choices=("shift", "batch"), default="shift")
    parser.add_argument("--top", type=int, default=25)
    args = parser.parse_args()
    import json

    with tempfile.TemporaryDirectory(prefix="dctsync-numba-") as folder:
        out = subprocess.run([sys.executable, "-c", CHILD, args.what], check=True, capture_output=True, text=True,
                             env=dict(os.environ, NUMBA_CACHE_DIR=folder)).stdout
    data = json.loads(out.splitlines()[-1])
    exclusive, count = data["exclusive_s"], data["count"]
    compiled = sum(exclusive.values())
    print(f"{args.what}: {data['total_s']:.1f} s in all ({data['cpu_s']:.1f} s of CPU), {compiled:.1f} s of CPU compiling "
          f"{len(exclusive)} functions ({sum(count.values())} specialisations); load average {os.getloadavg()[0]:.1f}")
    by_module = {}
    for name, spent in exclusive.items():
        module = name.rsplit(".", 1)[0]
        module = module.rsplit(".", 1)[0] if module.split(".")[-1][:1].isupper() else module
        by_module[module] = by_module.get(module, 0.0) + spent
    print("by module (CPU seconds):")
    for module, spent in sorted(by_module.items(), key=lambda kv: -kv[1]):
        print(f"  {spent:7.2f} s  {module}")
    print(f"the {args.top} longest (CPU seconds, exclusive of their callees):")
    for name, spent in sorted(exclusive.items(), key=lambda kv: -kv[1])[:args.top]:
        print(f"  {spent:7.2f} s  x{count[name]:<3d} {name}")


if __name__ == "__main__":
    main()
