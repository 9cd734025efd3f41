"""The drag table an FMU interpolates, generated from the drag elements of :mod:`dctsync.reflection`.

Why per element and not one (target speed, sleeve speed, temperature) grid
-------------------------------------------------------------------------
The net drag has kinks along *slanted* lines of the (target speed, sleeve speed) plane: every
element turns at its own slip ``dk * omega + dc``, and ``dc`` is proportional to the sleeve speed
(the engine follows the sleeve through the engaged gear). The idler bearings' smooth steps lie on
``omega = sleeve speed``, the inter-shaft bearings' on the locked speed, and the open clutch's
sharpest feature, the slip at which its film starts to recede, on lines parallel to the locked
speed: past it the clutch drag falls by a factor of 50 within 50 rad/s of slip at -40 °C, and at
40 °C it peaks there (225 rpm of slip). No grid line of a tensor grid can follow these lines;
cells of a few tens of rpm over the whole box at every temperature would take some 10^7 values.
In each element's own slip the same features are points, so each element's torque
is tabulated against its slip at every temperature node, with a grid line at each kink:

* bearings: zero slip, the ends of the smooth step (``BEARING_RAMP_SPEED``) and Harris's
  ``nu n = VISCOUS_THRESHOLD`` branch switch;
* the open clutch: zero slip, the slip where the film starts to recede (``r_eff < r_o``) and the
  Reynolds number of the switch of the centrifugal coefficient;
* windage: zero speed and the free disc's transition (``Re = critical Reynolds``);
* the annulus and the cone films are linear in slip (no kink but zero).

The FMU then does what :func:`dctsync.reflection.reflected_element_torques` does: the reflected
torque of an element is ``-torque(slip) * dk``; the target mesh's tooth friction is exact,
``mesh_loss_per_torque * |cone torque + drags on the target idler|`` against the idler's motion
(it is linear in the torque through the mesh, ISO/TR 14179-1, so it needs no table). Every
tabulated torque is computed by the kernels the Python API and the compiled engine use.

Grid points and error
---------------------
A lattice of *anchor* speeds (target x sleeve, ``anchors`` per axis) is put into every element's
slip grid, so at an anchor and a temperature node the FMU reproduces
:func:`dctsync.reflection.drag_at_synchroniser` to rounding. Between them the slip grids are
refined by bisection and temperature nodes are added until the interpolation error stays below

    bound(T) = max(tolerance_fraction * peak(T), tolerance_floor_nm),

``peak(T)`` the largest net drag magnitude (no cone torque, target cones unloaded) on a
:data:`PEAK_SCAN` lattice of the speed box at that temperature. The error of the sum is bounded
by the sum of the elements' errors times ``|dk|``; the refinement keeps that sum below the bound
at each slip grid and at the middle of each temperature cell, and :func:`measure_error` checks
the FMU itself against the drag code at random points.

Here: the element table of one shift (``_Elements``: kinematics, parameters per temperature and
sleeve speed, the refinement of each node), :func:`build_table` with the bounds on its work and its
refusals, and :func:`estimate_table`. Its rooms, re-exported here: :mod:`dctsync.fmu.grid` (the
grid, the input box and the error bound), :mod:`dctsync.fmu.refinement` (kinks and bisection of a
slip row), :mod:`dctsync.fmu.interpolation` (the interpolation the C code does),
:mod:`dctsync.fmu.estimate` (the size of a table before it is built) and :mod:`dctsync.fmu.header`
(the table and its C header).
"""

from __future__ import annotations

import math
import time

import numpy as np

