"""The paper's whole study in one call, on both model variants: figures, CSVs, the comparison, robustness, a report.

``dctsync reproduce --out DIR`` calls :func:`run`. For each model variant (``paper``: the equations
as printed; ``corrected``: the physics, docs/models.md) it takes the transmission (the bundled
reference by default) with the sleeve force that variant calls for
(:func:`dctsync.studies.calibration.for_variant`) and simulates:

* every upshift and downshift between adjacent gears at 40 °C, sleeve at 1500 rpm, each target
  gear starting from its free-wheeling speed (paper Figs 3–7);
* the 4→3 downshift at −20, 0 and 60 °C beside the 40 °C one (Fig 12, plus a cold start);
* the 3→4 upshift from the paper's printed 1300 rpm start as well as from the free-wheeling speed
  (Figs 10–11 use the free-wheeling start; the 1300 rpm run is reported in the comparison).

It then measures every claim of :mod:`dctsync.studies.claims` on each variant, runs the robustness
study of :mod:`dctsync.studies.sensitivity` for each (unless ``sensitivity=False``) and writes into
``DIR``: ``fig03_sync_time`` ... ``fig12_temperature`` of the ``corrected`` variant, the paper
variant's ``fig09_downshift_4_3_drag_paper_variant`` and ``fig12_temperature_paper_variant``, a
tornado figure per variant (``robustness_tornado_<variant>``), each figure in ``fmt`` with a CSV of
the same stem holding the plotted data, ``summary.csv`` (every simulation of both variants),
``sensitivity.csv`` (the robustness table), ``comparison.md`` (each claim: the paper, the ``paper``
variant and the ``corrected`` variant, with a verdict each) and ``report.html`` (one self-contained
page: see :mod:`dctsync.studies.report`).

The temperature study (Fig 12) starts every temperature from the 40 °C free-wheeling speed: the
paper uses "identical simulation parameters" as for the 40 °C downshift.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from dctsync import _compiling
from dctsync._files import FileSet, file_set
from dctsync._text import command
from dctsync.cooling import FIRST_REPRODUCTION_CLUTCHES
from dctsync.shift import DESIGN_DRAG
from dctsync.studies import calibration, linings, sensitivity
from dctsync.studies.claims import CLAIMS, verdict_of
from dctsync.studies.comparison import (  # noqa: F401  (re-exported: the comparison's names as they were here)
    CALIBRATION_TARGETS,
    FIGURE_VARIANT,
    OTHER_VARIANT,
    TEMPERATURES_C,
    VARIANTS,
    calibration_targets,
    comparison,
    comparison_markdown,
    extrapolation_reasons,
    ours_text,
    reason_text,
    robustness_markdown,
    shown,
    tally,
    tally_text,
    verdict_label,
)
from dctsync.studies.evidence import (
    DOWNSHIFT,
    PAPER_UPSHIFT_START_RPM,
    STUDY_TEMPERATURE_C,
    UPSHIFT,
    Case,
    Evidence,
    case_key,
    component_means,
    kind_of,
    opposing,
    run_cases,
)
from dctsync.studies.figures import (  # noqa: F401  (re-exported: the figures' names as they were here)
    BEYOND_STEMS,
    DRAG_COLUMNS,
    FIGURE_STEMS,
    FORCE_COLUMNS,
    OTHER_VARIANT_STEMS,
    TORNADO_STEMS,
    VARIANT_SUFFIX,
    _fig09,
    _fig12,
    _fig14,
    _figures,
    _FigureWriter,
    _tornado_figures,
    _variant_note,
    cold_caption,
    in_seconds,
    plots_module,
    progress_curve,
)
from dctsync.transmission import Transmission

FORMATS = ("png", "svg", "pdf")
SLEEVE_SPEED_RPM = 1500.0
FULL_POINTS, QUICK_POINTS = 240, 40
FULL_DPI, QUICK_DPI = 150, 80

OTHER_FILES = ("summary.csv", "summary.csv.json", linings.TABLE_FILE, "comparison.md", "report.html")
#: Significant digits of summary.csv: the integrator's relative tolerance is 1e-9
#: (:data:`dctsync.shift.RTOL`), so a tenth digit is noise (1500.0000000000002 is 1500).
SUMMARY_DIGITS = 9
#: Columns of the in-memory summary that summary.csv leaves out: the time-mean of the net drag over
#: the samples duplicates ``mean_drag_nm``, the defined mean (drag impulse over the speed-matching
#: time, which the classical estimate uses) and differs from it by the trapezoidal rule's error.
SUMMARY_DROPPED = ("speed_matching_mean_net_drag_nm",)
#: What each summary.csv column means where its name does not say it all; the sidecar carries it.
SUMMARY_NOTES = {
    "mean_drag_nm": "drag impulse over speed matching divided by its time; positive accelerates the target gear",
    "peak_drag_nm": "largest |drag| during speed matching (unsigned)",
    "speed_matching_slip_rpm": "target-gear speed minus sleeve speed at the start of speed matching; positive: the cone brakes the gear",
    "drag_work_sleeve_frame_j": "work of the drag in the sleeve's frame, the integral of slip times drag; positive adds to the slip energy the cone must remove (the drag resists synchronisation)",
    "max_slip_after_unblocking_rpm": "largest |target-gear minus sleeve speed| after unblocking (unsigned); 0 where phase V was never reached (see final_phase)",
    "slip_at_dog_contact_rpm": "target-gear minus sleeve speed; 0 where phase V was never reached",
    "slip_at_lock_rpm": "target-gear minus sleeve speed; 0 where phase VI was never reached",
}
SIGN_CONVENTION = ("Torques at the synchroniser (every *_nm drag column but peak_drag_nm, a magnitude) are positive when "
                   "they accelerate the target gear; slips are target-gear speed minus sleeve speed (but "
                   "max_slip_after_unblocking_rpm, a magnitude). NaN: the metric does not apply to that run "
                   "(for instance no speed matching in a timeout).")
#: The marker file of a reproduction folder: the mode it was run in, so that a quick run does not
#: silently replace full results.
MARKER = "summary.csv.json"


def output_problem(out, quick: bool, force: bool) -> str | None:
    """Why ``out`` may not receive a reproduction (one line after ``out = '...':``), None when it may.

    The overwrite policy of every command that writes a folder: a new or empty folder, or
    ``force``. A quick run into a folder of full results is named as such.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        return "exists and is not a folder; give a folder (it is created if missing)"
    if force or not out.is_dir() or not any(out.iterdir()):
        return None
    try:
        mode = json.loads((out / MARKER).read_text(encoding="utf-8")).get("mode")
    except (OSError, ValueError, AttributeError):
        mode = None
    if quick and mode == "full":
        return ("holds the full results of a reproduction; a --quick run would replace them: "
                "choose another folder (or --force to replace them)")
    return "is not empty; choose a new or empty folder (or --force to overwrite it)"


