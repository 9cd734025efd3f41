"""Figures for engineers: labelled axes with units, legends, readable at A4 width.

Each drag component keeps one colour across every figure (:data:`COMPONENT_COLOURS`).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dctsync.reflection import ABSOLUTE_COMPONENTS, COMPONENT_LABELS, COMPONENTS, RELATIVE_COMPONENTS, RPM  # noqa: E402

A4_WIDTH_IN = 7.5
COMPONENT_COLOURS = dict(zip(COMPONENTS, (
    "#d62728",  # open clutch
    "#ff7f0e",  # concentric shafts
    "#8c564b",  # inter-shaft bearings
    "#7f7f7f",  # support bearings
    "#bcbd22",  # idler bearings
    "#2ca02c",  # tooth friction
    "#1f77b4",  # windage
    "#9467bd",  # cone films
)))
PHASE_COLOURS = {"I": "#f0f0f0", "II": "#dde8f5", "III": "#fde6cf", "IV": "#e3f1dc", "V": "#f6dce6", "VI": "#e8e0f3"}


# ----------------------------------------------------------------------------- legends that cover no data

#: Where :func:`place_legend` tries a legend, in order: the axes' corners and edges, then beside it.
INSIDE_LOCATIONS = ("upper right", "upper left", "lower right", "lower left", "center right", "center left",
                    "upper center", "lower center")


def data_artists(figure):
    """``(axes, artist)`` of every plotted datum: lines, filled areas, bars, markers and images drawn
    in data coordinates. Reference lines (``axhline``, ``axvline``) and phase shading are in axes
    coordinates along one direction and do not count."""
    from matplotlib.collections import Collection
    from matplotlib.image import AxesImage
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    for ax in figure.axes:
        if not ax.get_visible():
            continue
        for artist in (*ax.lines, *ax.collections, *ax.patches, *ax.images):
            # a patch's own transform includes its shape's; its data transform is the one to compare
            transform = artist.get_data_transform() if isinstance(artist, Patch) else artist.get_transform()
            if isinstance(artist, Collection) and len(artist.get_offsets()):
                transform = artist.get_offset_transform()  # scatter markers: placed in data, drawn in points
            if artist.get_visible() and isinstance(artist, (Line2D, Collection, Patch, AxesImage)) \
                    and transform == ax.transData:
                yield ax, artist


def _segments_cross(points, box) -> bool:
    """Any segment between consecutive finite display points meets the box (Liang–Barsky)."""
    start, end = points[:-1], points[1:]
    keep = np.isfinite(start).all(axis=1) & np.isfinite(end).all(axis=1)
    start, end = start[keep], end[keep]
    if not len(start):
        return False
    delta = end - start
    low, high = np.zeros(len(start)), np.ones(len(start))
    for axis, (lower, upper) in enumerate(((box.x0, box.x1), (box.y0, box.y1))):
        for p, q in ((-delta[:, axis], start[:, axis] - lower), (delta[:, axis], upper - start[:, axis])):
            parallel = p == 0
            low = np.where(parallel & (q < 0), 2.0, low)  # parallel and outside: never inside
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = q / p
            low = np.where(~parallel & (p < 0), np.maximum(low, ratio), low)
            high = np.where(~parallel & (p > 0), np.minimum(high, ratio), high)
    return bool(np.any(low <= high))


def _inside(points, box) -> bool:
    finite = points[np.isfinite(points).all(axis=1)]
    return bool(np.any((finite[:, 0] >= box.x0) & (finite[:, 0] <= box.x1) & (finite[:, 1] >= box.y0) & (finite[:, 1] <= box.y1)))


def covers_artist(box, ax, artist) -> bool:
    """Whether the display box ``box`` hides part of ``artist`` as far as it shows inside ``ax``."""
    from matplotlib.collections import PathCollection
    from matplotlib.lines import Line2D
    from matplotlib.path import Path
    from matplotlib.transforms import Bbox

    visible = Bbox.intersection(box, ax.bbox)
    if visible is None or visible.width <= 0 or visible.height <= 0:
        return False
    transform = artist.get_transform()
    if isinstance(artist, PathCollection) and len(artist.get_offsets()):  # scatter markers
        points = artist.get_offset_transform().transform(np.asarray(artist.get_offsets(), dtype=float))
        pad = np.sqrt(np.max(artist.get_sizes(), initial=36.0)) * ax.figure.dpi / 72.0 / 2.0
        return _inside(points, Bbox.from_extents(visible.x0 - pad, visible.y0 - pad, visible.x1 + pad, visible.y1 + pad))
    if isinstance(artist, Line2D):
        points = transform.transform(np.asarray(artist.get_xydata(), dtype=float))
        marker = artist.get_marker() not in (None, "", " ", "None", "none")
        if marker:
            pad = artist.get_markersize() * ax.figure.dpi / 72.0 / 2.0
            if _inside(points, Bbox.from_extents(visible.x0 - pad, visible.y0 - pad, visible.x1 + pad, visible.y1 + pad)):
                return True
        drawn = artist.get_linestyle() not in ("None", "none", "", " ")
        return drawn and (_inside(points, visible) or _segments_cross(points, visible))
    if hasattr(artist, "get_paths"):
        paths = [transform.transform_path(path) for path in artist.get_paths()]
        filled = len(np.atleast_1d(artist.get_facecolor())) > 0
    elif hasattr(artist, "get_path"):
        paths = [transform.transform_path(artist.get_path())]  # a patch's transform includes its shape's
        filled = artist.get_fill()
    else:  # an image
        extent = artist.get_window_extent()
        return Bbox.intersection(extent, visible) is not None
    corners = np.array([[visible.x0, visible.y0], [visible.x1, visible.y0], [visible.x1, visible.y1], [visible.x0, visible.y1]])
    for path in paths:
        vertices = path.vertices
        if _inside(vertices, visible) or _segments_cross(np.vstack([vertices, vertices[:1]]), visible):
            return True
        if filled and Path(vertices).contains_points(corners).any():
            return True
    return False


def covered_data(figure, legend, draw=True) -> list[str]:
    """Labels (or types) of the plotted data that ``legend`` hides; empty when it hides none.

    Checked in display coordinates after a draw (``draw=False``: the figure was drawn since its
    last change), against every axes of ``figure``: a legend beside one panel can cover the next.
    """
    if draw:
        figure.canvas.draw()
    box = legend.get_window_extent(figure.canvas.get_renderer())
    return [artist.get_label() or type(artist).__name__ for ax, artist in data_artists(figure)
            if covers_artist(box, ax, artist)]


def place_legend(ax, handles=None, labels=None, outside=None, draw=True, **options):
    """A legend of ``ax`` that covers no plotted data of its figure.

    The first free place of :data:`INSIDE_LOCATIONS`, else beside the axes: right of it and of a
    twin axis's labels, or ``outside = (loc, bbox_to_anchor)`` in axes fractions. Call it once the
    figure's layout is final (after ``tight_layout``): the check is made on the drawn figure
    (``draw=False``: drawn already, for the second legend of a figure; a legend moves no data).
    """
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    figure = ax.figure
    if draw:
        figure.canvas.draw()  # final limits and positions
    for loc in INSIDE_LOCATIONS:
        legend = ax.legend(handles, labels, loc=loc, **options)
        if not covered_data(figure, legend, draw=False):
            return legend
    if outside is None:
        renderer = figure.canvas.get_renderer()
        twins = [other for other in figure.axes if other is not ax and other.bbox.bounds == ax.bbox.bounds]
        right = max([ax.bbox.x1] + [twin.get_tightbbox(renderer).x1 for twin in twins])
        outside = ("upper left", ((right - ax.bbox.x0) / ax.bbox.width + 0.02, 1.0))
    return ax.legend(handles, labels, loc=outside[0], bbox_to_anchor=outside[1], **options)


def save(figure, path, fmt=None) -> None:
    """Write ``figure`` to ``path`` (format ``fmt``, else from the suffix) and close it."""
    try:
        figure.savefig(path, dpi=150, bbox_inches="tight", format=fmt)
    finally:
        plt.close(figure)


def stacked_drag(ax, speed_rpm, components: dict, title=""):
    """Stack positive and negative component torques separately against speed."""
    positive = np.zeros_like(speed_rpm, dtype=float)
    negative = np.zeros_like(speed_rpm, dtype=float)
    for name in COMPONENTS:
        values = np.asarray(components[name], dtype=float)
        if not np.any(np.abs(values) > 1e-9):
            continue
        up, down = np.clip(values, 0, None), np.clip(values, None, 0)
        if up.any():
            ax.fill_between(speed_rpm, positive, positive + up, color=COMPONENT_COLOURS[name], alpha=0.85, lw=0,
                            label=COMPONENT_LABELS[name])
            positive = positive + up
        if down.any():
            ax.fill_between(speed_rpm, negative, negative + down, color=COMPONENT_COLOURS[name], alpha=0.85, lw=0,
                            label=None if up.any() else COMPONENT_LABELS[name])
            negative = negative + down
    ax.plot(speed_rpm, positive + negative, color="k", lw=1.5, label="net drag")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_title(title)
    ax.grid(alpha=0.3)


def drag_against_speed(frame, sleeve_speed_rpm, free_wheel_rpm, title):
    """Reflected drag against target-gear speed, stacked by component (``dctsync drag --plot``)."""
    figure, ax = plt.subplots(figsize=(A4_WIDTH_IN, 4.2))
    speeds = frame["target_speed_rpm"].to_numpy()
    stacked_drag(ax, speeds, {name: frame[f"{name}_nm"].to_numpy() for name in COMPONENTS}, title)
    ax.axvline(sleeve_speed_rpm, color="k", ls="--", lw=1, label=f"synchronised ({sleeve_speed_rpm:.0f} rpm)")
    if free_wheel_rpm is not None:
        ax.axvline(free_wheel_rpm, color="tab:red", ls=":", lw=1.5, label=f"free-wheeling ({free_wheel_rpm:.0f} rpm)")
    ax.set_xlabel("target gear speed [rpm]")
    ax.set_ylabel("drag at the synchroniser [N m]\n(positive accelerates the gear)")
    place_legend(ax, fontsize=7, ncol=2)
    return figure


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


def component_datasheet(curves, title="Drag models of the reference components"):
    """One panel per drag source against speed at several temperatures (``dctsync components``).

    ``curves``: ``{panel title: (x label, x values, {temperature label: torque array})}``.
    """
    panels = len(curves)
    columns = 2
    rows = (panels + 1) // columns
    figure, axes = plt.subplots(rows, columns, figsize=(A4_WIDTH_IN, 2.6 * rows))
    for ax, (name, (xlabel, x, series)) in zip(np.ravel(axes), curves.items()):
        logarithmic = spans_decades(series.values())
        for label, values in series.items():
            values = np.asarray(values, dtype=float)
            ax.plot(x, np.where(values > 0, values, np.nan) if logarithmic else values, lw=1.5, label=label)
        if logarithmic:
            ax.set_yscale("log")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel("torque [N m]" + (", log scale" if logarithmic else ""), fontsize=8)
        ax.grid(alpha=0.3, which="both" if logarithmic else "major")
    for ax in np.ravel(axes)[panels:]:
        ax.set_visible(False)
    figure.suptitle(title)
    figure.tight_layout()
    for index, ax in enumerate(np.ravel(axes)[:panels]):
        place_legend(ax, fontsize=7, draw=index == 0)
    return figure


def spans_decades(series) -> bool:
    """Whether positive curves reach peaks more than a decade apart (one panel wants a log axis).

    A curve that starts from zero (a drag at no slip) spans decades by itself; what flattens one
    curve under another is the ratio of their peaks, as the 17 N m cold clutch against ~1 N m warm.
    """
    arrays = [np.asarray(values, dtype=float) for values in series]
    if not arrays or any(np.nanmin(values) < 0 for values in arrays):
        return False
    peaks = [np.nanmax(values) for values in arrays]
    return min(peaks) > 0 and max(peaks) / min(peaks) > 10.0


def speed_grid(model, free_wheel, points=200):
    """Target speeds spanning the free-wheeling and the synchronised speed with margins [rad/s]."""
    low = min(free_wheel, model.sleeve_speed)
    high = max(free_wheel, model.sleeve_speed)
    margin = 0.15 * (high - low) + 20.0 * RPM
    return np.linspace(max(0.0, low - margin), high + margin, points)


# ----------------------------------------------------------------------------- the paper's study (dctsync reproduce)

#: Colours of the oil temperatures in the temperature study, cold to warm.
TEMPERATURE_COLOURS = {-20.0: "#08306b", 0.0: "#2171b5", 20.0: "#41ab5d", 40.0: "#fd8d3c", 60.0: "#d62728"}


def shift_colours(shifts) -> dict:
    """One colour per shift name (``"4-3"``), stable across the figures of one study."""
    palette = plt.get_cmap("tab10").colors
    return {shift: palette[i % len(palette)] for i, shift in enumerate(shifts)}


def _arrow(shift: str) -> str:
    return shift.replace("-", "→")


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


#: Colour of each label of a sizing's feasible region (dctsync.design.sizing_result.REGION_LABELS).
REGION_COLOURS = {"feasible": "#b7e1a1", "blocking_margin": "#c5b0d5", "engaged": "#bdbdbd",
                  "engagement_time": "#fdd0a2", "specific_friction_work": "#fc9272", "mean_friction_power": "#d6616b"}
REGION_NAMES = {"feasible": "meets every requirement", "blocking_margin": "blocking margin T_C/T_I too small",
                "engaged": "not engaged (stall, block-out, clash)", "engagement_time": "engagement too slow",
                "specific_friction_work": "friction work too high", "mean_friction_power": "friction power too high"}


def sizing_region(region: dict, requirements=None):
    """Feasible region of one synchroniser over sleeve force × mean cone diameter, the optimum marked.

    Each cell is shaded by the first requirement it fails in any of the synchroniser's cases (shifts
    × temperatures), the other design variables at the optimum (the chamfer follows the diameter as
    in the search). The legend sits outside the axes, covering no data.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from dctsync.design.sizing_result import REGION_LABELS

    forces, diameters, label = region["sleeve_force_n"], region["mean_cone_diameter_mm"], region["label"]
    figure, ax = plt.subplots(figsize=(A4_WIDTH_IN, 0.55 * A4_WIDTH_IN))
    colours = ListedColormap([REGION_COLOURS[name] for name in REGION_LABELS])
    ax.pcolormesh(forces, diameters, label, cmap=colours, vmin=-0.5, vmax=len(REGION_LABELS) - 0.5, shading="nearest")
    force, diameter = region["optimum"]
    ax.plot([force], [diameter], marker="*", markersize=14, color="black", linestyle="none")
    ax.set_xscale("log")
    ax.set_xlabel("sleeve force [N]")
    ax.set_ylabel("mean cone diameter [mm]")
    shifts = ", ".join(region["shifts"])
    temperatures = ", ".join(f"{t:g}" for t in region["temperatures_c"])
    ax.set_title(f"Gear {region['gear']} synchroniser ({region['n_cones']} cones, cone angle {region['cone_angle_deg']:.2f}°): "
                 f"shifts {shifts} at {temperatures} °C", fontsize=9)
    present = [name for k, name in enumerate(REGION_LABELS) if np.any(label == k)]
    handles = [Patch(facecolor=REGION_COLOURS[name], edgecolor="none", label=REGION_NAMES[name]) for name in present]
    handles.append(plt.Line2D([], [], marker="*", markersize=12, color="black", linestyle="none",
                              label=f"sized: {force:.0f} N, {diameter:.1f} mm"))
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    figure.tight_layout()
    return figure
