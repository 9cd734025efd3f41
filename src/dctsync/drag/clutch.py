"""Drag of the open multiplate wet clutch: Yuan et al. 2007 (paper eqs 10-14), the flow-limited
film-plus-mist model of the ``corrected`` variant, and the Newtonian full-film reference.

:func:`~dctsync.drag.clutch_pack.clutch_pack_drag` is what the transmission uses: ``paper`` evaluates Yuan's
eqs 10-14 as printed for one gap carrying the whole pack flow; ``corrected`` evaluates the flow-limited film
for every wetted gap with its share of the flow. The models live one to a module:

========================================  ==========================================================
module                                    holds
========================================  ==========================================================
:mod:`dctsync.drag.clutch_yuan`           Yuan's film (eqs 10-14), the Newtonian full film, and
                                          what every clutch model shares (f and G_r, the checks)
:mod:`dctsync.drag.clutch_flow_limited`   the flow-limited film plus mist (``corrected``)
:mod:`dctsync.drag.clutch_grooves`        the groove factors of the friction faces
:mod:`dctsync.drag.clutch_film_dynamics`  the film in time: its balance, and what a film state gives
:mod:`dctsync.drag.clutch_pack`           the pack of each variant, and the halves the engine calls
========================================  ==========================================================

This module says where they hold (``VALIDITY``) and offers every name of them, kernels included, under the
import path of earlier versions (``from dctsync.drag.clutch import clutch_pack_drag`` still works).
"""

from __future__ import annotations

# every name this module defined before the models moved out, for the import path of earlier versions
from dctsync.drag.clutch_film_dynamics import (  # noqa: F401
    _clutch_drag_of_film_ufunc,
    _clutch_film_rate_speed,
    _clutch_film_relaxation_kernel,
    _clutch_film_response_ufunc,
    _clutch_film_time_constant_ufunc,
    clutch_drag_of_film,
    clutch_film_response,
    clutch_film_time_constant,
    clutch_oil_fraction,
)
from dctsync.drag.clutch_flow_limited import (  # noqa: F401
    _check_mist,
    _clamped_film_radius,
    _clutch_drag_flow_limited_case,
    _clutch_drag_flow_limited_kernel,
    _clutch_drag_flow_limited_speed,
    _clutch_drag_flow_limited_ufunc,
    _clutch_drag_of_film,
    _clutch_film_radius_flow_limited_kernel,
    _clutch_film_radius_flow_limited_ufunc,
    _clutch_supply_radius_squared_case,
    _clutch_supply_radius_squared_kernel,
    _clutch_supply_radius_squared_speed,
    _free_pumping_coefficient,
    _pumping_speed_squared_kernel,
    clutch_drag_flow_limited,
    clutch_film_radius_flow_limited,
)
from dctsync.drag.clutch_grooves import (  # noqa: F401
    GROOVE_PATTERNS,
    _check_groove_factors,
    clutch_groove_factors,
)
from dctsync.drag.clutch_pack import (  # noqa: F401
    CLUTCH_CASE_SIZE,
    _clutch_pack_drag_case,
    _clutch_pack_drag_film,
    _clutch_pack_drag_kernel,
    _clutch_pack_drag_speed,
    _clutch_pack_drag_ufunc,
    _clutch_pack_regime,
    clutch_pack_drag,
)
from dctsync.drag.clutch_yuan import (  # noqa: F401
    F_SWITCH_REYNOLDS,
    PAPER_CAPILLARY_FACTOR,
    PAPER_F_SWITCH_REYNOLDS,
    _LOG_F_SWITCH_REYNOLDS,
    _LOG_PAPER_F_SWITCH_REYNOLDS,
    _check_film,
    _check_gap,
    _clutch_drag_newtonian_kernel,
    _clutch_drag_newtonian_ufunc,
    _clutch_drag_yuan_case,
    _clutch_drag_yuan_kernel,
    _clutch_drag_yuan_speed,
    _clutch_drag_yuan_ufunc,
    _clutch_effective_radius_yuan_case,
    _clutch_effective_radius_yuan_kernel,
    _clutch_effective_radius_yuan_speed,
    _clutch_effective_radius_yuan_ufunc,
    _signature,
    _slip_log,
    _yuan_flow_coefficients_from_log,
    clutch_drag_newtonian,
    clutch_drag_yuan,
    clutch_effective_radius_yuan,
)

#: Where the clutch models hold (checked by :mod:`dctsync.validity`): ``{quantity: (low, high, source)}``.
#: ``slip_rpm`` is |dw|; ``gap_reynolds`` is Re_h = rho |dw| r_o h / mu at the outer radius.
VALIDITY = {
    "slip_rpm": (0.0, 5000.0, "assumed: the slip range of open-clutch drag rigs (Yuan et al. 2007, Iqbal et al. 2013 "
                              "test up to a few thousand rpm; their exact ranges could not be consulted)"),
    "gap_reynolds": (0.0, 2000.0, "assumed: laminar to transitional Couette gap flow, where Yuan's turbulence "
                                  "factors (eqs 10, 12, 13) are corrections of a few per cent to tens of per cent"),
}

__all__ = ["clutch_effective_radius_yuan", "clutch_drag_yuan", "clutch_drag_newtonian", "clutch_film_radius_flow_limited",
           "clutch_drag_flow_limited", "clutch_pack_drag", "clutch_groove_factors", "clutch_film_time_constant",
           "clutch_film_response", "clutch_drag_of_film", "clutch_oil_fraction"]
