"""Robust nonlinear least squares of transmission fields to measurement files: :func:`fit`.

The statistics, in order (docs/fit.md explains them for users):

1. **Residuals and weights.** Every measured column of every file is a *group* (a spin-down's speeds, a shift
   trace's speeds and its travel). A residual is ``(measured - model) / sigma_g``, ``sigma_g`` the group's noise
   scale, so that files of different units and noise weigh by their information. ``sigma_g`` is estimated twice:
   first without the model, from second differences of the samples ordered along their abscissa (time, or slip
   within one temperature and flow: ``1.4826 MAD(d) / sqrt(6)``, ``d = y[i+1] - 2 y[i] + y[i-1]``; Gasser et al.
   1986, *Biometrika* 73, 625), then from the residuals of that first fit (``1.4826 MAD``, inflated by
   ``sqrt(n_g / (n_g - p n_g / n))`` for the parameters the group's share of the data paid), and the fit is
   repeated with the second scales. A file with one group is weighted by its own noise only, so its estimate
   does not depend on the first scale at all.
2. **Loss.** :data:`DEFAULT_LOSS` ``"huber"`` with ``f_scale`` :data:`HUBER_K` = 1.345 on the normalised
   residuals (95 % efficient for Gaussian noise, bounded influence for outliers; Huber 1981), or any loss of
   :func:`scipy.optimize.least_squares` (``"linear"`` is ordinary least squares).
3. **Starts.** The parameters are scaled to [0, 1] inside their bounds (:mod:`dctsync.fit.parameters`); the
   first start is the transmission's own values, the others a Latin hypercube of the bounds drawn with ``seed``.
   The best minimum is kept; starts that end at another minimum are reported.
4. **Standard errors.** ``cov = c (J^T J)^-1``, ``J`` the Jacobian of the normalised residuals in the scaled
   parameters at the optimum (central differences), ``c = [sum psi^2 / (n - p)] / [sum psi' / n]^2`` the
   residual variance of an M-estimator (Huber 1981, section 7.6; ``c = s^2`` for the linear loss); errors in
   each field's unit by the chain rule through the scale.
5. **Intervals.** 95 % profile-likelihood intervals: the values of each parameter at which the objective,
   minimised over all the others, rises by ``F(0.95; 1, n - p) [sum psi^2 / (n - p)] / [sum psi' / n]`` above its
   minimum (for the linear loss the classical F-profile, ``F s^2``; for a robust loss the scaling of Ronchetti's
   rho-test, which makes the profile agree with the covariance above where the objective is quadratic).
   Profiles follow curvature and bounds the Jacobian does not; an interval that meets a bound says so.
6. **Identifiability.** A warning names each pair whose correlation reaches :data:`CORRELATION_LIMIT` in
   magnitude, and any direction in which the column-normalised ``J^T J`` has an eigenvalue below
   :data:`SINGULAR_LIMIT` (its two largest parameters): the data do not tell those apart, and their separate
   values and errors mean little.
"""

from __future__ import annotations

import datetime
import math
import time
from dataclasses import dataclass

import numpy as np

from dctsync._config import ConfigError, echo
from dctsync.fit import predictions
from dctsync.fit.measurements import ABSCISSA, Measurement, MeasurementError, read_measurement
from dctsync.fit.parameters import FitParameter, ParameterError, fit_parameter, parse_parameter

LOSSES = ("huber", "soft_l1", "cauchy", "arctan", "linear")
DEFAULT_LOSS = "huber"
#: Huber's tuning constant on residuals normalised by their noise scale.
HUBER_K = 1.345
#: |correlation| at or above which two parameters are reported as not separately identifiable.
CORRELATION_LIMIT = 0.98
#: Smallest eigenvalue of the column-normalised J^T J (1 on its diagonal) below which the data leave a
#: direction of the parameters undetermined.
SINGULAR_LIMIT = 1e-8
#: Finite-difference step in the scaled parameters, by measurement kind (a shift trace's events move in steps).
FD_STEP = {"clutch_drag": 1e-6, "spin_down": 1e-5, "shift_trace": 1e-4}
#: Half-width of a nuisance start speed's bounds: this share of the first measured speed, at least 50 rpm.
START_SPEED_SPAN = 0.1
#: Largest number of starts, and of evaluations of one start (times the number of parameters + 1).
MAX_STARTS = 64
MAX_EVALUATIONS_PER_PARAMETER = 100
#: Residual of a candidate the transmission refuses (cross-field checks): large, finite, so the search turns back.
REFUSED_RESIDUAL = 1e3
#: Tolerance of the profiles' inner fits, and how closely an interval's end is found (share of the standard error).
PROFILE_TOLERANCE = 1e-8
PROFILE_END_SHARE = 0.002
#: Confidence of the intervals.
CONFIDENCE = 0.95
#: Noise scale of a group whose samples carry none (exact, synthetic data), relative to its largest value.
NOISE_FLOOR = 1e-9


