"""Running a study: chunks of samples, on local processes or a Dask cluster, streamed to disk.

The results folder (its files, checksums, lock and rules) is :mod:`dctsync.sweep.store`. Each
chunk is computed from the study alone (:func:`compute_chunk`), written atomically, then recorded
in the manifest with its row count and SHA-256; ``resume`` keeps exactly the recorded chunks that
are still whole and recomputes the rest, so it never loses or duplicates a row.
"""

from __future__ import annotations

import errno
import hashlib
import math
import os
import signal
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

import numpy as np
import pandas as pd

from dctsync import __version__, _compiling
from dctsync._config import echo
from dctsync._text import command
from dctsync.sweep import store
from dctsync.sweep.chunk import (  # noqa: F401  (re-exported: one chunk's names as they were here)
    DRAG_FACTORS,
    ERROR,
    Job,
    _check_scalars,
    _operating_columns,
    columns_of,
    compute_chunk,
    runs_per_drag_case,
    uses_drag_surrogate,
    warm,
)
from dctsync.sweep.store import (  # noqa: F401
    chunk_files,
    chunk_path,
    load_results,
    read_chunk,
    write_chunk,
)
from dctsync.sweep.study import Study, StudyError, load_study
from dctsync.transmission import Transmission

# ----------------------------------------------------------------------------- workers


