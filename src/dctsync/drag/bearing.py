"""Rolling-bearing friction torque: Harris (after Palmgren), the paper's eqs 1-2.

M = M_l + M_v, with the load term M_l = f1 F_beta d_m and the speed (viscous) term

    M_v = 1e3 f0 (nu n)^(2/3) d_m^3     for nu n >= 2e-3
    M_v = 15.874 f0 d_m^3               for nu n <  2e-3  (Harris: 16, rounded)

in SI (M in N m, nu in m^2/s, n in rpm, d_m in m). These are Harris's
M_v = 1e-7 f0 (nu n)^(2/3) d_m^3 [N mm, cSt, rpm, mm] and 160e-7 f0 d_m^3 below
nu n = 2000 cSt rpm, converted: 1e-3 (N m per N mm) * 1e-7 * (1e6)^(2/3) (cSt per m^2/s)
* 1e9 (mm^3 per m^3) = 1e3, and 1e-3 * 160e-7 * 1e9 = 16. The paper's "d" is the pitch
(mean) diameter d_m. Harris's 160e-7 (so 16 in SI) is his rounding of 2000^(2/3) = 158.74; dctsync
uses the unrounded 15.874, so the two branches meet without the 0.8 % step the rounded constant
leaves at the threshold (an adaptive integrator pays for such a step with rejected steps).

Sign and zero speed: both terms oppose the motion, so the torque returned has the sign of the
speed and is odd in it. The speed term below the threshold is a constant and the load term does
not depend on speed, so the bearing torque is Coulomb-like: it jumps from -M to +M across zero
speed. At exactly zero speed the kernel returns 0.0 (the torque is then undetermined, inside the
static band); in the engine the parts always turn, so the jump is never evaluated at zero. The
caller applies the reaction sign.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dctsync._ufuncs import lazy_vectorize
from dctsync import _validation as v
from dctsync.drag import harris_tables as tables
from dctsync.drag.powers import positive_power

#: nu n threshold between Harris's two speed-term branches [m^2/s rpm] (= 2000 cSt rpm).
VISCOUS_THRESHOLD = 2.0e-3
#: SI constant of the speed term above the threshold (Harris 1e-7 in N mm, cSt, rpm, mm).
VISCOUS_CONSTANT = 1.0e3
#: SI constant of the speed term below the threshold: 1e3 * (2e-3)^(2/3) = 15.874, the value that
#: makes the torque continuous. Harris prints 160e-7 (N mm, mm), his rounding of
#: 1e-7 * 2000^(2/3) = 158.74e-7; the rounded value leaves a 0.8 % jump at the threshold, which an
#: adaptive integrator pays for with rejected steps at every crossing.
LOW_SPEED_CONSTANT = VISCOUS_CONSTANT * VISCOUS_THRESHOLD ** (2.0 / 3.0)


#: Where the model holds (:mod:`dctsync.validity`): no numeric range is declared. Palmgren's fit
#: covers every nu*n (both branches are Harris's) up to the bearing's limiting speed, which a
#: transmission file does not give; the fluid's fitted temperature range is checked separately.
VALIDITY: dict = {}


#: rpm per rad/s.
_RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)


@numba.njit(cache=True)
def _bearing_drag_harris_case(kinematic_viscosity, pitch_diameter, f0, load, f1):
    """Speed-independent coefficients of eqs 1-2: ``(viscous, low_speed, load_term, threshold)``.

    The torque magnitude is ``viscous * |speed|^(2/3) + load_term`` at ``|speed| >= threshold``
    [rad/s] (where nu n reaches :data:`VISCOUS_THRESHOLD`), ``low_speed + load_term`` below. Sums
    of these coefficients describe bearings that turn at the same speed and oil viscosity.
    """
    nu_per_rad_s = kinematic_viscosity * _RPM_PER_RAD_S
    d3 = pitch_diameter * pitch_diameter * pitch_diameter
    root = np.cbrt(nu_per_rad_s)  # (nu n)^(2/3) as cube roots squared: several times cheaper than a power
    return (VISCOUS_CONSTANT * f0 * root * root * d3, LOW_SPEED_CONSTANT * f0 * d3, f1 * load * pitch_diameter,
            VISCOUS_THRESHOLD / nu_per_rad_s)


@numba.njit(cache=True)
def _bearing_drag_harris_speed(speed, viscous, low_speed, load_term, threshold):
    """Harris torque [N m] with the sign of ``speed`` [rad/s] from :func:`_bearing_drag_harris_case`."""
    if speed == 0.0:
        return 0.0
    w = abs(speed)
    if w >= threshold:
        magnitude = viscous * positive_power(w, 2.0 / 3.0) + load_term  # cheaper than a cube root squared
    else:
        magnitude = low_speed + load_term
    return magnitude if speed > 0.0 else -magnitude


@numba.njit(cache=True)
def _bearing_drag_harris_kernel(speed, kinematic_viscosity, pitch_diameter, f0, load, f1):
    """Harris bearing torque [N m] with the sign of ``speed`` [rad/s].

    Plain floats in SI: nu [m^2/s], d_m [m], f0 [-], F_beta [N], f1 [-]. No argument checks.
    """
    viscous, low_speed, load_term, threshold = _bearing_drag_harris_case(kinematic_viscosity, pitch_diameter, f0,
                                                                         load, f1)
    return _bearing_drag_harris_speed(speed, viscous, low_speed, load_term, threshold)


@lazy_vectorize(["float64(float64, float64, float64, float64, float64, float64)"])
def _bearing_drag_harris_ufunc(speed, kinematic_viscosity, pitch_diameter, f0, load, f1):
    return _bearing_drag_harris_kernel(speed, kinematic_viscosity, pitch_diameter, f0, load, f1)


def bearing_drag_harris(speed, kinematic_viscosity, pitch_diameter, f0, load=0.0, f1=0.0):
    """Friction torque of one rolling bearing, Harris/Palmgren (paper eqs 1-2).

    Parameters
    ----------
    speed : array_like
        Speed of the rotating ring relative to the other ring [rad/s].
    kinematic_viscosity : array_like
        Lubricant kinematic viscosity at the bearing [m^2/s].
    pitch_diameter : array_like
        Bearing pitch (mean) diameter d_m = (bore + outside diameter)/2 [m].
    f0 : array_like
        Harris's speed-term factor (type and lubrication; see :func:`harris_coefficients`) [-].
    load : array_like, optional
        Bearing-type equivalent load F_beta on which f1 acts [N] (see
        :mod:`dctsync.drag.harris_tables`). Default 0: speed term only.
    f1 : array_like, optional
        Harris's load-term factor [-]. Default 0.

    Returns
    -------
    float or numpy.ndarray
        Torque opposing the motion, with the sign of ``speed`` [N m]; exactly 0.0 at zero speed.

    References
    ----------
    .. [1] T. A. Harris, Rolling Bearing Analysis, 4th ed., Wiley (2001), ch. 14.
    .. [2] A. Palmgren, Ball and Roller Bearing Engineering, 3rd ed. (1959).
    """
    inputs = (speed, kinematic_viscosity, pitch_diameter, f0, load, f1)
    w = v.finite("speed", speed)
    nu = v.positive("kinematic_viscosity", kinematic_viscosity)
    dm = v.positive("pitch_diameter", pitch_diameter)
    f0_ = v.non_negative("f0", f0)
    load_ = v.non_negative("load", load)
    f1_ = v.non_negative("f1", f1)
    return v.scalar_or_array(_bearing_drag_harris_ufunc(w, nu, dm, f0_, load_, f1_), *inputs)


def harris_coefficients(
    bearing_type: str,
    lubrication: str,
    static_load_ratio: float | None = None,
    bound: str = "mid",
) -> tuple[float, float]:
    """Harris's (f0, f1) for a bearing type and lubrication method.

    Parameters
    ----------
    bearing_type : str
        One of :data:`dctsync.drag.harris_tables.BEARING_TYPES`, e.g. ``"deep_groove_ball"``,
        ``"angular_contact_ball"``, ``"cylindrical_roller"``, ``"tapered_roller"``,
        ``"needle_roller"``.
    lubrication : str
        ``"grease"``, ``"oil_mist"``, ``"oil_bath"`` or ``"oil_jet"`` (Harris's column "oil
        bath, vertical shaft, or oil jet").
    static_load_ratio : float, optional
        F_s/C_s, static equivalent load over basic static load rating. Required for ball
        bearings, where f1 = z (F_s/C_s)^y; ignored for roller bearings (f1 constant).
    bound : str
        Where Harris gives a range, take its ``"low"`` end, ``"mid"`` point (default) or
        ``"high"`` end.

    Returns
    -------
    tuple of float
        (f0, f1) [-].

    Raises
    ------
    ValueError
        Unknown names (the message lists the allowed ones), a combination for which Harris gives
        no value, or a missing/invalid ``static_load_ratio`` for a ball bearing.
    """
    if bearing_type not in tables.F0_TABLE:
        allowed = ", ".join(tables.BEARING_TYPES)
        raise ValueError(f"bearing_type = {bearing_type!r}: must be one of {allowed}")
    if lubrication not in tables.LUBRICATION_METHODS:
        allowed = ", ".join(tables.LUBRICATION_METHODS)
        raise ValueError(f"lubrication = {lubrication!r}: must be one of {allowed}")
    if bound not in ("low", "mid", "high"):
        raise ValueError(f"bound = {bound!r}: must be one of low, mid, high")

    def pick(value_range):
        low, high = value_range
        return {"low": low, "mid": 0.5 * (low + high), "high": high}[bound]

    f0_range = getattr(tables.F0_TABLE[bearing_type], lubrication)
    if f0_range is None:
        raise ValueError(
            f"lubrication = {lubrication!r}: Harris gives no f0 for {bearing_type} with this "
            "lubrication"
        )
    rule = tables.F1_TABLE[bearing_type]
    if rule.depends_on_load_ratio:
        if static_load_ratio is None:
            raise ValueError(
                f"static_load_ratio = None: required for {bearing_type} "
                "(f1 = z (F_s/C_s)^y); give F_s/C_s, greater than 0"
            )
        ratio = float(v.positive("static_load_ratio", static_load_ratio))
        f1 = pick(rule.z) * ratio**rule.y
    else:
        f1 = pick(rule.z)
    return float(pick(f0_range)), float(f1)


__all__ = [
    "bearing_drag_harris",
    "harris_coefficients",
    "VISCOUS_THRESHOLD",
    "VISCOUS_CONSTANT",
    "LOW_SPEED_CONSTANT",
]
