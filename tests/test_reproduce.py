"""``dctsync reproduce``: the files it writes, the claims on both model variants, the calibration, the
robustness study, and the paper's qualitative findings on the reference transmission.

The study is run once (quick mode: same code path as the full run, the reduced robustness study)
for the file and comparison checks. The findings are measured directly on
:func:`dctsync.shift.simulate_shift` runs, with time-means over speed matching (phase III) by the
trapezoidal rule on the recorded trace, so that they do not depend on the study's own bookkeeping.
"""

from __future__ import annotations

import base64
import html
import io
import re

import numpy as np
import pandas as pd
import pytest

from dctsync.reflection import COMPONENTS
from dctsync.shift import simulate_shift
from dctsync.studies import calibration, sensitivity
from dctsync.studies.claims import CLAIMS, D40, VERDICTS, Claim, Measure, evaluate
from dctsync.studies.reproduce import comparison, run
from dctsync.transmission import reference_transmission

VARIANTS = ("paper", "corrected")

# The list of figures (paper Figs 3-12), written out here rather than imported.
FIGURE_STEMS = (
    "fig03_sync_time", "fig04_sync_energy", "fig05_assumed_vs_simulated_drag", "fig06_upshift_drag",
    "fig07_downshift_drag", "fig08_downshift_4_3", "fig09_downshift_4_3_drag", "fig10_upshift_3_4",
    "fig11_upshift_3_4_drag", "fig12_temperature",
)
# The paper variant beside the corrected one where the variants differ most, and the robustness figures.
VARIANT_STEMS = ("fig09_downshift_4_3_drag_paper_variant", "fig12_temperature_paper_variant",
                 "robustness_tornado_paper", "robustness_tornado_corrected")
# Beyond the paper: the 4-3 sleeve forces and thermal load (issue 13); two linings in cold oil (issue 24).
BEYOND_STEMS = ("fig13_downshift_4_3_forces", "fig14_linings_4_3_cold_oil")
ALL_STEMS = FIGURE_STEMS + VARIANT_STEMS + BEYOND_STEMS
BEARINGS = ("support_bearings", "idler_bearings", "intershaft_bearings")
ABSOLUTE = ("support_bearings", "idler_bearings", "tooth_friction", "windage", "cone_films")


#: Legend problems of every figure the study wrote, by stem (filled by the ``study`` fixture).
LEGENDS: dict = {}


