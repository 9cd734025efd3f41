"""``python -m dctsync.cli``: the same as the ``dctsync`` command."""

from dctsync.cli import run

run()
