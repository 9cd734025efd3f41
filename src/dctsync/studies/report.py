"""The offline HTML report of ``dctsync reproduce``: one self-contained page.

Everything the page shows is inside it: the figures are PNG data URIs, the style sheet is inline,
and there is no script, font or image fetched from anywhere, so a colleague can open it from a
mail attachment or a USB stick. Sections: a header saying where the page came from (date, dctsync
version, git commit, SHA-256 of every input file), the key findings computed from the results (the
4→3 speed matching at each temperature, the classical estimate's error, the claims tally), the
finding per variant (the tally and the results whose verdict changes between them), the figures
with captions that say what to look for, the three-column comparison with the paper, the
robustness table, the classical-versus-simulated table of each variant, and an appendix: the
transmission used (every parameter with its provenance) and every simulation.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

from dctsync import _files
from dctsync._text import NOT_APPLICABLE

STYLE = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 62em;
       color: #222; line-height: 1.45; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 2em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.6em 0 1.2em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; vertical-align: top; text-align: left; }
th { background: #f2f2f2; } td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #333; margin-top: 0.4em; } figcaption b { color: #000; }
.verdict-agrees { background: #e5f5e0; } .verdict-partly { background: #fff7d6; } .verdict-differs { background: #fde0dd; }
.verdict-calibrated { background: #deebf7; } .verdict-context { background: #f4f4f4; }
tr.changed td:first-child { border-left: 4px solid #7b3294; }
.provenance-paper { color: #1a6e1a; } .provenance-calibrated { color: #08519c; font-weight: bold; }
.provenance-assumed { color: #7a4b00; } .meta { color: #555; font-size: 0.9em; }
details summary { cursor: pointer; font-weight: bold; margin: 0.6em 0; }
nav a { margin-right: 1em; }
"""


