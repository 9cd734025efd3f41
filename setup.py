"""Records the git commit a build is made from, for ``dctsync --version`` outside a checkout.

Everything else is in pyproject.toml. A wheel built from a clone gets ``dctsync/_build_commit.py``
(``COMMIT = "<hash>"``, ``-dirty`` after uncommitted changes); so does an sdist, for the wheels built
from it without git. Without git nothing is recorded and ``--version`` says ``(commit unknown)``.
An editable install records nothing: it runs from the checkout, where git is asked at run time.
"""

import importlib.util
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

ROOT = Path(__file__).resolve().parent


def _version_module():
    """dctsync/_version.py by its path: importing the package would need its dependencies at build time."""
    spec = importlib.util.spec_from_file_location("_dctsync_version", ROOT / "src" / "dctsync" / "_version.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _record_commit(package_folder: Path) -> None:
    version = _version_module()
    commit = version.git_commit(ROOT)
    if commit is None:  # no git here: keep what an sdist recorded, if anything
        return
    record = package_folder / version.BUILD_RECORD
    record.parent.mkdir(parents=True, exist_ok=True)
    record.write_text(f'"""Written by setup.py at build time."""\n\nCOMMIT = "{commit}"\n', encoding="utf-8")


class BuildPyRecordingCommit(build_py):
    def run(self):
        super().run()
        if not getattr(self, "editable_mode", False):
            _record_commit(Path(self.build_lib) / "dctsync")


class SdistRecordingCommit(sdist):
    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        _record_commit(Path(base_dir) / "src" / "dctsync")


setup(cmdclass={"build_py": BuildPyRecordingCommit, "sdist": SdistRecordingCommit})
