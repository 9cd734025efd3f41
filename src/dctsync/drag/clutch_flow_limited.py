"""The flow-limited film plus mist of the ``corrected`` clutch model: supply radius, film radius and drag.

:func:`clutch_film_radius_flow_limited` is how far the full film reaches, :func:`clutch_drag_flow_limited` the
drag of a pack of such gaps with the film steady; the shear of a film of any reach (``_clutch_drag_of_film``)
also serves the film in time (:mod:`dctsync.drag.clutch_film_dynamics`). Grooves enter through the factors of
:mod:`dctsync.drag.clutch_grooves`.

Yuan's film (:mod:`dctsync.drag.clutch_yuan`) ends where the pressure returns to ambient and the gap
beyond carries nothing, although the whole supply q still crosses it, and the pressure balance uses
one mean radius r_m. Here the same lubrication equation (Yuan's centrifugal and flow coefficients f
and G_r, eqs 12-13 corrected) is used without the r_m shortcut. With zero pressure gradient a full film at radius r pumps the
free centrifugal flow

    Q_p(r) = 2 pi G_r h^3 rho w_p^2 (f + 1/4) r^2 / mu      (laminar: pi rho w_p^2 r^2 h^3 / (20 mu))

(for laminar Couette flow the exact coefficient of rho w_p^2 r is 3/10 where Yuan's f + 1/4 is
0.34). In a DCT both plate sets turn: the drum at w1 (the engine) and the other set at
w2 = w1 + dw. The centrifugal body force rho r (w1 + dw z/h)^2 of the Couette film, integrated
against the parabolic Poiseuille profile (mean of z(h - z)/(2 mu)), gives the pumping of a film over
a plate at rest slipping at w_p, with w_p^2 = w1^2 + w2^2 + (4/3) w1 w2 (= dw^2 on a rig whose
separator plates stand still; Ekman number nu/(w h^2) >> 1, so Coriolis effects are negligible).
This co-rotation generalisation is derived here; it is what makes a warm DCT pack's film
flow-limited even at small slip. A full film at r holds only while the supply covers it, Q_p(r) <= q: it fills
r_i <= r <= r_q with r_q^2 = q mu / (2 pi G_r h^3 rho w_p^2 (f + 1/4)) (the radius where the
free pumping equals the supply). Beyond r_q the supply crosses the gap as rivulets of full film
moving at the free pumping rate, which cover the area fraction alpha(r) = q / Q_p(r) =
(r_q / r)^2 (continuity; alpha = 1 at r_q, so the drag is continuous); the rest of the gap holds
an air-oil mist of viscosity mu_mist (Iqbal et al. 2013 model the collapsed region as a mist film;
their equations could not be consulted, so the mist shear here is plane Couette shear of the
gear-box mist, mu_mist dw r / h, laminar). Per gap, with k = rho dw h / mu and s = r_q clamped to
[r_i, r_o]:

    C_gap = (2 pi dw / h) { mu [ (s^4 - r_i^4)/4 + 0.0012 k^0.94 (s^4.94 - r_i^4.94)/4.94 ]
                            + mu r_q^2 [ (r_o^2 - s^2)/2 + 0.0012 k^0.94 (r_o^2.94 - s^2.94)/2.94 ]
                            + mu_mist [ (r_o^4 - s^4)/4 - r_q^2 (r_o^2 - s^2)/2 ] }

and the pack torque is n_interfaces * C_gap with q = Q_pack / n_interfaces. Consequences, each a
test: the full film (and the Newtonian limit) below the slip where Q_p(r_o) = q; a maximum just
above it (about 1.1 times that slip for laminar flow), at a slip that grows as sqrt(q), so more
supply gives a larger maximum at a higher slip; more interfaces never lower the drag at a fixed
pack flow (the rivulet drag of the pack, ~ q n, is independent of n, the mist and full-film parts
grow with it); drag falls with temperature (mu) and with clearance. The trends are stated (and
tested) for a rig (w1 = 0); with a turning drum the drag is not odd in the slip alone, but odd
under swapping the plate sets or reversing both. Grooves scale the pumping, the shear and the film's
capacity (:func:`dctsync.drag.clutch_groove_factors`). Not modelled: plate wobble and the
high-slip rise it causes, and any effect of co-rotation beyond the pumping (Yuan's f and G_r are
evaluated at the slip's Reynolds number).
"""

