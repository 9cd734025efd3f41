"""Cone friction laws: the friction coefficient of a synchroniser cone at the slip, oil and pressure of the moment.

A synchroniser's ``cone_friction_law`` (docs/cone-friction.md) is one of

- ``constant``: ``cone_friction`` (dynamic) and ``cone_static_friction`` (at synchronism), the paper's Table 3;
- ``material``: the Stribeck-type law of its ``cone_material`` (parameters in ``data/cone_materials.toml``),

  ``mu(v, T, p) = [mu_d + (mu_0 - mu_d) exp(-(v / v_s)^delta)] exp(k_T (T - T_ref)) exp(-k_p (p - p_ref))``,

  with ``v`` the sliding speed at the mean cone radius [m/s], ``T`` the oil temperature [°C] and ``p`` the mean
  contact pressure on the cone flank [Pa]. The bracket is the exponential Stribeck curve of Bo & Pavelescu (1982)
  as used by Armstrong-Hélouvry, Dupont & Canudas de Wit (1994, "A survey of models, analysis tools and
  compensation methods for the control of machines with friction", Automatica 30(7), eq 4): ``mu_0`` the
  breakaway (static) value at ``v = 0``, ``mu_d`` the value the lining runs at once the oil film between the
  grooves carries part of the load (the mixed phase of Paffoni, Progri & Gras, 1997), ``v_s`` the Stribeck speed
  and ``delta`` its shape (1 to 2). ``mu_0 < mu_d`` gives the rising curve of organic and carbon linings. The
  temperature factor models the oil's viscosity: colder, thicker oil leaves more of the load to the film and
  lowers the boundary friction (ETSm, SAE 2004-01-2022: base-oil viscosity dominates a ring's initial friction);
  the pressure factor the mild fall of friction with load (``k_p = 0``: a lining whose friction is independent
  of load, as Walther et al. 2006 report for porous sintered linings). The static value is ``mu(0, T, p)``.
- ``table``: the user's table of ``mu`` over sliding speed (at one or more oil temperatures), linear between the
  points and held beyond the first and the last; the static value is ``cone_static_friction``.

The engine carries the law in a block of its parameter vector ``P`` from :data:`dctsync.engine.model.P_MU_FIRST`
(the layout is this module's: :data:`LAW` ...), and the small compiled :func:`friction_coefficient` is the
one copy of the law that both integrators, the phase-III quadrature and the batch kernel evaluate. The cone torque
of the moment is the torque built with ``cone_friction`` times ``mu / cone_friction``, which is exactly 1.0 for
the constant law (and for a flat law at ``cone_friction``), so those results stay bit-identical.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numba
import numpy as np

#: Law codes in ``P[first + LAW]``.
CONSTANT_LAW, STRIBECK_LAW, TABLE_LAW = 0, 1, 2
#: The values of ``Synchroniser.cone_friction_law``.
FRICTION_LAWS = ("constant", "material", "table")
#: Most sliding speeds and oil temperatures of a friction table (the engine keeps it in its flat ``P``).
MAX_TABLE_SPEEDS = 12
MAX_TABLE_TEMPERATURES = 4

# The block of P, offsets from its first slot.
LAW = 0  # CONSTANT_LAW, STRIBECK_LAW or TABLE_LAW
REFERENCE = 1  # cone_friction, the coefficient the cone torque P[P_CONE] was built with [-]
STATIC_REFERENCE = 2  # cone_static_friction, that of the static torque P[P_CONE_STATIC] [-]
TEMPERATURE = 3  # oil temperature of the case [°C]
PRESSURE_PER_NEWTON = 4  # mean contact pressure on the cone flanks per newton of sleeve force [Pa/N]
RADIUS = 5  # mean cone radius: sliding speed = |slip| * radius [m]
# Stribeck law
MU_DYNAMIC, MU_ZERO, STRIBECK_SPEED, EXPONENT, K_TEMPERATURE, T_REFERENCE, K_PRESSURE, P_REFERENCE = range(6, 14)
# Table law: counts, then the speeds [m/s], the temperatures [°C] and the values, one row per temperature
N_SPEEDS, N_TEMPERATURES = 6, 7
SPEEDS = 8
TEMPERATURES = SPEEDS + MAX_TABLE_SPEEDS
VALUES = TEMPERATURES + MAX_TABLE_TEMPERATURES
#: Slots of the block.
N_SLOTS = VALUES + MAX_TABLE_SPEEDS * MAX_TABLE_TEMPERATURES


# Compiled once and called (not inlined): inlined, each of the engine's dozen call sites compiled the law again,
# which doubled a first run's compile time; the constant law never calls it.
@numba.njit(cache=True)
def friction_coefficient(sliding_speed, temperature_c, pressure_pa, P, first):
    """Dynamic cone friction coefficient [-] of the law in ``P[first:first + N_SLOTS]`` (module docstring).

    Parameters
    ----------
    sliding_speed : float
        Sliding speed at the mean cone radius, ``|slip| R_C`` [m/s], at least 0.
    temperature_c : float
        Oil temperature [°C].
    pressure_pa : float
        Mean contact pressure on the cone flank, ``F n / (sin(psi) A)`` [Pa].
    P : numpy.ndarray
        The engine's parameter vector (the whole array: no view is made).
    first : int
        Index of the block's first slot.
    """
    law = P[first + LAW]
    if law == STRIBECK_LAW:
        stribeck = P[first + MU_DYNAMIC] + (P[first + MU_ZERO] - P[first + MU_DYNAMIC]) * math.exp(
            -(sliding_speed / P[first + STRIBECK_SPEED]) ** P[first + EXPONENT])
        return (stribeck * math.exp(P[first + K_TEMPERATURE] * (temperature_c - P[first + T_REFERENCE]))
                * math.exp(-P[first + K_PRESSURE] * (pressure_pa - P[first + P_REFERENCE])))
    if law == TABLE_LAW:
        n_rows = int(P[first + N_TEMPERATURES])
        if n_rows <= 1 or temperature_c <= P[first + TEMPERATURES]:
            return _row(sliding_speed, P, first, 0)
        for r in range(1, n_rows):
            t_r = P[first + TEMPERATURES + r]
            if temperature_c <= t_r:
                t_q = P[first + TEMPERATURES + r - 1]
                mu_q = _row(sliding_speed, P, first, r - 1)
                return mu_q + (_row(sliding_speed, P, first, r) - mu_q) * (temperature_c - t_q) / (t_r - t_q)
        return _row(sliding_speed, P, first, n_rows - 1)
    return P[first + REFERENCE]


@numba.njit(inline="always")
def _row(speed, P, first, row):
    """Row ``row`` of the table at sliding speed ``speed`` [m/s]: linear between points, held outside them."""
    n = int(P[first + N_SPEEDS])
    base = first + VALUES + row * MAX_TABLE_SPEEDS
    if speed <= P[first + SPEEDS]:
        return P[base]
    for k in range(1, n):
        v_k = P[first + SPEEDS + k]
        if speed <= v_k:
            v_j = P[first + SPEEDS + k - 1]
            mu_j = P[base + k - 1]
            return mu_j + (P[base + k] - mu_j) * (speed - v_j) / (v_k - v_j)
    return P[base + n - 1]


@numba.njit(cache=True)
def static_friction_coefficient(temperature_c, pressure_pa, P, first):
    """Static cone friction coefficient [-]: the Stribeck law at zero sliding, else ``cone_static_friction``."""
    if P[first + LAW] == STRIBECK_LAW:
        return friction_coefficient(0.0, temperature_c, pressure_pa, P, first)
    return P[first + STATIC_REFERENCE]


@numba.njit(cache=True)
def _coefficients(speeds, temperature_c, pressures, block, static, out):
    for i in range(speeds.size):
        if static:
            out[i] = static_friction_coefficient(temperature_c, pressures[i], block, 0)
        else:
            out[i] = friction_coefficient(speeds[i], temperature_c, pressures[i], block, 0)


# ----------------------------------------------------------------------------- the bundled laws, the block


@dataclass(frozen=True)
class StribeckLaw:
    """A cone material's friction law (module docstring), as in ``data/cone_materials.toml``."""

    dynamic_friction: float  # mu_d [-]
    zero_speed_friction: float  # mu_0, the static (breakaway) value [-]
    stribeck_speed_m_s: float  # v_s [m/s]
    exponent: float  # delta [-]
    temperature_coefficient_per_k: float  # k_T [1/K]
    reference_temperature_c: float  # T_ref [°C]
    pressure_coefficient_per_mpa: float  # k_p [1/MPa]
    reference_pressure_mpa: float  # p_ref [MPa]
    source: str


