"""Design studies: Monte-Carlo samples and parameter sweeps of synchroniser engagements.

A study file (:mod:`.study`) says what to vary; :func:`run` computes every sample in chunks with
the batch kernel (:mod:`.batch`), on local processes or a Dask cluster (:mod:`.runner`), streaming
one table per chunk to a results folder whose manifest holds each chunk's row count and SHA-256
(:mod:`.store`); :func:`report` turns a results folder into probabilities, distributions,
sensitivities and plots (:mod:`.report`; the statistics are :mod:`.statistics`, the sensitivities
:mod:`.sensitivity`). See ``docs/sweeps.md``.
"""

from dctsync.sweep.runner import format_summary, run
from dctsync.sweep.store import load_results
from dctsync.sweep.study import MAX_RUNS, Factor, Study, StudyError, load_study


# Imported first so that the function below, not the submodule, is ``dctsync.sweep.report``
# (importing a submodule later would otherwise replace the package's attribute with it).
from dctsync.sweep import report as _report_module  # noqa: E402


def report(results_dir, out_dir):
    """Write ``report.md``, CSV tables and PNG plots of a results folder; see :mod:`.report`."""
    return _report_module.report(results_dir, out_dir)


__all__ = ["MAX_RUNS", "Factor", "Study", "StudyError", "format_summary", "load_results", "load_study", "report", "run"]
