"""The open clutch's film in time (``corrected`` model): the oil balance of one gap and what a film state gives.

The film state s = r_f^2 [m^2] (the full film reaches r_f; rivulets beyond it carry its outflow) fills with the
supply and drains at the free centrifugal pumping of its edge (:mod:`dctsync.drag.clutch_flow_limited`):
:func:`clutch_film_time_constant` is the time constant of that linear balance, :func:`clutch_film_response` its
closed-form solution at a constant slip and supply, :func:`clutch_drag_of_film` the drag and
:func:`clutch_oil_fraction` the oil-covered share of a state. ``_clutch_film_rate_speed`` is the rate the
engine integrates (:mod:`dctsync.clutch_film`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dctsync._ufuncs import lazy_vectorize
from dctsync import _validation as v
from dctsync.drag.clutch_flow_limited import (
    _check_mist,
    _clutch_drag_flow_limited_case,
    _clutch_drag_of_film,
    _clutch_supply_radius_squared_case,
    _free_pumping_coefficient,
)
from dctsync.drag.clutch_grooves import _check_groove_factors
from dctsync.drag.clutch_yuan import _check_gap, _signature, _slip_log


@numba.njit(cache=True, inline="always")
def _clutch_film_rate_speed(slip_speed, film, supply, log_scale, drum_speed, ro, rate_scale):
    """d(film)/dt [m^2/s] of the film state ``film`` = r_f^2 [m^2] at ``slip_speed`` (the balance of
    :func:`clutch_film_time_constant`).

    ``supply`` is the supply term of ``_clutch_supply_radius_squared_case`` (:mod:`dctsync.drag.clutch_flow_limited`)
    for the flow of the moment; the rate is ``R (supply - g_r (f + 1/4) w_p^2 film)``, zero once the gap is full
    and the supply would overfill it.
    """
    rate = rate_scale * (supply - _free_pumping_coefficient(log_scale + _slip_log(slip_speed), slip_speed, drum_speed)
                         * film)
    if rate > 0.0 and film >= ro * ro:
        return 0.0
    return rate


@lazy_vectorize([_signature(10)])
def _clutch_drag_of_film_ufunc(film, w, ri, ro, h, n, rho, mu, mist_mu, shear):
    if w == 0.0:
        return 0.0
    c = _clutch_drag_flow_limited_case(ri, ro, h, n, 0.0, rho, mu, mist_mu, 0.0, 1.0, shear, 1.0, int(0))  # int(): not a literal
    return _clutch_drag_of_film(w, math.log(abs(w)), film, c[0], c[1], c[5], c[6], c[7], c[8], c[9], c[10], c[11],
                                c[12], c[13])


@numba.njit(cache=True)
def _clutch_film_relaxation_kernel(slip_speed, inner_radius, clearance, flow_rate, density, dynamic_viscosity,
                                   drum_speed, pumping_factor, capacity_factor):
    """``(steady film r_q^2 [m^2], time constant [s])`` of the film's linear relaxation at a constant slip and flow."""
    scale, supply = _clutch_supply_radius_squared_case(inner_radius, clearance, flow_rate, density, dynamic_viscosity,
                                                       pumping_factor)
    pumping = _free_pumping_coefficient(scale + _slip_log(slip_speed), slip_speed, drum_speed)
    h = clearance
    rate_scale = 2.0 * h * h * density * pumping_factor / (dynamic_viscosity * capacity_factor)
    if pumping == 0.0:
        return math.inf, math.inf
    return supply / pumping, 1.0 / (rate_scale * pumping)


@lazy_vectorize([_signature(8)])
def _clutch_film_time_constant_ufunc(w, ri, h, rho, mu, drum, pumping, capacity):
    return _clutch_film_relaxation_kernel(w, ri, h, 0.0, rho, mu, drum, pumping, capacity)[1]


@lazy_vectorize([_signature(12)])
def _clutch_film_response_ufunc(t, film0, w, ri, ro, h, q, rho, mu, drum, pumping, capacity):
    steady, tau = _clutch_film_relaxation_kernel(w, ri, h, q, rho, mu, drum, pumping, capacity)
    full = ro * ro
    start = min(film0, full)
    if start >= full and steady >= full:
        return full
    if not math.isfinite(tau):
        return start
    film = steady + (start - steady) * math.exp(-t / tau)
    return min(film, full)  # filling past full: the gap stays full from the instant it fills


