"""The sensitivities of a study's results to its factors: rank correlations and global indices.

Per shift, the Spearman rank correlation and the standardised regression coefficient of the
engagement time and of the failure indicator (:func:`sensitivity_table`); per cell, Sobol' indices
of a Saltelli design or, for any other study, RBD-FAST first-order indices (:func:`global_sensitivity`,
:func:`rbd_fast_indices`), both estimated with SALib.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from dctsync.sweep.chunk import ERROR


def sensitivity_table(data: pd.DataFrame, factors, output: str = "engagement_time_s") -> pd.DataFrame:
    """Spearman rank correlation and standardised regression coefficient (SRC) of ``output``, per shift.

    ``output`` is ``engagement_time_s`` (over the engaged runs) or ``failed`` (1 for a run that did
    not engage, 0 for one that did, over the runs without an error).
    """
    rows = []
    subset = data[data["outcome"] == "engaged"] if output != "failed" else data[data["outcome"] != ERROR]
    for shift, group in subset.groupby("shift", observed=True):
        varied = [f for f in factors if group[f].nunique() > 1 and _ordered(group[f])]
        if len(group) < 3 or not varied or group[output].nunique() < 2:
            continue
        ranks = group[varied + [output]].rank()
        X = group[varied].to_numpy(dtype=float)
        y = group[output].to_numpy(dtype=float)
        Xs = (X - X.mean(axis=0)) / X.std(axis=0)
        ys = (y - y.mean()) / y.std()
        coefficients, *_ = np.linalg.lstsq(np.column_stack([Xs, np.ones(len(ys))]), ys, rcond=None)
        for j, factor in enumerate(varied):
            rho = ranks[factor].corr(ranks[output])
            rows.append({"shift": shift, "output": output, "factor": factor, "spearman": rho, "src": coefficients[j],
                         "runs": len(group)})
    return pd.DataFrame(rows, columns=["shift", "output", "factor", "spearman", "src", "runs"])


def _ordered(values: pd.Series) -> bool:
    """Whether a factor's values are numbers: a rank correlation, a regression or RBD-FAST's ordering need an
    order, which the names of a categorical factor (a cone material) do not have. Its effect shows in the
    failure by factor and, with a Sobol' design, in the Sobol' indices (which need only the outputs)."""
    return pd.api.types.is_numeric_dtype(values)


def _level(value) -> str:
    return value if isinstance(value, str) else f"{value:g}"


#: Outputs of the global sensitivity analysis: the failure indicator, and the engagement time with
#: a failed run counted at the study's time limit (censored: every run has a value, as the
#: variance decomposition needs).
GLOBAL_OUTPUTS = ("failed", "engagement_time_censored_s")


def global_sensitivity(data: pd.DataFrame, study, factors) -> tuple[pd.DataFrame, str]:
    """Global sensitivity indices of :data:`GLOBAL_OUTPUTS` to the random factors, per cell; and the method used.

    A study with ``[sampling] method = "sobol"``: Sobol' first-order (``S1``) and total (``ST``)
    indices with 95 % bootstrap half-widths (``S1_conf``, ``ST_conf``) from SALib's ``sobol.analyze``
    on the Saltelli design, per cell (shift and grid combination) that finished whole. Any other
    study: SALib's RBD-FAST first-order indices (``S1``, ``S1_conf``; no total index), which need
    no particular design, per shift.
    """
    from SALib.analyze import sobol as sobol_analyze

    columns = ["shift", "cell", "output", "method", "factor", "S1", "S1_conf", "ST", "ST_conf", "runs"]
    rows = []
    sobol = study is not None and study.sampling.method == "sobol"
    randoms = [f for f in (study.random_factors if study is not None else factors) if f in data.columns and f in factors]
    if not randoms:
        return pd.DataFrame(rows, columns=columns), "none (no random factor varied)"
    limit = study.time_limit_s if study is not None else float(np.nanmax(data["engagement_time_s"].to_numpy(), initial=0.0))
    frame = data.assign(engagement_time_censored_s=data["engagement_time_s"].where(data["outcome"] == "engaged", limit))
    if sobol:
        per_cell = study.samples_per_cell
        problem = study.salib_problem()
        frame = frame.assign(cell=frame["sample"] // per_cell)
        for cell, group in frame.groupby("cell", sort=True):
            if len(group) != per_cell or (group["outcome"] == ERROR).any():
                continue  # unfinished, or holes where the transmission refused a sample
            label = str(group["shift"].iloc[0]) + "".join(f", {name} = {_level(group[name].iloc[0])}" for name in study.grid_factors)
            for output in GLOBAL_OUTPUTS:
                y = group.sort_values("sample")[output].to_numpy(dtype=float)
                if np.ptp(y) == 0:
                    continue  # no variance to share out
                indices = sobol_analyze.analyze(problem, y, calc_second_order=True, num_resamples=100, conf_level=0.95,
                                                seed=study.design.seed, print_to_console=False)
                for j, factor in enumerate(problem["names"]):
                    rows.append({"shift": group["shift"].iloc[0], "cell": label, "output": output, "method": "sobol",
                                 "factor": factor, "S1": indices["S1"][j], "S1_conf": indices["S1_conf"][j],
                                 "ST": indices["ST"][j], "ST_conf": indices["ST_conf"][j], "runs": len(y)})
        return pd.DataFrame(rows, columns=columns), "Sobol' indices (Saltelli design, SALib sobol.analyze)"
    seed = study.design.seed if study is not None else 0
    for shift, group in frame[frame["outcome"] != ERROR].groupby("shift", observed=True):
        varied = [f for f in randoms if group[f].nunique() > 1 and _ordered(group[f])]
        if len(group) < 50 or not varied:  # RBD-FAST needs N > 2M, M = 10 harmonics, and some runs per curve
            continue
        X = group[varied].to_numpy(dtype=float)
        for output in GLOBAL_OUTPUTS:
            y = group[output].to_numpy(dtype=float)
            if np.ptp(y) == 0:
                continue
            first, confidence = rbd_fast_indices(X, y, seed)
            for j, factor in enumerate(varied):
                rows.append({"shift": shift, "cell": str(shift), "output": output, "method": "rbd_fast", "factor": factor,
                             "S1": first[j], "S1_conf": confidence[j], "ST": math.nan, "ST_conf": math.nan,
                             "runs": len(y)})
    return (pd.DataFrame(rows, columns=columns),
            "RBD-FAST first-order indices (SALib rbd_fast.analyze; the study is not a Saltelli design, so no total index)")


def rbd_fast_indices(X: np.ndarray, y: np.ndarray, seed, harmonics: int = 10, resamples: int = 100,
                     conf_level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """RBD-FAST first-order indices of ``y`` to each column of ``X``, and their bootstrap half-widths.

    SALib's ``rbd_fast.analyze`` (Tarantola et al. 2006, Tissot & Prieur 2012's bias correction),
    with the same random draws, and one change: a bootstrap resample (half the runs, drawn with
    replacement) in which ``y`` does not vary has no index (its variance is 0; SALib divides 0 by 0,
    numpy warns, and the half-width becomes NaN); it counts as 0 here, explaining nothing, as
    SALib's Sobol' analysis counts such a resample. A rare failure causes it: with ``k`` failed runs
    of ``n``, a half-sample misses every one with a probability of about ``exp(-k/2)``. ``y`` must
    vary over all the runs.
    """
    from SALib.analyze.rbd_fast import compute_first_order, permute_outputs, unskew_S1
    from scipy.stats import norm

    rng = np.random.default_rng(seed)
    n = y.size
    half = int(n * 0.5)
    first, confidence = np.empty(X.shape[1]), np.empty(X.shape[1])
    for j in range(X.shape[1]):
        first[j] = unskew_S1(compute_first_order(permute_outputs(X[:, j], y), harmonics), harmonics, n)
        draws = np.zeros(resamples)
        for i in range(resamples):
            rows = rng.choice(n, replace=True, size=half)
            if np.ptp(y[rows]) > 0.0:
                draws[i] = unskew_S1(compute_first_order(permute_outputs(X[rows, j], y[rows]), harmonics), harmonics, half)
        confidence[j] = norm.ppf(0.5 + conf_level / 2.0) * draws.std(ddof=1)
    return first, confidence