from dctsync.drag.mesh import _mesh_drag_iso14179_kernel
from dctsync.fmu.estimate import (  # noqa: F401  (re-exported: these were dctsync.fmu.table's)
    _ESTIMATE_FRACTIONS,
    _ESTIMATE_SLEEVES,
    _ESTIMATE_SLIPS,
    _ESTIMATE_TEMPERATURES,
    _SLEEVE_OVERHEAD,
    _SLIP_OVERHEAD,
    _TEMPERATURE_OVERHEAD,
    HEADER_BYTES_PER_PAIR,
    MEMORY_BYTES_PER_PAIR,
    TableEstimate,
    _points_needed,
    _round,
    _size,
    estimate_elements,
)
from dctsync.fmu.grid import (  # noqa: F401  (re-exported: these were dctsync.fmu.table's)
    _MAX_TEMPERATURE_NODES,
    GRID_RANGES,
    PEAK_SCAN,
    SLIP_SHARE,
    TEMPERATURE_SHARE,
    Box,
    Grid,
    GridError,
    GridTooLarge,
    _initial_nodes,
    _round_up,
    error_bound_nm,
    input_box,
    peak_drag_nm,
    read_grid,
)
from dctsync.fmu.header import DragTable, _c_array, table_header  # noqa: F401  (re-exported: these were dctsync.fmu.table's)
from dctsync.fmu.interpolation import (  # noqa: F401  (re-exported: these were dctsync.fmu.table's)
    ElementNode,
    aligned_interpolation,
    element_table_torque,
)
from dctsync.fmu.refinement import (  # noqa: F401  (re-exported: these were dctsync.fmu.table's)
    _MAX_BISECTIONS,
    _MAX_SLEEVE_NODES,
    _check_slips,
    _clutch_kinks,
    _element_torques,
    _features,
    _first_slip_where,
    _OverBudget,
    _refine,
)
from dctsync.reflection import (
    ANNULUS,
    CONE_FILM,
    MESH,
    RPM,
    build_drag_model,
)
from dctsync.transmission import Transmission
from dctsync.validity import element_speed_limit

#: The most (slip, torque) pairs a table may hold unless asked for (``allow_large``, ``--allow-large``):
#: about 3.4 times the 591,771 of the default grid on the reference transmission (docs/fmu.md), a C
#: header of about 90 MB and some ten minutes of tabulating on one core.
MAX_TABLE_PAIRS = 2_000_000
#: The most it may hold even when asked for: a header of about 900 MB, more than a C compiler builds
#: in reasonable memory.
HARD_TABLE_PAIRS = 20_000_000
#: A temperature cell whose error, once halved, is still above this share of its parent's has stopped
#: converging: the slip or sleeve tables, not the temperature nodes, set it (linear blending divides
#: it by about four per halving).
STALL_RATIO = 0.75
#: Seconds between two progress reports of a long build.
PROGRESS_INTERVAL_S = 5.0


# ----------------------------------------------------------------------------- model validity
# (beside its user, _Elements.node: tests patch dctsync.fmu.table.element_validity, as they patch
# estimate_table and MAX_TABLE_PAIRS beside build_table)


def element_validity(model, element: int) -> tuple[float, float]:
    """Slip range [rad/s] inside which element ``element`` of a built model is valid.

    The drag modules' ``VALIDITY`` declarations at the model's temperature
    (:func:`dctsync.validity.element_speed_limit`): the open clutch's slip and gap Reynolds
    limits, a gear's windage speed; every other element is valid at any slip.
    """
    limit = element_speed_limit(model, element)
    return -limit, limit


# ----------------------------------------------------------------------------- the element table of one shift


class _Unreachable(Exception):
    """At a temperature node, the sleeve blend of an element at :data:`_MAX_SLEEVE_NODES` alone errs by
    more than the midpoint check allows: no temperature refinement can meet the bound."""

    def __init__(self, temperature_c, element, error, bound, peak):
        super().__init__(element)
        self.temperature_c, self.element, self.error, self.bound, self.peak = temperature_c, element, error, bound, peak


