"""The sweep report's self-contained HTML page: findings, failure by factor, one section per failure mode.

:func:`dctsync.sweep.report.report` hands it the tables it computed and the figures it wrote, which the
page embeds as data URIs (read before they are renamed into place); the text of each failure mode says
what it is physically (:data:`MECHANISMS`), how often and where it occurs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from dctsync.sweep.chunk import ERROR
from dctsync.sweep.statistics import NAMED_FACTORS_NOTE, OUTCOME_ORDER, failed, wilson_interval

#: What each failing outcome means physically (docs/engine.md); an outcome or ``*_exceeded`` column
#: not listed is reported with its recorded reasons only.
MECHANISMS = {
    "no_blocking": ("The blocking chamfer cannot hold the ring: the index torque T_I exceeds the cone torque T_C "
                    "(paper eq 16), so the sleeve passes an unsynchronised ring. The blocking margin T_C/T_I must exceed "
                    "1; T_C = n μ F R / sin ψ grows with the cone friction μ while T_I depends on the chamfer only, so a "
                    "low cone friction (warm, thin oil films; worn cones) removes the margin."),
    "block_out": ("The ring cannot unblock: at synchronism the drag defeats the index torque, or it reverses the ring "
                  "during unblocking, and the sleeve stays blocked."),
    "clash": "The dog teeth meet with a slip above the clash threshold (the gear lost synchronism before the teeth met).",
    "no_synchronisation": ("Speed matching stalled: the drag outweighs the cone torque so the speeds cannot match "
                           "(cold oil in the open clutch, a small sleeve force)."),
    "timeout": "The engagement did not finish within the time limit, though the speeds were still converging.",
    "did_not_finish": "The integration could not continue (a non-finite parameter, torque or state).",
    ERROR: "The run could not be simulated: the transmission refused the sampled values (messages below).",
}


def _table_html(frame: pd.DataFrame, floats: str = "{:.3g}") -> str:
    from dctsync.studies.report import _text

    if frame.empty:
        return "<p><i>(none)</i></p>"
    head = "".join(f"<th>{_text(column)}</th>" for column in frame.columns)
    body = []
    for row in frame.itertuples(index=False):
        cells = []
        for value in row:
            if isinstance(value, (float, np.floating)):
                cells.append(f'<td class="num">{"—" if not np.isfinite(value) else floats.format(value)}</td>')
            else:
                cells.append(f"<td>{_text(value)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>" + "".join(body) + "</table>"


def _figure_html(files, written: dict, key: str, caption: str) -> str:
    from dctsync.studies.report import _text, png_data_uri

    if key not in written:
        return ""
    png = files.pending(written[key]).read_bytes()  # not yet renamed into place
    return (f'<figure><img alt="{_text(caption)}" src="{png_data_uri(png)}"><figcaption>{_text(caption)} '
            f'<span class="meta">({_text(Path(written[key]).name)})</span></figcaption></figure>')


def _mode_text(mode: str, indicator: pd.Series, data: pd.DataFrame, table: pd.DataFrame, factors) -> list[str]:
    """Paragraphs of one failure mode's section: what it is, how often, where, and (no_blocking) the margin."""
    count = int(indicator.sum())
    low, high = wilson_interval(count, len(data))
    lines = [f"{count:,} of {len(data):,} runs ({count / len(data):.1%}, 95 % interval {float(low):.1%}–{float(high):.1%})."]
    if mode in MECHANISMS:
        lines.append("Mechanism: " + MECHANISMS[mode])
    if "reason" in data and mode in data["outcome"].cat.categories:
        reasons = data.loc[indicator, "reason"].value_counts().head(3)
        if len(reasons):
            lines.append("Recorded reasons: " + "; ".join(f"{reason} ({n:,})" for reason, n in reasons.items()) + ".")
    for factor in factors:
        part = table[(table["factor"] == factor) & (table["runs"] > 0)]
        if len(part) and part["p_mode"].max() > 0:
            worst = part.loc[part["p_mode"].idxmax()]
            lines.append(f"Most frequent at {factor} in {worst['bin']}: {worst['p_mode']:.1%} of {int(worst['runs']):,} runs.")
    if mode == "no_blocking" and "blocking_margin" in data:
        margin = data["blocking_margin"]
        failing = margin[indicator]
        below = int((failing < 1.0).sum())
        lines.append(f"Blocking margin T_C/T_I: {below:,} of {len(failing):,} no-blocking runs have T_C/T_I < 1 "
                     f"(median {failing.median():.3f}); the runs that block have a median of {margin[~indicator].median():.3f}.")
        friction = next((f for f in factors if f.endswith("cone_friction")), None)
        if friction is not None and below:
            lines.append(f"The no-blocking runs have {friction} up to {data.loc[indicator, friction].max():.3f} "
                         f"(the others from {data.loc[~indicator, friction].min():.3f}).")
    return lines