@dataclass(frozen=True)
class Nuisance:
    """A value the fit needs but the transmission does not hold: a trace's start speed [rpm]."""

    name: str
    measurement: int
    centre: float
    half_width: float
    unit: str = "rpm"

    def from_scaled(self, u: float) -> float:
        return self.centre + (2.0 * u - 1.0) * self.half_width

    def to_scaled(self, value: float) -> float:
        return 0.5 * ((value - self.centre) / self.half_width + 1.0)

    def slope(self, u: float) -> float:
        return 2.0 * self.half_width


class _Problem:
    """The residual function of one fit and what it needs (parameters, nuisances, groups and their scales)."""

    def __init__(self, transmission, parameters, measurements, nuisances):
        self.transmission, self.parameters, self.measurements, self.nuisances = transmission, parameters, measurements, nuisances
        self.groups = [(index, channel) for index, m in enumerate(measurements) for channel in m.channels]
        self.sizes = [measurements[index].rows for index, _ in self.groups]
        self.measured = [measurements[index].columns[channel] for index, channel in self.groups]
        self.scales = np.ones(len(self.groups))
        self.step = max(FD_STEP[m.kind] for m in measurements)
        self.evaluations = 0
        self.refused = 0

    @property
    def size(self) -> int:
        return len(self.parameters) + len(self.nuisances)

    def variant(self, u):
        updates = {p.path: p.from_scaled(float(x)) for p, x in zip(self.parameters, u)}
        return self.transmission.with_values(updates) if updates else self.transmission

    def predictions(self, u):
        """Model values of each group at ``u``; raises the transmission's refusal of the candidate."""
        variant = self.variant(u)
        starts = {n.measurement: n.from_scaled(float(x)) for n, x in zip(self.nuisances, u[len(self.parameters):])}
        out = {}
        for index, m in enumerate(self.measurements):
            out.update({(index, channel): values for channel, values in
                        predictions.predict(variant, m, starts.get(index)).items()})
        return [out[group] for group in self.groups]

    def raw(self, u):
        """Residuals measured minus model, per group, in the file's units (None if the candidate is refused)."""
        self.evaluations += 1
        try:
            predicted = self.predictions(u)
        except (ConfigError, ValueError):
            self.refused += 1
            return None
        return [measured - model for measured, model in zip(self.measured, predicted)]

    def __call__(self, u):
        raw = self.raw(np.asarray(u, dtype=float))
        if raw is None:
            return np.full(sum(self.sizes), REFUSED_RESIDUAL)
        residuals = np.concatenate([r / s for r, s in zip(raw, self.scales)])
        return np.where(np.isfinite(residuals), residuals, REFUSED_RESIDUAL)


def difference_noise(measurement: Measurement, channel: str) -> float:
    """Noise scale of a measured column from second differences along its abscissa (step 1 of the module)."""
    values = measurement.columns[channel]
    order_by = measurement.columns[ABSCISSA[measurement.kind]]
    if measurement.kind == "clutch_drag":  # within one pack, temperature and flow, along the slip
        keys = [measurement.text["pack"], measurement.columns["temperature_c"]]
        if "supply_flow_l_min" in measurement.columns:
            keys.append(measurement.columns["supply_flow_l_min"])
        order = np.lexsort([order_by, *keys[::-1]])
        keyed = np.stack([np.unique(k, return_inverse=True)[1].reshape(-1) for k in keys])[:, order]
        same = np.all(keyed[:, 2:] == keyed[:, :-2], axis=0) & np.all(keyed[:, 1:-1] == keyed[:, :-2], axis=0)
    else:
        order = np.argsort(order_by, kind="stable")
        same = np.ones(max(values.size - 2, 0), dtype=bool)
    y = values[order]
    d = (y[2:] - 2.0 * y[1:-1] + y[:-2])[same]
    floor = NOISE_FLOOR * max(float(np.max(np.abs(values))), 1e-12)
    if d.size < 3:
        return max(float(np.std(values)), floor)
    return max(1.4826 * float(np.median(np.abs(d - np.median(d)))) / math.sqrt(6.0), floor)


