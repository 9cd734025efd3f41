"""Where a report came from: date, dctsync version, git commit, and a SHA-256 of every input file."""

from __future__ import annotations

import datetime
import hashlib
from pathlib import Path

import dctsync
from dctsync._version import source_commit

#: The bundled reference transmission (hashed like any input file when a report uses it).
REFERENCE_FILE = Path(dctsync.__file__).parent / "data" / "reference_transmission.toml"
#: The paper reproduced. Its year and DOI are not printed in the copy the project holds and were
#: not found elsewhere, so the citation gives neither rather than a guess.
PAPER_CITATION = ("P. D. Walker and N. Zhang, “Simulation of drag affecting synchronisers in a dual clutch transmission”, "
                  "University of Technology Sydney (year and DOI not printed in the copy used; not verified)")


def git_commit() -> str:
    """The commit dctsync comes from (full hash, ``-dirty`` after uncommitted changes), or "unknown"."""
    return source_commit() or "unknown"


def sha256_of(path) -> str:
    """SHA-256 of a file's bytes [hex]."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def provenance(inputs) -> dict:
    """``date_utc``, ``dctsync_version``, ``git_commit`` and ``inputs``: ``[(label, path, sha256)]``.

    ``inputs``: ``(label, path)`` pairs; a ``None`` path is the bundled reference transmission.
    """
    rows = []
    for label, path in inputs:
        path = REFERENCE_FILE if path is None else Path(path)
        rows.append((label, str(path), sha256_of(path)))
    return {"date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "dctsync_version": dctsync.__version__, "git_commit": git_commit(), "inputs": rows}
