"""Yuan et al.'s film in an open clutch gap (paper eqs 10-14, corrected) and the Newtonian full film.

:func:`clutch_effective_radius_yuan` is the film's reach (eq 14), :func:`clutch_drag_yuan` the drag of a pack
of such gaps (eqs 10-11), :func:`clutch_drag_newtonian` its low-slip limit. The ``paper`` variant's pack
(:mod:`dctsync.drag.clutch_pack`) is this model for one gap carrying the whole pack flow. Yuan's f and G_r
(eqs 12-13) also drive the flow-limited film (:mod:`dctsync.drag.clutch_flow_limited`), so they live here with
the log of the slip and the argument checks of one gap that every clutch model shares.

Per wetted gap (one friction interface: a friction face and the separator face opposite it,
clearance h, slip dw), the shear torque with the turbulence correction of Yuan et al. (eq 10-11) is

    C_gap = int_{r_i}^{r_eff} (2 pi mu |dw| r^3 / h) (1 + 0.0012 Re_h^0.94) dr,
    Re_h = rho |dw| r h / mu,

which has the closed form

    C_gap = (2 pi mu |dw| / h) [ (r_eff^4 - r_i^4)/4
                                + 0.0012 (rho |dw| h / mu)^0.94 (r_eff^4.94 - r_i^4.94)/4.94 ].

The pack torque is n_interfaces * C_gap, with the sign of the slip: the paper gives the torque of
one gap and never multiplies by the number of friction interfaces (a pack with k friction plates
has 2k wetted interfaces).

Effective outer radius (eq 14, corrected). The film reaches r_eff where the centrifugal pressure
rise balances the viscous pressure drop of the radial supply flow and the capillary pressure:

    f(r) = A (r^2 - r_i^2) - B (r - r_i) - C_s = 0,
    A = (rho dw^2 / 2)(f + 1/4),  B = mu Q / (2 pi r_m h^3 G_r),  C_s = 2 sigma cos(theta) / h,

r_m = (r_i + r_o)/2 and Q the oil flow through this gap [m^3/s]. The paper prints
"2 pi cos(theta)/h": the surface tension sigma was lost (the term must be a pressure). Since
f(r_i) = -C_s <= 0 and f is a convex parabola, there is exactly one root above r_i (the larger
root). If f(r_o) <= 0 the film fills the gap and r_eff = r_o (this covers zero slip, where A = 0,
without a division); otherwise r_eff is that root, evaluated without cancellation, and never
exceeds r_o. Dimensionless coefficients evaluated at the inner radius (where the flow enters; the
paper's remark under eq 13):

    f   = 0.885 Re^-0.367 (Re >= 506.6),  0.09 (Re < 506.6)  (eq 12; switch where they meet)
    G_r = 1 / (12 (1 + 0.00069 Re^0.95))                     (eq 13, corrected)

The paper prints G_r = (1/12)(1 + 0.00069 Re^0.95), rising with Re. G_r is the radial
pressure-flow coefficient of turbulent lubrication theory (Q = -G_r h^3/mu dp/dr, 1/12 in laminar
flow): turbulence adds eddy viscosity and lowers it, so it must fall with Re. We use the
reciprocal form, which equals 1/12 in the laminar limit. We could not check Yuan's text itself;
the choice follows the physics (see docs/models.md). With either form r_eff does not increase
with |dw|: dr_eff/d|dw| has the sign of dB/d|dw| - (r + r_i) dA/d|dw|, and at the root
A (r + r_i) > B, d ln A/d ln|dw| >= 1.633, d ln B/d ln|dw| < 0.95 (f is continuous at the
switch).

Low-slip limit: r_eff = r_o and Re_h -> 0, so the model tends to the Newtonian full-film torque
n pi mu dw (r_o^4 - r_i^4) / (2 h) (:func:`clutch_drag_newtonian`). The paper cites Kitabayashi
et al. (SAE 2003-01-1973) for "the ideal case, accurate in low speed ranges"; that is the
Newtonian shear of a full film, which is what :func:`clutch_drag_newtonian` implements. We could
not consult Kitabayashi's paper; its further factors (grooves, flow-limited film) are not
implemented.
"""

from __future__ import annotations

import math

import numba

from dctsync._ufuncs import lazy_vectorize
from dctsync import _validation as v
from dctsync.drag.variant import DEFAULT_VARIANT, PAPER, variant_code