from __future__ import annotations

import math

import numba

from dctsync._ufuncs import lazy_vectorize
from dctsync import _validation as v
from dctsync.drag.clutch_grooves import _check_groove_factors
from dctsync.drag.clutch_yuan import _check_gap, _signature, _slip_log, _yuan_flow_coefficients_from_log
from dctsync.drag.powers import positive_power
from dctsync.drag.variant import CORRECTED


@numba.njit(cache=True)
def _pumping_speed_squared_kernel(slip_speed, drum_speed):
    """w_p^2 = w1^2 + w2^2 + (4/3) w1 w2 [rad^2/s^2], plates at w1 = drum_speed and w2 = w1 + slip_speed.

    The centrifugal pumping of a laminar Couette film whose walls turn at w1 and w2 equals that of
    a film over a stationary plate slipping at w_p (w_p = |slip| on a rig with one plate at rest).
    """
    w1 = drum_speed
    w2 = drum_speed + slip_speed
    return w1 * w1 + w2 * w2 + (4.0 / 3.0) * w1 * w2


@numba.njit(cache=True)
def _clutch_supply_radius_squared_case(inner_radius, clearance, flow_rate, density, dynamic_viscosity, pumping_factor):
    """Slip-independent coefficients of r_q^2: ``(log(Re_i per rad/s), q mu / (2 pi h^3 rho E))``.

    ``pumping_factor`` E multiplies the free pumping of the smooth gap (grooves: :func:`.clutch_groove_factors`).
    """
    h = clearance
    return (math.log(density * inner_radius * h / dynamic_viscosity),
            flow_rate * dynamic_viscosity / (2.0 * math.pi * h * h * h * density * pumping_factor))


@numba.njit(cache=True, inline="always")
def _free_pumping_coefficient(log_reynolds, slip_speed, drum_speed):
    """g_r (f + 1/4) w_p^2 [rad^2/s^2]: the free centrifugal pumping of a full film at radius r is
    ``2 pi h^3 rho E / mu`` times this times r^2 (Yuan's f and G_r, eqs 12-13 corrected, at Re_i)."""
    f, g_r = _yuan_flow_coefficients_from_log(log_reynolds, CORRECTED)
    return g_r * _pumping_speed_squared_kernel(slip_speed, drum_speed) * (f + 0.25)


@numba.njit(cache=True)
def _clutch_supply_radius_squared_speed(slip_speed, log_slip, log_scale, supply, drum_speed):
    """r_q^2 [m^2] at ``slip_speed`` from :func:`_clutch_supply_radius_squared_case`; inf without rotation.

    ``log_slip`` is :func:`_slip_log` of ``slip_speed``, which the caller shares with its other powers of the slip.
    """
    pumping = _pumping_speed_squared_kernel(slip_speed, drum_speed)
    if pumping == 0.0:
        return math.inf
    f, g_r = _yuan_flow_coefficients_from_log(log_scale + log_slip, CORRECTED)
    return supply / (g_r * pumping * (f + 0.25))


@numba.njit(cache=True)
def _clutch_supply_radius_squared_kernel(slip_speed, inner_radius, clearance, flow_rate, density,
                                         dynamic_viscosity, drum_speed, pumping_factor):
    """r_q^2 [m^2]: where the free centrifugal pumping of a full film equals the supply; inf without rotation."""
    scale, supply = _clutch_supply_radius_squared_case(inner_radius, clearance, flow_rate, density, dynamic_viscosity,
                                                       pumping_factor)
    return _clutch_supply_radius_squared_speed(slip_speed, _slip_log(slip_speed), scale, supply, drum_speed)


@numba.njit(cache=True)
def _clamped_film_radius(rq2, inner_radius, outer_radius):
    """r_q clamped to [r_i, r_o] [m]."""
    if rq2 >= outer_radius * outer_radius:
        return outer_radius
    if rq2 <= inner_radius * inner_radius:
        return inner_radius
    return math.sqrt(rq2)