class _Elements:
    """The element table of one shift: kinematics fixed, parameters per temperature (and, for an
    element whose drum turns with the engine, per sleeve speed)."""

    def __init__(self, transmission, target, engaged, box, grid):
        self.transmission, self.target, self.engaged, self.box, self.grid = transmission, target, engaged, box, grid
        reference = build_drag_model(transmission, target, engaged, 1.0, box.temperature_c[0])
        doubled = build_drag_model(transmission, target, engaged, 2.0, box.temperature_c[0])
        if not np.allclose(doubled.dc, 2.0 * reference.dc, rtol=1e-12, atol=0.0):
            raise RuntimeError("the element slips no longer scale with the sleeve speed; the FMU table assumes they do")
        # parameters that follow the sleeve speed (the clutch drum's speed): they must scale with it
        self.sleeve_columns = doubled.params != reference.params
        if not np.allclose(doubled.params[self.sleeve_columns], 2.0 * reference.params[self.sleeve_columns],
                           rtol=1e-12, atol=0.0):
            raise RuntimeError("an element parameter follows the sleeve speed non-linearly; the FMU table assumes "
                               "it scales with it")
        keep = reference.kind != MESH
        self.reference = reference
        self.rows = np.flatnonzero(keep)
        self.kind = reference.kind[keep]
        self.speed_ratio = reference.dk[keep]
        self.sleeve_ratio = reference.dc[keep]  # per rad/s of sleeve speed
        self.names = [n for n, k in zip(reference.names, keep) if k]
        self.components = [c for c, k in zip(reference.components, keep) if k]
        self.on_target_idler = reference.on_idler[keep]
        self.is_target_cone = reference.target_cone[keep]
        mesh = np.flatnonzero(reference.kind == MESH)
        self.mesh_loss_per_torque = None
        if mesh.size:
            f, helix, advantage, ratio = reference.params[mesh[0], :4]
            # the loss at the idler, kernel(|T| / ratio) * ratio, is linear in |T|: its slope
            self.mesh_loss_per_torque = float(_mesh_drag_iso14179_kernel(1.0 / ratio, f, helix, advantage) * ratio)
        anchors_target = np.linspace(*box.target_speed_rpm, grid.anchors)
        anchors_sleeve = np.linspace(*box.sleeve_speed_rpm, grid.anchors)
        self.anchors = (anchors_target, anchors_sleeve)
        self.anchor_omega = anchors_target * RPM
        self.anchor_sleeve = anchors_sleeve * RPM
        self.target_range = np.array(box.target_speed_rpm) * RPM
        self.sleeve_range = np.array(box.sleeve_speed_rpm) * RPM
        self.slip_range = []
        for dk, dc in zip(self.speed_ratio, self.sleeve_ratio):
            corners = (dk * self.target_range[:, None] + dc * self.sleeve_range[None, :]).ravel()
            self.slip_range.append((float(corners.min()), float(corners.max())))
        # error of the sum <= sum of |dk| (1 + mesh slope on the idler) x element error
        self.weights = np.abs(self.speed_ratio) * (1.0 + (self.mesh_loss_per_torque or 0.0) * self.on_target_idler)
        self.weight_sum = float(self.weights.sum())
        self._nodes = {}
        self.pairs = 0  # (slip, torque) pairs of every slip row built
        self.budget = math.inf  # the most the rows may hold (build_table raises past it)
        self.worst = ("", 0.0)  # the element that set the last midpoint error, and its share

    def params_at(self, params: np.ndarray, e: int, sleeve: float) -> np.ndarray:
        """Element ``e``'s parameters (a row of a model built at unit sleeve speed) at ``sleeve`` [rad/s]."""
        row = params.copy()
        columns = self.sleeve_columns[self.rows[e]]
        row[columns] *= sleeve
        return row

    def _depends_on_sleeve(self, e: int, params: np.ndarray) -> bool:
        """Whether the torque at a given slip changes with the sleeve speed at this temperature
        (the corrected clutch's drum pumping does, unless the supply fills the gap at every slip,
        as in cold oil; the paper's clutch ignores the drum)."""
        if not self.sleeve_columns[self.rows[e]].any():
            return False
        slips = np.linspace(*self.slip_range[e], 257)
        at_rest = _element_torques(self.kind[e], slips, self.params_at(params, e, 0.0))
        at_top = _element_torques(self.kind[e], slips, self.params_at(params, e, float(self.sleeve_range[1])))
        return not np.array_equal(at_rest, at_top)

    def _slip_row(self, e, params, sleeve, tolerance):
        """(features, slips, torques) of element ``e`` at one sleeve speed [rad/s], or at every
        sleeve speed (the whole slip range) when ``sleeve`` is None."""
        kind, dk, dc = self.kind[e], self.speed_ratio[e], self.sleeve_ratio[e]
        if sleeve is not None:
            ends = np.sort(dk * self.target_range + dc * sleeve)
            low, high = float(ends[0]), float(ends[1])
            row = self.params_at(params, e, sleeve)
            anchors = dk * self.anchor_omega + dc * sleeve
        else:
            low, high = self.slip_range[e]
            row = params
            anchors = (dk * self.anchor_omega[:, None] + dc * self.anchor_sleeve[None, :]).ravel()
        kinks = _features(kind, row, low, high)
        base = kinks if kind in (ANNULUS, CONE_FILM) else np.linspace(low, high, 9)
        x, y = _refine(kind, row, np.concatenate([base, kinks, anchors]), tolerance, self.budget - self.pairs)
        self.pairs += x.size
        return kinks, x, y

    def _sleeve_probe_error(self, e, params, node: ElementNode, k: int, u: float) -> float:
        """Largest |blend - drag code| of element ``e`` between sleeve nodes k and k + 1 at fraction u [N m]."""
        sleeve = (1.0 - u) * node.sleeve[k] + u * node.sleeve[k + 1]
        features, evaluate = node.at(sleeve)
        x = _check_slips(node.features[k], node.slips[k], node.features[k + 1], node.slips[k + 1], features)
        exact = _element_torques(self.kind[e], x, self.params_at(params, e, sleeve))
        return float(np.abs(evaluate(x) - exact).max())

    def _element_node(self, e, params, tolerance) -> tuple[ElementNode, float]:
        """Element ``e``'s table at one temperature: sleeve nodes bisected (probes at a quarter,
        half and three quarters of each cell) until the sleeve blend is within ``tolerance``; and the
        largest probe error left where the bisection stopped at :data:`_MAX_SLEEVE_NODES` (0 if none)."""
        if not self._depends_on_sleeve(e, params):
            features, x, y = self._slip_row(e, params, None, tolerance)
            return ElementNode(np.zeros(1), [features], [x], [y]), 0.0
        rows = {float(s): self._slip_row(e, params, float(s), tolerance)
                for s in np.unique(np.concatenate([self.anchor_sleeve, np.linspace(*self.sleeve_range, 9)]))}
        settled = set()
        left = 0.0
        for _ in range(_MAX_BISECTIONS):
            sleeves = sorted(rows)
            node = ElementNode(np.array(sleeves), *([rows[s][i] for s in sleeves] for i in range(3)))
            errors = {k: max(self._sleeve_probe_error(e, params, node, k, u) for u in (0.25, 0.5, 0.75))
                      for k, (a, b) in enumerate(zip(sleeves, sleeves[1:])) if (a, b) not in settled}
            coarse = [k for k, error in errors.items() if error > tolerance]
            settled |= {(a, b) for k, (a, b) in enumerate(zip(sleeves, sleeves[1:])) if k not in coarse}
            if not coarse:
                break
            if len(rows) >= _MAX_SLEEVE_NODES:
                left = max(errors[k] for k in coarse)
                break
            for k in coarse:
                middle = 0.5 * (sleeves[k] + sleeves[k + 1])
                rows[middle] = self._slip_row(e, params, middle, tolerance)
        return node, left

    def node(self, temperature_c: float):
        """(peak, [ElementNode per element], validity) at one temperature node, cached."""
        if temperature_c not in self._nodes:
            model = build_drag_model(self.transmission, self.target, self.engaged, 1.0, temperature_c)
            params = model.params[self.rows]
            peak = peak_drag_nm(self.transmission, self.target, self.engaged, temperature_c, self.box)
            tolerance = SLIP_SHARE * float(error_bound_nm(self.grid, peak)) / self.weight_sum
            built = [self._element_node(e, params[e], tolerance) for e in range(len(self.names))]
            tables = [node for node, _ in built]
            left = [self.weights[e] * error for e, (_, error) in enumerate(built)]
            bound = float(error_bound_nm(self.grid, peak))
            if sum(left) > TEMPERATURE_SHARE * bound:  # no temperature cell beside this node can meet the bound
                raise _Unreachable(temperature_c, self.names[int(np.argmax(left))], sum(left), bound, peak)
            validity = [element_validity(model, int(row)) for row in self.rows]
            self._nodes[temperature_c] = (peak, tables, validity)
        return self._nodes[temperature_c]

    def midpoint_error_nm(self, low_c: float, high_c: float) -> tuple[float, float]:
        """(bound on the error of the sum, error bound) at the middle of a temperature cell.

        A sleeve-dependent element is checked at its sleeve nodes of both temperature nodes and
        the midpoints between them.
        """
        middle = 0.5 * (low_c + high_c)
        _, tables_low, _ = self.node(low_c)
        _, tables_high, _ = self.node(high_c)
        peak = peak_drag_nm(self.transmission, self.target, self.engaged, middle, self.box)
        model = build_drag_model(self.transmission, self.target, self.engaged, 1.0, middle)
        params = model.params[self.rows]
        total = 0.0
        for e, kind in enumerate(self.kind):
            low, high = tables_low[e], tables_high[e]
            sleeves = np.unique(np.concatenate([low.sleeve, high.sleeve]))
            if sleeves.size > 1:
                sleeves = np.unique(np.concatenate([sleeves, 0.5 * (sleeves[1:] + sleeves[:-1])]))
            worst = 0.0
            for sleeve in sleeves:
                features_low, _ = low.at(sleeve)
                features_high, _ = high.at(sleeve)
                k_low = min(np.searchsorted(low.sleeve, sleeve), low.sleeve.size - 1)
                k_high = min(np.searchsorted(high.sleeve, sleeve), high.sleeve.size - 1)
                x = _check_slips(features_low, low.slips[k_low], features_high, high.slips[k_high],
                                 0.5 * (features_low + features_high))
                blended = element_table_torque(low, high, 0.5, sleeve, x)
                exact = _element_torques(kind, x, self.params_at(params[e], e, sleeve))
                worst = max(worst, float(np.abs(blended - exact).max()))
            total += self.weights[e] * worst
            if self.weights[e] * worst > self.worst[1] or e == 0:
                self.worst = (self.names[e], self.weights[e] * worst)
        return total, float(error_bound_nm(self.grid, peak))


