"""Viscous drag of the oil annulus between the concentric input shafts (paper eq 15).

Laminar circular Couette flow between coaxial cylinders, inner radius r1 (outer surface of the
inner shaft), outer radius r2 (bore of the hollow shaft), wetted length L, relative speed dw:

    C = 4 pi mu L dw r1^2 r2^2 / (r2^2 - r1^2).

The paper prints h (a gap) where the length L belongs; the torque must grow with the wetted
length, and with L the formula is the exact Navier-Stokes solution. Narrow-gap limit
(r2 = r1 + delta, delta << r1): C -> 2 pi mu r1^3 L dw / delta, the plane-Couette shear stress
mu r1 dw / delta acting on the area 2 pi r1 L at the arm r1. End effects and Taylor vortices
(Ta = dw^2 r1 delta^3 / nu^2 above about 1700) are not modelled.
"""

from __future__ import annotations

import math

import numba

from dctsync._ufuncs import lazy_vectorize
from dctsync import _validation as v
from dctsync.drag.variant import DEFAULT_VARIANT, PAPER, variant_code


#: Where the model holds (checked by :mod:`dctsync.validity`): ``{quantity: (low, high, source)}``.
#: ``taylor_number`` is Ta = dw^2 r1 delta^3 / nu^2 with dw the slip and delta = r2 - r1; it is
#: checked only where the flow is not Rayleigh-stable (the outer shaft's angular momentum per unit
#: mass, omega2 r2^2, at or above the inner one's: co-rotating shafts with the outer one carrying
#: more angular momentum do not form Taylor vortices).
VALIDITY = {
    "taylor_number": (0.0, 1708.0, "Taylor 1923, narrow gap with the inner cylinder rotating: laminar Couette flow "
                                   "below Ta = 1708 (White, Viscous Fluid Flow, 3rd ed., sec. 5-2)"),
}


@numba.njit(cache=True)
def _concentric_shaft_drag_kernel(slip_speed, inner_radius, outer_radius, length, dynamic_viscosity, variant):
    """Circular Couette torque [N m], sign of ``slip_speed``; SI floats, no checks.

    ``variant`` PAPER: the printed h, read as the radial gap r2 - r1, in place of the length.
    """
    if slip_speed == 0.0:
        return 0.0
    r1s = inner_radius * inner_radius
    r2s = outer_radius * outer_radius
    wetted = outer_radius - inner_radius if variant == PAPER else length
    return 4.0 * math.pi * dynamic_viscosity * wetted * slip_speed * r1s * r2s / (r2s - r1s)


@lazy_vectorize(["float64(float64, float64, float64, float64, float64, float64)"])
def _concentric_shaft_drag_ufunc(slip_speed, inner_radius, outer_radius, length, dynamic_viscosity, variant):
    return _concentric_shaft_drag_kernel(slip_speed, inner_radius, outer_radius, length, dynamic_viscosity, variant)


def concentric_shaft_drag(slip_speed, inner_radius, outer_radius, length, dynamic_viscosity,
                          variant=DEFAULT_VARIANT):
    """Viscous torque of the oil annulus between the two concentric input shafts.

    Laminar circular Couette flow between coaxial cylinders, the paper's eq 15 with the annulus
    length L in place of the printed gap h:
    C = 4 pi mu L dw r1^2 r2^2 / (r2^2 - r1^2). Narrow-gap limit (gap delta = r2 - r1 << r1):
    C -> 2 pi mu r^3 L dw / delta.

    Parameters
    ----------
    slip_speed : array_like
        Speed of the outer shaft relative to the inner one [rad/s].
    inner_radius, outer_radius : array_like
        Outer radius of the inner shaft and bore radius of the hollow shaft [m]; outer > inner.
    length : array_like
        Wetted axial length of the annulus [m].
    dynamic_viscosity : array_like
        Oil dynamic viscosity [Pa s].
    variant : {"corrected", "paper"}
        ``"paper"``: eq 15 as printed, with h where L belongs; h is read as the radial gap
        r2 - r1 (the paper's h is a gap in eqs 10-14 and 20; eq 15 does not define it), so
        ``length`` is unused.

    Returns
    -------
    float or numpy.ndarray
        Torque on the inner shaft, same sign as ``slip_speed`` [N m].

    References
    ----------
    .. [1] F. M. White, Viscous Fluid Flow, 3rd ed., McGraw-Hill (2006), sec. 3-2 (flow between
       rotating concentric cylinders).
    """
    inputs = (slip_speed, inner_radius, outer_radius, length, dynamic_viscosity)
    w = v.finite("slip_speed", slip_speed)
    r1 = v.positive("inner_radius", inner_radius)
    r2 = v.positive("outer_radius", outer_radius)
    v.greater_than("outer_radius", r2, "inner_radius", r1)
    length_ = v.positive("length", length)
    mu = v.positive("dynamic_viscosity", dynamic_viscosity)
    return v.scalar_or_array(_concentric_shaft_drag_ufunc(w, r1, r2, length_, mu, variant_code(variant)), *inputs)


__all__ = ["concentric_shaft_drag"]
