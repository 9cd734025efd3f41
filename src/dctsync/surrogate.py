"""Piecewise Chebyshev surrogate of the net drag, for cases evaluated many times (issue 11 item 4).

For one drag model (one transmission, shift, temperature and output speed) the net drag
:func:`dctsync.reflection.net_drag` is a function of the target speed ``omega``, the cone torque
and the film switch. The cone torque enters only through the mesh loss
``m |cone_torque + idler drags|`` and the switch only through the target's own cone film, a linear
term ``a omega + b``. So two functions of ``omega`` alone are approximated, each smooth between the
drag's kinks (:attr:`dctsync.reflection.ShiftDragModel.kinks`): the net drag without the mesh and
the target's film, and the drags on the target idler without that film. The film and the mesh are
then added by the same code as the exact path, so the surrogate is exact in the cone torque and the
switch. Where the engine carries the open clutch's film in time (``clutches.<pack>.film = "dynamic"``,
the default), the clutch's drag depends on that state, not on the speed alone: both functions leave
the clutch term out too, and it is evaluated exactly with the film state the engine passes, as the
film and the mesh are.

Each function is a Chebyshev series of degree :data:`dctsync.reflection.SURROGATE_DEGREE` on
panels whose edges are the kinks, a panel being halved until its series meets the tolerance: first
its last two coefficients, then its error against the exact terms at the extrema of the first
neglected Chebyshev polynomial (between its nodes, both ends included). The surrogate's stated
error bound is :data:`BOUND_SAFETY` times the worst of those measured errors (the mesh adds its
coefficient times the idler part's). It covers the equilibrium bracket
(:meth:`dctsync.reflection.ShiftDragModel.equilibrium_bracket`, which holds every speed of an
engagement); outside it the table evaluates the exact terms, which it keeps.

The surrogate is a *table* (:func:`surrogate_table`): the engine, the free-wheel solver and every
caller of ``net_drag`` use it unchanged. It pays only where one model is evaluated many times
(:func:`should_use_surrogate`); :func:`uses_surrogate` tells whether a model's table is one.
"""

from __future__ import annotations

import copy
import math

import numba
import numpy as np

from dctsync.reflection import (
    _CODE,
    _FILM,
    _S_BOUND,
    _S_BOUND_IDLER,
    _S_BOUND_TOTAL,
    _S_CLUTCH_ROW,
    _S_COUNT,
    _S_EVALUATIONS,
    _S_FILM_ROW,
    _S_FIRST,
    _S_HIGH,
    _S_LOW,
    _S_MESH_ROW,
    _COEFFICIENTS,
    _IDLER,
    LINEAR_TERM,
    MESH_TERM,
    SURROGATE_DEGREE,
    SURROGATE_FIRST_COEFFICIENT,
    SURROGATE_PANEL,
    SURROGATE_TERM,
    TABLE_COLUMNS,
    ShiftDragModel,
    film_term_row,
    net_drag_call,
)

#: Absolute error tolerance of each panel [N m] (the net drag of the reference transmission is of
#: order 0.1-10 N m; its own rounding is about 1e-15 of the sum of the terms' magnitudes).
ABSOLUTE_TOLERANCE = 1e-11
#: Relative error tolerance of each panel, against the largest magnitude of the function on the range.
RELATIVE_TOLERANCE = 1e-12
#: Stated bound over the worst error measured on the check grids: the grid samples the error, it
#: does not bound it.
BOUND_SAFETY = 2.0
#: Narrowest panel, relative to the range: below it a panel is kept with its measured error (which
#: then enters the stated bound) rather than halved again.
MIN_PANEL_FRACTION = 1e-9
#: Most panels a surrogate may have.
MAX_PANELS = 2048

#: Uses of one model from which building its surrogate pays (see :func:`should_use_surrogate`).
BREAK_EVEN_USES = 8
#: The same where the open clutch's film is in time and its term stays exact (:func:`break_even_uses`): the
#: surrogate saves less of a run. Measured since the kink retry (``benchmarks/bench_surrogate.py --shifts
#: 4-3,3-4,2-1 --temperatures=-10,40 --rounds 10``, three runs at load 0.2-3.3): the kernel saves 20-55 µs of
#: 158-207 µs a run on the 4->3 and 3->4 and 67-82 µs of 284-305 µs on the 2->1, for a build of 1.0-2.5 ms, so
#: 26-49 uses pay a build of the 4->3 and the 3->4 at 40 °C (30 from the best build and kernels of the three
#: runs), 16-18 of the 2->1; at -10 °C 22-37 from the best figures (one run's 3->4: 127). The 4->3 and 3->4 at
#: 40 °C, full engagements, set it as they set BREAK_EVEN_USES.
BREAK_EVEN_USES_FILM_IN_TIME = 32
#: CPU time of a build [s]: 2.5-5.5 ms measured (about 1,500-3,400 exact evaluations; the most at -20 °C).
BUILD_CPU_S = 4e-3

