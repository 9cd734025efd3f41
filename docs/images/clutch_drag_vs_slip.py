"""Open-clutch drag against slip (docs/models.md): reference odd pack, 0/20/40 C, two flows; rig (drum = slip) and DCT (drum 1620 rpm)."""
import math, numpy as np
import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
from dctsync.transmission import reference_transmission
from dctsync.drag.clutch import clutch_pack_drag
RPM = math.pi / 30; L = 1e-3 / 60
t = reference_transmission(); c = t.clutches["odd"]
ri, ro, h = c.inner_radius_mm / 1e3, c.outer_radius_mm / 1e3, c.clearance_mm / 1e3
pumping, shear, _ = c.groove_factors(); mist = t.gear_medium.dynamic_viscosity
slips = np.linspace(10, 3000, 300)
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=False)
rows = []
for temp, col in ((0, "C0"), (20, "C1"), (40, "C2")):
    oil = t.fluid_model.properties(float(temp))
    for flow, ls in ((0.1, "-"), (1.0, "--")):
        for ax, drum_rpm, title in ((axes[0], None, "rig: drum = slip, hub at rest"), (axes[1], 1620.0, "DCT: drum at 1620 rpm")):
            drum = slips * RPM if drum_rpm is None else np.full_like(slips, drum_rpm * RPM)
            T = clutch_pack_drag(slips * RPM, ri, ro, h, c.n_interfaces, flow * L, oil.density, oil.dynamic_viscosity,
                                 oil.surface_tension, math.radians(c.contact_angle_deg), mist, drum, "corrected", pumping, shear)
            ax.plot(slips, T, color=col, ls=ls, label=f"{temp} °C, {flow:g} L/min")
            ax.set_title(title)
            for s in (555, 1000, 2000):
                k = np.argmin(abs(slips - s))
                rows.append((title.split(":")[0], temp, flow, int(slips[k]), float(T[k])))
            rows.append((title.split(":")[0], temp, flow, "max at", f"{slips[np.argmax(T)]:.0f} rpm, {T.max():.2f} N m"))
for ax in axes:
    ax.set_xlabel("slip speed [rpm]"); ax.set_ylabel("open-clutch drag, odd pack [N m]"); ax.set_yscale("log"); ax.grid(alpha=.3)
axes[1].legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
fig.suptitle(f"Reference odd pack ({c.n_interfaces} gaps, {c.clearance_mm:g} mm, {c.grooves.pattern} grooves), corrected variant, steady films; the flow into the pack held at the value shown")
fig.tight_layout(); fig.savefig(str(__import__("pathlib").Path(__file__).with_suffix(".png")), dpi=110)