@numba.njit(cache=True)
def _clutch_film_radius_flow_limited_kernel(slip_speed, inner_radius, outer_radius, clearance, flow_rate,
                                            density, dynamic_viscosity, drum_speed, pumping_factor):
    """Outer radius of the full film, r_q clamped to [r_i, r_o] [m]; SI floats, no checks."""
    rq2 = _clutch_supply_radius_squared_kernel(slip_speed, inner_radius, clearance, flow_rate, density,
                                               dynamic_viscosity, drum_speed, pumping_factor)
    return _clamped_film_radius(rq2, inner_radius, outer_radius)


@numba.njit(cache=True)
def _clutch_drag_flow_limited_case(inner_radius, outer_radius, clearance, n_interfaces, flow_rate, density,
                                   dynamic_viscosity, mist_viscosity, drum_speed, pumping_factor, shear_factor,
                                   capacity_factor, dynamic_film):
    """Slip-independent coefficients of the flow-limited film (``CLUTCH_CASE_SIZE`` floats, :mod:`.clutch_pack`).

    The last two serve the film's dynamics (``_clutch_film_rate_speed``, :mod:`dctsync.drag.clutch_film_dynamics`):
    the supply per unit pack flow, ``mu / (2 pi h^3 rho E n)`` [s/m^4 ... the supply's unit per m^3/s], and the
    rate scale ``R = 2 h^2 rho E / (mu H)`` [s], 0 for a film held steady (``dynamic_film`` 0).
    """
    ri = inner_radius
    ro = outer_radius
    h = clearance
    scale, supply = _clutch_supply_radius_squared_case(ri, h, flow_rate, density, dynamic_viscosity, pumping_factor)
    supply_per_pack_flow = dynamic_viscosity / (2.0 * math.pi * h * h * h * density * pumping_factor * n_interfaces)
    rate_scale = 2.0 * h * h * density * pumping_factor / (dynamic_viscosity * capacity_factor) if dynamic_film else 0.0
    return (ri, ro, scale, supply, drum_speed, dynamic_viscosity, mist_viscosity,
            math.log(density * h / dynamic_viscosity), n_interfaces * 2.0 * math.pi * shear_factor / h, ri ** 4,
            ri ** 4.94, ro ** 4, ro ** 2.94, ro ** 4.94, supply_per_pack_flow, rate_scale)


@numba.njit(cache=True, inline="always")
def _clutch_drag_of_film(slip_speed, log_w, rq2, ri, ro, mu, mist_viscosity, log_k_scale, prefactor, ri4, ri494, ro4,
                         ro294, ro494):
    """Drag [N m] of a gap whose full film reaches sqrt(rq2) (clamped to [r_i, r_o]), rivulets beyond it covering
    (rq2 / r^2) of the area and a mist in the rest; ``slip_speed`` != 0, ``log_w`` = log|slip_speed|."""
    w = abs(slip_speed)
    s = _clamped_film_radius(rq2, ri, ro)
    turbulence = 0.0012 * math.exp(0.94 * (log_k_scale + log_w))
    if s == ro:
        s4, s494 = ro4, ro494
    elif s == ri:
        s4, s494 = ri4, ri494
    else:
        s4, s494 = rq2 * rq2, positive_power(rq2, 2.47)  # s^4.94 = (r_q^2)^2.47: one power, no root
    shear = mu * ((s4 - ri4) / 4.0 + turbulence * (s494 - ri494) / 4.94)
    if s < ro:
        s2 = s * s
        shear += mu * rq2 * ((ro * ro - s2) / 2.0 + turbulence * (ro294 - s494 / s2) / 2.94)
        shear += mist_viscosity * ((ro4 - s4) / 4.0 - rq2 * (ro * ro - s2) / 2.0)
    magnitude = prefactor * w * shear
    return magnitude if slip_speed > 0.0 else -magnitude


@numba.njit(cache=True)
def _clutch_drag_flow_limited_speed(slip_speed, ri, ro, log_scale, supply, drum_speed, mu, mist_viscosity, log_k_scale,
                                    prefactor, ri4, ri494, ro4, ro294, ro494, supply_per_pack_flow, rate_scale):
    """Flow-limited drag [N m] at ``slip_speed`` from :func:`_clutch_drag_flow_limited_case`, the film steady.

    Re^0.95 (and Re^-0.367) and (rho w h / mu)^0.94 are ``exp`` of one log of the slip.
    """
    if slip_speed == 0.0:
        return 0.0
    log_w = math.log(abs(slip_speed))
    rq2 = _clutch_supply_radius_squared_speed(slip_speed, log_w, log_scale, supply, drum_speed)
    return _clutch_drag_of_film(slip_speed, log_w, rq2, ri, ro, mu, mist_viscosity, log_k_scale, prefactor, ri4, ri494,
                                ro4, ro294, ro494)


