"""Grooves in the friction faces of an open clutch: how they change a gap's pumping, shear and oil volume.

:func:`clutch_groove_factors` turns a groove pattern into the factors ``(E, S, H)`` that the ``corrected`` model
takes (:mod:`dctsync.drag.clutch_flow_limited`, :mod:`dctsync.drag.clutch_film_dynamics`,
:mod:`dctsync.drag.clutch_pack`); smooth plates give exactly (1, 1, 1).
"""

from __future__ import annotations

import math

from dctsync import _validation as v

#: Groove patterns of :func:`clutch_groove_factors`.
GROOVE_PATTERNS = ("none", "radial", "waffle", "spiral")


def clutch_groove_factors(pattern, clearance, depth=0.0, area_fraction=0.0, spiral_angle=0.0):
    """How grooves in the friction face change the gap's pumping, shear and oil volume: ``(E, S, H)`` [-].

    A grooved face is a land of clearance h with channels of depth d below it, covering the share
    ``area_fraction`` (phi) of the face. Lubrication theory treats land and channels as parallel paths:

    - **pumping** E: the free centrifugal flow of a channel of height h + d under the same body force
      as the land's (the same linear Couette profile of the plate speeds, so the same co-rotation factor
      w_p^2) grows as its height cubed (plane Poiseuille conductance, e.g. Hamrock, Schmid & Jacobson,
      *Fundamentals of Fluid Film Lubrication*, 2nd ed., ch. 7), so the radial channels raise the
      pumping of the gap by ``E = 1 + c ((1 + d/h)^3 - 1)``, ``c`` the share of the circumference they
      take: ``phi`` for radial grooves (exact at the mean radius, where it is taken), ``1 - sqrt(1 - phi)``
      for a square waffle grid (channels of width b on a pitch p: ``phi = 2 b/p - (b/p)^2``; an isotropic
      grid conducts as its channels in one direction, ``b/p``), ``phi cos^2(beta)`` for spiral grooves at
      ``spiral_angle`` beta from the radius (a channel takes the body force's component along it and is
      1/cos(beta) longer per radial step). The film therefore gives way at a slip sqrt(E) times lower: the
      drag maximum falls and moves to a lower slip (Wu et al. 2015 and others: more grooves raise the
      radial flow, let air into the lands and lower the drag).
    - **shear** S: the channels' floor is h + d from the opposite plate, so their Couette shear is
      h/(h + d) of the land's: ``S = (1 - phi) + phi h / (h + d)``.
    - **volume** H: the oil a wetted area holds, over a smooth gap's: ``H = 1 + phi d / h``.

    Not modelled: the viscous (spiral-groove) pumping of inclined grooves by the moving opposite plate,
    the lateral walls of narrow channels (a channel as wide as it is deep conducts about 40 % less than
    the plane-channel formula), the oil that grooves carry in the circumferential direction, and any
    effect of grooves on the turbulence factor (evaluated on the land clearance). Smooth plates
    (``"none"``, or a zero depth or share) give exactly (1, 1, 1).

    Parameters
    ----------
    pattern : {"none", "radial", "waffle", "spiral"}
    clearance : float
        Land clearance h of one gap [m], > 0.
    depth : float
        Groove depth d below the land [m], >= 0.
    area_fraction : float
        Share phi of the friction face taken by grooves, in [0, 1).
    spiral_angle : float
        Angle beta of spiral grooves from the radial direction [rad], in [0, pi/2) (spiral only).

    Returns
    -------
    tuple of float
        ``(pumping_factor E >= 1, shear_factor S in (0, 1], capacity_factor H >= 1)``.

    References
    ----------
    .. [1] M. M. Razzaque, T. Kato, "Effects of groove orientation on hydrodynamic behavior of wet clutch
       coolant films", J. Tribology 121(1), 56-61 (1999) (inclined grooves drag less; abstract consulted).
    .. [2] W. Wu, Z. Xiong, J. Hu, S. Yuan, "Application of CFD to model oil-air flow in a grooved two-disc
       system", Int. J. Heat Mass Transfer 91, 293-301 (2015) (abstract consulted).
    """
    if pattern not in GROOVE_PATTERNS:
        raise ValueError(f"pattern = {pattern!r}: must be one of {', '.join(GROOVE_PATTERNS)}")
    h = float(v.positive("clearance", clearance))
    d = float(v.non_negative("depth", depth))
    phi = float(v.in_range("area_fraction", area_fraction, 0.0, 1.0))
    if phi >= 1.0:
        raise ValueError(f"area_fraction = {area_fraction!r}: must be below 1 (a face needs lands to carry the clamp load)")
    beta = float(v.in_range("spiral_angle", spiral_angle, 0.0, math.pi / 2.0, "rad"))
    if pattern == "spiral" and beta >= math.pi / 2.0:
        raise ValueError(f"spiral_angle = {spiral_angle!r}: must be below pi/2 (a circumferential groove drains nothing)")
    if pattern == "none" or d == 0.0 or phi == 0.0:
        return 1.0, 1.0, 1.0
    if pattern == "radial":
        channels = phi
    elif pattern == "waffle":
        channels = 1.0 - math.sqrt(1.0 - phi)
    else:
        channels = phi * math.cos(beta) ** 2
    pumping = 1.0 + channels * ((1.0 + d / h) ** 3 - 1.0)
    shear = (1.0 - phi) + phi * h / (h + d)
    capacity = 1.0 + phi * d / h
    return pumping, shear, capacity


def _check_groove_factors(pumping_factor, shear_factor=1.0, capacity_factor=1.0):
    return (v.at_least("pumping_factor", pumping_factor, 1.0, "(grooves only add drainage; 1 for smooth plates)"),
            v.in_range("shear_factor", shear_factor, 0.0, 1.0),
            v.at_least("capacity_factor", capacity_factor, 1.0, "(grooves only add volume; 1 for smooth plates)"))


__all__ = ["clutch_groove_factors"]
