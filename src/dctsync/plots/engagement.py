"""One engagement over time: its phases shaded, the speeds, the drag by component and the sleeve's forces.

:func:`engagement_figure` (``dctsync shift --plot``) stacks the panels; the paper's Figs 8/10
(:func:`engagement_speeds_figure`) and 9/11 (:func:`engagement_drag_figure`) and Fig 13
(:func:`shift_force_figure`) of the reproduction show parts of it.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from dctsync.plots.legends import place_legend
from dctsync.plots.style import A4_WIDTH_IN, COMPONENT_COLOURS, PHASE_COLOURS, _arrow
from dctsync.reflection import ABSOLUTE_COMPONENTS, COMPONENT_LABELS, RELATIVE_COMPONENTS


def _shade_phases(ax, trace, labels_above=False):
    """Shade each phase of ``trace`` and name it at the top of ``ax``: inside the axes, or just above
    them (``labels_above``), where no legend inside the axes can cover the names."""
    phases = trace["phase"].to_numpy()
    times = trace["time_s"].to_numpy() * 1000.0
    start = 0
    for i in range(1, len(phases) + 1):
        if i == len(phases) or phases[i] != phases[start]:
            label = phases[start]
            ax.axvspan(times[start], times[min(i, len(phases) - 1)], color=PHASE_COLOURS.get(label, "#ffffff"), lw=0, zorder=0)
            middle = 0.5 * (times[start] + times[min(i, len(phases) - 1)])
            ax.text(middle, 1.005 if labels_above else 0.98, label, transform=ax.get_xaxis_transform(), ha="center",
                    va="bottom" if labels_above else "top", fontsize=7)
            start = i


def speeds_panel(ax, trace, labels_above=False):
    """Target and sleeve speeds with the sleeve displacement on a twin axis, phases shaded (their names
    above the axes with ``labels_above``, see :func:`_shade_phases`).

    Returns the twin axis; the legend (both axes) is left to the caller.
    """
    time_ms = trace["time_s"].to_numpy() * 1000.0
    _shade_phases(ax, trace, labels_above)
    ax.plot(time_ms, trace["target_speed_rpm"], color="tab:blue", lw=1.6, label="target gear")
    ax.plot(time_ms, trace["sleeve_speed_rpm"], color="k", ls="--", lw=1.2, label="sleeve")
    ax.set_ylabel("speed [rpm]")
    travel = ax.twinx()
    travel.plot(time_ms, trace["sleeve_position_mm"], color="tab:green", lw=1.2, label="sleeve displacement")
    travel.set_ylabel("sleeve displacement [mm]", color="tab:green")
    return travel


def _joint_legend(ax, twin, **options):
    """One legend for an axes and its twin; with ``loc`` where it says, else where it hides no data."""
    handles, labels = ax.get_legend_handles_labels()
    extra_handles, extra_labels = twin.get_legend_handles_labels()
    if "loc" in options:
        return ax.legend(handles + extra_handles, labels + extra_labels, **options)
    return place_legend(ax, handles + extra_handles, labels + extra_labels, **options)


def force_travel_panel(ax, trace):
    """Actuator force and the chamfers' contact force on the sleeve against its travel (rig view).

    The contact force stands at the ring chamfers' station through speed matching (the synchronising
    force: a vertical line, the sleeve does not move in III), falls as the ring unblocks and rises
    again on the dog chamfers (the second bump); :func:`force_time_panel` shows the same forces over
    time. The legend is left to the caller (:func:`place_legend`, once the layout is final).
    """
    travel = trace["sleeve_position_mm"].to_numpy()
    ax.plot(travel, trace["actuator_force_n"], color="0.45", lw=1.2, ls="--", label="actuator force")
    ax.plot(travel, trace["sleeve_contact_force_n"], color="tab:red", lw=1.5, label="contact force (ring / dog chamfers)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("sleeve travel [mm]")
    ax.set_ylabel("force on the sleeve [N]")
    ax.grid(alpha=0.3)


def force_time_panel(ax, trace):
    """Actuator and contact force on the sleeve against time, phases shaded: the synchronising
    plateau (III), the unblocking (IV) and the second bump on the dog chamfers (VI), which the
    force–travel view stacks on one travel. The legend is left to the caller."""
    time_ms = trace["time_s"].to_numpy() * 1000.0
    _shade_phases(ax, trace, labels_above=True)
    ax.plot(time_ms, trace["actuator_force_n"], color="0.45", lw=1.2, ls="--", label="actuator force")
    ax.plot(time_ms, trace["sleeve_contact_force_n"], color="tab:red", lw=1.5, label="contact force (ring / dog chamfers)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_ylabel("force on the sleeve [N]")
    ax.grid(alpha=0.3)


def engagement_figure(result, title=None):
    """Speeds and sleeve travel over phases (Figs 8/10 view) above the drag by component and mode (Figs 9/11),
    the sleeve's forces over time and against its travel."""
    trace = result.trace
    time_ms = trace["time_s"].to_numpy() * 1000.0
    figure, (top, absolute, relative, timed, forces) = plt.subplots(
        5, 1, figsize=(A4_WIDTH_IN, 14.0), gridspec_kw={"height_ratios": [1.3, 1, 1, 1, 1]})
    for ax in (absolute, relative, timed):
        ax.sharex(top)
    for ax in (top, absolute, relative):
        ax.tick_params(labelbottom=False)
    force_travel_panel(forces, trace)
    force_time_panel(timed, trace)
    travel = speeds_panel(top, trace, labels_above=True)
    top.set_title(title or f"{result.shift} shift at {result.temperature_c:g} °C: {result.outcome}", pad=14)
    for ax, names, label in ((absolute, ABSOLUTE_COMPONENTS, "absolute drag [N m]"),
                             (relative, RELATIVE_COMPONENTS, "relative (slip) drag [N m]")):
        _shade_phases(ax, trace, labels_above=True)
        for name in names:
            values = trace[f"{name}_nm"].to_numpy()
            if np.any(np.abs(values) > 1e-9):
                ax.plot(time_ms, values, color=COMPONENT_COLOURS[name], lw=1.4, label=COMPONENT_LABELS[name])
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    relative.plot(time_ms, trace["net_drag_nm"], color="k", lw=1.0, ls=":", label="net drag")
    timed.set_xlabel("time [ms]")
    figure.tight_layout()
    _joint_legend(top, travel, fontsize=7)
    for ax in (absolute, relative):
        place_legend(ax, fontsize=7, ncol=2, draw=False)
    for ax in (timed, forces):  # one column fits between the force levels, inside the axes
        place_legend(ax, fontsize=7, draw=False)
    return figure