_NODES = SURROGATE_DEGREE + 1
_CHECKS = _NODES + 1


def should_use_surrogate(uses: int, exact_cpu_s: float | None = None) -> bool:
    """Whether a model (one transmission, shift, temperature, output speed) should now get its surrogate.

    ``uses`` counts the engagements run on the model, this one included. With ``exact_cpu_s``, the CPU
    time those runs have spent on the exact table [s], the surrogate is built once that reaches
    :data:`BUILD_CPU_S` (the ski-rental rule: the total never exceeds twice the cost of the best choice
    made in hindsight). Without it, from :data:`BREAK_EVEN_USES` uses: the measured break-even of a full
    engagement (4->3, 2->1 and 5->6 at 40 °C: the kernel saves 330-420 µs a run, 7-7.5 uses pay a build;
    runs that end early, like those at -20 °C, save less: 45-75 uses). Never for a single run.
    """
    if uses < 2:
        return False
    if exact_cpu_s is not None:
        return exact_cpu_s >= BUILD_CPU_S
    return uses >= BREAK_EVEN_USES


def break_even_uses(model: ShiftDragModel) -> int:
    """Uses of ``model`` from which its surrogate pays: :data:`BREAK_EVEN_USES`, or
    :data:`BREAK_EVEN_USES_FILM_IN_TIME` where the open clutch's film is in time (its term exact)."""
    n = model.kind.shape[0]
    return BREAK_EVEN_USES_FILM_IN_TIME if n and film_term_row(model.table, n) >= 0 else BREAK_EVEN_USES


@numba.njit(cache=True)
def _parts(omega, kind, dk, dc, total_table, idler_table, on_idler, target_cone, scratch):
    """(net drag without mesh and target film, idler drags without that film) [N m], by the exact terms."""
    total = net_drag_call(omega, 0.0, bool(False), np.nan, kind, dk, dc, total_table, on_idler, target_cone, scratch)
    idler = net_drag_call(omega, 0.0, bool(False), np.nan, kind, dk, dc, idler_table, on_idler, target_cone, scratch)
    return total, idler


@numba.njit(cache=True)
def _chebyshev_matrix():
    """``M[k, j]``: coefficient ``k`` of the interpolant is ``sum_j M[k, j] f(x_j)``, first-kind nodes ``x_j``."""
    n = _NODES
    m = np.empty((n, n))
    for k in range(n):
        for j in range(n):
            m[k, j] = (1.0 if k == 0 else 2.0) / n * math.cos(math.pi * k * (j + 0.5) / n)
    return m


@numba.njit(cache=True, inline="always")
def _clenshaw(c, x):
    """The series ``sum_k c_k T_k(x)``, in the order of the table's evaluation (``drag_table._surrogate_parts``)."""
    b1 = 0.0
    b2 = 0.0
    x2 = 2.0 * x
    for j in range(c.shape[0] - 1, 0, -1):
        b1, b2 = (c[j] - b2) + x2 * b1, b1
    return c[0] + x * b1 - b2


