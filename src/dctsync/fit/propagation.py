"""A fit's uncertainty carried into an engagement: the spread of the engagement time over the fitted covariance.

:func:`read_fit` reads fit.json (:meth:`dctsync.fit.result.FitResult.save`) and refuses one that is inconsistent or
tampered with; :func:`check_against` refuses a fit of another transmission or of a field it cannot take; :func:`sample_parameters` draws
parameter vectors from the fit's normal approximation in the scaled coordinates it was fitted in (where the
Jacobian's covariance is computed), keeping only draws inside the fit's bounds (a rejection, counted and
reported, never a clamp); :func:`engagement_interval` runs one engagement per draw through the batch kernel
(:func:`dctsync.sweep.batch.run_group`, the numba loop of the sweeps and of :func:`dctsync.design.evaluate`),
each draw with the drag table and engine parameters of its own transmission, and gives the 2.5 %, 50 % and
97.5 % quantiles of the engagement and speed-matching times.

The normal approximation is what the covariance says; where a profile interval is markedly asymmetric
(fit.json's ``interval_95`` against ``value +- 1.96 standard_error``) the sampled interval is the cruder one.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from dctsync._config import ConfigError, echo, echo_path, read_text_file
from dctsync.fit.parameters import FitParameter
from dctsync.fit.result import FIT_JSON_VERSION

#: Draws of an engagement-time interval by default, and the most allowed.
DEFAULT_SAMPLES = 200
MAX_SAMPLES = 20000
#: Quantiles reported (a central 95 % interval and the median).
QUANTILES = (0.025, 0.5, 0.975)


class FitFileError(ConfigError):
    """A fit.json that cannot be used."""


def read_fit(path, what: str = "--fit") -> dict:
    """The parameters and scaled covariance of a fit.json, checked: each parameter's path, unit, bounds, scale and
    values consistent with one another, the covariance a finite, symmetric, positive semi-definite p x p matrix
    (semi: a field without effect on the data has variance 0). One :class:`FitFileError` line otherwise."""
    name = f"{what} = {echo_path(path)}" if what else echo_path(path)

    def refuse(message):
        return FitFileError([("", f"{name}: {message}")])

    text = read_text_file(Path(path), FitFileError, name, 50 * 1024 * 1024)
    try:
        data = json.loads(text, parse_constant=lambda constant: math.nan)  # NaN, Infinity: refused below, by field
    except ValueError as error:
        raise refuse(f"not valid JSON ({echo(str(error), 100)[1:-1]})") from None
    if not isinstance(data, dict) or data.get("fit_json_version") != FIT_JSON_VERSION:
        raise refuse(f"not a fit.json of dctsync fit (fit_json_version {FIT_JSON_VERSION})")
    items = data.get("parameters")
    if not isinstance(items, list) or not items or not all(isinstance(item, dict) for item in items):
        raise refuse("its parameters are missing: a fit.json lists at least one fitted parameter")
    parameters, scaled, values = [], [], []
    for number, item in enumerate(items):
        where = f"parameters[{number}]"
        for key in ("path", "unit", "bounds", "scale", "scaled_value", "value"):
            if key not in item:
                raise refuse(f"{where} has no {key!r}: each parameter needs path, unit, bounds, scale, scaled_value and value")
        for key in ("path", "unit", "scale"):
            if not isinstance(item[key], str):
                raise refuse(f"{where}.{key} = {echo(item[key])}: must be a text")
        bounds = item["bounds"]
        try:
            if not isinstance(bounds, list) or len(bounds) != 2:
                raise ValueError(bounds)
            low, high = _finite(bounds[0]), _finite(bounds[1])
        except ValueError:
            raise refuse(f"{where}.bounds = {echo(bounds)}: must be two finite numbers [LOW, HIGH]") from None
        for key in ("scaled_value", "value"):
            try:
                _finite(item[key])
            except ValueError:
                raise refuse(f"{where}.{key} = {echo(item[key])}: must be a finite number") from None
        q = FitParameter(path=item["path"], low=low, high=high, unit=item["unit"], scale=item["scale"])
        u, value = float(item["scaled_value"]), float(item["value"])
        if q.scale not in ("log", "linear") or not q.low < q.high or (q.scale == "log" and q.low <= 0.0):
            raise refuse(f"{where} ({echo(q.path)}): bounds {q.low:g}:{q.high:g} and scale {echo(q.scale)} must be LOW < HIGH "
                         "and log (with LOW > 0) or linear")
        if not 0.0 <= u <= 1.0 or not math.isclose(q.from_scaled(u), value, rel_tol=1e-6, abs_tol=1e-12 * (q.high - q.low)):
            raise refuse(f"{where} ({echo(q.path)}): value {value:g} and scaled_value {u:g} disagree (scaled_value "
                         "must lie in 0 to 1 and give the value through the bounds): the file was changed")
        if q.path in [other.path for other in parameters]:
            raise refuse(f"{where}: {echo(q.path)} is listed twice")
        parameters.append(q)
        scaled.append(u)
        values.append(value)
    for number, (q, item) in enumerate(zip(parameters, items)):
        if "standard_error" in item and item["standard_error"] is None:  # fit.json's null: undefined
            raise refuse(f"parameters[{number}] ({echo(q.path)}) has no standard error: the fit's data did not determine "
                         "it, so its uncertainty cannot be sampled (fit without it, or with data that see it)")
    size = len(parameters)
    try:
        covariance = np.array(data["covariance_scaled"], dtype=float)
    except (KeyError, TypeError, ValueError):
        raise refuse(f"covariance_scaled must be a {size} x {size} matrix of numbers") from None
    if covariance.shape != (size, size) or not np.isfinite(covariance).all():
        raise refuse(f"covariance_scaled must be a finite {size} x {size} matrix (one row per parameter)")
    largest = float(np.max(np.abs(covariance))) if covariance.size else 0.0
    if not np.allclose(covariance, covariance.T, rtol=0.0, atol=1e-9 * largest):
        raise refuse("covariance_scaled is not symmetric: a covariance matrix is")
    lowest = float(np.linalg.eigvalsh(covariance).min())
    if lowest < -1e-9 * largest or np.any(np.diag(covariance) < 0.0):
        raise refuse(f"covariance_scaled is not positive semi-definite (eigenvalue {lowest:.3g}): no covariance "
                     "matrix has a negative variance in any direction")
    named = data.get("transmission_name")
    return {"parameters": parameters, "scaled": np.array(scaled), "covariance_scaled": covariance, "values": values,
            "path": str(path), "transmission_name": named if isinstance(named, str) else None, "name": name}


def _finite(value) -> float:
    """A JSON number as a finite float; ValueError for anything else (a text, a boolean, NaN)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(value)
    return float(value)


