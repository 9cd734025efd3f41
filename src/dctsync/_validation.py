"""Argument checks shared by every public physics function.

Each check raises one ``ValueError`` whose text names the argument, the offending value and
what is allowed, so that the CLI can print it as one line.
"""

from __future__ import annotations

import math

import numpy as np

from dctsync._config import echo


def _describe(value) -> str:
    array = np.asarray(value)
    if array.ndim == 0:
        return repr(float(array)) if np.issubdtype(array.dtype, np.number) else echo(value)
    return f"array with {array.size} values"


def as_float_array(name: str, value, allowed: str = "a finite number") -> np.ndarray:
    """Return ``value`` as a float64 array, refusing non-numbers and NaN; ``allowed`` ends the refusal
    ("a finite number between 0 and 1")."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {echo(value)}: must be {allowed} (or an array of such numbers)") from None
    if np.isnan(array).any():
        raise ValueError(f"{name} = {_describe(value)}: contains NaN; must be {allowed}")
    return array


def finite(name: str, value, allowed: str = "a finite number") -> np.ndarray:
    """Any finite number (speeds, torques: either sign)."""
    # A Python float, the common case, is checked without the array machinery; a refusal takes the
    # array path below, so its message is the same either way (here and in the checks that follow).
    if type(value) is float and math.isfinite(value):
        return np.asarray(value)
    array = as_float_array(name, value, allowed)
    if not np.isfinite(array).all():
        raise ValueError(f"{name} = {_describe(value)}: must be {allowed}")
    return array


def positive(name: str, value) -> np.ndarray:
    """Strictly positive and finite (radii, clearances, viscosities, densities)."""
    if type(value) is float and math.isfinite(value) and value > 0.0:
        return np.asarray(value)
    array = finite(name, value)
    if (array <= 0.0).any():
        raise ValueError(f"{name} = {_describe(value)}: must be greater than 0")
    return array


def non_negative(name: str, value) -> np.ndarray:
    """Zero or positive and finite (loads, flow rates, friction coefficients)."""
    if type(value) is float and math.isfinite(value) and value >= 0.0:
        return np.asarray(value)
    array = finite(name, value)
    if (array < 0.0).any():
        raise ValueError(f"{name} = {_describe(value)}: must be greater than or equal to 0")
    return array


def in_range(name: str, value, low: float, high: float, unit: str = "") -> np.ndarray:
    """Inside the closed interval [low, high]."""
    if type(value) is float and math.isfinite(value) and low <= value <= high:
        return np.asarray(value)
    suffix = f" {unit}" if unit else ""
    array = finite(name, value, f"a finite number between {low:g} and {high:g}{suffix}")
    if ((array < low) | (array > high)).any():
        raise ValueError(
            f"{name} = {_describe(value)}: must be between {low:g} and {high:g}{suffix}"
        )
    return array


def greater_than(name: str, value, other_name: str, other) -> None:
    """``value`` strictly above ``other`` (an outer radius above its inner radius)."""
    if (np.asarray(value) <= np.asarray(other)).any():
        raise ValueError(
            f"{name} = {_describe(value)}: must be greater than {other_name} = {_describe(other)}"
        )


def open_interval(name: str, value, low: float, high: float, unit: str = "") -> np.ndarray:
    """Strictly inside ``(low, high)`` (a pressure angle in (0, pi/2))."""
    if type(value) is float and math.isfinite(value) and low < value < high:
        return np.asarray(value)
    suffix = f" {unit}" if unit else ""
    array = finite(name, value, f"a finite number strictly between {low:g} and {high:g}{suffix}")
    if ((array <= low) | (array >= high)).any():
        raise ValueError(
            f"{name} = {_describe(value)}: must be strictly between {low:g} and {high:g}{suffix}"
        )
    return array


def at_least(name: str, value, low: float, why: str = "") -> np.ndarray:
    """``value >= low`` and finite (a gear ratio u = z2/z1 >= 1)."""
    if type(value) is float and math.isfinite(value) and value >= low:
        return np.asarray(value)
    array = finite(name, value)
    if (array < low).any():
        reason = f" ({why})" if why else ""
        raise ValueError(
            f"{name} = {_describe(value)}: must be greater than or equal to {low:g}{reason}"
        )
    return array


def above(name: str, value, low: float, why: str = "") -> np.ndarray:
    """``value > low`` and finite (an addendum modification above -1)."""
    if type(value) is float and math.isfinite(value) and value > low:
        return np.asarray(value)
    array = finite(name, value)
    if (array <= low).any():
        reason = f" ({why})" if why else ""
        raise ValueError(f"{name} = {_describe(value)}: must be greater than {low:g}{reason}")
    return array


def count(name: str, value) -> np.ndarray:
    """A whole number of at least 1 (number of friction interfaces)."""
    array = positive(name, value)
    if (array != np.round(array)).any() or (array < 1.0).any():
        raise ValueError(f"{name} = {_describe(value)}: must be a whole number of at least 1")
    return array


def scalar_or_array(result: np.ndarray, *inputs):
    """Return a Python float when every input was a scalar, else the array."""
    if all(np.ndim(item) == 0 for item in inputs):
        return float(result)
    return result