@numba.njit(cache=True)
def _build_panels(edges, tolerance_total, tolerance_idler, min_width, kind, dk, dc, total_table, idler_table,
                  on_idler, target_cone, panels):
    """Fill ``panels`` (rows of ``low, high, total coefficients, idler coefficients``) in increasing speed.

    Returns ``(count, worst total error, worst idler error, exact evaluations)``; count -1 if
    :data:`MAX_PANELS` would be exceeded.
    """
    n = _NODES
    matrix = _chebyshev_matrix()
    nodes = np.empty(n)
    for j in range(n):
        nodes[j] = math.cos(math.pi * (j + 0.5) / n)
    # the extrema of T_n, between the nodes: where the leading error term c_n T_n peaks (both ends included)
    checks = np.empty(_CHECKS)
    for j in range(_CHECKS):
        checks[j] = math.cos(math.pi * j / (_CHECKS - 1))
    scratch = np.empty(kind.shape[0])
    f_total = np.empty(n)
    f_idler = np.empty(n)
    c_total = np.empty(n)
    c_idler = np.empty(n)
    stack = np.empty((4 * MAX_PANELS + edges.shape[0], 2))
    depth = 0
    for i in range(edges.shape[0] - 2, -1, -1):  # leftmost on top: panels come out in order
        stack[depth, 0] = edges[i]
        stack[depth, 1] = edges[i + 1]
        depth += 1
    count = 0
    worst_total = 0.0
    worst_idler = 0.0
    evaluations = 0
    while depth > 0:
        depth -= 1
        low = stack[depth, 0]
        high = stack[depth, 1]
        centre = 0.5 * (low + high)
        half = 0.5 * (high - low)
        for j in range(n):
            f_total[j], f_idler[j] = _parts(centre + half * nodes[j], kind, dk, dc, total_table, idler_table, on_idler,
                                            target_cone, scratch)
        evaluations += n
        for k in range(n):
            c_total[k] = 0.0
            c_idler[k] = 0.0
            for j in range(n):
                c_total[k] += matrix[k, j] * f_total[j]
                c_idler[k] += matrix[k, j] * f_idler[j]
        splittable = high - low > min_width
        tail_total = abs(c_total[n - 1]) + abs(c_total[n - 2])
        tail_idler = abs(c_idler[n - 1]) + abs(c_idler[n - 2])
        accept = not splittable or (tail_total <= tolerance_total and tail_idler <= tolerance_idler)
        error_total = tail_total
        error_idler = tail_idler
        if accept:
            for x in checks:
                # a panel holds its low end, not its high one (the next panel's): at a jump of the drag
                # there, the last speed below it
                omega = centre + half * x if x < 1.0 else np.nextafter(high, low)
                exact_total, exact_idler = _parts(omega, kind, dk, dc, total_table, idler_table, on_idler, target_cone,
                                                  scratch)
                error_total = max(error_total, abs(_clenshaw(c_total, (omega - centre) / half) - exact_total))
                error_idler = max(error_idler, abs(_clenshaw(c_idler, (omega - centre) / half) - exact_idler))
            evaluations += _CHECKS
            accept = not splittable or (error_total <= tolerance_total and error_idler <= tolerance_idler)
        if not accept:
            stack[depth, 0] = centre
            stack[depth, 1] = high
            stack[depth + 1, 0] = low
            stack[depth + 1, 1] = centre
            depth += 2
            continue
        if count == MAX_PANELS:
            return -1, worst_total, worst_idler, evaluations
        panels[count, 0] = low
        panels[count, 1] = high
        for k in range(n):
            panels[count, 2 + k] = c_total[k]
            panels[count, 2 + n + k] = c_idler[k]
        count += 1
        worst_total = max(worst_total, error_total)
        worst_idler = max(worst_idler, error_idler)
    return count, worst_total, worst_idler, evaluations