@lru_cache(maxsize=1)
def _material_laws() -> dict[str, StribeckLaw]:
    text = (resources.files("dctsync") / "data" / "cone_materials.toml").read_text(encoding="utf-8")
    laws = {}
    for key, row in tomllib.loads(text)["materials"].items():
        law = row["friction_law"]
        laws[key] = StribeckLaw(*(float(law[name]) for name in (
            "dynamic_friction", "zero_speed_friction", "stribeck_speed_m_s", "exponent",
            "temperature_coefficient_per_k", "reference_temperature_c", "pressure_coefficient_per_mpa",
            "reference_pressure_mpa")), str(law["source"]))
    return laws


def material_law(material: str) -> StribeckLaw:
    """The bundled friction law of a cone material (a key of ``data/cone_materials.toml``)."""
    laws = _material_laws()
    if material not in laws:
        raise ValueError(f"cone_material = {material!r}: must be one of {', '.join(laws)}")
    return laws[material]


def pressure_per_newton(synchroniser) -> float:
    """Mean contact pressure on the cone flanks per newton of sleeve force [Pa/N].

    Every cone of a multi-cone synchroniser carries the whole axial force, ``F / sin(psi)`` normal to its flank,
    over its share ``A / n`` of the friction area (``Synchroniser.cone_area_mm2``): ``p = n F / (sin(psi) A)``.
    """
    return synchroniser.n_cones / (math.sin(math.radians(synchroniser.cone_angle_deg))
                                   * (synchroniser.cone_area_mm2 * 1e-6))


