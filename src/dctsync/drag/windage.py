"""Gear windage: Diab, Ville, Velex and Changenet's quasi-analytical model (paper eqs 7-9).

Torque of one gear turning at omega in the medium around it (air or an air-oil mist of a
spray-lubricated box):

    C_w = 1/2 rho omega^2 R^5 (C_f + C_t),   R the pitch radius, Re = omega R^2 / nu.

Faces (both sides of the gear body treated as a free disc, laminar inside the transition radius
R* = min(R, sqrt(Re_c nu / omega)), turbulent outside it; Re* = omega R*^2 / nu):

    C_f = K_lam Re*^(-1/2) (R*/R)^5 + (K_turb/4.6) [ Re^(-0.2) - Re*^(-0.2) (R*/R)^5 ].

The turbulent bracket is the integral of the turbulent wall stress (proportional to r^3.6) from
R* to R, so it equals (K_turb/4.6) Re^(-0.2) [1 - (R*/R)^4.6]. The paper prints Re*^(-0.2) in
the first bracket term, which makes the bracket vanish when R* < R is small and does not tend to
the turbulent-disc law; the corrected Re^(-0.2) is used.

Constants (defaults; each is a keyword argument):

* ``laminar_coefficient`` K_lam = 3.87 (= 1.232 pi): the exact laminar free disc, both faces,
  C_M = 3.87 Re^(-1/2) on the 1/2 rho omega^2 R^5 basis (von Karman/Cochran; Schlichting,
  Boundary-Layer Theory). The paper's 2.586 pi = 8.12 is 2.1 times that and has no free-disc
  justification we could find; it is kept as :data:`PAPER_LAMINAR_COEFFICIENT`.
* ``turbulent_coefficient`` K_turb = 4.6 * 0.146 = 0.6716 (= 0.214 pi): makes the fully turbulent
  limit the classical turbulent free disc, both faces, C_M = 0.146 Re^(-0.2) (von Karman's 1/7
  power law; Schlichting). The paper's 0.178 pi gives (0.178 pi/4.6) Re^(-0.2) = 0.1216 Re^(-0.2),
  17 % below that law; it is kept as :data:`PAPER_TURBULENT_COEFFICIENT`.
* ``critical_reynolds`` Re_c = 3e5: transition on a free rotating disc (Schlichting gives about
  3e5; Theodorsen & Regier measured 3.1e5). Diab's own value could not be checked.
* ``tooth_coefficient`` xi = 1.0: Diab's empirical tooth coefficient. Its published value could
  not be found in the sources available to us; 1.0 is a neutral placeholder of the right order
  (the tooth term is then the bare momentum-deflection expression) and must be treated as
  *assumed* and calibrated. It scales C_t linearly.

Teeth (fluid deflected by each tooth onto the next):

    C_t = xi (Z/4) (b/R) [1 + 2(1 + X_A)/Z]^4 (1 - cos phi)(1 + cos phi)^3,
    phi = pi/Z - 2 (inv alpha_P - inv alpha_A),  inv a = tan a - a,
    cos alpha_A = R_base / R_tip = cos alpha_P / [1 + 2(1 + X_A)/Z],

Z teeth, b the face width, X_A the addendum modification (profile shift) coefficient so that the
tip radius is R + (1 + X_A) m with module m = 2R/Z; phi is the angular width of the tooth space
on the tip circle.

The medium: rho and nu are those of the medium around the gear, not of the oil. Air at 40 C is
about 1.13 kg/m^3 and 1.7e-5 m^2/s; an air-oil mist has a mixture density (volume fraction
weighted) and a mixture viscosity, and the result changes by orders of magnitude between the two.
Make it an explicit, stated choice.

Sign: the torque has the sign of the speed (odd in it); exactly 0.0 at zero speed.
"""

from __future__ import annotations

import math

import numba

from dctsync._ufuncs import lazy_vectorize
from dctsync import _validation as v
from dctsync.drag.powers import positive_power
from dctsync.drag.variant import DEFAULT_VARIANT, PAPER, variant_code