# ----------------------------------------------------------------------------- building


def estimate_table(transmission: Transmission, shift: str, grid: Grid | None = None) -> TableEstimate:
    """The size of the table :func:`build_table` would build, from the drag code on coarse lattices (about a second).

    At :data:`~dctsync.fmu.estimate._ESTIMATE_TEMPERATURES` temperatures of the box it counts, per
    element, the points a slip row needs for its share of the bound
    (:func:`~dctsync.fmu.estimate._points_needed` on each element's torque against slip) and, for an
    element that depends on the drum, the sleeve nodes; the temperature nodes come from the same sum
    over the elements' torques against temperature (at fixed fractions of their slip ranges), starting
    from the initial nodes. Each count is capped as the build caps it
    (:func:`dctsync.fmu.estimate.estimate_elements`).
    """
    grid = grid or Grid()
    engaged, target = transmission.shift_pair(shift)
    box = input_box(transmission, target, engaged, grid)
    return estimate_elements(_Elements(transmission, target, engaged, box, grid))


def _stalled(elements: "_Elements", low_c: float, high_c: float, error: float, bound: float, before: float) -> str:
    """Why a temperature cell's error stopped falling when it was halved: the slip or sleeve tables set it."""
    name, share = elements.worst
    return (f"the table cannot meet its error bound: at {low_c:g}–{high_c:g} °C its error stays at {error:.3g} N m "
            f"({error / bound:.1f} times the bound {bound:.3g} N m; {before:.3g} N m before the cell was halved), "
            f"most of it ({share:.3g} N m) from the {name}'s table, whose slip rows and sleeve nodes get no closer; "
            f"raise tolerance_floor_nm to at least {_round_up(1.5 * error):g} (or tolerance_fraction), or narrow the box")


