"""Time one 4→3 shift on the reference transmission with each integrator, recorded and not.

Prints the medians and the compiled-over-reference speed ratios (targets: compiled >= 50x faster,
< 1 ms per unrecorded shift). Run: ``python benchmarks/bench_shift.py [--repeats N]``.

``--new-temperature`` times instead an unrecorded compiled shift whose oil temperature is new on every call
(uniform over -10 to 60 °C, each drawn once) against the same shift repeated at one temperature, each with the
surrogate policy's default and with the exact engine (``surrogate=False``), and the compiled engine alone on the
new temperatures' prepared inputs (what no Python-side cache can remove). Per call: the median wall time, and the
process CPU time over all calls divided by their number (issue 22 item 4: <= 100 µs new, <= 60 µs repeated).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from dctsync import shift as shift_module
from dctsync.engine import compiled as compiled_engine
from dctsync.shift import simulate_shift
from dctsync.transmission import reference_transmission


def median_time(function, repeats):
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def per_call(function, arguments):
    """Median wall time and mean process CPU time per call of ``function(argument)`` over ``arguments`` [s]."""
    samples = []
    cpu = time.process_time()
    for argument in arguments:
        start = time.perf_counter()
        function(argument)
        samples.append(time.perf_counter() - start)
    return statistics.median(samples), (time.process_time() - cpu) / len(arguments)


def new_temperature(transmission, shift, temperature, calls):
    """Print the per-call figures of ``--new-temperature`` (see the module's docstring)."""
    rng = np.random.default_rng(22)
    temperatures = rng.uniform(-10.0, 60.0, 3 * calls)
    simulate_shift(transmission, shift, temperature, record=False)  # warm-up: numba compilation or cache load
    rows = []
    for label, surrogate in (("policy's default", None), ("exact (surrogate=False)", False)):
        for kind, values in (("new temperature", temperatures[:calls] if surrogate is None else temperatures[calls:2 * calls]),
                             ("repeated", [temperature] * calls)):
            for _ in range(30 if kind == "repeated" else 0):  # the policy's surrogate is built by then, as a user's loop gets
                simulate_shift(transmission, shift, temperature, record=False, surrogate=surrogate)
            wall, cpu = per_call(lambda t: simulate_shift(transmission, shift, float(t), record=False,
                                                          surrogate=surrogate), values)
            rows.append((f"{kind}, {label}", wall, cpu))
    prepared = [shift_module._prepare(transmission, shift, float(t), None, None, None, None, None, None, 0.5, None,
                                      "compiled", 0.5) for t in temperatures[2 * calls:]]
    rtol = shift_module.RTOL["compiled"]
    wall, cpu = per_call(lambda p: compiled_engine.simulate(p.initial_speed, p.P.copy(), p.arrays, rtol, p.atol, False,
                                                            shift_module.MAX_RECORDS), prepared)
    rows.append(("compiled engine alone, new temperatures (exact)", wall, cpu))
    print(f"{shift}, record=False, compiled; {calls} calls each; new temperatures uniform -10 to 60 °C, repeated at "
          f"{temperature:g} °C")
    for label, wall, cpu in rows:
        print(f"  {label:<50} median {wall * 1e6:7.1f} µs   CPU {cpu * 1e6:7.1f} µs per call")


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--shift", default="4-3")
    parser.add_argument("--temperature", type=float, default=40.0)
    parser.add_argument("--new-temperature", action="store_true",
                        help="time a new oil temperature per unrecorded call against a repeated one")
    args = parser.parse_args()
    transmission = reference_transmission()
    if args.new_temperature:
        new_temperature(transmission, args.shift, args.temperature, max(args.repeats, 200))
        return
    results = {}
    for engine in ("compiled", "reference"):
        for record in (True, False):
            def run():
                return simulate_shift(transmission, args.shift, args.temperature, engine=engine, record=record)

            run()  # warm-up: numba compilation or cache load
            results[engine, record] = median_time(run, args.repeats)
    print(f"{args.shift} at {args.temperature:g} °C, median of {args.repeats} runs after warm-up")
    for record in (True, False):
        compiled, reference = results["compiled", record], results["reference", record]
        label = "recorded  " if record else "unrecorded"
        print(f"{label}: compiled {compiled * 1e3:8.3f} ms   reference {reference * 1e3:8.3f} ms   "
              f"ratio {reference / compiled:6.1f}x")


if __name__ == "__main__":
    main()