#: Exact laminar free disc, both faces, 1/2 rho omega^2 R^5 basis: C_M = 3.87 Re^-1/2.
LAMINAR_FREE_DISC_COEFFICIENT = 3.87
#: Classical turbulent free disc, both faces: C_M = 0.146 Re^-0.2 (Schlichting).
TURBULENT_FREE_DISC_LAW = 0.146
#: K_turb that reproduces TURBULENT_FREE_DISC_LAW in the fully turbulent limit.
TURBULENT_FREE_DISC_COEFFICIENT = 4.6 * TURBULENT_FREE_DISC_LAW
#: The paper's (and Diab's printed) constants, for comparison runs.
PAPER_LAMINAR_COEFFICIENT = 2.586 * math.pi
PAPER_TURBULENT_COEFFICIENT = 0.178 * math.pi
#: Free-disc transition Reynolds number (Schlichting: about 3e5).
DEFAULT_CRITICAL_REYNOLDS = 3.0e5
#: Where the model holds (checked by :mod:`dctsync.validity`): ``{quantity: (low, high, source)}``.
VALIDITY = {
    "speed_rpm": (0.0, 12000.0, "Diab et al. 2004: experiments on single gears in air, 0-12 000 rpm"),
}
#: Diab's tooth coefficient xi: placeholder, *assumed* (no published value found).
DEFAULT_TOOTH_COEFFICIENT = 1.0


@numba.njit(cache=True)
def _windage_face_coefficient_kernel(reynolds, critical_reynolds, laminar_coefficient, turbulent_coefficient,
                                     variant):
    """Face coefficient C_f [-] of eq 7 for Re = omega R^2/nu > 0; no checks.

    ``variant`` PAPER: the first bracket term as printed, Re*^-0.2 (= Re_c^-0.2 above Re_c).
    """
    if reynolds <= critical_reynolds:
        return laminar_coefficient / math.sqrt(reynolds)
    ratio5 = (critical_reynolds / reynolds) ** 2.5  # (R*/R)^5, (R*/R)^2 = Re_c/Re
    laminar = laminar_coefficient / math.sqrt(critical_reynolds) * ratio5
    first = critical_reynolds ** -0.2 if variant == PAPER else reynolds ** -0.2
    turbulent = (turbulent_coefficient / 4.6) * (first - critical_reynolds ** -0.2 * ratio5)
    return laminar + turbulent


@numba.njit(cache=True)
def _windage_tooth_coefficient_kernel(pitch_radius, face_width, n_teeth, pressure_angle,
                                      addendum_coefficient, tooth_coefficient):
    """Tooth coefficient C_t [-] of eqs 8-9; angles in rad; no checks."""
    tip_ratio = 1.0 + 2.0 * (1.0 + addendum_coefficient) / n_teeth
    alpha_tip = math.acos(math.cos(pressure_angle) / tip_ratio)
    inv_pitch = math.tan(pressure_angle) - pressure_angle
    inv_tip = math.tan(alpha_tip) - alpha_tip
    phi = math.pi / n_teeth - 2.0 * (inv_pitch - inv_tip)
    c = math.cos(phi)
    return (tooth_coefficient * (n_teeth / 4.0) * (face_width / pitch_radius)
            * tip_ratio ** 4 * (1.0 - c) * (1.0 + c) ** 3)


@numba.njit(cache=True)
def _windage_drag_diab_kernel(speed, pitch_radius, face_width, n_teeth, pressure_angle,
                              addendum_coefficient, density, kinematic_viscosity,
                              tooth_coefficient, critical_reynolds, laminar_coefficient,
                              turbulent_coefficient, variant):
    """Windage torque of one gear [N m], sign of ``speed`` [rad/s]; SI floats, no checks."""
    c_t = _windage_tooth_coefficient_kernel(pitch_radius, face_width, n_teeth, pressure_angle,
                                            addendum_coefficient, tooth_coefficient)
    return _windage_drag_from_tooth_term_kernel(speed, pitch_radius, density, kinematic_viscosity, c_t,
                                                critical_reynolds, laminar_coefficient, turbulent_coefficient,
                                                variant)