def _unreachable(grid: Grid, why: _Unreachable) -> str:
    """The refusal of a bound the sleeve nodes cannot meet, with the bound that can be met."""
    # the error left at the cap does not grow with a looser bound; it must fit the blends' share
    needed = why.error / (TEMPERATURE_SHARE - SLIP_SHARE)
    if grid.tolerance_fraction * why.peak >= grid.tolerance_floor_nm:
        field, value = "tolerance_fraction", f"{grid.tolerance_fraction:g}"
        advice = f"raise tolerance_fraction to at least {_round_up(needed / why.peak):g}"
    else:
        field, value = "tolerance_floor_nm", f"{grid.tolerance_floor_nm:g}"
        advice = f"raise tolerance_floor_nm to at least {_round_up(needed):g}"
    return (f"{field} = {value}: the table cannot meet its error bound of {why.bound:.3g} N m at {why.temperature_c:g} °C: "
            f"the {why.element}'s table, at its limit of {_MAX_SLEEVE_NODES} sleeve nodes, still errs by {why.error:.3g} N m "
            f"({why.error / why.bound:.1f} times the bound); {advice}, or narrow sleeve_speed_rpm")


def _shrink(allowed: bool) -> str:
    ask = "" if allowed else f"pass --allow-large (allow_large=True) for up to {HARD_TABLE_PAIRS:,}, or "
    return (f"{ask}raise tolerance_fraction or tolerance_floor_nm, or narrow the box (temperature_c, target_speed_rpm, "
            "sleeve_speed_rpm)")


