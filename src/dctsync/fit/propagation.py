"""A fit's uncertainty carried into an engagement: the spread of the engagement time over the fitted covariance.

:func:`read_fit` reads fit.json (:meth:`dctsync.fit.result.FitResult.save`); :func:`sample_parameters` draws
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
    """The parameters and scaled covariance of a fit.json, checked."""
    name = f"{what} = {echo_path(path)}" if what else echo_path(path)
    text = read_text_file(Path(path), FitFileError, name, 50 * 1024 * 1024)
    try:
        data = json.loads(text)
    except ValueError as error:
        raise FitFileError([("", f"{name}: not valid JSON ({echo(str(error), 100)[1:-1]})")]) from None
    if not isinstance(data, dict) or data.get("fit_json_version") != FIT_JSON_VERSION:
        raise FitFileError([("", f"{name}: not a fit.json of dctsync fit (fit_json_version {FIT_JSON_VERSION})")])
    try:
        parameters = [FitParameter(path=p["path"], low=float(p["bounds"][0]), high=float(p["bounds"][1]), unit=p["unit"],
                                   scale=p["scale"]) for p in data["parameters"]]
        scaled = np.array([float(p["scaled_value"]) for p in data["parameters"]])
        covariance = np.array(data["covariance_scaled"], dtype=float)
    except (KeyError, TypeError, ValueError, IndexError):
        raise FitFileError([("", f"{name}: its parameters or covariance_scaled are incomplete")]) from None
    if covariance.shape != (len(parameters), len(parameters)) or not np.isfinite(covariance).all():
        raise FitFileError([("", f"{name}: covariance_scaled must be a finite {len(parameters)} x {len(parameters)} matrix")])
    return {"parameters": parameters, "scaled": scaled, "covariance_scaled": covariance,
            "values": [float(p["value"]) for p in data["parameters"]], "path": str(path)}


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
        P = shift_parameters(variant, target, sleeve_speed, sleeve_force_n=sleeve_force_n)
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


__all__ = ["read_fit", "sample_parameters", "engagement_interval", "DEFAULT_SAMPLES", "FitFileError"]