def write_summary(summary: pd.DataFrame, path: Path, mode: str, files: FileSet | None = None) -> list[Path]:
    """summary.csv (times in s, one value per quantity, :data:`SUMMARY_DIGITS` significant digits)
    and its sidecar ``summary.csv.json``: per column its unit and meaning, the sign convention, the mode.

    Written into ``files`` (renamed into place with the rest of the reproduction), or at once, both
    files or neither (:mod:`dctsync._files`).
    """
    from dctsync import __version__
    from dctsync._units import unit_of

    if files is None:
        with file_set() as files:
            return write_summary(summary, path, mode, files)
    frame = in_seconds(summary).drop(columns=[c for c in SUMMARY_DROPPED if c in summary.columns])
    with files.writing(path) as temporary:
        frame.to_csv(temporary, index=False, float_format=f"%.{SUMMARY_DIGITS}g")
    columns = {column: {"unit": unit_of(column) if pd.api.types.is_numeric_dtype(frame[column]) and
                        frame[column].dtype != bool else None, **({"note": SUMMARY_NOTES[column]} if column in SUMMARY_NOTES else {})}
               for column in frame.columns}
    sidecar = path.with_name(path.name + ".json")
    files.write_text(sidecar, json.dumps({"file": path.name, "mode": mode, "dctsync_version": __version__,
                                          "sign_convention": SIGN_CONVENTION, "significant_digits": SUMMARY_DIGITS,
                                          "columns": columns}, indent=2, ensure_ascii=False) + "\n")
    return [path, sidecar]


