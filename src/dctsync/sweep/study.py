"""The study file: what to vary, how, and what to keep (TOML, validated like the transmission file).

A study names a transmission (``"reference"`` or a path, relative to the study file), the shifts,
and *factors*. Each factor is one of

* ``values = [...]``: a list, crossed full-factorially with the other lists when
  ``[design] grid = true``, or drawn uniformly from the list when ``grid = false``;
* ``low``/``high``: uniform on ``[low, high)``; on an integer field (a count: ``gears.*.synchroniser.n_cones``,
  ``dog_teeth``, tooth counts, ``clutches.*.n_interfaces``) each whole number from ``low`` to ``high``,
  both included, equally likely (a normal or ``uniform01`` factor is refused there: it draws fractions);
* ``distribution = "normal"`` with ``mean`` and ``std``, optionally truncated to ``[low, high]``;
* ``distribution = "uniform01"``: uniform on ``[0, 1)`` (the dog-tooth alignment).

A field that takes a name (``gears.*.synchroniser.cone_material``, ``cone_friction_law``: a ``Literal`` of the
transmission schema, :meth:`dctsync.transmission.Transmission.choices`) takes ``values`` only, a list of names
(a *categorical* factor): sampled as a list of numbers of the same length is, held as text.

Factor names are ``temperature_c``, ``sleeve_force_n``, ``output_speed_rpm``, ``dog_alignment``,
``engine_speed_rpm`` or ``vehicle_speed_kmh`` (an operating point instead of the output speed, turned
into each shift's output speed by :mod:`dctsync.operating`), or a field path of the transmission file (``"gears.*.synchroniser.cone_friction"``,
``"clutches.*.clearance_mm"``) applied with :meth:`dctsync.transmission.Transmission.with_values`.

Samples are numbered ``0 .. n_runs - 1``. Sample ``i`` belongs to cell ``i // samples`` (a shift and,
with a grid, one combination of the listed values), and its random factors are the inverse CDFs of
uniforms drawn from ``numpy.random.default_rng([seed, i // BLOCK])``, row ``i % BLOCK``. A sample's
values therefore depend only on the study and on ``i``: not on the chunk size, the number of workers,
or which chunks ran before.

``[sampling] method = "sobol"`` with ``n = N`` asks for a Saltelli design instead (SALib's Sobol'
sampler, scrambled with the seed): each cell then holds ``N (2D + 2)`` samples, ``D`` the number of
random factors, whose uniforms are the rows of that design in order, so that
:func:`dctsync.sweep.report.report` can estimate first-order and total Sobol' indices of the failure
probability and the engagement time. ``design.samples`` is then not given: the design fixes it.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, field_validator
from scipy import special

from dctsync._config import NAME_CHARS, ConfigError, checked_value, echo_path, pydantic_problems, read_toml

from dctsync.shift import METRIC_NAMES as ENGINE_METRIC_NAMES
from dctsync.shift import RTOL
from dctsync.thermal import THERMAL_METRIC_NAMES
from dctsync.transmission import Transmission, TransmissionError, reference_transmission

#: Rows of uniforms drawn per generator: the random stream is keyed by ``(seed, i // BLOCK)``.
BLOCK = 1024

#: Factors that are arguments of :func:`dctsync.shift.simulate_shift` rather than transmission fields,
#: with the range that function accepts (temperature: the fluid table's range, checked separately).
#: Most problems of a study's transmission file repeated in the study's refusal.
MAX_PROBLEMS = 5
SCALAR_FACTORS = {
    "temperature_c": None,
    "sleeve_force_n": (1.0, 20000.0, "N"),
    "output_speed_rpm": (1.0, 20000.0, "rpm"),
    "dog_alignment": (0.0, 1.0, ""),
    "engine_speed_rpm": (1.0, 20000.0, "rpm"),
    "vehicle_speed_kmh": (0.5, 400.0, "km/h"),
}
#: Value of a scalar factor the study does not vary (``None``: the transmission's actuator force).
SCALAR_DEFAULTS = {"temperature_c": 40.0, "sleeve_force_n": None, "output_speed_rpm": 1500.0, "dog_alignment": 0.5}
#: Factors that give a shift's operating point (dctsync.operating): a study varies at most one; the
#: output speed of each sample follows from it, shift by shift.
OPERATING_POINTS = ("output_speed_rpm", "engine_speed_rpm", "vehicle_speed_kmh")

#: Metrics kept when the study does not list its own.
DEFAULT_METRICS = (
    "initial_target_speed_rpm", "duration_I_s", "duration_II_s", "duration_III_s", "duration_IV_s",
    "duration_V_s", "duration_VI_s", "speed_matching_slip_rpm", "speed_matching_time_s", "engagement_time_s",
    "end_time_s", "cone_friction_work_j", "specific_friction_work_j_mm2", "mean_friction_power_w_mm2",
    "peak_friction_power_w_mm2", "mean_drag_nm", "peak_drag_nm", "max_slip_after_unblocking_rpm",
    "slip_at_dog_contact_rpm", "slip_at_lock_rpm",
)
#: Metrics a study may keep: the engine's row, then the thermal results (dctsync.thermal).
METRIC_NAMES = ENGINE_METRIC_NAMES + THERMAL_METRIC_NAMES
#: Metrics the report reads; always kept (the cone and index torques give the blocking margin T_C/T_I).
REQUIRED_METRICS = ("engagement_time_s", "specific_friction_work_j_mm2", "cone_torque_nm", "index_torque_nm")

#: Runs a study may hold without being asked for explicitly (``--allow-large``, ``allow_large=True``):
#: about a day of one core at the batch path's rate, and ~1 GB of Parquet.
MAX_RUNS = 10_000_000
#: Chunks a study may hold: the manifest keeps a checksum per chunk and is rewritten as they finish.
MAX_CHUNKS = 20_000
#: The largest ``chunk_size``.
MAX_CHUNK_SIZE = 1_000_000


class StudyError(ConfigError):
    """A study file that cannot be used; ``problems`` lists ``(path, message)`` pairs, one per line."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Factor(_Section):
    """One varied quantity: a list of values, a uniform range, or a distribution."""

    values: list[float] | list[str] | None = Field(
        default=None, json_schema_extra={"unit": "the factor's"}, description="The values the factor takes, in the "
        "factor's unit (the unit its name ends in); a grid crosses them, a draw picks one. Names instead of numbers "
        "for a field that takes a name (a categorical factor: gears.*.synchroniser.cone_material = [\"brass\", "
        "\"carbon\"], cone_friction_law).")
    low: float | None = Field(default=None, json_schema_extra={"unit": "the factor's"}, description="Lower end of a uniform (or truncated normal) factor, in the factor's unit.")
    high: float | None = Field(default=None, json_schema_extra={"unit": "the factor's"}, description="Upper end of a uniform (or truncated normal) factor, in the factor's unit.")
    distribution: Literal["uniform", "normal", "uniform01"] | None = Field(
        default=None, description="uniform on [low, high] (the default with low and high), normal (mean, std, optionally "
        "truncated to [low, high]) or uniform01 (the dog-tooth alignment, a fraction of the pitch).")
    mean: float | None = Field(default=None, json_schema_extra={"unit": "the factor's"}, description="Mean of a normal factor, in the factor's unit.")
    std: float | None = Field(default=None, gt=0.0, json_schema_extra={"unit": "the factor's"}, description="Standard deviation of a normal factor (> 0), in the factor's unit.")

    @field_validator("values", mode="before")
    @classmethod
    def _one_kind_of_value(cls, value):
        """Numbers or names, not both: a mix would otherwise be refused twice, once per reading."""
        if isinstance(value, list) and any(isinstance(v, str) for v in value) and not all(isinstance(v, str) for v in value):
            raise ValueError(f"= {value!r}: mixes numbers and names; give numbers (a quantity) or names (a field "
                             "that takes a name, such as cone_material)")
        return value

    @property
    def categorical(self) -> bool:
        """Whether the factor lists names (``values = ["brass", "carbon"]``) rather than numbers."""
        return bool(self.values) and isinstance(self.values[0], str)

    @property
    def kind(self) -> str:
        """``"values"``, ``"uniform"``, ``"normal"`` or ``"uniform01"``."""
        if self.values is not None:
            return "values"
        return self.distribution or "uniform"

    def shape_problems(self, path) -> list[tuple[str, str]]:
        """Combinations of keys that do not make one factor."""
        problems = []
        kind = self.kind
        given = {key for key in ("values", "low", "high", "distribution", "mean", "std") if getattr(self, key) is not None}
        allowed = {"values": {"values"}, "uniform": {"low", "high", "distribution"},
                   "normal": {"distribution", "mean", "std", "low", "high"}, "uniform01": {"distribution"}}[kind]
        for key in sorted(given - allowed):
            problems.append((f"{path}.{key}", f"not allowed with a {kind} factor"))
        if kind == "uniform":
            for key in ("low", "high"):
                if getattr(self, key) is None:
                    problems.append((f"{path}.{key}", "missing; a uniform factor needs low and high (or give values = [...])"))
        if kind == "normal":
            for key in ("mean", "std"):
                if getattr(self, key) is None:
                    problems.append((f"{path}.{key}", "missing; a normal factor needs mean and std"))
        if self.values is not None and not self.values:
            problems.append((f"{path}.values", "is empty: give at least one value"))
        for key in ("values", "low", "high", "mean", "std"):
            value = getattr(self, key)
            numbers = value if isinstance(value, list) else [value] if value is not None else []
            if any(not isinstance(v, str) and not math.isfinite(v) for v in numbers):
                problems.append((f"{path}.{key}", f"= {value!r}: must be finite"))
        ends_finite = all(v is not None and math.isfinite(v) for v in (self.low, self.high))
        if ends_finite and not self.low < self.high:  # a non-finite end is refused above, once
            problems.append((f"{path}.high", f"= {self.high!r}: must be greater than low = {self.low!r}"))
        return problems

    def bounds(self) -> list[tuple[str, float]]:
        """``(key, value)`` pairs every drawn value lies within or equals (checked against the factor's range)."""
        if self.kind == "values":
            return [(f"values.{i}", v) for i, v in enumerate(self.values)]
        if self.kind == "uniform":
            return [("low", self.low), ("high", self.high)]
        if self.kind == "normal":
            return [(key, getattr(self, key)) for key in ("low", "high") if getattr(self, key) is not None]
        return []

    def transform(self, uniforms: np.ndarray, whole: bool = False) -> np.ndarray:
        """Values of the factor at these uniforms on [0, 1) (inverse CDF).

        ``whole``: the factor is a count (an integer field such as ``n_cones``), whose ``low``/``high``
        draw each whole number from ``low`` to ``high`` (both included) with equal probability.
        """
        kind = self.kind
        if kind == "values":
            choices = self.value_array()
            return choices[np.minimum((uniforms * choices.size).astype(np.int64), choices.size - 1)]
        if kind == "uniform" and whole:
            return np.minimum(np.floor(self.low + uniforms * (self.high - self.low + 1.0)), self.high)
        if kind == "uniform":
            return self.low + uniforms * (self.high - self.low)
        if kind == "uniform01":
            return uniforms.copy()
        a, b = self.standardised_bounds()
        if a <= 0.0 <= b:  # the mean inside [low, high]: the truncation keeps at least the mass of one half
            with np.errstate(divide="ignore"):
                z = special.ndtri(special.ndtr(a) + uniforms * (special.ndtr(b) - special.ndtr(a)))
        else:
            z = _tail_inverse_cdf(a, b, uniforms)
        values = self.mean + self.std * z
        if self.low is not None or self.high is not None:  # rounding only: z lies in [a, b]
            values = np.clip(values, -np.inf if self.low is None else self.low, np.inf if self.high is None else self.high)
        return values

    def value_array(self) -> np.ndarray:
        """The listed values as an array: float64, or objects (strings) for a categorical factor."""
        return np.asarray(self.values, dtype=object if self.categorical else float)

    def standardised_bounds(self) -> tuple[float, float]:
        """A normal factor's ``((low - mean) / std, (high - mean) / std)``, infinite where an end is open."""
        with np.errstate(over="ignore"):
            a = -math.inf if self.low is None else float(np.float64(self.low - self.mean) / self.std)
            b = math.inf if self.high is None else float(np.float64(self.high - self.mean) / self.std)
        return a, b

    def truncation_problems(self, path) -> list[tuple[str, str]]:
        """A truncated normal whose interval lies so far in a tail that even its log probability underflows."""
        if self.kind != "normal" or self.mean is None or self.std is None or (self.low is None and self.high is None):
            return []
        a, b = self.standardised_bounds()
        if a <= 0.0 <= b:
            return []
        near = min(abs(a), abs(b))
        if math.isfinite(special.log_ndtr(-near)):
            return []
        side, end = ("low", self.low) if a > 0.0 else ("high", self.high)
        return [(f"{path}.{side}", f"= {end!r}: lies {near:.3g} standard deviations from mean = {self.mean!r}; the "
                                   "truncated normal keeps no mass a float64 can hold (give a mean inside [low, high], "
                                   "a larger std or a uniform factor)")]


