"""The reproduction's figures: each one drawn with :mod:`dctsync.plots`, written with its data as CSV, and captioned.

:func:`dctsync.studies.reproduce.run` calls :func:`_figures` (the paper's Figs 3-12 and Fig 13 of the figure
variant), :func:`_fig09`/:func:`_fig12` (the other variant's) and :func:`_tornado_figures` (robustness); the file
stems are here (:data:`FIGURE_STEMS` ...). Data files carry times in s (:func:`in_seconds`).
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pandas as pd

from dctsync._files import FileSet
from dctsync.reflection import (
    ABSOLUTE_COMPONENTS,
    COMPONENT_LABELS,
    COMPONENTS,
    RELATIVE_COMPONENTS,
)
from dctsync.shift import DESIGN_DRAG, ShiftResult
from dctsync.studies import sensitivity
from dctsync.studies.comparison import OTHER_VARIANT, TEMPERATURES_C, VARIANTS
from dctsync.studies.evidence import (
    DOWNSHIFT,
    UPSHIFT,
    case_key,
    changes_sign,
    component_means,
    cone_direction,
    is_calibrated,
    kind_of,
    opposing,
    speed_matching_rows,
)
from dctsync.studies.linings import FIGURE_STEM as LININGS_STEM

FIGURE_STEMS = (
    "fig03_sync_time", "fig04_sync_energy", "fig05_assumed_vs_simulated_drag", "fig06_upshift_drag",
    "fig07_downshift_drag", "fig08_downshift_4_3", "fig09_downshift_4_3_drag", "fig10_upshift_3_4",
    "fig11_upshift_3_4_drag", "fig12_temperature",
)
VARIANT_SUFFIX = f"_{OTHER_VARIANT}_variant"
OTHER_VARIANT_STEMS = ("fig09_downshift_4_3_drag" + VARIANT_SUFFIX, "fig12_temperature" + VARIANT_SUFFIX)
TORNADO_STEMS = tuple(f"robustness_tornado_{variant}" for variant in VARIANTS)
#: Beyond the paper: the 4→3 sleeve forces and thermal load (Fig 13); two linings in cold oil (Fig 14,
#: :mod:`dctsync.studies.linings`).
BEYOND_STEMS = ("fig13_downshift_4_3_forces", LININGS_STEM)


def progress_curve(result: ShiftResult, points: int):
    """Net drag on an even grid of speed-matching progress (0 at the start of phase III, 1 at synchronism).

    Returns ``(progress, net_drag_nm)``; empty arrays when the shift never matched speeds. Progress
    stops at the largest value reached (a shift that stalls never reaches 1).
    """
    rows = speed_matching_rows(result.trace)
    if len(rows) < 2:
        return np.array([]), np.array([])
    speed = rows["target_speed_rpm"].to_numpy()
    sleeve = float(rows["sleeve_speed_rpm"].iloc[0])
    start = speed[0]
    if sleeve == start:
        return np.array([]), np.array([])
    progress = np.maximum.accumulate((speed - start) / (sleeve - start))
    drag = rows["net_drag_nm"].to_numpy()
    grid = np.linspace(0.0, float(progress[-1]), points)
    keep = np.concatenate(([True], np.diff(progress) > 0.0))
    return grid, np.interp(grid, progress[keep], drag[keep])


class _FigureWriter:
    """Each figure in ``fmt`` and its data as CSV, into ``output`` (a :class:`dctsync._files.FileSet`)."""

    def __init__(self, out: Path, fmt: str, dpi: int, output: FileSet):
        self.out, self.fmt, self.dpi, self.output = out, fmt, dpi, output
        self.files: list[Path] = []
        self.figures: list[dict] = []

    def write(self, stem, figure, data: pd.DataFrame, title, caption):
        import matplotlib.pyplot as plt

        def rendered(fmt):
            buffer = io.BytesIO()
            figure.savefig(buffer, format=fmt, dpi=self.dpi, bbox_inches="tight")
            return buffer.getvalue()

        try:
            png = rendered("png")
            image = png if self.fmt == "png" else rendered(self.fmt)
        finally:
            plt.close(figure)
        path = self.out / f"{stem}.{self.fmt}"
        self.output.write_bytes(path, image)
        csv = self.out / f"{stem}.csv"
        with self.output.writing(csv) as temporary:
            in_seconds(data).to_csv(temporary, index=False)
        self.files += [path, csv]
        self.figures.append({"stem": stem, "title": title, "caption": caption, "png": png, "fmt": self.fmt})


def in_seconds(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` as a data file carries it: times in s (``time_ms`` becomes ``time_s``, ×1e-3).

    The in-memory tables keep ms for the report's people-facing tables; a column whose ``_s``
    twin is already there is dropped, not duplicated.
    """
    in_ms = [column for column in frame.columns if column == "time_ms" or column.endswith("_time_ms")]
    twins = [column for column in in_ms if column[:-3] + "_s" in frame.columns]
    converted = frame.drop(columns=twins)
    for column in set(in_ms) - set(twins):
        converted[column] = converted[column] * 1e-3
    return converted.rename(columns={column: column[:-3] + "_s" for column in in_ms})


