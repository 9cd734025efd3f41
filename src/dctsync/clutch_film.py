"""The open clutch's film in time: its rate, supply, full and steady values over a folded clutch term.

:func:`film_rate` is the right-hand side of the oil fraction the engine integrates beside the speeds
(docs/engine.md, the film in time); :func:`steady_film` is its rest point, :func:`full_film` its ceiling, and
:func:`corrected_clutch_row`/:func:`film_term_row` find the clutch term of a table. The physics is in
:mod:`dctsync.drag.clutch_film_dynamics` and :mod:`dctsync.drag.clutch_flow_limited`; these read its coefficients
from the table (:mod:`dctsync.drag_table`).
"""

from __future__ import annotations

import numba

from dctsync.drag.clutch_film_dynamics import _clutch_film_rate_speed
from dctsync.drag.clutch_flow_limited import _clutch_supply_radius_squared_speed
from dctsync.drag.clutch_yuan import _slip_log
from dctsync.drag.variant import PAPER
from dctsync.drag_table import (
    _CLUTCH_CODE,
    _CODE,
    _COEFFICIENTS,
    _DC,
    _DK,
)

#: Columns of a clutch term's coefficients (after its variant code at ``_COEFFICIENTS``): the corrected
#: model's (``dctsync.drag.clutch_flow_limited._clutch_drag_flow_limited_case``) r_o, log(Re_i per rad/s), supply,
#: drum speed, supply per unit pack flow and rate scale.
_FILM_RO, _FILM_LOG_SCALE, _FILM_SUPPLY, _FILM_DRUM, _FILM_PER_FLOW, _FILM_RATE = (_COEFFICIENTS + 2, _COEFFICIENTS + 3,
                                                                                  _COEFFICIENTS + 4, _COEFFICIENTS + 5,
                                                                                  _COEFFICIENTS + 15, _COEFFICIENTS + 16)


@numba.njit(cache=True)
def corrected_clutch_row(params, n):
    """Row of the drag table ``params`` (terms from row ``n``) of the ``corrected`` open-clutch term, or -1."""
    for r in range(n, params.shape[0]):
        if int(params[r, _CODE]) == _CLUTCH_CODE and params[r, _COEFFICIENTS] != PAPER:
            return r
    return -1


@numba.njit(cache=True)
def film_term_row(params, n):
    """Row of the drag table ``params`` (terms from row ``n``) whose clutch film fills and drains in time, or -1.

    That is the ``corrected`` clutch term with a positive rate scale (its pack's ``film = "dynamic"``).
    """
    r = corrected_clutch_row(params, n)
    return r if r >= 0 and params[r, _FILM_RATE] > 0.0 else -1


@numba.njit(cache=True, inline="always")
def _film_supply(pack_flow, params, r):
    """The supply term of the clutch row ``r`` for the pack flow ``pack_flow`` [m^3/s] (NaN: the table's own)."""
    if pack_flow != pack_flow:
        return params[r, _FILM_SUPPLY]
    return pack_flow * params[r, _FILM_PER_FLOW]


@numba.njit(cache=True, inline="always")
def film_rate(omega, film, pack_flow, params, r):
    """d(film)/dt [m^2/s] of the open clutch's film state ``film`` = r_f^2 [m^2] at target speed ``omega``.

    ``r`` is :func:`film_term_row`; ``pack_flow`` the flow to the pack at the moment [m^3/s] (NaN: the flow the
    table was built with). The oil balance of each gap (:func:`dctsync.drag.clutch_film_time_constant`).
    """
    slip = params[r, _DK] * omega + params[r, _DC]
    return _clutch_film_rate_speed(slip, film, _film_supply(pack_flow, params, r), params[r, _FILM_LOG_SCALE],
                                   params[r, _FILM_DRUM], params[r, _FILM_RO], params[r, _FILM_RATE])


@numba.njit(cache=True, inline="always")
def full_film(params, r):
    """The film state of a full gap of the clutch row ``r``, r_o^2 [m^2]."""
    return params[r, _FILM_RO] * params[r, _FILM_RO]


@numba.njit(cache=True)
def steady_film(omega, pack_flow, params, r):
    """The steady film state r_f^2 of the clutch row ``r`` at target speed ``omega`` and pack flow ``pack_flow``
    [m^2]: the supply radius r_q^2 (where the film's rate vanishes), at most r_o^2 (a full gap)."""
    slip = params[r, _DK] * omega + params[r, _DC]
    rq2 = _clutch_supply_radius_squared_speed(slip, _slip_log(slip), params[r, _FILM_LOG_SCALE],
                                              _film_supply(pack_flow, params, r), params[r, _FILM_DRUM])
    full = params[r, _FILM_RO] * params[r, _FILM_RO]
    return rq2 if rq2 < full else full
