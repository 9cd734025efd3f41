"""What a fit gives back: :class:`FitResult`, its tables, its JSON and the fitted transmission.

``table()`` has one row per fitted field: ``parameter`` (its path), ``unit``, ``value``, ``standard_error``,
``interval_low_95``, ``interval_high_95``, ``lower_bound``, ``upper_bound`` (each in the row's ``unit``: the
columns' unit is the row's parameter's, as ``value`` in sensitivity.csv), ``scale`` and ``interval_method``.
``correlation()`` is the parameters' correlation matrix (dimensionless). ``curves()`` the data against the model
with residuals, by file and measured column. ``to_json()`` / ``save()`` write all of it (fit.json, which
``dctsync shift --fit`` reads to carry the uncertainty into an engagement-time interval); :attr:`transmission` is
the fitted description, whose provenance names, for each fitted field, the files, the date and the uncertainty.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from dctsync.fit.measurements import ABSCISSA

#: Version of fit.json's layout.
FIT_JSON_VERSION = 1


def _number(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}" if math.isfinite(value) else "undefined"


@dataclass
class FitResult:
    """The outcome of :func:`dctsync.fit.fit` (module docstring); values in each field's unit at the edges."""

    parameters: list
    nuisances: list
    scaled: np.ndarray
    covariance_scaled: np.ndarray
    interval_scaled: np.ndarray
    interval_at_bound: np.ndarray
    warnings: list
    measurements: list
    problem: object = field(repr=False)
    loss: str = "huber"
    f_scale: float = 1.345
    starts: int = 1
    seed: int = 0
    objective: float = math.nan
    residual_variance: float = math.nan
    dof: int = 0
    interval_method: str = "profile likelihood"
    date_utc: str = ""
    seconds: float = math.nan
    evaluations: int = 0
    base: object = field(default=None, repr=False)

    # -- values in each field's unit

    @property
    def values(self) -> np.ndarray:
        return np.array([q.from_scaled(float(u)) for q, u in zip(self.parameters, self.scaled)])

    @property
    def standard_errors(self) -> np.ndarray:
        se = np.sqrt(np.clip(np.diag(self.covariance_scaled), 0.0, None))
        return np.array([q.slope(float(u)) * s for q, u, s in zip(self.parameters, self.scaled, se)])

    @property
    def intervals(self) -> np.ndarray:
        """``(p, 2)`` 95 % intervals in each field's unit."""
        return np.array([[q.from_scaled(float(low)), q.from_scaled(float(high))]
                         for q, (low, high) in zip(self.parameters, self.interval_scaled)])

    @property
    def paths(self) -> list[str]:
        return [q.path for q in self.parameters]

    @property
    def n_points(self) -> int:
        return int(sum(self.problem.sizes))

    def table(self):
        """One row per fitted field (module docstring)."""
        import pandas as pd

        from dctsync._units import with_units

        rows = []
        for q, value, se, (low, high) in zip(self.parameters, self.values, self.standard_errors, self.intervals):
            se = se if math.isfinite(se) else math.nan  # undefined (a field the data do not see): an empty cell
            rows.append({"parameter": q.path, "unit": q.unit, "value": value, "standard_error": se,
                         "interval_low_95": low, "interval_high_95": high, "lower_bound": q.low, "upper_bound": q.high,
                         "scale": q.scale, "interval_method": self.interval_method})
        return with_units(pd.DataFrame(rows))

    def correlation(self):
        """Correlation matrix of the fitted fields (the start speeds left out), a DataFrame by path."""
        import pandas as pd

        p = len(self.parameters)
        cov = self.covariance_scaled[:p, :p]
        se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        with np.errstate(invalid="ignore", divide="ignore"):
            matrix = cov / np.outer(se, se)
        return pd.DataFrame(matrix, index=self.paths, columns=self.paths)

    def nuisance_rows(self) -> list[dict]:
        """The fitted start speeds [rpm] with their standard errors."""
        rows = []
        p = len(self.parameters)
        for offset, q in enumerate(self.nuisances):
            u = float(self.scaled[p + offset])
            se = math.sqrt(max(float(self.covariance_scaled[p + offset, p + offset]), 0.0)) * q.slope(u)
            rows.append({"name": q.name, "file": self.measurements[q.measurement].name, "value_rpm": q.from_scaled(u),
                         "standard_error_rpm": se})
        return rows

    def curves(self) -> list[dict]:
        """Per file and measured column: abscissa, measured, model, residual, noise scale (in the file's units)."""
        predicted = self.problem.predictions(self.scaled)
        out = []
        for (index, channel), model, scale in zip(self.problem.groups, predicted, self.problem.scales):
            m = self.measurements[index]
            measured = m.columns[channel]
            abscissa = ABSCISSA[m.kind]
            out.append({"file": m.name, "path": str(m.path), "kind": m.kind, "channel": channel, "abscissa": abscissa,
                        "x": m.columns[abscissa], "measured": measured, "model": model, "residual": measured - model,
                        "noise_scale": float(scale), "temperature_c": m.columns["temperature_c"],
                        "groups": _condition_labels(m)})
        return out

    # -- the fitted transmission

    def provenance_text(self, j: int) -> str:
        """``fitted: files, date, ± se (95 % interval ...)`` of parameter ``j``."""
        q = self.parameters[j]
        low, high = self.intervals[j]
        files = ", ".join(sorted({m.name for m in self.measurements}))
        unit = "" if q.unit == "-" else f" {q.unit}"
        return (f"fitted: {files}, {self.date_utc[:10]}, ± {_number(self.standard_errors[j], 3)}{unit} "
                f"({CONFIDENCE_TEXT} interval {_number(low)} to {_number(high)}{unit}, {self.interval_method}; dctsync fit, "
                f"loss {self.loss})")

    @cached_property
    def transmission(self):
        """The fitted transmission: the base with each fitted field set and its provenance saying so."""
        updates = {q.path: float(value) for q, value in zip(self.parameters, self.values)}
        fitted = self.base.with_values(updates)
        data = fitted.to_dict()
        provenance = dict(data.get("provenance", {}))
        for j, q in enumerate(self.parameters):
            for path in q.concrete_paths(fitted):
                provenance[path] = self.provenance_text(j)
        data["provenance"] = provenance
        data["description"] = (data.get("description", "") + f" Fitted by dctsync fit on {self.date_utc[:10]}: "
                               + ", ".join(self.paths) + ".").strip()[:5000]
        return type(fitted).from_dict(data)

    # -- JSON

    def to_dict(self) -> dict:
        from dctsync import __version__
        from dctsync._provenance import git_commit, sha256_of

        p = len(self.parameters)
        parameters = []
        for q, u, value, se, (low, high), bound in zip(self.parameters, self.scaled, self.values, self.standard_errors,
                                                       self.intervals, self.interval_at_bound):
            parameters.append({"path": q.path, "unit": q.unit, "value": value, "standard_error": se,
                               "interval_95": [low, high], "interval_reaches_bound": [bool(bound[0]), bool(bound[1])],
                               "bounds": [q.low, q.high], "scale": q.scale, "scaled_value": float(u)})
        files = []
        for m in self.measurements:
            groups = [(channel, float(scale)) for (index, channel), scale in zip(self.problem.groups, self.problem.scales)
                      if self.measurements[index] is m]
            try:
                digest = sha256_of(m.path)
            except OSError:
                digest = None
            files.append({"path": str(m.path), "kind": m.kind, "rows": m.rows, "sha256": digest,
                          "noise_scales": [{"column": channel, "noise_scale": scale, "unit": _unit(channel)}
                                           for channel, scale in groups]})
        rms = [{"file": c["file"], "column": c["channel"], "rms_residual": float(np.sqrt(np.mean(c["residual"] ** 2))),
                "unit": _unit(c["channel"])} for c in self.curves()]
        return {"fit_json_version": FIT_JSON_VERSION, "date_utc": self.date_utc, "dctsync_version": __version__,
                "git_commit": git_commit(), "transmission_name": self.base.name, "parameters": parameters,
                "correlation": self.correlation().round(12).values.tolist(),
                "covariance_scaled": self.covariance_scaled[:p, :p].tolist(),
                "start_speeds": self.nuisance_rows(), "warnings": list(self.warnings), "files": files,
                "residuals": rms, "loss": self.loss, "f_scale": self.f_scale, "starts": self.starts, "seed": self.seed,
                "objective": self.objective, "residual_variance": self.residual_variance, "points": self.n_points,
                "degrees_of_freedom": self.dof, "interval_method": self.interval_method,
                "confidence": CONFIDENCE, "seconds": self.seconds, "model_evaluations": self.evaluations}

    def to_json(self) -> str:
        from dctsync.cli.common import json_ready

        return json.dumps(json_ready(self.to_dict()), indent=2, allow_nan=False)

    def save(self, path) -> None:
        """Write :meth:`to_json` to ``path``, whole or not at all; never over a measurement file the fit read."""
        from pathlib import Path

        from dctsync import _files
        from dctsync._config import ConfigError, echo_path

        path = Path(path)
        if path.is_dir():
            raise ConfigError([("path", f"= {echo_path(path)}: is a folder; give a file name (fit.json)")])
        for m in self.measurements:
            if path.exists() and m.path.exists() and path.samefile(m.path):
                raise ConfigError([("path", f"= {echo_path(path)}: is the {m.kind} file this fit read; choose another name")])
        _files.write_text(path, self.to_json() + "\n")

    def summary_lines(self) -> list[str]:
        lines = []
        for row in self.table().itertuples():
            unit = "" if row.unit == "-" else f" {row.unit}"
            lines.append(f"{row.parameter} = {_number(row.value)} ± {_number(row.standard_error, 3)}{unit} "
                         f"({CONFIDENCE_TEXT}: {_number(row.interval_low_95)} to {_number(row.interval_high_95)}{unit})")
        return lines + [f"warning: {w}" for w in self.warnings]


CONFIDENCE = 0.95
CONFIDENCE_TEXT = "95 %"


def _unit(column: str) -> str:
    from dctsync._units import unit_of

    return unit_of(column) or "-"


def _condition_labels(m) -> np.ndarray:
    """A label per row of the condition a clutch-drag curve was measured at (pack, temperature, flow)."""
    if m.kind != "clutch_drag":
        return np.array([m.text.get("shift", "")] * m.rows)
    labels = [f"{pack} pack, {t:g} °C" for pack, t in zip(m.text["pack"], m.columns["temperature_c"])]
    if "supply_flow_l_min" in m.columns:
        labels = [f"{label}, {q:g} L/min" for label, q in zip(labels, m.columns["supply_flow_l_min"])]
    return np.array(labels)


__all__ = ["FitResult", "FIT_JSON_VERSION"]