def _ms(value) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value * 1e3:.1f} ms"


def _outcome_label(prefix: str, result: ShiftResult) -> str:
    m = result.metrics
    if result.outcome == "engaged":
        return f"{prefix}: engaged in {m['engagement_time_s'] * 1e3:.1f} ms"
    if result.outcome == "no_synchronisation" and result.trace is not None and len(speed_matching_rows(result.trace)) > 1:
        stall = float(result.trace["target_speed_rpm"].iloc[-1])
        return (f"{prefix}: no synchronisation, not engaged in {m['end_time_s'] * 1e3:.0f} ms (stalls at "
                f"{stall:.0f} rpm)")
    if result.outcome == "no_synchronisation":
        # a stall, decided when the ring blocks (docs/engine.md): the speeds can never match
        return f"{prefix}: stalls when the ring blocks ({m['end_time_s'] * 1e3:.1f} ms), no speed matching"
    return f"{prefix}: {result.outcome} at {m['end_time_s'] * 1e3:.1f} ms ({result.reason})"


def _trace_columns(result: ShiftResult, columns) -> pd.DataFrame:
    trace = result.trace
    frame = pd.DataFrame({"time_ms": trace["time_s"].to_numpy() * 1e3, "phase": trace["phase"].to_numpy()})
    for column in columns:
        frame[column] = trace[column].to_numpy()
    return frame


def _role(result: ShiftResult, torque) -> str:
    """'resists' or 'aids' synchronisation, for a drag torque at the idler [N m]."""
    return "resists" if float(opposing(result, torque)) > 0 else "aids"


def _ranking(means: dict, names, count=3) -> str:
    ordered = sorted(names, key=lambda name: -abs(means[name]))[:count]
    return ", ".join(f"{COMPONENT_LABELS[name]} {means[name]:+.3f} N m" for name in ordered)


def _engagement_caption(result: ShiftResult, transmission, gear_name: str) -> str:
    m = result.metrics
    start = "its free-wheeling speed"
    verb = "accelerated" if cone_direction(result) > 0 else "braked"
    calibrated = result.shift == DOWNSHIFT and is_calibrated(transmission, "actuator.sleeve_force_n")
    slip = speed_matching_rows(result.trace)["clutch_slip_rpm"].abs()
    resisting = float(np.mean(opposing(result, speed_matching_rows(result.trace)["net_drag_nm"].to_numpy()) > 0))
    return (f"(a) Phases I–VI shaded. The {gear_name} idler starts from {start} {m['initial_target_speed_rpm']:.0f} rpm "
            f"and is {verb} to the sleeve's {m['sleeve_speed_rpm']:.0f} rpm in {_ms(m['speed_matching_time_s'])} "
            f"(phase III{'; a calibration target' if calibrated else ''}); the ring then unblocks and the sleeve indexes "
            f"through the dog teeth: {_outcome_label('outcome', result).split(': ', 1)[1]}. (b) The open clutch's slip "
            f"goes from {slip.iloc[0]:.0f} to {slip.iloc[-1]:.0f} rpm over speed matching; the net drag resists "
            f"synchronisation over {resisting * 100:.0f} % of the samples of speed matching.")


def _drag_caption(result: ShiftResult) -> str:
    means = component_means(result)
    return (f"Time-means over speed matching: (a) absolute modes, {_ranking(means, ABSOLUTE_COMPONENTS)} (sum "
            f"{means['absolute']:+.3f} N m, which {_role(result, means['absolute'])} synchronisation); (b) relative modes, "
            f"{_ranking(means, RELATIVE_COMPONENTS)} (sum {means['relative']:+.3f} N m, which "
            f"{_role(result, means['relative'])} it). Net {means['net_drag']:+.3f} N m. Each component keeps its colour "
            "in every figure.")