def _start_worker() -> None:
    """Initialise a local worker: it ends with its parent and leaves Ctrl-C and the lock to the parent.

    Without this a worker outlives a parent killed by SIGTERM (re-parented to init, idle for
    ever), Ctrl-C reaches every process of the group at once, and a forked worker keeps the
    results folder's lock open after its parent is gone.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler: PDEATHSIG must end the worker
    store.close_inherited_locks()
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # pragma: no cover - another libc
            pass
    warm()


def run_and_write(job: Job, index: int, path: str) -> dict:
    """Worker task: compute chunk ``index`` and write it to ``path``; return its manifest record."""
    return {"index": index, "record": write_chunk(compute_chunk(job, index), path)}


def _dask_client(scheduler):
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover
        raise StudyError([("scheduler", "Dask is not installed: pip install 'dctsync[dask]'")]) from None
    if isinstance(scheduler, Client):
        return scheduler, False
    address = getattr(scheduler, "scheduler_address", scheduler)
    if isinstance(address, str) and "://" not in address:
        raise StudyError([("scheduler", f"= {echo(address)}: must be an address such as tcp://host:8786")])
    try:
        return Client(address, timeout=10), True
    except (OSError, TimeoutError, ValueError) as error:
        raise StudyError([("scheduler", f"= {echo(address)}: cannot connect to a Dask scheduler there ({type(error).__name__})")]) from None


# ----------------------------------------------------------------------------- driver


#: Local worker processes a sweep accepts (``workers``, ``--workers``).
WORKERS_RANGE = (1, 256)


def check_workers(workers, name: str = "workers") -> int:
    """A number of local worker processes: a whole number in :data:`WORKERS_RANGE`."""
    low, high = WORKERS_RANGE
    allowed = f"a whole number between {low} and {high}"
    if isinstance(workers, (bool, np.bool_)) or not isinstance(workers, (int, np.integer)):
        raise StudyError([(name, f"= {echo(workers)}: must be {allowed}")])
    if not low <= workers <= high:
        raise StudyError([(name, f"= {workers}: must be {allowed}")])
    return int(workers)


def run(study, out, workers=None, scheduler=None, resume=False, force=False, allow_large=False, progress=True,
        max_chunks=None) -> dict:
    """Run a study, writing one table per chunk under ``out``; return a summary.

    Parameters
    ----------
    study : Study or path
        A validated study (see :func:`dctsync.sweep.load_study`) or the path of a study file.
    out : path
        Results folder: new or empty, unless ``resume`` or ``force`` (``docs/sweeps.md``, "Files").
    workers : int, optional
        Local worker processes; ``os.cpu_count()`` when omitted. 1 runs in this process.
    scheduler : str or distributed.Client, optional
        Address of a Dask scheduler (``tcp://host:8786``), a ``distributed.Client`` or a cluster:
        the chunks run there instead (the results folder is written by this process).
    resume : bool
        Continue a study in ``out``: recorded chunks that are still whole are kept, damaged,
        missing and unrecorded ones computed (each named on stderr when ``progress``).
    force : bool
        Replace earlier results in ``out`` (only files a sweep wrote there).
    allow_large : bool
        Run a study of more than :data:`dctsync.sweep.study.MAX_RUNS` runs.
    progress : bool
        Show progress on stderr: a live bar on a terminal, a plain line every few seconds otherwise.
    max_chunks : int, optional
        Stop after this many newly finished chunks (for tests of interruption).

    Returns
    -------
    dict
        ``n_runs``, ``n_chunks``, ``chunks_run``, ``runs_done`` and ``outcomes`` (this call's),
        ``runs_total`` and ``outcomes_total`` (every finished run of the study), ``elapsed_s`` (the
        whole call), ``compile_s`` (of it, the engine compiling or loading from numba's cache before
        the first chunk; ``compiled``: it compiled, the cache was cold), ``runs_per_s`` (over
        ``elapsed_s - compile_s``), ``complete``, ``already_complete``, ``repaired`` (a line per chunk the
        resume found damaged, missing or stray, and one for a manifest it rebuilt), ``out``, ``study``.
    """
    if not isinstance(study, Study):
        study = load_study(study)
    problems = study.size_problems(allow_large)  # arithmetic only: before anything is built or written
    if problems:
        raise StudyError(problems)
    if workers is not None:
        workers = check_workers(workers)
    transmission = study.load_transmission()
    inputs = [study.path, study.transmission_path()]
    store.check_out(out, inputs, resume=resume, force=force)
    out = Path(out)
    # connect first, so that an unreachable scheduler leaves nothing written
    client, owned = _dask_client(scheduler) if scheduler is not None else (None, False)
    created = not out.exists()
    started = False
    try:
        with store.FolderLock(out), _stop_between_chunks(progress) as stop:
            existing = store.check_out(out, inputs, resume=resume, force=force, locked=True)  # it may have changed
            manifest, repaired = _start(study, transmission, out, existing, force)
            started = True
            for line in repaired:
                _say(progress, line)
            try:
                return _execute(study, transmission, out, manifest, repaired, client, workers, progress, max_chunks,
                                stop)
            except OSError as error:  # a chunk or the manifest could not be written (a full disk)
                where = getattr(error, "filename", None) or out
                raise StudyError([("--out", f"cannot write {str(where)!r}: {error.strerror or error}; the sweep "
                                            f"stopped, its finished chunks kept: {_remedy(error)}, then "
                                            f"{_resume_command(study, out)}")]) from None
    except OSError as error:  # the lock or the folder itself could not be made
        where = getattr(error, "filename", None) or out
        raise StudyError([("--out", f"cannot start the sweep in {str(out)!r}: {str(where)!r}: "
                                    f"{error.strerror or error}")]) from None
    finally:
        if owned:
            client.close()
        if created and not started and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # a start that failed leaves nothing new


def _resume_command(study: Study, out: Path) -> str:
    return f"`dctsync sweep {study.path if study.path is not None else out / 'study.toml'} --out {out} --resume`"


def _remedy(error: OSError) -> str:
    """What to do about a failed write before resuming: room for a full disk or a size limit, else the cause."""
    return "make room" if error.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG) else "put that right"


def _start(study: Study, transmission: Transmission, out: Path, existing: dict | None, force: bool):
    """:func:`_prepare`, leaving either a resumable folder or nothing new when a write fails.

    The manifest and the study's copies are written together, all or none (:mod:`dctsync._files`),
    and ``force`` removes the earlier chunks only once they are written: a start that fails keeps
    none of its files (the lock goes at the end of the run and the folder too, when this call
    created it), and the earlier results of a folder it would continue or replace stay as they were.
    """
    chunks = out / "chunks"
    made_chunks = not chunks.exists()
    try:
        return _prepare(study, transmission, out, existing, force)
    except OSError as error:
        if made_chunks and chunks.is_dir() and not any(chunks.iterdir()):
            chunks.rmdir()
        where = getattr(error, "filename", None) or out
        left = "nothing of it is left" if not existing else "the earlier results are as they were"
        if existing and not force:
            left = f"the folder can still be resumed: {_remedy(error)}, then {_resume_command(study, out)}"
        raise StudyError([("--out", f"cannot write {str(where)!r}: {error.strerror or error}; the sweep did not "
                                    f"start, {left}")]) from None


def _say(enabled: bool, line: str) -> None:
    if enabled:
        print(line, file=sys.stderr, flush=True)


class Terminated(SystemExit):
    """SIGTERM during a run: it ends like Ctrl-C, with exit status 143 (128 + SIGTERM)."""


class _stop_between_chunks:
    """SIGINT and SIGTERM end a run between chunks, through its clean-up (manifest saved, lock released).

    The first signal only sets a flag that the driver checks as chunks finish (an exception raised
    inside the compiled kernel would surface as a ``SystemError``); a second one stops at once.
    """

    def __init__(self, progress):
        self.progress = progress
        self.signal = None
        self.previous = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for number in (signal.SIGINT, signal.SIGTERM):
                self.previous[number] = signal.signal(number, self._note)
        return self

    def _note(self, number, frame):
        if self.signal is not None:
            raise KeyboardInterrupt
        self.signal = number
        _say(self.progress, "stopping after the chunks in progress (signal again to stop now)")

    def check(self):
        """Raise the signal's exception if one came (called between chunks)."""
        if self.signal == signal.SIGTERM:
            raise Terminated(128 + signal.SIGTERM)
        if self.signal is not None:
            raise KeyboardInterrupt

    def __exit__(self, kind, error, trace):
        for number, handler in self.previous.items():
            signal.signal(number, handler)
        if kind is Terminated:
            print("terminated; the finished chunks are kept: continue with --resume", file=sys.stderr, flush=True)


def _prepare(study: Study, transmission: Transmission, out: Path, existing: dict | None, force: bool):
    """Start (or, with a manifest, continue) the results folder; return the manifest and the repairs made."""
    fingerprint = study.fingerprint()
    repaired = []
    if existing and "damaged" in existing:
        existing, repaired = _rebuild_manifest(study, transmission, out, existing["damaged"])
    if existing and not force and existing["fingerprint"] != fingerprint:
        raise StudyError([("", f"--out = {str(out)!r}: holds results of a different study (or transmission); "
                               "--resume needs the same study file (or --force to replace them)")])
    replacing = force and existing is not None
    if replacing:
        existing = None  # the earlier chunks go once the new manifest has replaced the old
    chunks = out / "chunks"
    if chunks.exists() and not chunks.is_dir():
        raise StudyError([("", f"{chunks}: is not a folder (the chunk files go in it); move it away, then "
                               f"{_resume_command(study, out)}")])
    chunks.mkdir(exist_ok=True)
    store.remove_temporaries(out)
    copies = {}  # written with the manifest, all or none
    if existing:
        manifest = store.Manifest(out, existing)
        found = store.verify(out, existing)
        for index, (fmt, problem) in sorted(found.bad.items()):
            path = out / "chunks" / store.chunk_name(index, fmt)
            if path.exists() and not path.is_file():  # a folder in the way of the chunk: kept aside
                store.quarantine([path])
            repaired.append(f"{path}: {problem}; recomputing it")
            manifest.forget(index)
        for path in found.unrecorded:
            repaired.append(f"{path}: not in the manifest (finished after its last save, or put there); recomputing it")
            if path.is_file() or path.is_symlink():
                path.unlink()
            else:  # not a file: kept aside
                store.quarantine([path])
        strays = [p for p in found.stray if p not in found.unrecorded]
        for path, moved in zip(strays, store.quarantine(strays)):
            repaired.append(f"{path}: not a chunk of this study; ignored (renamed {Path(moved).name})")
        for name, text in _copies(study, transmission).items():
            if not (out / name).exists():
                copies[name] = text
                existing.setdefault("files", {})[name] = store.copy_sha256(text)
    else:
        copies = _copies(study, transmission)
        files = {name: store.copy_sha256(text) for name, text in copies.items()}
        manifest = store.Manifest(out, _new_manifest(study, transmission, files))
    manifest.save(copies=copies)
    if replacing:
        store.clear_chunks(out)
    return manifest, repaired


def _new_manifest(study: Study, transmission: Transmission, files: dict) -> dict:
    return {"manifest_version": store.MANIFEST_VERSION, "dctsync_version": __version__,
            "fingerprint": study.fingerprint(), "n_runs": study.n_runs, "n_chunks": study.n_chunks,
            "chunk_size": study.chunk_size, "format": store.chunk_format(), "columns": columns_of(study),
            "shifts": study.shift_list(), "factors": list(study.factors), "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "files": files, "complete": False, "chunks_done": 0, "chunks": {}}


def _holds_samples(study: Study, index: int, frame: pd.DataFrame) -> str:
    """``""`` if chunk ``index``'s table holds exactly the study's samples of that chunk (its columns,
    sample numbers, shifts and every drawn input, bit for bit), else what differs."""
    start = index * study.chunk_size
    stop = min(start + study.chunk_size, study.n_runs)
    if list(frame.columns) != columns_of(study):
        return "its columns are not this study's"
    if len(frame) != stop - start:
        return f"{len(frame)} rows where the chunk holds {stop - start}"
    samples = study.samples(start, stop)
    if not np.array_equal(frame["sample"].to_numpy(), samples["sample"]):
        return "its sample numbers are not the chunk's"
    shifts = np.asarray(study.shift_list(), dtype=object)[samples["shift"]]
    if not np.array_equal(frame["shift"].to_numpy(dtype=object), shifts):
        return "its shifts are not the study's samples"
    inputs = ["temperature_c", "dog_alignment", "sleeve_force_n", *_operating_columns(study), *study.transmission_fields]
    if study.operating_point == "output_speed_rpm":
        inputs.append("output_speed_rpm")
    for name in inputs:
        if name in study.factors and study.factors[name].categorical:
            if not np.array_equal(frame[name].to_numpy(dtype=object), samples[name]):
                return f"its {name} values are not the study's samples"
            continue
        drawn = np.asarray(samples[name], dtype=float)
        given = ~np.isnan(drawn)  # a force not varied is the transmission's, filled in by the run
        if not np.array_equal(frame[name].to_numpy(dtype=float)[given], drawn[given]):
            return f"its {name} values are not the study's samples"
    return ""


def _rebuild_manifest(study: Study, transmission: Transmission, out: Path, problem: str):
    """``--resume`` over a damaged ``manifest.json``: a new one recording every chunk file that holds the
    study's samples (:func:`_holds_samples`) in the very bytes this version writes for them (a chunk's
    bytes are a function of its table: a cut or edited file differs); return it and a line per repair.

    Only when the folder's ``study.toml`` and ``transmission.toml`` are the copies this study writes:
    then the chunks were written for it. A chunk file that does not hold its samples (truncated,
    unreadable, another study's) is renamed ``NAME.stray`` and recomputed.
    """
    manifest_path = out / store.MANIFEST_NAME
    for name, text in _copies(study, transmission).items():
        try:
            same = (out / name).read_bytes() == text.encode("utf-8")
        except OSError:
            same = False
        if not same:
            raise StudyError([("", f"{manifest_path}: {problem}, and {out / name} is not the copy this study writes, so "
                                   "nothing shows the chunks are this study's; remove the folder (or choose another) and "
                                   "run the study again")])
    files = {name: hashlib.sha256((out / name).read_bytes()).hexdigest() for name in store.COPIES}
    data = _new_manifest(study, transmission, files)
    on_disk = store.chunk_paths(out)
    formats = {path.suffix.lstrip(".") for path in on_disk}
    if len(formats) == 1:
        data["format"] = formats.pop()
    data["rebuilt"] = time.strftime("%Y-%m-%dT%H:%M:%S")
    lines, rejected = [], []
    for path in on_disk:
        index = store.index_of(path.name, data["format"])
        if index is None or index >= study.n_chunks:
            continue  # another format or range: a stray, handled as any other
        try:
            chunk = path.read_bytes()
            frame = store.parse_chunk(chunk, data["format"])
            why = _holds_samples(study, index, frame)
            if not why and store.encode_chunk(frame, data["format"]) != chunk:  # a cut row, edited bytes
                why = "damaged: its bytes are not those of the table they hold (or another version wrote them)"
        except Exception as error:  # noqa: BLE001 - a file of any content: unreadable is a verdict
            why = f"not a readable table ({type(error).__name__})"
        if why:
            rejected.append(path)
            lines.append(f"{path}: {why}; recomputing it (kept as {path.name}.stray)")
            continue
        frame = store.parse_chunk(chunk, data["format"], ["outcome"])
        outcomes = {str(k): int(v) for k, v in frame["outcome"].value_counts().sort_index().items()}
        data["chunks"][str(index)] = {"rows": len(frame), "sha256": hashlib.sha256(chunk).hexdigest(),
                                      "outcomes": outcomes}
    store.quarantine(rejected)
    kept = len(data["chunks"])
    return data, [f"{manifest_path}: {problem}; rebuilt from the {kept} chunk file{'' if kept == 1 else 's'} that hold "
                  "this study's samples", *lines]


def _copies(study: Study, transmission: Transmission) -> dict[str, str]:
    """The texts of ``study.toml`` (transmission path made absolute) and ``transmission.toml``."""
    import tomli_w

    study_dict = study.to_dict()
    if study.transmission_path() is not None:
        study_dict["transmission"] = str(study.transmission_path().resolve())
    return {"study.toml": tomli_w.dumps(study_dict), "transmission.toml": transmission.to_toml_string()}


def _execute(study, transmission, out, manifest, repaired, client, workers, progress, max_chunks, stop) -> dict:
    fmt = manifest.data["format"]
    already_complete = manifest.data["complete"] and not repaired
    todo = [i for i in range(study.n_chunks) if str(i) not in manifest.data["chunks"]]
    if max_chunks is not None:
        todo = todo[:max_chunks]
    paths = {i: str(out / "chunks" / store.chunk_name(i, fmt)) for i in todo}
    job = Job(study, transmission)
    outcomes: dict[str, int] = {}
    runs_done = 0
    bar = _Progress(progress and bool(todo), study.n_runs, manifest.runs_done())
    started = time.perf_counter()
    compiling, compiled = 0.0, False  # seconds the engine took to compile or load before the first chunk: not in the rate

    def record(result):
        nonlocal runs_done
        chunk = result["record"]
        manifest.record(result["index"], chunk)
        runs_done += chunk["rows"]
        for key, count in chunk["outcomes"].items():
            outcomes[key] = outcomes.get(key, 0) + count
        bar.advance(chunk["rows"])

    def summary(chunks_run):
        elapsed = time.perf_counter() - started
        computing = elapsed - compiling
        return {"n_runs": study.n_runs, "n_chunks": study.n_chunks, "chunks_run": chunks_run, "runs_done": runs_done,
                "elapsed_s": elapsed, "compile_s": compiling, "compiled": compiled,
                "runs_per_s": runs_done / computing if computing > 0 and runs_done else math.nan,
                "outcomes": outcomes, "runs_total": manifest.runs_done(), "outcomes_total": manifest.outcomes(),
                "complete": manifest.data["complete"], "already_complete": already_complete, "repaired": repaired,
                "out": str(out), "study": str(study.path) if study.path is not None else str(out / "study.toml")}

    recorded_before = len(manifest.data["chunks"])
    try:
        if not todo:
            pass
        elif client is not None:
            _run_dask(client, job, todo, paths, record, bar, stop)
        else:
            workers = (os.cpu_count() or 1) if workers is None else int(workers)
            loading = time.perf_counter()
            compiled = _compiling.warm_up(("batch",), (lambda line: _say(True, f"sweep: {line}")) if progress else None) > 0.0
            warm()
            compiling = time.perf_counter() - loading
            if workers == 1 or len(todo) <= 1:
                bar.start()
                for index in todo:
                    record(run_and_write(job, index, paths[index]))
                    stop.check()
            else:
                _run_local(job, todo, paths, workers, record, bar, stop)
    except BaseException as error:
        bar.stop()
        try:
            manifest.save()
        except OSError:  # a full disk: the last saved manifest stands (its unrecorded chunks are recomputed)
            pass
        if isinstance(error, (KeyboardInterrupt, Terminated)):
            # the closing paragraph of a stopped run, with its --resume command (printed by the CLI)
            error.summary = summary(len(manifest.data["chunks"]) - recorded_before)
        raise
    bar.stop()
    manifest.save()
    return summary(len(todo))


def format_summary(summary: dict) -> str:
    """The paragraph that ends a sweep on the command line: runs, outcomes, time, rate, where the results are."""
    out = summary["out"]
    outcomes = ", ".join(f"{count:,} {name}" for name, count in
                         sorted(summary["outcomes_total"].items(), key=lambda item: -item[1])) or "none yet"
    report = f"Report: {command('dctsync', 'sweep-report', out, '--out', report_folder(out))}"
    if summary["already_complete"]:
        return (f"The study in {out} is already complete: {summary['runs_total']:,} runs in {summary['n_chunks']:,} "
                f"chunks, every chunk verified; nothing to compute. Outcomes: {outcomes}. {report}")
    rate = "" if math.isnan(summary["runs_per_s"]) else f", {summary['runs_per_s']:,.0f} runs/s"
    compile_s = summary.get("compile_s", 0.0)
    done = (f"{summary['runs_done']:,} runs computed in {summary['elapsed_s'] - compile_s:.1f} s{rate}"
            f" ({summary['chunks_run']:,} chunk{'' if summary['chunks_run'] == 1 else 's'})")
    if summary.get("compiled"):
        done += f", after {compile_s:.0f} s compiling the engine (once per install)"
    if summary["repaired"]:
        count = len(summary["repaired"])
        done += f"; {count} damaged, missing or stray file{'' if count == 1 else 's'} found and handled (named above)"
    head = "Sweep complete" if summary["complete"] else "Sweep stopped before the end"
    text = (f"{head}: {summary['runs_total']:,} of {summary['n_runs']:,} runs done; {done}. Outcomes of all "
            f"finished runs: {outcomes}. Results in {out} (manifest.json, chunks/).")
    if summary["complete"]:
        return f"{text} {report}"
    return f"{text} Continue with: {command('dctsync', 'sweep', summary['study'], '--out', out, '--resume')}"


def report_folder(out) -> str:
    """A report folder ``dctsync sweep-report`` accepts without --force: ``OUT-report`` if it is new
    or empty, else the first new or empty ``OUT-report-2``, ``OUT-report-3``, ..."""
    base = f"{out}-report"
    for number in range(1, 1000):
        folder = Path(base if number == 1 else f"{base}-{number}")
        if not folder.exists() or (folder.is_dir() and not any(folder.iterdir())):
            return str(folder)
    return base  # pragma: no cover - a thousand reports already: sweep-report says what to do


def _run_local(job, todo, paths, workers, record, bar, stop):
    import multiprocessing

    # fork is fast and inherits the warm kernel, but only safe while this process has one thread.
    method = "fork" if threading.active_count() == 1 and "fork" in multiprocessing.get_all_start_methods() else "spawn"
    context = multiprocessing.get_context(method)
    in_flight = max(2 * workers, 4)
    pending = iter(todo)
    with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_start_worker) as pool:
        futures = set()
        try:
            for index in pending:
                futures.add(pool.submit(run_and_write, job, index, paths[index]))
                if len(futures) >= in_flight:
                    break
            bar.start()  # after the workers are forked: the bar's refresh thread must not be copied
            while futures:
                finished, futures = wait(futures, timeout=0.5, return_when=FIRST_COMPLETED)
                for future in finished:
                    record(future.result())
                stop.check()
                for index in pending:
                    futures.add(pool.submit(run_and_write, job, index, paths[index]))
                    if len(futures) >= in_flight:
                        break
        except BaseException:
            # Interrupted: start no queued chunk, let the running ones finish, and record them.
            for future in futures:
                future.cancel()
            pool.shutdown(wait=True)
            for future in futures:
                if not future.cancelled() and future.exception() is None:
                    record(future.result())
            raise


def _run_dask(client, job, todo, paths, record, bar, stop):
    from distributed import as_completed

    try:
        n_workers = max(len(client.scheduler_info().get("workers", {})), 1)
    except Exception:  # pragma: no cover
        n_workers = 1
    in_flight = max(2 * n_workers, 4)
    job_future = client.scatter(job, broadcast=True)
    pending = iter(todo)
    bar.start()
    queue = as_completed()
    for index in pending:
        queue.add(client.submit(compute_chunk, job_future, index, pure=False))
        if queue.count() >= in_flight:
            break
    for future in queue:
        frame = future.result()
        index = int(frame["sample"].iloc[0]) // job.study.chunk_size
        record({"index": index, "record": write_chunk(frame, paths[index])})
        future.release()
        stop.check()
        for index in pending:
            queue.add(client.submit(compute_chunk, job_future, index, pure=False))
            break


def _clock(seconds: float) -> str:
    minutes, secs = divmod(int(round(seconds)), 60)
    return f"{minutes // 60}:{minutes % 60:02d}:{secs:02d}"


class _Progress:
    """Progress over runs on stderr: a rich bar on a terminal, else a plain line every few seconds.

    A plain line (for logs: ``dctsync sweep ... > log 2>&1``) comes at the start, at least every
    :attr:`INTERVAL_S` seconds while chunks finish, at each tenth of the study, and at the end.
    """

    INTERVAL_S = 5.0

    def __init__(self, enabled, total, completed, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        is_terminal = getattr(self.stream, "isatty", lambda: False)()
        self.live = enabled and is_terminal
        self.plain = enabled and not is_terminal
        self.total = total
        self.completed = completed
        self._bar = None
        self._started = False

    def start(self):
        if self._started:
            return
        self._started = True
        self._start = time.perf_counter()
        self._base = self.completed
        if self.live:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._bar = Progress(TextColumn("[bold]sweep"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TextColumn("ETA"),
                                 TimeRemainingColumn(), console=Console(file=self.stream))
            self._bar.start()
            self._task = self._bar.add_task("sweep", total=self.total, completed=self.completed, rate="")
        elif self.plain:
            self._line()

    def _rate(self) -> float:
        elapsed = time.perf_counter() - self._start
        return (self.completed - self._base) / elapsed if elapsed > 0 else 0.0

    def _line(self):
        rate = self._rate()
        share = 100.0 * self.completed / self.total if self.total else 100.0
        text = f"sweep: {self.completed:,} of {self.total:,} runs ({share:.1f} %)"
        if self.completed > self._base:
            remaining = (self.total - self.completed) / rate if rate > 0 else math.inf
            eta = _clock(remaining) if math.isfinite(remaining) else "unknown"
            text += f", {rate:,.0f} runs/s, ETA {eta}"
        print(text, file=self.stream, flush=True)
        self._printed_at, self._printed = time.perf_counter(), self.completed

    def advance(self, rows):
        before = self.completed
        self.completed += rows
        if self._bar is not None:
            self._bar.update(self._task, completed=self.completed, rate=f"{self._rate():,.0f} runs/s")
        elif self.plain and self._started:
            tenth = self.total // 10 or 1
            if time.perf_counter() - self._printed_at >= self.INTERVAL_S or self.completed // tenth > before // tenth:
                self._line()

    def stop(self):
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
        elif self.plain and self._started and self._printed != self.completed:
            self._line()