def png_data_uri(png: bytes) -> str:
    """``data:image/png;base64,...`` for embedding a PNG in the page."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _text(value) -> str:
    return html.escape(str(value), quote=True)


def _value(value) -> str:
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "–"
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        return ", ".join(_value(item) for item in value)
    return str(value)


def _provenance_class(text: str) -> str:
    head = text.split(":", 1)[0].strip().lower()
    return f"provenance-{head}" if head in ("paper", "assumed", "calibrated") else ""


def _leaves(data, prefix=""):
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _leaves(value, f"{prefix}{key}.")
    elif isinstance(data, list) and data and isinstance(data[0], dict):
        for index, value in enumerate(data):
            yield from _leaves(value, f"{prefix}{index}.")
    else:
        yield prefix[:-1], data


def transmission_tables(transmission) -> dict:
    """Rows of the transmission's parameter tables: ``general``, ``gears`` (wide) and ``bearings``.

    Every row carries the field path and its provenance string (``paper: ...``, ``assumed: ...``,
    ``calibrated: ...``), taken from the transmission's ``provenance`` table.
    """
    data = transmission.to_dict()
    provenance = dict(data.pop("provenance", {}) or {})
    gears = data.pop("gears", [])
    bearings = data.pop("bearings", [])
    general = [(path, _value(value), transmission.provenance_of(path)) for path, value in _leaves(data)
               if path not in ("name", "description")]
    gear_rows = []
    if gears:
        for path, _ in _leaves(gears[0]):
            values = []
            sources = []
            for index, gear in enumerate(gears):
                node = gear
                for key in path.split("."):
                    node = node.get(key) if isinstance(node, dict) else None
                values.append(_value(node))
                source = transmission.provenance_of(f"gears.{index}.{path}")
                if source and source not in sources:
                    sources.append(source)
            gear_rows.append((path, values, " / ".join(sources)))
    bearing_rows = []
    for index, bearing in enumerate(bearings):
        fields = {key: _value(value) for key, value in bearing.items()}
        sources = [transmission.provenance_of(f"bearings.{index}")]
        sources += [provenance[key] for key in provenance if key.startswith(f"bearings.{index}.")]
        bearing_rows.append((fields, " / ".join(source for source in sources if source)))
    return {"general": general, "gears": gear_rows, "gear_numbers": [gear.get("number") for gear in gears],
            "bearings": bearing_rows}


def _provenance_cell(text: str) -> str:
    return f'<td class="{_provenance_class(text)}">{_text(text) if text else "–"}</td>'


def _transmission_section(transmission, transmission_path) -> str:
    tables = transmission_tables(transmission)
    source = "the bundled reference transmission" if transmission_path is None else f"file {transmission_path}"
    provenance = transmission.provenance or {}
    counts = {kind: sum(1 for text in provenance.values() if text.lower().startswith(kind)) for kind in ("paper", "assumed", "calibrated")}
    parts = [
        '<h2 id="transmission">The transmission used</h2>',
        f"<p><b>{_text(transmission.name)}</b> ({_text(source)}). {_text(transmission.description)}</p>",
        f'<p class="meta">Provenance entries: {counts["paper"]} from the paper, {counts["assumed"]} assumed within '
        f'published ranges, {counts["calibrated"]} calibrated (see the comparison below for which results they were '
        "calibrated against).</p>",
        "<h3>General</h3><table><tr><th>parameter</th><th>value</th><th>provenance</th></tr>",
    ]
    for path, value, text in tables["general"]:
        parts.append(f"<tr><td><code>{_text(path)}</code></td><td class=\"num\">{_text(value)}</td>{_provenance_cell(text)}</tr>")
    parts.append("</table>")
    if tables["gears"]:
        header = "".join(f"<th>gear {_text(number)}</th>" for number in tables["gear_numbers"])
        parts.append(f"<h3>Gears and synchronisers</h3><table><tr><th>parameter (<code>gears.N.</code>)</th>{header}<th>provenance</th></tr>")
        for path, values, text in tables["gears"]:
            cells = "".join(f'<td class="num">{_text(value)}</td>' for value in values)
            parts.append(f"<tr><td><code>{_text(path)}</code></td>{cells}{_provenance_cell(text)}</tr>")
        parts.append("</table>")
    if tables["bearings"]:
        keys = []
        for fields, _ in tables["bearings"]:
            keys += [key for key in fields if key not in keys]
        header = "".join(f"<th>{_text(key)}</th>" for key in keys)
        parts.append(f"<h3>Bearings</h3><table><tr>{header}<th>provenance</th></tr>")
        for fields, text in tables["bearings"]:
            cells = "".join(f"<td>{_text(fields.get(key, '–'))}</td>" for key in keys)
            parts.append(f"<tr>{cells}{_provenance_cell(text)}</tr>")
        parts.append("</table>")
    return "\n".join(parts)


def provenance_section(info: dict) -> str:
    """The header table of a report: date, version, commit and each input's SHA-256 (see :func:`dctsync._provenance.provenance`)."""
    rows = [("date", info["date_utc"]), ("dctsync version", info["dctsync_version"]), ("git commit", info["git_commit"])]
    parts = ['<table class="meta"><tr><th colspan="2">this report</th></tr>']
    parts += [f"<tr><td>{_text(label)}</td><td><code>{_text(value)}</code></td></tr>" for label, value in rows]
    parts += [f"<tr><td>input: {_text(label)}</td><td><code>{_text(path)}</code><br>SHA-256 <code>{_text(digest)}</code></td></tr>"
              for label, path, digest in info["inputs"]]
    parts.append("</table>")
    return "\n".join(parts)


