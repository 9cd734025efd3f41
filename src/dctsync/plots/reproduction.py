"""The paper's study as ``dctsync reproduce`` draws it across shifts and temperatures: Figs 3-7, 12, tornadoes.

The classical estimates beside the simulation (Figs 3-4, :func:`classical_against_simulated`), the
assumed against the simulated drag (Fig 5), the drag over every up- and downshift (Figs 6-7), the
temperature study (Fig 12) and the robustness study's tornado panels (:func:`tornado_figure`). Each
shift and each temperature keeps its colour (:func:`shift_colours`, :data:`TEMPERATURE_COLOURS`).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from dctsync.plots.legends import place_legend
from dctsync.plots.style import A4_WIDTH_IN, _arrow

#: Colours of the oil temperatures in the temperature study, cold to warm.
TEMPERATURE_COLOURS = {-20.0: "#08306b", 0.0: "#2171b5", 20.0: "#41ab5d", 40.0: "#fd8d3c", 60.0: "#d62728"}


def shift_colours(shifts) -> dict:
    """One colour per shift name (``"4-3"``), stable across the figures of one study."""
    palette = plt.get_cmap("tab10").colors
    return {shift: palette[i % len(palette)] for i, shift in enumerate(shifts)}


def classical_against_simulated(table, quantity, unit, title, scale=1.0, identity=None):
    """Paper Figs 3–4: simulated speed-matching time or cone energy beside the classical estimates.

    ``table`` has one row per shift with columns ``shift``, ``simulated``, ``classical_design`` and
    ``classical_mean_drag`` (in SI; multiplied by ``scale`` for display). The lower panel shows
    classical over simulated, where 1 is perfect agreement. ``identity``: why the mean-drag
    estimate equals the simulation by construction, when it does (Fig 3); the figure says so.
    """
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(A4_WIDTH_IN, 5.6), sharex=True,
                                         gridspec_kw={"height_ratios": [1.6, 1]})
    x = np.arange(len(table))
    width = 0.27
    series = (("simulated", "simulated (drag model)", "#333333"),
              ("classical_design", "classical, 2 N m design drag", "#9ecae1"),
              ("classical_mean_drag", "classical, simulated mean drag" + (" (= simulated by construction)" if identity else ""),
               "#3182bd"))
    for offset, (column, label, colour) in zip((-width, 0.0, width), series):
        top.bar(x + offset, table[column].to_numpy() * scale, width, color=colour, label=label)
    top.set_ylabel(f"{quantity} [{unit}]")
    top.set_title(title)
    top.grid(axis="y", alpha=0.3)
    for column, label, colour, marker in (("classical_design", "2 N m design drag", "#9ecae1", "s"),
                                          ("classical_mean_drag", "simulated mean drag" + (" (1 by construction)" if identity else ""),
                                           "#3182bd", "o")):
        ratio = table[column].to_numpy() / table["simulated"].to_numpy()
        bottom.plot(x, ratio, marker=marker, ls="none", color=colour, markeredgecolor="k", label=label)
    bottom.axhline(1.0, color="k", lw=0.8)
    bottom.set_ylabel("classical / simulated [-]")
    bottom.grid(alpha=0.3)
    if identity:
        bottom.set_title(f"circles: 1.000 by construction ({identity})", fontsize=7, loc="left")
    bottom.set_xticks(x, [_arrow(shift) for shift in table["shift"]])
    bottom.set_xlabel("shift (engaged gear → target gear), sleeve 1500 rpm, 40 °C")
    _separate_kinds(top, table)
    _separate_kinds(bottom, table)
    figure.tight_layout()
    place_legend(top, fontsize=7)
    place_legend(bottom, fontsize=7, draw=False)
    return figure


def _separate_kinds(ax, table):
    kinds = list(table["kind"])
    for i in range(1, len(kinds)):
        if kinds[i] != kinds[i - 1]:
            ax.axvline(i - 0.5, color="k", lw=0.6, ls=":")


def assumed_against_simulated_drag(table, design_drag=2.0):
    """Paper Fig 5: the design drag beside the simulated mean and peak drag of each shift.

    ``table`` columns: ``shift``, ``kind``, ``mean_drag_resisting_nm`` (mean drag during speed
    matching, positive when it resists synchronisation: the sign of the design assumption, and
    the column of the figure's CSV) and ``peak_drag_nm`` (largest |drag|).
    """
    figure, ax = plt.subplots(figsize=(A4_WIDTH_IN, 3.8))
    x = np.arange(len(table))
    width = 0.38
    ax.bar(x - width / 2, table["mean_drag_resisting_nm"], width, color="#3182bd",
           label="simulated mean drag")
    ax.bar(x + width / 2, table["peak_drag_nm"], width, color="#e6550d", label="simulated peak |drag|")
    ax.axhline(design_drag, color="k", ls="--", lw=1.2, label=f"design assumption {design_drag:g} N m (resisting)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xticks(x, [_arrow(shift) for shift in table["shift"]])
    ax.set_xlabel("shift (engaged gear → target gear), sleeve 1500 rpm, 40 °C")
    ax.set_ylabel("drag during speed matching [N m]\n(positive resists synchronisation)")
    ax.set_title("Assumed against simulated drag")
    ax.grid(axis="y", alpha=0.3)
    _separate_kinds(ax, table)
    figure.tight_layout()
    place_legend(ax, fontsize=7)
    return figure


def drag_over_engagements(curves, title, colours=None):
    """Paper Figs 6–7: net reflected drag of several shifts against time and against progress.

    ``curves``: list of dicts with ``shift``, ``time_ms`` and ``net_drag_nm`` (whole engagement,
    arrays) and ``progress`` and ``progress_drag_nm`` (speed matching only, progress from 0 at the
    start of speed matching to 1 at synchronism).
    """
    colours = colours or shift_colours([curve["shift"] for curve in curves])
    figure, (left, right) = plt.subplots(1, 2, figsize=(A4_WIDTH_IN, 3.6), sharey=True)
    for curve in curves:
        colour = colours[curve["shift"]]
        label = f"{_arrow(curve['shift'])}"
        left.plot(curve["time_ms"], curve["net_drag_nm"], color=colour, lw=1.5, label=label)
        right.plot(curve["progress"], curve["progress_drag_nm"], color=colour, lw=1.5, label=label)
    for ax in (left, right):
        ax.axhline(0.0, color="k", lw=0.5)
        ax.grid(alpha=0.3)
    left.set_xlabel("time from sleeve start [ms]")
    left.set_ylabel("net drag at the synchroniser [N m]\n(positive accelerates the target gear)")
    left.set_title("(a) whole engagement", fontsize=9)
    right.set_xlabel("speed-matching progress, start → synchronised [-]")
    right.set_title("(b) speed matching (phase III)", fontsize=9)
    figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    place_legend(right, fontsize=7, title="shift", title_fontsize=7)
    return figure


def temperature_figure(runs, title="4→3 downshift at several oil temperatures", time_limit_ms=None):
    """Paper Fig 12: target-gear speed and net drag against time, one line per temperature.

    ``runs``: list of ``(label, temperature_c, result)``; the label (shown in the legend) should
    carry the outcome. ``time_limit_ms`` bounds the time axis (a run that times out would
    otherwise squeeze the others).
    """
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(A4_WIDTH_IN, 6.4), sharex=True)
    sleeve_rpm = None
    for label, temperature, result in runs:
        trace = result.trace
        colour = TEMPERATURE_COLOURS.get(float(temperature), None)
        time_ms = trace["time_s"].to_numpy() * 1000.0
        top.plot(time_ms, trace["target_speed_rpm"], color=colour, lw=1.5, label=label)
        bottom.plot(time_ms, trace["net_drag_nm"], color=colour, lw=1.5, label=label)
        sleeve_rpm = float(trace["sleeve_speed_rpm"].iloc[0])
    if sleeve_rpm is not None:
        top.axhline(sleeve_rpm, color="k", ls="--", lw=1.0, label=f"sleeve ({sleeve_rpm:.0f} rpm)")
    top.set_ylabel("target gear speed [rpm]")
    top.set_title(title, fontsize=10)
    top.grid(alpha=0.3)
    bottom.axhline(0.0, color="k", lw=0.5)
    bottom.set_ylabel("net drag at the synchroniser [N m]\n(positive accelerates the gear)")
    bottom.set_xlabel("time from sleeve start [ms]")
    bottom.grid(alpha=0.3)
    if time_limit_ms is not None:
        bottom.set_xlim(0.0, time_limit_ms)
    bottom.legend(handles=bottom.get_lines()[:len(runs)], fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16),
                  ncol=2, frameon=False)
    figure.tight_layout()
    sleeve = top.get_lines()[-1:]
    place_legend(top, sleeve, [line.get_label() for line in sleeve], fontsize=7)
    return figure


#: Colours of the cone friction laws in the linings comparison; line styles of its oil temperatures.
LINING_COLOURS = {"constant (paper)": "0.35", "brass law": "#c08400", "carbon law": "#1f5fa8"}
LINING_STYLES = {0.0: "-", 40.0: "--"}


def linings_figure(frames, title="4→3 downshift, two linings in cold and warm oil (beyond the paper)"):
    """Target-gear speed and the cone friction of speed matching against time, one line per lining and oil
    temperature (colour: the lining's law; line style: the temperature).

    ``frames``: list of ``(label, frame)``, each frame with ``lining``, ``temperature_c``, ``time_s``,
    ``target_speed_rpm``, ``sleeve_speed_rpm`` and ``cone_friction`` (NaN outside speed matching)
    (:func:`dctsync.studies.linings.friction_over_time`).
    """
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(A4_WIDTH_IN, 6.4), sharex=True)
    end_ms = 0.0
    for label, frame in frames:
        lining, temperature = frame["lining"].iloc[0], float(frame["temperature_c"].iloc[0])
        style = {"color": LINING_COLOURS.get(lining), "ls": LINING_STYLES.get(temperature, ":"), "lw": 1.4}
        time_ms = frame["time_s"].to_numpy() * 1000.0
        top.plot(time_ms, frame["target_speed_rpm"], label=label, **style)
        matching = frame["cone_friction"].notna().to_numpy()
        bottom.plot(time_ms[matching], frame["cone_friction"].to_numpy()[matching], label=label, **style)
        end_ms = max(end_ms, float(time_ms[-1]))
    sleeve_rpm = float(frames[0][1]["sleeve_speed_rpm"].iloc[0])
    top.axhline(sleeve_rpm, color="k", lw=0.8, ls=":", label=f"sleeve ({sleeve_rpm:.0f} rpm)")
    top.set_ylabel("target gear speed [rpm]")
    top.set_title(title, fontsize=10)
    top.grid(alpha=0.3)
    bottom.set_ylabel("cone friction in speed matching [-]")
    bottom.set_xlabel("time from sleeve start [ms]")
    bottom.set_xlim(0.0, end_ms)
    bottom.grid(alpha=0.3)
    bottom.legend(handles=bottom.get_lines(), fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3,
                  frameon=False)
    figure.tight_layout()
    sleeve = top.get_lines()[-1:]
    place_legend(top, sleeve, [line.get_label() for line in sleeve], fontsize=7)
    return figure


TORNADO_FACTORS = 10
TORNADO_COLOURS = {"-20 %": "#2171b5", "+20 %": "#fd8d3c"}


def tornado_figure(table, headlines, title=""):
    """Robustness: one tornado panel per headline result, largest effects first.

    ``table``: one variant's rows of :func:`dctsync.studies.sensitivity.study` (a ``nominal`` row and
    one per factor and ``change``); ``headlines``: ``(column, label)`` pairs, times in ms. Each panel
    shows the change of that headline from its nominal value for the :data:`TORNADO_FACTORS` factors
    that move it most; a shift that no longer engages is a hatched bar to the panel's edge.
    """
    from matplotlib.patches import Patch

    nominal = table[table["factor"] == "nominal"].iloc[0]
    runs = table[(table["status"] == "run") & (table["factor"] != "nominal")]
    columns = 3
    rows = -(-len(headlines) // columns)
    figure, axes = plt.subplots(rows, columns, figsize=(2 * A4_WIDTH_IN, 3.3 * rows), squeeze=False)
    for ax, (column, label) in zip(axes.flat, headlines):
        base = float(nominal[column])
        ax.set_title(f"{label}: nominal {base:.1f} ms" if np.isfinite(base) else f"{label}: nominal does not engage",
                     fontsize=9, loc="left")
        if not np.isfinite(base):
            engaged = int(np.isfinite(runs[column].astype(float)).sum())
            ax.text(0.5, 0.5, f"no change to show:\n{engaged} of {len(runs)} perturbations engage", ha="center",
                    va="center", transform=ax.transAxes, fontsize=8)
            ax.set_axis_off()
            continue
        deltas = {}
        for factor, group in runs.groupby("factor", sort=False):
            deltas[factor] = {change: float(value) - base for change, value in zip(group["change"], group[column])}
        size = {factor: max((abs(d) if np.isfinite(d) else np.inf) for d in values.values())
                for factor, values in deltas.items()}
        top = sorted(size, key=lambda factor: -size[factor])[:TORNADO_FACTORS][::-1]
        finite = [abs(d) for factor in top for d in deltas[factor].values() if np.isfinite(d)]
        edge = 1.15 * max(finite + [0.05])
        for position, factor in enumerate(top):
            for change, offset in (("-20 %", 0.2), ("+20 %", -0.2)):
                delta = deltas[factor].get(change, np.nan)
                if np.isnan(delta):
                    continue
                stalled = not np.isfinite(delta)
                ax.barh(position + offset, edge if stalled else delta, height=0.38, color=TORNADO_COLOURS[change],
                        hatch="//" if stalled else None, edgecolor="k" if stalled else TORNADO_COLOURS[change], lw=0.5)
        ax.set_yticks(range(len(top)))
        ax.set_yticklabels(top, fontsize=6.5)
        ax.set_xlim(-edge, edge)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlabel("change from nominal [ms]", fontsize=8)
        ax.tick_params(axis="x", labelsize=7)
        ax.grid(axis="x", alpha=0.3)
    for ax in list(axes.flat)[len(headlines):]:
        ax.set_axis_off()
    handles = [Patch(color=TORNADO_COLOURS["-20 %"], label="parameter −20 %"),
               Patch(color=TORNADO_COLOURS["+20 %"], label="parameter +20 %"),
               Patch(facecolor="white", edgecolor="k", hatch="//", label="no longer engages (bar to the edge)")]
    figure.suptitle(f"One-at-a-time ±20 % of every assumed parameter{', ' + title if title else ''}", fontsize=10)
    figure.tight_layout(rect=(0, 0.05, 1, 1))
    figure.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)
    return figure
