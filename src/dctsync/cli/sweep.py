"""``dctsync sweep`` and ``dctsync sweep-report``: a design study and its report.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from dctsync.cli.common import (
    BadInput,
    _as_options,
    app,
    console,
    errors,
)


@app.command(short_help="Run a Monte-Carlo or grid design study.")
def sweep(study: Path = typer.Argument(..., help="Study TOML file."),
          out: str = typer.Option(..., "--out", help="Results folder: new or empty (or --resume / --force)."),
          workers: Optional[int] = typer.Option(None, "--workers", help="Local worker processes (default: all cores)."),
          scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler address, e.g. tcp://host:8786."),
          resume: bool = typer.Option(False, "--resume", help="Continue the study in --out (damaged chunks are recomputed)."),
          force: bool = typer.Option(False, "--force", help="Replace earlier results in --out."),
          allow_large: bool = typer.Option(False, "--allow-large", help="Run a study of more than 10,000,000 runs.")):
    """Run a Monte-Carlo or grid design study (docs/sweeps.md).

    Example: 'dctsync sweep study.toml --out runs --workers 2' (add '--resume' after an
    interruption, '--scheduler tcp://host:8786' for a Dask cluster). To write a study of your own,
    copy the bundled example: 'python -c "import dctsync.sweep.study as s; print(s.example_study_path())"'
    prints its path. Progress goes to stderr: a bar on a terminal, a line every few seconds in a log;
    a summary ends the run.
    """
    from dctsync import sweep as sweeps

    if workers is not None:
        from dctsync.sweep.runner import check_workers

        check_workers(workers, "--workers")  # before the study is read: the rule of sweep.run
    try:
        with _as_options({"scheduler": "--scheduler"}):
            summary = sweeps.run(sweeps.load_study(study, what="STUDY"), out, workers=workers, scheduler=scheduler,
                                 resume=resume, force=force, allow_large=allow_large, progress=True)
    except (KeyboardInterrupt, SystemExit) as stopped:  # Ctrl-C or SIGTERM between chunks: the paragraph still ends it
        if getattr(stopped, "summary", None) is not None:
            console.print(sweeps.format_summary(stopped.summary), markup=False, highlight=False, soft_wrap=True)
        raise
    console.print(sweeps.format_summary(summary), markup=False, highlight=False, soft_wrap=True)


@app.command("sweep-report", short_help="Failure probabilities and sensitivities of a sweep.")
def sweep_report(results: Path = typer.Argument(..., help="Results folder of a sweep."),
                 out: str = typer.Option(..., "--out", help="Report folder: new or empty (or --force)."),
                 force: bool = typer.Option(False, "--force", help="Write into a folder that is not empty.")):
    """Failure probabilities, distributions and sensitivities of a study, e.g. 'dctsync sweep-report runs --out report'."""
    from dctsync import sweep as sweeps
    from dctsync.sweep.store import chunk_files, lock_holder

    if not out.strip():
        raise BadInput("--out = '': give a folder name")
    if (results / "manifest.json").exists() and not (results / "manifest.json").is_file():
        raise BadInput(f"RESULTS = {str(results)!r}: its manifest.json is not a file (a folder?); rebuild it: move it "
                       f"away, then `dctsync sweep {results / 'study.toml'} --out {results} --resume`")
    if not (results / "manifest.json").is_file() and not (results / "chunks").is_dir():
        raise BadInput(f"RESULTS = {str(results)!r}: not a results folder of `dctsync sweep` (no manifest.json)")
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise BadInput(f"--out = {out!r}: is a file; give a folder")
    if folder.exists() and folder.resolve() == results.resolve():
        raise BadInput(f"--out = {out!r}: is the results folder; give another folder")
    if folder.is_dir() and any(folder.iterdir()) and not force:
        raise BadInput(f"--out = {out!r}: is not empty; choose a new or empty folder (or --force to overwrite its reports)")
    chunk_files(results)  # refuses a damaged or stray chunk before anything is written
    holder = lock_holder(results)
    if holder is not None:
        errors.print(f"note: a sweep ({holder}) is still writing into {results}: this report covers the chunks it had "
                     "recorded when the report began", markup=False, highlight=False, soft_wrap=True)
    written = sweeps.report(results, folder)
    names = ", ".join(Path(path).name for path in written.values())
    console.print(f"wrote {len(written)} files to {folder}: {names}", markup=False, highlight=False, soft_wrap=True)
