"""The trace of a recorded run: one row per accepted step or quadrature point, shared by the integrators."""

from __future__ import annotations

import numba

from dctsync.engine.model import N_STATE


@numba.njit(cache=True)
def record_row(t, y, phase, times, states, phases, n_records):
    """Store the row ``(t [s], y, phase)`` if there is room; returns the new row count.

    Element by element, without an array view (numba counts a view's references).
    """
    if n_records < times.shape[0]:
        times[n_records] = t
        for i in range(N_STATE):
            states[n_records, i] = y[i]
        phases[n_records] = phase
        n_records += 1
    return n_records