@numba.njit(cache=True)
def _windage_drag_case(pitch_radius, density, kinematic_viscosity, tooth_term, critical_reynolds, laminar_coefficient,
                       turbulent_coefficient, variant):
    """Speed-independent coefficients of eqs 7-9 for one gear in its medium.

    With ``A = rho R^5 / 2`` and ``g = R^2 / nu`` (so ``Re = g |w|``), the torque is
    ``w (laminar |w|^1/2 + tooth |w|)`` up to the transition speed ``Re_c / g`` and
    ``w (receding |w|^-3/2 + turbulent |w|^0.8 + (tooth + turbulent_constant) |w|)`` above it
    (``turbulent |w|^0.8`` is the corrected first bracket term Re^-0.2, ``turbulent_constant`` the
    printed Re*^-0.2 of the paper variant). Returns ``(transition, laminar, tooth, receding,
    turbulent, turbulent_constant)``.
    """
    a = 0.5 * density * pitch_radius ** 5
    g = pitch_radius * pitch_radius / kinematic_viscosity
    transition = critical_reynolds / g
    k_turb = turbulent_coefficient / 4.6
    receding = (a * transition ** 2.5
                * (laminar_coefficient / math.sqrt(critical_reynolds) - k_turb * critical_reynolds ** -0.2))
    if variant == PAPER:
        turbulent, constant = 0.0, a * k_turb * critical_reynolds ** -0.2
    else:
        turbulent, constant = a * k_turb * g ** -0.2, 0.0
    return transition, a * laminar_coefficient / math.sqrt(g), a * tooth_term, receding, turbulent, constant


@numba.njit(cache=True)
def _windage_drag_speed(speed, transition, laminar, tooth, receding, turbulent, constant):
    """Windage torque [N m], sign of ``speed`` [rad/s], from :func:`_windage_drag_case`'s coefficients."""
    w = abs(speed)
    if w == 0.0:
        return 0.0  # (no Re^-1/2 is formed, so no speed, however small, gives inf times 0)
    if w <= transition:
        return speed * (laminar * math.sqrt(w) + tooth * w)
    inner = receding / (w * math.sqrt(w)) + (tooth + constant) * w
    if turbulent != 0.0:
        inner += turbulent * positive_power(w, 0.8)
    return speed * inner


@numba.njit(cache=True)
def _windage_drag_from_tooth_term_kernel(speed, pitch_radius, density, kinematic_viscosity, tooth_term,
                                         critical_reynolds, laminar_coefficient, turbulent_coefficient, variant):
    """Windage torque [N m] given the speed-independent tooth coefficient C_t (eqs 8-9).

    The compiled engine evaluates C_t once per gear and the rest of the speed-independent factors
    once per case (:func:`_windage_drag_case`); the public function goes through
    :func:`_windage_drag_diab_kernel`, which calls this too.
    """
    c = _windage_drag_case(pitch_radius, density, kinematic_viscosity, tooth_term, critical_reynolds,
                           laminar_coefficient, turbulent_coefficient, variant)
    return _windage_drag_speed(speed, c[0], c[1], c[2], c[3], c[4], c[5])


_SIG13 = "float64(" + ", ".join(["float64"] * 13) + ")"


@lazy_vectorize([_SIG13])
def _windage_drag_diab_ufunc(speed, r, b, z, alpha, x_a, rho, nu, xi, re_c, k_lam, k_turb, variant):
    return _windage_drag_diab_kernel(speed, r, b, z, alpha, x_a, rho, nu, xi, re_c, k_lam, k_turb, variant)


@lazy_vectorize(["float64(float64, float64, float64, float64, float64)"])
def _windage_face_coefficient_ufunc(reynolds, re_c, k_lam, k_turb, variant):
    return _windage_face_coefficient_kernel(reynolds, re_c, k_lam, k_turb, variant)


@lazy_vectorize(["float64(float64, float64, float64, float64, float64, float64)"])
def _windage_tooth_coefficient_ufunc(r, b, z, alpha, x_a, xi):
    return _windage_tooth_coefficient_kernel(r, b, z, alpha, x_a, xi)