def _tail_inverse_cdf(a: float, b: float, uniforms: np.ndarray) -> np.ndarray:
    """Inverse CDF of the standard normal truncated to ``[a, b]`` lying on one side of 0, at ``uniforms``.

    Far in a tail the probabilities ``Phi(a)``, ``Phi(b)`` underflow or round to 1 (with the mean at
    10000 and std 1, ``[300, 500]`` gives 0 and 0, and every draw would land on one end); their
    logarithms do not. The upper tail is reflected onto the lower (``Phi(-z) = 1 - Phi(z)``), and
    ``p = Phi(a) + u (Phi(b) - Phi(a))`` is taken as ``log p = log Phi(b) + log1p((1 - u) expm1(log Phi(a) -
    log Phi(b)))``, inverted by :func:`scipy.special.ndtri_exp`. Increasing in ``u`` on either side.
    """
    flip = a > 0.0
    low, high = (-b, -a) if flip else (a, b)  # high < 0: the end nearer the mean
    log_low, log_high = special.log_ndtr(low), special.log_ndtr(high)
    share = 1.0 - uniforms if not flip else uniforms  # of the mass between the near end and the point
    with np.errstate(divide="ignore"):
        z = special.ndtri_exp(log_high + np.log1p(share * np.expm1(log_low - log_high)))
    return -z if flip else z


