"""The open pack's drag of each model variant, as the transmission evaluates it (:func:`clutch_pack_drag`).

``paper`` evaluates Yuan's eqs 10-14 as printed for one gap carrying the whole pack flow
(:mod:`dctsync.drag.clutch_yuan`); ``corrected`` evaluates the flow-limited film plus mist
(:mod:`dctsync.drag.clutch_flow_limited`) for every wetted gap with its share of the flow, the film steady or
in the state the engine carries (:mod:`dctsync.drag.clutch_film_dynamics`). Grooves change only the
``corrected`` model (:mod:`dctsync.drag.clutch_grooves`).

The engine's flat drag table (:mod:`dctsync.drag_table`) stores the case half ``_clutch_pack_drag_case`` (the
variant's code and ``CLUTCH_CASE_SIZE`` coefficients of its model) and calls the speed halves
(``_clutch_pack_drag_speed``, ``_clutch_pack_drag_film``); ``_clutch_pack_regime`` names the branch the drag
is on, where its kinks are (:mod:`dctsync.kinks`).
"""

from __future__ import annotations

import math

import numba

from dctsync._ufuncs import lazy_vectorize
from dctsync import _validation as v
from dctsync.drag.clutch_flow_limited import (
    _clamped_film_radius,
    _clutch_drag_flow_limited_case,
    _clutch_drag_flow_limited_speed,
    _clutch_drag_of_film,
    _clutch_supply_radius_squared_speed,
)
from dctsync.drag.clutch_grooves import _check_groove_factors
from dctsync.drag.clutch_yuan import (
    _LOG_F_SWITCH_REYNOLDS,
    _LOG_PAPER_F_SWITCH_REYNOLDS,
    _check_film,
    _check_gap,
    _clutch_drag_yuan_case,
    _clutch_drag_yuan_speed,
    _clutch_effective_radius_yuan_speed,
    _signature,
    _slip_log,
)
from dctsync.drag.variant import DEFAULT_VARIANT, PAPER, variant_code

#: Number of coefficients of every ``_clutch_*_case`` tuple that feeds :func:`_clutch_pack_drag_speed`.
CLUTCH_CASE_SIZE = 16


@numba.njit(cache=True)
def _clutch_pack_drag_case(inner_radius, outer_radius, clearance, n_interfaces, pack_flow_rate, density,
                           dynamic_viscosity, surface_tension, contact_angle, mist_viscosity, drum_speed, variant,
                           pumping_factor, shear_factor, capacity_factor, dynamic_film):
    """``(variant, coefficients...)``: the slip-independent part of :func:`_clutch_pack_drag_kernel`.

    ``1 + CLUTCH_CASE_SIZE`` floats: the variant's code, then the coefficients of its model. The groove
    factors and the film's dynamics are the ``corrected`` model's (the paper's equations have neither).
    """
    if variant == PAPER:
        c = _clutch_drag_yuan_case(inner_radius, outer_radius, clearance, 1.0, pack_flow_rate, density,
                                   dynamic_viscosity, surface_tension, contact_angle, variant)
    else:
        c = _clutch_drag_flow_limited_case(inner_radius, outer_radius, clearance, n_interfaces,
                                           pack_flow_rate / n_interfaces, density, dynamic_viscosity, mist_viscosity,
                                           drum_speed, pumping_factor, shear_factor, capacity_factor, dynamic_film)
    return (variant, c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13], c[14],
            c[15])


@numba.njit(cache=True)
def _clutch_pack_drag_speed(slip_speed, variant, c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14, c15):
    """Open-pack drag [N m] at ``slip_speed`` from the coefficients of :func:`_clutch_pack_drag_case`, the film steady."""
    if variant == PAPER:
        return _clutch_drag_yuan_speed(slip_speed, c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12)
    return _clutch_drag_flow_limited_speed(slip_speed, c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14,
                                           c15)


@numba.njit(cache=True)
def _clutch_pack_drag_film(slip_speed, film, variant, c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14,
                           c15):
    """Open-pack drag [N m] at ``slip_speed`` with the film state ``film`` = r_f^2 [m^2] (NaN: the steady film).

    A film held steady (``c15``, the rate scale, 0) and the ``paper`` variant ignore ``film``.
    """
    if variant == PAPER or c15 == 0.0 or film != film:
        return _clutch_pack_drag_speed(slip_speed, variant, c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13,
                                       c14, c15)
    if slip_speed == 0.0:
        return 0.0
    return _clutch_drag_of_film(slip_speed, math.log(abs(slip_speed)), film, c0, c1, c5, c6, c7, c8, c9, c10, c11, c12,
                                c13)


@numba.njit(cache=True)
def _clutch_pack_regime(slip_speed, variant, c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14, c15):
    """Branch of :func:`_clutch_pack_drag_speed` taken at ``slip_speed``: where it changes, the drag has a kink.

    ``3 * film + f``: ``film`` 0 when the film fills the gap (r_eff or r_q at r_o), 2 when it
    has receded to r_i, else 1; ``f`` 1 on the turbulent branch of eq 12, else 0.
    """
    paper = variant == PAPER
    log_w = _slip_log(slip_speed)
    # c2 is log(Re per rad/s) in both variants; the test is the speed halves' (_yuan_flow_coefficients_from_log)
    switch = _LOG_PAPER_F_SWITCH_REYNOLDS if paper else _LOG_F_SWITCH_REYNOLDS
    turbulent_f = 1 if c2 + log_w >= switch else 0
    if paper:
        radius = _clutch_effective_radius_yuan_speed(slip_speed, log_w, c0, c1, c2, c3, c4, c5, c6)
    else:
        radius = _clamped_film_radius(_clutch_supply_radius_squared_speed(slip_speed, log_w, c2, c3, c4), c0, c1)
    film = 0 if radius >= c1 else (2 if radius <= c0 else 1)
    return 3 * film + turbulent_f


