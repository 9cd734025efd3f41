"""Thermal load of a synchroniser's cones: material limits, bulk and flash temperature rise.

The cone material of each synchroniser (``Synchroniser.cone_material``) is a row of
``data/cone_materials.toml``: its dynamic friction range, the permissible specific friction work
``q = W / A`` [J/mm²] and mean specific friction power ``P = W / (A t_s)`` [W/mm²] (Naunheimer
et al.), and the thermal properties of its friction layer and of the ring body. From the metrics
of an engagement (:data:`dctsync.shift.METRIC_NAMES`) :func:`thermal_metrics` gives

* the bulk temperature rise of the rings, ``dT = phi W / (m c)`` (:func:`bulk_temperature_rise`);
* the peak rise of the nominal contact surface ("flash") temperature over speed matching, 1-D
  conduction into two semi-infinite bodies under a linearly decaying heat flux
  (:func:`linear_decay_peak_temperature_rise`);
* each limit, the margin ``min((limit - value) / limit)`` and which limit binds.

``phi`` is the share of the friction heat that enters the ring: by default Blok's partition for
two semi-infinite bodies whose contact surfaces share one temperature, ``e_ring / (e_ring + e_cone)``
with the effusivities ``e = sqrt(k rho c)`` (:func:`heat_partition`); the counter cone is
case-hardened steel. See docs/thermal.md for the derivations and their limits.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numba
import numpy as np

from dctsync._ufuncs import lazy_vectorize
from dctsync import _validation as check

#: The materials of ``data/cone_materials.toml``, the values ``Synchroniser.cone_material`` allows.
CONE_MATERIALS = ("brass", "steel_molybdenum", "carbon", "sintered")

#: Radial thickness of a ring used to derive its mass when the file gives none [mm] (assumed: car
#: synchroniser rings 2.5-5 mm under the cone, docs/thermal.md).
DEFAULT_RING_RADIAL_THICKNESS_MM = 3.5

#: The thermal results :func:`thermal_metrics` adds to an engagement's metrics (numbers).
THERMAL_METRIC_NAMES = (
    "ring_heat_fraction", "ring_mass_kg", "ring_bulk_temperature_rise_k", "flash_temperature_rise_k",
    "specific_friction_work_limit_j_mm2", "friction_power_limit_w_mm2", "specific_friction_work_margin",
    "friction_power_margin", "thermal_margin",
)
#: ... and its verdict: whether a limit is exceeded (a bool, in ``ShiftResult.metrics`` too) and which
#: limit binds (text, "" when none applies; ``ShiftResult.thermal_limit``).
THERMAL_FLAG_NAMES = ("thermal_limit_exceeded", "thermal_limit")
#: What ``thermal_limit`` names: the limit, the metric it judges and the margin ``(limit - value) / limit``.
THERMAL_LIMITS = {"specific_friction_work": ("specific_friction_work_limit_j_mm2", "specific_friction_work_j_mm2",
                                             "specific_friction_work_margin"),
                  "friction_power": ("friction_power_limit_w_mm2", "mean_friction_power_w_mm2", "friction_power_margin")}

MM2 = 1e-6  # [m² per mm²]


@dataclass(frozen=True)
class ThermalProperties:
    """Conductivity [W/(m K)], density [kg/m³] and specific heat [J/(kg K)] of a solid, with their source."""

    conductivity_w_m_k: float
    density_kg_m3: float
    specific_heat_j_kg_k: float
    source: str

    @property
    def effusivity(self) -> float:
        """Thermal effusivity ``sqrt(k rho c)`` [W s^0.5 / (m² K)]."""
        return float(thermal_effusivity(self.conductivity_w_m_k, self.density_kg_m3, self.specific_heat_j_kg_k))


@dataclass(frozen=True)
class ConeMaterial:
    """One row of the cone-material table (``data/cone_materials.toml``)."""

    key: str
    name: str
    friction_range: tuple[float, float]
    friction_source: str
    specific_friction_work_limit_j_mm2: float
    friction_power_limit_w_mm2: float  # mean specific friction power over speed matching
    limits_source: str
    surface: ThermalProperties  # the friction layer: flash temperature, heat partition
    body: ThermalProperties  # the ring that carries it: bulk temperature


def _properties(table: dict) -> ThermalProperties:
    return ThermalProperties(float(table["conductivity_w_m_k"]), float(table["density_kg_m3"]),
                             float(table["specific_heat_j_kg_k"]), str(table["source"]))


@lru_cache(maxsize=1)
def _table() -> tuple[dict, ThermalProperties]:
    text = (resources.files("dctsync") / "data" / "cone_materials.toml").read_text(encoding="utf-8")
    data = tomllib.loads(text)
    materials = {}
    for key, row in data["materials"].items():
        materials[key] = ConeMaterial(
            key=key, name=row["name"], friction_range=tuple(float(v) for v in row["friction_range"]),
            friction_source=row["friction_source"],
            specific_friction_work_limit_j_mm2=float(row["specific_friction_work_limit_j_mm2"]),
            friction_power_limit_w_mm2=float(row["friction_power_limit_w_mm2"]), limits_source=row["limits_source"],
            surface=_properties(row["surface"]), body=_properties(row["body"]))
    if tuple(materials) != CONE_MATERIALS:  # pragma: no cover - the bundled table and the enum drifted apart
        raise RuntimeError(f"data/cone_materials.toml lists {tuple(materials)}, not {CONE_MATERIALS}")
    return materials, _properties(data["counter_cone"])


def cone_material(key: str) -> ConeMaterial:
    """The table row of a cone material (one of :data:`CONE_MATERIALS`)."""
    materials = _table()[0]
    if key not in materials:
        raise ValueError(f"cone_material = {key!r}: must be one of {', '.join(CONE_MATERIALS)}")
    return materials[key]


def counter_cone() -> ThermalProperties:
    """Thermal properties of the steel cone the ring rubs on."""
    return _table()[1]


# ----------------------------------------------------------------------------- closed forms


def thermal_effusivity(conductivity, density, specific_heat):
    """Thermal effusivity ``e = sqrt(k rho c)`` [W s^0.5 / (m² K)].

    Parameters
    ----------
    conductivity : array_like
        Thermal conductivity k [W/(m K)].
    density : array_like
        Density rho [kg/m³].
    specific_heat : array_like
        Specific heat c [J/(kg K)].
    """
    k, rho, c = (check.positive(name, value) for name, value in
                 (("conductivity", conductivity), ("density", density), ("specific_heat", specific_heat)))
    with np.errstate(over="ignore"):
        return check.no_overflow(np.sqrt(k * rho * c), conductivity, density, specific_heat)


def heat_partition(ring_effusivity, counter_effusivity):
    """Share of the friction heat entering the ring, ``e_ring / (e_ring + e_counter)``.

    Two semi-infinite bodies in sliding contact, heated at their common surface, with equal
    surface temperatures (Blok's postulate): each surface temperature is
    ``2 q_i sqrt(t) / (e_i sqrt(pi))``, so equal temperatures need ``q_i`` proportional to
    ``e_i`` (Blok 1937; Jaeger 1942; Carslaw & Jaeger, Conduction of Heat in Solids, §2.9).

    Parameters
    ----------
    ring_effusivity, counter_effusivity : array_like
        Effusivities of the ring's friction layer and of the counter cone [W s^0.5 / (m² K)].

    Returns
    -------
    numpy.ndarray
        Fraction of the heat into the ring, in (0, 1).
    """
    ring = check.positive("ring_effusivity", ring_effusivity)
    counter = check.positive("counter_effusivity", counter_effusivity)
    with np.errstate(over="ignore", invalid="ignore"):
        return check.no_overflow(ring / (ring + counter), ring_effusivity, counter_effusivity)


def constant_flux_temperature_rise(heat_flux, time, effusivity):
    """Surface temperature rise of a semi-infinite solid under a constant surface heat flux.

    ``dT(t) = 2 q'' sqrt(t / (pi k rho c)) = 2 q'' sqrt(t / pi) / e`` (Carslaw & Jaeger, Conduction of
    Heat in Solids, §2.9: flux prescribed at the surface of a semi-infinite solid, at x = 0).

    Parameters
    ----------
    heat_flux : array_like
        Heat flux into the solid q'' [W/m²].
    time : array_like
        Time since the flux started [s], >= 0.
    effusivity : array_like
        ``sqrt(k rho c)`` of the solid [W s^0.5 / (m² K)] (:func:`thermal_effusivity`); for two
        bodies sharing the heat by :func:`heat_partition`, ``e1 + e2`` with the total flux.

    Returns
    -------
    numpy.ndarray
        Surface temperature rise [K].
    """
    flux, t = check.finite("heat_flux", heat_flux), check.non_negative("time", time)
    e = check.positive("effusivity", effusivity)
    with np.errstate(over="ignore", invalid="ignore"):
        return check.no_overflow(2.0 * flux * np.sqrt(t / math.pi) / e, heat_flux, time, effusivity)


def linear_decay_temperature_rise(initial_heat_flux, duration, time, effusivity):
    """Surface temperature rise of a semi-infinite solid under ``q''(t) = q0 (1 - t / t_s)``, ``t <= t_s``.

    Duhamel's integral of the constant-flux response, ``dT(t) = (1 / (e sqrt(pi))) int_0^t
    q''(tau) / sqrt(t - tau) dtau``, gives ``dT(t) = q0 / (e sqrt(pi)) (2 sqrt(t) - (4/3) t^1.5 / t_s)``
    with ``e = sqrt(k rho c)``. The flux of speed matching falls so: the cone torque is constant and
    the slip falls about linearly (exactly so without drag).

    Parameters
    ----------
    initial_heat_flux : array_like
        Heat flux at ``t = 0``, q0 [W/m²].
    duration : array_like
        Time at which the flux reaches zero, t_s [s], > 0.
    time : array_like
        Time [s], in [0, t_s].
    effusivity : array_like
        Of the solid, or ``e1 + e2`` of two sharing it, as in :func:`constant_flux_temperature_rise`.

    Returns
    -------
    numpy.ndarray
        Surface temperature rise [K].
    """
    flux, t_s = check.finite("initial_heat_flux", initial_heat_flux), check.positive("duration", duration)
    t, e = check.non_negative("time", time), check.positive("effusivity", effusivity)
    if (t > t_s).any():
        raise ValueError(f"time = {check._describe(time)}: must be at most duration = {check._describe(duration)} s "
                         "(the flux has decayed to zero there)")
    with np.errstate(over="ignore", invalid="ignore"):
        rise = flux / (e * math.sqrt(math.pi)) * (2.0 * np.sqrt(t) - (4.0 / 3.0) * t ** 1.5 / t_s)
    return check.no_overflow(rise, initial_heat_flux, duration, time, effusivity)


@numba.njit(cache=True, error_model="numpy")
def _linear_decay_peak_kernel(initial_heat_flux, duration, effusivity):
    """:func:`linear_decay_peak_temperature_rise` for floats [K]."""
    return (2.0 * math.sqrt(2.0) / 3.0) * initial_heat_flux * math.sqrt(duration / math.pi) / effusivity


@lazy_vectorize(["float64(float64, float64, float64)"])
def _linear_decay_peak(initial_heat_flux, duration, effusivity):
    # a wrapper: vectorising the cached kernel itself would share its cache file with the kernel's own entries
    return _linear_decay_peak_kernel(initial_heat_flux, duration, effusivity)


def linear_decay_peak_temperature_rise(initial_heat_flux, duration, effusivity):
    """Peak surface temperature rise under the linearly decaying flux of :func:`linear_decay_temperature_rise`.

    ``d(dT)/dt = 0`` at ``t = t_s / 2``, where ``dT = (2 sqrt(2) / 3) q0 sqrt(t_s) / (e sqrt(pi))``:
    ``sqrt(2) / 3 = 0.471`` of the rise a constant flux q0 gives over ``t_s``.

    Parameters
    ----------
    initial_heat_flux : array_like
        Heat flux at the start, q0 [W/m²].
    duration : array_like
        Time for the flux to fall to zero, t_s [s].
    effusivity : array_like
        Of the solid, or ``e1 + e2`` of two sharing it, as in :func:`constant_flux_temperature_rise`.

    Returns
    -------
    numpy.ndarray
        Peak surface temperature rise [K], reached at ``t_s / 2``.
    """
    flux, t_s = check.finite("initial_heat_flux", initial_heat_flux), check.positive("duration", duration)
    e = check.positive("effusivity", effusivity)
    with np.errstate(over="ignore", invalid="ignore"):
        return check.no_overflow(_linear_decay_peak(flux, t_s, e), initial_heat_flux, duration, effusivity)


@numba.njit(cache=True, error_model="numpy")
def _bulk_temperature_rise_kernel(heat, mass, specific_heat):
    """:func:`bulk_temperature_rise` for floats [K]."""
    return heat / (mass * specific_heat)


@lazy_vectorize(["float64(float64, float64, float64)"])
def _bulk_temperature_rise(heat, mass, specific_heat):
    return _bulk_temperature_rise_kernel(heat, mass, specific_heat)


def bulk_temperature_rise(heat, mass, specific_heat):
    """Mean temperature rise of a body that keeps ``heat``: ``dT = Q / (m c)`` [K].

    Parameters
    ----------
    heat : array_like
        Heat kept by the body [J] (no cooling during the engagement: adiabatic, an upper bound).
    mass : array_like
        Mass [kg].
    specific_heat : array_like
        Specific heat [J/(kg K)].
    """
    q, m = check.finite("heat", heat), check.positive("mass", mass)
    c = check.positive("specific_heat", specific_heat)
    with np.errstate(over="ignore", invalid="ignore"):
        return check.no_overflow(_bulk_temperature_rise(q, m, c), heat, mass, specific_heat)


# ----------------------------------------------------------------------------- one synchroniser


def ring_heat_fraction(synchroniser) -> float:
    """Share of the friction heat that enters the rings: the file's ``ring_heat_fraction`` or Blok's partition."""
    if getattr(synchroniser, "ring_heat_fraction", None) is not None:
        return float(synchroniser.ring_heat_fraction)
    material = cone_material(synchroniser.cone_material)
    return float(heat_partition(material.surface.effusivity, counter_cone().effusivity))


def ring_mass(synchroniser) -> float:
    """Mass of the rings on the ring side of every friction cone [kg].

    The file's ``ring_mass_kg``, else one ring per cone of the body material, a shell of the cone's
    mean diameter, friction width ``2 L`` and radial thickness ``ring_radial_thickness_mm``:
    ``n rho pi d_m 2 L t`` (teeth and lugs left out: a lower bound of the mass, so an upper bound
    of the bulk temperature rise).
    """
    if getattr(synchroniser, "ring_mass_kg", None) is not None:
        return float(synchroniser.ring_mass_kg)
    body = cone_material(synchroniser.cone_material).body
    thickness_mm = getattr(synchroniser, "ring_radial_thickness_mm", DEFAULT_RING_RADIAL_THICKNESS_MM)
    volume_mm3 = (synchroniser.n_cones * math.pi * synchroniser.mean_cone_diameter_mm
                  * 2.0 * synchroniser.cone_half_generatrix_mm * thickness_mm)
    return body.density_kg_m3 * volume_mm3 * 1e-9


def thermal_metrics(synchroniser, metrics: dict) -> dict:
    """The thermal results of engagements from their metrics (:data:`THERMAL_METRIC_NAMES`, :data:`THERMAL_FLAG_NAMES`).

    Parameters
    ----------
    synchroniser : dctsync.sections.Synchroniser
        The target gear's synchroniser (material, geometry).
    metrics : dict
        Arrays (or floats) of ``cone_friction_work_j``, ``specific_friction_work_j_mm2``,
        ``mean_friction_power_w_mm2``, ``peak_friction_power_w_mm2`` and ``speed_matching_time_s``
        (:func:`dctsync.shift.metrics_table`); NaN where not defined.

    Returns
    -------
    dict
        One array per name, the shape of the inputs. The flash rise is NaN unless speed matching
        ended with positive work and power (the decaying flux it assumes); the margin is the
        smallest over the limits whose value is defined, NaN when none is (then nothing is
        exceeded and ``thermal_limit`` is ``""``). Negative margin: a limit exceeded. A run that
        did not finish speed matching (a stall, a timeout) has a work margin only once its partial
        work already exceeds the limit; its bulk rise is that of the work done until the end.

    Notes
    -----
    The flash estimate takes the flux at the interface as a linear decay from the initial
    specific friction power ``q0`` (the cone torque is constant in speed matching) over the
    time ``t_e = 2 q / q0`` that releases the run's specific friction work ``q``; the drag bends
    the real slip a little from the straight line. The flux divides by effusivity, so the common
    surface rise is that of one body with effusivity ``e_ring + e_cone`` (:func:`heat_partition`).
    """
    work, specific_work, mean_power, peak_power, matching = np.broadcast_arrays(*(
        np.asarray(metrics[name], dtype=float) for name in
        ("cone_friction_work_j", "specific_friction_work_j_mm2", "mean_friction_power_w_mm2", "peak_friction_power_w_mm2",
         "speed_matching_time_s")))
    shape = work.shape
    constants = thermal_constants(synchroniser)
    table, binding = _thermal_rows(*(np.ascontiguousarray(v).ravel() for v in
                                     (work, specific_work, mean_power, peak_power, matching)), *constants)
    out = {name: table[k].reshape(shape) for k, name in enumerate(THERMAL_METRIC_NAMES)}
    out["thermal_limit_exceeded"] = out["thermal_margin"] < 0.0
    out["thermal_limit"] = _BINDING_NAMES[binding].reshape(shape)
    return out


def thermal_result(synchroniser, metrics: dict) -> tuple[dict, str]:
    """:func:`thermal_metrics` of one engagement: ``({name: float, "thermal_limit_exceeded": bool}, thermal_limit)``.

    ``metrics`` holds floats; one compiled row, no arrays (:func:`dctsync.shift.simulate_shift`'s path).
    """
    *values, binding = _thermal_row(float(metrics["cone_friction_work_j"]), float(metrics["specific_friction_work_j_mm2"]),
                                    float(metrics["mean_friction_power_w_mm2"]),
                                    float(metrics["peak_friction_power_w_mm2"]),
                                    float(metrics["speed_matching_time_s"]), *thermal_constants(synchroniser))
    out = dict(zip(THERMAL_METRIC_NAMES, values))
    out["thermal_limit_exceeded"] = out["thermal_margin"] < 0.0
    return out, _BINDING_NAMES[binding]


#: ``thermal_limit`` by the binding code of :func:`_thermal_row` (-1: none applies).
_BINDING_NAMES = np.array((*THERMAL_LIMITS, ""), dtype=object)
_CONSTANTS: dict = {}
_CONSTANTS_SIZE = 256


def thermal_constants(synchroniser) -> tuple[float, float, float, float, float, float]:
    """What :func:`thermal_metrics` needs of a synchroniser, cached: ``(ring heat fraction [-], ring mass [kg],
    body specific heat [J/(kg K)], e_ring + e_cone [W s^0.5 / (m² K)], work limit [J/mm²], power limit [W/mm²])``.

    Synchronisers are immutable (frozen), so the entry holds the object itself, not only its id.
    """
    entry = _CONSTANTS.get(id(synchroniser))
    if entry is not None and entry[0] is synchroniser:
        return entry[1]
    material = cone_material(synchroniser.cone_material)
    constants = (ring_heat_fraction(synchroniser), ring_mass(synchroniser), float(material.body.specific_heat_j_kg_k),
                 material.surface.effusivity + counter_cone().effusivity,
                 float(material.specific_friction_work_limit_j_mm2), float(material.friction_power_limit_w_mm2))
    if len(_CONSTANTS) >= _CONSTANTS_SIZE:
        _CONSTANTS.clear()
    _CONSTANTS[id(synchroniser)] = (synchroniser, constants)
    return constants


@numba.njit(cache=True, error_model="numpy")
def _thermal_row(work, specific_work, mean_power, peak_power, matching, fraction, mass, body_specific_heat,
                 effusivity_sum, work_limit, power_limit):
    """One engagement of :func:`thermal_metrics`: the values of :data:`THERMAL_METRIC_NAMES` in order, then
    the binding limit's code (0 work, 1 power, -1 none applies; :data:`_BINDING_NAMES`)."""
    nan = np.nan
    bulk = _bulk_temperature_rise_kernel(fraction * work, mass, body_specific_heat)
    flash = nan
    if np.isfinite(matching) and matching > 0.0 and specific_work > 0.0 and peak_power > 0.0:
        duration = 2.0 * specific_work / peak_power  # [s]: W/mm² and J/mm² cancel
        flash = _linear_decay_peak_kernel(peak_power / MM2, duration, effusivity_sum)
    work_margin = (work_limit - specific_work) / work_limit
    # A run that never finished speed matching has done only part of its work: judged only if that already exceeds.
    if not (np.isfinite(matching) or work_margin < 0.0):
        work_margin = nan
    power_margin = (power_limit - mean_power) / power_limit
    # The smallest defined margin binds; on a tie the work limit (the first of THERMAL_LIMITS).
    margin = nan
    binding = -1
    if np.isfinite(work_margin):
        margin, binding = work_margin, 0
    if np.isfinite(power_margin) and (binding < 0 or power_margin < margin):
        margin, binding = power_margin, 1
    return (fraction, mass, bulk, flash, work_limit, power_limit, work_margin, power_margin, margin, binding)


@numba.njit(cache=True)
def _thermal_rows(work, specific_work, mean_power, peak_power, matching, fraction, mass, body_specific_heat,
                  effusivity_sum, work_limit, power_limit):
    """:func:`_thermal_row` over rows: a (9, rows) table (one contiguous row per name) and the binding codes."""
    table = np.empty((9, work.shape[0]))
    binding = np.empty(work.shape[0], dtype=np.int64)
    for i in range(work.shape[0]):
        (table[0, i], table[1, i], table[2, i], table[3, i], table[4, i], table[5, i], table[6, i], table[7, i],
         table[8, i], binding[i]) = _thermal_row(work[i], specific_work[i], mean_power[i], peak_power[i], matching[i],
                                                 fraction, mass, body_specific_heat, effusivity_sum, work_limit,
                                                 power_limit)
    return table, binding


def friction_outside_material(synchroniser, cone_friction=None):
    """Whether the dynamic cone friction lies outside its material's range (bool array), and the reason.

    ``cone_friction`` overrides the synchroniser's (a sweep varies it per sample). Only the constant friction law
    runs at ``cone_friction``; under a material or table law (:mod:`dctsync.cone_friction`) never outside.
    """
    material = cone_material(synchroniser.cone_material)
    friction = np.asarray(synchroniser.cone_friction if cone_friction is None else cone_friction, dtype=float)
    low, high = material.friction_range
    reason = (f"cone_friction outside {low:g} to {high:g}, the range of the {material.key} cone material "
              f"({material.friction_source})")
    if synchroniser.cone_friction_law != "constant":
        return np.zeros(friction.shape, dtype=bool), reason
    return (friction < low) | (friction > high), reason


__all__ = [
    "CONE_MATERIALS",
    "THERMAL_FLAG_NAMES",
    "THERMAL_LIMITS",
    "THERMAL_METRIC_NAMES",
    "ConeMaterial",
    "ThermalProperties",
    "bulk_temperature_rise",
    "cone_material",
    "constant_flux_temperature_rise",
    "counter_cone",
    "friction_outside_material",
    "heat_partition",
    "linear_decay_peak_temperature_rise",
    "linear_decay_temperature_rise",
    "ring_heat_fraction",
    "ring_mass",
    "thermal_effusivity",
    "thermal_constants",
    "thermal_metrics",
    "thermal_result",
]
