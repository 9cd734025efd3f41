"""Where a shift's drag is computed outside the ranges its correlations were fitted over.

Each drag module declares ``VALIDITY = {quantity: (low, high, source)}`` and the fluid its fitted
temperature span (:attr:`dctsync.fluid.Fluid.fitted_range_c`). :func:`validity_checks` evaluates
them for a built drag model over the target speeds a shift visits (the idler goes from its start
speed to the sleeve speed; every checked quantity is monotone in the speeds, which are linear in
the idler's, so the two ends bound it) and returns, per reason, whether each run breaks it.
:func:`validity_notes` gives one run's reasons as sentences; ``simulate_shift`` puts them on its
result (``extrapolated``, ``extrapolation_reasons``) and the sweeps an ``extrapolated`` column.
"""

from __future__ import annotations

import numpy as np

from dctsync.drag import clutch, couette, film_heating, windage
from dctsync.reflection import ANNULUS, CLUTCH, CONE_FILM, RPM, WINDAGE, ShiftDragModel
from dctsync.thermal import friction_outside_material
from dctsync.transmission import Transmission


def _speeds_at_ends(model: ShiftDragModel, element: int, start_speed, sleeve_speed, dc=None):
    """Largest |speed| of an element's relative motion over the idler's travel [rad/s]."""
    dk = model.dk[element]
    dc = model.dc[element] if dc is None else dc[:, element]
    return np.maximum(np.abs(dk * start_speed + dc), np.abs(dk * sleeve_speed + dc))


def validity_checks(transmission: Transmission, model: ShiftDragModel, temperature_c, start_speed,
                    cone_friction=None, kinematics=None, params=None) -> dict:
    """``{reason: bool array}``: whether each run (temperature, start speed [rad/s]) breaks a range.

    ``temperature_c`` and ``start_speed`` broadcast; the model's layout (not its fluid columns) is
    used, so one model serves a whole sweep group. A dynamic cone friction outside the range of the
    synchroniser's cone material (:func:`dctsync.thermal.friction_outside_material`) is a reason
    too: the material's thermal limits were measured at its own friction; ``cone_friction`` gives
    each run's where a sweep varies it. ``kinematics`` (a
    :class:`dctsync.sweep.batch.GroupKinematics`, one row per run) gives each run's output-speed
    dependent speeds (``dc``, sleeve and engine speeds) where a sweep group's runs differ in them;
    ``params`` (``(runs, elements, columns)``) each run's element table where they differ in its geometry
    (a study's drag fields: :mod:`dctsync.sweep.drag_fields`).
    """
    temperature = np.atleast_1d(np.asarray(temperature_c, dtype=float))
    start = np.atleast_1d(np.asarray(start_speed, dtype=float))
    temperature, start = np.broadcast_arrays(temperature, start)
    oil = transmission.fluid_model.properties(temperature)
    density = np.asarray(oil.density)
    viscosity = np.asarray(oil.dynamic_viscosity)
    kinematic = np.asarray(oil.kinematic_viscosity)
    sleeve = model.sleeve_speed if kinematics is None else kinematics.sleeve
    engine = model.engine_speed if kinematics is None else kinematics.engine
    dc = None if kinematics is None else kinematics.dc
    checks: dict[str, np.ndarray] = {}

    def entry(e, column):  # the model's entry, or each run's
        return model.params[e, column] if params is None else params[:, e, column]

    def flag(reason, broken):
        checks[reason] = checks.get(reason, np.zeros(temperature.shape, dtype=bool)) | np.asarray(broken, dtype=bool)

    flag(transmission.fluid_model.extrapolation_reason(), oil.extrapolated)
    outside, reason = friction_outside_material(transmission.gear(model.target_gear).synchroniser, cone_friction)
    flag(reason, np.broadcast_to(outside, temperature.shape))
    beta = np.asarray(transmission.fluid_model.viscosity_temperature_coefficient(temperature))
    heated = np.zeros(temperature.shape, dtype=bool)  # the cone films' (one reason for all of them)

    def nahme(speed, radius):
        return beta * viscosity * (speed * radius) ** 2 / film_heating.ATF_THERMAL_CONDUCTIVITY

    for e, kind in enumerate(model.kind):
        name = model.names[e]
        if kind == CONE_FILM:
            heated |= nahme(_speeds_at_ends(model, e, start, sleeve, dc), entry(e, 1)) > film_heating.NAHME_LIMIT
        if kind == CLUTCH:
            slip = _speeds_at_ends(model, e, start, sleeve, dc)
            flag(f"{name}: Nahme number above {film_heating.NAHME_LIMIT:g}: viscous heating thins the sheared film, "
                 "which the isothermal drag over-predicts (docs/models.md, cold oil)",
                 nahme(slip, entry(e, 1)) > film_heating.NAHME_LIMIT)
            slip_low, slip_high, _ = clutch.VALIDITY["slip_rpm"]
            flag(f"{name}: slip above {slip_high:g} rpm (clutch model's validity)", slip / RPM > slip_high)
            outer, clearance = entry(e, 1), entry(e, 2)
            reynolds = density * slip * outer * clearance / viscosity
            re_high = clutch.VALIDITY["gap_reynolds"][1]
            flag(f"{name}: gap Reynolds number above {re_high:g} (clutch model's validity)", reynolds > re_high)
        elif kind == WINDAGE:
            speed = _speeds_at_ends(model, e, start, sleeve, dc)
            speed_high = windage.VALIDITY["speed_rpm"][1]
            flag(f"windage: a gear above {speed_high:g} rpm (Diab's tested range)", speed / RPM > speed_high)
        elif kind == ANNULUS:
            slip = _speeds_at_ends(model, e, start, sleeve, dc)
            r1, r2 = entry(e, 0), entry(e, 1)
            taylor = slip ** 2 * r1 * (r2 - r1) ** 3 / kinematic ** 2
            ta_high = couette.VALIDITY["taylor_number"][1]
            unstable = ~_rayleigh_stable(model, transmission, start, r1, r2, sleeve, engine)
            flag(f"{name}: Taylor number above {ta_high:g} with the inner shaft carrying more angular momentum "
                 "(Taylor vortices; circular Couette flow no longer laminar)", unstable & (taylor > ta_high))
    flag(f"cone films: Nahme number above {film_heating.NAHME_LIMIT:g}: viscous heating thins the unloaded cones' "
         "films, which the isothermal drag over-predicts (docs/models.md, cold oil)", heated)
    return checks


