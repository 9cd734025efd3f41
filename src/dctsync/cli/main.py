"""The console entry point :func:`main` (``dctsync`` runs it, through :func:`run`): the refusals it makes before typer
parses, and how each error becomes one line and an exit code (0 success, 2 bad input, 1 a failure of ours).
"""

from __future__ import annotations

import atexit
import os
import sys
import threading
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer

try:  # typer >= 0.20 vendors click; older versions use the click package
    from typer._click import exceptions as click_exceptions
except ImportError:  # pragma: no cover
    from click import exceptions as click_exceptions

from dctsync._config import ConfigError, echo, echo_path, problem_line, range_text
from dctsync._errors import NoEquilibriumError
from dctsync._files import WriteError
from dctsync.cli.common import (
    _ARGV,
    FMI_VERSIONS,
    PATH_OPTIONS,
    BadInput,
    _transmission,
    app,
    errors,
)

if TYPE_CHECKING:  # the models load when a command runs, not for --help or --version
    from dctsync.transmission import Transmission


def _schema_range(path: str) -> str:
    """What a transmission field's refusal allows: ``between 0 and 0.2 s`` (and the range's note)."""
    from dctsync._config import range_note
    from dctsync.transmission import Transmission

    extra = Transmission._range_of(path)
    return f"{range_text(extra)}{range_note(extra)}"


def _command_transmission(argv) -> Transmission:
    """The transmission ``argv`` names (``--transmission``), for a refusal's range; a file that cannot be read
    is refused here, as the command would refuse it."""
    given = [value for _, value in _option_values(argv, ("--transmission",))]
    return _transmission(Path(given[-1]) if given else None)


def _numeric_options(argv=()) -> dict:
    """Each numeric option and what it allows, for the refusal of a value that is not a number: the words
    of the function the command calls, for the transmission it names (the reference by default)."""
    from dctsync import operating
    from dctsync.transmission import reference_transmission
    from dctsync.reflection import SLEEVE_SPEED_RANGE_RPM
    from dctsync.shift import (
        DOG_ALIGNMENT_ALLOWED,
        INITIAL_SPEED_RANGE_RPM,
        sleeve_force_allowed,
    )

    needs_transmission = {"--temperature", "--temperature-c", "-t", "--engine-speed-rpm"}
    trans = _command_transmission(argv) if any(option in needs_transmission for option, _ in _option_values(argv, needs_transmission)) \
        else reference_transmission()
    low, high = trans.fluid.valid_range_c
    temperature = f"between {low:g} and {high:g} °C (the fluid table's validity range)"
    command = next((token for token in argv if not token.startswith("-")), "")
    output = (f"between {SLEEVE_SPEED_RANGE_RPM[0]:g} and {SLEEVE_SPEED_RANGE_RPM[1]:g} rpm" if command == "drag"
              else operating.allowed(trans, "output_speed_rpm"))
    return {"--temperature": temperature, "--temperature-c": temperature, "-t": temperature, "--output-speed-rpm": output,
            "--vehicle-speed-kmh": operating.allowed(trans, "vehicle_speed_kmh"),
            "--engine-speed-rpm": operating.allowed(trans, "engine_speed_rpm"),
            "--initial-speed-rpm": f"between {INITIAL_SPEED_RANGE_RPM[0]:g} and {INITIAL_SPEED_RANGE_RPM[1]:g} rpm",
            "--sleeve-force-n": sleeve_force_allowed(),
            "--rise-time-s": _schema_range("actuator.rise_time_s"),
            "--time-constant-s": _schema_range("actuator.time_constant_s"),
            "--dead-time-s": _schema_range("actuator.dead_time_s"),
            "--dog-alignment": DOG_ALIGNMENT_ALLOWED,
            "--dt-ms": "between 0.0001 and 10 ms", "--constant-drag-nm": "greater than 0 and at most 1000 N m"}


#: The options :func:`_numeric_options` describes.
NUMERIC_OPTIONS = frozenset({"--temperature", "--temperature-c", "-t", "--output-speed-rpm", "--vehicle-speed-kmh", "--engine-speed-rpm",
                             "--initial-speed-rpm", "--sleeve-force-n", "--rise-time-s", "--time-constant-s", "--dead-time-s",
                             "--dog-alignment", "--dt-ms", "--constant-drag-nm"})


#: The options :func:`_integer_options` describes.
INTEGER_OPTIONS = frozenset({"--workers", "--target", "--engaged", "--fmi"})


def _integer_options(argv=()) -> dict:
    """Each whole-number option and what it allows, for the refusal of a value that is not one (the gears
    those of the transmission the command reads, as :meth:`Transmission.gear` says)."""
    known = ", ".join(str(n) for n in sorted(_command_transmission(argv).gear_by_number)) \
        if any(option in ("--target", "--engaged") for option, _ in _option_values(argv, INTEGER_OPTIONS)) else ""
    gear = f"a whole number: a gear of the transmission (gears: {known})"
    from dctsync.sweep.runner import WORKERS_RANGE

    return {"--workers": f"a whole number between {WORKERS_RANGE[0]} and {WORKERS_RANGE[1]}",
            "--target": gear, "--engaged": gear, "--fmi": " or ".join(map(str, FMI_VERSIONS))}


def _option_values(argv, names):
    """``(option, value)`` of each option of ``names`` in ``argv`` that is given a value (``--x V`` or ``--x=V``)."""
    for index, token in enumerate(argv):
        option, equals, value = token.partition("=")
        if option in names and (equals or index + 1 < len(argv)):
            yield option, value if equals else argv[index + 1]


