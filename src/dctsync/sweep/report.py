"""The report of a study: outcome probabilities, distributions, sensitivities, plots.

For each shift and temperature bin:

* the probability of each outcome with a Wilson score 95 % interval
  (``outcome_probabilities.csv``; error rows count as the outcome ``error``);
* the 5/50/95 % percentiles of the engagement time and of the friction energy per cone area of the
  engaged runs (``percentiles.csv``) and their histograms (``histograms.png``);
* the sensitivity of the engagement time to each varied factor: Spearman rank correlation and the
  standardised regression coefficient (``sensitivity.csv``, ``sensitivity.png``);
* a failure-probability heat map over temperature and sleeve force (``failure_heatmap.png``;
  over temperature and shift when the force is not varied);
* the failure probability per shift with and without the runs whose drag was computed outside a
  model's validity range (``extrapolated``, see :mod:`dctsync.validity`;
  ``failure_with_and_without_extrapolated.csv``).

A run *fails* when its outcome is not ``engaged`` (the engine's failure mode) or when it engaged
over a thermal limit of its cone material (``thermal_limit_exceeded``, :mod:`dctsync.thermal`):
failure mode ``thermal``. A run that failed otherwise keeps the engine's mode; its thermal flag
still counts in ``thermal_limit_exceeded_count``.

``report.md`` gathers the tables and links the plots.

The statistics are :mod:`dctsync.sweep.statistics`, the sensitivities :mod:`dctsync.sweep.sensitivity`
and the HTML page :mod:`dctsync.sweep.report_html`; this module reads the results, writes every file
and re-exports the names of the first two, as they were here.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from dctsync._files import file_set
from dctsync._units import unit_of
from dctsync.sweep.report_html import MECHANISMS, _html  # noqa: F401  (MECHANISMS re-exported)
from dctsync.sweep.runner import ERROR, chunk_files, read_chunk
from dctsync.sweep.sensitivity import (  # noqa: F401  (re-exported: the sensitivities as they were here)
    GLOBAL_OUTPUTS,
    global_sensitivity,
    rbd_fast_indices,
    sensitivity_table,
)
from dctsync.sweep.statistics import (  # noqa: F401  (re-exported: the statistics as they were here)
    EXCEEDED_SUFFIX,
    OUTCOME_ORDER,
    VALUE_COLUMNS,
    Z95,
    _bins,
    blocking_margin,
    extrapolation_table,
    failed,
    failure_modes,
    mode_by_factor,
    NAMED_FACTORS_NOTE,
    named_factor_table,
    outcome_table,
    percentile_table,
    round_edges,
    wilson_interval,
)
from dctsync.sweep.study import OPERATING_POINTS

FACTOR_COLUMNS = ("temperature_c", "sleeve_force_n", "output_speed_rpm", "dog_alignment")
OPTIONAL_COLUMNS = ("extrapolated", "reason", "cone_torque_nm", "index_torque_nm")


def _load(results_dir: Path):
    """The columns the report needs, chunk by chunk (strings as categoricals); the error messages' counts."""
    manifest = json.loads((results_dir / "manifest.json").read_text())
    factors = list(dict.fromkeys(c for c in manifest["columns"] if c in FACTOR_COLUMNS or c in manifest.get("factors", [])))
    factors = [c for c in factors if not derived_from_a_factor(c, manifest.get("factors", []))]
    columns = ["sample", "shift", "outcome", "error", *factors, *VALUE_COLUMNS]
    # optional columns: older results lack some; a boolean *_exceeded column is a failure mode of its own
    columns += [c for c in manifest["columns"] if c in OPTIONAL_COLUMNS or c.endswith(EXCEEDED_SUFFIX)]
    pieces, errors = [], {}
    for path in chunk_files(results_dir):
        frame = read_chunk(path, columns)
        bad = frame["outcome"] == ERROR
        for message, count in frame.loc[bad, "error"].value_counts().items():
            errors[message] = errors.get(message, 0) + int(count)
        frame = frame.drop(columns="error")
        frame["shift"] = pd.Categorical(frame["shift"], categories=manifest["shifts"])
        frame["outcome"] = pd.Categorical(frame["outcome"], categories=OUTCOME_ORDER)
        pieces.append(frame)
    if not pieces:
        raise ValueError(f"{results_dir}: no finished chunks to report on")
    data = pd.concat(pieces, ignore_index=True).sort_values("sample", kind="stable").reset_index(drop=True)
    if "extrapolated" not in data:  # results written before the validity check
        data["extrapolated"] = False
    data["extrapolated"] = data["extrapolated"].astype(bool)
    if "thermal_limit_exceeded" not in data:  # results written before the thermal check
        data["thermal_limit_exceeded"] = False
    data["thermal_limit_exceeded"] = data["thermal_limit_exceeded"].astype(bool)
    return manifest, factors, data, errors