def _check_face_constants(critical_reynolds, laminar_coefficient, turbulent_coefficient):
    return (
        v.positive("critical_reynolds", critical_reynolds),
        v.non_negative("laminar_coefficient", laminar_coefficient),
        v.non_negative("turbulent_coefficient", turbulent_coefficient),
    )


def _check_tooth_geometry(pitch_radius, face_width, n_teeth, pressure_angle, addendum_coefficient,
                          tooth_coefficient):
    return (
        v.positive("pitch_radius", pitch_radius),
        v.positive("face_width", face_width),
        v.count("n_teeth", n_teeth),
        v.open_interval("pressure_angle", pressure_angle, 0.0, math.pi / 2.0, "rad"),
        v.above("addendum_coefficient", addendum_coefficient, -1.0,
                      "tip radius R + (1 + X_A) m must lie above the pitch radius"),
        v.non_negative("tooth_coefficient", tooth_coefficient),
    )


def windage_face_coefficient_diab(
    reynolds,
    critical_reynolds=DEFAULT_CRITICAL_REYNOLDS,
    laminar_coefficient=LAMINAR_FREE_DISC_COEFFICIENT,
    turbulent_coefficient=TURBULENT_FREE_DISC_COEFFICIENT,
    variant=DEFAULT_VARIANT,
):
    """Face term C_f of Diab's windage model (paper eq 7, corrected) at Re = omega R^2/nu.

    Below ``critical_reynolds`` this is exactly ``laminar_coefficient * Re^-1/2`` (3.87 Re^-1/2
    by default: the laminar free disc); for Re >> Re_c it tends to
    ``turbulent_coefficient/4.6 * Re^-0.2`` (0.146 Re^-0.2 by default: the turbulent free disc).

    Parameters
    ----------
    reynolds : array_like
        Disc Reynolds number omega R^2 / nu, > 0 [-].
    critical_reynolds, laminar_coefficient, turbulent_coefficient : array_like, optional
        Re_c, K_lam and K_turb (see the module docstring for the defaults and the paper's values).
    variant : {"corrected", "paper"}
        ``"paper"``: the first turbulent bracket term as printed, Re*^-0.2 (the constants are
        still the arguments: pass :data:`PAPER_LAMINAR_COEFFICIENT` and
        :data:`PAPER_TURBULENT_COEFFICIENT` for the printed equation).

    Returns
    -------
    float or numpy.ndarray
        C_f [-] on the 1/2 rho omega^2 R^5 basis, both faces.
    """
    inputs = (reynolds, critical_reynolds, laminar_coefficient, turbulent_coefficient)
    re = v.positive("reynolds", reynolds)
    re_c, k_lam, k_turb = _check_face_constants(critical_reynolds, laminar_coefficient,
                                                turbulent_coefficient)
    return v.scalar_or_array(_windage_face_coefficient_ufunc(re, re_c, k_lam, k_turb, variant_code(variant)),
                             *inputs)


def windage_tooth_coefficient_diab(pitch_radius, face_width, n_teeth, pressure_angle,
                                   addendum_coefficient,
                                   tooth_coefficient=DEFAULT_TOOTH_COEFFICIENT):
    """Tooth term C_t of Diab's windage model (paper eqs 8-9) [-].

    Parameters are those of :func:`windage_drag_diab`. Proportional to ``tooth_coefficient``.
    """
    inputs = (pitch_radius, face_width, n_teeth, pressure_angle, addendum_coefficient,
              tooth_coefficient)
    args = _check_tooth_geometry(*inputs)
    return v.scalar_or_array(_windage_tooth_coefficient_ufunc(*args), *inputs)