def expected_files(fmt: str = "png", with_sensitivity: bool = True) -> list[str]:
    """Names of every file :func:`run` writes for format ``fmt``."""
    names = []
    for stem in FIGURE_STEMS + BEYOND_STEMS + OTHER_VARIANT_STEMS + (TORNADO_STEMS if with_sensitivity else ()):
        names += [f"{stem}.{fmt}", f"{stem}.csv"]
    return names + list(OTHER_FILES) + (["sensitivity.csv"] if with_sensitivity else [])


@dataclass
class Reproduction:
    """What :func:`run` produced: the files, every simulation and the tables behind them, per variant."""

    out: Path
    files: list[Path]
    #: ``{variant: Evidence}``: the variant's transmission, its simulations and classical table.
    evidence: dict
    summary: pd.DataFrame
    comparison: list
    #: Wall time of the run [s], without the engine's compiling when numba's cache was cold.
    elapsed_s: float
    #: The robustness table of both variants (None when not run).
    sensitivity: pd.DataFrame | None = None
    figures: list = field(default_factory=list)


# ----------------------------------------------------------------------------- the study


def study_cases(transmission: Transmission) -> list[Case]:
    """Every simulation of the study, in the order they run."""
    def at_40(shift):
        return Case(case_key(shift, STUDY_TEMPERATURE_C), shift, STUDY_TEMPERATURE_C, None, f"{shift.replace('-', '→')} at 40 °C")

    cases = [at_40(shift) for shift in transmission.adjacent_shifts()]
    for shift in (DOWNSHIFT, UPSHIFT):
        if case_key(shift, STUDY_TEMPERATURE_C) not in {case.key for case in cases}:
            cases.append(at_40(shift))
    # Fig 12: "identical simulation parameters are used as for the previous 4 to 3 downshift", so every
    # temperature starts from the 40 °C free-wheeling speed (as the calibration does).
    for temperature in TEMPERATURES_C:
        if temperature != STUDY_TEMPERATURE_C:
            cases.append(Case(case_key(DOWNSHIFT, temperature), DOWNSHIFT, temperature, None,
                              f"4→3 at {temperature:g} °C", start_from=case_key(DOWNSHIFT, STUDY_TEMPERATURE_C)))
    cases.append(Case(case_key(UPSHIFT, STUDY_TEMPERATURE_C, PAPER_UPSHIFT_START_RPM), UPSHIFT, STUDY_TEMPERATURE_C,
                      PAPER_UPSHIFT_START_RPM, "3→4 at 40 °C from the paper's 1300 rpm"))
    return cases


