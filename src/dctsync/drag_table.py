"""The element table and the folded drag table of one case, and the compiled net drag over them.

The element rows (:func:`reflected_element_torques`, element by element, for breakdowns) and the folded
terms (:func:`fold_drag_tables`) that :func:`net_drag` evaluates, exact or through the Chebyshev surrogate
(:mod:`dctsync.surrogate` builds it). The conventions (parts, elements, reflection, signs) are
:mod:`dctsync.reflection`'s.

One module for a reason: :func:`net_drag` and the kernels it calls (``_folded_net_drag``,
``_surrogate_parts``, ``_mesh_torque``, ``_bearing_ramp``...) run at every right-hand side of the compiled
engine; they stay together so that numba inlines them within one module and ``cache=True`` sees an edit of
any of them (it does not see edits in callees of other modules).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dctsync.drag.bearing import (
    _bearing_drag_harris_case,
    _bearing_drag_harris_kernel,
    _bearing_drag_harris_speed,
)
from dctsync.drag.clutch_pack import (
    CLUTCH_CASE_SIZE,
    _clutch_pack_drag_case,
    _clutch_pack_drag_film,
    _clutch_pack_drag_kernel,
)
from dctsync.drag.couette import _concentric_shaft_drag_kernel
from dctsync.drag.mesh import _mesh_drag_iso14179_kernel
from dctsync.drag.windage import (
    _windage_drag_case,
    _windage_drag_from_tooth_term_kernel,
    _windage_drag_speed,
)
from dctsync.synchroniser import _cone_film_torque_kernel

# ----------------------------------------------------------------------------- the folded drag table
#
# The kernels' arguments are the *drag table*: the element rows (``kind.shape[0]`` of them, the
# element parameters, read element by element by :func:`reflected_element_torques` for breakdowns), then the folded
# *terms* that :func:`net_drag` evaluates. A term is one drag model with everything that does not
# depend on the speed computed once per case by the model's own ``_<name>_case`` function; its
# speed half ``_<name>_speed`` runs per evaluation, on scalars. Elements whose torques add
# exactly are merged into one term: every linear element (oil annulus, cone films: torque = its
# kernel at unit slip times the slip) into ``a omega + b``, and bearings that turn at the same speed
# in the same oil into one sum of Harris coefficients.

#: Element kinds (``kind`` of an element row).
BEARING, WINDAGE, CLUTCH, ANNULUS, CONE_FILM, MESH = range(6)
#: Term codes (column 0 of a term row).
LINEAR_TERM, BEARING_TERM, WINDAGE_TERM, CLUTCH_TERM, MESH_TERM = 1.0, 2.0, 3.0, 4.0, 5.0
_LINEAR_CODE, _BEARING_CODE, _WINDAGE_CODE, _CLUTCH_CODE, _MESH_CODE = 1, 2, 3, 4, 5  # (as integers)
# Term row: code, dk, dc, on the target idler (0/1), the target's own cone film (0/1), coefficients.
_CODE, _DK, _DC, _IDLER, _FILM, _COEFFICIENTS = range(6)

# The piecewise Chebyshev surrogate (issue 11 item 4, built by :mod:`dctsync.surrogate`). A surrogate
# table is a drag table whose first term row is a SURROGATE_TERM header, followed by the exact terms
# (evaluated outside the surrogate's speed range) and two SURROGATE_PANEL rows per panel, in
# increasing speed: the first ``(code, low, high, c_0 .. c_n)`` the series of the net drag without the
# mesh and without the target's own film, the second ``(code, centre, 2 / width, d_0 .. d_n)`` that of
# the drags on the target idler without that film. The film (a linear term) and the mesh loss stay exact,
# and so does an open clutch whose film the engine carries in time (its drag depends on that state, not on
# the speed alone): both series then leave it out too, and it is evaluated with the film state passed.
SURROGATE_TERM, SURROGATE_PANEL = 6.0, 7.0
# Header row: code, speed range [rad/s], first panel row, (the film column, kept 0), panel count, row of the
# target's film term and of the mesh term (-1: none), stated error bound [N m], its two parts, exact
# evaluations spent building it, row of the clutch term with the film in time evaluated exactly (-1: none).
(_S_LOW, _S_HIGH, _S_FIRST, _S_COUNT, _S_FILM_ROW, _S_MESH_ROW, _S_BOUND, _S_BOUND_TOTAL, _S_BOUND_IDLER,
 _S_EVALUATIONS, _S_CLUTCH_ROW) = (1, 2, 3, 5, 6, 7, 8, 9, 10, 11, 12)


_PARAMETER_COLUMNS = 16


#: Speed below which a bearing's torque steps smoothly to zero [rad/s] (10 rpm): the torque is
#: multiplied by ``u^2 (3 - 2u)``, ``u = |delta| / BEARING_RAMP_SPEED``, which keeps both the torque
#: and its slope continuous. Harris's low-speed term is a constant, i.e. a Coulomb jump at zero
#: relative speed: it would make the free-wheeling balance a stick point and the engine's
#: right-hand side discontinuous (a linear ramp would leave a kink that costs the integrator
#: rejected steps). A rolling bearing at vanishing speed carries no viscous torque; the step
#: changes the drag only within 10 rpm of a bearing's standstill.
BEARING_RAMP_SPEED = 10.0 * math.pi / 30.0


@numba.njit(cache=True, inline="always")
def _bearing_ramp(torque, delta, ramp):
    """``torque`` times the smooth step ``u^2 (3 - 2u)``, ``u = |delta| / ramp``, below ``ramp`` (BEARING_RAMP_SPEED)."""
    if abs(delta) < ramp:
        u = abs(delta) / ramp
        return torque * (u * u * (3.0 - 2.0 * u))
    return torque


@numba.njit(cache=True, inline="always")
def _element_row_torque(kind, delta, params, e, film):
    """Torque of element ``e`` (row ``e`` of ``params``) at relative speed ``delta`` [N m], sign of ``delta``.

    ``film`` is the open clutch's film state r_f^2 [m^2] (NaN: its steady film); only a clutch reads it.

    The parameters are read as scalars from the whole table, never through a row view: a view is an
    array object whose reference counting cost more than the drag equations themselves in the
    engine's inner loop (docs/engine.md, "Speed").
    """
    if kind == BEARING:
        # Harris's torque is speed-independent below nu*n = 2e-3 and so jumps at zero speed; a
        # smooth step over |delta| < ramp keeps the drag and its slope continuous where a
        # bearing stops (see BEARING_RAMP_SPEED).
        torque = _bearing_drag_harris_kernel(delta, params[e, 0], params[e, 1], params[e, 2], params[e, 3],
                                             params[e, 4])
        return _bearing_ramp(torque, delta, params[e, 5])
    if kind == WINDAGE:
        return _windage_drag_from_tooth_term_kernel(delta, params[e, 0], params[e, 1], params[e, 2], params[e, 3],
                                                    params[e, 4], params[e, 5], params[e, 6], params[e, 7])
    if kind == CLUTCH:
        return _clutch_pack_drag_kernel(delta, params[e, 0], params[e, 1], params[e, 2], params[e, 3], params[e, 4],
                                        params[e, 5], params[e, 6], params[e, 7], params[e, 8], params[e, 9],
                                        params[e, 10], params[e, 11], params[e, 12], params[e, 13], params[e, 14],
                                        params[e, 15], film)
    if kind == ANNULUS:
        return _concentric_shaft_drag_kernel(delta, params[e, 0], params[e, 1], params[e, 2], params[e, 3],
                                             params[e, 4])
    if kind == CONE_FILM:
        return _cone_film_torque_kernel(delta, params[e, 0], params[e, 1], params[e, 2], params[e, 3], params[e, 4])
    return 0.0


@numba.njit(cache=True)
def _element_torque(kind, delta, p):
    """Torque of one element with parameter row ``p`` at relative speed ``delta`` [N m], sign of ``delta``."""
    return _element_row_torque(kind, delta, p.reshape((1, p.shape[0])), 0, np.nan)


@numba.njit(cache=True, inline="always")
def reflected_element_torques(omega, cone_torque, target_cone_film, film, kind, dk, dc, params, on_idler, target_cone,
                              out):
    """Fill ``out`` with each element's torque at the target idler; return their sum [N m].

    ``omega`` is the target idler's speed [rad/s]; ``cone_torque`` the synchroniser's torque on
    the idler [N m] (it loads the target mesh); ``target_cone_film`` whether the target's own
    cones are unloaded (their film shear is then a drag); ``film`` the open clutch's film state
    r_f^2 [m^2], NaN for its steady film.
    """
    idler_drag = 0.0
    total = 0.0
    mesh = -1
    for e in range(kind.shape[0]):
        out[e] = 0.0
        if kind[e] == MESH:
            mesh = e
            continue
        if target_cone[e] and not target_cone_film:
            continue
        out[e] = -_element_row_torque(kind[e], dk[e] * omega + dc[e], params, e, film) * dk[e]
        total += out[e]
        if on_idler[e]:
            idler_drag += out[e]
    if mesh >= 0 and omega != 0.0:
        # The mesh carries what the idler passes on: cone torque plus the idler's own drags.
        ratio = params[mesh, 3]
        pinion_torque = abs(cone_torque + idler_drag) / ratio
        loss = _mesh_drag_iso14179_kernel(pinion_torque, params[mesh, 0], params[mesh, 1], params[mesh, 2]) * ratio
        out[mesh] = -loss if omega > 0.0 else loss
        total += out[mesh]
    return total


#: Columns of the drag table: the element parameters, or a term's layout below.
TABLE_COLUMNS = 5 + 1 + CLUTCH_CASE_SIZE


#: Column of a panel row's first Chebyshev coefficient; a row holds the rest of the table's width.
SURROGATE_FIRST_COEFFICIENT = 3


#: Degree of each panel's Chebyshev series; a panel row holds its 17 coefficients after the first three
#: columns (the table is wider: its clutch terms' coefficients).
SURROGATE_DEGREE = 16


@numba.njit(cache=True)
def _term_header(table, r, code, k, c, idler, film):
    """Write the head of term row ``r``: its code, speed ratio and offset, idler and film flags."""
    table[r, _CODE] = code
    table[r, _DK] = k
    table[r, _DC] = c
    table[r, _IDLER] = idler
    table[r, _FILM] = film
    return r


@numba.njit(cache=True)
def _term_row(table, rows, code, k, c, idler, film):
    """Row of the term ``(code, k, c, idler, film)`` in ``table[:rows]`` (a merge), or ``rows`` (a new one)."""
    for r in range(rows):
        if (table[r, _CODE] == code and table[r, _DK] == k and table[r, _DC] == c and table[r, _IDLER] == idler
                and table[r, _FILM] == film):
            return r
    return _term_header(table, rows, code, k, c, idler, film)


@numba.njit(cache=True)
def _fold_terms(kind, dk, dc, params, on_idler, target_cone, terms):
    """Fill ``terms`` (one row per element at most) with the folded terms; return their number."""
    rows = 0
    a = _COEFFICIENTS
    for e in range(kind.shape[0]):
        idler = 1.0 if on_idler[e] else 0.0
        film = 1.0 if target_cone[e] else 0.0
        k = dk[e]
        if kind[e] == ANNULUS or kind[e] == CONE_FILM:
            # linear in the slip: T = T(1) delta, reflected -T(1) (k omega + c) k
            unit = _element_row_torque(kind[e], 1.0, params, e, np.nan)
            r = _term_row(terms, rows, LINEAR_TERM, 0.0, 0.0, idler, film)
            terms[r, a] += -unit * k * k
            terms[r, a + 1] += -unit * k * dc[e]
        elif kind[e] == BEARING:
            viscous, low_speed, load_term, threshold = _bearing_drag_harris_case(params[e, 0], params[e, 1],
                                                                                 params[e, 2], params[e, 3],
                                                                                 params[e, 4])
            r = rows
            for other in range(rows):  # same speed, oil and ramp: one sum of Harris coefficients
                if (terms[other, _CODE] == BEARING_TERM and terms[other, _DK] == k and terms[other, _DC] == dc[e]
                        and terms[other, _IDLER] == idler and terms[other, a + 3] == threshold
                        and terms[other, a + 4] == params[e, 5]):
                    r = other
            if r == rows:
                _term_header(terms, r, BEARING_TERM, k, dc[e], idler, 0.0)
                terms[r, a + 3] = threshold
                terms[r, a + 4] = params[e, 5]
            terms[r, a] += viscous
            terms[r, a + 1] += low_speed
            terms[r, a + 2] += load_term
        elif kind[e] == WINDAGE:
            r = _term_header(terms, rows, WINDAGE_TERM, k, dc[e], idler, 0.0)
            c = _windage_drag_case(params[e, 0], params[e, 1], params[e, 2], params[e, 3], params[e, 4], params[e, 5],
                                   params[e, 6], params[e, 7])
            for i in range(6):
                terms[r, a + i] = c[i]
        elif kind[e] == CLUTCH:
            r = _term_header(terms, rows, CLUTCH_TERM, k, dc[e], idler, 0.0)
            c = _clutch_pack_drag_case(params[e, 0], params[e, 1], params[e, 2], params[e, 3], params[e, 4],
                                       params[e, 5], params[e, 6], params[e, 7], params[e, 8], params[e, 9],
                                       params[e, 10], params[e, 11], params[e, 12], params[e, 13], params[e, 14],
                                       params[e, 15])
            for i in range(1 + CLUTCH_CASE_SIZE):
                terms[r, a + i] = c[i]
        elif kind[e] == MESH:
            # linear in the pinion torque |cone + idler drags| / ratio; its loss comes back times the ratio
            r = _term_header(terms, rows, MESH_TERM, 0.0, 0.0, 0.0, 0.0)
            terms[r, a] = _mesh_drag_iso14179_kernel(1.0, params[e, 0], params[e, 1], params[e, 2])
        else:
            continue
        if r == rows:
            rows += 1
    return rows


def fold_drag_table(kind, dk, dc, params, on_idler, target_cone):
    """The drag table of an element table: its rows (padded to :data:`TABLE_COLUMNS`), then its folded terms."""
    return fold_drag_tables(kind, dk, dc, params[None, :, :], on_idler, target_cone)[0]


def fold_drag_tables(kind, dk, dc, params_all, on_idler, target_cone):
    """The drag tables of ``params_all[i]`` (element tables that differ only in their parameters), padded alike.

    ``dc`` is one row of element speed offsets for all, or one row per table (``(samples, elements)``:
    the sweeps' samples at their own output speeds).
    """
    dc_all = np.ascontiguousarray(np.broadcast_to(np.asarray(dc, dtype=np.float64), (params_all.shape[0], kind.shape[0])))
    return _fold_each(kind, dk, dc_all, np.ascontiguousarray(params_all), on_idler, target_cone)


@numba.njit(cache=True)
def _fold_each(kind, dk, dc_all, params_all, on_idler, target_cone):
    """:func:`fold_drag_tables` with a ``dc`` row per table (the merge of the terms reads it)."""
    n = kind.shape[0]
    samples = params_all.shape[0]
    terms = np.zeros((samples, n, TABLE_COLUMNS))
    longest = 0
    for i in range(samples):
        longest = max(longest, _fold_terms(kind, dk, dc_all[i], params_all[i], on_idler, target_cone, terms[i]))
    tables = np.zeros((samples, n + longest, TABLE_COLUMNS))
    for i in range(samples):
        for e in range(n):
            for j in range(params_all.shape[2]):
                tables[i, e, j] = params_all[i, e, j]
        for r in range(longest):
            for j in range(TABLE_COLUMNS):
                tables[i, n + r, j] = terms[i, r, j]
    return tables


@numba.njit(cache=True)
def _bare_net_drag(omega, cone_torque, target_cone_film, film, kind, dk, dc, params, on_idler, target_cone, scratch):
    """:func:`reflected_element_torques` as a call: the rare bare-table branch of :func:`net_drag` does
    not inline the element loop into every caller."""
    return reflected_element_torques(omega, cone_torque, target_cone_film, film, kind, dk, dc, params, on_idler,
                                     target_cone, scratch)


@numba.njit(cache=True, inline="always")
def _mesh_torque(omega, coefficient, carried):
    """Tooth-friction loss at the target idler [N m]: ``coefficient |carried|`` against the idler's motion.

    ``carried`` is what the idler passes on to the mesh, cone torque plus the idler's own drags [N m].
    """
    if omega == 0.0:
        return 0.0
    loss = coefficient * abs(carried)
    return -loss if omega > 0.0 else loss


@numba.njit(cache=True, inline="always")
def _surrogate_parts(omega, target_cone_film, params, head):
    """(net drag without the mesh, drags on the target idler) [N m] from the Chebyshev panels of the surrogate table
    whose header is row ``head`` and the target's own cone film (exact, if ``target_cone_film``); ``omega`` must lie
    in the header's speed range. Without an open clutch whose film is in time, whose row stays exact."""
    first = int(params[head, _S_FIRST])
    lo = 0
    hi = int(params[head, _S_COUNT]) - 1
    while lo < hi:  # the last panel starting at or below omega
        mid = (lo + hi + 1) >> 1
        if params[first + 2 * mid, _S_LOW] <= omega:
            lo = mid
        else:
            hi = mid - 1
    rt = first + 2 * lo
    ri = rt + 1
    x = (omega - params[ri, 1]) * params[ri, 2]
    x2 = 2.0 * x
    # Clenshaw's recurrence on both series at once (c_j - b_{j+2} first: off the b_{j+1} dependency chain)
    t1 = t2 = i1 = i2 = 0.0
    c = SURROGATE_FIRST_COEFFICIENT
    for j in range(c + SURROGATE_DEGREE, c, -1):
        t1, t2 = (params[rt, j] - t2) + x2 * t1, t1
        i1, i2 = (params[ri, j] - i2) + x2 * i1, i1
    total = params[rt, c] + x * t1 - t2
    idler_drag = params[ri, c] + x * i1 - i2
    film = int(params[head, _S_FILM_ROW])
    if film >= 0 and target_cone_film:
        torque = params[film, _COEFFICIENTS] * omega + params[film, _COEFFICIENTS + 1]
        total += torque
        if params[film, _IDLER] != 0.0:
            idler_drag += torque
    return total, idler_drag


def _net_drag(omega, cone_torque, target_cone_film, film, kind, dk, dc, params, on_idler, target_cone, scratch):
    """Net reflected drag at the target idler [N m] (positive accelerates it).

    ``params`` is the drag table (:func:`fold_drag_table`): its folded terms are evaluated, each by
    its model's speed half with scalar arguments (:func:`_folded_net_drag`), equal to the sum of
    :func:`reflected_element_torques` to rounding. Given a bare element table
    (``ShiftDragModel.params``, no terms) it evaluates that sum instead, in ``scratch``. ``film`` is the
    open clutch's film state r_f^2 [m^2] where the engine integrates it, NaN for the steady film (a
    surrogate of a steady film's table is used only then; one whose clutch term is exact, for any film).
    """
    if params.shape[0] == kind.shape[0]:  # bool(): a Literal[bool] argument would compile _bare_net_drag again
        return _bare_net_drag(omega, cone_torque, bool(target_cone_film), film, kind, dk, dc, params, on_idler,
                              target_cone, scratch)
    head = kind.shape[0]
    start, stop, total, idler_drag, mesh = head, params.shape[0], 0.0, 0.0, -1
    if params[head, _CODE] == SURROGATE_TERM and params[head, _S_LOW] <= omega <= params[head, _S_HIGH]:
        # every term in the panels holds for the steady film only (the clutch's drag at that film); an open clutch
        # with its film in time stays exact: its row alone by the terms' loop below, for any film state
        clutch = int(params[head, _S_CLUTCH_ROW])
        if clutch >= 0 or film != film:
            total, idler_drag = _surrogate_parts(omega, target_cone_film, params, head)
            mesh = int(params[head, _S_MESH_ROW])
            start = stop = 0
            if clutch >= 0:
                start, stop = clutch, clutch + 1
    # (outside the surrogate's range the exact terms; its header and panel rows are skipped there). One inlined copy
    # of the terms' loop and of the panels per copy of the drag: each more compiled the engine's drag again.
    return _folded_net_drag(omega, cone_torque, target_cone_film, film, start, stop, total, idler_drag, mesh, params)


#: :func:`_net_drag` inlined into the engine's drag (every step evaluates it).
net_drag = numba.njit(inline="always")(_net_drag)
#: :func:`_net_drag` compiled once and called, for the free-wheeling speed's root search and the surrogate's
#: nodes: inlined at each of their call sites it compiled the whole drag again (issue 22's compile time).
net_drag_call = numba.njit(cache=True)(_net_drag)


@numba.njit(cache=True, inline="always")
def _folded_net_drag(omega, cone_torque, target_cone_film, film, start, stop, total, idler_drag, mesh, params):
    """Net drag from the folded terms in rows ``start`` to ``stop`` of the drag table ``params`` [N m], added to
    ``total`` (``idler_drag`` of it on the target idler), with the mesh row ``mesh`` if none is among them (-1)."""
    a = _COEFFICIENTS
    for r in range(start, stop):
        # the code as an integer: one compare per case (a float's also tests for NaN), the frequent ones first
        code = int(params[r, _CODE])
        if code == _WINDAGE_CODE:
            k = params[r, _DK]
            torque = -_windage_drag_speed(k * omega + params[r, _DC], params[r, a], params[r, a + 1], params[r, a + 2],
                                          params[r, a + 3], params[r, a + 4], params[r, a + 5]) * k
        elif code == _BEARING_CODE:
            k = params[r, _DK]
            delta = k * omega + params[r, _DC]
            torque = -_bearing_ramp(_bearing_drag_harris_speed(delta, params[r, a], params[r, a + 1], params[r, a + 2],
                                                               params[r, a + 3]), delta, params[r, a + 4]) * k
        elif code == _LINEAR_CODE:
            if params[r, _FILM] != 0.0 and not target_cone_film:
                continue  # (only a linear term holds a cone film)
            torque = params[r, a] * omega + params[r, a + 1]
        elif code == _CLUTCH_CODE:
            k = params[r, _DK]
            torque = -_clutch_pack_drag_film(
                k * omega + params[r, _DC], film, params[r, a], params[r, a + 1], params[r, a + 2], params[r, a + 3],
                params[r, a + 4], params[r, a + 5], params[r, a + 6], params[r, a + 7], params[r, a + 8],
                params[r, a + 9], params[r, a + 10], params[r, a + 11], params[r, a + 12], params[r, a + 13],
                params[r, a + 14], params[r, a + 15], params[r, a + 16]) * k
        else:
            if code == _MESH_CODE:
                mesh = r
            continue  # (a row of zeros pads a table to the length of others)
        total += torque
        if params[r, _IDLER] != 0.0:
            idler_drag += torque
    if mesh >= 0:
        # The mesh carries what the idler passes on: cone torque plus the idler's own drags.
        total += _mesh_torque(omega, params[mesh, a], cone_torque + idler_drag)
    return total


@numba.njit(cache=True)
def _breakdown_over_speeds(omegas, cone_torques, target_cone_film, films, kind, dk, dc, params, on_idler, target_cone):
    out = np.empty((omegas.shape[0], kind.shape[0]))
    for i in range(omegas.shape[0]):
        reflected_element_torques(omegas[i], cone_torques[i], target_cone_film, films[i], kind, dk, dc, params, on_idler,
                                  target_cone, out[i])
    return out
