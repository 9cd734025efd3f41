"""Starting is cheap: ``import dctsync``, ``dctsync --help`` and ``--version`` load no compiled model (issue 22).

Each check runs a fresh interpreter and reads ``sys.modules`` after the import: numba's import alone
costs ~0.4 s, loading the drag models' cached kernels seconds more. A wall-clock time is never asserted.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: Modules whose import means the start paid for the models.
HEAVY = ("numba", "scipy", "dctsync.reflection", "dctsync.drag", "dctsync.transmission", "dctsync.engine")


def _loaded_after(code: str) -> list[str]:
    probe = (f"import sys\n{code}\nimport json\n"
             f"print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'scipy', 'dctsync'))))")
    out = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True).stdout
    loaded = json.loads(out.splitlines()[-1])
    return [name for name in loaded if any(name == heavy or name.startswith(heavy + ".") for heavy in HEAVY)]


@pytest.mark.parametrize("code", [
    "import dctsync",
    "import dctsync; dctsync.__version__",
    "import dctsync.cli",
    "from dctsync.cli import main\nsys.argv = ['dctsync', '--version']\ntry:\n    main()\nexcept SystemExit:\n    pass",
    "from dctsync.cli import main\nsys.argv = ['dctsync', '--help']\ntry:\n    main()\nexcept SystemExit:\n    pass",
    "from dctsync.cli import main\nsys.argv = ['dctsync', 'shift', '--help']\ntry:\n    main()\nexcept SystemExit:\n    pass",
])
def test_start_loads_no_model(code):
    assert _loaded_after(code) == []


def test_the_public_face_loads_its_models_on_first_use():
    """The lazy face still gives the real objects: the first attribute loads the transmission's module."""
    loaded = _loaded_after("import dctsync\ndctsync.reference_transmission")
    assert "dctsync.transmission" in loaded


def test_importing_the_drag_models_builds_no_ufunc():
    """The ufuncs of dctsync.drag and dctsync.thermal are built on first call, not at import (``lazy_vectorize``):
    building them loads or compiles numba code, seconds of every command's start."""
    probe = ("import dctsync.reflection, dctsync.thermal, sys\n"
             "from dctsync._ufuncs import LazyUfunc\n"
             "lazy = [v for name, m in list(sys.modules.items()) if name.startswith('dctsync')\n"
             "        for v in vars(m).values() if isinstance(v, LazyUfunc)]\n"
             "built = sum(v._built is not None for v in lazy)\n"
             "from dctsync.drag import clutch_pack_drag\n"
             "print(len(lazy), built)")
    out = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True).stdout.split()
    assert int(out[0]) >= 15 and int(out[1]) == 0
