"""The size of an FMU's drag table, estimated before anything is tabulated.

:func:`estimate_elements` counts, on coarse lattices of the drag code (about a second), the (slip,
torque) pairs, temperature nodes and sleeve nodes the refinement of :func:`dctsync.fmu.table.build_table`
would place, by the equidistribution sum of linear interpolation (:func:`_points_needed`) with
overheads measured on the reference transmission; :class:`TableEstimate` states it, with the C
header and the memory it would take. :func:`dctsync.fmu.table.estimate_table` is the entry point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dctsync.fmu.grid import (
    _MAX_TEMPERATURE_NODES,
    SLIP_SHARE,
    TEMPERATURE_SHARE,
    _initial_nodes,
    error_bound_nm,
    peak_drag_nm,
)
from dctsync.fmu.refinement import _MAX_SLEEVE_NODES, _element_torques, _features
from dctsync.reflection import ANNULUS, CONE_FILM, build_drag_model

#: Bytes of the generated C header per pair (26 MB for 591,771), and of memory while the table is built
#: and its header written (measured: 297 for 239,898 pairs; the C compiler's own memory not counted).
HEADER_BYTES_PER_PAIR = 44
MEMORY_BYTES_PER_PAIR = 300
#: The estimate's lattices: points along a slip range, sleeve speeds, temperatures, and fractions of
#: a slip range (where an element is followed across sleeve speeds and temperatures).
_ESTIMATE_SLIPS, _ESTIMATE_SLEEVES, _ESTIMATE_TEMPERATURES, _ESTIMATE_FRACTIONS = 2049, 65, 17, 129
#: Bisection places more points than the equidistributed ideal the estimate counts: factors measured
#: on the reference transmission's tables (slip rows; sleeve nodes, where the blend must also absorb
#: each row's own slip error; temperature nodes). With them the estimate over the built table was
#: 0.97 for the default grid, 0.77 for 40-100 °C and 1.54 for the tests' coarse grid; tables of a few
#: thousand pairs are overestimated up to 4 times (docs/fmu.md).
_SLIP_OVERHEAD, _SLEEVE_OVERHEAD, _TEMPERATURE_OVERHEAD = 1.0, 3.5, 1.3


@dataclass
class TableEstimate:
    """What a grid asks for, estimated before anything is tabulated (:func:`dctsync.fmu.table.estimate_table`)."""

    pairs: int
    temperature_nodes: int
    #: The most sleeve nodes an element needs at one temperature (1: no element depends on the drum).
    sleeve_nodes: int

    @property
    def header_bytes(self) -> int:
        return self.pairs * HEADER_BYTES_PER_PAIR

    @property
    def memory_bytes(self) -> int:
        return self.pairs * MEMORY_BYTES_PER_PAIR

    def text(self) -> str:
        """``about 1,200,000 (slip, torque) pairs at about 80 temperature nodes (a 53 MB C header, 0.5 GB of memory)``."""
        return (f"about {_round(self.pairs):,} (slip, torque) pairs at about {self.temperature_nodes:,} temperature nodes "
                f"(a {_size(self.header_bytes)} C header, {_size(self.memory_bytes)} of memory to build it)")


def _round(count: float) -> int:
    """``count`` to two significant digits (an estimate claims no more)."""
    if count < 100:
        return int(round(count))
    scale = 10 ** (int(math.log10(count)) - 1)
    return int(round(count / scale) * scale)


def _size(count: float) -> str:
    return f"{count / 1e9:.1f} GB" if count >= 1e9 else f"{max(count / 1e6, 0.1):.1f} MB" if count < 1e8 else f"{count / 1e6:.0f} MB"


def _points_needed(values: np.ndarray, tolerance: float) -> float:
    """Interpolation points a linear table of ``values`` (a smooth function on an even lattice) needs to
    stay within ``tolerance``: the equidistribution sum of sqrt(|f''| h² / 8 tol), one term per lattice
    point (the error of linear interpolation over a step h is h² |f''| / 8)."""
    second = np.abs(values[:-2] - 2.0 * values[1:-1] + values[2:])
    return float(np.sqrt(second / (8.0 * tolerance)).sum())


def estimate_elements(elements) -> TableEstimate:
    """The size of the table the build would make of ``elements`` (the element table of one shift,
    :class:`dctsync.fmu.table._Elements`, in its box and grid).

    At :data:`_ESTIMATE_TEMPERATURES` temperatures of the box it counts, per element, the points a
    slip row needs for its share of the bound (:func:`_points_needed` on each element's torque
    against slip) and, for an element that depends on the drum, the sleeve nodes; the temperature
    nodes come from the same sum over the elements' torques against temperature (at fixed fractions
    of their slip ranges), starting from the initial nodes. Each count is capped as the build caps it.
    """
    transmission, target, engaged = elements.transmission, elements.target, elements.engaged
    box, grid = elements.box, elements.grid
    low_c, high_c = box.temperature_c
    initial = len(_initial_nodes(transmission, box, grid))
    fractions = np.linspace(0.0, 1.0, _ESTIMATE_FRACTIONS)
    sleeves = np.linspace(*elements.sleeve_range, _ESTIMATE_SLEEVES)
    temperatures = np.linspace(low_c, high_c, _ESTIMATE_TEMPERATURES)
    per_node, bounds, curves, most_sleeve_nodes = [], [], [], 1

    def row(e, params, sleeve):
        """(slip lattice values, start points) of element e's row at a sleeve speed (None: its whole range)."""
        kind, dk, dc = elements.kind[e], elements.speed_ratio[e], elements.sleeve_ratio[e]
        if sleeve is None:
            low, high = elements.slip_range[e]
            anchors = grid.anchors ** 2
        else:
            low, high = np.sort(dk * elements.target_range + dc * sleeve)
            params = elements.params_at(params, e, float(sleeve))
            anchors = grid.anchors
        kinks = _features(kind, params, float(low), float(high)).size
        start = kinks + anchors + (0 if kind in (ANNULUS, CONE_FILM) else 9)
        return _element_torques(kind, np.linspace(low, high, _ESTIMATE_SLIPS), params), start, (low, high), params

    for temperature in temperatures:
        model = build_drag_model(transmission, target, engaged, 1.0, float(temperature))
        params = model.params[elements.rows]
        bound = float(error_bound_nm(grid, peak_drag_nm(transmission, target, engaged, float(temperature), box)))
        tolerance = SLIP_SHARE * bound / elements.weight_sum
        pairs, at_fractions = 0.0, []
        for e in range(len(elements.names)):
            kind = elements.kind[e]
            if not elements._depends_on_sleeve(e, params[e]):
                values, start, (low, high), _ = row(e, params[e], None)
                pairs += start + _SLIP_OVERHEAD * _points_needed(values, tolerance)
                at_fractions.append(_element_torques(kind, low + fractions * (high - low), params[e]))
                continue
            across = []  # [sleeve, fraction]: the element followed across sleeve speeds
            for sleeve in sleeves:
                ends = np.sort(elements.speed_ratio[e] * elements.target_range + elements.sleeve_ratio[e] * sleeve)
                across.append(_element_torques(kind, ends[0] + fractions * (ends[1] - ends[0]),
                                               elements.params_at(params[e], e, float(sleeve))))
            across = np.array(across)
            needed = max(_points_needed(across[:, j], tolerance) for j in range(fractions.size))
            nodes = min(float(_MAX_SLEEVE_NODES), grid.anchors + 9 + _SLEEVE_OVERHEAD * needed)
            most_sleeve_nodes = max(most_sleeve_nodes, int(math.ceil(nodes)))
            rows = []
            for sleeve in np.linspace(*elements.sleeve_range, 5):
                values, start, _, _ = row(e, params[e], sleeve)
                rows.append(start + _SLIP_OVERHEAD * _points_needed(values, tolerance))
            pairs += nodes * float(np.mean(rows))
            at_fractions.append(across[-1])
        per_node.append(pairs)
        bounds.append(bound)
        curves.append(at_fractions)
    curves = np.array(curves)  # [temperature, element, fraction]
    second = np.abs(curves[:-2] - 2.0 * curves[1:-1] + curves[2:]).max(axis=2)  # [temperature, element]
    share = (TEMPERATURE_SHARE - SLIP_SHARE) * np.array(bounds[1:-1])
    density = np.sqrt((second * elements.weights[None, :]).sum(axis=1) / (8.0 * share))  # nodes per lattice cell
    nodes = min(float(_MAX_TEMPERATURE_NODES), initial + _TEMPERATURE_OVERHEAD * float(density.sum()))
    weights = np.concatenate([density[:1], density, density[-1:]]) + 1.0 / _ESTIMATE_TEMPERATURES
    mean_pairs = float(np.dot(per_node, weights) / weights.sum())  # where the nodes crowd
    return TableEstimate(pairs=int(math.ceil(nodes * mean_pairs)), temperature_nodes=int(math.ceil(nodes)),
                         sleeve_nodes=most_sleeve_nodes)