def key_findings(evidence, rows) -> list[str]:
    """The report's key findings, each a sentence computed from the results (no number is written by hand)."""
    from dctsync.studies.comparison import FIGURE_VARIANT, TEMPERATURES_C, VARIANTS, tally_text
    from dctsync.studies.evidence import DOWNSHIFT, STUDY_TEMPERATURE_C, case_key

    findings = []
    for variant in VARIANTS:
        ev = evidence[variant]
        times = []
        for temperature in TEMPERATURES_C:
            result = ev.results[case_key(DOWNSHIFT, temperature)]
            value = result.metrics["speed_matching_time_s"]
            matching = (f"{value * 1e3:.1f} ms" if math.isfinite(value)
                        else f"{NOT_APPLICABLE} ({result.why_undefined('speed_matching_time_s')})")
            times.append(f"{temperature:g} °C".replace("-", "−") + f" {matching} ({result.outcome})")
        findings.append(f"4→3 speed-matching time, {variant} variant (sleeve force {ev.transmission.actuator.sleeve_force_n:.1f} N, "
                        f"fitted to 20 ms at {STUDY_TEMPERATURE_C:g} °C): " + "; ".join(times) + ".")
    classical = evidence[FIGURE_VARIANT].classical
    ratio = classical["classical_design_time_ratio"].dropna()
    if len(ratio):
        findings.append(f"The classical estimate with the 2 N m design drag gives {ratio.min():.2f}–{ratio.max():.2f} × the "
                        f"simulated speed-matching time over the {len(ratio)} adjacent shifts at 40 °C ({FIGURE_VARIANT} variant).")
    peak = classical.loc[classical["peak_drag_nm"].idxmax()] if classical["peak_drag_nm"].notna().any() else None
    if peak is not None:
        findings.append(f"The largest drag during speed matching at 40 °C: {peak['shift'].replace('-', '→')}, peak "
                        f"{peak['peak_drag_nm']:.2f} N m against the 2 N m design assumption ({FIGURE_VARIANT} variant).")
    for variant in VARIANTS:
        findings.append(f"The paper's claims on the {variant} variant: {tally_text(rows, variant)}.")
    return findings


def _key_findings_section(evidence, rows) -> str:
    return ('<h2 id="key-findings">Key findings</h2><ul>'
            + "".join(f"<li>{_text(line)}</li>" for line in key_findings(evidence, rows)) + "</ul>")


def _figures_section(figures) -> str:
    parts = ['<h2 id="figures">Figures</h2>']
    for figure in figures:
        parts.append(
            f'<figure id="{_text(figure["stem"])}"><img alt="{_text(figure["title"])}" src="{png_data_uri(figure["png"])}">'
            f'<figcaption><b>{_text(figure["title"])}.</b> {_text(figure["caption"])} '
            f'<span class="meta">(files: {_text(figure["stem"])}.{_text(figure["fmt"])} and {_text(figure["stem"])}.csv)</span>'
            "</figcaption></figure>")
    return "\n".join(parts)


def _comparison_section(rows, sensitivity_note: str) -> str:
    from dctsync.studies.comparison import VARIANTS, ours_text, reason_text, verdict_label

    parts = ['<h2 id="comparison">The paper\'s results beside ours, both variants</h2>',
             "<p>Verdicts: <i>agrees</i>, <i>partly</i>, <i>differs</i>; <i>calibrated</i> marks the result the sleeve "
             "force was fitted to (its provenance reads <code>calibrated: ...</code>), which is therefore not a prediction; "
             "<i>context</i> rows report what the paper states without a result to reproduce; <i>fragile</i> marks a "
             "verdict that flips under ±20 % of one assumed parameter. <b>changes</b> marks a row whose verdict differs "
             f"between the variants. {_text(sensitivity_note)}</p>",
             "<table><tr><th>#</th><th>result</th><th>paper</th>"
             + "".join(f"<th><code>{_text(v)}</code> variant</th><th>verdict</th>" for v in VARIANTS)
             + "<th>changes</th><th>reason where they differ</th></tr>"]
    for row in rows:
        cells = [f"<td>{_text(row['id'])}</td><td>{_text(row['result'])}</td><td>{_text(row['paper'])}</td>"]
        for variant in VARIANTS:
            entry = row["variants"][variant]
            cells.append(f'<td>{_text(ours_text(entry))}</td><td class="verdict-{_text(entry["verdict"])}">{_text(verdict_label(entry))}</td>')
        cells.append(f"<td>{'<b>changes</b>' if row['changes'] else ''}</td><td>{_text(reason_text(row))}</td>")
        parts.append(f'<tr{" class=changed" if row["changes"] else ""}>' + "".join(cells) + "</tr>")
    parts.append("</table>")
    return "\n".join(parts)