def friction_slots(synchroniser, temperature_c: float, out: np.ndarray) -> None:
    """Write the law block of ``synchroniser`` at oil ``temperature_c`` [°C] into ``out`` (``N_SLOTS`` long)."""
    out[:] = 0.0
    law = synchroniser.cone_friction_law
    out[REFERENCE] = synchroniser.cone_friction
    out[STATIC_REFERENCE] = synchroniser.cone_static_friction
    out[TEMPERATURE] = temperature_c
    out[PRESSURE_PER_NEWTON] = pressure_per_newton(synchroniser)
    out[RADIUS] = synchroniser.mean_cone_radius
    if law == "material":
        row = material_law(synchroniser.cone_material)
        out[LAW] = STRIBECK_LAW
        out[MU_DYNAMIC], out[MU_ZERO] = row.dynamic_friction, row.zero_speed_friction
        out[STRIBECK_SPEED], out[EXPONENT] = row.stribeck_speed_m_s, row.exponent
        out[K_TEMPERATURE], out[T_REFERENCE] = row.temperature_coefficient_per_k, row.reference_temperature_c
        out[K_PRESSURE] = row.pressure_coefficient_per_mpa * 1e-6
        out[P_REFERENCE] = row.reference_pressure_mpa * 1e6
    elif law == "table":
        speeds = synchroniser.cone_friction_table_sliding_speeds_m_s
        temperatures = synchroniser.cone_friction_table_temperatures_c
        rows = synchroniser.cone_friction_table
        out[LAW] = TABLE_LAW
        out[N_SPEEDS] = len(speeds)
        out[N_TEMPERATURES] = max(len(temperatures), 1)
        out[SPEEDS:SPEEDS + len(speeds)] = speeds
        out[TEMPERATURES:TEMPERATURES + len(temperatures)] = temperatures
        for r, values in enumerate(rows):
            out[VALUES + r * MAX_TABLE_SPEEDS:VALUES + r * MAX_TABLE_SPEEDS + len(values)] = values
    else:
        out[LAW] = CONSTANT_LAW