def element_speed_limit(model: ShiftDragModel, element: int) -> float:
    """Largest |relative speed| [rad/s] at which element ``element`` of a built model is valid.

    The same declarations as :func:`validity_checks`, at the model's own temperature (its fluid
    columns): the clutch's slip and gap Reynolds limits, a gear's windage speed limit; ``inf``
    for elements that declare none. The annulus's Taylor limit is not a speed limit of its own
    slip (it binds only where the flow is not Rayleigh-stable, which depends on both shafts'
    speeds), so it gives ``inf`` here.
    """
    kind = model.kind[element]
    if kind == CLUTCH:
        outer, clearance, density, viscosity = model.params[element, [1, 2, 5, 6]]
        reynolds_limit = clutch.VALIDITY["gap_reynolds"][1] * viscosity / (density * outer * clearance)
        return float(min(clutch.VALIDITY["slip_rpm"][1] * RPM, reynolds_limit))
    if kind == WINDAGE:
        return float(windage.VALIDITY["speed_rpm"][1] * RPM)
    return float("inf")


def _rayleigh_stable(model: ShiftDragModel, transmission: Transmission, start, r1, r2, sleeve_speed, engine_speed):
    """Whether the annulus is centrifugally stable at both ends of the travel: |omega2| r2^2 >= |omega1| r1^2."""
    target = transmission.gear(model.target_gear)
    stable = np.ones(np.shape(start), dtype=bool)
    for idler in (start, np.broadcast_to(sleeve_speed, np.shape(start))):
        open_shaft = model.target_ratio * idler
        inner, outer = ((open_shaft, engine_speed) if target.input_shaft == "input_odd"
                        else (engine_speed, open_shaft))
        stable &= (np.sign(inner) * np.sign(outer) >= 0.0) & (np.abs(outer) * r2 ** 2 >= np.abs(inner) * r1 ** 2)
    return stable


def validity_notes(transmission: Transmission, model: ShiftDragModel, start_speed: float) -> list[str]:
    """Reasons one shift's drag is computed outside the declared ranges (empty when none)."""
    checks = validity_checks(transmission, model, model.temperature_c, start_speed)
    return [reason for reason, broken in checks.items() if bool(broken[0])]


def extrapolated(transmission: Transmission, model: ShiftDragModel, temperature_c, start_speed,
                 cone_friction=None, kinematics=None, params=None) -> np.ndarray:
    """Whether each run (temperature [°C], start speed [rad/s], cone friction, kinematics, element tables) is an
    extrapolation."""
    checks = validity_checks(transmission, model, temperature_c, start_speed, cone_friction, kinematics, params)
    return np.logical_or.reduce(list(checks.values()))


__all__ = ["validity_checks", "validity_notes", "extrapolated", "element_speed_limit"]
