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


def _after_shift(args: list[str]) -> dict:
    """What a fresh ``dctsync shift ARGS`` process had loaded and built when it ended: the heavy libraries it
    imported and the number of drag ufuncs (:class:`dctsync._ufuncs.LazyUfunc`) it built."""
    probe = ("import contextlib, io, json, sys\n"
             f"sys.argv = ['dctsync', 'shift', *{args!r}]\n"
             "from dctsync.cli import main\n"
             "with contextlib.redirect_stdout(io.StringIO()):\n"
             "    try:\n        main()\n    except SystemExit:\n        pass\n"
             "from dctsync._ufuncs import LazyUfunc\n"
             "lazy = [v for name, m in list(sys.modules.items()) if name.startswith('dctsync')\n"
             "        for v in vars(m).values() if isinstance(v, LazyUfunc)]\n"
             "heavy = ('pandas', 'matplotlib', 'pyarrow', 'scipy.integrate', 'scipy.optimize', 'scipy.interpolate')\n"
             "print(json.dumps({'loaded': sorted(h for h in heavy if h in sys.modules),\n"
             "                  'ufuncs_built': sum(v._built is not None for v in lazy)}))")
    out = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True).stdout
    return json.loads(out.splitlines()[-1])


@pytest.mark.parametrize("args", [["4-3"], ["4-3", "--json"]])
def test_a_shift_that_prints_loads_no_pandas_scipy_solvers_or_ufunc(args):
    """A shift's table and JSON need neither pandas (the trace's), scipy's solvers nor a drag ufunc (whose
    wrapper numba builds anew in every process): each was a share of a warm shift's second (issue 22)."""
    assert _after_shift(args) == {"loaded": [], "ufuncs_built": 0}


def test_a_shift_that_writes_its_trace_loads_pandas(tmp_path):
    """The probe above sees what a command loads: the CSV trace is a DataFrame."""
    assert "pandas" in _after_shift(["4-3", "--csv", str(tmp_path / "trace.csv")])["loaded"]


def test_the_scalar_paths_give_the_ufuncs_values_bit_for_bit():
    """One gap's film time constant and one pair's mechanical advantage (a model build's calls) run the scalar
    kernel instead of building the ufunc: the same value, to the bit, as the ufunc gives the same inputs."""
    import numpy as np

    from dctsync.drag.clutch_film_dynamics import clutch_film_time_constant
    from dctsync.drag.mesh import mesh_mechanical_advantage

    rng = np.random.default_rng(22)
    n = 200
    slip, drum = rng.uniform(-600.0, 600.0, n), rng.uniform(-600.0, 600.0, n)
    ri, h = rng.uniform(0.05, 0.09, n), rng.uniform(1e-4, 4e-4, n)
    rho, mu = rng.uniform(820.0, 880.0, n), rng.uniform(3e-3, 0.3, n)
    pumping, capacity = rng.uniform(1.0, 2.0, n), rng.uniform(1.0, 2.0, n)
    taus = clutch_film_time_constant(slip, ri, h, rho, mu, drum, pumping, capacity)
    assert [clutch_film_time_constant(*row) for row in zip(slip, ri, h, rho, mu, drum, pumping, capacity)] == list(taus)
    u, alpha = rng.uniform(1.0, 3.5, n), rng.uniform(0.3, 0.45, n)
    rw1 = rng.uniform(0.02, 0.06, n)
    ro1, rw2 = rw1 * rng.uniform(1.05, 1.15, n), rw1 * u
    ro2 = rw2 + (ro1 - rw1)
    for variant in ("corrected", "paper"):
        advantages = mesh_mechanical_advantage(u, alpha, ro1, rw1, ro2, rw2, variant)
        assert [mesh_mechanical_advantage(*row, variant) for row in zip(u, alpha, ro1, rw1, ro2, rw2)] == list(advantages)


