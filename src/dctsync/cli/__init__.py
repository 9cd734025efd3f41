"""The 'dctsync' command line: one module per command group, the typer app and the helpers they share in
:mod:`.common`, the entry point :func:`main` in :mod:`.main`.

Exit codes: 0 success, 2 bad input (one line naming the field and what is allowed), 1 a failure of ours.

==================  ==========================================================
module              commands
==================  ==========================================================
``datasheets``      ``fluid``, ``schema``, ``components``
``drag``            ``drag``
``shift``           ``shift``
``studies``         ``reproduce``, ``calibrate``
``sweep``           ``sweep``, ``sweep-report``
``fmu``             ``fmu``
``size``            ``size``
``fit``             ``fit``
==================  ==========================================================

Importing the command modules registers their commands on :data:`app`, in the order ``dctsync --help`` lists
them; the ``dctsync`` command runs :func:`run` (:func:`main`, then an exit without the interpreter's teardown).
The names below were ``dctsync.cli``'s before it became a package, and stay importable from here.
"""

from dctsync.cli import datasheets, drag, shift, studies, sweep, fmu, size, fit  # noqa: F401  (registers the commands)
from dctsync.cli.common import BadInput, app, console, errors, json_ready  # noqa: F401
from dctsync.cli.datasheets import SCHEMA_FILES, input_schema  # noqa: F401
from dctsync.cli.main import main, run  # noqa: F401

__all__ = ["app", "main", "run", "console", "errors", "json_ready", "input_schema", "BadInput", "SCHEMA_FILES"]
