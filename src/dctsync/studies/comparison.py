"""The comparison of the paper's claims with both model variants: its rows, their words, comparison.md.

What :mod:`dctsync.studies.reproduce` computes and :mod:`dctsync.studies.report` shows both read from here:
the variants and temperatures of the study, the claims measured per variant (:func:`comparison`), their
tallies and the texts of a row (:func:`ours_text`, :func:`verdict_label`, :func:`reason_text`), and the
markdown file (:func:`comparison_markdown`).
"""

from __future__ import annotations

import math

from dctsync._text import markdown_escape
from dctsync.shift import NOT_APPLICABLE, phase_reached, undefined_reason
from dctsync.studies import calibration, sensitivity
from dctsync.studies.claims import CLAIMS, VERDICTS, variant_change_explanation, verdict_of
from dctsync.studies.evidence import Evidence, is_calibrated
from dctsync.transmission import Transmission

TEMPERATURES_C = (-20.0, 0.0, 40.0, 60.0)
VARIANTS = calibration.VARIANTS
#: The variant of the paper's figures 3-12 (and of Fig 13, beyond the paper); the other gets Figs 9 and 12 beside them.
FIGURE_VARIANT = "corrected"
OTHER_VARIANT = "paper"

#: Parameters that may be calibrated against one of the paper's results, and that result (for the
#: comparison: a result whose parameter's provenance reads ``calibrated: ...`` is not a prediction).
CALIBRATION_TARGETS = {
    calibration.FORCE_FIELD: "the 4→3 speed-matching time at 40 °C (20 ms), fitted with the sleeve force for each variant",
}


def calibration_targets(transmission: Transmission) -> list[str]:
    """The paper's results this transmission was calibrated against (see :data:`CALIBRATION_TARGETS`)."""
    return [target for path, target in CALIBRATION_TARGETS.items() if is_calibrated(transmission, path)]


def shown(row, column: str, form: str) -> str:
    """``row[column]`` for people: formatted, or "— (reason)" where it does not apply (data files keep NaN).

    ``row`` is a row of the summary or the classical table (it carries ``outcome``,
    ``final_phase`` and ``speed_matching_time_s``).
    """
    value = row[column]
    if math.isfinite(value) and phase_reached(column, row["final_phase"]):
        return format(value, form)
    reason = undefined_reason(column, row["outcome"], row["final_phase"], row["speed_matching_time_s"])
    return f"{NOT_APPLICABLE} ({reason})"


def comparison(evidence: dict, fragile: dict | None = None, claims=CLAIMS) -> list[dict]:
    """Every claim measured on every variant: the rows of comparison.md and the report.

    Parameters
    ----------
    evidence : dict
        ``{variant: Evidence}``.
    fragile : dict, optional
        ``{variant: {claim id: [flipping factor changes]}}`` from the robustness study, and
        ``{variant: None}`` where it was not run.
    claims : sequence of Claim
        The claims to measure (default every claim of the paper).

    Returns
    -------
    list of dict
        ``id`` (row number), ``claim``, ``result``, ``paper``, ``rule``, ``variants`` (``{variant:
        {"ours", "difference", "verdict", "reason", "fragile", "extrapolated"}}``; ``fragile`` is the
        list of factor changes flipping it, empty when robust, None when not tested; ``extrapolated``
        the reasons any simulation it reads left a model's validity range), ``changes`` (whether
        the verdict differs between the variants) and ``change_reason``.
    """
    tested = {claim.id for claim in sensitivity.tested_claims()}
    rows = []
    for number, claim in enumerate(claims, 1):
        per_variant = {}
        for variant, ev in evidence.items():
            measure = verdict_of(claim, ev)
            flips = None
            if fragile is not None and fragile.get(variant) is not None and claim.id in tested \
                    and measure.verdict not in ("calibrated", "context"):
                flips = fragile[variant].get(claim.id, [])
            per_variant[variant] = {"ours": measure.ours, "difference": measure.difference, "verdict": measure.verdict,
                                    "reason": measure.reason, "fragile": flips,
                                    "extrapolated": extrapolation_reasons(ev, claim.cases(ev))}
        changes = len({entry["verdict"] for entry in per_variant.values()}) > 1
        rows.append({"id": number, "claim": claim.id, "result": claim.title, "paper": claim.paper, "rule": claim.rule,
                     "variants": per_variant, "changes": changes,
                     "change_reason": variant_change_explanation(claim, evidence) if changes else ""})
    return rows