@numba.njit(cache=True)
def _clutch_pack_drag_kernel(slip_speed, inner_radius, outer_radius, clearance, n_interfaces, pack_flow_rate,
                             density, dynamic_viscosity, surface_tension, contact_angle, mist_viscosity, drum_speed,
                             variant, pumping_factor, shear_factor, capacity_factor, dynamic_film, film):
    """Open-pack drag of a model variant [N m], sign of ``slip_speed``; SI floats, no checks.

    ``paper``: Yuan as printed, one gap carrying the whole pack flow (the paper never multiplies
    by the number of interfaces). ``corrected``: the flow-limited film plus mist of every wetted
    gap, each with its share of the flow; ``film`` the film state r_f^2 [m^2] or NaN for the steady film.
    """
    c = _clutch_pack_drag_case(inner_radius, outer_radius, clearance, n_interfaces, pack_flow_rate, density,
                               dynamic_viscosity, surface_tension, contact_angle, mist_viscosity, drum_speed, variant,
                               pumping_factor, shear_factor, capacity_factor, dynamic_film)
    return _clutch_pack_drag_film(slip_speed, film, c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10],
                                  c[11], c[12], c[13], c[14], c[15], c[16])


@lazy_vectorize([_signature(15)])
def _clutch_pack_drag_ufunc(w, ri, ro, h, n, q, rho, mu, sigma, theta, mist_mu, drum, variant, pumping, shear):
    return _clutch_pack_drag_kernel(w, ri, ro, h, n, q, rho, mu, sigma, theta, mist_mu, drum, variant, pumping, shear,
                                    1.0, 0.0, math.nan)


def clutch_pack_drag(slip_speed, inner_radius, outer_radius, clearance, n_interfaces, pack_flow_rate, density,
                     dynamic_viscosity, surface_tension, contact_angle, mist_viscosity, drum_speed=0.0,
                     variant=DEFAULT_VARIANT, pumping_factor=1.0, shear_factor=1.0):
    """Open-pack drag of a model variant with its film steady, as the transmission evaluates it [N m].

    ``"paper"``: :func:`.clutch_drag_yuan` as printed for ONE gap carrying the whole
    ``pack_flow_rate`` (``n_interfaces``, ``mist_viscosity``, ``drum_speed`` and the groove factors unused).
    ``"corrected"``: :func:`.clutch_drag_flow_limited` for ``n_interfaces`` gaps with ``pack_flow_rate /
    n_interfaces`` each (``surface_tension`` and ``contact_angle`` unused).

    Parameters
    ----------
    slip_speed, inner_radius, outer_radius, clearance, n_interfaces : array_like
        Relative speed of the plates [rad/s], friction-face radii and the film thickness of one gap
        [m], number of wetted friction interfaces (as :func:`.clutch_drag_flow_limited`).
    pack_flow_rate : array_like
        Cooling flow of the whole pack [m^3/s], >= 0.
    density, dynamic_viscosity, surface_tension, contact_angle : array_like
        Oil density [kg/m^3], viscosity [Pa s], surface tension [N/m], contact angle [rad].
    mist_viscosity : array_like
        Viscosity of the mist in the collapsed region [Pa s].
    drum_speed : array_like
        Absolute speed of the plates the slip is measured from [rad/s] (the engine speed in a DCT).
    variant : {"corrected", "paper"}
    pumping_factor, shear_factor : array_like
        Groove factors of :func:`.clutch_groove_factors` (1 for smooth plates; ``corrected`` only).

    Returns
    -------
    float or numpy.ndarray
        Torque with the sign of ``slip_speed`` [N m].
    """
    inputs = (slip_speed, inner_radius, outer_radius, clearance, n_interfaces, pack_flow_rate, density,
              dynamic_viscosity, surface_tension, contact_angle, mist_viscosity, drum_speed, pumping_factor,
              shear_factor)
    w, ri, ro, h = _check_gap(slip_speed, inner_radius, outer_radius, clearance)
    n = v.count("n_interfaces", n_interfaces)
    q = v.non_negative("pack_flow_rate", pack_flow_rate)
    _, rho, mu, sigma, theta = _check_film(q, density, dynamic_viscosity, surface_tension, contact_angle)
    mist = v.non_negative("mist_viscosity", mist_viscosity)
    drum = v.finite("drum_speed", drum_speed)
    pumping, shear, _ = _check_groove_factors(pumping_factor, shear_factor)
    code = variant_code(variant)
    return v.scalar_or_array(_clutch_pack_drag_ufunc(w, ri, ro, h, n, q, rho, mu, sigma, theta, mist, drum, code,
                                                     pumping, shear), *inputs)


__all__ = ["clutch_pack_drag"]