#: Re_h switch of the centrifugal coefficient f (eq 12): where the two branches meet,
#: (0.885 / 0.09)^(1 / 0.367) = 506.6. The paper's 500 leaves a 0.6 % jump in f (0.0905 against
#: 0.09), which makes the drag discontinuous for no physical reason.
F_SWITCH_REYNOLDS = (0.885 / 0.09) ** (1.0 / 0.367)
#: The switch as printed (paper variant).
PAPER_F_SWITCH_REYNOLDS = 500.0
#: The paper variant's reading of the printed capillary term "2 pi cos(theta)/h" (without sigma,
#: dimensionally meaningless): ``PAPER_CAPILLARY_FACTOR * sigma cos(theta) / h``.
PAPER_CAPILLARY_FACTOR = 2.0 * math.pi
# The switches as logs: the speed halves form log Re = log(Re per rad/s) + log|slip| (one log of the slip,
# shared with the other powers of it) and compare it with these.
_LOG_F_SWITCH_REYNOLDS = math.log(F_SWITCH_REYNOLDS)
_LOG_PAPER_F_SWITCH_REYNOLDS = math.log(PAPER_F_SWITCH_REYNOLDS)


@numba.njit(cache=True)
def _yuan_flow_coefficients_from_log(log_reynolds, variant):
    """Yuan's f (eq 12) and G_r (eq 13) at ``Re = exp(log_reynolds)`` (``-inf``: Re = 0)."""
    paper = variant == PAPER
    # Re^-0.367 and Re^0.95 from one log (exp and log cost less than pow: drag.powers)
    if log_reynolds >= (_LOG_PAPER_F_SWITCH_REYNOLDS if paper else _LOG_F_SWITCH_REYNOLDS):
        f = 0.885 * math.exp(-0.367 * log_reynolds)
    else:
        f = 0.09
    re_095 = math.exp(0.95 * log_reynolds)  # (exactly 0 at Re = 0)
    if paper:
        g_r = (1.0 + 0.00069 * re_095) / 12.0
    else:
        g_r = 1.0 / (12.0 * (1.0 + 0.00069 * re_095))
    return f, g_r


@numba.njit(cache=True, inline="always")
def _slip_log(slip_speed):
    """``log|slip_speed|`` [-], ``-inf`` at zero slip (no log of 0, whose flag numpy would report from a ufunc)."""
    w = abs(slip_speed)
    return math.log(w) if w > 0.0 else -math.inf


# Each kernel is split in two: ``_<name>_case`` folds everything that does not depend on the slip
# into a tuple of coefficients once per case (temperature, geometry), ``_<name>_speed`` evaluates the
# model at one slip from them. ``_<name>_kernel`` is the composition; the engine's flat drag table
# (:mod:`dctsync.drag_table`) stores the case coefficients and calls the speed halves.


@numba.njit(cache=True)
def _clutch_effective_radius_yuan_case(inner_radius, outer_radius, clearance, flow_rate, density, dynamic_viscosity,
                                       surface_tension, contact_angle, variant):
    """Slip-independent coefficients of eq 14: ``(r_i, r_o, log(Re_i per rad/s), rho/2, B g_r, C_s, variant)``."""
    ri = inner_radius
    ro = outer_radius
    h = clearance
    r_m = 0.5 * (ri + ro)
    b_scale = dynamic_viscosity * flow_rate / (2.0 * math.pi * r_m * h * h * h)
    c = (PAPER_CAPILLARY_FACTOR if variant == PAPER else 2.0) * surface_tension * math.cos(contact_angle) / h
    return ri, ro, math.log(density * ri * h / dynamic_viscosity), 0.5 * density, b_scale, c, variant


