"""Argument checks shared by every public physics function.

Each check raises one ``ValueError`` whose text names the argument, the offending value and
what is allowed, so that the CLI can print it as one line.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from dctsync._config import echo


def _describe(value) -> str:
    array = np.asarray(value)
    if array.ndim == 0:
        return repr(float(array)) if np.issubdtype(array.dtype, np.number) else echo(value)
    return f"array with {array.size} values"


def as_float_array(name: str, value, allowed: str = "a finite number") -> np.ndarray:
    """Return ``value`` as a float64 array, refusing non-numbers, booleans and NaN; ``allowed`` ends the
    refusal ("a finite number between 0 and 1")."""
    # a text that reads as a number is not one (the command line says the same of what it cannot parse),
    # and True is not 1 N or one cone (the files refuse it too)
    if isinstance(value, (str, bytes)):
        rest = allowed.removeprefix("a finite number").strip()
        raise ValueError(f"{name} = {echo(value)}: must be a number{' ' + rest if rest else ''}")
    if isinstance(value, (bool, np.bool_)) or getattr(value, "dtype", None) == np.bool_:
        raise ValueError(f"{name} = {echo(value)}: must be {allowed}, not True or False")
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {echo(value)}: must be {allowed} (or an array of such numbers)") from None
    if np.isnan(array).any():
        raise ValueError(f"{name} = {_describe(value)}: contains NaN; must be {allowed}")
    return array


def one_number(name: str, value, allowed: str = "a finite number") -> float:
    """A single finite number (not an array, a text or a boolean) as a float."""
    array = finite(name, value, allowed)
    if array.ndim:
        raise ValueError(f"{name} = {_describe(value)}: must be one number ({allowed}), not an array")
    return float(array)


def one_number_in_range(name: str, value, low: float, high: float, unit: str) -> float:
    """A single finite number inside the closed interval [low, high] [``unit``], as a float."""
    number = one_number(name, value, f"a finite number between {low:g} and {high:g} {unit}")
    if not low <= number <= high:
        raise ValueError(f"{name} = {number:g}: must be between {low:g} and {high:g} {unit}")
    return number


def whole_number(name: str, value, allowed: str) -> int:
    """A single whole number (``3``, ``3.0``, ``numpy.int64(3)``; not ``3.5``, ``True`` or ``"3"``) as an int."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value) or float(value) != int(value):
        raise ValueError(f"{name} = {echo(value)}: must be a whole number: {allowed}")
    return int(value)


def flag(name: str, value) -> bool:
    """``True`` or ``False`` (a numpy boolean too); 0, 1, "yes" or None are refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} = {echo(value)}: must be True or False")
    return bool(value)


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
    """Return a Python float when every input was a scalar, else the array.

    The inputs are checked finite; a result that is not (a torque of 1e308 rad/s) overflowed, and is
    refused naming the largest input instead of returning ``inf`` or NaN.
    """
    if not np.isfinite(result).all():
        _refuse_overflow(inputs, sys._getframe(1))
    if all(np.ndim(item) == 0 for item in inputs):
        return float(result)
    return result


def no_overflow(result, *inputs, overflowed=None):
    """``result`` as it is, refused like :func:`scalar_or_array` refuses it when it overflowed (where
    ``overflowed`` is true, when a result may be NaN by design; else wherever it is not finite)."""
    if (~np.isfinite(result) if overflowed is None else np.asarray(overflowed)).any():
        _refuse_overflow(inputs, sys._getframe(1))
    return result


def _refuse_overflow(inputs, caller) -> None:
    """Name the input of largest magnitude, by its parameter name in the calling public function."""
    magnitudes = [float(np.max(np.abs(np.asarray(item, dtype=float)))) if np.size(item) else 0.0 for item in inputs]
    culprit = inputs[int(np.argmax(magnitudes))]
    code = caller.f_code
    names = [name for name in code.co_varnames[:code.co_argcount] if caller.f_locals.get(name) is culprit]
    name = names[0] if names else "an argument"
    raise ValueError(f"{name} = {_describe(culprit)}: too large for {code.co_name}, whose result overflows float64 with it "
                     "(give a physical value)")