def surrogate_table(model: ShiftDragModel) -> np.ndarray:
    """The drag table of ``model`` with its Chebyshev surrogate (layout: :mod:`dctsync.reflection`).

    Raises ``ValueError`` if the model's terms do not have the form the surrogate assumes (at most
    one film term, linear; at most one mesh term) or the panels would exceed :data:`MAX_PANELS`.
    """
    if SURROGATE_DEGREE < 2:
        raise ValueError("the drag table is too narrow for a Chebyshev panel")
    n = model.kind.shape[0]
    table = model.table
    if uses_surrogate(model):
        return table
    terms = table[n:]
    film_rows = np.flatnonzero(terms[:, _FILM] != 0.0)
    mesh_rows = np.flatnonzero(terms[:, _CODE] == MESH_TERM)
    if film_rows.size > 1 or (film_rows.size and terms[film_rows[0], _CODE] != LINEAR_TERM) or mesh_rows.size > 1:
        raise ValueError("the surrogate needs at most one (linear) target-film term and one mesh term")
    # the exact parts by net_drag itself: the whole table without its mesh, and its idler terms alone
    total_table = table.copy()
    total_table[n + mesh_rows, _CODE] = 0.0  # a row of code 0 is padding
    # an open clutch whose film the engine carries in time is not a function of the speed alone: it stays exact
    clutch_row = int(film_term_row(table, n))
    if clutch_row >= 0:
        total_table[clutch_row, _CODE] = 0.0
    idler_table = total_table.copy()
    idler_table[n + np.flatnonzero(terms[:, _IDLER] == 0.0), _CODE] = 0.0
    low, high = model.equilibrium_bracket()
    edges = np.unique(np.concatenate([[low], model.kinks, [high]]))
    scale_total, scale_idler = np.abs(_sample(edges, model, total_table, idler_table)).max(axis=0)
    tolerance_total = max(ABSOLUTE_TOLERANCE, RELATIVE_TOLERANCE * scale_total)
    tolerance_idler = max(ABSOLUTE_TOLERANCE, RELATIVE_TOLERANCE * scale_idler)
    panels = np.empty((MAX_PANELS, 2 + 2 * _NODES))
    count, worst_total, worst_idler, evaluations = _build_panels(
        edges, tolerance_total, tolerance_idler, MIN_PANEL_FRACTION * (high - low), model.kind, model.dk, model.dc,
        total_table, idler_table, model.on_idler, model.target_cone, panels)
    if count < 0:
        raise ValueError(f"the surrogate would need more than {MAX_PANELS} panels")
    # new layout: elements, header, the exact terms, two rows per panel
    head = n
    first = n + 1 + terms.shape[0]
    out = np.zeros((first + 2 * count, TABLE_COLUMNS))
    out[:n] = table[:n]
    out[n + 1:first] = terms
    mesh_coefficient = terms[mesh_rows[0], _COEFFICIENTS] if mesh_rows.size else 0.0
    bound_total = BOUND_SAFETY * worst_total
    bound_idler = BOUND_SAFETY * worst_idler
    out[head, _CODE] = SURROGATE_TERM
    out[head, _S_LOW] = low
    out[head, _S_HIGH] = high
    out[head, _S_FIRST] = first
    out[head, _S_COUNT] = count
    out[head, _S_FILM_ROW] = n + 1 + film_rows[0] if film_rows.size else -1
    out[head, _S_MESH_ROW] = n + 1 + mesh_rows[0] if mesh_rows.size else -1
    out[head, _S_CLUTCH_ROW] = clutch_row + 1 if clutch_row >= 0 else -1  # (the terms move one row down)
    out[head, _S_BOUND] = bound_total + abs(mesh_coefficient) * bound_idler
    out[head, _S_BOUND_TOTAL] = bound_total
    out[head, _S_BOUND_IDLER] = bound_idler
    out[head, _S_EVALUATIONS] = evaluations + edges.size - 1  # (the scale: one per kink panel)
    c = SURROGATE_FIRST_COEFFICIENT
    for p in range(count):
        total_row, idler_row = out[first + 2 * p], out[first + 2 * p + 1]
        lo, hi = panels[p, 0], panels[p, 1]
        total_row[:c] = SURROGATE_PANEL, lo, hi
        idler_row[:c] = SURROGATE_PANEL, 0.5 * (lo + hi), 2.0 / (hi - lo)
        total_row[c:c + _NODES] = panels[p, 2:2 + _NODES]
        idler_row[c:c + _NODES] = panels[p, 2 + _NODES:]
    return out


def _sample(edges, model, total_table, idler_table):
    """Both exact parts at each panel's midpoint: the scale of the relative tolerance."""
    scratch = np.empty(model.kind.shape[0])
    return np.array([_parts(0.5 * (a + b), model.kind, model.dk, model.dc, total_table, idler_table, model.on_idler,
                            model.target_cone, scratch) for a, b in zip(edges[:-1], edges[1:])])


def surrogate_model(model: ShiftDragModel) -> ShiftDragModel:
    """A copy of ``model`` whose drag table (``table``, hence ``arrays``) carries its surrogate.

    The element rows, kinks and every other field are the model's; only the engine's net drag changes,
    by at most :func:`surrogate_bound` inside the equilibrium bracket (exactly the model's outside).
    """
    if uses_surrogate(model):
        return model
    out = copy.copy(model)
    out.table = surrogate_table(model)
    return out


def uses_surrogate(model: ShiftDragModel) -> bool:
    """Whether ``model``'s drag table is a surrogate table (its net drag approximate, see :func:`surrogate_bound`)."""
    table, n = model.table, model.kind.shape[0]
    return table.shape[0] > n and table[n, _CODE] == SURROGATE_TERM


def surrogate_bound(model: ShiftDragModel) -> float:
    """Stated worst error of ``model``'s net drag against the exact terms [N m]: 0 for an exact table."""
    return float(model.table[model.kind.shape[0], _S_BOUND]) if uses_surrogate(model) else 0.0


def surrogate_statistics(model: ShiftDragModel) -> dict:
    """Panels, speed range [rad/s], stated bounds [N m] and exact evaluations of ``model``'s surrogate."""
    if not uses_surrogate(model):
        raise ValueError("the model's table is exact")
    head = model.table[model.kind.shape[0]]
    return {"panels": int(head[_S_COUNT]), "low": float(head[_S_LOW]), "high": float(head[_S_HIGH]),
            "bound_nm": float(head[_S_BOUND]), "bound_total_nm": float(head[_S_BOUND_TOTAL]),
            "bound_idler_nm": float(head[_S_BOUND_IDLER]), "exact_evaluations": int(head[_S_EVALUATIONS])}