@numba.njit(cache=True)
def _clutch_effective_radius_yuan_speed(slip_speed, log_slip, ri, ro, log_scale, half_density, b_scale, c, variant):
    """r_eff [m] at ``slip_speed`` from :func:`_clutch_effective_radius_yuan_case`'s coefficients.

    ``log_slip`` is :func:`_slip_log` of ``slip_speed``, which the caller shares with its other powers of the slip.
    """
    w = abs(slip_speed)
    f, g_r = _yuan_flow_coefficients_from_log(log_scale + log_slip, variant)
    a = half_density * w * w * (f + 0.25)
    b = b_scale / g_r
    f_outer = a * (ro * ro - ri * ri) - b * (ro - ri) - c
    if f_outer <= 0.0:
        return ro
    # here a > 0; with x = r - r_i: a x^2 + (2 a r_i - b) x - c = 0, larger root
    p = 2.0 * a * ri - b
    root = math.sqrt(p * p + 4.0 * a * c)
    if p >= 0.0:
        denominator = p + root
        x = 2.0 * c / denominator if denominator > 0.0 else 0.0
    else:
        x = (root - p) / (2.0 * a)
    r = ri + x
    return r if r < ro else ro


@numba.njit(cache=True)
def _clutch_effective_radius_yuan_kernel(slip_speed, inner_radius, outer_radius, clearance,
                                         flow_rate, density, dynamic_viscosity, surface_tension,
                                         contact_angle, variant):
    """Effective film outer radius r_eff [m], r_i < r_eff <= r_o; SI floats, no checks."""
    ri, ro, scale, half_density, b_scale, c, code = _clutch_effective_radius_yuan_case(
        inner_radius, outer_radius, clearance, flow_rate, density, dynamic_viscosity, surface_tension, contact_angle,
        variant)
    return _clutch_effective_radius_yuan_speed(slip_speed, _slip_log(slip_speed), ri, ro, scale, half_density, b_scale, c,
                                               code)


@numba.njit(cache=True)
def _clutch_drag_yuan_case(inner_radius, outer_radius, clearance, n_interfaces, flow_rate, density,
                           dynamic_viscosity, surface_tension, contact_angle, variant):
    """Slip-independent coefficients of eqs 10-14 (``CLUTCH_CASE_SIZE`` floats, :mod:`.clutch_pack`)."""
    ri, ro, scale, half_density, b_scale, c, code = _clutch_effective_radius_yuan_case(
        inner_radius, outer_radius, clearance, flow_rate, density, dynamic_viscosity, surface_tension, contact_angle,
        variant)
    prefactor = n_interfaces * 2.0 * math.pi * dynamic_viscosity / clearance
    return (ri, ro, scale, half_density, b_scale, c, code, ri ** 4, ri ** 4.94,
            math.log(density * clearance / dynamic_viscosity), prefactor, ro ** 4, ro ** 4.94, 0.0, 0.0, 0.0)


@numba.njit(cache=True)
def _clutch_drag_yuan_speed(slip_speed, ri, ro, log_scale, half_density, b_scale, c, variant, ri4, ri494, log_k_scale,
                            prefactor, ro4, ro494):
    """Open-pack drag of eqs 10-14 [N m] at ``slip_speed`` from :func:`_clutch_drag_yuan_case`.

    Every power of the slip (Re^-0.367, Re^0.95, (rho w h / mu)^0.94) is an ``exp`` of one log of it.
    """
    if slip_speed == 0.0:
        return 0.0
    w = abs(slip_speed)
    log_w = math.log(w)
    re = _clutch_effective_radius_yuan_speed(slip_speed, log_w, ri, ro, log_scale, half_density, b_scale, c, variant)
    if re == ro:  # the film fills the gap: its powers are the case's
        re4, re494 = ro4, ro494
    else:
        re4, re494 = re ** 4, re ** 4.94
    laminar = (re4 - ri4) / 4.0
    turbulent = 0.0012 * math.exp(0.94 * (log_k_scale + log_w)) * (re494 - ri494) / 4.94
    magnitude = prefactor * w * (laminar + turbulent)
    return magnitude if slip_speed > 0.0 else -magnitude


@numba.njit(cache=True)
def _clutch_drag_yuan_kernel(slip_speed, inner_radius, outer_radius, clearance, n_interfaces,
                             flow_rate, density, dynamic_viscosity, surface_tension,
                             contact_angle, variant):
    """Open-pack drag [N m], sign of ``slip_speed``; SI floats, no checks."""
    c = _clutch_drag_yuan_case(inner_radius, outer_radius, clearance, n_interfaces, flow_rate, density,
                               dynamic_viscosity, surface_tension, contact_angle, variant)
    return _clutch_drag_yuan_speed(slip_speed, c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11],
                                   c[12])


