"""The worked example's measurement files of docs/fit.md: SYNTHETIC data, made by the model, not measured.

dctsync's reference transmission with three values changed to stated "true" ones (:data:`TRUE_VALUES`) predicts
an open-clutch drag curve, a spin-down and a shift trace (:mod:`dctsync.fit.predictions`, the functions the fit
compares with); Gaussian noise of stated standard deviations (:data:`NOISE`) drawn with seed :data:`SEED` is
added. The files say so in their first comment lines. ``dctsync fit`` should give the true values back within its
intervals (docs/fit.md walks through it).

Run ``python examples/fit_synthetic_data.py [FOLDER]`` (default: the bundled ``src/dctsync/data/fit_example``);
the same seed writes the same bytes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from dctsync.fit import predictions
from dctsync.fit.measurements import Measurement
from dctsync.reflection import free_wheel_speed_rpm
from dctsync.transmission import reference_transmission

#: The values the synthetic "rig" has (the reference has 0.15 mm, 0.1 L/min and 0.1).
TRUE_VALUES = {"clutches.odd.clearance_mm": 0.12, "clutches.odd.cooling.open_flow_l_min": 0.3,
               "gears.2.synchroniser.cone_friction": 0.09}
#: Standard deviation of the noise added to each measured column, in its unit.
NOISE = {"clutch_drag": {"drag_torque_nm": 0.02}, "spin_down": {"target_speed_rpm": 2.0},
         "shift_trace": {"target_speed_rpm": 3.0, "sleeve_travel_mm": 0.02, "sleeve_force_n": 2.0}}
SEED = 23
#: The operating conditions of each file.
CLUTCH_TEMPERATURES_C = (20.0, 40.0, 80.0)
CLUTCH_SLIPS_RPM = np.linspace(50.0, 3000.0, 30)
SPIN_DOWN = {"shift": "4-3", "output_speed_rpm": 1500.0, "temperature_c": 40.0, "start_rpm": 2500.0,
             "times_s": np.linspace(0.0, 4.0, 110)}
SHIFT_TRACE = {"shift": "4-3", "sleeve_speed_rpm": 1500.0, "temperature_c": 40.0, "times_s": np.linspace(0.0, 0.06, 150)}
DEFAULT_FOLDER = Path(__file__).resolve().parents[1] / "src" / "dctsync" / "data" / "fit_example"


def _header(kind: str) -> str:
    truth = ", ".join(f"{path} = {value:g}" for path, value in TRUE_VALUES.items())
    noise = ", ".join(f"{column} {value:g}" for column, value in NOISE[kind].items())
    return (f"# SYNTHETIC {kind} data made by dctsync's model (examples/fit_synthetic_data.py), not measured.\n"
            f"# The reference transmission with {truth}; Gaussian noise of standard deviation {noise} (seed {SEED}).\n")


def _write(path: Path, kind: str, columns: dict) -> None:
    names = list(columns)
    lines = [",".join(names)]
    for row in range(len(columns[names[0]])):
        lines.append(",".join(value[row] if isinstance(value[row], str) else f"{value[row]:.6g}"
                              for value in (columns[name] for name in names)))
    path.write_text(_header(kind) + "\n".join(lines) + "\n", encoding="utf-8")


def main(folder=DEFAULT_FOLDER) -> dict:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(SEED)
    truth = reference_transmission().with_values(TRUE_VALUES)

    slip = np.tile(CLUTCH_SLIPS_RPM, len(CLUTCH_TEMPERATURES_C))
    temperature = np.repeat(CLUTCH_TEMPERATURES_C, CLUTCH_SLIPS_RPM.size)
    drag = Measurement("clutch_drag", folder / "clutch_drag.csv", {"slip_speed_rpm": slip, "temperature_c": temperature,
                                                                    "drag_torque_nm": np.zeros_like(slip)},
                       text={"pack": np.array(["odd"] * slip.size)})
    torque = predictions.clutch_drag(truth, drag) + rng.normal(0.0, NOISE["clutch_drag"]["drag_torque_nm"], slip.size)
    _write(drag.path, "clutch_drag", {"slip_speed_rpm": slip, "temperature_c": temperature, "drag_torque_nm": torque,
                                      "pack": ["odd"] * slip.size})

    times = SPIN_DOWN["times_s"]
    base = {"time_s": times, "target_speed_rpm": np.zeros_like(times),
            "output_speed_rpm": np.full(times.size, SPIN_DOWN["output_speed_rpm"]),
            "temperature_c": np.full(times.size, SPIN_DOWN["temperature_c"])}
    spin = Measurement("spin_down", folder / "spin_down.csv", base, text={"shift": SPIN_DOWN["shift"]})
    speed = predictions.spin_down(truth, spin, SPIN_DOWN["start_rpm"])
    speed = speed + rng.normal(0.0, NOISE["spin_down"]["target_speed_rpm"], times.size)
    _write(spin.path, "spin_down", {**base, "target_speed_rpm": speed, "shift": [SPIN_DOWN["shift"]] * times.size})

    times = SHIFT_TRACE["times_s"]
    base = {"time_s": times, "target_speed_rpm": np.zeros_like(times),
            "sleeve_speed_rpm": np.full(times.size, SHIFT_TRACE["sleeve_speed_rpm"]),
            "temperature_c": np.full(times.size, SHIFT_TRACE["temperature_c"]), "sleeve_travel_mm": np.zeros_like(times)}
    trace = Measurement("shift_trace", folder / "shift_trace.csv", base, text={"shift": SHIFT_TRACE["shift"]})
    engaged, target = truth.shift_pair(SHIFT_TRACE["shift"])
    start = free_wheel_speed_rpm(truth, target, engaged, output_speed_rpm=SHIFT_TRACE["sleeve_speed_rpm"],
                                 temperature_c=SHIFT_TRACE["temperature_c"])
    run = predictions.shift_trace(truth, trace, start, result=True)  # the sleeve starts with the gear free-wheeling
    resampled = run.resample(predictions.SHIFT_TRACE_STEP_S)
    at = resampled["time_s"].to_numpy()
    noise = NOISE["shift_trace"]
    columns = {"time_s": times,
               "target_speed_rpm": np.interp(times, at, resampled["target_speed_rpm"]) + rng.normal(0.0, noise["target_speed_rpm"], times.size),
               "sleeve_speed_rpm": base["sleeve_speed_rpm"], "temperature_c": base["temperature_c"],
               "sleeve_force_n": np.interp(times, at, resampled["actuator_force_n"]) + rng.normal(0.0, noise["sleeve_force_n"], times.size),
               "sleeve_travel_mm": np.interp(times, at, resampled["sleeve_position_mm"]) + rng.normal(0.0, noise["sleeve_travel_mm"], times.size),
               "shift": [SHIFT_TRACE["shift"]] * times.size}
    _write(trace.path, "shift_trace", columns)
    return {"clutch_drag": drag.path, "spin_down": spin.path, "shift_trace": trace.path}


if __name__ == "__main__":
    for kind, path in main(*sys.argv[1:2]).items():
        print(f"wrote {kind}: {path}")
