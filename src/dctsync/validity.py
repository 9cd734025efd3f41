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

import dataclasses
from dataclasses import dataclass

import numpy as np

from dctsync.drag import clutch, couette, film_heating, windage
from dctsync.fluid import vogel_temperature_coefficient
from dctsync.reflection import ANNULUS, CLUTCH, CONE_FILM, RPM, WINDAGE, ShiftDragModel
from dctsync.thermal import friction_outside_material
from dctsync.transmission import Transmission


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
    beta = np.asarray(transmission.fluid_model.viscosity_temperature_coefficient(temperature))
    plan = validity_plan(transmission, model, cone_friction)
    if kinematics is not None:
        plan = dataclasses.replace(plan, sleeve=kinematics.sleeve, engine=kinematics.engine)
    return _checks(plan, _ArrayOps(temperature.shape), np.asarray(oil.density), np.asarray(oil.dynamic_viscosity),
                   np.asarray(oil.kinematic_viscosity), beta, oil.extrapolated, start,
                   None if kinematics is None else kinematics.dc, params)


@dataclass(frozen=True)
class ValidityPlan:
    """What :func:`validity_checks` reads of a drag model and a transmission whatever the temperature and the start
    speed (:func:`validity_plan`): the elements checked with their speeds and geometry, the reasons' sentences."""

    elements: tuple  # (kind, element, its reasons' sentences, dk, dc, entries of the model's params row as floats)
    sleeve: object  # [rad/s]
    engine: object  # [rad/s]
    target_ratio: float
    odd_open: bool  # the target's input shaft is the odd one (the annulus's inner shaft)
    fluid_reason: str
    material_outside: object  # bool, or a bool array (each run's cone friction)
    material_reason: str
    fluid_model: object

    def notes(self, temperature_c: float, start_speed: float) -> list[str]:
        """One run's reasons (:func:`validity_notes`) at a scalar temperature [°C] (inside the fluid's validity range,
        checked by the caller) and start speed [rad/s]: the same checks on Python floats."""
        oil = self.fluid_model.properties(float(temperature_c))
        beta = float(vogel_temperature_coefficient(float(temperature_c), *self.fluid_model.vogel))
        checks = _checks(self, _SCALAR_OPS, oil.density, oil.dynamic_viscosity, oil.kinematic_viscosity, beta,
                         bool(oil.extrapolated), float(start_speed), None, None)
        return [reason for reason, broken in checks.items() if broken]


def validity_plan(transmission: Transmission, model: ShiftDragModel, cone_friction=None) -> ValidityPlan:
    """The :class:`ValidityPlan` of ``model`` (any temperature's: only its layout, speeds and geometry are read)."""
    outside, reason = friction_outside_material(transmission.gear(model.target_gear).synchroniser, cone_friction)
    elements = tuple((int(kind), e, _reasons(int(kind), model.names[e]), float(model.dk[e]), float(model.dc[e]),
                      tuple(model.params[e].tolist()))
                     for e, kind in enumerate(model.kind) if kind in (CONE_FILM, CLUTCH, WINDAGE, ANNULUS))
    return ValidityPlan(elements=elements, sleeve=float(model.sleeve_speed), engine=float(model.engine_speed),
                        target_ratio=float(model.target_ratio),
                        odd_open=transmission.gear(model.target_gear).input_shaft == "input_odd",
                        fluid_reason=transmission.fluid_model.extrapolation_reason(),
                        material_outside=bool(outside) if np.ndim(outside) == 0 else outside,
                        material_reason=reason, fluid_model=transmission.fluid_model)


_SLIP_HIGH_RPM = clutch.VALIDITY["slip_rpm"][1]
_GAP_REYNOLDS_HIGH = clutch.VALIDITY["gap_reynolds"][1]
_WINDAGE_SPEED_HIGH_RPM = windage.VALIDITY["speed_rpm"][1]
_TAYLOR_HIGH = couette.VALIDITY["taylor_number"][1]
_CONE_FILMS_HEATED = (f"cone films: Nahme number above {film_heating.NAHME_LIMIT:g}: viscous heating thins the unloaded "
                      "cones' films, which the isothermal drag over-predicts (docs/models.md, cold oil)")


