"""The slip rows of an FMU's drag table: each element's kinks against slip, and the bisection that refines a row.

A row starts at the element's kinks (:func:`_features`, from the models' own constants: a bearing's
smooth step and Harris's branch switch, the open clutch's film onsets and Reynolds switch
(:func:`_clutch_kinks`), the free disc's transition), the anchors and a few even points, and is
bisected (:func:`_refine`) until linear interpolation stays within its share of the error bound.
Every torque is the drag code's own kernel (:func:`dctsync.reflection._element_torque`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dctsync.drag.bearing import VISCOUS_THRESHOLD
from dctsync.drag.clutch import (
    F_SWITCH_REYNOLDS,
    PAPER_F_SWITCH_REYNOLDS,
    _clutch_effective_radius_yuan_kernel,
    _clutch_film_radius_flow_limited_kernel,
)
from dctsync.drag.variant import PAPER
from dctsync.reflection import (
    BEARING,
    CLUTCH,
    RPM,
    WINDAGE,
    _element_torque,
)

#: Most bisections of a slip row (and of an element's sleeve nodes).
_MAX_BISECTIONS = 40
#: Most sleeve nodes of an element at one temperature.
_MAX_SLEEVE_NODES = 200


@numba.njit(cache=True)
def _element_torques(kind, slips, params):
    out = np.empty(slips.shape[0])
    for i in range(slips.shape[0]):
        out[i] = _element_torque(kind, slips[i], params)
    return out


def _first_slip_where(predicate, low: float, high: float) -> float:
    """Smallest slip of [low, high] [rad/s] at which ``predicate`` holds (``high`` if it never does),
    located on a scan and refined by bisection. The clutch's film radius falls with the slip over
    the slips a DCT's open clutch reaches (the drum's pumping speed w_p grows with the slip), so
    each film state begins once."""
    scan = np.linspace(low, high, 257)
    hits = [i for i, slip in enumerate(scan) if predicate(slip)]
    if not hits:
        return high
    if hits[0] == 0:
        return low
    a, b = scan[hits[0] - 1], scan[hits[0]]
    for _ in range(60):
        middle = 0.5 * (a + b)
        a, b = (a, middle) if predicate(middle) else (middle, b)
    return a  # the last slip of the earlier state: its grid line sits just before the change


def _clutch_kinks(params: np.ndarray, low: float, high: float) -> list[float]:
    """Kinks of the open clutch's torque against slip [rad/s] at the drum speed in ``params``.

    ``corrected`` (the pack kernel's flow-limited film, each gap carrying its share of the pack
    flow): the slips where the full film stops filling the gap (r_q < r_o) and where it has
    shrunk to the inner radius (r_q = r_i), and the switch of Yuan's f (eq 12) at
    ``F_SWITCH_REYNOLDS``. ``paper`` (Yuan as printed, one gap carrying the pack flow): the slip
    where Yuan's film starts to recede and the printed switch ``PAPER_F_SWITCH_REYNOLDS``.
    """
    (inner, outer, clearance, n_interfaces, flow, density, viscosity, tension, angle, _, drum, variant,
     pumping) = params[:13]
    per_reynolds = viscosity / (density * inner * clearance)  # slip per unit Re_h at r_i
    if variant == PAPER:
        def recedes(slip):
            return _clutch_effective_radius_yuan_kernel(slip, inner, outer, clearance, flow, density, viscosity,
                                                        tension, angle, variant) < outer
        onsets = [_first_slip_where(recedes, low, high)]
        switch = PAPER_F_SWITCH_REYNOLDS * per_reynolds
    else:
        def film(slip):
            return _clutch_film_radius_flow_limited_kernel(slip, inner, outer, clearance, flow / n_interfaces,
                                                           density, viscosity, drum, pumping)
        onsets = [_first_slip_where(lambda slip: film(slip) < outer, low, high),
                  _first_slip_where(lambda slip: film(slip) <= inner, low, high)]
        switch = F_SWITCH_REYNOLDS * per_reynolds
    return onsets + [switch, -switch]


def _features(kind: int, params: np.ndarray, low: float, high: float) -> np.ndarray:
    """Kinks of an element's torque against slip [rad/s], from the models' own constants.

    The count depends only on the kind (and the variant), never on temperature, drum speed or
    slip range, so the features of neighbouring nodes pair up one to one (sorted, clipped into
    [low, high]; a kink outside the range sits at its end):

    * bearing: the ends of the smooth step, Harris's branch switch ``nu n = VISCOUS_THRESHOLD``;
    * clutch: :func:`_clutch_kinks`;
    * windage: the free disc's transition ``Re = critical Reynolds``.
    """
    kinks = [0.0]
    if kind == BEARING:
        kinks += [sign * m for m in (params[5], VISCOUS_THRESHOLD / params[0] * RPM) for sign in (1.0, -1.0)]
    elif kind == WINDAGE:
        m = params[4] * params[2] / params[0] ** 2
        kinks += [m, -m]
    elif kind == CLUTCH:
        kinks += _clutch_kinks(params, low, high)
    return np.sort(np.clip(np.array([low, high] + kinks, dtype=float), low, high))


class _OverBudget(Exception):
    """A slip row grew past the pairs the table has left (:attr:`_Elements.budget`)."""


def _refine(kind, params, nodes, tolerance, max_points=math.inf):
    """Bisect the intervals of ``nodes`` until linear interpolation is within ``tolerance``
    (:class:`_OverBudget` once the row holds more than ``max_points``)."""
    x = np.unique(np.asarray(nodes, dtype=float))
    y = _element_torques(kind, x, params)
    for _ in range(_MAX_BISECTIONS):
        if x.size > max_points:
            raise _OverBudget
        left, width = x[:-1], np.diff(x)
        probes = left[:, None] + width[:, None] * np.array([0.25, 0.5, 0.75])
        exact = _element_torques(kind, probes.ravel(), params).reshape(probes.shape)
        linear = y[:-1, None] + (y[1:] - y[:-1])[:, None] * np.array([0.25, 0.5, 0.75])
        coarse = np.abs(exact - linear).max(axis=1) > tolerance
        if not coarse.any():
            break
        x = np.concatenate([x, probes[coarse, 1]])
        y = np.concatenate([y, exact[coarse, 1]])
        order = np.argsort(x, kind="stable")
        x, y = x[order], y[order]
    return x, y


def _check_slips(features_a, slips_a, features_b, slips_b, features_mid):
    """Slips at which to compare a blend with the drag code: both nodes' grids carried to the
    blended features, and the midpoints between them."""
    x = np.unique(np.concatenate([np.interp(slips_a, features_a, features_mid),
                                  np.interp(slips_b, features_b, features_mid)]))
    return np.unique(np.concatenate([x, 0.5 * (x[1:] + x[:-1])]))
