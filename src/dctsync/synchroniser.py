"""Torque laws of a cone synchroniser (paper §2.3, eqs 16–20).

Same pattern as :mod:`dctsync.drag`: a scalar ``numba.njit`` kernel that the compiled engine
calls, and a validated, vectorised public front end.

Chamfer angles are measured from the shaft axis: only then does every gear of the paper's
Table 3 block (T_C > T_I); a 35° chamfer gives the larger index torque.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dctsync import _validation as check


@numba.njit(cache=True)
def _cone_torque_kernel(axial_force, n_cones, friction, mean_radius, cone_angle):
    return n_cones * friction * axial_force * mean_radius / math.sin(cone_angle)


@numba.njit(cache=True)
def _cone_film_torque_kernel(slip_speed, n_cones, mean_radius, half_generatrix, film_gap, dynamic_viscosity):
    return 4.0 * math.pi * dynamic_viscosity * mean_radius ** 3 * half_generatrix * slip_speed / film_gap * n_cones


@numba.njit(cache=True)
def _chamfer_torque_kernel(axial_force, radius, friction, chamfer_angle):
    tangent = math.tan(chamfer_angle)
    return axial_force * radius * (1.0 - friction * tangent) / (friction + tangent)


@numba.njit(cache=True)
def _chamfer_force_factors_kernel(friction, chamfer_angle):
    """(a, b): axial and tangential force per unit normal flank force of a sliding chamfer flank.

    ``a = sin(zeta) + mu cos(zeta)``, ``b = cos(zeta) - mu sin(zeta)``; their ratio gives the index
    torque (``T = F r b / a``) and they set the coupled sleeve–gear inertia of phases IV and VI.
    """
    return (math.sin(chamfer_angle) + friction * math.cos(chamfer_angle),
            math.cos(chamfer_angle) - friction * math.sin(chamfer_angle))


def cone_torque(axial_force, n_cones, friction_coefficient, mean_radius, cone_angle):
    """Friction torque of a loaded cone clutch, paper eq 20 (rows 2 and 4).

    ``T_C = n mu F R_C / sin(psi)``: the axial force is multiplied by ``1/sin(psi)`` on the
    cone flank. With the dynamic coefficient this is the slipping torque; with the static one,
    the largest torque a stuck cone can hold.

    Parameters
    ----------
    axial_force : array_like
        Sleeve force on the cone [N].
    n_cones : int
        Number of friction cones (Table 3).
    friction_coefficient : float
        Cone friction coefficient [-].
    mean_radius : float
        Mean cone radius R_C [m].
    cone_angle : float
        Cone half-angle psi [rad].

    Returns
    -------
    float or numpy.ndarray
        Torque magnitude [N m].

    References
    ----------
    .. [1] R. J. Socin, L. K. Walters, "Manual transmission synchronizers", SAE 680008 (1968).
    """
    force = check.non_negative("axial_force", axial_force)
    n_cones = _one_count("n_cones", n_cones)
    friction_coefficient = _one(check.non_negative, "friction_coefficient", friction_coefficient)
    mean_radius = _one(check.positive, "mean_radius", mean_radius)
    cone_angle = _one(check.in_range, "cone_angle", cone_angle, 1e-6, math.pi / 2, "rad")
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below, naming the argument
        result = n_cones * friction_coefficient * force * mean_radius / math.sin(cone_angle)
    return check.scalar_or_array(np.asarray(result, dtype=float), axial_force, n_cones, friction_coefficient, mean_radius)


def cone_film_torque(slip_speed, n_cones, mean_radius, half_generatrix, film_gap, dynamic_viscosity):
    """Viscous shear torque of the oil film in unloaded cones, paper eq 20 (row 1).

    ``4 pi mu R_C^3 L dw / h`` per cone, for a film of gap ``h`` over a cone of mean radius
    R_C and generatrix 2 L. In the printed eq 20 the "mu" of this row is the oil's dynamic
    viscosity (not the friction coefficient of the other rows).

    Parameters
    ----------
    slip_speed : array_like
        Speed of the cone relative to its ring [rad/s].
    n_cones : int
        Number of cones [-].
    mean_radius, half_generatrix, film_gap : float
        R_C, L and h [m].
    dynamic_viscosity : float
        Oil dynamic viscosity [Pa s].

    Returns
    -------
    float or numpy.ndarray
        Torque with the sign of ``slip_speed`` [N m].
    """
    slip = check.finite("slip_speed", slip_speed)
    n_cones = _one_count("n_cones", n_cones)
    mean_radius = _one(check.positive, "mean_radius", mean_radius)
    half_generatrix = _one(check.positive, "half_generatrix", half_generatrix)
    film_gap = _one(check.positive, "film_gap", film_gap)
    dynamic_viscosity = _one(check.positive, "dynamic_viscosity", dynamic_viscosity)
    with np.errstate(over="ignore", invalid="ignore"):
        result = 4.0 * math.pi * dynamic_viscosity * np.float64(mean_radius) ** 3 * half_generatrix * slip / film_gap * n_cones
    return check.scalar_or_array(np.asarray(result, dtype=float), slip_speed, n_cones, mean_radius, half_generatrix,
                                 film_gap, dynamic_viscosity)


def index_torque(axial_force, chamfer_radius, chamfer_friction, chamfer_angle):
    """Torque of a sleeve pressed on a chamfer: ring blocking chamfers (paper eq 19) or dog teeth.

    ``T_I = F r (1 - mu tan(zeta)) / (mu + tan(zeta))``, zeta measured from the shaft axis.
    The flank's normal and friction forces balance the axial force; their tangential
    resultant at radius ``r`` turns the ring (or the gear) toward the gap.

    Parameters
    ----------
    axial_force : array_like
        Sleeve force [N].
    chamfer_radius : float
        Pitch radius of the chamfers [m].
    chamfer_friction : float
        Flank friction coefficient [-].
    chamfer_angle : float
        Chamfer angle from the shaft axis [rad].

    Returns
    -------
    float or numpy.ndarray
        Torque magnitude [N m]; zero or negative means the flank is self-locking.
    """
    force = check.non_negative("axial_force", axial_force)
    chamfer_radius = _one(check.positive, "chamfer_radius", chamfer_radius)
    chamfer_friction = _one(check.non_negative, "chamfer_friction", chamfer_friction)
    chamfer_angle = _one(check.in_range, "chamfer_angle", chamfer_angle, 1e-6, math.pi / 2 - 1e-6, "rad")
    tangent = math.tan(chamfer_angle)
    with np.errstate(over="ignore", invalid="ignore"):
        result = force * chamfer_radius * (1.0 - chamfer_friction * tangent) / (chamfer_friction + tangent)
    return check.scalar_or_array(np.asarray(result, dtype=float), axial_force, chamfer_radius, chamfer_friction)


def _one(rule, name, value, *limits):
    """``value`` checked by ``rule`` (a :mod:`dctsync._validation` check) as one number: the docstring's float."""
    array = rule(name, value, *limits)
    if np.ndim(array):
        raise ValueError(f"{name} = {check._describe(value)}: must be one number, not an array (only the force or "
                         "the slip may be an array)")
    return float(array)