def _reasons(kind: int, name: str) -> tuple[str, ...]:
    """The sentences of the ranges element ``name`` of ``kind`` can break, in :func:`_checks`' order."""
    if kind == CLUTCH:
        return (f"{name}: Nahme number above {film_heating.NAHME_LIMIT:g}: viscous heating thins the sheared film, "
                "which the isothermal drag over-predicts (docs/models.md, cold oil)",
                f"{name}: slip above {_SLIP_HIGH_RPM:g} rpm (clutch model's validity)",
                f"{name}: gap Reynolds number above {_GAP_REYNOLDS_HIGH:g} (clutch model's validity)")
    if kind == WINDAGE:
        return (f"windage: a gear above {_WINDAGE_SPEED_HIGH_RPM:g} rpm (Diab's tested range)",)
    if kind == ANNULUS:
        return (f"{name}: Taylor number above {_TAYLOR_HIGH:g} with the inner shaft carrying more angular momentum "
                "(Taylor vortices; circular Couette flow no longer laminar)",)
    return ()


class _ArrayOps:
    """:func:`_checks` on numpy arrays of ``shape`` (the runs)."""

    maximum, abs, sign, logical_not = staticmethod(np.maximum), staticmethod(np.abs), staticmethod(np.sign), \
        staticmethod(np.logical_not)

    def __init__(self, shape):
        self.shape = shape

    def false(self):
        return np.zeros(self.shape, dtype=bool)

    def flag(self, broken):
        return np.asarray(broken, dtype=bool)

    def runs(self, value):
        return np.broadcast_to(value, self.shape)


class _ScalarOps:
    """:func:`_checks` on Python floats (one run): the same operations, without numpy's per-call cost."""

    maximum, abs = staticmethod(max), staticmethod(abs)

    @staticmethod
    def sign(x):
        return (x > 0.0) - (x < 0.0)

    @staticmethod
    def logical_not(x):
        return not x

    @staticmethod
    def false():
        return False

    @staticmethod
    def flag(broken):
        return bool(broken)

    @staticmethod
    def runs(value):
        return value


_SCALAR_OPS = _ScalarOps()


def _checks(plan: ValidityPlan, ops, density, viscosity, kinematic, beta, fluid_extrapolated, start, dc_rows,
            params) -> dict:
    """:func:`validity_checks` of ``plan`` at the runs' fluid properties (SI), ``beta`` [1/K] and start speeds
    [rad/s]; ``dc_rows`` and ``params`` each run's where they differ (arrays only)."""
    sleeve = plan.sleeve
    checks: dict = {}

    def flag(reason, broken):
        checks[reason] = checks.get(reason, ops.false()) | ops.flag(broken)

    def speeds_at_ends(e, dk, dc):  # largest |speed| of an element's relative motion over the idler's travel [rad/s]
        dc = dc if dc_rows is None else dc_rows[:, e]
        return ops.maximum(ops.abs(dk * start + dc), ops.abs(dk * sleeve + dc))

    def nahme(speed, radius):
        return beta * viscosity * (speed * radius) ** 2 / film_heating.ATF_THERMAL_CONDUCTIVITY

    flag(plan.fluid_reason, fluid_extrapolated)
    flag(plan.material_reason, ops.runs(plan.material_outside))
    heated = ops.false()  # the cone films' (one reason for all of them)
    for kind, e, reasons, dk, dc, row in plan.elements:
        def entry(column, row=row, e=e):  # the model's entry, or each run's
            return row[column] if params is None else params[:, e, column]

        if kind == CONE_FILM:
            heated = heated | (nahme(speeds_at_ends(e, dk, dc), entry(1)) > film_heating.NAHME_LIMIT)
        elif kind == CLUTCH:
            slip = speeds_at_ends(e, dk, dc)
            flag(reasons[0], nahme(slip, entry(1)) > film_heating.NAHME_LIMIT)
            flag(reasons[1], slip / RPM > _SLIP_HIGH_RPM)
            outer, clearance = entry(1), entry(2)
            reynolds = density * slip * outer * clearance / viscosity
            flag(reasons[2], reynolds > _GAP_REYNOLDS_HIGH)
        elif kind == WINDAGE:
            speed = speeds_at_ends(e, dk, dc)
            flag(reasons[0], speed / RPM > _WINDAGE_SPEED_HIGH_RPM)
        elif kind == ANNULUS:
            slip = speeds_at_ends(e, dk, dc)
            r1, r2 = entry(0), entry(1)
            taylor = slip ** 2 * r1 * (r2 - r1) ** 3 / kinematic ** 2
            unstable = ops.logical_not(_rayleigh_stable(plan, ops, start, r1, r2))
            flag(reasons[0], unstable & (taylor > _TAYLOR_HIGH))
    flag(_CONE_FILMS_HEATED, heated)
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