def clutch_film_time_constant(slip_speed, inner_radius, clearance, density, dynamic_viscosity, drum_speed=0.0,
                              pumping_factor=1.0, capacity_factor=1.0):
    """Time constant tau of the oil film of one open-clutch gap at a constant slip [s].

    The film state s = r_f^2 (the full film reaches r_f; rivulets beyond it carry its outflow) obeys the
    oil balance of the gap, ``pi h H ds/dt = q - Q_p(r_f)``: the supply q enters at r_i and the film's edge
    pumps out the free centrifugal flow ``Q_p(r_f) = E (2 pi h^3 rho / mu) g_r (f + 1/4) w_p^2 s``
    (:mod:`dctsync.drag.clutch_flow_limited`). That is linear in s: ``ds/dt = (r_q^2 - s) / tau`` with

        tau = mu H / (2 h^2 rho E g_r (f + 1/4) w_p^2)      (laminar, smooth: 17.6 mu / (rho h^2 w_p^2)),

    the form of the classical centrifugal thinning of a viscous film (Emslie, Bonner & Peck 1958: a free
    film of thickness h0 on a plate at w thins as ``h0 / sqrt(1 + 4 rho w^2 h0^2 t / (3 mu))``). A gap
    empties in the order of tau: seconds for cold oil, tenths of a second warm.

    Parameters
    ----------
    slip_speed : array_like
        Relative speed of the plates [rad/s].
    inner_radius, clearance : array_like
        Inner radius of the friction face (where Yuan's f and G_r are evaluated) and the clearance [m].
    density, dynamic_viscosity : array_like
        Oil density [kg/m^3] and viscosity [Pa s].
    drum_speed : array_like
        Absolute speed of the plates the slip is measured from [rad/s].
    pumping_factor, capacity_factor : array_like
        Groove factors E and H of :func:`.clutch_groove_factors` (1 for smooth plates).

    Returns
    -------
    float or numpy.ndarray
        tau [s], ``inf`` where neither plate turns.

    References
    ----------
    .. [1] A. G. Emslie, F. T. Bonner, L. G. Peck, "Flow of a viscous liquid on a rotating disk",
       J. Appl. Phys. 29, 858-862 (1958).
    """
    inputs = (slip_speed, inner_radius, clearance, density, dynamic_viscosity, drum_speed, pumping_factor,
              capacity_factor)
    w = v.finite("slip_speed", slip_speed)
    ri = v.positive("inner_radius", inner_radius)
    h = v.positive("clearance", clearance)
    rho = v.positive("density", density)
    mu = v.positive("dynamic_viscosity", dynamic_viscosity)
    drum = v.finite("drum_speed", drum_speed)
    pumping, _, capacity = _check_groove_factors(pumping_factor, 1.0, capacity_factor)
    if all(np.ndim(item) == 0 for item in inputs):  # one gap (a shift's summary): the kernel, not a ufunc built for it
        tau = _clutch_film_relaxation_kernel(float(w), float(ri), float(h), 0.0, float(rho), float(mu), float(drum),
                                             float(pumping), float(capacity))[1]
    else:
        tau = _clutch_film_time_constant_ufunc(w, ri, h, rho, mu, drum, pumping, capacity)
    v.no_overflow(tau, *inputs, overflowed=np.isnan(tau))  # inf is the answer where neither plate turns
    return float(tau) if all(np.ndim(item) == 0 for item in inputs) else tau


def clutch_film_response(time, initial_film, slip_speed, inner_radius, outer_radius, clearance, flow_rate, density,
                         dynamic_viscosity, drum_speed=0.0, pumping_factor=1.0, capacity_factor=1.0):
    """Film state r_f^2 of one gap after ``time`` at a constant slip and supply [m^2] (closed form).

    The solution of the film's balance (:func:`clutch_film_time_constant`): ``s(t) = r_q^2 + (s_0 - r_q^2)
    exp(-t / tau)``, with the gap full (s = r_o^2) from the instant it fills where the supply exceeds what a
    full film pumps out. The steady film of :func:`.clutch_film_radius_flow_limited` is its limit of long times.

    Parameters
    ----------
    time : array_like
        Time since the conditions were set [s], >= 0.
    initial_film : array_like
        The film state at ``time`` 0, r_f^2 [m^2], >= 0 (above r_o^2: full).
    slip_speed, inner_radius, outer_radius, clearance, flow_rate, density, dynamic_viscosity, drum_speed
        As :func:`.clutch_film_radius_flow_limited` (``flow_rate`` through one gap [m^3/s]).
    pumping_factor, capacity_factor : array_like
        Groove factors E and H (:func:`.clutch_groove_factors`).

    Returns
    -------
    float or numpy.ndarray
        r_f^2 [m^2] in [0, r_o^2].
    """
    inputs = (time, initial_film, slip_speed, inner_radius, outer_radius, clearance, flow_rate, density,
              dynamic_viscosity, drum_speed, pumping_factor, capacity_factor)
    t = v.non_negative("time", time)
    film = v.non_negative("initial_film", initial_film)
    w, ri, ro, h = _check_gap(slip_speed, inner_radius, outer_radius, clearance)
    q = v.non_negative("flow_rate", flow_rate)
    rho = v.positive("density", density)
    mu = v.positive("dynamic_viscosity", dynamic_viscosity)
    drum = v.finite("drum_speed", drum_speed)
    pumping, _, capacity = _check_groove_factors(pumping_factor, 1.0, capacity_factor)
    return v.scalar_or_array(_clutch_film_response_ufunc(t, film, w, ri, ro, h, q, rho, mu, drum, pumping, capacity),
                             *inputs)