def _figures(writer: _FigureWriter, transmission, results, classical, points):
    plots = plots_module()

    shifts = transmission.adjacent_shifts()
    colours = plots.shift_colours(shifts)
    down, up = results[f"{DOWNSHIFT} @40"], results[f"{UPSHIFT} @40"]
    time_ratio = classical["classical_design_time_ratio"]
    longest = classical.loc[classical["simulated_time_ms"].idxmax()]

    # Figs 3-4: classical against simulated.
    for stem, quantity, unit, scale, columns, title, caption in (
        ("fig03_sync_time", "speed-matching time", "ms", 1.0,
         ("simulated_time_ms", "classical_design_time_ms", "classical_mean_drag_time_ms"),
         "Fig 3: speed-matching time, classical against simulated",
         "Upshifts left, downshifts right of the dotted line. The classical estimate with the 2 N m design drag "
         f"(light bars, squares below) is {time_ratio.min():.2f}–{time_ratio.max():.2f} × the simulated time; with the "
         "simulated mean drag (dark bars, circles) it equals it, because that mean is defined from the same drag "
         f"impulse. The longest is {longest['shift'].replace('-', '→')} ({longest['simulated_time_ms']:.0f} ms, mean drag "
         f"{longest['mean_opposing_nm']:+.2f} N m, positive resisting)."),
        ("fig04_sync_energy", "cone friction energy", "J", 1.0,
         ("simulated_energy_j", "classical_design_energy_j", "classical_mean_drag_energy_j"),
         "Fig 4: cone friction energy, classical against simulated",
         "The same comparison for the energy dissipated in the cone during speed matching. Here the classical "
         "estimate with the simulated mean drag no longer matches exactly: the drag varies over speed matching, "
         "which constant-torque formulas cannot represent."),
    ):
        table = pd.DataFrame({"shift": classical["shift"], "kind": classical["kind"],
                              "simulated": classical[columns[0]], "classical_design": classical[columns[1]],
                              "classical_mean_drag": classical[columns[2]]})
        identity = "the mean drag is the drag impulse over the simulated time" if unit == "ms" else None
        figure = plots.classical_against_simulated(table, quantity, unit, title.split(": ", 1)[1], scale, identity)
        data = classical[["shift", "kind", "outcome", "speed_matching_slip_rpm", *columns]].copy()
        data[f"classical_design_{'time' if unit == 'ms' else 'energy'}_ratio"] = table["classical_design"] / table["simulated"]
        data[f"classical_mean_drag_{'time' if unit == 'ms' else 'energy'}_ratio"] = table["classical_mean_drag"] / table["simulated"]
        writer.write(stem, figure, data, title, caption)

    # Fig 5: assumed against simulated drag.
    # the figure and its CSV in one sign: positive resists synchronisation, as the design drag does
    fig05 = classical[["shift", "kind", "design_drag_nm", "mean_opposing_nm", "peak_drag_nm"]].rename(
        columns={"mean_opposing_nm": "mean_drag_resisting_nm"})
    figure = plots.assumed_against_simulated_drag(fig05, DESIGN_DRAG)
    peak_ratio = (classical["peak_drag_nm"] / classical["mean_opposing_nm"].abs()).min()
    writer.write("fig05_assumed_vs_simulated_drag", figure, fig05,
                 "Fig 5: the 2 N m design drag against the simulated mean and peak drag",
                 "Blue: the time-mean drag over speed matching, signed so that positive resists synchronisation, as "
                 "the design assumption does (dashed). Orange: the peak |drag| in speed matching, at least "
                 f"{peak_ratio:.1f} × the mean for every shift: a constant drag hides the peak. Largest peak: "
                 + "; ".join(f"{kind}s {row['shift'].replace('-', '→')} {row['peak_drag_nm']:.2f} N m" for kind, row in
                             ((kind, classical.loc[classical.loc[classical['kind'] == kind, 'peak_drag_nm'].idxmax()])
                              for kind in ("upshift", "downshift")) if (classical["kind"] == kind).any()) + ".")

    # Figs 6-7: drag over the engagement of every upshift / downshift.
    for stem, kind, figure_number in (("fig06_upshift_drag", "upshift", 6), ("fig07_downshift_drag", "downshift", 7)):
        curves, rows = [], []
        for shift in shifts:
            if kind_of(shift) != kind:
                continue
            result = results[f"{shift} @40"]
            trace = result.trace
            progress, drag = progress_curve(result, points)
            curves.append({"shift": shift, "time_ms": trace["time_s"].to_numpy() * 1e3,
                           "net_drag_nm": trace["net_drag_nm"].to_numpy(), "progress": progress, "progress_drag_nm": drag})
            rows.append(pd.DataFrame({"shift": shift, "view": "time", "time_ms": trace["time_s"].to_numpy() * 1e3,
                                      "phase": trace["phase"].to_numpy(), "speed_matching_progress": np.nan,
                                      "target_speed_rpm": trace["target_speed_rpm"].to_numpy(),
                                      "net_drag_nm": trace["net_drag_nm"].to_numpy()}))
            rows.append(pd.DataFrame({"shift": shift, "view": "progress", "time_ms": np.nan, "phase": "III",
                                      "speed_matching_progress": progress, "target_speed_rpm": np.nan,
                                      "net_drag_nm": drag}))
        figure = plots.drag_over_engagements(curves, f"Reflected net drag over the engagement, every {kind}, 40 °C",
                                             colours)
        kind_shifts = [curve["shift"] for curve in curves]
        peaks = {shift: results[f"{shift} @40"].metrics["peak_drag_nm"] for shift in kind_shifts}
        top = max(peaks, key=peaks.get) if peaks else ""
        changing = [shift.replace("-", "→") for shift in kind_shifts if changes_sign(results[f"{shift} @40"])]
        resisting = [shift for shift in kind_shifts if opposing(results[f"{shift} @40"], results[f"{shift} @40"].metrics["mean_drag_nm"]) > 0]
        caption = (f"(a) against time over the whole engagement, (b) against progress of speed matching (0 at its start, 1 "
                   f"at synchronism). The {top.replace('-', '→')} {kind} carries the largest drag of the {kind}s (peak "
                   f"{peaks.get(top, math.nan):.2f} N m). The mean drag "
                   f"resists synchronisation in {len(resisting)} of {len(kind_shifts)} {kind}s"
                   + (f"; it changes sign during speed matching in {', '.join(changing)} (bidirectional drag)." if changing
                      else "; it keeps its sign during speed matching in every one."))
        writer.write(stem, figure, pd.concat(rows, ignore_index=True),
                     f"Fig {figure_number}: reflected drag over the engagement of each {kind}", caption)

    # Figs 8-11: the two shifts in detail.
    speed_columns = ("target_speed_rpm", "sleeve_speed_rpm", "sleeve_position_mm", "clutch_slip_rpm", "net_drag_nm",
                     "cone_torque_nm", "index_torque_nm")
    writer.write("fig08_downshift_4_3", plots.engagement_speeds_figure(down), _trace_columns(down, speed_columns),
                 "Fig 8: the 4→3 downshift at 40 °C, speeds, sleeve displacement and phases",
                 _engagement_caption(down, transmission, "3rd-gear") + " Paper: 20 ms of speed matching, about 20 ms of "
                 "unblocking and indexing.")
    _fig09(writer, down, "fig09_downshift_4_3_drag", "Fig 9: the 4→3 downshift's drag by component, absolute and relative modes")
    writer.write("fig10_upshift_3_4", plots.engagement_speeds_figure(up), _trace_columns(up, speed_columns),
                 "Fig 10: the 3→4 upshift at 40 °C, speeds, sleeve displacement and phases",
                 _engagement_caption(up, transmission, "4th-gear") + " Paper: 4th gear from 1300 rpm (run separately, see "
                 "the comparison), 55 ms of speed matching, 85 ms in all.")
    writer.write("fig11_upshift_3_4_drag", plots.engagement_drag_figure(up), _trace_columns(up, DRAG_COLUMNS),
                 "Fig 11: the 3→4 upshift's drag by component, absolute and relative modes",
                 _drag_caption(up) + " Paper: absolute drags as in Fig 9, dominated by windage; the net drag first aids, "
                 "then resists.")

    _fig12(writer, results, "fig12_temperature", "Fig 12: the 4→3 downshift at −20, 0, 40 and 60 °C")
    _fig13(writer, down)