def friction_coefficients(synchroniser, sliding_speed_m_s, temperature_c: float, sleeve_force_n=None, static=False, *,
                          pressure_pa=None):
    """The synchroniser's cone friction coefficient [-] at each sliding speed [m/s] and sleeve force [N].

    The same kernel the engine integrates with (:func:`friction_coefficient`), at oil ``temperature_c`` [°C]; the
    mean contact pressure is that of the force (:func:`pressure_per_newton`), or ``pressure_pa`` [Pa] instead of a
    force (a cone of another size: the sizing's closed forms). ``static``: the static value.
    """
    from dctsync import _validation as check

    if (sleeve_force_n is None) == (pressure_pa is None):
        raise ValueError("friction_coefficients: give sleeve_force_n or pressure_pa, one of them")
    block = np.empty(N_SLOTS)
    temperature_c = float(check.finite("temperature_c", temperature_c))
    friction_slots(synchroniser, float(temperature_c), block)
    if pressure_pa is None:
        speeds, forces = np.broadcast_arrays(check.non_negative("sliding_speed_m_s", sliding_speed_m_s),
                                             check.non_negative("sleeve_force_n", sleeve_force_n))
        pressures = np.ascontiguousarray(forces).ravel() * block[PRESSURE_PER_NEWTON]
    else:
        speeds, pressures = np.broadcast_arrays(check.non_negative("sliding_speed_m_s", sliding_speed_m_s),
                                                check.non_negative("pressure_pa", pressure_pa))
        pressures = np.ascontiguousarray(pressures, dtype=float).ravel()
    out = np.empty(speeds.size)
    _coefficients(np.ascontiguousarray(speeds).ravel(), float(temperature_c), pressures, block, bool(static), out)
    return out.reshape(speeds.shape) if speeds.ndim else float(out[0])


#: The stated validity of the bundled material laws (docs/cone-friction.md, "Validity"): sliding speed [m/s], oil
#: temperature [°C] and mean contact pressure [MPa]; outside them the exponentials extrapolate without a limit.
MATERIAL_LAW_VALIDITY = {"sliding_speed_m_s": (0.0, 15.0), "temperature_c": (-20.0, 120.0), "pressure_mpa": (0.5, 5.0)}