def derived_from_a_factor(column: str, drawn) -> bool:
    """Whether ``column`` is computed from a drawn factor rather than drawn itself.

    The output speed of a study drawing ``engine_speed_rpm`` or ``vehicle_speed_kmh`` follows from
    it through the gear ratio: listed beside it, the two collinear columns would split one effect
    in the Spearman, SRC and RBD-FAST indices.
    """
    return column == "output_speed_rpm" and any(point in drawn for point in OPERATING_POINTS if point != column)


def _study_of(results_dir: Path):
    """The study as run (its copy in the results folder), or None for results without a readable one."""
    from dctsync.sweep.study import Study, StudyError
    from dctsync._config import read_toml

    try:
        data = read_toml(results_dir / "study.toml", StudyError)
        data["transmission"] = str(results_dir / "transmission.toml")
        return Study.from_dict(data, base_dir=results_dir)
    except (StudyError, OSError, ValueError):
        return None


def _markdown(frame: pd.DataFrame, floats="{:.4g}") -> str:
    if frame.empty:
        return "_(none)_\n"
    header = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    lines = [header, rule]
    for row in frame.itertuples(index=False):
        cells = [("—" if not np.isfinite(v) else floats.format(v)) if isinstance(v, (float, np.floating)) else str(v)
                 for v in row]  # (no NaN for a person: a name with no engaged run has no median)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def report(results_dir, out_dir) -> dict:
    """Write the report of a results directory to ``out_dir``; return the paths written.

    Parameters
    ----------
    results_dir : path
        A directory written by :func:`dctsync.sweep.run` (finished or not: the finished chunks count).
    out_dir : path
        Where to write ``report.html`` (self-contained: figures embedded), ``report.md``, the CSV
        tables and the PNG plots (created). Every file is written beside its name and they are
        renamed into place together at the end (:mod:`dctsync._files`): a report that fails
        (a full disk) leaves the files of an earlier one as they were, and a folder it created is
        removed again.
    """
    results_dir, out_dir = Path(results_dir), Path(out_dir)
    created = not out_dir.exists()
    try:
        with file_set() as files:
            return _report(results_dir, out_dir, files)
    except BaseException:
        if created and out_dir.is_dir() and not any(out_dir.iterdir()):
            out_dir.rmdir()
        raise


def _save_png(files, figure, path: Path, **options) -> None:
    import matplotlib.pyplot as plt

    try:
        with files.writing(path) as temporary:
            figure.savefig(temporary, format="png", dpi=120, **options)
    finally:
        plt.close(figure)


