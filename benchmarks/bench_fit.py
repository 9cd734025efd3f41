"""``dctsync fit`` (issue 23): the time of a 3-parameter fit to 200 points, what dominates it, and the coverage
of its 95 % intervals over many seeds.

The fit: the bundled synthetic example (src/dctsync/data/fit_example, examples/fit_synthetic_data.py), its
open-clutch drag curves (90 points, three temperatures) and its spin-down (110 points), fitted for
``clutches.odd.clearance_mm``, ``clutches.odd.cooling.open_flow_l_min`` (0 to 2 L/min) and
``gear_medium.oil_volume_fraction`` with the default loss, 4 starts and profile-likelihood intervals. Prints the
wall and CPU time, the model evaluations, and cProfile's top functions by cumulative and own time.

``--coverage N`` instead fits N noisy copies (seeds 1000 to 1000 + N - 1) of two open-clutch drag curves
(20 and 60 °C, 20 points each, noise 0.03 N m) made at 0.12 mm and 0.3 L/min, and prints how often each
parameter's 95 % profile interval (and, beside it, the Jacobian's Wald interval) covers the true value, with the
binomial 95 % range of the count a correct interval gives::

    python benchmarks/bench_fit.py [--coverage 200]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np

from dctsync.fit import fit
from dctsync.fit.measurements import read_measurement
from dctsync.transmission import reference_transmission

EXAMPLE = Path(str(resources.files("dctsync") / "data" / "fit_example"))
PARAMETERS = ["clutches.odd.clearance_mm", "clutches.odd.cooling.open_flow_l_min=0:2", "gear_medium.oil_volume_fraction"]


def timed_fit():
    transmission = reference_transmission()
    measurements = [read_measurement(EXAMPLE / "clutch_drag.csv", "clutch_drag"),
                    read_measurement(EXAMPLE / "spin_down.csv", "spin_down")]
    fit(transmission, PARAMETERS, measurements, starts=1, intervals="wald")  # warm: numba's cache loaded, not timed
    profile = cProfile.Profile()
    wall, cpu = time.perf_counter(), time.process_time()
    profile.enable()
    result = fit(transmission, PARAMETERS, measurements)
    profile.disable()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(f"3-parameter fit to {result.n_points} points ({len(measurements)} files, {result.starts} starts, "
          f"{result.interval_method} intervals): {wall:.1f} s wall, {cpu:.1f} s CPU, {result.evaluations} model "
          f"evaluations ({1e3 * wall / result.evaluations:.1f} ms each); target < 30 s on 2 cores")
    for line in result.summary_lines():
        print("  " + line)
    for order in ("cumulative", "tottime"):
        text = io.StringIO()
        pstats.Stats(profile, stream=text).sort_stats(order).print_stats(14)
        lines = [line for line in text.getvalue().splitlines() if line.strip()]
        start = next(i for i, line in enumerate(lines) if line.lstrip().startswith("ncalls"))
        print(f"\ncProfile, top by {order} time:")
        print("\n".join(lines[start:start + 15]))


def coverage(seeds: int) -> None:
    from scipy.stats import binom

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from test_fit_recovery import BOUNDS, NOISE_NM, TRUTH, clutch_curve

    reference = reference_transmission()
    clean = clutch_curve(reference.with_values(TRUTH))
    truth = np.array(list(TRUTH.values()))
    profile, wald, started = np.zeros(2), np.zeros(2), time.perf_counter()
    for seed in range(seeds):
        noisy = clean + np.random.default_rng(1000 + seed).normal(0.0, NOISE_NM, clean.size)
        result = fit(reference, BOUNDS, [clutch_curve(reference, torque=noisy)], starts=1)
        low, high = result.intervals.T
        profile += (low <= truth) & (truth <= high)
        half = 1.96 * result.standard_errors
        wald += (result.values - half <= truth) & (truth <= result.values + half)
    expected = binom.interval(0.95, seeds, 0.95)
    print(f"coverage of the 95 % intervals over {seeds} seeds ({time.perf_counter() - started:.0f} s); a correct "
          f"interval covers {expected[0]:.0f} to {expected[1]:.0f} times in 95 % of such studies")
    for path, p, w in zip(TRUTH, profile, wald):
        print(f"  {path}: profile likelihood {p:.0f}/{seeds} ({p / seeds:.1%}), Wald {w:.0f}/{seeds} ({w / seeds:.1%})")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--coverage", type=int, default=0, help="count the intervals' coverage over this many seeds")
    args = parser.parse_args(argv)
    if args.coverage:
        coverage(args.coverage)
    else:
        timed_fit()


if __name__ == "__main__":
    main()
