"""The release: one version (dctsync/_version.py), its CHANGELOG.md entry, ``dctsync --version``'s version
and commit, the commit recorded at build time, and an ``import dctsync`` that stays light."""

from __future__ import annotations

import datetime
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import dctsync
from dctsync import _version
from _cli import run_cli

ROOT = Path(__file__).resolve().parents[1]
CHANGELOG = ROOT / "CHANGELOG.md"
#: Keep a Changelog 1.1.0's kinds of change, in its order.
KINDS = ["Added", "Changed", "Deprecated", "Removed", "Fixed", "Security"]
RELEASE = re.compile(r"^## \[(?P<version>[^\]]+)\](?: - (?P<date>.+))?$")
SEMVER = re.compile(r"^(0|[1-9]\d*)\.(0|[1-9]\d*)\.(0|[1-9]\d*)$")
VERSION_LINE = re.compile(r"^dctsync (?P<version>\S+) \(commit (?P<commit>[0-9a-f]{7}(?P<dirty>-dirty)?|unknown)\)$")
needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")


def _releases() -> list[dict]:
    """CHANGELOG.md's entries, newest first: version, date text and the ``###``/``####`` headings with their lines."""
    releases = []
    for line in CHANGELOG.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            match = RELEASE.match(line)
            assert match, f"not a Keep-a-Changelog release heading: {line!r}"
            releases.append({"version": match["version"], "date": match["date"], "sections": [], "lines": []})
        elif releases and line.startswith("### "):
            releases[-1]["sections"].append([line[4:], []])
        elif releases and releases[-1]["sections"]:
            releases[-1]["sections"][-1][1].append(line)
    return releases


def _git(*args, cwd) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True,
                          env={**{k: v for k, v in os.environ.items() if not k.startswith("GIT_")},
                               "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
                               "GIT_COMMITTER_EMAIL": "t@t"}).stdout.strip()


def test_the_version_is_semantic_and_held_once():
    assert SEMVER.match(dctsync.__version__), dctsync.__version__
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert 'dynamic = ["version"]' in pyproject
    assert 'version = { attr = "dctsync._version.__version__" }' in pyproject
    assert not re.search(r'(?m)^version\s*=\s*"', pyproject), "a second, static version in pyproject.toml"


def test_the_changelog_has_an_entry_for_the_current_version_with_a_date():
    releases = [r for r in _releases() if r["version"] != "Unreleased"]
    assert releases[0]["version"] == dctsync.__version__, "the newest CHANGELOG.md entry is not this version"
    assert [r["version"] for r in _releases()].index("Unreleased") == 0, "[Unreleased] belongs at the top"
    for release in releases:
        assert SEMVER.match(release["version"]), release["version"]
        assert release["date"] is not None, f"{release['version']} has no date"
        datetime.date.fromisoformat(release["date"])  # YYYY-MM-DD, or ValueError
    versions = [tuple(map(int, r["version"].split("."))) for r in releases]
    dates = [datetime.date.fromisoformat(r["date"]) for r in releases]
    assert versions == sorted(versions, reverse=True) and len(set(versions)) == len(versions)
    assert dates == sorted(dates, reverse=True)
    assert "0.1.0" in {r["version"] for r in releases}


def test_the_changelog_sections_are_keep_a_changelogs_in_order_and_not_empty():
    for release in _releases():
        names = [name for name, _ in release["sections"]]
        assert all(name in KINDS for name in names), (release["version"], names)
        assert names == sorted(names, key=KINDS.index) and len(set(names)) == len(names), (release["version"], names)
        for name, lines in release["sections"]:
            assert any(line.startswith("- ") for line in lines), f"{release['version']} {name} lists nothing"
            for sub in (line[5:] for line in lines if line.startswith("#### ")):
                assert (name, sub) == ("Changed", "Renamed"), f"{release['version']} {name}: unexpected #### {sub}"
    current = next(r for r in _releases() if r["version"] == dctsync.__version__)
    assert {"Added", "Changed", "Fixed"} <= {name for name, _ in current["sections"]}


def test_version_prints_the_version_and_the_commit(capsys):
    code, out, err = run_cli(capsys, "--version")
    assert code == 0 and err == ""
    match = VERSION_LINE.match(out.rstrip("\n"))
    assert match and out.count("\n") == 1, out
    assert match["version"] == dctsync.__version__


