"""Beyond the paper: the cold-oil engagement of two linings side by side (``dctsync reproduce``, issue 24).

The paper gives every ring one constant cone friction (0.1, Table 3). This study runs the 4→3 downshift of the
reproduction's ``corrected`` transmission (its fitted sleeve force, sleeve at 1500 rpm) at 0 and 40 °C with
every ring on the material law (:mod:`dctsync.cone_friction`, docs/cone-friction.md) of brass and of carbon,
beside the constant law of the paper. Each run starts from the free-wheeling speed of its own oil temperature
(as ``dctsync shift`` does; the paper's Fig 12 keeps the 40 °C start instead), so that the cold oil's drag acts
both before and during the engagement. The material laws' parameters are assumed, not measured (their
``source`` strings in ``data/cone_materials.toml``); the comparison shows what the laws imply, not a measured
difference between linings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from dctsync.cone_friction import friction_coefficients, speed_matching_range
from dctsync.shift import simulate_shift
from dctsync.shift_result import ShiftResult
from dctsync.studies.evidence import DOWNSHIFT, speed_matching_rows
from dctsync.transmission import Transmission

#: The two linings compared, each on its material law.
LININGS = ("brass", "carbon")
#: Oil temperatures [°C]: cold oil and the paper's study temperature.
LINING_TEMPERATURES_C = (0.0, 40.0)
#: The label of the paper's constant friction, the reference row of each temperature.
PAPER_LINING = "constant (paper)"
#: The table's file (a CSV of its own: no other file of the reproduction changes).
TABLE_FILE = "linings_4_3_cold_oil.csv"
#: The figure's stem (with its CSV of the plotted traces).
FIGURE_STEM = "fig14_linings_4_3_cold_oil"
LAW = "gears.*.synchroniser.cone_friction_law"
MATERIAL = "gears.*.synchroniser.cone_material"


@dataclass
class LiningRun:
    """One run of the study: the lining's label, its transmission, the oil temperature [°C] and the result."""

    lining: str
    transmission: Transmission
    temperature_c: float
    result: ShiftResult

    @property
    def synchroniser(self):
        return self.transmission.gear(self.result.target_gear).synchroniser


def lining_transmissions(transmission: Transmission) -> dict[str, Transmission]:
    """``{label: transmission}``: the paper's constant law (``transmission`` as given), then each of :data:`LININGS`
    on its material law at every ring."""
    out = {PAPER_LINING: transmission}
    for material in LININGS:
        out[f"{material} law"] = transmission.with_values({LAW: "material", MATERIAL: material})
    return out


def run_linings(transmission: Transmission, sleeve_speed_rpm: float = 1500.0, on_run=None) -> list[LiningRun]:
    """The 4→3 at each of :data:`LINING_TEMPERATURES_C` for each lining of :func:`lining_transmissions`, in that
    order (traces kept). ``on_run(label)`` is called before each run (a progress bar)."""
    runs = []
    for lining, variant in lining_transmissions(transmission).items():
        for temperature in LINING_TEMPERATURES_C:
            if on_run is not None:
                on_run(f"{lining}, {temperature:g} °C")
            runs.append(LiningRun(lining, variant, temperature,
                                  simulate_shift(variant, DOWNSHIFT, temperature, sleeve_speed_rpm)))
    return runs


def linings_table(runs: list[LiningRun]) -> pd.DataFrame:
    """One row per run: the law, the start, the outcome, speed-matching and engagement times [s], the range of the
    dynamic cone friction over speed matching [-] and the friction work (J and J/mm²)."""
    rows = []
    for run in runs:
        m, sync = run.result.metrics, run.synchroniser
        low, high = speed_matching_range(sync, run.temperature_c, m, run.result.final_slip_rpm)
        rows.append({
            "lining": run.lining, "cone_friction_law": sync.cone_friction_law,
            "cone_material": sync.cone_material, "temperature_c": run.temperature_c,
            "sleeve_force_n": m["sleeve_force_n"], "initial_target_speed_rpm": m["initial_target_speed_rpm"],
            "outcome": run.result.outcome, "final_phase": run.result.final_phase,
            "speed_matching_time_s": m["speed_matching_time_s"],
            "engagement_time_s": m["engagement_time_s"], "lowest_friction": low, "highest_friction": high,
            "cone_friction_work_j": m["cone_friction_work_j"],
            "specific_friction_work_j_mm2": m["specific_friction_work_j_mm2"],
        })
    return pd.DataFrame(rows)


