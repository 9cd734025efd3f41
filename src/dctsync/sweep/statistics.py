"""The statistics of a study's runs: outcome probabilities, percentiles, failure modes and where they occur.

Every probability comes with a Wilson score 95 % interval (:func:`wilson_interval`). A run *fails*
when its outcome is not ``engaged`` or when it engaged over a thermal limit of its cone material
(:func:`failed`; failure mode ``thermal``). A factor is binned on its own values when it has few,
else on round edges (:func:`round_edges`). The report (:mod:`dctsync.sweep.report`) writes these
tables; the sensitivities are :mod:`dctsync.sweep.sensitivity`.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from dctsync.engine.model import OUTCOMES
from dctsync.sweep.chunk import ERROR

OUTCOME_ORDER = [*OUTCOMES.values(), ERROR]
VALUE_COLUMNS = ("engagement_time_s", "specific_friction_work_j_mm2")
#: A boolean result column ending so (a limit a run went past) counts as a failure mode beside the outcomes.
EXCEEDED_SUFFIX = "_exceeded"
Z95 = 1.959963984540054


def wilson_interval(successes, trials, z=Z95):
    """Wilson score interval of a binomial proportion: ``(low, high)``, NaN for zero trials.

    ``(p + z²/2n ± z sqrt(p(1-p)/n + z²/4n²)) / (1 + z²/n)``.

    References
    ----------
    .. [1] E. B. Wilson, "Probable inference, the law of succession, and statistical inference",
       J. Am. Stat. Assoc. 22 (1927) 209–212.
    """
    k = np.asarray(successes, dtype=float)
    n = np.asarray(trials, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = k / n
        denominator = 1.0 + z * z / n
        centre = (p + z * z / (2.0 * n)) / denominator
        half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator
    low = np.where(k == 0, 0.0, np.clip(centre - half, 0.0, 1.0))  # exact ends: no rounding residue
    high = np.where(k == n, 1.0, np.clip(centre + half, 0.0, 1.0))
    return low, high


def _over_thermal_limit(data: pd.DataFrame) -> pd.Series:
    """``thermal_limit_exceeded`` of each run (False for tables written without it)."""
    if "thermal_limit_exceeded" not in data:
        return pd.Series(False, index=data.index)
    return data["thermal_limit_exceeded"].astype(bool)


def failed(data: pd.DataFrame) -> pd.Series:
    """Whether each run failed: an outcome but ``engaged``, or engaged over a thermal limit (mode ``thermal``)."""
    return (data["outcome"] != "engaged") | _over_thermal_limit(data)


def round_edges(low: float, high: float, n_bins: int = 8) -> np.ndarray:
    """Bin edges on a round step (1, 2, 2.5 or 5 × 10^k) covering ``[low, high]`` in about ``n_bins`` bins.

    Temperatures from −9.997 to 59.98 °C get the edges −10, 0, 10, ..., 60, not [-9.997, 0.002353).
    """
    if not high > low:
        return np.array([low, low + 1.0])
    raw = (high - low) / n_bins
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(power * factor for factor in (1.0, 2.0, 2.5, 5.0, 10.0) if power * factor >= raw * (1 - 1e-9))
    first, last = math.floor(low / step + 1e-9) * step, math.ceil(high / step - 1e-9) * step
    if last <= low:
        last = first + step
    count = int(round((last - first) / step))
    return np.round(first + step * np.arange(count + 1), 10)


def _bins(values: pd.Series, max_levels=12, n_bins=8):
    """Labels of a factor's bins and their centres: its own values when few, else round-edged intervals.

    A categorical factor (names, such as a cone material) is binned by name, in alphabetical order."""
    if not pd.api.types.is_numeric_dtype(values):
        levels = sorted(values.dropna().astype(str).unique())
        return pd.Categorical(values.astype(str), categories=levels), np.asarray(levels, dtype=object)
    levels = np.unique(values.dropna())
    if levels.size <= max_levels:
        labels = pd.Categorical(values.map(lambda v: f"{v:g}"), categories=[f"{v:g}" for v in levels])
        return labels, levels
    edges = round_edges(float(levels[0]), float(levels[-1]), n_bins)
    count = len(edges) - 1
    labels = [f"[{edges[i]:g}, {edges[i + 1]:g}{']' if i == count - 1 else ')'}" for i in range(count)]
    index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, count - 1)
    return pd.Categorical(np.asarray(labels, dtype=object)[index], categories=labels), 0.5 * (edges[1:] + edges[:-1])


def outcome_table(data: pd.DataFrame, by) -> pd.DataFrame:
    """Counts, probabilities and Wilson intervals of each outcome per group of ``by``."""
    counts = data.groupby(by, observed=True)["outcome"].value_counts().unstack(fill_value=0)
    counts = counts.reindex(columns=OUTCOME_ORDER, fill_value=0)
    total = counts.sum(axis=1)
    table = pd.DataFrame({"runs": total})
    for outcome in OUTCOME_ORDER:
        low, high = wilson_interval(counts[outcome], total)
        table[f"{outcome}_count"] = counts[outcome]
        table[f"p_{outcome}"] = counts[outcome] / total
        table[f"p_{outcome}_low"] = low
        table[f"p_{outcome}_high"] = high
    valid = total - counts[ERROR]
    over = _over_thermal_limit(data)
    flags = data.assign(thermal=(data["outcome"] == "engaged") & over, thermal_limit_exceeded=over)
    flags = flags.groupby(by, observed=True)[["thermal", "thermal_limit_exceeded"]].sum().reindex(counts.index, fill_value=0)
    table["thermal_count"] = flags["thermal"]  # failure mode thermal: engaged over a thermal limit
    table["p_thermal"] = flags["thermal"] / total
    table["thermal_limit_exceeded_count"] = flags["thermal_limit_exceeded"]
    failures = valid - counts["engaged"] + flags["thermal"]
    low, high = wilson_interval(failures, valid)
    table["p_failure"] = np.where(valid > 0, failures / valid.where(valid > 0, 1), np.nan)
    table["p_failure_low"], table["p_failure_high"] = low, high
    return table.reset_index()


def extrapolation_table(data: pd.DataFrame) -> pd.DataFrame:
    """Per shift: the failure probability over all runs and over the runs inside every validity range."""
    rows = []
    for shift, group in data.groupby("shift", observed=True):
        row = {"shift": shift, "runs": len(group), "extrapolated_runs": int(group["extrapolated"].sum())}
        for label, subset in (("all", group), ("within_validity", group[~group["extrapolated"]])):
            valid = subset[subset["outcome"] != ERROR]
            failures = int(failed(valid).sum())
            low, high = wilson_interval(failures, len(valid))
            row[f"p_failure_{label}"] = failures / len(valid) if len(valid) else math.nan
            row[f"p_failure_{label}_low"], row[f"p_failure_{label}_high"] = float(low), float(high)
        rows.append(row)
    return pd.DataFrame(rows)


def percentile_table(data: pd.DataFrame, by) -> pd.DataFrame:
    engaged = data[data["outcome"] == "engaged"]
    rows = []
    for key, group in engaged.groupby(by, observed=True):
        row = dict(zip(by, key if isinstance(key, tuple) else (key,)))
        row["engaged_runs"] = len(group)
        for column in VALUE_COLUMNS:
            values = group[column].dropna().to_numpy()
            for q in (5, 50, 95):
                row[f"{column}_p{q}"] = float(np.percentile(values, q)) if values.size else math.nan
            row[f"{column}_mean"] = float(values.mean()) if values.size else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def failure_modes(data: pd.DataFrame) -> list[tuple[str, pd.Series]]:
    """``(mode, indicator)`` of every failure mode present: each outcome but ``engaged`` that occurs,
    then every boolean ``*_exceeded`` column that is true somewhere (data-driven: a new outcome or
    limit column needs no code here)."""
    modes = [(outcome, data["outcome"] == outcome) for outcome in OUTCOME_ORDER
             if outcome != "engaged" and (data["outcome"] == outcome).any()]
    for column in data.columns:
        if column.endswith(EXCEEDED_SUFFIX) and data[column].dtype == bool and data[column].any():
            modes.append((column, data[column]))
    return modes


def mode_by_factor(data: pd.DataFrame, indicator: pd.Series, factors) -> pd.DataFrame:
    """Probability of one failure mode in each round bin of each factor (Wilson 95 % interval)."""
    rows = []
    for factor in factors:
        labels, _ = _bins(data[factor])
        for label, group in indicator.groupby(labels, observed=True):
            k, n = int(group.sum()), len(group)
            low, high = wilson_interval(k, n)
            rows.append({"factor": factor, "bin": label, "runs": n, "mode_count": k, "p_mode": k / n if n else math.nan,
                         "p_mode_low": float(low), "p_mode_high": float(high)})
    return pd.DataFrame(rows, columns=["factor", "bin", "runs", "mode_count", "p_mode", "p_mode_low", "p_mode_high"])

#: What the sensitivities do with a factor of names (docs/sweeps.md, Categorical factors).
NAMED_FACTORS_NOTE = ("A factor of names (a cone material, a friction law) has no order: the rank correlations, "
                      "the regression and RBD-FAST leave it out (a Saltelli design's Sobol' indices keep it); its "
                      "effect is in the table by name (by_named_factor.csv) and the failure by factor.")


def named_factor_table(data: pd.DataFrame, factors) -> pd.DataFrame:
    """Per shift and name of each categorical factor (a cone material, a friction law): the runs, the failure
    probability with its Wilson 95 % interval, and the median engagement time and specific friction work of the
    engaged runs. Names have no order, so this table, not a rank correlation, shows their effect."""
    columns = ["shift", "factor", "value", "runs", "p_failure", "p_failure_low", "p_failure_high",
               *(f"{column}_p50" for column in VALUE_COLUMNS)]
    rows = []
    valid = data[data["outcome"] != ERROR]
    fails = failed(valid)
    for factor in factors:
        if pd.api.types.is_numeric_dtype(data[factor]):
            continue
        for (shift, value), group in valid.groupby(["shift", factor], observed=True, sort=True):
            k, n = int(fails[group.index].sum()), len(group)
            low, high = wilson_interval(k, n)
            row = {"shift": shift, "factor": factor, "value": value, "runs": n, "p_failure": k / n,
                   "p_failure_low": float(low), "p_failure_high": float(high)}
            engaged = group[group["outcome"] == "engaged"]
            for column in VALUE_COLUMNS:
                row[f"{column}_p50"] = float(engaged[column].median()) if len(engaged) else math.nan
            rows.append(row)
    return pd.DataFrame(rows, columns=columns)


def blocking_margin(data: pd.DataFrame) -> pd.Series:
    """T_C/T_I of every run [-]: the cone torque over the index torque; below 1 the ring cannot block (eq 16)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return data["cone_torque_nm"] / data["index_torque_nm"]