def law_validity_notes(synchroniser, temperature_c: float, sliding_speed_m_s: float, pressure_pa: float) -> list[str]:
    """Sentences naming where a run's friction law is used outside its stated range (empty: inside, or the constant law).

    ``sliding_speed_m_s`` is the largest sliding speed of the run (from 0: the slip falls to synchronism),
    ``pressure_pa`` its mean contact pressure. A material law's ranges are :data:`MATERIAL_LAW_VALIDITY`; a table's
    are its own points (held beyond the last speed and outside its temperatures), with no claim on the pressure.
    """
    law = synchroniser.cone_friction_law
    if law == "material":
        low_v, high_v = MATERIAL_LAW_VALIDITY["sliding_speed_m_s"]
        low_t, high_t = MATERIAL_LAW_VALIDITY["temperature_c"]
        low_p, high_p = MATERIAL_LAW_VALIDITY["pressure_mpa"]
        what = f"cone friction: the {synchroniser.cone_material} material law"
        pressure_mpa = pressure_pa * 1e-6
        checks = ((sliding_speed_m_s > high_v, f"sliding speed above {high_v:g} m/s"),
                  (not low_t <= temperature_c <= high_t, f"oil outside {low_t:g} to {high_t:g} °C"),
                  (pressure_mpa < low_p, f"mean contact pressure below {low_p:g} MPa"),
                  (pressure_mpa > high_p, f"mean contact pressure above {high_p:g} MPa"))
        where = "its stated validity (docs/cone-friction.md): the exponentials extrapolate"
    elif law == "table":
        speeds = synchroniser.cone_friction_table_sliding_speeds_m_s
        temperatures = synchroniser.cone_friction_table_temperatures_c or []
        what = "cone friction: the table law"
        checks = ((sliding_speed_m_s > speeds[-1], f"sliding speed above the table's last, {speeds[-1]:g} m/s"),
                  (bool(temperatures) and not temperatures[0] <= temperature_c <= temperatures[-1],
                   f"oil outside the table's {temperatures[0]:g} to {temperatures[-1]:g} °C" if temperatures else ""))
        where = "its points: the value is held from the nearest point"
    else:
        return []
    return [f"{what} run with {text}, outside {where}" for broken, text in checks if broken]


#: Sliding speeds sampled by :func:`friction_range` from synchronism to the slip at the start of speed matching.
RANGE_SAMPLES = 129


def friction_range(synchroniser, temperature_c: float, slip_rpm: float, sleeve_force_n: float,
                   end_slip_rpm: float = 0.0) -> tuple[float, float]:
    """(lowest, highest) dynamic cone friction coefficient [-] over a speed matching from ``slip_rpm`` to ``end_slip_rpm``.

    In speed matching the slip moves monotonically from its start toward 0 at the force of the phase
    (``sleeve_force_n`` [N]; the mean force under a force law that still changes); a finished one reaches 0 (the
    default end), a stalled one stops at ``end_slip_rpm``. The law's range over the phase is its range over those
    sliding speeds, sampled at :data:`RANGE_SAMPLES` evenly spaced points, both ends included.
    """
    ends = sorted((abs(float(slip_rpm)) * math.pi / 30.0, abs(float(end_slip_rpm)) * math.pi / 30.0))
    speeds = np.linspace(ends[0] * synchroniser.mean_cone_radius, ends[1] * synchroniser.mean_cone_radius, RANGE_SAMPLES)
    mu = friction_coefficients(synchroniser, speeds, temperature_c, float(sleeve_force_n))
    return float(mu.min()), float(mu.max())


def speed_matching_range(synchroniser, temperature_c: float, metrics, final_slip_rpm: float = math.nan) -> tuple[float, float]:
    """(lowest, highest) dynamic cone friction [-] a run's speed matching used (:func:`friction_range` from its
    ``speed_matching_slip_rpm`` at its ``synchronising_force_n``, else its ``sleeve_force_n``); NaNs without a
    speed matching. ``metrics``: a :attr:`dctsync.shift_result.ShiftResult.metrics` mapping. A speed matching that
    did not finish (no ``speed_matching_time_s``: a stall, a timeout in it) covered the slips from its start to the
    run's end only, ``final_slip_rpm`` (:attr:`~dctsync.shift_result.ShiftResult.final_slip_rpm`); without it the
    range is unknown (NaNs)."""
    if not math.isfinite(metrics["speed_matching_slip_rpm"]):
        return math.nan, math.nan
    end = 0.0
    if not math.isfinite(metrics["speed_matching_time_s"]):
        if not math.isfinite(final_slip_rpm):
            return math.nan, math.nan
        end = final_slip_rpm
    force = metrics["synchronising_force_n"]
    return friction_range(synchroniser, temperature_c, metrics["speed_matching_slip_rpm"],
                          force if math.isfinite(force) else metrics["sleeve_force_n"], end)