def residual_noise(raw: np.ndarray, parameters_share: float, values: np.ndarray) -> float:
    """Noise scale from a group's residuals (step 1, second estimate)."""
    n = raw.size
    inflation = math.sqrt(n / max(n - parameters_share, 1.0))
    floor = NOISE_FLOOR * max(float(np.max(np.abs(values))), 1e-12)
    return max(1.4826 * float(np.median(np.abs(raw - np.median(raw)))) * inflation, floor)


def psi_terms(r: np.ndarray, loss: str, k: float):
    """``(psi, psi')`` of the loss at normalised residuals ``r`` (``rho`` scaled so that ``rho ~ r^2`` near 0)."""
    z = (r / k) ** 2
    if loss == "linear":
        return r, np.ones_like(r)
    if loss == "huber":
        inside = np.abs(r) <= k
        return np.clip(r, -k, k), inside.astype(float)
    if loss == "soft_l1":
        return r / np.sqrt(1.0 + z), (1.0 + z) ** -1.5
    if loss == "cauchy":
        return r / (1.0 + z), (1.0 - z) / (1.0 + z) ** 2
    return r / (1.0 + z * z), (1.0 - 3.0 * z * z) / (1.0 + z * z) ** 2  # arctan


def objective(r: np.ndarray, loss: str, k: float) -> float:
    """``sum k^2 rho((r / k)^2)``: twice scipy's cost, ``sum r^2`` for the linear loss."""
    z = (r / k) ** 2
    rho = {"linear": z, "huber": np.where(z <= 1.0, z, 2.0 * np.sqrt(z) - 1.0), "soft_l1": 2.0 * (np.sqrt(1.0 + z) - 1.0),
           "cauchy": np.log1p(z), "arctan": np.arctan(z)}[loss]
    return float(k * k * np.sum(rho))


def _least_squares(problem, u0, loss, k, free=None, fixed=None, max_nfev=None, tolerance=1e-10):
    """scipy.optimize.least_squares of ``problem`` from ``u0`` in [0, 1]; ``free`` (indices) moves only those, the
    rest held at ``fixed``. Returns ``(u, objective)``."""
    from scipy.optimize import least_squares

    u0 = np.asarray(u0, dtype=float)
    free = np.arange(u0.size) if free is None else np.asarray(free)
    base = u0.copy() if fixed is None else np.asarray(fixed, dtype=float).copy()

    def residuals(x):
        full = base.copy()
        full[free] = x
        return problem(full)

    if free.size == 0:
        return base, objective(problem(base), loss, k)
    start = np.clip(u0[free], 1e-9, 1.0 - 1e-9)
    result = least_squares(residuals, start, bounds=(0.0, 1.0), loss=loss, f_scale=k, diff_step=problem.step,
                           x_scale=1.0, xtol=tolerance, ftol=tolerance, gtol=tolerance,
                           max_nfev=max_nfev or MAX_EVALUATIONS_PER_PARAMETER * (free.size + 1))
    full = base.copy()
    full[free] = result.x
    return full, 2.0 * float(result.cost)  # = objective(): scipy's cost is half of it


def jacobian(problem, u: np.ndarray) -> np.ndarray:
    """Central differences of the normalised residuals in the scaled parameters (one-sided at a bound)."""
    h = max(problem.step, 1e-6) * 10.0
    columns = []
    for j in range(u.size):
        up, down = u.copy(), u.copy()
        up[j], down[j] = min(u[j] + h, 1.0), max(u[j] - h, 0.0)
        columns.append((problem(up) - problem(down)) / (up[j] - down[j]))
    return np.column_stack(columns)


