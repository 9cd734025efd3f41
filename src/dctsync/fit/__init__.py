"""Fitting the model to a user's rig measurements, with honest uncertainty (issue 23; docs/fit.md).

* :mod:`dctsync.fit.measurements`: the three file layouts (clutch drag, spin-down, shift trace) and their checks;
* :mod:`dctsync.fit.parameters`: the transmission fields a fit moves, their bounds and scaled coordinates;
* :mod:`dctsync.fit.predictions`: what the model predicts for each file, from the transmission's own models;
* :mod:`dctsync.fit.fitting`: :func:`fit`, robust least squares with standard errors, profile intervals and
  identifiability warnings;
* :mod:`dctsync.fit.result`: :class:`FitResult`, its tables, JSON and the fitted transmission;
* :mod:`dctsync.fit.propagation`: the fit's uncertainty carried into an engagement-time interval;
* :mod:`dctsync.plots.fit`: the data against the model, with residuals.
"""

from dctsync.fit.fitting import fit
from dctsync.fit.measurements import KINDS, Measurement, MeasurementError, read_measurement
from dctsync.fit.parameters import FitParameter, ParameterError
from dctsync.fit.result import FitResult

__all__ = ["fit", "FitResult", "FitParameter", "Measurement", "MeasurementError", "ParameterError", "KINDS",
           "read_measurement"]