TALLY_COLUMNS = ("agrees", "partly", "differs", "calibrated", "context", "fragile", "extrapolated")


def _finding_section(rows, evidence) -> str:
    """The report's lead: the tally per variant and the rows whose verdict changes between them."""
    from dctsync.studies.comparison import VARIANTS, tally
    from dctsync.studies.evidence import D0, engagement_ms

    changed = [row for row in rows if row["changes"]]
    parts = ['<h2 id="finding">The finding: the paper\'s conclusions on its own equations and on the corrected physics</h2>',
             "<p>Every result of the paper is measured twice: on the <code>paper</code> variant (the drag equations as "
             "printed, which the paper evidently computed with) and on the <code>corrected</code> variant (every erratum "
             "fixed). Only the sleeve force is fitted, for each variant, to the 20 ms speed matching of the 4→3 downshift "
             "at 40 °C; everything else is a prediction.</p>",
             "<table><tr><th>variant</th><th>sleeve force [N]</th><th>4→3 engagement at 0 °C (paper ≈ 70 ms)</th>"
             + "".join(f"<th>{verdict}</th>" for verdict in TALLY_COLUMNS)
             + "</tr>"]
    for variant in VARIANTS:
        ev = evidence[variant]
        counts = tally(rows, variant)
        cold = engagement_ms(ev.results[D0])
        cold_text = f"{cold:.1f} ms" if math.isfinite(cold) else f"not engaged ({ev.results[D0].outcome})"
        parts.append(f"<tr><td><code>{_text(variant)}</code></td><td class=\"num\">{ev.transmission.actuator.sleeve_force_n:.1f}</td>"
                     f"<td class=\"num\">{_text(cold_text)}</td>"
                     + "".join(f'<td class="num">{counts[verdict]}</td>'
                               for verdict in TALLY_COLUMNS) + "</tr>")
    parts.append("</table>")
    if changed:
        parts.append(f"<p><b>{len(changed)} result(s) change verdict between the variants:</b></p><table><tr><th>#</th>"
                     "<th>result</th><th>paper</th>" + "".join(f"<th><code>{_text(v)}</code></th>" for v in VARIANTS)
                     + "<th>why</th></tr>")
        for row in changed:
            cells = "".join(f"<td>{_text(row['variants'][v]['ours'])} (<b>{_text(row['variants'][v]['verdict'])}</b>)</td>"
                            for v in VARIANTS)
            parts.append(f"<tr><td>{_text(row['id'])}</td><td>{_text(row['result'])}</td><td>{_text(row['paper'])}</td>"
                         f"{cells}<td>{_text(row['change_reason'])}</td></tr>")
        parts.append("</table>")
    else:
        parts.append("<p>No result changes verdict between the variants.</p>")
    return "\n".join(parts)