def _covariance(J: np.ndarray, r: np.ndarray, loss: str, k: float):
    """``(cov, c, m)``: the M-estimator covariance in the scaled parameters, its residual variance ``c`` and the
    mean slope ``m = sum psi' / n`` of the loss's influence function."""
    n, p = J.shape
    psi, dpsi = psi_terms(r, loss, k)
    mean_dpsi = max(float(np.sum(dpsi)) / n, 1e-12)
    c = float(np.sum(psi * psi)) / max(n - p, 1) / mean_dpsi ** 2
    information = J.T @ J
    try:
        inverse = np.linalg.inv(information)
    except np.linalg.LinAlgError:
        # a field without effect (a zero column) is not known exactly but not at all: its variance is infinite and
        # its covariances undefined (the pseudo-inverse would give it 0, a standard error of 0: a false precision)
        live = np.linalg.norm(J, axis=0) > 0.0
        inverse = np.full((p, p), np.nan)
        inverse[np.ix_(live, live)] = np.linalg.pinv(information[np.ix_(live, live)])
        inverse[~live, ~live] = np.inf
    return c * inverse, c, mean_dpsi


def identifiability_warnings(J: np.ndarray, names: list[str], correlation: np.ndarray, nuisances=()) -> list[str]:
    """The warnings of step 6 of the module docstring; ``nuisances`` names the start speeds among ``names``."""
    warnings = []
    p = len(names)
    for i in range(p):
        for j in range(i + 1, p):
            if abs(correlation[i, j]) >= CORRELATION_LIMIT:
                advice = ("its interval includes what the start speed leaves open: samples before the sleeve moves (or a "
                          "measured start speed) narrow it" if names[j] in nuisances else
                          "measure where they act differently, or fit one of them")
                warnings.append(f"{names[i]} and {names[j]} are not separately identifiable from these data: correlation "
                                f"{correlation[i, j]:+.3f} (|r| >= {CORRELATION_LIMIT:g}); only a combination of them is "
                                f"determined, not each value ({advice})")
    norms = np.linalg.norm(J, axis=0)
    for j in np.flatnonzero(norms == 0.0):
        warnings.append(f"{names[j]} has no effect on these data: it cannot be fitted from them")
    live = norms > 0.0
    if live.sum() >= 2:
        normalised = J[:, live] / norms[live]
        values, vectors = np.linalg.eigh(normalised.T @ normalised)
        live_names = [name for name, alive in zip(names, live) if alive]
        for value, vector in zip(values, vectors.T):
            if value < SINGULAR_LIMIT:
                a, b = np.argsort(-np.abs(vector))[:2]
                pair = f"{live_names[a]} and {live_names[b]}"
                if not any(pair in w for w in warnings):
                    warnings.append(f"{pair} are not separately identifiable from these data: J^T J is near singular "
                                    f"(eigenvalue {value:.2g} of its normalised form, below {SINGULAR_LIMIT:g})")
    return warnings


def _profile(problem, u_best, best, j, se_u, threshold, loss, k, progress):
    """The 95 % profile interval of parameter ``j`` in scaled coordinates: ``(low, high, low_at_bound, high_at_bound)``."""
    from scipy.optimize import brentq

    others = np.array([i for i in range(u_best.size) if i != j])
    warm = {u_best[j]: u_best.copy()}  # inner optimum by profiled value: each solve starts from the nearest

    def rise(t):
        fixed = warm[min(warm, key=lambda key: abs(key - t))].copy()
        fixed[j] = t
        u, value = _least_squares(problem, fixed, loss, k, free=others, fixed=fixed, tolerance=PROFILE_TOLERANCE)
        warm[t] = u
        return value - best - threshold

    ends = []
    for direction in (-1.0, 1.0):
        bound = 0.0 if direction < 0 else 1.0
        step = 1.96 * se_u if math.isfinite(se_u) and se_u > 0 else 0.05
        inner, outer = u_best[j], None
        for _ in range(40):
            t = float(np.clip(u_best[j] + direction * step, 0.0, 1.0))
            if rise(t) > 0.0:
                outer = t
                break
            inner = t
            if t == bound:
                break
            step *= 2.0
        if outer is None:
            ends.append((bound, True))
            continue
        xtol = max(1e-8, PROFILE_END_SHARE * se_u) if math.isfinite(se_u) else 1e-6
        ends.append((brentq(rise, inner, outer, xtol=xtol, rtol=1e-10) if outer != inner else outer, False))
        if progress:
            progress(f"profile of {problem.parameters[j].path}: {'lower' if direction < 0 else 'upper'} end found")
    return ends[0][0], ends[1][0], ends[0][1], ends[1][1]