DRAG_COLUMNS = tuple(f"{name}_nm" for name in COMPONENTS) + ("absolute_nm", "relative_nm", "net_drag_nm")


FORCE_COLUMNS = ("sleeve_position_mm", "actuator_force_n", "sleeve_contact_force_n")


def _fig13(writer: _FigureWriter, down: ShiftResult) -> None:
    """Beyond the paper: the 4→3 sleeve forces against time and travel, and the thermal load of the shift."""
    m = down.metrics

    def shown(name, form, scale=1.0):
        value = m.get(name, math.nan)
        return f"{value * scale:{form}}" if math.isfinite(value) else f"— ({down.why_undefined(name)})"

    caption = (f"The contact force holds the synchronising force {shown('synchronising_force_n', '.0f')} N through "
               f"speed matching (one travel: the sleeve stands on the ring), falls as the ring unblocks and peaks "
               f"at {shown('dog_peak_contact_force_n', '.0f')} N on the dog chamfers (second bump ratio "
               f"{shown('second_bump_ratio', '.2f')}; contacts are rigid and plastic, so the impacts are impulses: "
               f"{shown('ring_impact_energy_j', '.3f')} J at the ring, {shown('dog_contact_impulse_n_s', '.2f')} N s at "
               f"the dog teeth). Thermal load ({down.thermal_limit or 'no limit applies'} binds): specific friction work "
               f"{shown('specific_friction_work_j_mm2', '.4f')} J/mm², mean friction power "
               f"{shown('mean_friction_power_w_mm2', '.3f')} W/mm², ring bulk rise "
               f"{shown('ring_bulk_temperature_rise_k', '.2f')} K, flash rise {shown('flash_temperature_rise_k', '.2f')} K, "
               f"thermal margin {shown('thermal_margin', '+.2f')} (docs/actuator.md, docs/thermal.md). Not in the paper.")
    writer.write(BEYOND_STEMS[0], plots_module().shift_force_figure(down), _trace_columns(down, FORCE_COLUMNS),
                 "Fig 13: the 4→3 downshift at 40 °C, sleeve forces over time and travel, and its thermal load", caption)