@numba.njit(cache=True)
def _clutch_drag_newtonian_kernel(slip_speed, inner_radius, outer_radius, clearance, n_interfaces,
                                  dynamic_viscosity):
    """n pi mu dw (r_o^4 - r_i^4) / (2 h) [N m]; SI floats, no checks."""
    if slip_speed == 0.0:
        return 0.0
    return (n_interfaces * math.pi * dynamic_viscosity * slip_speed
            * (outer_radius ** 4 - inner_radius ** 4) / (2.0 * clearance))


def _signature(arguments):
    return "float64(" + ", ".join(["float64"] * arguments) + ")"


@lazy_vectorize([_signature(10)])
def _clutch_effective_radius_yuan_ufunc(w, ri, ro, h, q, rho, mu, sigma, theta, variant):
    return _clutch_effective_radius_yuan_kernel(w, ri, ro, h, q, rho, mu, sigma, theta, variant)


@lazy_vectorize([_signature(11)])
def _clutch_drag_yuan_ufunc(w, ri, ro, h, n, q, rho, mu, sigma, theta, variant):
    return _clutch_drag_yuan_kernel(w, ri, ro, h, n, q, rho, mu, sigma, theta, variant)


@lazy_vectorize(["float64(float64, float64, float64, float64, float64, float64)"])
def _clutch_drag_newtonian_ufunc(w, ri, ro, h, n, mu):
    return _clutch_drag_newtonian_kernel(w, ri, ro, h, n, mu)


def _check_gap(slip_speed, inner_radius, outer_radius, clearance):
    w = v.finite("slip_speed", slip_speed)
    ri = v.positive("inner_radius", inner_radius)
    ro = v.positive("outer_radius", outer_radius)
    v.greater_than("outer_radius", ro, "inner_radius", ri)
    h = v.positive("clearance", clearance)
    return w, ri, ro, h


def _check_film(flow_rate, density, dynamic_viscosity, surface_tension, contact_angle):
    return (
        v.non_negative("flow_rate", flow_rate),
        v.positive("density", density),
        v.positive("dynamic_viscosity", dynamic_viscosity),
        v.non_negative("surface_tension", surface_tension),
        v.in_range("contact_angle", contact_angle, 0.0, math.pi / 2.0, "rad"),
    )


def clutch_effective_radius_yuan(slip_speed, inner_radius, outer_radius, clearance, flow_rate,
                                 density, dynamic_viscosity, surface_tension, contact_angle,
                                 variant=DEFAULT_VARIANT):
    """Outer radius of the oil film in one open-clutch gap, Yuan et al. (paper eq 14, corrected).

    Parameters
    ----------
    slip_speed : array_like
        Speed of the friction plates relative to the separator plates [rad/s] (sign unused).
    inner_radius, outer_radius : array_like
        Inner and outer radius of the friction face [m]; outer > inner.
    clearance : array_like
        Oil film thickness h of one gap [m] (0.1-0.2 mm is common).
    flow_rate : array_like
        Oil flow through this one gap, Q [m^3/s] (the pack's cooling flow divided by the number
        of wetted gaps), >= 0.
    density, dynamic_viscosity : array_like
        Oil density [kg/m^3] and dynamic viscosity [Pa s].
    surface_tension : array_like
        Oil surface tension sigma [N/m], >= 0.
    contact_angle : array_like
        Static contact angle theta of the oil on the plates, in [0, pi/2] [rad].
    variant : {"corrected", "paper"}
        ``"paper"``: G_r, the f switch (Re 500) and the capillary term as printed (the latter
        read as 2 pi sigma cos(theta)/h, see docs/models.md); ``"corrected"``: the fixes above.

    Returns
    -------
    float or numpy.ndarray
        r_eff [m], inner_radius < r_eff <= outer_radius; r_eff = outer_radius at zero slip and it
        does not increase with |slip_speed|.

    References
    ----------
    .. [1] Y. Yuan, E. A. Liu, J. Hill, Q. Zou, "An improved hydrodynamic model for open wet
       transmission clutches", ASME J. Fluids Eng. 129(3), 333-337 (2007).
    """
    inputs = (slip_speed, inner_radius, outer_radius, clearance, flow_rate, density,
              dynamic_viscosity, surface_tension, contact_angle)
    w, ri, ro, h = _check_gap(slip_speed, inner_radius, outer_radius, clearance)
    q, rho, mu, sigma, theta = _check_film(flow_rate, density, dynamic_viscosity, surface_tension,
                                           contact_angle)
    result = _clutch_effective_radius_yuan_ufunc(w, ri, ro, h, q, rho, mu, sigma, theta, variant_code(variant))
    return v.scalar_or_array(result, *inputs)