def _rayleigh_stable(plan: ValidityPlan, ops, start, r1, r2):
    """Whether the annulus is centrifugally stable at both ends of the travel: |omega2| r2^2 >= |omega1| r1^2."""
    stable = True
    for idler in (start, ops.runs(plan.sleeve)):
        open_shaft = plan.target_ratio * idler
        inner, outer = (open_shaft, plan.engine) if plan.odd_open else (plan.engine, open_shaft)
        stable = stable & ((ops.sign(inner) * ops.sign(outer) >= 0.0) & (ops.abs(outer) * r2 ** 2 >= ops.abs(inner) * r1 ** 2))
    return stable


def validity_notes(transmission: Transmission, model: ShiftDragModel, start_speed: float) -> list[str]:
    """Reasons one shift's drag is computed outside the declared ranges (empty when none)."""
    return validity_plan(transmission, model).notes(model.temperature_c, start_speed)


def friction_law_notes(synchroniser, temperature_c: float, start_speed: float, sleeve_speed: float,
                       sleeve_force_n: float) -> list[str]:
    """Reasons a run's cone friction law is used outside its stated range (:func:`dctsync.cone_friction.law_validity_notes`).

    As for the drag, the idler goes from its start speed [rad/s] to the sleeve's: the sliding speed at the mean cone
    radius runs from ``|start - sleeve| R_C`` down to 0; the pressure is that of the settled sleeve force [N] on
    the cones. Empty under the constant law.
    """
    if synchroniser.cone_friction_law == "constant":
        return []
    from dctsync.cone_friction import law_validity_notes, pressure_per_newton

    return law_validity_notes(synchroniser, float(temperature_c), abs(float(start_speed) - float(sleeve_speed))
                              * synchroniser.mean_cone_radius, float(sleeve_force_n) * pressure_per_newton(synchroniser))


def friction_law_peak_notes(synchroniser, temperature_c: float, start_speed: float, sleeve_speed: float,
                            sleeve_force_n: float, ring_peak_force_n: float) -> list[str]:
    """The notes of :func:`friction_law_notes` at the ring chamfers' peak force [N] that the settled force has not.

    The compliant ring contact's first bump presses the cone with many times the sleeve force (docs/engine.md,
    "Compliant ring-chamfer contact"), which can drive a law out of its pressure range the settled force is in; each
    such note names the peak. Empty when the peak is NaN (no phase III) or not above the sleeve force.
    """
    if not float(ring_peak_force_n) > float(sleeve_force_n):
        return []
    settled = friction_law_notes(synchroniser, temperature_c, start_speed, sleeve_speed, sleeve_force_n)
    return [f"{note} (at the ring chamfers' peak force, {float(ring_peak_force_n):.0f} N)"
            for note in friction_law_notes(synchroniser, temperature_c, start_speed, sleeve_speed, ring_peak_force_n)
            if note not in settled]


def extrapolated(transmission: Transmission, model: ShiftDragModel, temperature_c, start_speed,
                 cone_friction=None, kinematics=None, params=None) -> np.ndarray:
    """Whether each run (temperature [°C], start speed [rad/s], cone friction, kinematics, element tables) is an
    extrapolation."""
    checks = validity_checks(transmission, model, temperature_c, start_speed, cone_friction, kinematics, params)
    return np.logical_or.reduce(list(checks.values()))


__all__ = ["ValidityPlan", "element_speed_limit", "extrapolated", "friction_law_notes", "friction_law_peak_notes", "validity_checks", "validity_notes",
           "validity_plan"]