def _command(*args, code_before: str = "") -> subprocess.CompletedProcess:
    """``dctsync ARGS`` as the console script runs it (:func:`dctsync.cli.run`), after ``code_before``."""
    probe = f"import sys\n{code_before}\nsys.argv = ['dctsync', *{list(args)!r}]\nfrom dctsync.cli import run\nrun()\n"
    return subprocess.run([sys.executable, "-c", probe], check=False, capture_output=True, text=True)


def test_the_command_exits_with_mains_code_and_its_whole_output(tmp_path):
    """``run`` skips the interpreter's teardown: the exit code, the last line and every byte of a written file
    are still there (the streams are flushed, the file was closed)."""
    import json as json_module

    refused = _command("shift", "9-3")
    assert refused.returncode == 2 and refused.stderr.startswith("error: FROM-TO = 9")
    trace = tmp_path / "trace.csv"
    done = _command("shift", "4-3", "--json", "--csv", str(trace))
    assert done.returncode == 0
    assert json_module.loads(done.stdout)["outcome"] == "engaged"
    rows = trace.read_text(encoding="utf-8").splitlines()
    assert rows[0].startswith("time_s,") and len(rows) > 50 and len(rows[-1].split(",")) == len(rows[0].split(","))


def _teardown_sentinel(path) -> str:
    """Code that writes ``path`` from a ``__del__`` the interpreter's teardown calls (clearing ``__main__``), and
    ``os._exit`` skips: whether the command took the normal exit. It keeps what it calls (the teardown clears
    modules)."""
    return ("import os\n"
            "class _Sentinel:\n"
            f"    def __init__(self): self.fd, self.write = os.open({str(path)!r}, os.O_WRONLY | os.O_CREAT), os.write\n"
            "    def __del__(self): self.write(self.fd, b'torn down')\n"
            "_sentinel = _Sentinel()\n")


def test_the_command_runs_the_exit_handlers_and_skips_the_teardown(tmp_path):
    """``run``'s fast exit runs what ``atexit`` holds (logging's and multiprocessing's cleanup among them) before
    ``os._exit``, and no teardown after it."""
    handler, teardown = tmp_path / "handler.txt", tmp_path / "teardown.txt"
    registered = f"import atexit\natexit.register(lambda: open({str(handler)!r}, 'w').write('x'))\n"
    done = _command("--version", code_before=registered + _teardown_sentinel(teardown))
    assert done.returncode == 0 and done.stdout.startswith("dctsync ")
    assert handler.read_text() == "x"
    assert teardown.read_text() == ""  # created, never written: os._exit


def test_the_command_takes_the_normal_exit_while_a_child_process_lives(tmp_path):
    """A child process still alive when the command returns: the normal exit (multiprocessing's exit handler joins
    it), the teardown included, and main's exit code."""
    teardown = tmp_path / "teardown.txt"
    started = ("import multiprocessing, time\n"
               "_child = multiprocessing.Process(target=time.sleep, args=(0.5,))\n"
               "_child.start()\n")
    done = _command("--version", code_before=_teardown_sentinel(teardown) + started)
    assert done.returncode == 0 and done.stdout.startswith("dctsync ")
    assert teardown.read_text() == "torn down"
    refused = _command("shift", "9-3", code_before=_teardown_sentinel(teardown) + started)
    assert refused.returncode == 2 and refused.stderr.startswith("error: FROM-TO = 9")


def test_the_command_takes_the_normal_exit_while_another_thread_runs(tmp_path):
    """A thread still running when the command returns is joined, as a normal exit joins it: its file is written."""
    marker = tmp_path / "joined.txt"
    started = ("import threading, time\n"
               f"threading.Thread(target=lambda: (time.sleep(0.5), open({str(marker)!r}, 'w').write('x'))).start()")
    done = _command("--version", code_before=started)
    assert done.returncode == 0 and done.stdout.startswith("dctsync ")
    assert marker.read_text() == "x"