def _fig14(writer: _FigureWriter, runs, table: pd.DataFrame) -> None:
    """Beyond the paper: the 4→3 at 0 and 40 °C with the brass and carbon material laws beside the constant one."""
    from dctsync.studies import linings

    frames = [(f"{run.lining}, {run.temperature_c:g} °C", linings.friction_over_time(run)) for run in runs]
    writer.write(LININGS_STEM, plots_module().linings_figure(frames), pd.concat([f for _, f in frames], ignore_index=True),
                 "Fig 14 (beyond the paper): the cold-oil engagement of two linings, 4→3 at 0 and 40 °C",
                 linings.caption(table))


def _fig09(writer: _FigureWriter, down: ShiftResult, stem: str, title: str, note: str = "", figure_title=None):
    writer.write(stem, plots_module().engagement_drag_figure(down, figure_title), _trace_columns(down, DRAG_COLUMNS), title,
                 _drag_caption(down) + " Paper: windage first and tooth friction second among the absolute drags, "
                 "bearings insignificant, the clutch dominant among the relative ones." + (f" {note}" if note else ""))


def _fig12(writer: _FigureWriter, results: dict, stem: str, title: str, figure_title=None):
    """The temperature study of one variant (Fig 12)."""
    plots = plots_module()
    runs, rows = [], []
    limit = []
    for temperature in TEMPERATURES_C:
        result = results[case_key(DOWNSHIFT, temperature)]
        runs.append((_outcome_label(f"{temperature:g} °C".replace("-", "−"), result), temperature, result))
        if result.outcome == "engaged":
            limit.append(result.metrics["end_time_s"])
        frame = _trace_columns(result, ("target_speed_rpm", "sleeve_speed_rpm", "clutch_slip_rpm", "net_drag_nm"))
        frame.insert(0, "outcome", result.outcome)
        frame.insert(0, "temperature_c", temperature)
        rows.append(frame)
    time_limit_ms = 1.3 * max(limit) * 1e3 if limit else None
    cold_result = results[case_key(DOWNSHIFT, 0.0)]
    warm40, warm60 = results[case_key(DOWNSHIFT, 40.0)].metrics, results[case_key(DOWNSHIFT, 60.0)].metrics
    dm_start = warm40["initial_target_speed_rpm"]
    frozen = results[case_key(DOWNSHIFT, -20.0)]
    if frozen.outcome == "no_synchronisation" and not math.isfinite(frozen.metrics["speed_matching_time_s"]):
        frozen_text = ("At −20 °C (beyond the paper) the drag balances the cone torque before synchronism: the gear "
                       "stalls short of the sleeve speed and never engages.")
    else:
        frozen_text = f"At −20 °C (beyond the paper): {_outcome_label('−20 °C', frozen).split(': ', 1)[1]}."
    extra = {} if figure_title is None else {"title": figure_title}
    writer.write(stem, plots.temperature_figure(runs, time_limit_ms=time_limit_ms, **extra), pd.concat(rows, ignore_index=True),
                 title,
                 f"Same shift, settings and starting speed ({dm_start:.0f} rpm, the 40 °C free-wheeling speed) as Fig 8 at four "
                 f"oil temperatures. 40 and 60 °C engage in {_ms(warm40['engagement_time_s'])} and "
                 f"{_ms(warm60['engagement_time_s'])}; {cold_caption(cold_result)} (paper: engages in about 70 ms, a prediction). "
                 + frozen_text + " The legend gives each outcome; the time axis "
                 "is cut at 1.3 × the slowest engagement, the CSV holds every run whole.")


