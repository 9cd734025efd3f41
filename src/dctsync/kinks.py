"""Where the net drag of a folded drag table has a kink: the speeds an integrator or a surrogate panel must
not step across blindly (the open clutch's regime changes, the bearings' ramps, the windage's transition).

:func:`drag_kinks` lists them between two speeds, from the closed forms of each term
(:func:`closed_form_kinks`) and a scan of the clutch's regime (``_clutch_kinks``). The table layout is
:mod:`dctsync.drag_table`'s.
"""

from __future__ import annotations

import numba
import numpy as np

from dctsync.drag.clutch_pack import (
    _clutch_pack_regime,
)
from dctsync.drag_table import (
    _CODE,
    _COEFFICIENTS,
    _DC,
    _DK,
    BEARING_TERM,
    CLUTCH_TERM,
    WINDAGE_TERM,
)

#: Cells of the scan of the target speed that finds the clutch's film-edge kinks (:func:`drag_kinks`).
KINK_SCAN_CELLS = 512


@numba.njit(cache=True)
def _clutch_regime_at(omega, table, r):
    a = _COEFFICIENTS
    return _clutch_pack_regime(table[r, _DK] * omega + table[r, _DC], table[r, a], table[r, a + 1], table[r, a + 2],
                               table[r, a + 3], table[r, a + 4], table[r, a + 5], table[r, a + 6], table[r, a + 7],
                               table[r, a + 8], table[r, a + 9], table[r, a + 10], table[r, a + 11], table[r, a + 12],
                               table[r, a + 13], table[r, a + 14], table[r, a + 15], table[r, a + 16])


@numba.njit(cache=True)
def _clutch_kinks(table, r, low, high, out):
    """Target speeds in ``[low, high]`` where the clutch term ``r`` changes branch; fills ``out``, returns the count."""
    count = 0
    previous = low
    regime = _clutch_regime_at(low, table, r)
    for cell in range(1, KINK_SCAN_CELLS + 1):
        speed = low + (high - low) * cell / KINK_SCAN_CELLS
        now = _clutch_regime_at(speed, table, r)
        if now != regime and count < out.shape[0]:
            lo, hi = previous, speed
            for _ in range(100):  # bisection to the last bit
                mid = 0.5 * (lo + hi)
                if mid <= lo or mid >= hi:
                    break
                if _clutch_regime_at(mid, table, r) == regime:
                    lo = mid
                else:
                    hi = mid
            out[count] = hi
            count += 1
        regime = now
        previous = speed
    return count


@numba.njit(cache=True)
def _add_kink(speed, low, high, out, count):
    """Append ``speed`` [rad/s] to ``out`` if it lies in ``[low, high]``; returns the new count."""
    if low <= speed <= high:
        out[count] = speed
        count += 1
    return count


#: Most kinks :func:`closed_form_kinks` lists per term (a bearing's zero slip, ± Harris threshold, ± ramp edge).
KINKS_PER_TERM = 5


@numba.njit(cache=True)
def closed_form_kinks(table, n_elements, low, high, out):
    """The kinks of the net drag that the folded terms give in closed form, in ``[low, high]`` [rad/s].

    Target speeds where a term's slope jumps, from its speed ratio and offset alone (no search):
    every bearing, windage and clutch term's zero slip (a Coulomb part, a |slip|), a bearing term's
    Harris threshold and ramp edge (:data:`BEARING_RAMP_SPEED`) and a windage term's
    laminar-turbulent transition, each on both sides of zero slip, and the target speed 0 (the
    mesh loss's sign). The clutch's branch changes need a scan (:func:`drag_kinks`). Unsorted, with
    repeats; ``out`` must hold ``1 + KINKS_PER_TERM`` times the table's term rows. Returns the count.
    """
    if out.shape[0] < 1 + KINKS_PER_TERM * (table.shape[0] - n_elements):
        raise ValueError("closed_form_kinks: out holds fewer than 1 + KINKS_PER_TERM per term row")
    count = _add_kink(0.0, low, high, out, int(0))  # int(): not a literal
    a = _COEFFICIENTS
    for r in range(n_elements, table.shape[0]):
        code, k, c = table[r, _CODE], table[r, _DK], table[r, _DC]
        if k == 0.0 or not (code == BEARING_TERM or code == WINDAGE_TERM or code == CLUTCH_TERM):
            continue
        count = _add_kink(-c / k, low, high, out, count)
        for sign in (1.0, -1.0):
            if code == BEARING_TERM:
                count = _add_kink((sign * table[r, a + 3] - c) / k, low, high, out, count)
                count = _add_kink((sign * table[r, a + 4] - c) / k, low, high, out, count)
            elif code == WINDAGE_TERM:
                count = _add_kink((sign * table[r, a] - c) / k, low, high, out, count)
    return count


def drag_kinks(table: np.ndarray, n_elements: int, low: float, high: float) -> np.ndarray:
    """Sorted target speeds in ``[low, high]`` [rad/s] where the net drag's slope jumps.

    From the folded terms of a drag table: the kinks in closed form (:func:`closed_form_kinks`:
    every element's zero slip, the bearings' ramp edge and Harris threshold, the windage's
    laminar-turbulent transition, the target speed 0 for the mesh's sign) and the clutch's branch
    changes (film edge at r_o or r_i, switch of eq 12), found by a scan of :data:`KINK_SCAN_CELLS`
    cells refined by bisection (a branch that holds within less than one cell can be missed). The
    mesh loss has a kink where the torque through the mesh changes sign, which depends on the cone
    torque, so it is not listed.
    """
    low, high = float(low), float(high)
    out = np.empty(1 + KINKS_PER_TERM * (table.shape[0] - n_elements))
    speeds = [out[:closed_form_kinks(table, n_elements, low, high, out)]]
    for r in range(n_elements, table.shape[0]):
        if table[r, _CODE] == CLUTCH_TERM:
            found = np.empty(16)
            speeds.append(found[:_clutch_kinks(table, r, low, high, found)])
    found = np.unique(np.concatenate(speeds))
    return found[(found >= low) & (found <= high)]  # a scan's last cell may end an ulp past high
