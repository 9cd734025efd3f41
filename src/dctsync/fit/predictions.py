"""What the model predicts for each measurement file, from the transmission's own public and mid-layer models.

No physics is written here; each kind calls what the rest of dctsync evaluates:

``clutch_drag``
    :func:`dctsync.drag.clutch_pack_drag` of the named pack with its film steady, as
    :func:`dctsync.cooling.idle_drag` calls it: the pack's radii, clearance, interfaces, contact angle and groove
    factors, the oil's properties at the row's temperature (the transmission's fluid table), the gear mist's
    viscosity, the row's supply flow (or the pack's cooling strategy at the row's temperature) and the
    transmission's model variant. The slip is measured from the hub (its speed is the plates' own).
``spin_down``
    The drag at the synchroniser is the reflected inertia times the deceleration, ``I d(omega)/dt = T(omega)``,
    with ``T`` the net drag of :func:`dctsync.reflection.build_drag_model` / :func:`~dctsync.reflection.breakdown`
    (the shift's engaged clutch carrying the engine, the target synchroniser open, its cones' films dragging;
    the open clutch's film steady at each speed). The model's speed is integrated over the trace's time and
    compared with the measured speeds, rather than differentiating the measured speeds: differences of noisy
    samples amplify the noise and correlate neighbouring residuals, which would make every least-squares
    standard error wrong, while speeds carry the sensor's noise once and independently. The autonomous
    equation is integrated exactly as time against speed, ``t(omega) = integral I / T`` (Simpson's rule; speed
    against time between the points by cubic Hermite interpolation with the slope ``T / I``), on a grid uniform in
    the logarithm of the distance to the balance speed the gear coasts to (the first root of ``T`` in the
    direction it moves), so the approach to that speed is resolved; the start speed is a nuisance parameter of
    the fit (the first sample carries noise too).
``shift_trace``
    :func:`dctsync.shift.simulate_shift` with ``record=True`` at the trace's temperature and sleeve speed,
    from the fitted start speed (a nuisance parameter, as for a spin-down), with the file's settled sleeve force
    when it gives one; the trace's ``target_speed_rpm`` (and ``sleeve_position_mm`` against ``sleeve_travel_mm``)
    interpolated at the measured times, the speeds after the end of the engagement the sleeve's.

Each ``predict_*`` returns ``{measured column: predicted values}`` at the file's rows, in the file's units.
"""

from __future__ import annotations

import math

import numpy as np

from dctsync.fit.measurements import Measurement

L_MIN = 1.0 / 60000.0  # m^3/s per L/min
RPM = math.pi / 30.0  # rad/s per rpm
#: Points of the spin-down's speed grid, and how close to the balance speed it reaches (relative distance).
SPIN_DOWN_POINTS = 800
SPIN_DOWN_CLOSEST = 1e-9
#: Points of the balance speed's first grid, and how many finer grids (a tenth as many points) narrow it.
BALANCE_GRID = 400
BALANCE_REFINEMENTS = 4
#: Step of the shift trace resampled before it is interpolated at the measured times [s].
SHIFT_TRACE_STEP_S = 5e-5


def predict(transmission, measurement: Measurement, start_speed_rpm: float | None = None) -> dict:
    """The model's values of ``measurement``'s measured columns at its rows (see the module docstring)."""
    if measurement.kind == "clutch_drag":
        return {"drag_torque_nm": clutch_drag(transmission, measurement)}
    if measurement.kind == "spin_down":
        return {"target_speed_rpm": spin_down(transmission, measurement, start_speed_rpm)}
    return shift_trace(transmission, measurement, start_speed_rpm)


def clutch_drag(transmission, measurement: Measurement) -> np.ndarray:
    """Open-pack drag at each row [N m]: :func:`dctsync.drag.clutch_pack_drag` as :func:`dctsync.cooling.idle_drag`."""
    from dctsync.drag.clutch_pack import clutch_pack_drag

    columns = measurement.columns
    temperature = columns["temperature_c"]
    slip = columns["slip_speed_rpm"] * RPM
    hub = columns["hub_speed_rpm"] * RPM if "hub_speed_rpm" in columns else np.zeros_like(slip)
    packs = measurement.text["pack"]
    fluid = transmission.fluid_model
    out = np.empty_like(slip)
    unique, inverse = np.unique(temperature, return_inverse=True)
    oil = [fluid.properties(float(t)) for t in unique]
    density = np.array([o.density for o in oil])[inverse]
    viscosity = np.array([o.dynamic_viscosity for o in oil])[inverse]
    tension = np.array([o.surface_tension for o in oil])[inverse]
    mist = transmission.gear_medium.dynamic_viscosity
    for name in ("odd", "even"):
        rows = packs == name
        if not rows.any():
            continue
        clutch = transmission.clutches[name]
        if "supply_flow_l_min" in columns:
            flow = columns["supply_flow_l_min"][rows]
        else:
            strategy = np.array([clutch.cooling.open_flow(float(t), fluid) for t in unique])
            flow = strategy[inverse][rows]
        pumping, shear, _ = clutch.groove_factors()
        out[rows] = clutch_pack_drag(
            slip[rows], clutch.inner_radius_mm / 1000.0, clutch.outer_radius_mm / 1000.0, clutch.clearance_mm / 1000.0,
            clutch.n_interfaces, flow * L_MIN, density[rows], viscosity[rows], tension[rows],
            math.radians(clutch.contact_angle_deg), mist, hub[rows], transmission.model_variant, pumping, shear)
    return out