def _robustness_section(table, sensitivity_note: str) -> str:
    """Per variant: every factor that moves a headline by 1 % or more or changes the ranking; the rest named."""
    from dctsync.studies import sensitivity
    from dctsync.studies.comparison import VARIANTS

    parts = ['<h2 id="robustness">Robustness: ±20 % of every assumed parameter</h2>', f"<p>{_text(sensitivity_note)} "
             "Times in ms; <i>not reached</i> where the shift no longer gets there. All rows are in "
             "sensitivity.csv.</p>"]
    if table is None:
        return "\n".join(parts)
    headline_columns = [(column, label) for column, label, _, _ in sensitivity.HEADLINES]
    for variant in VARIANTS:
        part = table[table["variant"] == variant]
        nominal = part[part["factor"] == "nominal"].iloc[0]
        shown, quiet = sensitivity.split_by_effect(part)
        parts.append(f"<h3><code>{_text(variant)}</code> variant</h3><table><tr><th>factor</th><th>change</th><th>value</th>"
                     + "".join(f"<th>{_text(label)}</th>" for _, label in headline_columns)
                     + "<th>largest absolute drag</th><th>clutch leads relative</th><th>flipped claims</th></tr>")

        def cells(row):
            return "".join(_time_cell(row[column]) for column, _ in headline_columns)

        parts.append(f"<tr><td><b>nominal</b></td><td>0 %</td><td>–</td>{cells(nominal)}<td>{_text(nominal['largest_absolute'])}</td>"
                     f"<td>{_text(nominal['clutch_leads_relative'])}</td><td></td></tr>")
        for group in shown:
            for _, row in group.iterrows():
                if row["status"] != "run":
                    parts.append(f"<tr><td><code>{_text(row['factor'])}</code></td><td>{_text(row['change'])}</td>"
                                 f"<td class=\"num\">{_text(row['value'])}</td><td colspan=\"{len(headline_columns) + 3}\">"
                                 f"{_text(row['status'])}</td></tr>")
                    continue
                parts.append(f"<tr><td><code>{_text(row['factor'])}</code></td><td>{_text(row['change'])}</td>"
                             f"<td class=\"num\">{_text(row['value'])}</td>{cells(row)}<td>{_text(row['largest_absolute'])}</td>"
                             f"<td>{_text(row['clutch_leads_relative'])}</td><td>{_text(row['flipped_claims'] or '')}</td></tr>")
        parts.append("</table>")
        if quiet:
            parts.append(f"<p class=\"meta\">{len(quiet)} factors moved no headline by 1 % or more and changed no ranking "
                         "or verdict: " + ", ".join(f"<code>{_text(name)}</code>" for name in quiet) + ".</p>")
    return "\n".join(parts)


def _time_cell(value) -> str:
    """A headline time [s], shown in ms; a shift that never got there reads 'not reached'."""
    return f'<td class="num">{value * 1e3:.1f}</td>' if math.isfinite(value) else '<td class="num">not reached</td>'


def _frame_table(frame, columns) -> str:
    from dctsync.studies.comparison import shown

    parts = ["<table><tr>" + "".join(f"<th>{_text(label)}</th>" for label, _, _ in columns) + "</tr>"]
    for _, row in frame.iterrows():
        cells = []
        for _, column, form in columns:
            value = row[column]
            if isinstance(value, float):
                cells.append(f'<td class="num">{_text(shown(row, column, form))}</td>')
            else:
                cells.append(f"<td>{_text(value)}</td>")
        parts.append("<tr>" + "".join(cells) + "</tr>")
    parts.append("</table>")
    return "\n".join(parts)


CLASSICAL_COLUMNS = (
    ("shift", "shift", ""), ("kind", "kind", ""),
    ("slip to remove, gear − sleeve [rpm]", "speed_matching_slip_rpm", "+.0f"),
    ("simulated time [ms]", "simulated_time_ms", ".2f"),
    ("classical 2 N m time [ms]", "classical_design_time_ms", ".2f"),
    ("time ratio [-]", "classical_design_time_ratio", ".3f"),
    ("classical mean-drag time [ms]", "classical_mean_drag_time_ms", ".2f"),
    ("simulated energy [J]", "simulated_energy_j", ".3f"),
    ("classical 2 N m energy [J]", "classical_design_energy_j", ".3f"),
    ("energy ratio [-]", "classical_design_energy_ratio", ".3f"),
    ("classical mean-drag energy [J]", "classical_mean_drag_energy_j", ".3f"),
    ("mean-drag energy ratio [-]", "classical_mean_drag_energy_ratio", ".3f"),
    ("mean drag, + resists [N m]", "mean_opposing_nm", ".3f"),
    ("peak |drag| [N m]", "peak_drag_nm", ".3f"),
)

