"""CPU time of the compiled engine on the default shifts (issue 22 item 3): what fewer drag evaluations buy.

For the 4→3, 3→4 and 2→1 of the reference transmission at 0 and 40 °C, 1500 rpm, summary only, prints the
compiled kernel (``dctsync.engine.compiled.simulate``) in µs per run, and ``simulate_shift(record=False)`` on
the 4→3 (exact drag), each the best of ``--rounds`` rounds of ``--repeats`` runs of CPU time
(``time.process_time``: a shared core's fair measure). ``benchmarks/count_evaluations.py`` counts the drag
evaluations of the same runs.

    python benchmarks/bench_kernel_cases.py [--repeats 100] [--rounds 5]
"""

from __future__ import annotations

import argparse

from bench_engine import case, cpu_per_call

from dctsync.engine import compiled
from dctsync.shift import RTOL, simulate_shift

SHIFTS = ("4-3", "3-4", "2-1")
TEMPERATURES_C = (0.0, 40.0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=100)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args(argv)
    print(f"CPU time, best of {args.rounds} rounds of {args.repeats} runs; 1500 rpm, summary only")
    for shift in SHIFTS:
        for temperature_c in TEMPERATURES_C:
            transmission, model, P, initial, atol = case(shift, temperature_c)
            def run(initial=initial, P=P, arrays=model.arrays, atol=atol):
                return compiled.simulate(initial, P, arrays, RTOL["compiled"], atol, False, 1)

            kernel = cpu_per_call(run, args.repeats, args.rounds)
            line = f"  {shift} at {temperature_c:4g} °C: compiled kernel {kernel * 1e6:7.1f} µs per run"
            if shift == "4-3":
                def call_shift(transmission=transmission, shift=shift, temperature_c=temperature_c):
                    return simulate_shift(transmission, shift, temperature_c, record=False, surrogate=False)

                call = cpu_per_call(call_shift, args.repeats, args.rounds)
                line += f", simulate_shift(record=False) {call * 1e6:7.1f} µs per call"
            print(line)


if __name__ == "__main__":
    main()
