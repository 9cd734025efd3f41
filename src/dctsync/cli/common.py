"""What the commands share: the typer :data:`app` and its ``--version`` callback, the consoles, the
``--transmission`` option, writing outputs whole (:func:`_outputs`), JSON, and option names in messages.
"""

from __future__ import annotations

import json
import math
import os
import re
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from dctsync._config import ConfigError, echo_path
from dctsync._errors import NoEquilibriumError
from dctsync._files import FileSet, WriteError

if TYPE_CHECKING:  # the models load when a command runs, not for --help or --version
    from dctsync.transmission import Transmission

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
                  help="Drag torque at the synchronisers of a wet dual clutch transmission, and "
                       "phase-resolved synchroniser engagement simulation.")
#: Markup off: a unit in a header or a value ("[rpm]", "[ms]") is text, never a tag; the few styled
#: lines pass ``markup=True`` and escape what they interpolate.
console = Console(markup=False)
errors = Console(stderr=True)
#: Width of the consoles when the output is a file or a pipe (a log, a script): wide enough that no
#: table header is cut with "…"; lines are not wrapped either (``soft_wrap``), so a grep finds them whole.
UNWRAPPED_WIDTH = 1000


def _fit_consoles() -> None:
    """Wrap to the terminal on a terminal; never wrap or cut what goes to a file or a pipe."""
    for target in (console, errors):
        unwrapped = not target.is_terminal
        target.soft_wrap = unwrapped
        target.width = UNWRAPPED_WIDTH if unwrapped else None


def _table(title: str) -> Table:
    """A table whose title is not wrapped above narrower columns when the output is a file or a pipe."""
    return Table(title=title, min_width=None if console.is_terminal else len(title))

#: What ``--transmission`` takes for the bundled file, as ``transmission = "reference"`` in a study or sizing spec
#: (a file of that name is ``./reference``).
REFERENCE = "reference"


def _reference_as_none(value: Optional[Path]) -> Optional[Path]:
    return None if value is not None and str(value) == REFERENCE else value


TRANSMISSION_OPTION = typer.Option(None, "--transmission", callback=_reference_as_none,
                                   help="Transmission TOML file, or 'reference' for the bundled one (the default).")


class BadInput(Exception):
    """Raised inside commands for input errors; printed as one line, exit code 2."""


def _version(value: bool):
    if value:
        from dctsync._version import version_line

        console.print(version_line())
        raise typer.Exit()


@app.callback()
def _main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version and exit.")):
    """dctsync: drag at the synchroniser, engagement through phases I-VI, the paper's study."""
    _fit_consoles()


def _transmission(path: Optional[Path]) -> Transmission:
    from dctsync.transmission import Transmission, reference_transmission

    if _reference_as_none(path) is None:
        return reference_transmission()
    return Transmission.from_toml(path, what="--transmission")


FIGURE_FORMATS = (".png", ".svg", ".pdf")
#: Options that name a file or folder: an empty value ("") would silently mean the current folder.
PATH_OPTIONS = ("--out", "--csv", "--plot", "--transmission", "--clutch-drag", "--spin-down", "--shift-trace", "--fit")
#: FMI versions dctsync fmu writes (--fmi).
FMI_VERSIONS = (2, 3)


def _same_file(first: Path, second: Path) -> bool:
    """The two paths name one file (through links too), existing or not."""
    try:
        return os.path.samefile(first, second)
    except OSError:
        return first.resolve() == second.resolve()


def _check_output(path: Optional[Path], option: str, suffixes=None, inputs=(), created=()) -> None:
    """Refuse an output path before any work: a known format, an existing folder (or one of the
    folders the command creates, ``created``), not a folder itself, and not one of the command's
    input files (``inputs``: ``(option, path)`` pairs)."""
    if path is None:
        return
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise BadInput(f"{option} = {echo_path(path)}: the file name must end in {', '.join(suffixes)}")
    if path.is_dir():
        raise BadInput(f"{option} = {echo_path(path)}: is a folder; give a file name")
    if not path.parent.exists() and not any(folder is not None and _same_file(path.parent, folder) for folder in created):
        raise BadInput(f"{option} = {echo_path(path)}: the folder {echo_path(path.parent)} does not exist")
    for input_option, input_path in inputs:
        if input_path is not None and _same_file(path, Path(input_path)):
            raise BadInput(f"{option} = {echo_path(path)}: is the {input_option} input file; give another name")