def cold_caption(result: ShiftResult) -> str:
    """What Fig 12's 0 °C run shows, quoting a drag only over the range that was simulated.

    The peak is the largest |open-clutch drag| of the trace (the run up to its end); a run that
    stalls when the ring blocks never reaches speed matching, so no speed-matching time is quoted.
    """
    m = result.metrics
    simulated = f"{m['end_time_s'] * 1e3:.1f} ms"
    peak = ("" if result.trace is None or not len(result.trace) else
            f"; the open-clutch drag peaks at {result.trace['open_clutch_nm'].abs().max():.1f} N m over the {simulated} "
            "simulated")
    if result.outcome == "engaged":
        return (f"at 0 °C the eight-times higher viscosity raises the drag: speed matching takes "
                f"{_ms(m['speed_matching_time_s'])}, engagement {_ms(m['engagement_time_s'])}{peak}")
    if result.outcome == "no_synchronisation" and not math.isfinite(m["speed_matching_time_s"]):
        return f"at 0 °C the drag stalls the gear when the ring blocks ({simulated}): no speed matching{peak}"
    return f"at 0 °C the shift does not engage ({_outcome_label('0 °C', result).split(': ', 1)[1]}){peak}"


def plots_module():
    from dctsync import plots

    return plots


def _variant_note(evidence: dict, key: str) -> str:
    """How the open-clutch drag of case ``key`` differs between the variants (for a caption)."""
    means = {variant: abs(component_means(ev.results[key])["open_clutch"]) for variant, ev in evidence.items()}
    return ("Open-clutch |time-mean| over speed matching: " + ", ".join(f"{variant} variant {value:.3f} N m"
                                                                       for variant, value in means.items()) + ".")


def _tornado_figures(writer: _FigureWriter, table: pd.DataFrame, fragile: dict, quick: bool):
    plots = plots_module()
    labels = [(column, label) for column, label, _, _ in sensitivity.HEADLINES]
    for variant in VARIANTS:
        part = table[table["variant"] == variant]
        changes = sensitivity.ranking_changes(part)
        refused = part[part["status"] != "run"]
        flips = fragile.get(variant) or {}
        caption = (f"Each panel: the factors that move that headline most (up to {plots.TORNADO_FACTORS}, largest first) "
                   "when the assumed parameter is set 20 % lower (blue) or 20 % higher (orange); a hatched bar reaching "
                   "the panel's edge is a shift that no longer engages. The sleeve force stays at its fitted value. "
                   f"{part['factor'].nunique() - 1} factors in all ({'reduced set of --quick' if quick else 'every assumed parameter'}); "
                   "the full table is sensitivity.csv and the report's robustness section. "
                   + (f"The component ranking changes under: {', '.join(f'{r.factor} {r.change}' for r in changes.itertuples())}. "
                      if len(changes) else "The component ranking (windage or tooth friction first, clutch leading the "
                      "relative drags) holds under every perturbation. ")
                   + (f"Fragile claims: {', '.join(sorted(flips))}. " if flips else "No tested claim flips. ")
                   + (f"{len(refused)} perturbations were refused by the transmission's validation (see the table)."
                      if len(refused) else ""))
        in_ms = part.assign(**{column: part[column] * 1e3 for column, _ in labels})  # the figure's axes are in ms
        writer.write(f"robustness_tornado_{variant}", plots.tornado_figure(in_ms, labels, f"{variant} variant"),
                     part, f"Robustness, {variant} variant: ±20 % of each assumed parameter, one at a time", caption)