def _measurements(measurements) -> list[Measurement]:
    import os

    if isinstance(measurements, Measurement) or _is_pair(measurements):
        measurements = [measurements]  # one file
    if isinstance(measurements, (str, bytes, os.PathLike, dict)) or not hasattr(measurements, "__iter__"):
        raise ValueError(f"measurements = {echo(measurements)}: must be a list of Measurement objects or "
                         "(kind, path) pairs, for example [('clutch_drag', 'rig.csv')]")
    out = []
    for item in measurements:
        if isinstance(item, Measurement):
            out.append(item)
        elif _is_pair(item):
            kind, path = item
            out.append(read_measurement(path, kind))
        else:
            raise ValueError(f"measurements: {echo(item)} must be a Measurement or a (kind, path) pair")
    if not out:
        raise MeasurementError([("measurements", "none given: give at least one measurement file")])
    return out


def _is_pair(item) -> bool:
    """A ``(kind, path)`` pair: a kind name and a path (a text or path object)."""
    import os

    return (isinstance(item, (tuple, list)) and len(item) == 2 and isinstance(item[0], str)
            and isinstance(item[1], (str, os.PathLike)))


def _parameters(transmission, parameters, notes: list) -> list[FitParameter]:
    """The checked parameters; a default bound (the schema's) that the transmission's cross-field checks refuse
    is narrowed to the last accepted value between it and the current one, and ``notes`` says so. A bound the
    user gave is refused instead."""
    if isinstance(parameters, (str, FitParameter)):
        parameters = [parameters]
    if not isinstance(parameters, (dict, list, tuple)) or not all(
            isinstance(item, (str, FitParameter)) for item in parameters):
        raise ParameterError([("parameters", f"= {echo(parameters)}: must be field paths ('PATH' or 'PATH=LOW:HIGH'), "
                                             "FitParameter objects or a dict {path: (low, high) or None}")])
    items = list(parameters.items()) if isinstance(parameters, dict) else [
        (item, None) if isinstance(item, FitParameter) else parse_parameter(item) for item in parameters]
    out = []
    for path, bounds in items:
        q = path if isinstance(path, FitParameter) else fit_parameter(transmission, path, bounds)
        given = bounds is not None or isinstance(path, FitParameter)
        ends = []
        for end in (q.low, q.high):
            problem = _refusal(transmission, q.path, end)
            if problem and given:
                raise ParameterError([(q.path, f"bound {end:g}: the transmission refuses it ({problem}); narrow the bounds")])
            if problem:
                accepted, refused = q.current_value(transmission), end
                for _ in range(40):
                    middle = 0.5 * (accepted + refused)
                    accepted, refused = (accepted, middle) if _refusal(transmission, q.path, middle) else (middle, refused)
                unit = "" if q.unit == "-" else f" {q.unit}"
                notes.append(f"{q.path}: the schema's bound {end:g}{unit} is refused by this transmission "
                             f"({problem}); the fit's bound is {accepted:.6g}{unit}")
                end = accepted
            ends.append(end)
        if ends != [q.low, q.high]:
            q = fit_parameter(transmission, q.path, tuple(ends))
        out.append(q)
    paths = [q.path for q in out]
    for index, path in enumerate(paths):
        if paths.index(path) != index:
            raise ParameterError([("parameters", f"{path} is named twice")])
    if not out:
        raise ParameterError([("parameters", "none given: name at least one transmission field to fit")])
    return out


def _refusal(transmission, path: str, value: float) -> str | None:
    """Why the transmission refuses ``path = value`` (its first problem), else None."""
    try:
        transmission.with_values({path: value})
    except ConfigError as error:
        where, message = error.problems[0]
        return f"{where}: {message}" if where else message
    return None