def _summary(cases, results, variant: str, transmission: Transmission) -> pd.DataFrame:
    rows = []
    for case in cases:
        result = results[case.key]
        means = component_means(result)
        start = result.metrics["initial_target_speed_rpm"]
        row = {"model_variant": variant, "case": case.key, "shift": result.shift, "kind": kind_of(result.shift),
               "temperature_c": result.temperature_c, "sleeve_force_n": transmission.actuator.sleeve_force_n,
               "start": ("free-wheeling" if case.initial_target_speed_rpm is None and case.start_from is None else
                         f"as {case.start_from} ({start:.0f} rpm)" if case.start_from else
                         f"{case.initial_target_speed_rpm:g} rpm"),
               "outcome": result.outcome, "reason": result.reason, "final_phase": result.final_phase,
               "extrapolated": result.extrapolated,
               "extrapolation_reasons": "; ".join(result.extrapolation_reasons)}
        row.update(result.metrics)
        row["thermal_limit"] = result.thermal_limit
        row["speed_matching_time_ms"] = result.metrics["speed_matching_time_s"] * 1e3
        row["engagement_time_ms"] = result.metrics["engagement_time_s"] * 1e3
        for name, value in means.items():
            row[f"speed_matching_mean_{name}_nm"] = value
        rows.append(row)
    return pd.DataFrame(rows)


def _classical_table(transmission, results) -> pd.DataFrame:
    rows = []
    shifts = transmission.adjacent_shifts()
    ordered = [s for s in shifts if kind_of(s) == "upshift"] + [s for s in shifts if kind_of(s) == "downshift"]
    for shift in ordered:
        result = results[f"{shift} @40"]
        m = result.metrics
        rows.append({
            "shift": shift, "kind": kind_of(shift), "outcome": result.outcome, "final_phase": result.final_phase,
            "speed_matching_time_s": m["speed_matching_time_s"],
            "speed_matching_slip_rpm": m["speed_matching_slip_rpm"],
            "simulated_time_ms": m["speed_matching_time_s"] * 1e3,
            "classical_design_time_ms": m["classical_design_time_s"] * 1e3,
            "classical_mean_drag_time_ms": m["classical_mean_drag_time_s"] * 1e3,
            "classical_design_time_ratio": m["classical_design_time_ratio"],
            "classical_mean_drag_time_ratio": m["classical_mean_drag_time_ratio"],
            "simulated_energy_j": m["cone_friction_work_j"],
            "classical_design_energy_j": m["classical_design_energy_j"],
            "classical_mean_drag_energy_j": m["classical_mean_drag_energy_j"],
            "classical_design_energy_ratio": m["classical_design_energy_ratio"],
            "classical_mean_drag_energy_ratio": m["classical_mean_drag_energy_ratio"],
            "design_drag_nm": DESIGN_DRAG,
            "mean_drag_nm": m["mean_drag_nm"],
            "mean_opposing_nm": float(opposing(result, m["mean_drag_nm"])),
            "peak_drag_nm": m["peak_drag_nm"],
        })
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------- figures


def _as_the_paper_computed(transmission: Transmission, variant: str) -> Transmission:
    """The ``paper`` variant's transmission with the first reproduction's steady 1 L/min per open pack.

    Yuan's equations, as printed, model a steady supply and know no cooling strategy; the paper's own 0 °C
    result (about 70 ms) is what they give with a steady full flow. The ``corrected`` variant keeps the
    transmission's strategy (docs/reproduction.md).
    """
    if variant != "paper":
        return transmission
    return transmission.with_values({"clutches.*.cooling": FIRST_REPRODUCTION_CLUTCHES["clutches.*.cooling"]})


# ----------------------------------------------------------------------------- entry point


