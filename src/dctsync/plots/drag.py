"""Drag against speed: the stacked components of ``dctsync drag --plot`` and the component datasheet.

:func:`drag_against_speed` stacks each component's reflected drag against the target gear's speed
(:func:`speed_grid` spans the free-wheeling and the synchronised speed); :func:`component_datasheet`
draws one panel per drag source at several temperatures (``dctsync components``).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from dctsync.plots.legends import place_legend
from dctsync.plots.style import A4_WIDTH_IN, COMPONENT_COLOURS
from dctsync.reflection import COMPONENT_LABELS, COMPONENTS, RPM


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
