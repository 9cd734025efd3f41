"""A fractional power for the drag kernels' speed halves."""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True)
def positive_power(x, p):
    """``x ** p`` for ``x >= 0`` and ``p > 0`` as ``exp(p log x)``.

    The engine's drag is bound by these calls (about 810 drag evaluations per engagement): libm's
    ``exp`` and ``log`` together cost about two thirds of its ``pow`` (about 17 against 25 ns on the
    benchmark machine), and a cube root as much as a ``pow``. The rounding of ``p log x`` makes the
    result differ from ``pow``'s by about ``|p log x|`` ulp, i.e. 1e-15 relative for the arguments
    of the drag models (|log x| < 40).
    """
    if x == 0.0:
        return 0.0  # (no log of 0, whose divide-by-zero flag numpy would report from a ufunc)
    return math.exp(p * math.log(x))
