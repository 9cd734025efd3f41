"""The free-wheeling speed: where the drags on the target side balance before the sleeve moves (spec §2).

:func:`stable_free_wheel` (compiled) scans from zero clutch slip and refines by Brent's method
(:func:`free_wheel_root`); :func:`solve_free_wheel` does it for a built model and :func:`free_wheel_speed`
for a transmission. :class:`NoEquilibriumError` when nothing balances.
"""

from __future__ import annotations

import numba
import numpy as np

from dctsync import _validation as check
from dctsync._deprecation import warn_renamed
from dctsync.drag_model import (
    RPM,
    SLEEVE_SPEED_RANGE_RPM,
    ShiftDragModel,
    _build_drag_model,
    build_drag_model,
    check_sleeve_speed_rpm,
)
from dctsync.drag_table import (
    net_drag_call,
)
from dctsync._errors import NoEquilibriumError  # noqa: F401  (raised here; re-exported)
from dctsync.transmission import Transmission


@numba.njit(cache=True)
def free_wheel_root(lo, hi, kind, dk, dc, params, on_idler, target_cone, scratch):
    """Brent's method on the net drag (cone films on, no cone torque) over ``[lo, hi]``.

    Returns ``(speed, residual, status)``: status 0 converged, 1 no sign change, 2 no
    convergence.
    """
    fa = net_drag_call(lo, 0.0, bool(True), np.nan, kind, dk, dc, params, on_idler, target_cone, scratch)
    fb = net_drag_call(hi, 0.0, bool(True), np.nan, kind, dk, dc, params, on_idler, target_cone, scratch)
    a, b = lo, hi
    if fa == 0.0:
        return a, 0.0, 0
    if fb == 0.0:
        return b, 0.0, 0
    if (fa > 0.0) == (fb > 0.0):
        return 0.5 * (a + b), min(abs(fa), abs(fb)), 1
    c, fc = a, fa
    d = e = b - a
    for _ in range(200):
        if (fb > 0.0) == (fc > 0.0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 4.0 * 2.2e-16 * abs(b) + 1e-15
        m = 0.5 * (c - b)
        if fb == 0.0 or abs(m) <= tol:
            return b, fb, 0
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                p = 2.0 * m * s
                q = 1.0 - s
            else:
                q = fa / fc
                r = fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e = d
                d = p / q
            else:
                d = m
                e = m
        else:
            d = m
            e = m
        a, fa = b, fb
        if abs(d) > tol:
            b += d
        else:
            b += tol if m > 0.0 else -tol
        fb = net_drag_call(b, 0.0, bool(True), np.nan, kind, dk, dc, params, on_idler, target_cone, scratch)
    return b, fb, 2


#: Cells of the scan that locates the first sign change of the net drag from the locked speed.
#: Cells of the scan from the locked speed toward the bracket end (see :func:`stable_free_wheel`).
FREE_WHEEL_SCAN_CELLS = 128


@numba.njit(cache=True)
def stable_free_wheel(locked, low, high, kind, dk, dc, params, on_idler, target_cone, scratch):
    """The stable balance reached from zero clutch slip; ``(speed, residual, status)``.

    The net drag can balance at several speeds (the open clutch's Yuan drag peaks at small slip
    and falls as the film recedes, so absolute drags can win again further away). The target side
    starts at zero clutch slip (the clutch was engaged until the shift began), so the balance it
    settles at is the first sign change met scanning from ``locked`` in the direction the net drag
    pushes, refined by Brent's method. Status as :func:`free_wheel_root`; 3 when no drag acts.
    """
    if kind.shape[0] == 0:
        return locked, 0.0, 3
    if (net_drag_call(low, 0.0, bool(True), np.nan, kind, dk, dc, params, on_idler, target_cone, scratch) == 0.0
            and net_drag_call(high, 0.0, bool(True), np.nan, kind, dk, dc, params, on_idler, target_cone, scratch) == 0.0):
        return locked, 0.0, 3
    start_drag = net_drag_call(locked, 0.0, bool(True), np.nan, kind, dk, dc, params, on_idler, target_cone, scratch)
    if start_drag == 0.0:
        return locked, 0.0, 0
    end = high if start_drag > 0.0 else low
    previous = locked
    for cell in range(1, FREE_WHEEL_SCAN_CELLS + 1):
        speed = locked + (end - locked) * cell / FREE_WHEEL_SCAN_CELLS
        drag = net_drag_call(speed, 0.0, bool(True), np.nan, kind, dk, dc, params, on_idler, target_cone, scratch)
        if (drag > 0.0) != (start_drag > 0.0):
            return free_wheel_root(min(previous, speed), max(previous, speed), kind, dk, dc, params, on_idler,
                                   target_cone, scratch)
        previous = speed
    return free_wheel_root(low, high, kind, dk, dc, params, on_idler, target_cone, scratch)


def solve_free_wheel(model: ShiftDragModel) -> float:
    """Free-wheeling speed of a built model [rad/s] (:func:`stable_free_wheel`).

    Raises
    ------
    NoEquilibriumError
        When no drag acts, the net drag never changes sign, or it changes sign only by a jump.
    """
    low, high = model.equilibrium_bracket()
    scratch = np.empty(model.kind.shape[0])
    speed, residual, status = stable_free_wheel(float(model.locked_speed), low, high, *model.arrays, scratch)
    where = f"gear {model.target_gear} with gear {model.engaged_gear} engaged at {model.temperature_c:g} °C"
    if status == 3:
        raise NoEquilibriumError("no free-wheeling speed: no drag acts on the target side, so every speed is an equilibrium")
    if status == 1:
        low_drag = net_drag_call(low, 0.0, bool(True), np.nan, *model.arrays, scratch)
        high_drag = net_drag_call(high, 0.0, bool(True), np.nan, *model.arrays, scratch)
        raise NoEquilibriumError(
            f"no free-wheeling speed for {where}: the net drag is {low_drag:.3g} N m at {low / RPM:.0f} rpm and "
            f"{high_drag:.3g} N m at {high / RPM:.0f} rpm, so it never changes sign")
    if status == 2 or abs(residual) > 1e-9:
        raise NoEquilibriumError(
            f"no free-wheeling speed for {where}: the net drag jumps across zero at {speed / RPM:.3f} rpm "
            f"(residual {residual:.3g} N m) instead of balancing, as a speed-independent (Coulomb) torque does")
    return float(speed)


def free_wheel_speed_rpm(transmission: Transmission, target_gear: int, engaged_gear: int, *,
                         output_speed_rpm: float = 1500.0, temperature_c: float = 40.0, components=None) -> float:
    """Steady speed of the target idler before the sleeve moves [rpm] (spec §2).

    All drags on the target side, including the viscous shear of its unloaded cones, balance:
    found by Brent's method to a residual below 1e-9 N m. Where several speeds balance, the
    stable one reached from zero clutch slip (see :func:`solve_free_wheel`).

    Parameters
    ----------
    transmission : Transmission
    target_gear, engaged_gear : int
        The gear being synchronised and the gear whose clutch is engaged (on the other input shaft).
    output_speed_rpm : float
        Speed of the target gear's output shaft, i.e. of the sleeve [rpm], 0 to 20000
        (:data:`SLEEVE_SPEED_RANGE_RPM`, the command line's ``drag --output-speed-rpm``; at rest every
        part rests and the free-wheeling speed is 0).
    temperature_c : float
        Oil temperature [°C].
    components : iterable of str, optional
        Restrict to these components of :data:`dctsync.reflection.COMPONENTS`.

    Returns
    -------
    float
        The free-wheeling speed of the target idler [rpm], as ``drag_at_synchroniser``'s
        ``target_speed_rpm`` takes it.

    Raises
    ------
    NoEquilibriumError
        When no speed balances the drags (none act, or they change sign only by a jump).
    """
    output_speed = check_sleeve_speed_rpm(output_speed_rpm) * RPM
    temperature_c = transmission.check_temperature(temperature_c, one=True)
    model = _build_drag_model(transmission, target_gear, engaged_gear, output_speed, temperature_c, components)
    return solve_free_wheel(model) / RPM


def free_wheel_speed(transmission: Transmission, target_gear: int, engaged_gear: int, output_speed: float,
                     temperature_c: float, *, components=None) -> float:
    """Deprecated (removed in 0.3.0): the free-wheeling speed in rad/s from a sleeve speed in rad/s.

    Use :func:`free_wheel_speed_rpm`, which takes and returns rpm like every other public speed (a
    rad/s result passed on as ``target_speed_rpm`` was 9.5x off without an error).
    """
    warn_renamed("free_wheel_speed(..., output_speed [rad/s]) -> rad/s",
                 "free_wheel_speed_rpm(..., output_speed_rpm=, temperature_c=) -> rpm")
    low, high = SLEEVE_SPEED_RANGE_RPM
    speed = check.one_number("output_speed", output_speed, f"a finite number between {low * RPM:.6g} and {high * RPM:.6g} "
                                                           f"rad/s ({low:g} to {high:g} rpm)")
    if not low * RPM <= speed <= high * RPM:
        raise ValueError(f"output_speed = {speed:g}: must be between {low * RPM:.6g} and {high * RPM:.6g} rad/s "
                         f"({low:g} to {high:g} rpm)")
    model = build_drag_model(transmission, target_gear, engaged_gear, speed, temperature_c, components)
    return solve_free_wheel(model)