class _PlainProgress:
    """Progress for a stream that is not a terminal (a log: ``dctsync reproduce ... 2> log``): plain lines, no bar.

    The same calls as a ``rich.progress.Progress`` (``add_task``, ``update``, ``advance``); one line per
    task when it starts, at each tenth of it, at least every :attr:`INTERVAL_S` seconds while it moves,
    and when it ends. (The sweep's ``_Progress`` follows one count of runs; this follows several tasks.)
    """

    INTERVAL_S = 10.0

    def __init__(self, stream):
        self.stream = stream
        self.tasks = []

    def __enter__(self):
        return self

    def __exit__(self, *_):
        return False

    def add_task(self, description, total, case=""):
        self.tasks.append({"description": description, "total": total, "completed": 0, "case": case,
                           "printed": None, "printed_at": -math.inf})
        self._line(len(self.tasks) - 1)
        return len(self.tasks) - 1

    def update(self, task, completed=None, case=None):
        state = self.tasks[task]
        before = state["completed"]
        state["completed"] = state["completed"] if completed is None else completed
        state["case"] = state["case"] if case is None else case
        tenth = lambda count: 10 * count // state["total"] if state["total"] else 10  # noqa: E731
        if (state["completed"] == state["total"] or tenth(state["completed"]) > tenth(before)
                or time.perf_counter() - state["printed_at"] >= self.INTERVAL_S):
            self._line(task)

    def advance(self, task):
        self.update(task, completed=self.tasks[task]["completed"] + 1)

    def _line(self, task):
        state = self.tasks[task]
        if state["printed"] == state["completed"]:
            return
        share = 100.0 * state["completed"] / state["total"] if state["total"] else 100.0
        case = f" — {state['case']}" if state["case"] else ""
        print(f"reproduce: {state['description']}: {state['completed']} of {state['total']} ({share:.0f} %){case}",
              file=self.stream, flush=True)
        state["printed"], state["printed_at"] = state["completed"], time.perf_counter()


def _progress(stream):
    """A rich bar on a terminal, plain lines otherwise (:class:`_PlainProgress`)."""
    if not getattr(stream, "isatty", lambda: False)():
        return _PlainProgress(stream)
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    return Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TextColumn("{task.fields[case]}"), console=Console(file=stream), transient=False)


def _simulate(transmission, cases, progress, variant) -> dict:
    task = progress.add_task(f"simulating shifts ({variant})", total=len(cases), case="")

    def on_case(case):
        progress.update(task, case=case.label, completed=[c.key for c in cases].index(case.key))

    results = run_cases(transmission, cases, SLEEVE_SPEED_RPM, on_case=on_case)
    progress.update(task, completed=len(cases), case="done")
    return results


def _robustness(evidence, progress, quick):
    """The robustness table of every variant and the claims each flips."""
    tables, fragile = [], {}
    for variant, ev in evidence.items():
        nominal = {claim.id: verdict_of(claim, ev) for claim in CLAIMS}
        count = 2 * len(sensitivity.factors(ev.transmission, quick))
        task = progress.add_task(f"robustness ±20 % ({variant})", total=count, case=f"{count // 2} factors")
        table = sensitivity.study(ev.transmission, variant, nominal, quick=quick,
                                  progress=lambda: progress.advance(task))
        tables.append(table)
        fragile[variant] = sensitivity.fragile_claims(table)
    return pd.concat(tables, ignore_index=True), fragile


def run(out, transmission: Transmission, fmt: str = "png", quick: bool = False, transmission_path=None,
        stream=None, with_sensitivity: bool = True, force: bool = False) -> Reproduction:
    """Reproduce the paper's study on both model variants into the folder ``out`` (created if missing).

    Parameters
    ----------
    out : path
        Output folder, new or empty (created if missing); a ``ValueError`` otherwise unless
        ``force`` (see :func:`output_problem`).
    transmission : Transmission
    fmt : {"png", "svg", "pdf"}
        Format of the figure files; the report embeds PNG renderings whatever the format.
    quick : bool
        Fewer plot points (coarser progress grids), lower-resolution images and the reduced
        robustness study (the drag sources and the actuator only,
        :data:`dctsync.studies.sensitivity.QUICK_PREFIXES`); same simulations and code path: for CI.
    transmission_path : path, optional
        Where ``transmission`` was read from, for the report (None: the bundled reference).
    stream : text stream, optional
        Where progress and the closing summary go (default ``sys.stderr``): a bar on a terminal,
        plain lines otherwise. When numba's cache is cold (a first run) a line says that the engine
        compiles first, and another how long it took.
    with_sensitivity : bool
        Run the robustness study (±20 % of every assumed parameter, per variant).
    force : bool
        Write into a folder that is not empty, replacing the files of an earlier reproduction.

    Returns
    -------
    Reproduction
    """
    started = time.perf_counter()
    if fmt not in FORMATS:
        raise ValueError(f"fmt = {fmt!r}: must be one of {', '.join(FORMATS)}")
    out = Path(out)
    problem = output_problem(out, quick, force)
    if problem:
        raise ValueError(f"out = {str(out)!r}: {problem}")
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        return _run(out, transmission, fmt, quick, transmission_path, stream, with_sensitivity, started)
    except BaseException:
        if created and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # the folder this call created: nothing is left of a failed run
        raise


