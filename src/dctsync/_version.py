"""The one place that holds dctsync's version, and the git commit a copy of dctsync comes from.

The version follows semantic versioning (https://semver.org); pyproject.toml reads it from here.

Standard library only, and nothing runs at import: ``setup.py`` loads this file by its path to record
the commit of a build in ``dctsync/_build_commit.py``, and ``import dctsync`` imports it.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

__version__ = "0.2.0"

#: The file a build writes beside this one (``COMMIT = "<hash>"`` or ``"<hash>-dirty"``); absent in a checkout.
BUILD_RECORD = "_build_commit.py"
#: Marks a commit whose tree had uncommitted changes to tracked files.
DIRTY = "-dirty"
#: Characters of the hash that ``dctsync --version`` prints.
SHORT = 7
#: A git that does not answer in this time is taken as no git (``--version`` must stay quick).
GIT_TIMEOUT_S = 2.0


def git_commit(root) -> str | None:
    """The commit checked out in the git work tree whose top is ``root``, with ``-dirty`` after uncommitted
    changes to tracked files; None when ``root`` holds no ``.git``, or git is missing, refuses or is slow.

    One ``git status`` (about 10 ms); untracked files, such as results folders, do not count as changes.
    """
    import subprocess  # here, not at the top: ``import dctsync`` stays light

    root = Path(root)
    if not (root / ".git").exists():  # a folder (a clone) or a file (a worktree)
        return None
    # A GIT_DIR or GIT_WORK_TREE of the caller's (a hook, a script) would point git at another repository.
    env = {name: value for name, value in os.environ.items() if not name.startswith("GIT_")}
    try:
        status = subprocess.run(["git", "--no-optional-locks", "status", "--porcelain=v2", "--branch",
                                 "--untracked-files=no"], cwd=root, env=env, stdin=subprocess.DEVNULL,
                                capture_output=True, text=True, timeout=GIT_TIMEOUT_S)
    except (OSError, subprocess.SubprocessError):
        return None
    if status.returncode != 0:
        return None
    lines = status.stdout.splitlines()
    commit = next((line.split()[2] for line in lines if line.startswith("# branch.oid ")), "")
    if len(commit) != 40 or any(c not in "0123456789abcdef" for c in commit):  # "(initial)": no commit yet
        return None
    return commit + (DIRTY if any(not line.startswith("#") for line in lines) else "")


@functools.lru_cache(maxsize=1)
def source_commit() -> str | None:
    """The commit this copy of dctsync comes from (full hash, ``-dirty`` after uncommitted changes), or None.

    From a source checkout (``src/dctsync`` under a git work tree, an editable install too): git, at run
    time. From a built package: the commit recorded by ``setup.py`` when it was built, if git was there.
    """
    package = Path(__file__).resolve().parent
    root = package.parents[1]
    if package.parent.name == "src" and (root / "pyproject.toml").is_file():
        commit = git_commit(root)
        if commit is not None:
            return commit
    try:
        from dctsync._build_commit import COMMIT
    except ImportError:
        return None
    return COMMIT or None


def version_line() -> str:
    """What ``dctsync --version`` prints: ``dctsync 0.2.0 (commit abc1234)``, ``(commit abc1234-dirty)`` or
    ``(commit unknown)`` (no git checkout and no commit recorded at build)."""
    commit = source_commit()
    if commit is None:
        return f"dctsync {__version__} (commit unknown)"
    dirty = commit.endswith(DIRTY)
    return f"dctsync {__version__} (commit {commit[:SHORT]}{DIRTY if dirty else ''})"