def _html(results_dir, manifest, data, factors, shifts, overall, extrapolation, outcomes, percentiles, sensitivity,
          global_indices, global_method, modes, mode_tables, errors, written, study, files, named=None) -> str:
    """The self-contained sweep report: provenance header, findings, failure by factor, one section per failure mode, sensitivities."""
    from dctsync._provenance import provenance
    from dctsync.studies.report import STYLE, _text, provenance_section

    inputs = [(name, results_dir / name) for name in ("study.toml", "transmission.toml", "manifest.json")
              if (results_dir / name).is_file()]
    valid = data[data["outcome"] != ERROR]
    failures = int(failed(valid).sum())
    design = (f"Saltelli design for Sobol' indices, N = {study.sampling.n}, {study.samples_per_cell:,} runs per cell"
              if study is not None and study.sampling.method == "sobol" else "independent random draws")
    findings = [f"{len(data):,} runs of {manifest['n_runs']:,}{'' if len(data) == manifest['n_runs'] else ' (study not finished)'}; "
                f"shifts {', '.join(shifts)}; factors varied: {', '.join(factors) or 'none'}; sampling: {design}.",
                f"{failures:,} of {len(valid):,} runs without an error failed: not engaged, or engaged over a thermal limit ({failures / max(len(valid), 1):.1%})."]
    for mode, indicator in modes:
        findings.append(f"{mode}: {int(indicator.sum()):,} runs ({indicator.mean():.1%}).")
    failing = sensitivity[sensitivity["output"] == "failed"]
    if len(failing):
        top = failing.loc[failing["spearman"].abs().idxmax()]
        findings.append(f"The failure indicator follows {top['factor']} most closely (Spearman {top['spearman']:+.2f}, shift {top['shift']}).")
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>dctsync design study: {_text(manifest.get('name') or results_dir.name)}</title>",
             f"<style>{STYLE}</style></head><body>",
             f"<h1>Design study report: {_text(study.name if study is not None and study.name else results_dir.name)}</h1>",
             f'<p class="meta">Generated by <code>dctsync sweep-report</code> from <code>{_text(results_dir)}</code>. '
             "Failure: any outcome but engaged, among the runs without an error. Probabilities with Wilson 95 % intervals.</p>",
             provenance_section(provenance(inputs)),
             '<h2 id="findings">Key findings</h2><ul>' + "".join(f"<li>{_text(line)}</li>" for line in findings) + "</ul>",
             '<h2 id="outcomes">Outcome probabilities per shift</h2>',
             _table_html(overall[["shift", "runs", *(f"p_{o}" for o in OUTCOME_ORDER if o != "engaged"), "p_failure",
                                  "p_failure_low", "p_failure_high"]]),
             _figure_html(files, written, "failure_heatmap", "Probability that the engagement fails, by shift, temperature bin "
                          "(and sleeve-force bin where the force varies); grey: no runs."),
             '<h2 id="by-factor">Failure probability by each factor</h2>',
             "<p>Round bins of each varied factor (a factor with few values: each value); the full table is "
             "failure_by_factor.csv.</p>",
             _figure_html(files, written, "failure_by_factor_plot", "Failure probability against each factor, per shift.")]
    if named is not None and not named.empty:
        parts += ["<p>Per shift and name of each factor of names: failure probability and the medians of the engaged "
                  "runs (by_named_factor.csv). " + _text(NAMED_FACTORS_NOTE) + "</p>", _table_html(named)]
    parts.append('<h2 id="modes">Failure modes</h2>')
    if not modes:
        parts.append("<p>No run failed.</p>")
    for mode, indicator in modes:
        parts.append(f"<h3>{_text(mode)}</h3>" + "".join(f"<p>{_text(line)}</p>" for line in
                                                           _mode_text(mode, indicator, data, mode_tables[mode], factors)))
        if mode == "no_blocking":
            parts.append(_figure_html(files, written, "blocking_margin_plot", "Blocking margin T_C/T_I of every run (a sample of "
                                      "20,000 where there are more) against the cone friction; below the dashed line the "
                                      "ring cannot block."))
    parts += ['<h2 id="extrapolated">Failure with and without extrapolated runs</h2>',
              _table_html(extrapolation[["shift", "runs", "extrapolated_runs", "p_failure_all", "p_failure_within_validity",
                                         "p_failure_within_validity_low", "p_failure_within_validity_high"]]),
              '<h2 id="sensitivity">Sensitivities</h2>',
              f"<p>Global: {_text(global_method)}; indices of the failure indicator (1 failed, 0 engaged) and of the "
              "engagement time with a failed run counted at the time limit, with 95 % confidence half-widths "
              "(global_sensitivity.csv, every cell).</p>",
              _figure_html(files, written, "global_sensitivity_plot", "Global sensitivity indices, mean over the cells."),
              "<p>Rank correlations (Spearman) and standardised regression coefficients of the engagement time "
              "(engaged runs) and of the failure indicator (every run without an error):</p>",
              _table_html(sensitivity),
              _figure_html(files, written, "sensitivity_plot", "Spearman rank correlation of each factor with the engagement time."),
              '<h2 id="times">Engagement time and friction energy (engaged runs)</h2>',
              _table_html(percentiles[[c for c in percentiles.columns if not c.endswith("_mean")]]) if not percentiles.empty
              else "<p><i>(no engaged runs)</i></p>",
              _figure_html(files, written, "histograms", "Engagement time and friction energy per cone area of the engaged runs."),
              '<h2 id="appendix">Appendix: per shift and temperature bin</h2>',
              _table_html(outcomes[["shift", "temperature_bin", "runs", "p_engaged", "p_failure", "p_failure_low",
                                    "p_failure_high"]])]
    if errors:
        parts.append("<h2>Error rows</h2><ul>" + "".join(f"<li>{count:,} × {_text(message)}</li>" for message, count in
                                                         sorted(errors.items(), key=lambda item: -item[1])[:10]) + "</ul>")
    parts.append("</body></html>")
    return "\n".join(part for part in parts if part)