def check_against(fit_record: dict, transmission) -> None:
    """Refuse a fit of another transmission (another name) or of a field ``transmission`` does not have."""
    from dctsync.fit.parameters import ParameterError, fit_parameter

    name = fit_record.get("name") or echo_path(fit_record["path"])
    fitted = fit_record.get("transmission_name")
    if fitted is not None and fitted != transmission.name:
        raise FitFileError([("", f"{name}: is a fit of the transmission {echo(fitted)}, not of {echo(transmission.name)}: "
                                 "give the transmission it was fitted to (its fitted_transmission.toml)")])
    for q in fit_record["parameters"]:
        try:
            fit_parameter(transmission, q.path, (q.low, q.high))
        except ParameterError as error:
            raise FitFileError([("", f"{name}: fits {echo(q.path)}, which this transmission cannot take "
                                     f"({error.problems[0][1]})")]) from None


def sample_parameters(fit_record: dict, samples: int, seed: int = 0):
    """``(values, rejected)``: ``samples`` draws ``(samples, p)`` in each field's unit, and how many draws fell
    outside the bounds and were drawn again."""
    rng = np.random.default_rng(seed)
    mean, cov = fit_record["scaled"], fit_record["covariance_scaled"]
    kept, rejected = [], 0
    for _ in range(1000):
        draws = rng.multivariate_normal(mean, cov, size=max(samples, 16), method="svd")
        inside = np.all((draws >= 0.0) & (draws <= 1.0), axis=1)
        rejected += int((~inside).sum())
        kept.extend(draws[inside])
        if len(kept) >= samples:
            break
    if len(kept) < samples:
        raise ValueError("the fit's covariance puts almost no draw inside its bounds: its uncertainty cannot be sampled")
    kept = np.array(kept[:samples])
    values = np.array([[q.from_scaled(float(u)) for q, u in zip(fit_record["parameters"], row)] for row in kept])
    return values, rejected