def _too_large(estimate: TableEstimate, limit: int, allowed: bool) -> str:
    return f"the grid asks for {estimate.text()}, more than the {limit:,} allowed; {_shrink(allowed)}"


def build_table(transmission: Transmission, shift: str, grid: Grid | None = None, allow_large: bool = False,
                progress=None) -> DragTable:
    """Tabulate the drag at the target synchroniser of ``shift`` (``"4-3"``: from 4th to 3rd).

    Temperature nodes start every ``grid.initial_temperature_step_c`` (and at the fluid table's
    temperatures) and are bisected until the midpoint error of every cell is within
    :data:`TEMPERATURE_SHARE` of the bound; each node's slip grids (and a sleeve-dependent
    element's sleeve nodes) are refined to :data:`SLIP_SHARE` of it.

    The work is bounded: the table's size is estimated first (:func:`estimate_table`) and a grid
    asking for more than :data:`MAX_TABLE_PAIRS` pairs (:data:`HARD_TABLE_PAIRS` with
    ``allow_large``) is refused (:class:`GridTooLarge`, the estimate in its message) before any
    tabulating; the build stops the same way if the table grows past twice that limit, and when a
    temperature cell stops converging (the bound cannot be met: :data:`STALL_RATIO`).
    ``progress``, a function of one line of text, hears the estimate and then every
    :data:`PROGRESS_INTERVAL_S` seconds how far the build is.
    """
    grid = grid or Grid()
    engaged, target = transmission.shift_pair(shift)
    box = input_box(transmission, target, engaged, grid)
    estimate = estimate_table(transmission, shift, grid)
    limit = HARD_TABLE_PAIRS if allow_large else MAX_TABLE_PAIRS
    if estimate.pairs > limit:
        raise GridTooLarge([("", _too_large(estimate, limit, allow_large))])
    say = progress or (lambda line: None)
    say(f"tabulating {estimate.text()} (estimate)")
    started = reported = time.monotonic()
    elements = _Elements(transmission, target, engaged, box, grid)
    elements.budget = 2 * limit
    nodes = _initial_nodes(transmission, box, grid)
    settled, parent = set(), {}

    def report(force=False):
        nonlocal reported
        now = time.monotonic()
        if force or now - reported >= PROGRESS_INTERVAL_S:
            say(f"{len(elements._nodes):,} temperature nodes, {elements.pairs:,} (slip, torque) pairs, "
                f"{now - started:.0f} s (estimated {_round(estimate.pairs):,} pairs)")
            reported = now

    try:
        while True:
            todo = [(a, b) for a, b in zip(nodes, nodes[1:]) if (a, b) not in settled]
            if not todo:
                break
            for a, b in todo:
                error, bound = elements.midpoint_error_nm(a, b)
                report()
                if error <= TEMPERATURE_SHARE * bound:
                    settled.add((a, b))
                    continue
                if (a, b) in parent and error > STALL_RATIO * parent[(a, b)]:
                    raise GridTooLarge([("", _stalled(elements, a, b, error, bound, parent[(a, b)]))])
                if len(nodes) >= _MAX_TEMPERATURE_NODES:
                    raise GridTooLarge([("", f"the table's error at {a:g}–{b:g} °C is {error:.3g} N m, above the "
                                             f"bound {bound:.3g} N m, at {_MAX_TEMPERATURE_NODES} temperature nodes (the "
                                             "most a table holds); raise tolerance_fraction or tolerance_floor_nm, or "
                                             "narrow temperature_c")])
                middle = 0.5 * (a + b)
                nodes.append(middle)
                parent[(a, middle)] = parent[(middle, b)] = error
            nodes = sorted(nodes)
    except _Unreachable as why:
        raise GridTooLarge([("", _unreachable(grid, why))]) from None
    except _OverBudget:
        raise GridTooLarge([("", f"the table passed {elements.budget:,} (slip, torque) pairs at "
                                 f"{len(elements._nodes):,} temperature nodes, though it was estimated at "
                                 f"{_round(estimate.pairs):,}; {_shrink(allow_large)}")]) from None
    per_node = [elements.node(t) for t in nodes]
    report(force=True)
    n_elements = len(elements.names)
    return DragTable(
        shift=f"{engaged}-{target}", transmission_name=transmission.name, target_gear=target, engaged_gear=engaged,
        box=box, grid=grid, valid_temperature_c=tuple(float(v) for v in transmission.fluid_model.fitted_range_c),
        temperatures_c=np.array(nodes),
        names=elements.names, components=elements.components,
        speed_ratio=elements.speed_ratio, sleeve_ratio=elements.sleeve_ratio,
        on_target_idler=elements.on_target_idler, is_target_cone=elements.is_target_cone,
        nodes=[[p[1][e] for p in per_node] for e in range(n_elements)],
        valid_slip=[[p[2][e] for p in per_node] for e in range(n_elements)],
        mesh_loss_per_torque=elements.mesh_loss_per_torque,
        reflected_inertia_kgm2=float(elements.reference.inertia),
        anchors_target_speed_rpm=elements.anchors[0], anchors_sleeve_speed_rpm=elements.anchors[1],
    )


__all__ = ["Grid", "GridError", "GridTooLarge", "DragTable", "ElementNode", "TableEstimate", "build_table", "estimate_table",
           "table_header", "peak_drag_nm", "element_validity", "element_table_torque"]