def _run(out, transmission, fmt, quick, transmission_path, stream, with_sensitivity, started) -> Reproduction:
    stream = stream if stream is not None else sys.stderr
    compiling = _compiling.warm_up(("compiled",), lambda line: print(f"reproduce: {line}", file=stream, flush=True))
    if compiling:
        print(f"reproduce: the engine compiled in {compiling:.0f} s; the run time below leaves it out", file=stream,
              flush=True)
    started += compiling
    points = QUICK_POINTS if quick else FULL_POINTS
    evidence, summaries = {}, []
    with _progress(stream) as progress:
        for variant in VARIANTS:
            task = progress.add_task(f"sleeve force ({variant})", total=1, case="")
            variant_transmission = calibration.for_variant(_as_the_paper_computed(transmission, variant), variant)
            progress.update(task, completed=1, case=f"{variant_transmission.actuator.sleeve_force_n:.1f} N")
            cases = study_cases(variant_transmission)
            results = _simulate(variant_transmission, cases, progress, variant)
            evidence[variant] = Evidence(variant_transmission, results, _classical_table(variant_transmission, results))
            summaries.append(_summary(cases, results, variant, variant_transmission))
        lining_runs = _linings(evidence[FIGURE_VARIANT].transmission, progress)
        robustness, fragile = (_robustness(evidence, progress, quick) if with_sensitivity
                               else (None, {variant: None for variant in VARIANTS}))
    summary = pd.concat(summaries, ignore_index=True)
    with file_set() as output:  # every file written beside its name, then all renamed together
        report_path, files, rows, writer, perturbed = _write_files(
            output, out, fmt, quick, transmission_path, evidence, summary, robustness, fragile, points, started,
            lining_runs)
    elapsed = time.perf_counter() - started
    print(_closing_summary(evidence, perturbed, files, out, report_path, elapsed), file=stream, flush=True)
    return Reproduction(out=out, files=files, evidence=evidence, summary=summary, comparison=rows, elapsed_s=elapsed,
                        sensitivity=robustness, figures=writer.figures)


def _linings(transmission, progress) -> list:
    """Beyond the paper: the 4→3 of two linings in cold and warm oil (:mod:`dctsync.studies.linings`)."""
    count = len(linings.lining_transmissions(transmission)) * len(linings.LINING_TEMPERATURES_C)
    task = progress.add_task("two linings (beyond the paper)", total=count, case="")
    done = []

    def on_run(label):
        progress.update(task, completed=len(done), case=label)
        done.append(label)

    runs = linings.run_linings(transmission, SLEEVE_SPEED_RPM, on_run=on_run)
    progress.update(task, completed=count, case="done")
    return runs