def clutch_drag_yuan(slip_speed, inner_radius, outer_radius, clearance, n_interfaces, flow_rate,
                     density, dynamic_viscosity, surface_tension, contact_angle, variant=DEFAULT_VARIANT):
    """Drag torque of an open multiplate wet clutch, Yuan et al. (paper eqs 10-14, corrected).

    n_interfaces times the per-gap integral of eq 10 from r_i to r_eff
    (:func:`clutch_effective_radius_yuan`), in closed form; see the module docstring.

    Parameters
    ----------
    slip_speed : array_like
        Speed of the friction plates relative to the separator plates [rad/s].
    inner_radius, outer_radius, clearance : array_like
        Friction-face radii and the film thickness of one gap [m].
    n_interfaces : array_like
        Number of wetted friction interfaces (gaps) of the pack, a whole number >= 1.
    flow_rate : array_like
        Oil flow through ONE gap [m^3/s].
    density, dynamic_viscosity, surface_tension, contact_angle : array_like
        Oil density [kg/m^3], viscosity [Pa s], surface tension [N/m], contact angle [rad].
    variant : {"corrected", "paper"}
        Form of eqs 12-14, as :func:`clutch_effective_radius_yuan`.

    Returns
    -------
    float or numpy.ndarray
        Torque on the friction plates with the sign of ``slip_speed`` [N m], odd in it.

    References
    ----------
    .. [1] Y. Yuan, E. A. Liu, J. Hill, Q. Zou, J. Fluids Eng. 129(3), 333-337 (2007).
    """
    inputs = (slip_speed, inner_radius, outer_radius, clearance, n_interfaces, flow_rate, density,
              dynamic_viscosity, surface_tension, contact_angle)
    w, ri, ro, h = _check_gap(slip_speed, inner_radius, outer_radius, clearance)
    n = v.count("n_interfaces", n_interfaces)
    q, rho, mu, sigma, theta = _check_film(flow_rate, density, dynamic_viscosity, surface_tension,
                                           contact_angle)
    result = _clutch_drag_yuan_ufunc(w, ri, ro, h, n, q, rho, mu, sigma, theta, variant_code(variant))
    return v.scalar_or_array(result, *inputs)


def clutch_drag_newtonian(slip_speed, inner_radius, outer_radius, clearance, n_interfaces,
                          dynamic_viscosity):
    """Full-film Newtonian drag of an open wet clutch: n pi mu dw (r_o^4 - r_i^4) / (2 h).

    Laminar Couette shear over the whole friction face of each gap; the low-speed model the
    paper attributes to Kitabayashi et al. and the low-slip limit of :func:`clutch_drag_yuan`.

    Parameters
    ----------
    slip_speed : array_like
        Relative speed of the plates [rad/s].
    inner_radius, outer_radius, clearance : array_like
        Friction-face radii and film thickness [m].
    n_interfaces : array_like
        Number of wetted friction interfaces, a whole number >= 1.
    dynamic_viscosity : array_like
        Oil dynamic viscosity [Pa s].

    Returns
    -------
    float or numpy.ndarray
        Torque with the sign of ``slip_speed`` [N m].

    References
    ----------
    .. [1] H. Kitabayashi, Y. Chen, H. Hiraki, "Analysis of the various factors affecting drag
       torque in multiple-plate wet clutches", SAE 2003-01-1973 (2003).
    """
    inputs = (slip_speed, inner_radius, outer_radius, clearance, n_interfaces, dynamic_viscosity)
    w, ri, ro, h = _check_gap(slip_speed, inner_radius, outer_radius, clearance)
    n = v.count("n_interfaces", n_interfaces)
    mu = v.positive("dynamic_viscosity", dynamic_viscosity)
    return v.scalar_or_array(_clutch_drag_newtonian_ufunc(w, ri, ro, h, n, mu), *inputs)


__all__ = ["clutch_effective_radius_yuan", "clutch_drag_yuan", "clutch_drag_newtonian"]
