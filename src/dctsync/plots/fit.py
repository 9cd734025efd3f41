"""A fit's data against its model, with the residuals below (``dctsync fit --out``).

One figure per measurement file and measured column (:meth:`dctsync.fit.result.FitResult.curves`): the measured
points and the fitted model against the file's abscissa (slip for a clutch drag curve, one colour per pack,
temperature and flow; time for a spin-down or a shift trace), and below them the residuals (measured minus
model) with the band of +- 2 noise scales the fit weighted them by.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from dctsync._units import unit_of
from dctsync.plots.legends import place_legend
from dctsync.plots.style import A4_WIDTH_IN

#: Labels of the measured columns and abscissae, without their unit.
LABELS = {"drag_torque_nm": "open-pack drag torque", "target_speed_rpm": "target gear speed",
          "sleeve_travel_mm": "sleeve travel", "slip_speed_rpm": "slip speed", "time_s": "time"}


def _label(column: str) -> str:
    return f"{LABELS.get(column, column.replace('_', ' '))} [{unit_of(column)}]"


def fit_figure(curve: dict, title: str | None = None):
    """Data against the fitted model (top) and the residuals (bottom) of one file's measured column."""
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(A4_WIDTH_IN, 5.6), sharex=True,
                                         gridspec_kw={"height_ratios": [2.2, 1.0]})
    x, measured, model, residual = (np.asarray(curve[key], dtype=float) for key in ("x", "measured", "model", "residual"))
    groups = np.asarray(curve["groups"])
    names = list(dict.fromkeys(groups.tolist()))
    colours = plt.get_cmap("tab10")
    for number, name in enumerate(names):
        rows = np.flatnonzero(groups == name)
        rows = rows[np.argsort(x[rows], kind="stable")]
        colour = colours(number % 10)
        suffix = f" ({name})" if len(names) > 1 else ""
        top.plot(x[rows], measured[rows], "o", ms=3, color=colour, alpha=0.7, label=f"measured{suffix}")
        top.plot(x[rows], model[rows], "-", lw=1.6, color=colour, label=f"fitted model{suffix}")
        bottom.plot(x[rows], residual[rows], "o", ms=3, color=colour, alpha=0.7, label=f"residual{suffix}")
    scale = curve["noise_scale"]
    bottom.axhspan(-2.0 * scale, 2.0 * scale, color="0.85", zorder=0, label=f"± 2 noise scales ({scale:.3g} {unit_of(curve['channel'])})")
    bottom.axhline(0.0, color="k", lw=0.6)
    top.set_ylabel(_label(curve["channel"]))
    bottom.set_ylabel(f"measured − model [{unit_of(curve['channel'])}]")
    bottom.set_xlabel(_label(curve["abscissa"]))
    top.set_title(title or f"{curve['file']}: {LABELS.get(curve['channel'], curve['channel'])} against the fitted model")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    figure.tight_layout()
    place_legend(top, fontsize=7)
    place_legend(bottom, fontsize=7, draw=False)
    return figure