def extrapolation_reasons(evidence: Evidence, keys) -> list[str]:
    """Why any of the simulations ``keys`` was computed outside a model's validity range (deduplicated)."""
    reasons = []
    for key in keys:
        reasons += [reason for reason in evidence.results[key].extrapolation_reasons if reason not in reasons]
    return reasons


def tally(rows, variant: str) -> dict:
    """Verdict counts of one variant (and how many rows are fragile)."""
    counts = {verdict: sum(1 for row in rows if row["variants"][variant]["verdict"] == verdict) for verdict in VERDICTS}
    counts["fragile"] = sum(1 for row in rows if row["variants"][variant]["fragile"])
    counts["extrapolated"] = sum(1 for row in rows if row["variants"][variant]["extrapolated"])
    return counts


def tally_text(rows, variant: str) -> str:
    counts = tally(rows, variant)
    return ", ".join(f"{counts[verdict]} {verdict}" for verdict in VERDICTS) + \
        f" (of which {counts['fragile']} fragile, {counts['extrapolated']} extrapolated)"


def ours_text(entry: dict) -> str:
    """Our value, its difference from the paper's where there is one, and a mark if extrapolated."""
    return (entry["ours"] + (f"; {entry['difference']}" if entry["difference"] not in ("", "–") else "")
            + (" [extrapolated]" if entry["extrapolated"] else ""))


def verdict_label(entry: dict) -> str:
    """``agrees`` or ``agrees, fragile``."""
    return entry["verdict"] + (", fragile" if entry["fragile"] else "")


def reason_text(row: dict) -> str:
    """The reasons of both variants, the change between them, and what flips a fragile verdict."""
    parts = []
    reasons = {variant: entry["reason"] for variant, entry in row["variants"].items() if entry["reason"]}
    if len(set(reasons.values())) == 1 and len(reasons) == len(row["variants"]):
        parts.append(next(iter(reasons.values())))
    else:
        parts += [f"{variant}: {reason}" for variant, reason in reasons.items()]
    if row["changes"]:
        parts.append("verdict changes between the variants: " + row["change_reason"])
    for variant, entry in row["variants"].items():
        if entry["fragile"]:
            parts.append(f"fragile in the {variant} variant: flips under " + ", ".join(entry["fragile"]))
    extrapolated = {variant: "; ".join(entry["extrapolated"]) for variant, entry in row["variants"].items()
                    if entry["extrapolated"]}
    if len(set(extrapolated.values())) == 1 and len(extrapolated) == len(row["variants"]):
        parts.append("extrapolated: " + next(iter(extrapolated.values())))
    else:
        parts += [f"extrapolated in the {variant} variant: {text}" for variant, text in extrapolated.items()]
    return "; ".join(part for part in parts if part)


def _md_cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def robustness_markdown(robustness, shown: int = 12) -> list[str]:
    """The robustness table of each variant as markdown lines: the factors that matter most, the rest named."""
    if robustness is None:
        return []
    columns = [(column, label) for column, label, _, _ in sensitivity.HEADLINES]
    lines = ["", "## Robustness: ±20 % of each assumed parameter", "",
             "Headline times in ms ('not reached' where the shift no longer gets there); the factors that move a headline "
             f"by 1 % or more, change the ranking, flip a claim or were refused, largest effect first (at most {shown}); "
             "every row is in sensitivity.csv."]
    for variant in VARIANTS:
        part = robustness[robustness["variant"] == variant]
        groups, quiet = sensitivity.split_by_effect(part)
        nominal = part[part["factor"] == "nominal"].iloc[0]
        lines += ["", f"### `{variant}` variant", "",
                  "| factor | change | value | " + " | ".join(label for _, label in columns)
                  + " | largest absolute | clutch leads relative | flipped claims |",
                  "|---" * (len(columns) + 6) + "|"]

        def time(value):
            return f"{value * 1e3:.1f}" if math.isfinite(value) else "not reached"  # s in the table, ms here

        lines.append("| nominal | 0 % | – | " + " | ".join(time(nominal[c]) for c, _ in columns)
                     + f" | {nominal['largest_absolute']} | {nominal['clutch_leads_relative']} | |")
        for group in groups[:shown]:
            for _, row in group.iterrows():
                if row["status"] != "run":
                    lines.append(f"| `{row['factor']}` | {row['change']} | {row['value']} | "
                                 + _md_cell(row["status"]) + " |" * (len(columns) + 3))
                    continue
                lines.append(f"| `{row['factor']}` | {row['change']} | {row['value']} | "
                             + " | ".join(time(row[c]) for c, _ in columns)
                             + f" | {row['largest_absolute']} | {row['clutch_leads_relative']} | "
                             + (str(row["flipped_claims"]).replace(";", ", ") if row["flipped_claims"] else "") + " |")
        rest = [str(group["factor"].iloc[0]) for group in groups[shown:]]
        if rest:
            lines += ["", f"Further factors that matter, smaller: {', '.join(f'`{name}`' for name in rest)}."]
        if quiet:
            lines += ["", f"Factors that moved nothing by 1 %: {', '.join(f'`{name}`' for name in quiet)}."]
    return lines


