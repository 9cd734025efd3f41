"""Component drag models of a wet dual clutch transmission, one module per source.

==================  =========================================  ==============================
module              public functions                           source (paper eqs)
==================  =========================================  ==============================
``bearing``         :func:`bearing_drag_harris`,               Harris/Palmgren (1-2)
                    :func:`harris_coefficients`
``mesh``            :func:`mesh_mechanical_advantage`,         BS ISO/TR 14179-1 (3-6)
                    :func:`mesh_drag_iso14179`
``windage``         :func:`windage_drag_diab`,                 Diab et al. 2004/2006 (7-9)
                    :func:`windage_face_coefficient_diab`,
                    :func:`windage_tooth_coefficient_diab`
``clutch``          :func:`clutch_pack_drag`,                  Yuan et al. 2007 (10-14),
                    :func:`clutch_drag_yuan`,                  flow-limited film + mist,
                    :func:`clutch_effective_radius_yuan`,      Newtonian full film
                    :func:`clutch_drag_flow_limited`,          (one module each: ``clutch_yuan``,
                    :func:`clutch_film_radius_flow_limited`,   ``clutch_flow_limited``, ``clutch_pack``,
                    :func:`clutch_drag_newtonian`              ``clutch_grooves``, ``clutch_film_dynamics``;
                                                               ``clutch`` offers them all)
``couette``         :func:`concentric_shaft_drag`              circular Couette flow (15)
==================  =========================================  ==============================

The pattern every model follows
-------------------------------
1. A scalar kernel ``_<name>_kernel`` decorated ``@numba.njit(cache=True)``, taking plain floats
   in SI (speeds in rad/s) in the same positional order as the public function, with no argument
   checks. The compiled engine calls these directly from its own njit code.
2. A ``numba.vectorize`` ufunc with an explicit float64 signature (``cache=True``) that calls the
   kernel, so numpy broadcasting and the loop happen in compiled code; declared with
   :func:`dctsync._ufuncs.lazy_vectorize`, it is built on its first call, not at import.
3. A public front end with the documented name and keywords, which checks every argument with
   :mod:`dctsync._validation` (``ValueError`` naming the argument, its value and what is
   allowed; NaN refused), evaluates the ufunc over the broadcast inputs and returns a Python
   ``float`` when every input was a scalar, else an ``ndarray`` of the broadcast shape.

Conventions: speed- or slip-driven torques carry the sign of the speed/slip and are odd in it;
the caller applies the reaction sign. Zero speed gives exactly 0.0, never NaN. The mesh loss
carries the sign of the pinion torque. The equations as implemented, their corrections of the
printed paper and the constants chosen are documented in each module and in ``docs/models.md``.
"""

from dctsync.drag.bearing import bearing_drag_harris, harris_coefficients
from dctsync.drag.clutch import (
    clutch_drag_flow_limited,
    clutch_drag_newtonian,
    clutch_drag_yuan,
    clutch_effective_radius_yuan,
    clutch_film_radius_flow_limited,
    clutch_pack_drag,
)
from dctsync.drag.couette import concentric_shaft_drag
from dctsync.drag.mesh import mesh_drag_iso14179, mesh_mechanical_advantage
from dctsync.drag.windage import (
    windage_drag_diab,
    windage_face_coefficient_diab,
    windage_tooth_coefficient_diab,
)

__all__ = [
    "bearing_drag_harris",
    "harris_coefficients",
    "mesh_mechanical_advantage",
    "mesh_drag_iso14179",
    "windage_drag_diab",
    "windage_face_coefficient_diab",
    "windage_tooth_coefficient_diab",
    "clutch_effective_radius_yuan",
    "clutch_drag_yuan",
    "clutch_drag_newtonian",
    "clutch_film_radius_flow_limited",
    "clutch_drag_flow_limited",
    "clutch_pack_drag",
    "concentric_shaft_drag",
]