def windage_drag_diab(
    speed,
    pitch_radius,
    face_width,
    n_teeth,
    pressure_angle,
    addendum_coefficient,
    density,
    kinematic_viscosity,
    tooth_coefficient=DEFAULT_TOOTH_COEFFICIENT,
    critical_reynolds=DEFAULT_CRITICAL_REYNOLDS,
    laminar_coefficient=LAMINAR_FREE_DISC_COEFFICIENT,
    turbulent_coefficient=TURBULENT_FREE_DISC_COEFFICIENT,
    variant=DEFAULT_VARIANT,
):
    """Windage torque of one gear, Diab et al. (paper eqs 7-9, corrected).

    C_w = 1/2 rho omega |omega| R^5 (C_f + C_t); see the module docstring for the equations,
    the correction of eq 7 and the choice of constants.

    Parameters
    ----------
    speed : array_like
        Gear speed relative to the housing [rad/s].
    pitch_radius : array_like
        Pitch radius R = m Z / 2 [m].
    face_width : array_like
        Face width b [m].
    n_teeth : array_like
        Number of teeth Z (a whole number) [-].
    pressure_angle : array_like
        Pressure angle at the pitch circle alpha_P, in (0, pi/2) [rad].
    addendum_coefficient : array_like
        Addendum modification (profile shift) coefficient X_A, tip radius R + (1 + X_A) m;
        0 for standard teeth; > -1 [-].
    density : array_like
        Density of the medium around the gear (air or air-oil mist) [kg/m^3].
    kinematic_viscosity : array_like
        Kinematic viscosity of that medium [m^2/s].
    tooth_coefficient : array_like, optional
        Diab's empirical xi [-]; default 1.0 is an *assumed* placeholder.
    critical_reynolds : array_like, optional
        Transition Reynolds number Re_c [-]; default 3e5.
    laminar_coefficient, turbulent_coefficient : array_like, optional
        K_lam, K_turb [-]; default the free-disc values 3.87 and 4.6 * 0.146.
    variant : {"corrected", "paper"}
        Form of eq 7's first bracket term, as :func:`windage_face_coefficient_diab`.

    Returns
    -------
    float or numpy.ndarray
        Windage torque with the sign of ``speed`` [N m]; proportional to ``density``.

    References
    ----------
    .. [1] Y. Diab, F. Ville, P. Velex, C. Changenet, "Windage losses in high speed gears -
       preliminary experimental and theoretical results", J. Mech. Design 126(5), 903-908 (2004).
    .. [2] Y. Diab, F. Ville, P. Velex, "Investigations on power losses in high-speed gears",
       Proc. IMechE Part J 220, 191-198 (2006), doi:10.1243/13506501JET136.
    .. [3] H. Schlichting, Boundary-Layer Theory (rotating disc in a fluid at rest).
    """
    inputs = (speed, pitch_radius, face_width, n_teeth, pressure_angle, addendum_coefficient,
              density, kinematic_viscosity, tooth_coefficient, critical_reynolds,
              laminar_coefficient, turbulent_coefficient)
    w = v.finite("speed", speed)
    r, b, z, alpha, x_a, xi = _check_tooth_geometry(pitch_radius, face_width, n_teeth,
                                                     pressure_angle, addendum_coefficient,
                                                     tooth_coefficient)
    rho = v.positive("density", density)
    nu = v.positive("kinematic_viscosity", kinematic_viscosity)
    re_c, k_lam, k_turb = _check_face_constants(critical_reynolds, laminar_coefficient,
                                                turbulent_coefficient)
    result = _windage_drag_diab_ufunc(w, r, b, z, alpha, x_a, rho, nu, xi, re_c, k_lam, k_turb, variant_code(variant))
    return v.scalar_or_array(result, *inputs)


__all__ = [
    "windage_drag_diab",
    "windage_face_coefficient_diab",
    "windage_tooth_coefficient_diab",
    "LAMINAR_FREE_DISC_COEFFICIENT",
    "TURBULENT_FREE_DISC_COEFFICIENT",
    "TURBULENT_FREE_DISC_LAW",
    "PAPER_LAMINAR_COEFFICIENT",
    "PAPER_TURBULENT_COEFFICIENT",
    "DEFAULT_CRITICAL_REYNOLDS",
    "DEFAULT_TOOTH_COEFFICIENT",
]