def engagement_interval(transmission, fit_record: dict, shift: str, temperature_c: float, output_speed_rpm: float,
                        *, sleeve_force_n=None, samples: int = DEFAULT_SAMPLES, seed: int = 0, rtol: float = 1e-10) -> dict:
    """Quantiles of the engagement and speed-matching times over draws of the fitted parameters [s].

    Each draw is ``transmission`` with the fit's fields set to the draw (:meth:`Transmission.with_values`), run
    from its free-wheeling speed at ``output_speed_rpm`` [rpm] and ``temperature_c`` [°C] with the settled
    ``sleeve_force_n`` [N] (the transmission's when omitted) and its force law. Returns a JSON-ready dict.
    """
    from dctsync import _validation as check
    from dctsync.engine import model as hybrid
    from dctsync.metrics import metrics_table
    from dctsync.reflection import RPM, build_drag_model
    from dctsync.shift import shift_parameters
    from dctsync.sweep import batch

    samples = check.whole_number("samples", samples, f"between 1 and {MAX_SAMPLES}")
    if not 1 <= samples <= MAX_SAMPLES:
        raise ValueError(f"samples = {samples}: must be between 1 and {MAX_SAMPLES}")
    engaged, target = transmission.shift_pair(shift)
    check_against(fit_record, transmission)
    values, rejected = sample_parameters(fit_record, samples, seed)
    sleeve_speed = float(output_speed_rpm) * RPM
    paths = [q.path for q in fit_record["parameters"]]
    models, rows, refused = [], [], 0
    for row in values:
        try:
            variant = transmission.with_values(dict(zip(paths, map(float, row))))
        except ConfigError:
            refused += 1  # a draw the cross-field checks refuse (a friction above its static value): not run
            continue
        model = build_drag_model(variant, target, engaged, sleeve_speed, temperature_c)
        P = shift_parameters(variant, target, sleeve_speed, sleeve_force_n=sleeve_force_n, temperature_c=temperature_c)
        models.append((variant, model))
        rows.append(P)
    if not models:
        raise ValueError("every draw of the fitted parameters was refused by the transmission's checks")
    first = models[0][1]
    layout = (first.kind.tobytes(), first.dk.tobytes(), first.on_idler.tobytes(), first.target_cone.tobytes(),
              first.table.shape)
    for _, model in models:
        if (model.kind.tobytes(), model.dk.tobytes(), model.on_idler.tobytes(), model.target_cone.tobytes(),
                model.table.shape) != layout:
            raise ValueError("the fitted parameters change the drag model's layout between draws (its elements), "
                             "which one batch cannot run")
    P = np.ascontiguousarray(np.stack(rows))
    tables = np.ascontiguousarray(np.stack([model.table for _, model in models]))
    dc = np.ascontiguousarray(np.stack([model.dc for _, model in models]))
    brackets = np.array([model.equilibrium_bracket() for _, model in models])
    locked = np.array([model.locked_speed for _, model in models])
    status, initial, outcome, C, y = batch.run_group(P, tables, first.kind, first.dk, dc, first.on_idler,
                                                     first.target_cone, locked, brackets[:, 0], brackets[:, 1], rtol)
    names = ("engagement_time_s", "speed_matching_time_s")
    times = {name: np.full(len(models), np.nan) for name in names}
    for i, (variant, model) in enumerate(models):
        if status[i] != batch.FREE_WHEEL_OK:
            continue
        area = variant.gear(target).synchroniser.cone_area_mm2
        metrics = metrics_table(model, area, P[i:i + 1], C[i:i + 1], y[i:i + 1], outcome[i:i + 1])
        for name in names:
            times[name][i] = float(np.asarray(metrics[name])[0])
    outcomes = [hybrid.OUTCOMES[int(code)] if ok else "no_free_wheel" for code, ok in zip(outcome, status == batch.FREE_WHEEL_OK)]
    counts = {name: outcomes.count(name) for name in sorted(set(outcomes))}
    out = {"fit_file": fit_record["path"], "parameters": paths, "samples": samples, "rejected_outside_bounds": rejected,
           "refused_by_checks": refused, "engaged_runs": counts.get("engaged", 0), "outcome_counts": counts,
           "confidence": 0.95,
           "temperature_c": float(temperature_c), "output_speed_rpm": float(output_speed_rpm)}
    for name in names:
        finite = times[name][np.isfinite(times[name])]
        stem = name.removesuffix("_s")
        low, median, high = (np.quantile(finite, QUANTILES) if finite.size else (math.nan,) * 3)
        out.update({f"{stem}_low_s": float(low), f"{stem}_median_s": float(median), f"{stem}_high_s": float(high),
                    f"{stem}_runs": int(finite.size)})
    return out


__all__ = ["read_fit", "check_against", "sample_parameters", "engagement_interval", "DEFAULT_SAMPLES", "FitFileError"]