def spin_down_model(transmission, measurement: Measurement):
    """The drag model of a spin-down: ``(model, engaged, target)`` (:func:`dctsync.reflection.build_drag_model`)."""
    from dctsync.reflection import build_drag_model

    engaged, target = transmission.shift_pair(measurement.text["shift"])
    model = build_drag_model(transmission, target, engaged, measurement.constant("output_speed_rpm") * RPM,
                             measurement.constant("temperature_c"))
    return model, engaged, target


def net_drag_nm(model, speeds_rad_s) -> np.ndarray:
    """Net drag at the target idler [N m] at each speed, the target's cones open (:func:`~dctsync.reflection.breakdown`)."""
    from dctsync.reflection import breakdown

    return np.atleast_1d(np.asarray(breakdown(model, np.asarray(speeds_rad_s, dtype=float), 0.0, True).total_nm, dtype=float))


def balance_speed(model, start: float) -> float:
    """The speed [rad/s] a gear coasting from ``start`` [rad/s] settles at: the first root of the net drag in the
    direction the drag turns it, found on a grid over the model's bracket and narrowed on finer grids inside the
    interval that holds it (each grid one vectorised evaluation; the last interval's linear root)."""
    low, high = model.equilibrium_bracket()
    low, high = min(low, start - 1.0), max(high, start + 1.0)
    ends = (start, high), (start, low)
    for a, b in ends:  # the direction the drag turns the gear: the grid's first value says it
        grid = np.linspace(a, b, BALANCE_GRID)
        values = net_drag_nm(model, grid)
        if values[0] == 0.0:
            return start
        if (values[0] > 0.0) == (b > a):
            break
    changed = np.flatnonzero(np.sign(values) != np.sign(values[0]))
    if changed.size == 0:
        raise ValueError(f"the net drag keeps its sign from {start / RPM:.6g} rpm to {grid[-1] / RPM:.6g} rpm: the target "
                         "gear settles at no speed there (check the spin-down's shift and output speed)")
    for _ in range(BALANCE_REFINEMENTS):
        k = int(changed[0])
        grid = np.linspace(grid[k - 1], grid[k], BALANCE_GRID // 10)
        values = net_drag_nm(model, grid)
        changed = np.flatnonzero(np.sign(values) != np.sign(values[0]))
        if changed.size == 0 or values[changed[0]] == 0.0:
            return float(grid[changed[0]] if changed.size else grid[-1])
    k = int(changed[0])
    return float(grid[k - 1] - values[k - 1] * (grid[k] - grid[k - 1]) / (values[k] - values[k - 1]))


def spin_down(transmission, measurement: Measurement, start_speed_rpm: float | None = None) -> np.ndarray:
    """Target speed at each sample [rpm] integrated from ``I d(omega)/dt = T(omega)`` (module docstring)."""
    from scipy.integrate import cumulative_simpson
    from scipy.interpolate import CubicHermiteSpline

    model, _, _ = spin_down_model(transmission, measurement)
    times = measurement.columns["time_s"]
    start = (measurement.columns["target_speed_rpm"][0] if start_speed_rpm is None else start_speed_rpm) * RPM
    settle = balance_speed(model, start)
    if settle == start:
        return np.full_like(times, start / RPM)
    s = np.linspace(0.0, math.log(SPIN_DOWN_CLOSEST), SPIN_DOWN_POINTS)  # log of the distance to the balance, relative
    distance = (start - settle) * np.exp(s)
    speeds = settle + distance
    drag = net_drag_nm(model, speeds)
    # dt = I d(omega) / T and d(omega) = distance ds: dt = I distance / T ds, smooth up to the balance (T ~ distance)
    rate = model.inertia * distance / drag
    elapsed = cumulative_simpson(-rate, x=-s, initial=0.0)  # s falls from 0: integrate along -s
    if not np.all(np.diff(elapsed) > 0.0):
        raise ValueError("the net drag changes sign before the balance speed: the spin-down's model is not monotone")
    # speed against time between the grid's points by its own slope there, d(omega)/dt = T / I (cubic Hermite)
    since = times - times[0]
    inside = since <= elapsed[-1]
    out = np.full(times.shape, settle)
    out[inside] = CubicHermiteSpline(elapsed, speeds, drag / model.inertia)(since[inside])
    return out / RPM


def settled_force_n(measurement: Measurement) -> float | None:
    """The trace's settled sleeve force [N]: the median of its samples above 90 % of the largest; None if not given."""
    force = measurement.columns.get("sleeve_force_n")
    if force is None:
        return None
    return float(np.median(force[force >= 0.9 * force.max()]))


def shift_trace(transmission, measurement: Measurement, start_speed_rpm: float | None = None, result=False):
    """Target speed [rpm] (and sleeve travel [mm]) at each sample from :func:`dctsync.shift.simulate_shift`."""
    from dctsync.shift import simulate_shift

    columns = measurement.columns
    times = columns["time_s"]
    start = columns["target_speed_rpm"][0] if start_speed_rpm is None else start_speed_rpm
    force = settled_force_n(measurement)
    run = simulate_shift(transmission, measurement.text["shift"], measurement.constant("temperature_c"),
                         output_speed_rpm=measurement.constant("sleeve_speed_rpm"), sleeve_force_n=force,
                         initial_target_speed_rpm=float(start), record=True,
                         time_limit_s=float(min(10.0, max(0.5, 1.2 * times[-1]))))
    if result:
        return run
    trace = run.resample(SHIFT_TRACE_STEP_S)
    at = trace["time_s"].to_numpy()
    out = {"target_speed_rpm": np.interp(times, at, trace["target_speed_rpm"].to_numpy())}
    if "sleeve_travel_mm" in columns:
        out["sleeve_travel_mm"] = np.interp(times, at, trace["sleeve_position_mm"].to_numpy())
    return out


__all__ = ["predict", "clutch_drag", "spin_down", "shift_trace", "balance_speed", "net_drag_nm", "settled_force_n"]
