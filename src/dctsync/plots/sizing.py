"""The feasible region of a sized synchroniser over sleeve force and mean cone diameter (``dctsync size --plot``).

Each cell is coloured by the first requirement it fails (:data:`REGION_COLOURS`, :data:`REGION_NAMES`),
the sized design marked.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from dctsync.plots.style import A4_WIDTH_IN

#: Colour of each label of a sizing's feasible region (dctsync.design.sizing_result.REGION_LABELS).
REGION_COLOURS = {"feasible": "#b7e1a1", "blocking_margin": "#c5b0d5", "engaged": "#bdbdbd",
                  "engagement_time": "#fdd0a2", "specific_friction_work": "#fc9272", "mean_friction_power": "#d6616b",
                  "dog_peak_contact_force": "#9ecae1", "second_bump_ratio": "#6baed6"}
REGION_NAMES = {"feasible": "meets every requirement", "blocking_margin": "blocking margin T_C/T_I too small",
                "engaged": "not engaged (stall, block-out, clash)", "engagement_time": "engagement too slow",
                "specific_friction_work": "friction work too high", "mean_friction_power": "friction power too high",
                "dog_peak_contact_force": "second-bump peak force too high",
                "second_bump_ratio": "second bump too high against the synchronising force"}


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