def _not_a_number_option(argv) -> Optional[str]:
    """The refusal of the first numeric option whose value is not a number (``abc``, ``''``), or of the
    first whole-number option whose value is not one (``2.5``), with what the option allows; None when
    every one is fine. ``nan`` and ``inf`` parse: the Python function the command calls refuses them,
    with the same words a Python caller gets."""
    numeric = None  # what each allows: worked out for the first refusal only (it may read the transmission)
    for option, value in _option_values(argv, NUMERIC_OPTIONS | INTEGER_OPTIONS):
        if option in INTEGER_OPTIONS:
            try:
                int(value)
            except ValueError:
                return f"{option} = {echo(value)}: must be {_integer_options(argv)[option]}"
            continue
        try:
            float(value)  # nan and inf too: the function the command calls refuses them, in its own words
        except ValueError:
            numeric = numeric or _numeric_options(argv)
            return f"{option} = {echo(value)}: must be a number {numeric[option]}"
    return None


def _empty_path_option(argv) -> Optional[str]:
    """The first path option given an empty value (``--out ""``), which would mean the current folder."""
    for option, value in _option_values(argv, PATH_OPTIONS):
        if not value.strip():
            return option
    return None


#: The fields that set the drags whose balance is the free-wheeling speed.
FREE_WHEEL_HINT = ("the target side's drags decide it: check clutches.*, gears.*.face_width_mm, bearings.*.pitch_diameter_mm, "
                   "concentric_shafts, gear_medium and fluid")


#: Most problems of one file printed; the rest are counted.
MAX_PROBLEM_LINES = 20


#: The fields an ignored-setting warning has named in this command (a study checks many values of one field).
_WARNED_FIELDS: set[str] = set()


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """A transmission's ignored setting as one ``warning:`` line on stderr, once per field and command; any other
    warning as Python shows it."""
    from dctsync.transmission import IgnoredSettingWarning

    if issubclass(category, IgnoredSettingWarning):
        field = str(message).split(" = ", 1)[0]
        if field not in _WARNED_FIELDS:
            _WARNED_FIELDS.add(field)
            errors.print(f"warning: {message}", markup=False, highlight=False, soft_wrap=True)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def main(argv=None):
    """Console entry point: bad input prints one line and exits 2."""
    argv = list(sys.argv[1:] if argv is None else argv)
    _ARGV[:] = argv
    try:
        empty = _empty_path_option(argv)
        if empty is not None:
            raise BadInput(f"{empty} = '': empty; give a {'folder' if empty == '--out' else 'file'} name")
        not_a_number = _not_a_number_option(argv)
        if not_a_number is not None:
            raise BadInput(not_a_number)
        _WARNED_FIELDS.clear()
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            code = app(args=argv, standalone_mode=False)
        if isinstance(code, int) and code:
            if code == 130:  # typer turns Ctrl-C into this return value
                raise KeyboardInterrupt
            sys.exit(code)
    except typer.Exit as done:
        sys.exit(done.exit_code)
    except typer.Abort:
        errors.print("aborted")
        sys.exit(1)
    except getattr(click_exceptions, "NoArgsIsHelpError", ()) as error:
        print(error.format_message())
        sys.exit(0)
    except click_exceptions.ClickException as error:
        errors.print(f"error: {error.format_message()}", markup=False, highlight=False, soft_wrap=True)
        sys.exit(2)
    except ConfigError as error:
        lines = str(error).splitlines()
        for line in lines[:MAX_PROBLEM_LINES]:
            errors.print(f"error: {line}", markup=False, highlight=False, soft_wrap=True)
        if len(lines) > MAX_PROBLEM_LINES:
            errors.print(f"error: ... and {len(lines) - MAX_PROBLEM_LINES} more problems", markup=False, highlight=False)
        sys.exit(2)
    except KeyboardInterrupt:
        errors.print("interrupted; a sweep continues from where it stopped with --resume", markup=False)
        sys.exit(130)
    except WriteError as error:  # every output is written beside its name first: the old file is intact
        errors.print(f"error: cannot write {echo_path(error.filename)}: {error.strerror}", markup=False, highlight=False,
                     soft_wrap=True)
        sys.exit(2)
    except OSError as error:
        where = f"{echo_path(error.filename)}: " if error.filename else ""
        errors.print(f"error: {where}{error.strerror or error}", markup=False, highlight=False, soft_wrap=True)
        sys.exit(2)
    except (BadInput, NoEquilibriumError, ValueError) as error:
        lines = str(error).splitlines() or [type(error).__name__]
        if isinstance(error, NoEquilibriumError):
            lines.append(FREE_WHEEL_HINT)
        errors.print(problem_line("error", "; ".join(lines)), markup=False,
                     highlight=False, soft_wrap=True)
        sys.exit(2)
    sys.exit(0)


def run():
    """The ``dctsync`` command: :func:`main`, then an exit without the interpreter's teardown.

    Tearing down every module and object after a command that loaded the engine (numba's and LLVM's objects among
    them) costs ~0.35 s of CPU, a quarter of a warm ``dctsync shift`` (issue 22). The exit handlers run first
    (logging, multiprocessing), and the standard streams are flushed; every file a command writes is closed by then
    (written beside, then renamed). With another thread or a child process still alive the normal exit joins
    them. An exception :func:`main` does not handle (a bug) takes the normal exit with its traceback.
    """
    try:
        main()
        code = 0
    except SystemExit as stop:
        code = stop.code
    if threading.active_count() > 1 or _children_alive():
        sys.exit(code)
    if code is not None and not isinstance(code, int):  # sys.exit("text"): the text on stderr, code 1
        print(code, file=sys.stderr)
        code = 1
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):  # a closed pipe (dctsync ... | head): as Python's own exit reports it
            code = code or 120
    os._exit(code or 0)


def _children_alive() -> bool:
    multiprocessing = sys.modules.get("multiprocessing")
    return multiprocessing is not None and bool(multiprocessing.active_children())