def _report(results_dir: Path, out_dir: Path, files) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dctsync import plots

    out_dir.mkdir(parents=True, exist_ok=True)
    manifest, factors, data, errors = _load(results_dir)
    study = _study_of(results_dir)
    factors = [f for f in factors if data[f].nunique() > 1]
    data["temperature_bin"], _ = _bins(data["temperature_c"])
    by = ["shift", "temperature_bin"]
    written = {}

    outcomes = outcome_table(data, by)
    overall = outcome_table(data, ["shift"])
    percentiles = percentile_table(data, by)
    data["failed"] = failed(data).astype(float)
    sensitivity = pd.concat([sensitivity_table(data, factors), sensitivity_table(data, factors, "failed")], ignore_index=True)
    global_indices, global_method = global_sensitivity(data, study, factors)
    extrapolation = extrapolation_table(data)
    valid_runs = data[data["outcome"] != ERROR]
    by_factor = pd.concat([outcome_table(valid_runs.assign(bin=_bins(valid_runs[f])[0]), ["shift", "bin"]).assign(factor=f)
                           for f in factors], ignore_index=True) if factors else pd.DataFrame()
    named = named_factor_table(data, factors)
    modes = failure_modes(data)
    mode_tables = {mode: mode_by_factor(data, indicator, factors).assign(mode=mode) for mode, indicator in modes}
    if {"cone_torque_nm", "index_torque_nm"} <= set(data.columns):
        data["blocking_margin"] = blocking_margin(data)
    for name, frame in (("outcome_probabilities", outcomes), ("outcome_probabilities_by_shift", overall),
                        ("percentiles", percentiles), ("sensitivity", sensitivity),
                        ("global_sensitivity", global_indices), ("failure_by_factor", by_factor),
                        ("failure_modes_by_factor", pd.concat(list(mode_tables.values()), ignore_index=True)
                         if mode_tables else pd.DataFrame(columns=["mode"])),
                        ("failure_with_and_without_extrapolated", extrapolation),
                        *((("by_named_factor", named),) if not named.empty else ())):
        path = out_dir / f"{name}.csv"
        with files.writing(path) as temporary:
            frame.to_csv(temporary, index=False)
        written[name] = path

    # Failure-probability heat map(s), on bins shared by every shift.
    shifts = [s for s in manifest["shifts"] if (data["shift"] == s).any()]
    valid = data[data["outcome"] != ERROR].copy()
    valid["failed"] = failed(valid).astype(float)
    temperature_ticks = list(data["temperature_bin"].cat.categories)

    def failure_grid(frame, rows, row_categories):
        grid = frame.pivot_table(index=rows, columns="temperature_bin", values="failed", aggfunc="mean",
                                 observed=False, dropna=False)
        return grid.reindex(index=row_categories, columns=data["temperature_bin"].cat.categories).to_numpy(dtype=float)

    colours = plt.get_cmap("magma_r").with_extremes(bad="0.85")  # grey: cells without runs
    if valid["sleeve_force_n"].nunique() > 1:
        valid["force_bin"], force_centres = _bins(valid["sleeve_force_n"])
        force_categories = valid["force_bin"].cat.categories
        columns = min(len(shifts), 4)
        rows = -(-len(shifts) // columns)
        figure, axes = plt.subplots(rows, columns, figsize=(3.4 * columns, 2.9 * rows), squeeze=False,
                                    sharex=True, sharey=True, layout="constrained")
        for ax, shift in zip(axes.flat, shifts):
            grid = failure_grid(valid[valid["shift"] == shift], "force_bin", force_categories)
            image = ax.imshow(grid, origin="lower", aspect="auto", vmin=0.0, vmax=1.0, cmap=colours)
            ax.set_title(f"shift {shift}", fontsize=9)
        for k, ax in enumerate(axes.flat[:len(shifts)]):
            if k + columns >= len(shifts):  # lowest panel of its column
                ax.tick_params(labelbottom=True)
                ax.set_xticks(range(len(temperature_ticks)), temperature_ticks, rotation=60, fontsize=7)
                ax.set_xlabel("oil temperature [°C]", fontsize=8)
        for ax in axes[:, 0]:
            ax.set_yticks(range(len(force_centres)), list(force_categories), fontsize=7)
            ax.set_ylabel("sleeve force [N]", fontsize=8)
        for ax in list(axes.flat)[len(shifts):]:
            ax.set_visible(False)
        figure.colorbar(image, ax=axes, label="failure probability (grey: no runs)")
    else:
        figure, ax = plt.subplots(figsize=(7, 0.45 * len(shifts) + 2), layout="constrained")
        image = ax.imshow(failure_grid(valid, "shift", shifts), aspect="auto", vmin=0.0, vmax=1.0, cmap=colours)
        ax.set_xticks(range(len(temperature_ticks)), temperature_ticks, rotation=45, fontsize=7)
        ax.set_yticks(range(len(shifts)), shifts)
        ax.set_xlabel("oil temperature [°C]")
        ax.set_ylabel("shift")
        figure.colorbar(image, ax=ax, label="failure probability (grey: no runs)")
    figure.suptitle("Probability that the engagement fails (not engaged)")
    written["failure_heatmap"] = out_dir / "failure_heatmap.png"
    _save_png(files, figure, written["failure_heatmap"])

    # Histograms.
    engaged = data[data["outcome"] == "engaged"]
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, column, label in ((axes[0], "engagement_time_s", "engagement time [ms]"),
                              (axes[1], "specific_friction_work_j_mm2", "friction energy per cone area [mJ/mm²]")):
        values = engaged[column].dropna() * 1000.0
        if values.empty:
            continue
        edges = np.histogram_bin_edges(values, bins=40)
        for shift in shifts:
            ax.hist(engaged.loc[engaged["shift"] == shift, column].dropna() * 1000.0, bins=edges, histtype="step", label=shift)
        ax.set_xlabel(label)
        ax.set_ylabel("engaged runs")
    figure.tight_layout()
    plots.place_legend(axes[0], fontsize=7, ncol=2, title="shift")
    written["histograms"] = out_dir / "histograms.png"
    _save_png(files, figure, written["histograms"], bbox_inches="tight")

    # Sensitivity bars.
    figure, ax = plt.subplots(figsize=(8, 4))
    timing = sensitivity[sensitivity["output"] == "engagement_time_s"]
    if not timing.empty:
        pivot = timing.pivot(index="factor", columns="shift", values="spearman")
        width = 0.8 / max(pivot.shape[1], 1)
        for j, shift in enumerate(pivot.columns):
            ax.bar(np.arange(pivot.shape[0]) + j * width - 0.4 + width / 2, pivot[shift], width, label=str(shift))
        ax.set_xticks(range(pivot.shape[0]), pivot.index, rotation=20, fontsize=8)
    ax.axhline(0.0, color="black", linewidth=0.6)
    ax.set_ylabel("Spearman rank correlation\nwith engagement time [-]")
    figure.tight_layout()
    plots.place_legend(ax, fontsize=7, ncol=2, title="shift")
    written["sensitivity_plot"] = out_dir / "sensitivity.png"
    _save_png(files, figure, written["sensitivity_plot"], bbox_inches="tight")

    # Failure probability against each factor, per shift, on round bins.
    if factors:
        columns = min(len(factors), 3)
        rows_count = -(-len(factors) // columns)
        figure, axes = plt.subplots(rows_count, columns, figsize=(3.8 * columns, 3.0 * rows_count), squeeze=False)
        for ax, factor in zip(axes.flat, factors):
            part = by_factor[by_factor["factor"] == factor]
            categories = list(_bins(valid_runs[factor])[0].categories)
            categorical = not pd.api.types.is_numeric_dtype(valid_runs[factor])  # names: no line between them
            for shift in shifts:
                rows = part[part["shift"] == shift].set_index("bin").reindex(categories)
                x = np.arange(len(categories))
                ax.errorbar(x, rows["p_failure"], yerr=[rows["p_failure"] - rows["p_failure_low"],
                                                       rows["p_failure_high"] - rows["p_failure"]],
                            marker="o", ms=3, lw=1, ls="none" if categorical else "-", capsize=2, label=str(shift))
            ax.set_xticks(range(len(categories)), categories, rotation=60, fontsize=6)
            ax.set_xlabel(factor if categorical else f"{factor} [{unit_of(factor) or '-'}]", fontsize=8)
            ax.set_ylabel("failure probability [-]", fontsize=8)
            ax.set_ylim(-0.03, 1.03)
            ax.grid(alpha=0.3)
        for ax in list(axes.flat)[len(factors):]:
            ax.set_visible(False)
        figure.suptitle("Failure probability by factor (Wilson 95 % intervals)", fontsize=10)
        figure.tight_layout()
        handles, labels = axes.flat[0].get_legend_handles_labels()  # beside every panel: covers none
        figure.legend(handles, labels, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7, title="shift")
        written["failure_by_factor_plot"] = out_dir / "failure_by_factor.png"
        _save_png(files, figure, written["failure_by_factor_plot"], bbox_inches="tight")

    # The blocking margin of every run against cone friction (or temperature), coloured by outcome.
    if "blocking_margin" in data and any(mode == "no_blocking" for mode, _ in modes):
        friction = next((f for f in factors if f.endswith("cone_friction")), "temperature_c")
        figure, ax = plt.subplots(figsize=(7, 4))
        shown = data.sample(min(len(data), 20000), random_state=0) if len(data) > 20000 else data
        for outcome in OUTCOME_ORDER:
            part = shown[shown["outcome"] == outcome]
            if len(part):
                # markers of a line, not a scatter: place_legend and the legend checks see every point of it
                ax.plot(part[friction], part["blocking_margin"], ls="none", marker="o", ms=2, alpha=0.5,
                        label=f"{outcome} ({(data['outcome'] == outcome).sum():,})")
        ax.axhline(1.0, color="k", lw=1.0, ls="--")
        ax.set_xlabel(f"{friction} [{unit_of(friction) or '-'}]")
        ax.set_ylabel("blocking margin T_C/T_I [-]\n(below 1 the ring cannot block)")
        ax.grid(alpha=0.3)
        figure.tight_layout()
        plots.place_legend(ax, fontsize=7, markerscale=3)
        written["blocking_margin_plot"] = out_dir / "blocking_margin.png"
        _save_png(files, figure, written["blocking_margin_plot"], bbox_inches="tight")

    # Global sensitivity indices, mean over the cells, per output.
    if not global_indices.empty:
        outputs = [o for o in GLOBAL_OUTPUTS if (global_indices["output"] == o).any()]
        figure, axes = plt.subplots(1, len(outputs), figsize=(5.5 * len(outputs), 3.8), squeeze=False)
        for ax, output in zip(axes.flat, outputs):
            mean = global_indices[global_indices["output"] == output].groupby("factor", sort=False)[
                ["S1", "S1_conf", "ST", "ST_conf"]].mean()
            x = np.arange(len(mean))
            ax.bar(x - 0.2, mean["S1"], 0.4, yerr=mean["S1_conf"], capsize=2, label="first order S1")
            if mean["ST"].notna().any():
                ax.bar(x + 0.2, mean["ST"], 0.4, yerr=mean["ST_conf"], capsize=2, label="total ST")
            ax.set_xticks(x, mean.index, rotation=25, fontsize=7, ha="right")
            ax.set_ylabel("sensitivity index [-]")
            ax.set_title({"failed": "failure indicator", "engagement_time_censored_s":
                          "engagement time (failed runs at the time limit)"}[output], fontsize=9)
            ax.axhline(0.0, color="k", lw=0.5)
            ax.grid(axis="y", alpha=0.3)
        figure.tight_layout()
        for index, ax in enumerate(axes.flat):
            plots.place_legend(ax, fontsize=7, draw=index == 0)
        written["global_sensitivity_plot"] = out_dir / "global_sensitivity.png"
        _save_png(files, figure, written["global_sensitivity_plot"], bbox_inches="tight")

    html_path = out_dir / "report.html"
    files.write_text(html_path, _html(results_dir, manifest, data, factors, shifts, overall, extrapolation, outcomes,
                                      percentiles, sensitivity, global_indices, global_method, modes, mode_tables, errors,
                                      written, study, files, named))
    written["report_html"] = html_path

    # report.md
    n = len(data)
    lines = [
        "# Design study report", "",
        f"Results: `{results_dir}`; {n:,} runs of {manifest['n_runs']:,}"
        f"{'' if n == manifest['n_runs'] else ' (study not finished)'}; shifts {', '.join(shifts)}; "
        f"factors: {', '.join(factors) or 'none varied'}.", "",
        "## Outcome probabilities per shift", "",
        "Probabilities with Wilson 95 % intervals; *failure* is any outcome but `engaged` among the runs "
        "without an error, or an engaged run over a thermal limit of its cone material (mode `thermal`).", "",
        _markdown(overall[["shift", "runs", *(f"p_{outcome}" for outcome in OUTCOME_ORDER if outcome != "engaged"),
                           "p_thermal", "p_failure", "p_failure_low", "p_failure_high"]]),
        "![failure heat map](failure_heatmap.png)", "",
        "## Failure with and without extrapolated runs", "",
        "A run is *extrapolated* when some drag of it was computed outside its model's declared validity "
        "(fluid fit, clutch slip or gap Reynolds number, windage speed, annulus Taylor number; "
        "`dctsync.validity`).", "",
        _markdown(extrapolation[["shift", "runs", "extrapolated_runs", "p_failure_all", "p_failure_within_validity",
                                 "p_failure_within_validity_low", "p_failure_within_validity_high"]]),
        "## Per shift and temperature", "",
        "Full table with every outcome's interval: `outcome_probabilities.csv`.", "",
        _markdown(outcomes[["shift", "temperature_bin", "runs", "p_engaged", "p_failure", "p_failure_low", "p_failure_high"]]),
        "## Engagement time and friction energy (engaged runs)", "",
        _markdown(percentiles[[c for c in percentiles.columns if not c.endswith("_mean")]]) if not percentiles.empty else "_(no engaged runs)_\n",
        "![histograms](histograms.png)", "",
        "## Sensitivity of the engagement time", "",
        "Spearman rank correlation and standardised regression coefficient (SRC) of each varied factor, "
        "engaged runs of each shift.", "",
        _markdown(sensitivity),
        "![sensitivity](sensitivity.png)", "",
    ]
    if not named.empty:
        lines[-3:-3] = [NAMED_FACTORS_NOTE, ""]
        lines += ["## Named factors", "", "Per shift and name: failure probability (Wilson 95 % interval) and the "
                  "medians of the engaged runs (`by_named_factor.csv`).", "", _markdown(named)]
    if errors:
        lines += ["## Error rows", "", f"{sum(errors.values()):,} runs could not be simulated; the most frequent messages:", ""]
        for message, count in sorted(errors.items(), key=lambda item: -item[1])[:10]:
            lines.append(f"- {count:,} × {message}")
        lines.append("")
    written["report"] = out_dir / "report.md"
    files.write_text(written["report"], "\n".join(lines))
    return {key: str(value) for key, value in written.items()}