def shift_force_figure(result, title=None):
    """The sleeve's forces of one engagement as a rig records them: over time (phases shaded) and
    against the sleeve's travel, actuator force dashed and the chamfers' contact force solid."""
    figure, (timed, travel) = plt.subplots(2, 1, figsize=(A4_WIDTH_IN, 6.5))
    force_time_panel(timed, result.trace)
    timed.set_xlabel("time from sleeve start [ms]")
    timed.set_title(title or f"{_arrow(result.shift)} shift at {result.temperature_c:g} °C: sleeve forces", fontsize=10, pad=14)
    force_travel_panel(travel, result.trace)
    figure.tight_layout()
    for ax in (timed, travel):
        place_legend(ax, fontsize=7, draw=False)
    return figure


def engagement_speeds_figure(result, title=None):
    """Paper Figs 8/10: speeds and sleeve displacement over the phases, then net drag and clutch slip.

    The upper panel of :func:`engagement_figure` with, below it, the net drag that the speeds
    respond to and the open clutch's slip that drives most of it.
    """
    trace = result.trace
    time_ms = trace["time_s"].to_numpy() * 1000.0
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(A4_WIDTH_IN, 7.0), sharex=True,
                                         gridspec_kw={"height_ratios": [1.3, 1]})
    travel = speeds_panel(top, trace)
    _joint_legend(top, travel, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.04), ncol=3, frameon=False)
    top.set_title(title or f"{_arrow(result.shift)} shift at {result.temperature_c:g} °C: {result.outcome}", fontsize=10)
    top.text(0.01, 0.02, "(a)", transform=top.transAxes, fontsize=8)
    _shade_phases(bottom, trace)
    bottom.plot(time_ms, trace["net_drag_nm"], color="k", lw=1.5, label="net drag")
    bottom.axhline(0.0, color="k", lw=0.5)
    bottom.set_ylabel("net drag [N m]\n(positive accelerates the gear)")
    bottom.set_xlabel("time from sleeve start [ms]")
    bottom.grid(alpha=0.3)
    slip = bottom.twinx()
    slip.plot(time_ms, trace["clutch_slip_rpm"], color=COMPONENT_COLOURS["open_clutch"], ls="--", lw=1.2,
              label="open-clutch slip (engine − open shaft)")
    slip.set_ylabel("clutch slip [rpm]", color=COMPONENT_COLOURS["open_clutch"])
    _joint_legend(bottom, slip, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    bottom.text(0.01, 0.02, "(b)", transform=bottom.transAxes, fontsize=8)
    figure.tight_layout()
    return figure


def engagement_drag_figure(result, title=None):
    """Paper Figs 9/11: drag by component over the engagement, absolute modes above relative ones.

    The lower panels of :func:`engagement_figure`, each with its mode's total, and the net drag in
    the relative panel.
    """
    trace = result.trace
    time_ms = trace["time_s"].to_numpy() * 1000.0
    figure, (absolute, relative) = plt.subplots(2, 1, figsize=(A4_WIDTH_IN, 7.2), sharex=True)
    panels = ((absolute, ABSOLUTE_COMPONENTS, "absolute_nm", "(a) absolute (speed) modes", "absolute drag [N m]"),
              (relative, RELATIVE_COMPONENTS, "relative_nm", "(b) relative (slip) modes", "relative drag [N m]"))
    for ax, names, total, heading, label in panels:
        _shade_phases(ax, trace)
        for name in names:
            values = trace[f"{name}_nm"].to_numpy()
            if np.any(np.abs(values) > 1e-9):
                ax.plot(time_ms, values, color=COMPONENT_COLOURS[name], lw=1.5, label=COMPONENT_LABELS[name])
        ax.plot(time_ms, trace[total].to_numpy(), color="k", lw=1.0, ls="--", label="sum of this mode")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(label)
        ax.set_title(heading, fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    relative.plot(time_ms, trace["net_drag_nm"], color="k", lw=1.2, ls=":", label="net drag (both modes)")
    absolute.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.04), frameon=False)
    relative.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    relative.set_xlabel("time from sleeve start [ms]")
    figure.suptitle(title or f"Drag at the synchroniser by component, {_arrow(result.shift)} at {result.temperature_c:g} °C "
                    "(positive accelerates the gear)", fontsize=10)
    figure.tight_layout()
    return figure
