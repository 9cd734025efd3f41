"""Tooth friction of a gear mesh: BS ISO/TR 14179-1:2001, the paper's eqs 3-6.

Mesh power loss P_M = f T1 n1 cos^2(beta_w) / (9549 M) [kW] with T1 [N m] and n1 [rpm] the
pinion's torque and speed; divided by the pinion speed this is the torque loss at the pinion

    C_M = f T1 cos^2(beta_w) / M,

with the mechanical advantage (ISO/TR 14179-1, external pairs)

    M   = 2 cos(alpha_w) (H_s + H_t) / (H_s^2 + H_t^2)
    H_s = (u + 1)       [ sqrt(r_o2^2/r_w2^2 - cos^2 alpha_w) - sin alpha_w ]
    H_t = ((u + 1)/u)   [ sqrt(r_o1^2/r_w1^2 - cos^2 alpha_w) - sin alpha_w ]

u = z2/z1 >= 1 (wheel over pinion), H_s the sliding ratio at the start of approach (contact at
the wheel's tip, so the wheel radii r_o2, r_w2), H_t at the end of recess (the pinion's tip,
r_o1, r_w1). The paper prints (gamma - 1) in H_s: that is the internal-gear form; for the
external pairs of a transmission it is (u + 1). For standard 20 deg teeth (module 3 mm, z1 = 20-25)
the printed form gives a loss 4 % (u = 1.08) to 27 % (u = 2-3.5) too small; the error is in the
weighting of approach against recess, so it is not a constant factor.

The friction coefficient is a constant (the paper's choice; 0.03-0.07 in the literature). The
torque T1 is the torque through the mesh, not engine torque.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dctsync._ufuncs import lazy_vectorize
from dctsync import _validation as v
from dctsync.drag.variant import DEFAULT_VARIANT, PAPER, variant_code


#: Where the model holds (:mod:`dctsync.validity`): no numeric range is declared; ISO/TR 14179-1
#: is a rating-level mean over the path of contact with a constant friction coefficient.
VALIDITY: dict = {}


@numba.njit(cache=True)
def _mesh_mechanical_advantage_kernel(
    gear_ratio,
    pressure_angle,
    pinion_tip_radius,
    pinion_pitch_radius,
    gear_tip_radius,
    gear_pitch_radius,
    variant,
):
    """ISO/TR 14179-1 mechanical advantage M [-]. Angles in rad, radii in m; no checks.

    ``variant`` PAPER: H_s with (u - 1) as printed (the internal-gear form).
    """
    u = gear_ratio
    cos_a = math.cos(pressure_angle)
    sin_a = math.sin(pressure_angle)
    cos2 = cos_a * cos_a
    ratio_gear = gear_tip_radius / gear_pitch_radius
    ratio_pinion = pinion_tip_radius / pinion_pitch_radius
    h_s = (u - 1.0 if variant == PAPER else u + 1.0) * (math.sqrt(ratio_gear * ratio_gear - cos2) - sin_a)
    h_t = ((u + 1.0) / u) * (math.sqrt(ratio_pinion * ratio_pinion - cos2) - sin_a)
    return 2.0 * cos_a * (h_s + h_t) / (h_s * h_s + h_t * h_t)


@numba.njit(cache=True)
def _mesh_drag_iso14179_kernel(pinion_torque, friction_coefficient, helix_angle, mechanical_advantage):
    """Mesh friction torque loss at the pinion [N m], sign of ``pinion_torque``; no checks."""
    if pinion_torque == 0.0:
        return 0.0
    cos_b = math.cos(helix_angle)
    return friction_coefficient * pinion_torque * cos_b * cos_b / mechanical_advantage


@lazy_vectorize(["float64(float64, float64, float64, float64, float64, float64, float64)"])
def _mesh_mechanical_advantage_ufunc(u, alpha, ro1, rw1, ro2, rw2, variant):
    return _mesh_mechanical_advantage_kernel(u, alpha, ro1, rw1, ro2, rw2, variant)


@lazy_vectorize(["float64(float64, float64, float64, float64)"])
def _mesh_drag_iso14179_ufunc(torque, f, beta, m):
    return _mesh_drag_iso14179_kernel(torque, f, beta, m)


def mesh_mechanical_advantage(
    gear_ratio,
    pressure_angle,
    pinion_tip_radius,
    pinion_pitch_radius,
    gear_tip_radius,
    gear_pitch_radius,
    variant=DEFAULT_VARIANT,
):
    """Mesh mechanical advantage M of an external gear pair, ISO/TR 14179-1 (paper eqs 4-6).

    Parameters
    ----------
    gear_ratio : array_like
        u = z2/z1, teeth of the wheel (larger gear) over teeth of the pinion; u >= 1 [-].
    pressure_angle : array_like
        Transverse operating pressure angle alpha_w, in (0, pi/2) [rad].
    pinion_tip_radius, pinion_pitch_radius : array_like
        Pinion outside radius r_o1 and operating pitch radius r_w1 [m], r_o1 > r_w1.
    gear_tip_radius, gear_pitch_radius : array_like
        Wheel outside radius r_o2 and operating pitch radius r_w2 [m], r_o2 > r_w2.
    variant : {"corrected", "paper"}
        ``"corrected"``: the (u + 1) form of H_s; ``"paper"``: (u - 1) as printed (eq 5), the
        internal-gear form (M larger, the loss 4-27 % smaller for these pairs).

    Returns
    -------
    float or numpy.ndarray
        M [-].

    References
    ----------
    .. [1] BS ISO/TR 14179-1:2001, Gears - Thermal capacity - Part 1: Rating gear drives with
       thermal equilibrium at 95 C sump temperature.
    """
    inputs = (gear_ratio, pressure_angle, pinion_tip_radius, pinion_pitch_radius,
              gear_tip_radius, gear_pitch_radius)
    u = v.at_least("gear_ratio", gear_ratio, 1.0, "u = z2/z1, wheel teeth over pinion teeth")
    alpha = v.open_interval("pressure_angle", pressure_angle, 0.0, math.pi / 2.0, "rad")
    ro1 = v.positive("pinion_tip_radius", pinion_tip_radius)
    rw1 = v.positive("pinion_pitch_radius", pinion_pitch_radius)
    ro2 = v.positive("gear_tip_radius", gear_tip_radius)
    rw2 = v.positive("gear_pitch_radius", gear_pitch_radius)
    v.greater_than("pinion_tip_radius", ro1, "pinion_pitch_radius", rw1)
    v.greater_than("gear_tip_radius", ro2, "gear_pitch_radius", rw2)
    if all(np.ndim(item) == 0 for item in inputs):  # one pair (a model build): the kernel, not a ufunc built for it
        return v.scalar_or_array(_mesh_mechanical_advantage_kernel(float(u), float(alpha), float(ro1), float(rw1),
                                                                   float(ro2), float(rw2), float(variant_code(variant))),
                                 *inputs)
    return v.scalar_or_array(_mesh_mechanical_advantage_ufunc(u, alpha, ro1, rw1, ro2, rw2, variant_code(variant)),
                             *inputs)


def mesh_drag_iso14179(pinion_torque, friction_coefficient, helix_angle, mechanical_advantage):
    """Tooth-friction torque loss at the pinion, ISO/TR 14179-1 (paper eq 3 divided by speed).

    Parameters
    ----------
    pinion_torque : array_like
        Torque carried by the pinion through this mesh, T1 [N m] (either sign).
    friction_coefficient : array_like
        Mean mesh friction coefficient f >= 0 [-] (0.03-0.07 typical).
    helix_angle : array_like
        Operating helix angle beta_w, |beta_w| <= pi/2 [rad] (0 for spur gears).
    mechanical_advantage : array_like
        M from :func:`mesh_mechanical_advantage` [-], > 0.

    Returns
    -------
    float or numpy.ndarray
        f T1 cos^2(beta_w) / M [N m]: proportional to |T1| with the sign of ``pinion_torque``.

    References
    ----------
    .. [1] BS ISO/TR 14179-1:2001.
    """
    inputs = (pinion_torque, friction_coefficient, helix_angle, mechanical_advantage)
    torque = v.finite("pinion_torque", pinion_torque)
    f = v.non_negative("friction_coefficient", friction_coefficient)
    beta = v.in_range("helix_angle", helix_angle, -math.pi / 2.0, math.pi / 2.0, "rad")
    m = v.positive("mechanical_advantage", mechanical_advantage)
    return v.scalar_or_array(_mesh_drag_iso14179_ufunc(torque, f, beta, m), *inputs)


__all__ = ["mesh_mechanical_advantage", "mesh_drag_iso14179"]