def _check_out_folder(out: Optional[Path], force: bool, inputs, names, what: str) -> None:
    """Refuse an ``--out`` folder before any work: a file, a folder that is not empty without ``--force`` (its
    ``what`` would be overwritten), or one where a file of ``names`` would replace an input (``(option, path)``)."""
    if out is None:
        return
    if out.exists() and not out.is_dir():
        raise BadInput(f"--out = {echo_path(out)}: is a file; give a folder")
    above = next((parent for parent in out.parents if parent.exists()), None)
    if not out.exists() and above is not None and not above.is_dir():
        raise BadInput(f"--out = {echo_path(out)}: {echo_path(above)} is a file, not a folder; give a folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise BadInput(f"--out = {echo_path(out)}: is not empty; choose a new or empty folder (or --force to overwrite its {what})")
    for option, path in inputs:
        if path is not None and out.is_dir() and any(_same_file(out / name, path) for name in names):
            raise BadInput(f"--out = {echo_path(out)}: would overwrite the {option} file; choose another folder")


@contextmanager
def _writing(option: str, path):
    """An OS error while writing ``path`` names the option: ``--csv: cannot write 'x.csv': Permission denied``.

    Every output goes through :mod:`dctsync._files` (written beside, then renamed), so a failed write
    leaves the file that was there, if any, as it was, and no temporary file.
    """
    try:
        yield
    except OSError as error:
        raise BadInput(f"{option}: cannot write {echo_path(path)}: {error.strerror or error}") from None


@contextmanager
def _outputs(announce: bool = True):
    """The :class:`dctsync._files.FileSet` of a command's output files: each is written beside its
    name, and they are renamed into place together when the command has written them all (a failure
    leaves every one as it was); then each is named on stderr (``announce``)."""
    files = FileSet()
    try:
        yield files
    except BaseException:
        files.discard()
        raise
    try:
        written = files.commit()
    except WriteError as error:
        raise BadInput(f"cannot replace {echo_path(error.filename)}: {error.strerror}") from None
    for path in written if announce else ():
        _wrote(path)


def _wrote(path) -> None:
    errors.print(f"wrote {escape(str(path))}", highlight=False)


def _write_csv(frame, path: Optional[Path], files, option: str = "--csv"):
    if path is not None:
        with _writing(option, path), files.writing(path) as temporary:
            frame.to_csv(temporary, index=False)


def _save_figure(figure, path: Path, files, option: str = "--plot") -> None:
    from dctsync import plots

    with _writing(option, path), files.writing(path) as temporary:
        plots.save(figure, temporary, fmt=path.suffix.lstrip(".").lower())


def json_ready(value):
    """``value`` with every non-finite float replaced by ``None`` (JSON ``null``).

    ``null`` in dctsync's JSON means "not defined here": a metric that does not apply (no speed
    matching in a run that timed out), or a quantity with no finite value at that point.
    """
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: json_ready(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(item) for item in value]
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:  # a numpy scalar
        return json_ready(value.item())
    return value


def _print_json(value) -> None:
    """Strict JSON on stdout (never NaN or Infinity; see :func:`json_ready`)."""
    print(json.dumps(json_ready(value), indent=2, allow_nan=False))


#: API keywords and the options of the command line that set them.
OPTION_OF = {"initial_target_speed_rpm": "--initial-speed-rpm", "output_speed_rpm": "--output-speed-rpm",
             "engine_speed_rpm": "--engine-speed-rpm", "vehicle_speed_kmh": "--vehicle-speed-kmh",
             "force_profile.law": "--force-profile", "force_profile.rise_time_s": "--rise-time-s",
             "force_profile.time_constant_s": "--time-constant-s", "force_profile.dead_time_s": "--dead-time-s",
             "sleeve_force_n": "--sleeve-force-n", "dog_alignment": "--dog-alignment", "temperature_c": "--temperature",
             "engine": "--engine", "target_gear": "--target", "engaged_gear": "--engaged",
             "open_flow_l_min": "--open-flow-l-min", "initial_film": "--initial-film"}


def _keywords_as_options(text: str, renames: dict) -> str:
    """``text`` with every API keyword of ``renames`` (``engine_speed_rpm``) written as its option
    (``--engine-speed-rpm``); plain words (``engine``) and file paths (``engine.max_speed_rpm``) stay."""
    for keyword, option in renames.items():
        if "_" in keyword:
            text = re.sub(rf"(?<![\w.-]){re.escape(keyword)}(?!\w)", option, text)
    return text


#: Short forms of options: a refusal names the option as the user wrote it.
#: Other spellings of an option (issue 21: the unit in the name, ``--temperature-c``; the short ``-t``).
SHORT_OPTIONS = {"--temperature": ("--temperature-c", "-t")}
#: The arguments of the running command (set by :func:`main`).
_ARGV: list = []


def _as_written(renames: dict) -> dict:
    """``renames`` with each option the user gave in another spelling (``--temperature-c``, ``-t``) renamed to it."""
    short = {long: next(alias for alias in aliases if alias in _ARGV) for long, aliases in SHORT_OPTIONS.items()
             if long not in _ARGV and any(alias in _ARGV for alias in aliases)}
    return {keyword: short.get(option, option) for keyword, option in renames.items()}


@contextmanager
def _as_options(renames: dict):
    """Refusals of the Python API name the command-line option instead of the keyword."""
    renames = _as_written(renames)
    try:
        yield
    except ConfigError as error:
        problems = [(renames.get(path, path), _keywords_as_options(message, renames)) for path, message in error.problems]
        raise type(error)(problems) from None
    except NoEquilibriumError:
        raise
    except ValueError as error:
        text = str(error)
        for keyword, option in renames.items():
            if text.startswith(keyword + " ") or text.startswith(keyword + ":"):
                raise BadInput(option + _keywords_as_options(text[len(keyword):], renames)) from None
        raise


# ----------------------------------------------------------------------------- fluid, schema


# ----------------------------------------------------------------------------- components


# ----------------------------------------------------------------------------- drag


# ----------------------------------------------------------------------------- shift


# ----------------------------------------------------------------------------- studies


# ----------------------------------------------------------------------------- fmu


# ----------------------------------------------------------------------------- size




def _print_extrapolated_rows(frame) -> None:
    """Below a table marked with *: each reason and the rows (shift at temperature) it concerns."""
    rows_of: dict = {}
    for row in frame.itertuples():
        for reason in filter(None, row.extrapolation_reasons.split(" | ")):
            rows_of.setdefault(reason, []).append(f"{row.shift} at {row.temperature_c:g} °C")
    for reason, rows in rows_of.items():
        console.print(f"[yellow]extrapolated[/] (* {escape(', '.join(rows))}): {escape(reason)}", markup=True, highlight=False)


def _say_if_compiling(command_name: str, engine: str) -> None:
    """Tell the person that the engine compiles first when numba's cache is cold (minutes, once)."""
    from dctsync import _compiling

    if engine in _compiling.KINDS and _compiling.is_cold(engine):
        errors.print(f"{command_name}: {_compiling.notice((engine,))}", markup=False, highlight=False, soft_wrap=True)