SUMMARY_COLUMNS = (
    ("variant", "model_variant", ""), ("case", "case", ""), ("shift", "shift", ""), ("T [°C]", "temperature_c", ".0f"),
    ("start [rpm]", "initial_target_speed_rpm", ".0f"), ("outcome", "outcome", ""),
    ("speed matching [ms]", "speed_matching_time_ms", ".2f"), ("engaged at [ms]", "engagement_time_ms", ".2f"),
    ("extrapolated", "extrapolation_reasons", ""),
    ("cone energy [J]", "cone_friction_work_j", ".3f"), ("mean drag, + accelerates the gear [N m]", "mean_drag_nm", "+.3f"),
    ("peak |drag| [N m]", "peak_drag_nm", ".3f"), ("max |slip| after unblocking [rpm]", "max_slip_after_unblocking_rpm", ".1f"),
    ("flash rise [K]", "flash_temperature_rise_k", ".2f"), ("thermal margin [-]", "thermal_margin", "+.2f"),
)


LININGS_COLUMNS = (
    ("lining", "lining", ""), ("T [°C]", "temperature_c", ".0f"), ("start [rpm]", "initial_target_speed_rpm", ".0f"),
    ("outcome", "outcome", ""), ("speed matching [ms]", "speed_matching_time_ms", ".2f"),
    ("engaged at [ms]", "engagement_time_ms", ".2f"), ("lowest μ [-]", "lowest_friction", ".4f"),
    ("highest μ [-]", "highest_friction", ".4f"), ("cone energy [J]", "cone_friction_work_j", ".3f"),
    ("specific friction work [mJ/mm²]", "specific_friction_work_mj_mm2", ".3f"),
)


def _linings_section(table) -> str:
    """Beyond the paper: the 4→3 of two linings on their material laws beside the constant law, 0 and 40 °C."""
    from dctsync.studies import linings

    return "\n".join([
        '<h2 id="linings">Beyond the paper: the cold-oil engagement of two linings</h2>',
        "<p>Not in the paper, which gives every ring a constant cone friction of 0.1. The 4→3 downshift of the "
        "corrected variant (its fitted sleeve force) at 0 and 40 °C with every ring on the brass and the carbon "
        "material law (docs/cone-friction.md: μ over sliding speed, oil temperature and contact pressure; the laws' "
        "parameters are assumed, not measured), each from the free-wheeling speed of its own oil temperature, beside "
        f"the constant law. μ: the lowest and highest dynamic cone friction over speed matching. Fig 14 shows the "
        f"runs; {_text(linings.TABLE_FILE)} holds the table.</p>",
        f"<p>{_text(linings.finding(table))}</p>",
        _frame_table(linings.in_ms(table), LININGS_COLUMNS)])