class Design(_Section):
    """Grid and Monte-Carlo settings."""

    grid: bool = Field(default=True, description="Cross the factors given as values lists full-factorially (true) or draw from them (false).")
    samples: int = Field(default=1, ge=1, le=100_000_000, json_schema_extra={"unit": "1"}, description="Samples per cell (shift and grid combination) [-].")
    seed: int = Field(default=0, ge=0, json_schema_extra={"unit": "1"}, description="Seed of the random stream and of the Sobol' design's scrambling [-].")
    drag_surrogate: Literal["auto", "off", "on"] = Field(
        default="auto", description="The engine's drag from a Chebyshev surrogate of each drag case (docs/sweeps.md, "
        "Drag surrogate): auto where the design repeats a case often enough for its build to pay, off never, on always.")


#: Largest base sample count of a Saltelli design (a cell then holds up to N (2D + 2) runs).
MAX_SOBOL_N = 1 << 20


class Sampling(_Section):
    """How the random factors are sampled: independent random draws, or a Saltelli design for Sobol' indices."""

    method: Literal["random", "sobol"] = Field(default="random", description="random: independent draws (design.samples "
                                               "per cell); sobol: a Saltelli design of n (2D + 2) samples per cell.")
    n: int | None = Field(default=None, ge=2, le=MAX_SOBOL_N, json_schema_extra={"unit": "1"}, description="Base sample count N of the Sobol' design, a "
                          "power of two [-].")