def friction_over_time(run: LiningRun) -> pd.DataFrame:
    """The run's trace (time, speeds) with the dynamic cone friction [-] of each speed-matching row: the law at the
    row's sliding speed and actuator force (what the engine integrates with); empty outside speed matching."""
    trace = run.result.trace
    frame = trace[["time_s", "phase", "target_speed_rpm", "sleeve_speed_rpm"]].copy()
    frame["cone_friction"] = math.nan
    rows = speed_matching_rows(trace)
    if len(rows):
        sync = run.synchroniser
        sliding = (rows["target_speed_rpm"] - rows["sleeve_speed_rpm"]).abs().to_numpy() * math.pi / 30.0
        frame.loc[rows.index, "cone_friction"] = friction_coefficients(
            sync, sliding * sync.mean_cone_radius, run.temperature_c, rows["actuator_force_n"].to_numpy())
    frame.insert(0, "temperature_c", run.temperature_c)
    frame.insert(0, "lining", run.lining)
    return frame


def in_ms(table: pd.DataFrame) -> pd.DataFrame:
    """The table with its times also in ms, for the report's people-facing table."""
    return table.assign(speed_matching_time_ms=table["speed_matching_time_s"] * 1e3,
                        engagement_time_ms=table["engagement_time_s"] * 1e3,
                        specific_friction_work_mj_mm2=table["specific_friction_work_j_mm2"] * 1e3)


def finding(table: pd.DataFrame) -> str:
    """One sentence per oil temperature: how much sooner (or later) carbon synchronises than brass, and the
    change of the friction work, from the runs."""
    sentences = []
    for temperature in LINING_TEMPERATURES_C:
        at = table[table["temperature_c"] == temperature].set_index("cone_material")
        at = at[at["cone_friction_law"] == "material"]
        if not {"brass", "carbon"} <= set(at.index):
            continue
        brass, carbon = at.loc["brass"], at.loc["carbon"]
        times = (brass["speed_matching_time_s"], carbon["speed_matching_time_s"])
        if not all(math.isfinite(t) for t in times):
            sentences.append(f"At {temperature:g} °C a lining does not synchronise ({brass['outcome']} with brass, "
                             f"{carbon['outcome']} with carbon).")
            continue
        change = (times[1] - times[0]) / times[0]
        work = (carbon["cone_friction_work_j"] - brass["cone_friction_work_j"]) / brass["cone_friction_work_j"]
        sentences.append(f"At {temperature:g} °C carbon synchronises in {times[1] * 1e3:.2f} ms against brass's "
                         f"{times[0] * 1e3:.2f} ms ({change:+.1%}), its friction work {work:+.1%}.")
    return " ".join(sentences)


def _ms(value: float) -> str:
    return f"{value * 1e3:.1f} ms" if math.isfinite(value) else "not reached"


def caption(table: pd.DataFrame) -> str:
    """What the figure shows, with the numbers of the runs (beyond the paper)."""
    parts = []
    for temperature in LINING_TEMPERATURES_C:
        at = table[table["temperature_c"] == temperature].set_index("lining")
        parts.append(f"At {temperature:g} °C: " + ", ".join(
            f"{lining} {_ms(row['speed_matching_time_s'])} to synchronism, engaged at {_ms(row['engagement_time_s'])}"
            for lining, row in at.iterrows()))
    return ("Beyond the paper: the 4→3 downshift with every ring on the brass and the carbon material law "
            "(docs/cone-friction.md; assumed parameters, no measured curve) beside the paper's constant 0.1, each "
            "from the free-wheeling speed of its own oil temperature. " + ". ".join(parts) + ". The lower panel is "
            "the friction coefficient each speed-matching step used; the table in the report gives the friction "
            f"work ({TABLE_FILE}).")