def comparison_markdown(rows, evidence: dict, notes=(), sensitivity_note: str = "", robustness=None) -> str:
    """comparison.md: the three-column comparison (paper, ``paper`` variant, ``corrected`` variant) and the classical tables."""
    first = evidence[FIGURE_VARIANT].transmission
    lines = ["# The paper's results beside ours", "",
             f"Transmission: {markdown_escape(first.name)}. Sleeve 1500 rpm; shifts at 40 °C unless stated; each target gear "
             "starts from its free-wheeling speed unless stated (the temperature study starts every temperature from the 40 °C "
             "free-wheeling speed: the paper uses 'identical simulation parameters'). Sign convention of the traces: positive drag "
             "accelerates the target gear; 'resists' and 'aids' refer to synchronisation.", "",
             "Two model variants (docs/models.md): `paper`, the drag equations as printed; `corrected`, the physics with every "
             "erratum fixed. Each has its own fitted sleeve force: "
             + "; ".join(f"{variant} {ev.transmission.actuator.sleeve_force_n:.1f} N" for variant, ev in evidence.items()) + ".", ""]
    lines += [f"{note}" for note in notes]
    targets = calibration_targets(first)
    lines += ["", f"**Calibration targets (not predictions):** the rows marked `calibrated`, {len(targets)} result(s) the "
              "transmission was calibrated against (its provenance says `calibrated: ...`; see docs/reproduction.md):", ""]
    lines += [f"* {target}" for target in targets] or ["* none"]
    lines += ["", "Every other row is a prediction. A row marked **changes** has a different verdict in the two variants; "
              "`fragile` marks a verdict that flips under ±20 % of one assumed parameter (robustness study); "
              "[extrapolated] marks a value computed outside a model's validity range (the reason is in the last column). "
              + sensitivity_note, "",
              "**Tally:** " + "; ".join(f"`{variant}` variant: {tally_text(rows, variant)}" for variant in evidence), "",
              "| # | result | paper | `paper` variant | verdict | `corrected` variant | verdict | changes | reason where they differ |",
              "|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        cells = [row["id"], row["result"], row["paper"]]
        for variant in VARIANTS:
            entry = row["variants"][variant]
            verdict = verdict_label(entry)
            cells += [ours_text(entry), f"**{verdict}**" if entry["verdict"] == "calibrated" else verdict]
        cells += ["**changes**" if row["changes"] else "", reason_text(row)]
        lines.append("| " + " | ".join(_md_cell(cell) for cell in cells) + " |")
    lines += robustness_markdown(robustness)
    for variant, ev in evidence.items():
        lines += ["", f"## Classical (Socin & Walters) against simulated, 40 °C, `{variant}` variant", "",
                  "The classical time with the simulated mean drag equals the simulated time by construction (the mean drag "
                  "is the drag impulse divided by the speed-matching time), so only its energy is a test.", "",
                  "| shift | slip [rpm] | simulated [ms] | classical 2 N m [ms] | ratio [-] | simulated [J] | classical 2 N m [J] | "
                  "ratio [-] | classical mean drag [J] | ratio [-] | mean drag, + resists [N m] | peak \\|drag\\| [N m] |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for _, r in ev.classical.iterrows():
            cells = [shown(r, column, form) for column, form in (
                ("speed_matching_slip_rpm", ".0f"), ("simulated_time_ms", ".2f"), ("classical_design_time_ms", ".2f"),
                ("classical_design_time_ratio", ".3f"), ("simulated_energy_j", ".3f"), ("classical_design_energy_j", ".3f"),
                ("classical_design_energy_ratio", ".3f"), ("classical_mean_drag_energy_j", ".3f"),
                ("classical_mean_drag_energy_ratio", ".3f"), ("mean_opposing_nm", ".3f"), ("peak_drag_nm", ".3f"))]
            lines.append(f"| {r['shift'].replace('-', '→')} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