PROGRESS = io.StringIO()


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    from figure_checks import legend_problems

    from dctsync.studies import reproduce

    out = tmp_path_factory.mktemp("reproduce")
    write = reproduce._FigureWriter.write

    def checked(self, stem, figure, *args, **kwargs):
        LEGENDS[stem] = legend_problems(figure)
        return write(self, stem, figure, *args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(reproduce._FigureWriter, "write", checked)
        reproduction = run(out, reference_transmission(), quick=True, stream=PROGRESS)
    return out, reproduction


def test_progress_to_a_log_is_plain_lines_ending_with_the_summary(study):
    # A stream that is not a terminal (``reproduce ... 2> log``) gets whole lines, no bar fragments, then the summary.
    lines = PROGRESS.getvalue().splitlines()
    assert len(lines) > 10 and all(line.startswith(("reproduce: ", "next: ")) for line in lines)
    assert not re.search("[━╸╺█▏▕\r\x1b]", PROGRESS.getvalue())
    assert any("simulating shifts (paper): 0 of" in line for line in lines)
    assert any(re.search(r"robustness .*\(100 %\)", line) for line in lines)
    assert re.fullmatch(r"reproduce: \d+ simulations \(\d+ engaged.*\), \d+ perturbed transmissions; wrote \d+ files to "
                        r".* in [\d.]+ s", lines[-2])
    assert lines[-1] == f"next: open {study[0] / 'report.html'}"


def test_no_legend_of_any_reproduction_figure_covers_data(study):
    assert set(LEGENDS) == set(ALL_STEMS)
    assert {stem: problems for stem, problems in LEGENDS.items() if problems} == {}


def test_the_report_opens_with_where_it_came_from_then_key_findings_then_figures(study):
    from dctsync._provenance import REFERENCE_FILE, sha256_of

    out, _ = study
    page = (out / "report.html").read_text(encoding="utf-8")
    assert sha256_of(REFERENCE_FILE) in page and "dctsync version" in page and "git commit" in page
    assert re.search(r"\d{4}-\d{2}-\d{2} \d{2}:\d{2} UTC", page)
    assert page.index("Key findings") < page.index("<figure") < page.index('id="transmission"')
    assert "4→3 speed-matching time, corrected variant" in page and "year and DOI" in page


def test_summary_csv_has_one_value_per_quantity_rounded_with_a_sidecar(study):
    import json

    from dctsync._units import unit_of

    out, _ = study
    text = (out / "summary.csv").read_text()
    frame = pd.read_csv(out / "summary.csv")
    assert not [c for c in frame.columns if c.endswith("_ms")]
    assert "mean_drag_nm" in frame and "speed_matching_mean_net_drag_nm" not in frame
    digits = [len(re.sub(r"[^0-9]", "", m.group(1)).lstrip("0")) for m in re.finditer(r"(?<![\w.])(-?\d+\.\d+)(?:e[-+]\d+)?", text)]
    assert max(digits) <= 9  # no 1500.0000000000002
    sidecar = json.loads((out / "summary.csv.json").read_text(encoding="utf-8"))
    assert sidecar["mode"] == "quick" and "accelerate the target gear" in sidecar["sign_convention"]
    for column in frame.columns:
        if pd.api.types.is_numeric_dtype(frame[column]) and frame[column].dtype != bool:
            assert sidecar["columns"][column]["unit"] == unit_of(column) is not None, column


def test_every_numeric_column_of_every_reproduction_file_names_its_unit(study):
    from dctsync._units import unit_of

    out, _ = study
    problems = []
    for path in sorted(out.glob("*.csv")):
        frame = pd.read_csv(path)
        # (a text column with no entries reads back as an all-NaN float column: it holds no number)
        problems += [f"{path.name}: {column}" for column in frame.columns
                     if pd.api.types.is_numeric_dtype(frame[column]) and frame[column].dtype != bool
                     and frame[column].notna().any() and unit_of(column) is None]
    assert not problems


# ----------------------------------------------------------------------------- files


def test_every_listed_file_is_written(study):
    out, _ = study
    expected = [f"{stem}.{suffix}" for stem in ALL_STEMS for suffix in ("png", "csv")]
    expected += ["summary.csv", "sensitivity.csv", "linings_4_3_cold_oil.csv", "comparison.md", "report.html"]
    missing = [name for name in expected if not (out / name).is_file()]
    assert not missing


@pytest.mark.parametrize("stem", ALL_STEMS)
def test_every_png_decodes_and_is_not_blank(study, stem):
    import matplotlib.image

    pixels = matplotlib.image.imread(study[0] / f"{stem}.png")
    assert pixels.ndim == 3 and pixels.shape[0] > 200 and pixels.shape[1] > 400
    assert float(np.std(pixels[..., :3])) > 0.01


def test_report_references_no_external_resource_and_embeds_every_figure(study):
    page = (study[0] / "report.html").read_text(encoding="utf-8")
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", page, flags=re.IGNORECASE)
    assert not re.search(r"<script[^>]*\ssrc\s*=|<link\b|@import|url\(\s*['\"]?https?:", page, flags=re.IGNORECASE)
    images = re.findall(r'<img[^>]*src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(images) == len(ALL_STEMS)
    assert all(base64.b64decode(image)[:8] == b"\x89PNG\r\n\x1a\n" for image in images)


def test_report_lists_the_transmission_parameters_with_provenance(study):
    page = (study[0] / "report.html").read_text(encoding="utf-8")
    transmission = reference_transmission()
    assert html.escape(transmission.provenance["actuator.sleeve_force_n"], quote=True) in page
    assert "actuator.sleeve_force_n" in page and "paper: Table 2" in page


@pytest.mark.parametrize("stem", ALL_STEMS + ("summary", "sensitivity"))
def test_every_csv_parses_with_rows(study, stem):
    frame = pd.read_csv(study[0] / f"{stem}.csv")
    assert len(frame) > 0 and len(frame.columns) >= 3


def test_summary_holds_every_simulated_shift_of_both_variants_with_its_outcome(study):
    summary = pd.read_csv(study[0] / "summary.csv")
    transmission = reference_transmission()
    assert set(summary["model_variant"]) == set(VARIANTS)
    for variant in VARIANTS:
        part = summary[summary["model_variant"] == variant]
        at_40 = part[(part["temperature_c"] == 40.0) & (part["start"] == "free-wheeling")]
        assert sorted(at_40["shift"]) == sorted(transmission.adjacent_shifts())
        assert set(part.loc[part["shift"] == "4-3", "temperature_c"]) == {-20.0, 0.0, 40.0, 60.0}
        assert (part["start"] == "1300 rpm").sum() == 1
    assert summary["outcome"].notna().all()


# ----------------------------------------------------------------------------- claims on both variants


def _table_lines(out):
    """``{row number: cells}`` of the comparison table in comparison.md (split on unescaped pipes)."""
    text = (out / "comparison.md").read_text(encoding="utf-8")
    rows = (re.split(r"(?<!\\)\|", line) for line in text.splitlines() if re.match(r"^\| \d+ \|", line))
    return {int(cells[1]): cells for cells in rows}


def test_the_claims_loop_gives_every_claim_a_verdict_in_each_variant(study):
    rows = study[1].comparison
    # the 33 rows of the single-variant comparison, each now one declared claim
    assert [row["claim"] for row in rows] == [claim.id for claim in CLAIMS]
    assert len({claim.id for claim in CLAIMS}) == len(CLAIMS) == 33
    for row in rows:
        assert set(row["variants"]) == set(VARIANTS)
        assert all(entry["verdict"] in VERDICTS and entry["ours"] for entry in row["variants"].values()), row


def test_a_row_is_marked_changed_exactly_when_its_verdicts_differ(study):
    lines = _table_lines(study[0])
    for row in study[1].comparison:
        differ = row["variants"]["paper"]["verdict"] != row["variants"]["corrected"]["verdict"]
        assert row["changes"] == differ
        assert ("**changes**" in lines[row["id"]][8]) == differ
        assert bool(row["change_reason"]) == differ


def _probe(verdict_by_variant):
    """A claim whose verdict is set per variant (the measure reads which variant it is given)."""
    def measure(evidence):
        return Measure("probe", verdict_by_variant[evidence.transmission.model_variant])
    return Claim("probe", "a probe", "", "–", (D40,), "–", measure)


def test_a_claim_whose_verdict_depends_on_the_variant_is_marked_and_explained(study):
    changed, same = comparison(study[1].evidence, claims=(_probe({"paper": "differs", "corrected": "agrees"}),
                                                          _probe({"paper": "agrees", "corrected": "agrees"})))
    assert changed["changes"] and "paper" in changed["change_reason"] and "corrected" in changed["change_reason"]
    assert not same["changes"] and same["change_reason"] == ""


def test_the_report_leads_with_the_tally_per_variant_and_the_changed_rows(study):
    page = (study[0] / "report.html").read_text(encoding="utf-8")
    finding = page.index('id="finding"')
    # the parameter tables moved to an appendix after the comparison (issue 12 item 7)
    assert finding < page.index('id="figures"') < page.index('id="comparison"') < page.index('id="transmission"')
    lead = page[finding:page.index('id="figures"')]
    assert "<code>paper</code>" in lead and "<code>corrected</code>" in lead
    for row in study[1].comparison:
        assert (html.escape(row["result"], quote=True) in lead) == row["changes"], row["result"]


# ----------------------------------------------------------------------------- calibration


def test_only_the_sleeve_force_is_calibrated_in_the_reference_file():
    provenance = reference_transmission().provenance
    assert [key for key, text in provenance.items() if text.startswith("calibrated")] == ["actuator.sleeve_force_n"]


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_fitted_force_of_each_variant_gives_the_paper_20_ms(study, variant):
    # Paper §3, Fig 8: "a speed matching phase of 20ms" (4-3 at 40 °C). The study re-fits the paper variant at run
    # time and takes the corrected variant's force from the file, which must therefore be current.
    evidence = study[1].evidence[variant]
    assert evidence.transmission.model_variant == variant
    assert evidence.results[D40].metrics["speed_matching_time_s"] == pytest.approx(0.020, rel=0.02)


def test_the_calibrated_row_is_marked_calibrated_in_each_variant(study):
    calibrated = {variant: [row["claim"] for row in study[1].comparison if row["variants"][variant]["verdict"] == "calibrated"]
                  for variant in VARIANTS}
    assert calibrated == {variant: ["speed_matching_40c"] for variant in VARIANTS}


def test_calibrate_fits_each_variant_to_20_ms():
    fitted = calibration.calibrate(reference_transmission())
    assert set(fitted) == set(VARIANTS)
    for variant, values in fitted.items():
        assert values["speed_matching_time_40c_s"] == pytest.approx(0.020, rel=1e-3), variant
        assert 100.0 < values["sleeve_force_n"] < 5000.0


# ----------------------------------------------------------------------------- robustness


def test_the_sensitivity_table_has_the_assumed_factors_and_not_the_fitted_force(study):
    table = study[1].sensitivity
    factors = set(table["factor"])
    assert {"mesh_friction_coefficient", "gear_medium.oil_volume_fraction", "clutches.*.cooling.open_flow_l_min",
            "actuator.sleeve_mass_kg", "concentric_shafts.length_mm"} <= factors
    paths = " ".join(table["paths"].astype(str))
    assert "clutches.odd.clearance_mm" in paths
    assert "actuator.sleeve_force_n" not in paths  # calibrated, not assumed
    assert "reflected_inertia" not in paths and "ratio" not in paths  # the paper's values
    for variant in VARIANTS:
        part = table[table["variant"] == variant]
        assert (part["factor"] == "nominal").sum() == 1
        assert (part.groupby("factor")["change"].nunique().drop("nominal") == 2).all()


@pytest.mark.parametrize("variant", VARIANTS)
def test_a_larger_clutch_clearance_shortens_the_4_3_speed_matching(study, variant):
    # Published trend (Iqbal et al. 2013; spec §8): the open-clutch drag falls as the clearance grows, and in the 4-3
    # downshift that drag opposes the cone, so speed matching is shorter with a larger gap and longer with a smaller
    # one, at 40 °C and, where the gear synchronises at all, at 0 °C.
    table = study[1].sensitivity
    part = table[table["variant"] == variant]
    clearance = part[part["paths"].astype(str).str.contains("clutches.odd.clearance_mm")]
    checked = 0
    for column in ("speed_matching_4_3_40c_s", "speed_matching_4_3_0c_s"):
        nominal = part.loc[part["factor"] == "nominal", column].iloc[0]
        wider = clearance.loc[clearance["change"] == "+20 %", column].iloc[0]
        narrower = clearance.loc[clearance["change"] == "-20 %", column].iloc[0]
        if np.isfinite([nominal, wider, narrower]).all():
            assert wider < nominal < narrower, column
            checked += 1
    assert checked >= 1


def test_a_first_gear_synchroniser_dimension_moves_no_4_3_or_3_4_result():
    # Gear 1's ring play enters only gear 1's engagement: nothing in the 4-3 and 3-4 shifts may move.
    transmission = reference_transmission()
    evidence = sensitivity.evidence_for(transmission)
    nominal = evaluate(sensitivity.tested_claims(), evidence)
    factor = sensitivity.Factor("gears.0.synchroniser.ring_play_mm", ("gears.0.synchroniser.ring_play_mm",), (1.0,))
    table = sensitivity.study(transmission, "corrected", nominal, factor_list=[factor])
    assert (table["status"] == "run").all() and len(table) == 3
    for column, _, _, _ in sensitivity.HEADLINES:
        assert (table[f"delta_{column}"] == 0.0).all(), column
    assert (table["flipped_claims"] == "").all()


def test_fragile_appears_exactly_for_the_claims_that_flip(study):
    table = study[1].sensitivity
    lines = _table_lines(study[0])
    for variant in VARIANTS:
        runs = table[(table["variant"] == variant) & (table["status"] == "run")]
        flipped = {claim for cell in runs["flipped_claims"].fillna("") for claim in str(cell).split(";") if claim}
        for row in study[1].comparison:
            assert bool(row["variants"][variant]["fragile"]) == (row["claim"] in flipped), (variant, row["claim"])
        column = 5 if variant == "paper" else 7  # the verdict cell of the variant
        marked = {row["claim"] for row in study[1].comparison if "fragile" in lines[row["id"]][column]}
        assert marked == flipped


def test_run_refuses_an_existing_file_as_output_folder(tmp_path):
    target = tmp_path / "results"
    target.write_text("not a folder")
    with pytest.raises(ValueError, match="not a folder"):
        run(target, reference_transmission(), quick=True, stream=io.StringIO())


def test_run_refuses_an_unknown_format(tmp_path):
    with pytest.raises(ValueError, match="png, svg, pdf"):
        run(tmp_path / "out", reference_transmission(), fmt="bmp", stream=io.StringIO())


# ----------------------------------------------------------------------------- the paper's findings
#
# With only the sleeve force fitted, the paper's findings are predictions: each holds or not on each variant, and
# the comparison says which. These tests measure each finding directly on simulate_shift runs (each variant's
# transmission with its fitted force) and check that the comparison's verdict is the one the measurement gives;
# the open clutch's dominance and the peak above the mean are asserted outright (they hold on both variants).


def speed_matching_mean(result, column):
    """Time-mean of a trace column over speed matching (trapezoidal rule on the integrator's steps)."""
    rows = result.trace[result.trace["phase"] == "III"]
    t = rows["time_s"].to_numpy()
    return float(np.trapezoid(rows[column].to_numpy(), t) / (t[-1] - t[0]))


@pytest.fixture(scope="module")
def variant_runs(study):
    """``{variant: {shift: ShiftResult}}`` of every adjacent shift at 40 °C, run directly."""
    runs = {}
    for variant in VARIANTS:
        transmission = study[1].evidence[variant].transmission
        runs[variant] = {shift: simulate_shift(transmission, shift, 40.0, 1500.0) for shift in transmission.adjacent_shifts()}
    return runs


def _means(result):
    return {name: abs(speed_matching_mean(result, f"{name}_nm")) for name in COMPONENTS}


def _verdict(study, claim_id, variant):
    return next(row["variants"][variant]["verdict"] for row in study[1].comparison if row["claim"] == claim_id)


def test_open_clutch_is_the_largest_drag_source_in_the_4_3_downshift_where_it_is_flooded(variant_runs):
    # Paper §3 (Fig 9b) and §4: "the multi-plate clutch is the largest source of drag": on the paper's equations with
    # the steady full flow it assumes. With cooling on demand (the corrected variant's reference) the open pack is
    # nearly dry and the claim's verdict follows what the runs give (next test).
    means = _means(variant_runs["paper"]["4-3"])
    assert max(means, key=means.get) == "open_clutch", means


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_largest_source_verdict_is_what_the_4_3_runs_give(study, variant_runs, variant):
    means = _means(variant_runs[variant]["4-3"])
    verdict = _verdict(study, "clutch_largest_source", variant)
    assert (verdict in ("agrees", "partly")) == (max(means, key=means.get) == "open_clutch"), (verdict, means)


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_bearing_verdict_is_what_the_bearing_shares_give(study, variant_runs, variant):
    # Paper Fig 9a: "the bearing load is insignificant" (taken as under 5 %), by all drag and by the absolute drag.
    means = _means(variant_runs[variant]["4-3"])
    share = sum(means[name] for name in BEARINGS) / sum(means.values())
    absolute = sum(means[name] for name in ("support_bearings", "idler_bearings")) / sum(means[name] for name in ABSOLUTE)
    expected = "agrees" if share < 0.05 and absolute < 0.05 else ("partly" if absolute < 0.05 else "differs")
    assert _verdict(study, "bearings_negligible", variant) == expected, (share, absolute)


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_windage_verdict_is_what_the_absolute_ranking_gives(study, variant_runs, variant):
    # Paper Fig 9a: "the most significant of these loads is the windage", tooth friction second.
    means = _means(variant_runs[variant]["4-3"])
    ranking = sorted(ABSOLUTE, key=lambda name: -means[name])
    assert _verdict(study, "windage_first", variant) == ("agrees" if ranking[0] == "windage" else "differs")
    assert _verdict(study, "tooth_friction_second", variant) == ("agrees" if ranking[1] == "tooth_friction" else "differs")


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_temperature_verdicts_are_what_the_runs_give(study, variant_runs, variant):
    # Paper §3, Fig 12: < 40 ms at 40 and 60 °C, almost 70 ms at 0 °C, with "identical simulation parameters" as the
    # 40 °C downshift: every temperature starts from the 40 °C free-wheeling speed.
    transmission = study[1].evidence[variant].transmission
    at_40 = variant_runs[variant]["4-3"]
    start = at_40.metrics["initial_target_speed_rpm"]
    cold = simulate_shift(transmission, "4-3", 0.0, 1500.0, initial_target_speed_rpm=start, record=False)
    warm = simulate_shift(transmission, "4-3", 60.0, 1500.0, initial_target_speed_rpm=start, record=False)
    cold_ms = cold.metrics["engagement_time_s"] * 1e3 if cold.outcome == "engaged" else np.inf
    assert _verdict(study, "cold_engagement", variant) == ("agrees" if abs(cold_ms - 70.0) <= 10.5 else "differs")
    assert _verdict(study, "cold_over_warm", variant) == (
        "agrees" if cold_ms >= 1.5 * at_40.metrics["engagement_time_s"] * 1e3 else "differs")
    not_slower = warm.outcome == "engaged" and warm.metrics["engagement_time_s"] <= 1.001 * at_40.metrics["engagement_time_s"]
    assert _verdict(study, "warm_not_slower", variant) == ("agrees" if not_slower else "differs")


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_lowest_gears_verdict_is_what_the_peaks_give(study, variant_runs, variant):
    # Paper §3, Figs 6-7: the 1<->2 shifts carry the largest reflected drag.
    peaks = {shift: result.metrics["peak_drag_nm"] for shift, result in variant_runs[variant].items()}
    others = max(peak for shift, peak in peaks.items() if shift not in ("1-2", "2-1"))
    both, either = min(peaks["1-2"], peaks["2-1"]) > others, max(peaks["1-2"], peaks["2-1"]) > others
    assert _verdict(study, "lowest_gears_largest", variant) == ("agrees" if both else "partly" if either else "differs")


@pytest.mark.parametrize("variant", VARIANTS)
def test_peak_drag_in_speed_matching_exceeds_its_mean_for_every_synchronising_shift(variant_runs, variant):
    # Paper §4: the classical method (a constant drag) under-estimates the peak drag. A shift that stalls has no
    # speed-matching mean to compare.
    for shift, result in variant_runs[variant].items():
        if not np.isfinite(result.metrics["mean_drag_nm"]):
            continue
        rows = result.trace[result.trace["phase"] == "III"]
        peak = float(rows["net_drag_nm"].abs().max())
        mean = abs(speed_matching_mean(result, "net_drag_nm"))
        assert peak > 1.05 * mean, (shift, peak, mean)
        assert result.metrics["peak_drag_nm"] > abs(result.metrics["mean_drag_nm"]), shift


# ----------------------------------------------------------------------------- command line


def _exit_code(argv):
    from dctsync.cli import main

    with pytest.raises(SystemExit) as done:
        main(argv)
    return done.value.code


def test_cli_reproduce_quick_without_sensitivity_exits_0_and_writes_the_report(tmp_path):
    out = tmp_path / "results"
    assert _exit_code(["reproduce", "--out", str(out), "--quick", "--no-sensitivity"]) == 0
    assert (out / "report.html").is_file() and (out / "fig12_temperature_paper_variant.png").is_file()
    assert not (out / "sensitivity.csv").exists() and not (out / "robustness_tornado_paper.png").exists()


def test_cli_reproduce_rejects_an_unknown_format_with_exit_2(tmp_path):
    assert _exit_code(["reproduce", "--out", str(tmp_path / "results"), "--format", "bmp"]) == 2
    assert not (tmp_path / "results").exists()


def test_no_data_file_of_the_study_carries_a_time_in_ms(study):
    # Unit policy: s for times in data files (fig08's CSV had time_ms beside the trace's time_s).
    for path in sorted(study[0].glob("*.csv")):
        columns = pd.read_csv(path, nrows=0).columns
        assert not [column for column in columns if column.endswith("_ms")], path.name
    assert "time_s" in pd.read_csv(study[0] / "fig08_downshift_4_3.csv", nrows=0).columns
    # the robustness headlines are in s: the nominal 4-3 speed matching at 40 °C is the calibrated 20 ms
    robustness = pd.read_csv(study[0] / "sensitivity.csv")
    for column in ("speed_matching_4_3_40c_s", "delta_speed_matching_4_3_40c_s"):
        assert column in robustness.columns
        assert column in pd.read_csv(study[0] / "robustness_tornado_paper.csv", nrows=0).columns
    nominal = robustness.loc[robustness["factor"] == "nominal", "speed_matching_4_3_40c_s"]
    assert np.allclose(nominal, 0.020, rtol=0.02)


def test_a_transmission_name_is_literal_text_in_the_comparison(study):
    # a name from the user's file must not become markdown or HTML in comparison.md (issue 10)
    from dataclasses import replace

    from dctsync.studies.reproduce import FIGURE_VARIANT, comparison_markdown

    reproduction = study[1]
    evidence = dict(reproduction.evidence)
    renamed = evidence[FIGURE_VARIANT].transmission.with_values({"name": "**my** <b>DCT</b> [x](y)"})
    evidence[FIGURE_VARIANT] = replace(evidence[FIGURE_VARIANT], transmission=renamed)
    text = comparison_markdown(reproduction.comparison, evidence)
    assert r"Transmission: \*\*my\*\* \<b\>DCT\</b\> \[x\]\(y\)." in text
    assert "<b>" not in text


def test_fig12_caption_of_a_stall_at_blocking_quotes_no_speed_matching_and_a_drag_over_the_simulated_range(study):
    # A run that stalls when the ring blocks has no speed matching: the caption must say so instead of "speed
    # matching takes –", and quote the clutch drag only over what was simulated.
    from dctsync.cooling import FIRST_REPRODUCTION_CLUTCHES
    from dctsync.engine.model import REASONS
    from dctsync.shift import simulate_shift
    from dctsync.studies.reproduce import cold_caption

    # the first reproduction's flooded clutch at 0 °C: a stall found when the ring blocks (docs/engine.md)
    stalled = simulate_shift(reference_transmission().with_values(FIRST_REPRODUCTION_CLUTCHES), "4-3", 0.0)
    assert stalled.outcome == "no_synchronisation" and stalled.reason == REASONS[9]
    end_ms = stalled.metrics["end_time_s"] * 1e3
    peak = stalled.trace["open_clutch_nm"].abs().max()
    assert cold_caption(stalled) == (f"at 0 °C the drag stalls the gear when the ring blocks ({end_ms:.1f} ms): no speed "
                                     f"matching; the open-clutch drag peaks at {peak:.1f} N m over the {end_ms:.1f} ms simulated")
    for figure in study[1].figures:
        if figure["stem"].startswith("fig12"):
            assert "–" not in figure["caption"].split("(paper")[0] and "found when" not in figure["caption"]


def test_fig13_shows_the_4_3_sleeve_forces_and_states_its_thermal_load(study):
    from dctsync.shift import simulate_shift

    out, _ = study
    frame = pd.read_csv(out / "fig13_downshift_4_3_forces.csv")
    assert {"time_s", "sleeve_position_mm", "actuator_force_n", "sleeve_contact_force_n"} <= set(frame.columns)
    # through speed matching the sleeve stands on the ring: the contact force is the (constant) actuator force
    in_iii = frame["phase"] == "III"
    assert in_iii.any()
    np.testing.assert_allclose(frame.loc[in_iii, "sleeve_contact_force_n"], frame.loc[in_iii, "actuator_force_n"], rtol=1e-6)
    result = simulate_shift(reference_transmission(), "4-3", 40.0, record=False)
    report = html.unescape((out / "report.html").read_text(encoding="utf-8"))
    assert "Fig 13: the 4→3 downshift at 40 °C, sleeve forces over time and travel" in report
    assert f"synchronising force {result.metrics['synchronising_force_n']:.0f} N" in report
    assert f"thermal margin {result.metrics['thermal_margin']:+.2f}" in report


def test_expected_files_are_the_files_a_reproduction_writes(study):
    # expected_files left Fig 13 out: the list of what reproduce writes must be what it writes.
    from dctsync.studies.reproduce import expected_files

    _, reproduction = study
    assert sorted(expected_files("png")) == sorted(path.name for path in reproduction.files)


def test_the_two_linings_are_the_4_3_of_each_law_computed_in_the_run_and_marked_beyond_the_paper(study):
    out, reproduction = study
    table = pd.read_csv(out / "linings_4_3_cold_oil.csv")
    assert list(zip(table["lining"], table["temperature_c"])) == [
        (lining, temperature) for lining in ("constant (paper)", "brass law", "carbon law") for temperature in (0.0, 40.0)]
    corrected = reproduction.evidence["corrected"].transmission  # its fitted sleeve force
    law = "gears.*.synchroniser.cone_friction_law"
    for row in table.to_dict("records"):
        variant = corrected if row["cone_friction_law"] == "constant" else corrected.with_values(
            {law: "material", "gears.*.synchroniser.cone_material": row["cone_material"]})
        metrics = simulate_shift(variant, "4-3", row["temperature_c"], 1500.0, record=False).metrics
        for name in ("initial_target_speed_rpm", "speed_matching_time_s", "engagement_time_s", "cone_friction_work_j"):
            assert row[name] == pytest.approx(metrics[name], rel=1e-8), name  # 9 significant digits in the file
    constant = table[table["cone_friction_law"] == "constant"]
    assert (constant["lowest_friction"] == 0.1).all() and (constant["highest_friction"] == 0.1).all()
    at = table.set_index(["lining", "temperature_c"])
    for temperature in (0.0, 40.0):
        # the carbon law grips more than brass's over the whole speed matching (docs/cone-friction.md): it is faster
        assert at.loc[("carbon law", temperature), "lowest_friction"] > at.loc[("brass law", temperature), "lowest_friction"]
        assert at.loc[("carbon law", temperature), "speed_matching_time_s"] < at.loc[("brass law", temperature), "speed_matching_time_s"]
    page = html.unescape((out / "report.html").read_text(encoding="utf-8"))
    assert "Beyond the paper: the cold-oil engagement of two linings" in page
    assert "Fig 14 (beyond the paper)" in page
    carbon, brass = at.loc[("carbon law", 0.0), "speed_matching_time_s"], at.loc[("brass law", 0.0), "speed_matching_time_s"]
    assert f"At 0 °C carbon synchronises in {carbon * 1e3:.2f} ms against brass's {brass * 1e3:.2f} ms" in page