def write_report(path, *, evidence, transmission_path, figures, comparison, summary, notes=(), sensitivity=None,
                 sensitivity_note="", info=None, files=None, linings=None) -> Path:
    """Write the self-contained HTML page to ``path`` and return it.

    Parameters
    ----------
    evidence : dict
        ``{variant: Evidence}`` (:mod:`dctsync.studies.claims`): each variant's transmission,
        simulations and classical table (see :data:`CLASSICAL_COLUMNS`).
    transmission_path : path or None
        Where the transmission came from (None: the bundled reference).
    figures : list of dict
        ``stem``, ``title``, ``caption``, ``fmt`` and ``png`` (bytes of a PNG rendering).
    comparison : list of dict
        The rows of :func:`dctsync.studies.reproduce.comparison`.
    summary : pandas.DataFrame
        Every simulated shift of both variants (see :data:`SUMMARY_COLUMNS`).
    notes : iterable of str
        Lines printed under the title (settings, run time, version).
    sensitivity : pandas.DataFrame, optional
        The robustness table (:func:`dctsync.studies.sensitivity.study` of each variant).
    sensitivity_note : str
        What the robustness study covered.
    info : dict, optional
        The header (:func:`dctsync._provenance.provenance`); default: now, with the transmission
        file as the input.
    files : dctsync._files.FileSet, optional
        The set the page joins (renamed into place with the other files); by default it is written at
        once, whole or not at all.
    linings : pandas.DataFrame, optional
        The two linings in cold oil (:func:`dctsync.studies.linings.linings_table`), beyond the paper; no
        section without it.
    """
    from dctsync._provenance import PAPER_CITATION, provenance
    from dctsync.studies.comparison import FIGURE_VARIANT

    info = info or provenance([("transmission", transmission_path)])
    transmission = evidence[FIGURE_VARIANT].transmission
    body = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>dctsync: reproduction of Walker &amp; Zhang, drag affecting synchronisers in a DCT</title>",
        f"<style>{STYLE}</style></head><body>",
        "<h1>Drag affecting synchronisers in a dual clutch transmission: the paper's study reproduced</h1>",
        f'<p class="meta">Generated by <code>dctsync reproduce</code>. Paper: {_text(PAPER_CITATION)}. '
        "Sign convention throughout: a positive drag accelerates the target gear.</p>",
        provenance_section(info),
    ]
    for note in notes:
        body.append(f'<p class="meta">{_text(note)}</p>')
    body.append('<nav><a href="#key-findings">key findings</a><a href="#finding">per variant</a><a href="#figures">figures</a>'
                '<a href="#comparison">comparison</a><a href="#robustness">robustness</a>'
                '<a href="#classical">classical vs simulated</a>'
                + ('<a href="#linings">two linings</a>' if linings is not None else "")
                + '<a href="#transmission">appendix: transmission</a>'
                '<a href="#summary">appendix: all simulations</a></nav>')
    body.append(_key_findings_section(evidence, comparison))
    body.append(_finding_section(comparison, evidence))
    body.append(_figures_section(figures))
    body.append(_comparison_section(comparison, sensitivity_note))
    body.append(_robustness_section(sensitivity, sensitivity_note))
    body.append('<h2 id="classical">Classical (Socin &amp; Walters) against simulated, every adjacent shift at 40 °C</h2>')
    body.append("<p>Ratios are classical over simulated. The classical time with the simulated mean drag equals the "
                "simulated time by construction (the mean drag is the drag impulse over the speed-matching time); "
                "its energy does not, because the drag varies during speed matching.</p>")
    for variant, ev in evidence.items():
        body.append(f"<h3><code>{_text(variant)}</code> variant</h3>")
        body.append(_frame_table(ev.classical, CLASSICAL_COLUMNS))
    if linings is not None:
        body.append(_linings_section(linings))
    body.append('<h2 id="appendix">Appendix</h2>')
    body.append(_transmission_section(transmission, transmission_path).replace("<h2 ", "<h3 ", 1).replace("</h2>", "</h3>", 1))
    for variant, ev in evidence.items():
        if ev.transmission is not transmission:
            body.append(f'<p class="meta"><code>{_text(variant)}</code> variant: sleeve force '
                        f'{ev.transmission.actuator.sleeve_force_n:.2f} N ({_text(ev.transmission.provenance_of("actuator.sleeve_force_n"))}); '
                        "every other value as above.</p>")
    body.append('<h3 id="summary">Every simulated shift</h3>')
    body.append("<details><summary>show the table (all metrics are in summary.csv)</summary>")
    body.append(_frame_table(summary, SUMMARY_COLUMNS))
    body.append("</details>")
    body.append("</body></html>")
    path = Path(path)
    if files is None:
        _files.write_text(path, "\n".join(body))
    else:
        files.write_text(path, "\n".join(body))
    return path