@numba.njit(cache=True)
def _clutch_drag_flow_limited_kernel(slip_speed, inner_radius, outer_radius, clearance, n_interfaces,
                                     flow_rate, density, dynamic_viscosity, mist_viscosity, drum_speed, pumping_factor,
                                     shear_factor):
    """Flow-limited film + rivulets + mist drag [N m], sign of ``slip_speed``; SI floats, no checks."""
    c = _clutch_drag_flow_limited_case(inner_radius, outer_radius, clearance, n_interfaces, flow_rate, density,
                                       dynamic_viscosity, mist_viscosity, drum_speed, pumping_factor, shear_factor,
                                       1.0, 0)
    return _clutch_drag_flow_limited_speed(slip_speed, c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9],
                                           c[10], c[11], c[12], c[13], c[14], c[15])


@lazy_vectorize([_signature(9)])
def _clutch_film_radius_flow_limited_ufunc(w, ri, ro, h, q, rho, mu, drum, pumping):
    return _clutch_film_radius_flow_limited_kernel(w, ri, ro, h, q, rho, mu, drum, pumping)


@lazy_vectorize([_signature(12)])
def _clutch_drag_flow_limited_ufunc(w, ri, ro, h, n, q, rho, mu, mist_mu, drum, pumping, shear):
    return _clutch_drag_flow_limited_kernel(w, ri, ro, h, n, q, rho, mu, mist_mu, drum, pumping, shear)


def clutch_film_radius_flow_limited(slip_speed, inner_radius, outer_radius, clearance, flow_rate, density,
                                    dynamic_viscosity, drum_speed=0.0, pumping_factor=1.0):
    """Outer radius of the full oil film that the supply can hold (``corrected`` clutch model).

    r_q^2 = q mu / (2 pi G_r h^3 rho E w_p^2 (f + 1/4)), where the free centrifugal pumping of a full
    film equals the supply q (Yuan's f and G_r, eqs 12-13 corrected, at r_i), clamped to
    [r_i, r_o]; w_p^2 = w1^2 + w2^2 + (4/3) w1 w2 with the plates at w1 = ``drum_speed`` and
    w2 = w1 + ``slip_speed`` (w_p = |slip| when one plate set is at rest); see the module docstring.

    Parameters
    ----------
    slip_speed : array_like
        Relative speed of the plates [rad/s] (sign unused).
    inner_radius, outer_radius, clearance : array_like
        Friction-face radii and the film thickness of one gap [m].
    flow_rate : array_like
        Oil flow through this one gap [m^3/s], >= 0.
    density, dynamic_viscosity : array_like
        Oil density [kg/m^3] and dynamic viscosity [Pa s].
    drum_speed : array_like
        Absolute speed of the plates the slip is measured from [rad/s]; 0 on a rig with one plate
        set at rest, the engine speed for a DCT's open clutch (its drum turns with the engine).
    pumping_factor : array_like
        E >= 1, the free pumping of the gap over a smooth one's (grooves: :func:`.clutch_groove_factors`).

    Returns
    -------
    float or numpy.ndarray
        Film radius [m] in [inner_radius, outer_radius]; outer_radius without rotation; with the
        drum at rest it does not increase with |slip_speed|.
    """
    inputs = (slip_speed, inner_radius, outer_radius, clearance, flow_rate, density, dynamic_viscosity, drum_speed,
              pumping_factor)
    w, ri, ro, h = _check_gap(slip_speed, inner_radius, outer_radius, clearance)
    q = v.non_negative("flow_rate", flow_rate)
    rho = v.positive("density", density)
    mu = v.positive("dynamic_viscosity", dynamic_viscosity)
    drum = v.finite("drum_speed", drum_speed)
    pumping = _check_groove_factors(pumping_factor)[0]
    return v.scalar_or_array(_clutch_film_radius_flow_limited_ufunc(w, ri, ro, h, q, rho, mu, drum, pumping), *inputs)