def _one_count(name, value) -> float:
    """A number of cones: one whole number of at least 1."""
    return _one(check.count, name, value)


def blocks(index_torque_value, cone_torque_value):
    """Blocking condition, paper eq 16: the ring holds the sleeve while ``T_I <= T_C``."""
    return check.finite("index_torque_value", index_torque_value) <= check.finite("cone_torque_value", cone_torque_value)


def unblocks(index_torque_value, drag_torque_toward_unblocking):
    """Unblocking condition, paper eq 17 as the engine applies it at synchronism.

    Once the speeds match, the cone is stuck and the ring and gear turn together under the index
    torque plus the drag, signed positive when it turns the gear the way the index torque does.
    Unblocking proceeds when ``T_I + T_D > 0``; otherwise the drag defeats the index torque and
    the sleeve is blocked out.
    """
    return (check.finite("index_torque_value", index_torque_value)
            + check.finite("drag_torque_toward_unblocking", drag_torque_toward_unblocking)) > 0.0


#: Single stiffness of a pair of solid steel spur teeth per unit face width, the conventional value of ISO 6336-1
#: (method B, c' for a standard basic rack profile) [N/(m m)] (14 N/(mm µm)): the dog teeth's estimate.
TOOTH_PAIR_STIFFNESS_N_M2 = 14.0e9
#: Integrator steps per period of the compliant dog contact's undamped oscillation (the largest step in contact):
#: the sampled force peak is within 1 - cos(π/100) = 5e-4 of the true one.
STEPS_PER_CONTACT_PERIOD = 100


def contact_normal_stiffness(given_n_um, height_mm, teeth):
    """Normal stiffness of a compliant contact, all teeth together [N/m]: ``given_n_um`` [N/µm] where the file gives
    it, else :data:`TOOTH_PAIR_STIFFNESS_N_M2` (ISO 6336-1's ``c'``) times the line contact's radial height
    ``height_mm`` [mm] times the number of teeth. Floats, or arrays of the same length (a sweep's samples)."""
    if given_n_um is None:
        return TOOTH_PAIR_STIFFNESS_N_M2 * (height_mm / 1000.0) * teeth
    return np.full(np.shape(teeth), given_n_um * 1.0e6) if np.ndim(teeth) else given_n_um * 1.0e6