def _write_files(output, out, fmt, quick, transmission_path, evidence, summary, robustness, fragile, points, started,
                 lining_runs):
    """Write every file of the reproduction into ``output``; return (report path, files, comparison rows,
    figure writer, perturbed transmissions)."""
    writer = _FigureWriter(out, fmt, QUICK_DPI if quick else FULL_DPI, output)
    main = evidence[FIGURE_VARIANT]
    _figures(writer, main.transmission, main.results, main.classical, points)
    other = evidence[OTHER_VARIANT]
    _fig09(writer, other.results[case_key(DOWNSHIFT, STUDY_TEMPERATURE_C)], "fig09_downshift_4_3_drag" + VARIANT_SUFFIX,
           f"Fig 9, {OTHER_VARIANT} variant: the 4→3 downshift's drag by component with the equations as printed",
           _variant_note(evidence, case_key(DOWNSHIFT, STUDY_TEMPERATURE_C)),
           f"Drag at the synchroniser by component, 4→3 at 40 °C, {OTHER_VARIANT} variant (positive accelerates the gear)")
    _fig12(writer, other.results, "fig12_temperature" + VARIANT_SUFFIX,
           f"Fig 12, {OTHER_VARIANT} variant: the 4→3 downshift at −20, 0, 40 and 60 °C with the equations as printed",
           f"4→3 downshift at several oil temperatures, {OTHER_VARIANT} variant (equations as printed)")
    lining_table = linings.linings_table(lining_runs)
    _fig14(writer, lining_runs, lining_table)
    if robustness is not None:
        _tornado_figures(writer, robustness, fragile, quick)
    rows = comparison(evidence, fragile)

    files = list(writer.files)
    files += write_summary(summary, out / "summary.csv", "quick" if quick else "full", output)
    if robustness is not None:
        robustness_path = out / "sensitivity.csv"
        with output.writing(robustness_path) as temporary:
            robustness.to_csv(temporary, index=False)
        files.append(robustness_path)
    lining_path = out / linings.TABLE_FILE
    with output.writing(lining_path) as temporary:
        lining_table.to_csv(temporary, index=False, float_format=f"%.{SUMMARY_DIGITS}g")
    files.append(lining_path)
    elapsed = time.perf_counter() - started
    simulations = sum(len(ev.results) for ev in evidence.values())
    perturbed = 0 if robustness is None else int((robustness["factor"] != "nominal").sum())
    notes = [f"{simulations} simulations of the study and {perturbed} perturbed transmissions of "
             f"{len(sensitivity.CASES)} simulations each ({'quick' if quick else 'full'} mode); figures as {fmt}; run "
             f"time {elapsed:.1f} s up to the report."]
    sensitivity_note = _sensitivity_note(robustness, quick)
    comparison_path = out / "comparison.md"
    output.write_text(comparison_path, comparison_markdown(rows, evidence, notes, sensitivity_note, robustness))
    from dctsync.studies.report import write_report

    report_path = write_report(out / "report.html", evidence=evidence, transmission_path=transmission_path,
                               figures=writer.figures, comparison=rows, summary=summary, notes=notes,
                               sensitivity=robustness, sensitivity_note=sensitivity_note, files=output,
                               linings=lining_table)
    files += [comparison_path, report_path]
    return report_path, files, rows, writer, perturbed


def _closing_summary(evidence, perturbed, files, out, report_path, elapsed) -> str:
    """The last lines of a reproduction: counts, outcomes, files written and what to open next."""
    outcomes = pd.Series([result.outcome for ev in evidence.values() for result in ev.results.values()]).value_counts()
    return (f"reproduce: {int(outcomes.sum())} simulations ({', '.join(f'{count} {outcome}' for outcome, count in outcomes.items())}), "
            f"{perturbed} perturbed transmissions; wrote {len(files)} files to {out} in {elapsed:.1f} s\n"
            f"next: open {command(report_path)}")


def _sensitivity_note(robustness, quick) -> str:
    if robustness is None:
        return "The robustness study was not run (`--no-sensitivity`): no row is tested for fragility."
    factors = robustness.loc[robustness["factor"] != "nominal", "factor"].nunique()
    tested = len(sensitivity.tested_claims())
    scope = ("the reduced set of `--quick` (drag sources and actuator)" if quick else "every assumed parameter")
    return (f"Robustness: {factors} factors ({scope}), ±20 % each, per variant, the sleeve force held at its fitted value; "
            f"{tested} claims (those reading only the 4→3 and 3→4 cases) are tested, the rest are not.")