@needs_git
def test_version_from_this_checkout_names_its_head_and_its_changes(capsys):
    if Path(_version.__file__).resolve().parents[2] != ROOT or not (ROOT / ".git").exists():
        pytest.skip("dctsync is not imported from this checkout's src/ (an installed copy)")
    _version.source_commit.cache_clear()
    out = run_cli(capsys, "--version")[1]
    head = _git("rev-parse", "HEAD", cwd=ROOT)
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no", cwd=ROOT))
    assert out == f"dctsync {dctsync.__version__} (commit {head[:7]}{'-dirty' if dirty else ''})\n"


@needs_git
def test_git_commit_is_the_head_and_marks_changes_to_tracked_files_only(tmp_path):
    _git("init", "-q", cwd=tmp_path)
    assert _version.git_commit(tmp_path) is None, "a repository without a commit has no commit to name"
    (tmp_path / "a.txt").write_text("one\n")
    _git("add", "a.txt", cwd=tmp_path)
    _git("commit", "-q", "-m", "first", cwd=tmp_path)
    head = _git("rev-parse", "HEAD", cwd=tmp_path)
    assert _version.git_commit(tmp_path) == head
    (tmp_path / "results.csv").write_text("untracked\n")
    assert _version.git_commit(tmp_path) == head, "an untracked file is no change to the source"
    (tmp_path / "a.txt").write_text("two\n")
    assert _version.git_commit(tmp_path) == head + "-dirty"
    assert _version.git_commit(tmp_path / "sub") is None, "a folder that is not the work tree's top"


def test_git_commit_without_git_is_none_not_an_error(tmp_path, monkeypatch):
    (tmp_path / ".git").mkdir()
    monkeypatch.setenv("PATH", str(tmp_path / "no-bin"))
    assert _version.git_commit(tmp_path) is None


def _installed_copy(tmp_path: Path) -> Path:
    """dctsync/_version.py where a built package has it: in a folder of packages, no git around."""
    site = tmp_path / "site"
    (site / "dctsync").mkdir(parents=True)
    (site / "dctsync" / "__init__.py").write_text("")
    shutil.copy(_version.__file__, site / "dctsync" / "_version.py")
    return site


def _version_line_of(site: Path) -> str:
    code = "from dctsync._version import version_line; print(version_line())"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(site)!r}); {code}"],
                          cwd=site, env=env, check=True, capture_output=True, text=True, timeout=60).stdout


def test_an_installed_copy_without_a_recorded_commit_says_unknown(tmp_path):
    assert _version_line_of(_installed_copy(tmp_path)) == f"dctsync {dctsync.__version__} (commit unknown)\n"


def test_an_installed_copy_prints_the_commit_recorded_at_build(tmp_path):
    site = _installed_copy(tmp_path)
    commit = "0123456789abcdef0123456789abcdef01234567"
    (site / "dctsync" / _version.BUILD_RECORD).write_text(f'COMMIT = "{commit}-dirty"\n')
    assert _version_line_of(site) == f"dctsync {dctsync.__version__} (commit 0123456-dirty)\n"


@needs_git
def test_a_build_from_a_clone_records_its_commit_and_the_version(tmp_path):
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    pytest.importorskip("setuptools")
    clone = tmp_path / "clone"
    _git("clone", "-q", "--no-hardlinks", str(ROOT), str(clone), cwd=tmp_path)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    setup = [sys.executable, "setup.py", "-q"]
    version = subprocess.run([*setup, "--version"], cwd=clone, env=env, check=True, capture_output=True, text=True)
    assert version.stdout.strip().splitlines()[-1] == dctsync.__version__
    subprocess.run([*setup, "build_py", "--build-lib", str(tmp_path / "lib")], cwd=clone, env=env, check=True,
                   capture_output=True, text=True, timeout=300)
    record = (tmp_path / "lib" / "dctsync" / _version.BUILD_RECORD).read_text(encoding="utf-8")
    assert f'COMMIT = "{_git("rev-parse", "HEAD", cwd=clone)}"' in record
    assert not (clone / "src" / "dctsync" / _version.BUILD_RECORD).exists(), "the build wrote into the source tree"
    assert _version_line_of(tmp_path / "lib") == (f"dctsync {dctsync.__version__} "
                                                  f"(commit {_git('rev-parse', 'HEAD', cwd=clone)[:7]})\n")


def test_import_dctsync_loads_neither_numba_nor_the_engine():
    code = ("import sys, dctsync; dctsync.__version__; "
            "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'numpy', 'scipy', 'dctsync'))))")
    loaded = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                            timeout=60).stdout.split()
    assert "dctsync" in loaded
    assert not [m for m in loaded if m.split(".")[0] == "numba"], loaded
    assert not [m for m in loaded if m.startswith(("dctsync.engine", "dctsync.shift", "dctsync.drag"))], loaded