def restitution_damping_ratio(restitution):
    """Damping ratio ζ of a linear spring-damper contact whose rebound speed is ``restitution`` × the approach speed.

    For a free linear oscillator that touches at zero penetration with speed v and leaves it at zero penetration
    after half a damped period, ``e = exp(-ζ π / sqrt(1 - ζ²))``, so ``ζ = -ln e / sqrt(π² + ln² e)`` (e.g.
    Gilardi & Sharf, Mech. Mach. Theory 37, 2002, §3.1); ``e = 0`` is the critically damped limit, ζ = 1.
    """
    restitution = _one(check.in_range, "restitution", restitution, 0.0, 1.0)
    if restitution == 0.0:
        return 1.0
    log = math.log(restitution)
    return -log / math.sqrt(math.pi * math.pi + log * log)


def dog_contact_slots(sync, mass_kg, inertia_kgm2):
    """``(axial stiffness [N/m], damping [N s/m], largest step [s])`` of the dog contact; zeros when it is rigid.

    Normal stiffness ``k_n``: ``sync.dog_contact_stiffness_n_um``, or :data:`TOOTH_PAIR_STIFFNESS_N_M2` times the
    contact height times the teeth (every sleeve tooth lands on its chamfer at once). For an axial penetration δ
    the flank's normal one is ``δ sin ζ``, and the axial force per normal force is ``a = sin ζ + μ cos ζ``
    (:func:`_chamfer_force_factors_kernel`): ``k = k_n a sin ζ``. The damping is ``2 ζ_e sqrt(k m_eff)``
    (:func:`restitution_damping_ratio`) with the mass the penetration sees, ``1/m_eff = 1/m + λ κ / I``
    (``λ = r/tan ζ`` the sleeve travel per radian, ``κ = r b/a`` the torque per axial force).
    """
    if sync.dog_contact == "rigid":
        return 0.0, 0.0, 0.0
    mass_kg = _one(check.positive, "mass_kg", mass_kg)
    inertia_kgm2 = _one(check.positive, "inertia_kgm2", inertia_kgm2)
    normal = contact_normal_stiffness(sync.dog_contact_stiffness_n_um, sync.dog_contact_height_mm, sync.dog_teeth)
    return _dog_contact_kernel(normal, math.radians(sync.dog_chamfer_angle_deg), sync.dog_chamfer_friction,
                               sync.dog_radius, mass_kg, inertia_kgm2, sync.dog_contact_restitution)


def ring_contact_slots(sync, mass_kg):
    """``(axial stiffness [N/m], damping [N s/m], largest step [s])`` of the ring-chamfer contact; zeros when rigid.

    The dog contact's law (:func:`dog_contact_slots`) on the blocked ring's chamfers: normal stiffness
    ``sync.ring_contact_stiffness_n_um``, or :data:`TOOTH_PAIR_STIFFNESS_N_M2` times ``dog_contact_height_mm`` times
    ``dog_teeth`` (every sleeve tooth presses a ring chamfer: as many as the sleeve's teeth, assumed; the steel pair's
    value, an upper bound for a brass ring), axial ``k = k_n a sin ζ`` with the ring chamfer's angle and friction,
    damping from ``ring_contact_restitution``. The ring does not turn in III: the penetration is the sleeve's travel,
    and the mass it sees the sleeve's.
    """
    if sync.ring_contact == "rigid":
        return 0.0, 0.0, 0.0
    mass_kg = _one(check.positive, "mass_kg", mass_kg)
    normal = contact_normal_stiffness(sync.ring_contact_stiffness_n_um, sync.dog_contact_height_mm, sync.dog_teeth)
    return _dog_contact_kernel(normal, math.radians(sync.chamfer_angle_deg), sync.chamfer_friction,
                               sync.chamfer_radius, mass_kg, math.inf, sync.ring_contact_restitution)


def _dog_contact_kernel(normal_stiffness, angle, friction, radius, mass, inertia, restitution):
    """:func:`dog_contact_slots` from the normal stiffness [N/m], the chamfer angle [rad], its friction, the dog
    radius [m], the sleeve mass [kg], the reflected inertia [kg m²] and the restitution (the sweeps call it per
    sample, with the same operations)."""
    a, b = _chamfer_force_factors_kernel(friction, angle)
    stiffness = normal_stiffness * a * math.sin(angle)
    lever = radius / math.tan(angle)
    effective_mass = 1.0 / (1.0 / mass + lever * radius * b / a / inertia)
    damping = 2.0 * restitution_damping_ratio(restitution) * math.sqrt(stiffness * effective_mass)
    period = 2.0 * math.pi * math.sqrt(effective_mass / stiffness)
    return stiffness, damping, period / STEPS_PER_CONTACT_PERIOD