def fit(transmission, parameters, measurements, *, loss: str = DEFAULT_LOSS, starts: int = 4, seed: int = 0,
        intervals: str = "profile", progress=None):
    """Fit transmission fields to measurement files by robust nonlinear least squares (module docstring).

    Parameters
    ----------
    transmission : Transmission
        The description whose fields are fitted; every other value stays as it is.
    parameters : list of str, or dict
        Field paths (``"clutches.odd.clearance_mm"``, ``"gears.*.synchroniser.cone_friction"``), each
        ``"PATH=LOW:HIGH"`` to narrow its bounds, or ``{path: (low, high) or None}``; bounds default to the
        schema's plausible range.
    measurements : list
        :class:`~dctsync.fit.measurements.Measurement` objects or ``(kind, path)`` pairs.
    loss : str
        A loss of :func:`scipy.optimize.least_squares` (:data:`LOSSES`), ``f_scale`` :data:`HUBER_K` on residuals
        normalised by their noise scale.
    starts : int
        Number of starts (the transmission's values, then a Latin hypercube of the bounds), 1 to :data:`MAX_STARTS`.
    seed : int
        Seed of the starts.
    intervals : {"profile", "wald"}
        95 % intervals by profile likelihood, or the Jacobian's ``value +- t se`` (faster, symmetric).
    progress : callable, optional
        Called with a line of text at each stage.

    Returns
    -------
    FitResult
    """
    from scipy.stats import f as f_distribution
    from scipy.stats import qmc

    from dctsync import _validation as check
    from dctsync.fit.result import FitResult
    from dctsync.transmission import Transmission

    if not isinstance(transmission, Transmission):
        raise ValueError(f"transmission = {echo(transmission)}: must be a Transmission (Transmission.from_toml(path) "
                         "or dctsync.transmission.reference_transmission())")
    if progress is not None and not callable(progress):
        raise ValueError(f"progress = {echo(progress)}: must be a function of one line of text, or None")
    if loss not in LOSSES:
        raise ValueError(f"loss = {echo(loss)}: must be one of {', '.join(LOSSES)}")
    if intervals not in ("profile", "wald"):
        raise ValueError(f"intervals = {echo(intervals)}: must be profile or wald")
    starts = check.whole_number("starts", starts, f"between 1 and {MAX_STARTS}")
    if not 1 <= starts <= MAX_STARTS:
        raise ValueError(f"starts = {starts}: must be between 1 and {MAX_STARTS}")
    seed = check.whole_number("seed", seed, "a whole number of at least 0")
    if seed < 0:
        raise ValueError(f"seed = {seed}: must be at least 0")
    began = time.perf_counter()
    say = progress or (lambda line: None)
    measurements = _measurements(measurements)
    for m in measurements:
        m.check_against(transmission)
    notes = []
    fitted = _parameters(transmission, parameters, notes)
    nuisances = []
    for index, m in enumerate(measurements):
        if m.kind in ("spin_down", "shift_trace"):
            first = float(m.columns["target_speed_rpm"][0])
            nuisances.append(Nuisance(f"start speed of {m.name}", index, first, max(50.0, START_SPEED_SPAN * abs(first))))
    problem = _Problem(transmission, fitted, measurements, nuisances)
    n, p = sum(problem.sizes), problem.size
    if n <= p:
        raise MeasurementError([("measurements", f"{n} measured values for {p} unknowns ({len(fitted)} parameters and "
                                                 f"{len(nuisances)} start speeds): give more data than unknowns")])
    problem.scales = np.array([difference_noise(measurements[i], channel) for i, channel in problem.groups])
    k = HUBER_K

    initial = np.array([np.clip(q.to_scaled(q.current_value(transmission)), 1e-6, 1 - 1e-6) for q in fitted]
                       + [0.5] * len(nuisances))
    candidates = [initial]
    if starts > 1:
        sample = qmc.LatinHypercube(d=p, seed=seed).random(starts - 1)
        sample[:, len(fitted):] = 0.5 + 0.2 * (sample[:, len(fitted):] - 0.5)  # start speeds near the measured one
        candidates += list(sample)
    ends = []
    for number, u0 in enumerate(candidates):
        u, value = _least_squares(problem, u0, loss, k)
        ends.append((value, u))
        say(f"start {number + 1} of {len(candidates)}: objective {value:.6g}")
    best_value, best = min(ends, key=lambda item: item[0])
    # a start that ended elsewhere and higher: another minimum (or a flat objective the search stopped on)
    others = [u for value, u in ends if value > best_value + 1e-6 * max(1.0, best_value)
              and np.max(np.abs(u[:len(fitted)] - best[:len(fitted)])) > 1e-3]
    raw = problem.raw(best)
    if raw is None:
        raise ValueError("no start reached a transmission the checks accept: narrow the bounds")
    share = p / n
    problem.scales = np.array([residual_noise(r, share * r.size, m) for r, m in zip(raw, problem.measured)])
    best, best_value = _least_squares(problem, best, loss, k)
    say(f"refit with the noise scales of the residuals: objective {best_value:.6g}")
    warnings = list(notes)
    if others and len(candidates) > 1:
        warnings.append(f"{len(others)} of {len(candidates)} starts ended at other points (local minima or a flat "
                        "objective): the best is reported; compare with more starts (--starts)")
    r = problem(best)
    J = jacobian(problem, best)
    cov, c, mean_dpsi = _covariance(J, r, loss, k)
    se_u = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = cov / np.outer(se_u, se_u)
    names = [q.path for q in fitted] + [q.name for q in nuisances]
    warnings += identifiability_warnings(J, names, correlation, {q.name for q in nuisances})
    for j, q in enumerate(fitted):
        if best[j] < 1e-6 or best[j] > 1.0 - 1e-6:
            warnings.append(f"{q.path} ends at its bound {q.from_scaled(best[j]):.6g}{'' if q.unit == '-' else ' ' + q.unit}: the data push it beyond; "
                            "its standard error does not apply (widen the bounds if the schema allows, or question the model)")
    dof = n - p
    # near the optimum the objective rises by m (delta / se)^2 c: the end of a 95 % interval is at F m c
    threshold = float(f_distribution.ppf(CONFIDENCE, 1, dof)) * c * mean_dpsi
    interval_u, at_bound = np.full((len(fitted), 2), np.nan), np.zeros((len(fitted), 2), dtype=bool)
    for j in range(len(fitted)):
        if intervals == "profile":
            low, high, low_bound, high_bound = _profile(problem, best, best_value, j, se_u[j], threshold, loss, k, say)
        else:
            from scipy.stats import t as t_distribution

            half = float(t_distribution.ppf(0.5 + CONFIDENCE / 2.0, dof)) * se_u[j]
            low, high = best[j] - half, best[j] + half
            low_bound, high_bound = low <= 0.0, high >= 1.0
            low, high = max(low, 0.0), min(high, 1.0)
        interval_u[j] = low, high
        at_bound[j] = low_bound, high_bound
        if low_bound or high_bound:
            side = "both ends of the 95 % interval reach the bounds" if low_bound and high_bound else \
                f"the 95 % interval's {'lower' if low_bound else 'upper'} end reaches the bound"
            warnings.append(f"{fitted[j].path}: {side}: the data do not bound it there (the interval is cut at the bound)")
    seconds = time.perf_counter() - began
    say(f"fitted {len(fitted)} parameters to {n} values in {seconds:.1f} s ({problem.evaluations} model evaluations)")
    return FitResult(
        parameters=fitted, nuisances=nuisances, scaled=best, covariance_scaled=cov, interval_scaled=interval_u,
        interval_at_bound=at_bound, warnings=warnings, measurements=measurements, problem=problem, loss=loss,
        f_scale=k, starts=len(candidates), seed=seed, objective=best_value, residual_variance=c, dof=dof,
        interval_method="profile likelihood" if intervals == "profile" else "Wald (Jacobian)",
        date_utc=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), seconds=seconds,
        evaluations=problem.evaluations, base=transmission)


__all__ = ["fit", "LOSSES", "DEFAULT_LOSS", "HUBER_K", "CORRELATION_LIMIT", "SINGULAR_LIMIT", "Nuisance"]