def clutch_drag_of_film(film, slip_speed, inner_radius, outer_radius, clearance, n_interfaces, density,
                        dynamic_viscosity, mist_viscosity, shear_factor=1.0):
    """Drag of an open pack whose gaps hold the film state ``film`` = r_f^2 [N m] (``corrected`` model).

    The shear of :func:`.clutch_drag_flow_limited` with the film's reach taken from the state instead of the
    steady supply balance: a full film to r_f (clamped to [r_i, r_o]), rivulets beyond it covering
    ``film / r^2`` of the area, a mist in the rest. Equal to :func:`.clutch_drag_flow_limited` when ``film``
    is its steady r_q^2.

    Parameters
    ----------
    film : array_like
        Film state r_f^2 [m^2], >= 0.
    slip_speed, inner_radius, outer_radius, clearance, n_interfaces, density, dynamic_viscosity, mist_viscosity
        As :func:`.clutch_drag_flow_limited`.
    shear_factor : array_like
        Groove factor S (:func:`.clutch_groove_factors`).

    Returns
    -------
    float or numpy.ndarray
        Torque with the sign of ``slip_speed`` [N m].
    """
    inputs = (film, slip_speed, inner_radius, outer_radius, clearance, n_interfaces, density, dynamic_viscosity,
              mist_viscosity, shear_factor)
    state = v.non_negative("film", film)
    w, ri, ro, h = _check_gap(slip_speed, inner_radius, outer_radius, clearance)
    n = v.count("n_interfaces", n_interfaces)
    rho = v.positive("density", density)
    mu = v.positive("dynamic_viscosity", dynamic_viscosity)
    mist = _check_mist(mist_viscosity, mu)
    shear = _check_groove_factors(1.0, shear_factor)[1]
    return v.scalar_or_array(_clutch_drag_of_film_ufunc(state, w, ri, ro, h, n, rho, mu, mist, shear), *inputs)


def clutch_oil_fraction(film, inner_radius, outer_radius):
    """Share of one gap's friction face covered by oil (full film plus rivulets) in the film state ``film`` [-].

    The full film covers r_i..r_f and rivulets cover ``film / r^2`` of the area beyond it (continuity: they
    carry the film's outflow at the free pumping rate), so the oil-covered share is

        (s - r_i^2 + s ln(r_o^2 / s)) / (r_o^2 - r_i^2)   for r_i^2 <= s <= r_o^2,
        s ln(r_o^2 / r_i^2) / (r_o^2 - r_i^2)             below r_i^2 (rivulets only),

    1 for a full gap, 0 for a dry one; it is also the gap's oil volume over a full gap's (smooth plates).

    Parameters
    ----------
    film : array_like
        Film state r_f^2 [m^2], >= 0.
    inner_radius, outer_radius : array_like
        Friction-face radii [m].

    Returns
    -------
    float or numpy.ndarray
        The share in [0, 1].
    """
    s = v.non_negative("film", film)
    ri = v.positive("inner_radius", inner_radius)
    ro = v.positive("outer_radius", outer_radius)
    v.greater_than("outer_radius", ro, "inner_radius", ri)
    ri2, ro2 = ri * ri, ro * ro
    clamped = np.minimum(s, ro2)
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = np.where(clamped > 0.0, clamped * np.log(ro2 / np.where(clamped > 0.0, clamped, 1.0)), 0.0)
        share = np.where(clamped >= ri2, (clamped - ri2 + inside) / (ro2 - ri2),
                         clamped * np.log(ro2 / ri2) / (ro2 - ri2))
    return v.scalar_or_array(np.clip(share, 0.0, 1.0), film, inner_radius, outer_radius)


__all__ = ["clutch_film_time_constant", "clutch_film_response", "clutch_drag_of_film", "clutch_oil_fraction"]
