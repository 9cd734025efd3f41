"""Running the command line inside a test: ``dctsync ARGS`` through :func:`dctsync.cli.main`."""

from __future__ import annotations

import pytest

from dctsync import cli


def run_cli(capsys, *args, width=None):
    """Run ``dctsync ARGS``; return (exit code, stdout, stderr). ``width``: the console's columns."""
    saved = cli.console._width
    if width is not None:
        cli.console._width = width
    try:
        with pytest.raises(SystemExit) as stop:
            cli.main([str(a) for a in args])
    finally:
        cli.console._width = saved
    captured = capsys.readouterr()
    return stop.value.code, captured.out, captured.err
