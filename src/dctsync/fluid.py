"""Automatic transmission fluid (ATF) properties against temperature.

The paper's Table 1 (printed as "Table 4", data of Kemp & Linden) gives density, viscosity and
surface tension at 0, 40 and 60 °C. Between and beyond those points:

* dynamic viscosity follows a Vogel (Vogel–Fulcher–Tammann) law ``ln mu = A + B / (T - C)``,
  the physically shaped fit for mineral and synthetic oils, through the tabulated points;
* density and surface tension are straight lines (least squares), as the paper did for surface
  tension;
* kinematic viscosity is ``mu / rho``, so the two viscosities can never disagree.

A table may carry more than three rows (for example a measured low-temperature viscosity): the
Vogel law is then the least-squares fit of ln mu over all of them (exact through three). The fit is
*valid* over the tabulated temperatures (:attr:`Fluid.fitted_range_c`; 0-60 °C for the paper's
table) and merely *usable* over ``valid_range_c``: outside the fitted range every property is an
extrapolation, which :mod:`dctsync.validity` reports.

The printed table's units are wrong ("N.s/m" for Pa s, "m/s²" for m²/s); the values themselves
satisfy nu = mu / rho within rounding.

References
----------
.. [1] Walker & Zhang, "Simulation of drag affecting synchronisers in a dual clutch transmission",
   Table 1.
.. [2] H. Vogel, "Das Temperaturabhängigkeitsgesetz der Viskosität von Flüssigkeiten",
   Physikalische Zeitschrift 22 (1921) 645–646.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from dctsync import _validation as check
from dctsync._config import NAME_CHARS

#: The paper's Table 1 (Kemp & Linden ATF): temperature [°C], density [kg/m³],
#: dynamic viscosity [Pa s], surface tension [N/m].
PAPER_TABLE_1 = {
    "temperature_c": (0.0, 40.0, 60.0),
    "density_kg_m3": (881.2, 853.4, 839.4),
    "dynamic_viscosity_pa_s": (0.239, 0.029, 0.015),
    "surface_tension_n_m": (0.036, 0.033, 0.032),
}

#: Validity range of the reference fit [°C]: cold start to the hottest sump temperature.
REFERENCE_RANGE_C = (-40.0, 150.0)

_KELVIN = 273.15


@dataclass(frozen=True)
class FluidProperties:
    """Fluid properties at one or more temperatures (floats, or arrays of the input's shape)."""

    temperature_c: float | np.ndarray
    density: float | np.ndarray  # [kg/m³]
    dynamic_viscosity: float | np.ndarray  # [Pa s]
    kinematic_viscosity: float | np.ndarray  # [m²/s]
    surface_tension: float | np.ndarray  # [N/m]
    #: Outside the table's tabulated temperatures (:attr:`Fluid.fitted_range_c`): the fits extrapolate.
    extrapolated: bool | np.ndarray = False


def vogel_viscosity(temperature_c, a, b, c_kelvin):
    """Vogel viscosity law, ``mu = exp(a + b / (T - c))``.

    Parameters
    ----------
    temperature_c : array_like
        Temperature [°C].
    a : float
        Natural log of the high-temperature limit of viscosity [ln(Pa s)].
    b : float
        Vogel activation temperature [K].
    c_kelvin : float
        Vogel temperature, where the law diverges [K]; must lie below the validity range.

    Returns
    -------
    numpy.ndarray
        Dynamic viscosity [Pa s].
    """
    a, b, c_kelvin = (check.one_number(name, value) for name, value in (("a", a), ("b", b), ("c_kelvin", c_kelvin)))
    temperature_k = check.finite("temperature_c", temperature_c) + _KELVIN
    if (temperature_k <= c_kelvin).any():
        raise ValueError(f"temperature_c = {check._describe(temperature_c)}: must be above the Vogel temperature "
                         f"c_kelvin = {c_kelvin:g} K ({c_kelvin - _KELVIN:g} °C), where the law diverges")
    with np.errstate(over="ignore"):
        viscosity = np.exp(_vogel_exponent(temperature_k, a, b, c_kelvin))
    if not np.isfinite(viscosity).all():
        raise ValueError(f"a = {a:g}, b = {b:g}: the viscosity overflows float64 (exp(a + b / (T - c)) above 1.8e308 Pa s); "
                         "give the constants of a real fluid")
    return viscosity


def _vogel_exponent(temperature_k, a, b, c_kelvin):
    """``a + b / (T - c)``, the logarithm of the Vogel viscosity (:func:`vogel_viscosity`) at ``temperature_k`` [K]."""
    return a + b / (temperature_k - c_kelvin)


def _horner(coefficients, x: float) -> float:
    """``numpy.polyval(coefficients, x)`` for one float ``x``, the same operations in the same order."""
    y = 0.0
    for coefficient in coefficients:
        y = y * x + coefficient
    return y


def fit_vogel(temperature_c, dynamic_viscosity):
    """Fit the Vogel law to tabulated viscosities (exact through three points).

    Parameters
    ----------
    temperature_c, dynamic_viscosity : array_like
        At least three distinct temperatures [°C] and viscosities [Pa s], viscosity falling
        with temperature.

    Returns
    -------
    tuple of float
        ``(a, b, c_kelvin)`` of :func:`vogel_viscosity`.
    """
    temperature_k = check.finite("temperature_c", temperature_c) + _KELVIN
    viscosity = check.positive("dynamic_viscosity", dynamic_viscosity)
    if temperature_k.ndim != 1 or temperature_k.size < 3 or np.unique(temperature_k).size < 3:
        raise ValueError("temperature_c: a Vogel fit needs at least three distinct temperatures")
    if viscosity.shape != temperature_k.shape:
        raise ValueError(f"dynamic_viscosity: must have one value per temperature ({temperature_k.size})")
    log_mu = np.log(viscosity)
    order = np.argsort(temperature_k)
    temperature_k, log_mu = temperature_k[order], log_mu[order]
    if np.any(np.diff(log_mu) >= 0.0):
        raise ValueError("dynamic_viscosity: must fall strictly as temperature rises (Vogel law)")

    def linear_in_a_b(c_kelvin):
        design = np.column_stack([np.ones_like(temperature_k), 1.0 / (temperature_k - c_kelvin)])
        (a, b), *_ = np.linalg.lstsq(design, log_mu, rcond=None)
        return a, b, design @ np.array([a, b]) - log_mu

    upper = temperature_k[0] - 1.0
    if temperature_k.size == 3:
        # Three points: c puts the middle point exactly on the curve. With R = (l0 - l1) / (l0 - l2),
        # (1/(t0-c) - 1/(t1-c)) / (1/(t0-c) - 1/(t2-c)) = R is linear in c once its denominators are cleared,
        # (t1 - t0)(t2 - c) = R (t2 - t0)(t1 - c): solved exactly (no root search, no scipy.optimize at start).
        t0, t1, t2 = (float(t) for t in temperature_k)
        l0, l1, l2 = (float(v) for v in log_mu)
        ratio = (l0 - l1) / (l0 - l2)
        denominator = (t1 - t0) - ratio * (t2 - t0)
        c_kelvin = ((t1 - t0) * t2 - ratio * (t2 - t0) * t1) / denominator if denominator != 0.0 else math.inf
        if not -1.0e4 <= c_kelvin <= upper:
            raise ValueError("dynamic_viscosity: these three points lie on no Vogel curve log(mu) = a + b / (T - C) "
                             "with C below the lowest temperature; give the viscosity of a real fluid")
    else:
        from scipy.optimize import least_squares

        result = least_squares(lambda c: linear_in_a_b(c[0])[2], x0=[upper - 100.0], bounds=([-1.0e4], [upper]))
        c_kelvin = float(result.x[0])
    a, b, _ = linear_in_a_b(c_kelvin)
    return float(a), float(b), float(c_kelvin)


#: Scalar temperatures whose properties a :class:`Fluid` keeps (a frozen result: shared safely).
PROPERTIES_KEPT = 4096


class Fluid:
    """A fluid described by a property table and fitted against temperature.

    Parameters
    ----------
    temperature_c, density, dynamic_viscosity, surface_tension : sequence of float
        At least three rows of the property table [°C, kg/m³, Pa s, N/m], temperatures rising.
    valid_range_c : tuple of float
        Temperatures the fit may be used at [°C]; outside it :meth:`properties` raises.
    name : str
        Label for tables and plots.
    """

    def __init__(self, temperature_c, density, dynamic_viscosity, surface_tension,
                 valid_range_c=REFERENCE_RANGE_C, name="fluid"):
        temperature_c = check.finite("temperature_c", temperature_c)
        if temperature_c.ndim != 1 or temperature_c.size < 3 or np.unique(temperature_c).size < 3:
            raise ValueError("temperature_c: a fluid table needs at least three distinct temperatures")
        falls = np.flatnonzero(np.diff(temperature_c) <= 0.0)
        if falls.size:  # the other columns are read row by row: an unsorted table pairs them wrongly more often than not
            row = int(falls[0]) + 1
            raise ValueError(f"temperature_c: must rise from row to row (the table in order of temperature); row {row + 1} "
                             f"({temperature_c[row]:g} °C) follows row {row} ({temperature_c[row - 1]:g} °C)")
        rows = temperature_c.size
        columns = {
            "density": check.positive("density", density),
            "dynamic_viscosity": check.positive("dynamic_viscosity", dynamic_viscosity),
            "surface_tension": check.positive("surface_tension", surface_tension),
        }
        for column, values in columns.items():
            if values.shape != (rows,):
                raise ValueError(f"{column}: must have one value per temperature ({rows})")
        ends = check.finite("valid_range_c", valid_range_c)
        if ends.shape != (2,):
            raise ValueError(f"valid_range_c = {check.echo(valid_range_c)}: must be two temperatures (low, high) [°C]")
        low, high = (float(v) for v in ends)
        if not low < high:
            raise ValueError(f"valid_range_c = {valid_range_c}: the low end must be below the high end")
        if not isinstance(name, str) or len(name) > NAME_CHARS:
            raise ValueError(f"name = {check.echo(name)}: must be a text of at most {NAME_CHARS} characters")
        self.name = name
        self.table = {"temperature_c": temperature_c, **columns}
        self.valid_range_c = (low, high)
        #: The tabulated temperatures' span [°C]: outside it the fit extrapolates.
        self.fitted_range_c = (float(temperature_c.min()), float(temperature_c.max()))
        self.vogel = fit_vogel(temperature_c, columns["dynamic_viscosity"])
        if self.vogel[2] - _KELVIN >= low:
            raise ValueError(
                f"valid_range_c = {valid_range_c}: the viscosity fit diverges at "
                f"{self.vogel[2] - _KELVIN:.1f} °C; the range must start above it"
            )
        #: :meth:`properties` of the scalar temperatures asked for so far (one call's model build asks several
        #: times at one temperature; a study a few thousand times at its levels).
        self._properties_at: dict[float, FluidProperties] = {}
        self.density_line = np.polyfit(temperature_c, columns["density"], 1)
        self.surface_tension_line = np.polyfit(temperature_c, columns["surface_tension"], 1)
        for label, line in (("density", self.density_line), ("surface_tension", self.surface_tension_line)):
            if min(np.polyval(line, low), np.polyval(line, high)) <= 0.0:
                raise ValueError(f"valid_range_c = {valid_range_c}: the linear {label} fit turns negative inside it")

    def __getstate__(self):
        return {**self.__dict__, "_properties_at": {}}  # the kept properties are a cache: not pickled

    def viscosity_temperature_coefficient(self, temperature_c):
        """``beta = -d ln mu / dT`` at ``temperature_c`` [1/K], from the Vogel fit (its validity range as :meth:`properties`)."""
        low, high = self.valid_range_c
        temperature = check.in_range("temperature_c", temperature_c, low, high, "°C")
        return check.scalar_or_array(vogel_temperature_coefficient(temperature, *self.vogel), temperature_c)

    def properties(self, temperature_c) -> FluidProperties:
        """Properties at ``temperature_c`` [°C] (scalar or array).

        ``extrapolated`` says where the temperature lies outside the tabulated span
        (:attr:`fitted_range_c`), :meth:`extrapolation_reason` why that matters.

        Raises
        ------
        ValueError
            If any temperature lies outside :attr:`valid_range_c`.
        """
        scalar = isinstance(temperature_c, (float, int)) and not isinstance(temperature_c, bool)
        if scalar:
            known = self._properties_at.get(float(temperature_c))
            if known is not None:
                return known
            known = self._scalar_properties(float(temperature_c))
            if known is not None:
                return known
        low, high = self.valid_range_c
        temperature = check.in_range("temperature_c", temperature_c, low, high, "°C (the fluid table's validity range)")
        density = np.polyval(self.density_line, temperature)
        viscosity = vogel_viscosity(temperature, *self.vogel)
        surface_tension = np.polyval(self.surface_tension_line, temperature)

        def shaped(values):
            return check.scalar_or_array(values, temperature_c)

        fitted_low, fitted_high = self.fitted_range_c
        outside = (temperature < fitted_low) | (temperature > fitted_high)
        properties = FluidProperties(
            temperature_c=shaped(temperature),
            density=shaped(density),
            dynamic_viscosity=shaped(viscosity),
            kinematic_viscosity=shaped(viscosity / density),
            surface_tension=shaped(surface_tension),
            extrapolated=bool(outside) if np.ndim(outside) == 0 else outside,
        )
        if scalar:
            if len(self._properties_at) >= PROPERTIES_KEPT:
                self._properties_at.clear()
            self._properties_at[float(temperature_c)] = properties
        return properties

    def _scalar_properties(self, temperature: float) -> FluidProperties | None:
        """:meth:`properties` of one float inside :attr:`valid_range_c` on Python floats (numpy's per-call cost is
        most of it there), bit for bit the array path's: the fits' arithmetic in the same order, the exponential
        numpy's. None where the array path must answer (outside the range, NaN, an overflowing fit)."""
        low, high = self.valid_range_c
        if not low <= temperature <= high:
            return None
        a, b, c_kelvin = self._vogel_floats
        viscosity = float(np.exp(_vogel_exponent(temperature + _KELVIN, a, b, c_kelvin)))
        density = _horner(self._density_floats, temperature)
        surface_tension = _horner(self._surface_tension_floats, temperature)
        kinematic = viscosity / density
        if not (math.isfinite(viscosity) and math.isfinite(density) and math.isfinite(surface_tension)
                and math.isfinite(kinematic)):
            return None
        fitted_low, fitted_high = self.fitted_range_c
        properties = FluidProperties(temperature_c=temperature, density=density, dynamic_viscosity=viscosity,
                                     kinematic_viscosity=kinematic, surface_tension=surface_tension,
                                     extrapolated=temperature < fitted_low or temperature > fitted_high)
        if len(self._properties_at) >= PROPERTIES_KEPT:
            self._properties_at.clear()
        self._properties_at[temperature] = properties
        return properties

    @functools.cached_property
    def _vogel_floats(self) -> tuple:
        return tuple(float(value) for value in self.vogel)

    @functools.cached_property
    def _density_floats(self) -> tuple:
        return tuple(float(value) for value in self.density_line)

    @functools.cached_property
    def _surface_tension_floats(self) -> tuple:
        return tuple(float(value) for value in self.surface_tension_line)

    def extrapolation_reason(self) -> str:
        """Why a property outside :attr:`fitted_range_c` is an extrapolation (the sentence results carry)."""
        low, high = self.fitted_range_c
        return (f"fluid: temperature outside the fluid table's fitted {low:g} to {high:g} °C (the Vogel, density and "
                "surface-tension fits extrapolate)")


def vogel_temperature_coefficient(temperature_c, a, b, c_kelvin):
    """``beta = -d ln mu / dT = b / (T - c)^2`` of the Vogel law (:func:`vogel_viscosity`) [1/K]."""
    temperature_k = np.asarray(temperature_c, dtype=float) + _KELVIN
    return b / (temperature_k - c_kelvin) ** 2


def reference_atf() -> Fluid:
    """The paper's ATF (Table 1), valid from −40 to 150 °C."""
    return Fluid(
        PAPER_TABLE_1["temperature_c"],
        PAPER_TABLE_1["density_kg_m3"],
        PAPER_TABLE_1["dynamic_viscosity_pa_s"],
        PAPER_TABLE_1["surface_tension_n_m"],
        valid_range_c=REFERENCE_RANGE_C,
        name="ATF (Kemp & Linden, paper Table 1)",
    )


_REFERENCE = None


def atf_properties(temperature_c, fluid: Fluid | None = None) -> FluidProperties:
    """ATF density, viscosities and surface tension at ``temperature_c`` [°C].

    Parameters
    ----------
    temperature_c : array_like
        Temperature [°C], within the fluid's validity range (−40 to 150 °C for the reference).
    fluid : Fluid, optional
        A user fluid table; the paper's ATF when omitted.

    Returns
    -------
    FluidProperties
        ``density`` [kg/m³], ``dynamic_viscosity`` [Pa s], ``kinematic_viscosity`` [m²/s],
        ``surface_tension`` [N/m].
    """
    global _REFERENCE
    if fluid is None:
        if _REFERENCE is None:
            _REFERENCE = reference_atf()
        fluid = _REFERENCE
    return fluid.properties(temperature_c)
