"""Drag at the synchroniser against target speed, for one shift or every adjacent shift."""

from __future__ import annotations

import numpy as np
import pandas as pd

from dctsync.cooling import open_clutch_state
from dctsync.reflection import RPM, breakdown, build_drag_model, solve_free_wheel
from dctsync.transmission import Transmission

TEMPERATURES_C = (0.0, 40.0, 60.0)


def drag_curve(transmission: Transmission, target: int, engaged: int, temperature_c: float, output_speed: float, points=200):
    """Free-wheeling speed, breakdowns there and at synchronism, a DataFrame over target speed, and the
    reasons the drag from free-wheeling to synchronism is an extrapolation (``"extrapolation_reasons"``)."""
    from dctsync.plots import speed_grid
    from dctsync.validity import validity_notes

    model = build_drag_model(transmission, target, engaged, output_speed, temperature_c)
    free_wheel = solve_free_wheel(model)
    speeds = speed_grid(model, free_wheel, points)
    return {
        "model": model,
        "free_wheel": free_wheel,
        "at_free_wheel": breakdown(model, free_wheel),
        "at_sync": breakdown(model, model.sleeve_speed),
        "frame": breakdown(model, speeds).to_frame(),
        # the open clutch's oil, its film steady (a drag curve is the steady drag)
        "open_clutch_at_free_wheel": open_clutch_state(model, transmission, free_wheel),
        "open_clutch_at_sync": open_clutch_state(model, transmission, model.sleeve_speed),
        "extrapolation_reasons": validity_notes(transmission, model, free_wheel),
    }


def all_shift_drag(transmission: Transmission, output_speed: float, temperatures=TEMPERATURES_C, points=100):
    """Every adjacent up- and downshift at each temperature: a table and the curves of Figs 6–7.

    The curves run from the free-wheeling speed (0) to synchronism (1). A row computed outside a drag
    model's validity range says so (``extrapolated``, and its ``extrapolation_reasons`` joined by " | ").
    """
    from dctsync.validity import validity_notes

    rows, curves = [], []
    fraction = np.linspace(0.0, 1.0, points)
    for temperature in temperatures:
        for shift in transmission.adjacent_shifts():
            engaged, target = (int(part) for part in shift.split("-"))
            model = build_drag_model(transmission, target, engaged, output_speed, temperature)
            free_wheel = solve_free_wheel(model)
            speeds = free_wheel + fraction * (model.sleeve_speed - free_wheel)
            drag = np.atleast_1d(breakdown(model, speeds).total_nm)
            kind = "upshift" if target > engaged else "downshift"
            rows.append({"shift": shift, "kind": kind, "temperature_c": temperature, "free_wheel_rpm": free_wheel / RPM,
                         "mean_drag_nm": float(drag.mean()), "drag_at_sync_nm": float(drag[-1]),
                         "peak_drag_nm": float(np.abs(drag).max())})
            notes = validity_notes(transmission, model, free_wheel)
            rows[-1].update(extrapolated=bool(notes), extrapolation_reasons=" | ".join(notes))
            curves.append({"shift": shift, "kind": kind, "temperature_c": temperature, "fraction": fraction, "drag": drag})
    return pd.DataFrame(rows), curves


def comparison_figure(curves):
    """Paper Figs 6–7: net drag over synchronisation, upshifts and downshifts, per temperature."""
    import matplotlib.pyplot as plt

    from dctsync.plots import A4_WIDTH_IN, place_legend

    temperatures = sorted({curve["temperature_c"] for curve in curves})
    figure, axes = plt.subplots(2, len(temperatures), figsize=(A4_WIDTH_IN * 1.3, 6.0), sharex=True, squeeze=False)
    for row, kind in enumerate(("upshift", "downshift")):
        for column, temperature in enumerate(temperatures):
            ax = axes[row, column]
            for curve in curves:
                if curve["kind"] == kind and curve["temperature_c"] == temperature:
                    ax.plot(curve["fraction"], curve["drag"], lw=1.5, label=curve["shift"].replace("-", "→"))
            ax.axhline(0.0, color="k", lw=0.5)
            ax.set_title(f"{kind}s, {temperature:g} °C", fontsize=9)
            ax.grid(alpha=0.3)
            if column == 0:
                ax.set_ylabel("net drag [N m]")
            if row == 1:
                ax.set_xlabel("free-wheeling → synchronised [-]")
    figure.tight_layout()
    for index, ax in enumerate(axes.flat):
        place_legend(ax, fontsize=7, draw=index == 0)
    return figure