def clutch_drag_flow_limited(slip_speed, inner_radius, outer_radius, clearance, n_interfaces, flow_rate,
                             density, dynamic_viscosity, mist_viscosity, drum_speed=0.0, pumping_factor=1.0,
                             shear_factor=1.0):
    """Open-clutch drag with a supply-limited film, rivulets and a mist film (``corrected`` model).

    Per gap: a full film from r_i to r_q (:func:`clutch_film_radius_flow_limited`), beyond it
    rivulets covering (r_q / r)^2 of the area (they carry the whole supply at the free pumping
    rate) and a mist in the rest; oil shear with Yuan's turbulence factor (eq 10), mist shear
    laminar. Times ``n_interfaces``. See the module docstring for the derivation. The film is the
    steady one; :func:`.clutch_drag_of_film` evaluates the same shear for a film state given.

    Parameters
    ----------
    slip_speed : array_like
        Relative speed of the plates [rad/s].
    inner_radius, outer_radius, clearance : array_like
        Friction-face radii and the film thickness of one gap [m].
    n_interfaces : array_like
        Number of wetted friction interfaces, a whole number >= 1.
    flow_rate : array_like
        Oil flow through ONE gap [m^3/s] (the pack flow over ``n_interfaces``), >= 0.
    density, dynamic_viscosity : array_like
        Oil density [kg/m^3] and dynamic viscosity [Pa s].
    mist_viscosity : array_like
        Dynamic viscosity of the air-oil mist in the collapsed region [Pa s], >= 0 and below the
        oil's.
    drum_speed : array_like
        Absolute speed of the plates the slip is measured from [rad/s] (0: a rig with one plate
        set at rest), as :func:`clutch_film_radius_flow_limited`.
    pumping_factor, shear_factor : array_like
        Groove factors E >= 1 (free pumping over a smooth gap's) and S in (0, 1] (shear over a smooth
        gap's), :func:`.clutch_groove_factors`; 1 for smooth plates.

    Returns
    -------
    float or numpy.ndarray
        Torque with the sign of ``slip_speed`` [N m], odd and continuous in it; the Newtonian
        full film (:func:`.clutch_drag_newtonian` with the turbulence factor) while the supply
        fills the gap.

    References
    ----------
    .. [1] Y. Yuan, E. A. Liu, J. Hill, Q. Zou, J. Fluids Eng. 129(3), 333-337 (2007) (f, G_r,
       turbulence factor).
    .. [2] S. Iqbal, F. Al-Bender, B. Pluymers, W. Desmet, "Mathematical model and experimental
       evaluation of drag torque in disengaged wet clutches", ISRN Tribology 2013, 206539,
       doi:10.5402/2013/206539 (drag as ATF film plus mist film; abstract consulted only).
    """
    inputs = (slip_speed, inner_radius, outer_radius, clearance, n_interfaces, flow_rate, density,
              dynamic_viscosity, mist_viscosity, drum_speed, pumping_factor, shear_factor)
    w, ri, ro, h = _check_gap(slip_speed, inner_radius, outer_radius, clearance)
    n = v.count("n_interfaces", n_interfaces)
    q = v.non_negative("flow_rate", flow_rate)
    rho = v.positive("density", density)
    mu = v.positive("dynamic_viscosity", dynamic_viscosity)
    mist = _check_mist(mist_viscosity, mu)
    drum = v.finite("drum_speed", drum_speed)
    pumping, shear, _ = _check_groove_factors(pumping_factor, shear_factor)
    return v.scalar_or_array(_clutch_drag_flow_limited_ufunc(w, ri, ro, h, n, q, rho, mu, mist, drum, pumping, shear),
                             *inputs)


def _check_mist(mist_viscosity, mu):
    mist = v.non_negative("mist_viscosity", mist_viscosity)
    if (mist >= mu).any():
        raise ValueError(f"mist_viscosity = {mist_viscosity!r}: must be below dynamic_viscosity (a mist is mostly air)")
    return mist


__all__ = ["clutch_film_radius_flow_limited", "clutch_drag_flow_limited"]