class Study(_Section):
    """A design study (see the module docstring)."""

    name: str = Field("", max_length=NAME_CHARS, description=f"Name of the study (free text, at most {NAME_CHARS} characters).")
    description: str = Field("", max_length=5000, description="Free text (at most 5000 characters).")
    transmission: str = Field("reference", description="Transmission file, relative to the study file, or 'reference' "
                              "for the bundled one.")
    shifts: list[str] | Literal["adjacent"] = Field("adjacent", description="Shifts 'FROM-TO' (e.g. '4-3'), or 'adjacent' "
                                                    "for every shift between neighbouring gears.")
    factors: dict[str, Factor] = Field({}, description="Varied quantities, keyed by name: temperature_c [°C], "
                                       "output_speed_rpm, engine_speed_rpm [rpm], vehicle_speed_kmh [km/h], "
                                       "sleeve_force_n [N], dog_alignment [-], or a transmission field's path "
                                       "(its unit and plausible range: the transmission file reference).")
    design: Design = Field(Design(), description="Grid and Monte-Carlo settings.")
    sampling: Sampling = Field(Sampling(), description="Independent draws or a Saltelli design for Sobol' indices.")
    metrics: list[str] | None = Field(None, description="Metrics kept per run (names of ShiftResult.metrics, or 'all'); "
                                      "a default set when omitted.")
    chunk_size: int = Field(default=1000, ge=1, le=MAX_CHUNK_SIZE, json_schema_extra={"unit": "1"}, description="Runs per result file (chunk) [-].")
    # below 1e-12 the integrator cannot step (float64 resolves 2e-16 of a value)
    rtol: float = Field(default=RTOL["compiled"], ge=1e-12, le=1e-3, json_schema_extra={"unit": "1"}, description="Relative tolerance of the integrator [-].")
    time_limit_s: float = Field(default=0.5, ge=1e-3, le=10.0, json_schema_extra={"unit": "s"}, description="A run not engaged by then ends as timeout [s].")

    @field_validator("name", "description", "transmission", "shifts", "metrics")
    @classmethod
    def _printable(cls, value, info):
        """No control characters in text a summary or a report prints (a name no line break either)."""
        return checked_value(cls.__pydantic_fields__[info.field_name], value)

    _base_dir: Path = PrivateAttr(default_factory=Path.cwd)
    _path: Path | None = PrivateAttr(default=None)
    _transmission: Transmission | None = PrivateAttr(default=None)
    _shifts: list[str] | None = PrivateAttr(default=None)
    _saltelli: np.ndarray | None = PrivateAttr(default=None)

    # -- construction

    @classmethod
    def from_dict(cls, data: dict, base_dir=None) -> "Study":
        """Validate ``data``; raise :class:`StudyError` naming every bad field path."""
        try:
            study = cls.model_validate(data)
        except ValidationError as error:
            raise StudyError(pydantic_problems(error)) from None
        study._base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
        problems = study._problems()
        if problems:
            raise StudyError(problems)
        return study

    def to_dict(self) -> dict:
        return self.model_dump(mode="json", exclude_none=True)

    # -- what the study refers to

    def load_transmission(self) -> Transmission:
        """The study's transmission (cached)."""
        if self._transmission is None:
            path = self.transmission_path()
            self._transmission = reference_transmission() if path is None else Transmission.from_toml(path)
        return self._transmission

    @property
    def path(self) -> Path | None:
        """The study file this study was read from (``None`` when built from a dict)."""
        return self._path

    def transmission_path(self) -> Path | None:
        """The transmission file the study reads (``None`` for the bundled reference)."""
        if self.transmission == "reference":
            return None
        path = Path(self.transmission)
        return path if path.is_absolute() else self._base_dir / path

    def shift_list(self) -> list[str]:
        """The shifts as ``"engaged-target"``, resolved once (a long list costs seconds to resolve)."""
        if self._shifts is None:
            transmission = self.load_transmission()
            if self.shifts == "adjacent":
                self._shifts = transmission.adjacent_shifts()
            else:
                pairs = {name: transmission.shift_pair(name) for name in dict.fromkeys(self.shifts)}
                self._shifts = [f"{pairs[name][0]}-{pairs[name][1]}" for name in self.shifts]
        return self._shifts

    @property
    def transmission_fields(self) -> list[str]:
        return [name for name in self.factors if name not in SCALAR_FACTORS]

    @property
    def operating_point(self) -> str:
        """The factor that sets the operating point (``output_speed_rpm`` unless the study varies another)."""
        return next((name for name in OPERATING_POINTS if name in self.factors), "output_speed_rpm")

    @property
    def grid_factors(self) -> list[str]:
        return [name for name, f in self.factors.items() if f.kind == "values" and self.design.grid]

    @property
    def random_factors(self) -> list[str]:
        return [name for name in self.factors if name not in self.grid_factors]

    def kept_metrics(self) -> list[str]:
        chosen = list(DEFAULT_METRICS if self.metrics is None else
                      (METRIC_NAMES if self.metrics == ["all"] else self.metrics))
        return [m for m in METRIC_NAMES if m in set(chosen) | set(REQUIRED_METRICS)]

    @property
    def n_cells(self) -> int:
        count = len(self.shift_list())
        for name in self.grid_factors:
            count *= len(self.factors[name].values)
        return count

    @property
    def samples_per_cell(self) -> int:
        """``design.samples``, or ``N (2D + 2)`` for a Sobol' design of ``D`` random factors."""
        if self.sampling.method == "sobol":
            return self.sampling.n * (2 * len(self.random_factors) + 2)
        return self.design.samples

    def saltelli_uniforms(self) -> np.ndarray:
        """The Saltelli design on the unit hypercube, one row per sample of a cell, one column per
        random factor (SALib's ``sobol.sample`` with second-order rows, scrambled with the seed; cached)."""
        if self._saltelli is None:
            from SALib.sample import sobol as sobol_sample

            problem = self.salib_problem()
            self._saltelli = sobol_sample.sample(problem, self.sampling.n, calc_second_order=True, scramble=True,
                                                 seed=self.design.seed)
        return self._saltelli

    def salib_problem(self) -> dict:
        """The random factors as a SALib problem on uniforms: what a factor's value is, its transform decides."""
        names = self.random_factors
        return {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}

    @property
    def n_runs(self) -> int:
        return self.n_cells * self.samples_per_cell

    @property
    def n_chunks(self) -> int:
        return -(-self.n_runs // self.chunk_size)

    def size_problems(self, allow_large: bool = False) -> list[tuple[str, str]]:
        """Why the study is too large to run (empty when it is not); arithmetic only, nothing is built.

        Above :data:`MAX_RUNS` runs a study runs only when asked for (``allow_large``); above
        :data:`MAX_CHUNKS` chunks never (a larger ``chunk_size`` fixes it).
        """
        runs, chunks = self.n_runs, self.n_chunks
        cells = f"{len(self.shift_list()):,} shifts"
        for name in self.grid_factors:
            cells += f" × {len(self.factors[name].values):,} ({name})"
        size = f"{runs:,} runs ({cells} × {self.samples_per_cell:,} samples)"
        if runs > MAX_RUNS and not allow_large:
            return [("design", f"the study holds {size}, more than the {MAX_RUNS:,} allowed without --allow-large; "
                               "pass --allow-large (allow_large=True) if you mean it")]
        largest = MAX_CHUNKS * MAX_CHUNK_SIZE
        if runs > largest:
            return [("design", f"the study holds {size}, more than the {largest:,} a results folder can hold "
                               f"({MAX_CHUNKS:,} chunks of {MAX_CHUNK_SIZE:,}); split it into smaller studies")]
        if chunks > MAX_CHUNKS:
            return [("chunk_size", f"= {self.chunk_size}: {size} make {chunks:,} chunks, more than {MAX_CHUNKS:,}; "
                                   f"raise chunk_size to at least {-(-runs // MAX_CHUNKS):,}")]
        return []

    def fingerprint(self) -> str:
        """SHA-256 of the study and of the transmission it resolves to: what a resume must match."""
        payload = {"study": self.to_dict(), "transmission": self.load_transmission().to_dict()}
        payload["study"].pop("transmission", None)
        if self.design.drag_surrogate == "auto":  # the default: as before the option, so older folders resume
            del payload["study"]["design"]["drag_surrogate"]
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()

    # -- samples

    def samples(self, start: int, stop: int) -> dict[str, np.ndarray]:
        """Factor values of samples ``start .. stop - 1``: ``{"sample", "shift", factor names...}``.

        ``shift`` holds indices into :meth:`shift_list`. Scalar factors the study does not vary
        hold their defaults (NaN for the sleeve force: the transmission's).
        """
        index = np.arange(start, stop, dtype=np.int64)
        cell = index // self.samples_per_cell
        shape = [len(self.shift_list())] + [len(self.factors[name].values) for name in self.grid_factors]
        position = np.unravel_index(cell, shape)
        out = {"sample": index, "shift": position[0].astype(np.int64)}
        for name, where in zip(self.grid_factors, position[1:]):
            out[name] = self.factors[name].value_array()[where]
        randoms = self.random_factors
        if randoms and self.sampling.method == "sobol":
            uniforms = self.saltelli_uniforms()[index % self.samples_per_cell]
            for column, name in enumerate(randoms):
                out[name] = self.factors[name].transform(uniforms[:, column], whole=Transmission.is_count(name))
        elif randoms:
            uniforms = np.empty((index.size, len(randoms)))
            for block in range(start // BLOCK, (stop - 1) // BLOCK + 1 if stop > start else start // BLOCK):
                rows = np.random.default_rng([self.design.seed, block]).random((BLOCK, len(randoms)))
                low, high = max(start, block * BLOCK), min(stop, (block + 1) * BLOCK)
                uniforms[low - start: high - start] = rows[low - block * BLOCK: high - block * BLOCK]
            for column, name in enumerate(randoms):
                out[name] = self.factors[name].transform(uniforms[:, column], whole=Transmission.is_count(name))
        for name, default in SCALAR_DEFAULTS.items():
            if name not in out:
                out[name] = np.full(index.size, np.nan if default is None else default)
        return out

    # -- validation beyond types

    def _sampling_problems(self) -> list[tuple[str, str]]:
        if self.sampling.method != "sobol":
            if self.sampling.n is not None:
                return [("sampling.n", "only a sobol design takes n; write method = \"sobol\" or drop n")]
            return []
        problems = []
        n = self.sampling.n
        if n is None:
            problems.append(("sampling.n", "missing; a sobol design needs n, a power of two such as 256"))
        elif n & (n - 1):
            problems.append(("sampling.n", f"= {n}: must be a power of two (2, 4, ..., {MAX_SOBOL_N:,}) for a balanced Sobol' design"))
        if "samples" in self.design.model_fields_set and self.design.samples != 1:  # the results' copy writes 1
            problems.append(("design.samples", "not allowed with a sobol design: it holds n (2D + 2) samples per cell"))
        if not self.random_factors:
            problems.append(("sampling.method", "= \"sobol\": needs at least one random factor (a range, a distribution, "
                                                "or values with grid = false)"))
        return problems

    def _problems(self) -> list[tuple[str, str]]:
        problems = self._sampling_problems()
        try:
            transmission = self.load_transmission()
        except TransmissionError as error:
            return [("transmission", f"= {echo_path(self.transmission)}: {line}") for line in str(error).splitlines()[:MAX_PROBLEMS]]
        if self.shifts != "adjacent":
            if not self.shifts:
                problems.append(("shifts", "empty; list shifts such as '4-3' or write \"adjacent\""))
            refused: dict[str, str] = {}  # each distinct name resolved once
            for name in dict.fromkeys(self.shifts):
                try:
                    transmission.shift_pair(name)
                except TransmissionError as error:
                    refused[name] = error.problems[0][1]
            for i, shift in enumerate(self.shifts):
                if shift in refused:
                    problems.append((f"shifts.{i}", f"= {shift!r}: {refused[shift]}"))
        low_t, high_t = transmission.fluid.valid_range_c
        points = [name for name in OPERATING_POINTS if name in self.factors]
        if len(points) > 1:
            problems.append((f"factors.{points[1]}", f"one operating point only: {' and '.join(points)} are both factors"))
        for name, factor in self.factors.items():
            path = f"factors.{name}"
            shape = factor.shape_problems(path)
            problems += shape
            if shape:
                continue
            named = _categorical_problems(path, name, factor)
            problems += named
            if named:
                continue
            if factor.kind == "normal":
                problems += factor.truncation_problems(path)
                scalar = SCALAR_FACTORS.get(name) or (low_t, high_t, "°C")
                problems += _spread_problems(path, factor, scalar[:2] if name in SCALAR_FACTORS else Transmission.plausible_range(name))
            if name in SCALAR_FACTORS:
                if name == "dog_alignment":
                    checks = [(k, v, 0.0 <= v < 1.0 if not k == "high" else 0.0 < v <= 1.0, "must be in [0, 1), a fraction of the tooth pitch")
                              for k, v in factor.bounds()]
                else:
                    low, high, unit = SCALAR_FACTORS[name] or (low_t, high_t, "°C")
                    allowed = f"must be between {low:g} and {high:g} {unit}".rstrip()
                    if name == "temperature_c":
                        allowed += " (the fluid table's validity range)"
                    checks = [(k, v, low <= v <= high, allowed) for k, v in factor.bounds()]
                for key, value, ok, allowed in checks:
                    if not ok:
                        problems.append((f"{path}.{key}", f"= {value!r}: {allowed}"))
                if name == "dog_alignment" and factor.kind == "normal":
                    problems.append((f"{path}.distribution", "a normal alignment is not a fraction of the pitch; use uniform01, low/high or values"))
                continue
            if Transmission.is_count(name):
                count = _count_problems(path, name, factor)
                problems += count
                if count:
                    continue
            representative = [v for _, v in factor.bounds()] or [factor.mean]
            try:
                transmission.with_values({name: representative[0]})
            except TransmissionError as error:
                if any("names no field" in message or "unknown field" in message for _, message in error.problems):
                    problems.append((path, "names no factor (temperature_c, sleeve_force_n, output_speed_rpm, engine_speed_rpm, vehicle_speed_kmh, dog_alignment) and no field of the transmission file"))
                    continue
            for key, value in factor.bounds():
                try:
                    transmission.with_values({name: value})
                except TransmissionError as error:
                    problems.append((f"{path}.{key}", f"= {value!r}: the transmission refuses it ({'; '.join(str(error).splitlines())})"))
        if self.metrics is not None and self.metrics != ["all"]:
            for i, metric in enumerate(self.metrics):
                if metric not in METRIC_NAMES:
                    problems.append((f"metrics.{i}", f"= {metric!r}: not a metric; choose from {', '.join(METRIC_NAMES)} (or [\"all\"])"))
        return problems


def _categorical_problems(path, name, factor) -> list[tuple[str, str]]:
    """A list of names: only for a transmission field that takes one of a set of names, and each one of them;
    and such a field takes names only."""
    if not factor.categorical:
        choices = None if name in SCALAR_FACTORS else Transmission.choices(name)
        if choices is None:
            return []
        key, value = (factor.bounds() or [("distribution", factor.distribution)])[0]
        return [(f"{path}.{key}", f"= {value!r}: {name.rsplit('.', 1)[-1]} takes a name; give values = [...] of "
                                  f"{', '.join(choices)}")]
    if name in SCALAR_FACTORS:
        return [(f"{path}.values", f"= {factor.values!r}: {name} is a number; give numbers")]
    choices = Transmission.choices(name)
    if choices is None:
        if Transmission._field_of(name) is None:
            return [(path, "names no factor (temperature_c, sleeve_force_n, output_speed_rpm, engine_speed_rpm, "
                           "vehicle_speed_kmh, dog_alignment) and no field of the transmission file")]
        return [(f"{path}.values", f"= {factor.values!r}: {name.rsplit('.', 1)[-1]} is a number; names are for a field "
                                   "that takes a name (such as gears.*.synchroniser.cone_material)")]
    return [(f"{path}.values.{i}", f"= {value!r}: must be one of {', '.join(choices)}")
            for i, value in enumerate(factor.values) if value not in choices]


def _count_problems(path, name, factor) -> list[tuple[str, str]]:
    """A factor on an integer field (a count): whole numbers only, so no normal and whole ends of a range."""
    if factor.kind in ("normal", "uniform01"):
        return [(f"{path}.distribution", f"= {factor.distribution!r}: {name} is a whole number (a count), which a "
                                         f"{factor.distribution} distribution does not draw; give low and high (each whole "
                                         "number between them equally likely) or values = [...]")]
    if factor.kind == "uniform":
        return [(f"{path}.{key}", f"= {value!r}: must be a whole number ({name} is a count; low and high draw each "
                                  "whole number from low to high, both included)")
                for key, value in factor.bounds() if not float(value).is_integer()]
    return []


def _spread_problems(path, factor, plausible) -> list[tuple[str, str]]:
    """A normal factor's std wider than the field's whole plausible range draws mostly refused values."""
    if plausible is None or factor.std is None:
        return []
    width = plausible[1] - plausible[0]
    if factor.std > width:
        return [(f"{path}.std", f"= {factor.std:g}: must be at most {width:g}, the width of the field's plausible range "
                                f"[{plausible[0]:g}, {plausible[1]:g}]")]
    return []


def example_study_path() -> Path:
    """The bundled example study (``data/example_study.toml``): a file to copy and edit."""
    from importlib import resources

    return Path(str(resources.files("dctsync") / "data" / "example_study.toml"))


def load_study(path, what: str = "") -> Study:
    """Read and validate a study file; raise :class:`StudyError` (a ``ValueError``) naming each bad field path.

    ``what`` (``"STUDY"``) names where the path came from in a refusal of the file itself."""
    path = Path(path)
    empty = ("a study file says what to run: its shifts, factors and design (dctsync schema --file study; "
             "the bundled example_study.toml is an example)")
    study = Study.from_dict(read_toml(path, StudyError, what, empty), base_dir=path.resolve().parent)
    study._path = path.resolve()
    return study
