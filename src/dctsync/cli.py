"""The 'dctsync' command line.

Exit codes: 0 success, 2 bad input (one line naming the field and what is allowed), 1 a failure
of ours.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import typer

try:  # typer >= 0.20 vendors click; older versions use the click package
    from typer._click import exceptions as click_exceptions
except ImportError:  # pragma: no cover
    from click import exceptions as click_exceptions
from rich.console import Console
from rich.markup import escape
from rich.table import Table
from rich.text import Text

import dctsync
from dctsync._config import ConfigError, echo, echo_path, problem_line, range_text
from dctsync._files import FileSet, WriteError
from dctsync._text import NOT_APPLICABLE, command
from dctsync.reflection import COMPONENT_LABELS, COMPONENTS, RPM, NoEquilibriumError, check_sleeve_speed_rpm
from dctsync.transmission import Transmission, reference_transmission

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
    if _reference_as_none(path) is None:
        return reference_transmission()
    return Transmission.from_toml(path, what="--transmission")


FIGURE_FORMATS = (".png", ".svg", ".pdf")
#: Options that name a file or folder: an empty value ("") would silently mean the current folder.
PATH_OPTIONS = ("--out", "--csv", "--plot", "--transmission")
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
SHORT_OPTIONS = {"--temperature": "-t"}
#: The arguments of the running command (set by :func:`main`).
_ARGV: list = []


def _as_written(renames: dict) -> dict:
    """``renames`` with each option the user gave in its short form (``-t``) renamed to that form."""
    short = {long: alias for long, alias in SHORT_OPTIONS.items() if alias in _ARGV and long not in _ARGV}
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


@app.command(context_settings={"allow_extra_args": True}, short_help="Density, viscosity and surface tension of the ATF.")
def fluid(ctx: typer.Context,
          temperature: list[float] = typer.Option([0.0, 20.0, 40.0, 60.0], "--temperature", "-t", help="Temperatures [°C]; several may follow one flag."),
          transmission: Optional[Path] = TRANSMISSION_OPTION,
          as_json: bool = typer.Option(False, "--json", help="Print JSON.")):
    """Print the fluid's properties, e.g. 'dctsync fluid --temperature 0 20 40 60'."""
    temperatures = list(temperature)
    model = _transmission(transmission).fluid_model
    for extra in ctx.args:  # the values after the first of "--temperature 0 20 40"
        try:
            temperatures.append(float(extra))
        except ValueError:
            low, high = model.valid_range_c
            option = _as_written({"temperature_c": "--temperature"})["temperature_c"]
            raise BadInput(f"{option} = {echo(extra)}: must be a number between {low:g} and {high:g} °C "
                           "(the fluid table's validity range)") from None
    with _as_options({"temperature_c": "--temperature"}):
        rows = [model.properties(value) for value in temperatures]
    reason = model.extrapolation_reason()
    if as_json:
        _print_json([{"temperature_c": p.temperature_c, "density_kg_m3": p.density,
                      "dynamic_viscosity_pa_s": p.dynamic_viscosity, "kinematic_viscosity_m2_s": p.kinematic_viscosity,
                      "surface_tension_n_m": p.surface_tension, "extrapolated": p.extrapolated,
                      "extrapolation_reasons": [reason] if p.extrapolated else []} for p in rows])
        return
    table = _table(model.name)
    for column in ("T [°C]", "density ρ [kg/m³]", "dynamic viscosity μ [Pa s]", "kinematic viscosity ν [m²/s]", "surface tension σ [N/m]"):
        table.add_column(column, justify="right")
    for p in rows:
        table.add_row(f"{p.temperature_c:g}" + (" *" if p.extrapolated else ""), f"{p.density:.1f}", f"{p.dynamic_viscosity:.4g}",
                      f"{p.kinematic_viscosity:.3e}", f"{p.surface_tension:.4f}")
    console.print(table)
    outside = [f"{p.temperature_c:g}" for p in rows if p.extrapolated]
    if outside:
        console.print(f"[yellow]extrapolated[/] (* at {escape(', '.join(outside))} °C): {escape(reason)}", markup=True, highlight=False)


#: The input files ``dctsync schema --file`` describes, and what each is called in a title.
SCHEMA_FILES = {"transmission": "a transmission file", "study": "a study file", "sizing": "a sizing spec",
                "fmu-grid": "an FMU grid file"}


def input_schema(kind: str) -> dict:
    """The JSON Schema of an input file of ``kind`` (a key of :data:`SCHEMA_FILES`): its loader's own."""
    from dctsync.design.spec import SizingSpec
    from dctsync.fmu.table import Grid
    from dctsync.sweep.study import Study

    models = {"transmission": Transmission, "study": Study, "sizing": SizingSpec, "fmu-grid": Grid}
    return models[kind].model_json_schema()


@app.command(short_help="The schema or field reference of an input file.")
def schema(format: str = typer.Option("json", "--format", help="json (a JSON Schema) or markdown (the field reference)."),
           kind: str = typer.Option("transmission", "--file", help="Which input file: transmission, study, sizing or fmu-grid.")):
    """Print the schema of an input file, e.g. 'dctsync schema > transmission.schema.json' or
    'dctsync schema --file study --format markdown > study-fields.md'."""
    from dctsync import schema_doc

    if format not in ("json", "markdown"):
        raise BadInput(f"--format = {echo(format)}: must be json or markdown")
    if kind not in SCHEMA_FILES:
        raise BadInput(f"--file = {echo(kind)}: must be {', '.join(list(SCHEMA_FILES)[:-1])} or {list(SCHEMA_FILES)[-1]}")
    document = input_schema(kind)
    if format == "json":
        print(json.dumps(document, indent=2))
    else:
        print(schema_doc.markdown(document, f"Fields of {SCHEMA_FILES[kind]}"), end="")


# ----------------------------------------------------------------------------- components


@app.command(short_help="Datasheet of the drag models at the components.")
def components(plot: Optional[Path] = typer.Option(None, "--plot", help="Write the datasheet figure (png/svg/pdf)."),
               as_json: bool = typer.Option(False, "--json", help="Print JSON."),
               transmission: Optional[Path] = TRANSMISSION_OPTION):
    """Datasheet of the drag models, e.g. 'dctsync components --plot components.png'.

    The components are those of the transmission (default: the bundled reference): the odd
    (outer) clutch pack against slip, the concentric-shaft annulus against slip, the first
    inter-shaft needle bearing and the odd shaft's support bearing against speed, the windage
    of the 3rd-gear pinion in the gear mist against speed, the 3rd-gear mesh's tooth friction
    against pinion torque, and the 3rd-gear synchroniser's unloaded cone film against slip,
    each at 0, 40 and 60 °C. The table gives each at 1000 rpm (or 20 N m pinion torque).
    """
    from dctsync.studies.components import component_curves

    _check_output(plot, "--plot", FIGURE_FORMATS, [("--transmission", transmission)])
    trans = _transmission(transmission)
    curves, table_rows = component_curves(trans)
    if as_json:
        _print_json(table_rows)
    else:
        table = _table(f"Drag models at the components of {trans.name}: torque resisting the motion [N m]")
        for column in ("component", "at", "0 °C", "40 °C", "60 °C"):
            table.add_column(column, justify="right" if column.endswith("C") else "left")
        for row in table_rows:
            table.add_row(row["component"], row["at"], *(f"{row[key]:.4g}" for key in ("0", "40", "60")))
        console.print(table)
        outside = sorted({t for row in table_rows for t in row["extrapolated_c"]})
        if outside:
            reason = _transmission(transmission).fluid_model.extrapolation_reason()
            console.print(f"[yellow]extrapolated[/] (every temperature-dependent row at {', '.join(f'{t:g}' for t in outside)} °C): "
                          f"{escape(reason)}", markup=True, highlight=False)
    if plot is not None:
        from dctsync import plots

        with _outputs() as files:
            _save_figure(plots.component_datasheet(curves, f"Drag models of the components of {trans.name}"), plot, files)


# ----------------------------------------------------------------------------- drag


@app.command(short_help="Drag at the target synchroniser; free-wheeling speed.")
def drag(target: Optional[int] = typer.Option(None, "--target", help="Gear being synchronised."),
         engaged: Optional[int] = typer.Option(None, "--engaged", help="Gear whose clutch is engaged."),
         temperature: Optional[float] = typer.Option(None, "--temperature", "-t", help="Oil temperature [°C] (default 40; with --all: 0, 40 and 60)."),
         output_speed_rpm: float = typer.Option(1500.0, "--output-speed-rpm", help="Speed of the target's output shaft (sleeve) [rpm], 0 to 20000."),
         all_shifts: bool = typer.Option(False, "--all", help="Every adjacent up- and downshift at 0, 40 and 60 °C."),
         idle: bool = typer.Option(False, "--idle", help="Both open packs' drag on the idling engine, vehicle at rest and gears preselected, at -20, 0, 20 and 40 °C."),
         plot: Optional[Path] = typer.Option(None, "--plot", help="Write the figure (png/svg/pdf)."),
         csv: Optional[Path] = typer.Option(None, "--csv", help="Write the numbers as CSV."),
         as_json: bool = typer.Option(False, "--json", help="Print JSON."),
         transmission: Optional[Path] = TRANSMISSION_OPTION):
    """Drag reflected to the target synchroniser and the free-wheeling speed.

    Example: 'dctsync drag --target 3 --engaged 4 --temperature 40 --plot drag.png'.
    """
    from dctsync.studies.drag_tables import TEMPERATURES_C, all_shift_drag, drag_curve

    inputs = [("--transmission", transmission)]
    _check_output(plot, "--plot", FIGURE_FORMATS, inputs)
    _check_output(csv, "--csv", (".csv",), inputs)
    if csv is not None and plot is not None and _same_file(csv, plot):
        raise BadInput(f"--csv = {echo_path(csv)}: is the --plot file too; give two names")
    with _as_options(OPTION_OF):
        check_sleeve_speed_rpm(output_speed_rpm)  # before any work: the rule of drag_at_synchroniser
    trans = _transmission(transmission)
    if idle:
        if target is not None or engaged is not None or all_shifts:
            raise BadInput("--idle: both packs at the engine's idle speed; leave out --target, --engaged and --all")
        if plot is not None:
            raise BadInput("--idle: prints a table (and --csv, --json); --plot draws a shift's drag")
        _print_idle(trans, IDLE_TEMPERATURES_C if temperature is None else (temperature,), csv, as_json)
        return
    if all_shifts:
        if target is not None or engaged is not None:
            raise BadInput("--all: draws every adjacent shift; leave out --target and --engaged")
        temperatures = TEMPERATURES_C if temperature is None else (temperature,)
        with _as_options(OPTION_OF):
            frame, curves = all_shift_drag(trans, output_speed_rpm * RPM, temperatures)
        if as_json:
            _print_json(frame.to_dict(orient="records"))
        else:
            table = _table(f"Free-wheeling speed and drag at synchronism ({output_speed_rpm:g} rpm sleeve; "
                           "drag signed: + accelerates the target gear)")
            for column in ("shift", "T [°C]", "free-wheel [rpm]", "mean drag, free-wheel→sync [N m]", "drag at sync [N m]",
                           "peak |drag| [N m]"):
                table.add_column(column, justify="right")
            for row in frame.itertuples():
                table.add_row(row.shift + (" *" if row.extrapolated else ""), f"{row.temperature_c:g}",
                              f"{row.free_wheel_rpm:.0f}", f"{row.mean_drag_nm:+.2f}", f"{row.drag_at_sync_nm:+.2f}",
                              f"{row.peak_drag_nm:.2f}")
            console.print(table)
            _print_extrapolated_rows(frame)
        with _outputs() as files:
            _write_csv(frame, csv, files)
            if plot is not None:
                from dctsync.studies.drag_tables import comparison_figure

                _save_figure(comparison_figure(curves), plot, files)
        return
    if target is None or engaged is None:
        raise BadInput("--target and --engaged: both are required (or use --all)")
    temperature = 40.0 if temperature is None else temperature
    with _as_options({**OPTION_OF, "shift": "--engaged"}):
        result = drag_curve(trans, target, engaged, temperature, output_speed_rpm * RPM)
    at_free_wheel = result["at_free_wheel"]
    if as_json:
        _print_json({"target_gear": target, "engaged_gear": engaged, "temperature_c": temperature,
                          "output_speed_rpm": output_speed_rpm, "free_wheel_rpm": result["free_wheel"] / RPM,
                          "engine_speed_rpm": result["model"].engine_speed / RPM,
                          "components_at_free_wheel_nm": at_free_wheel.components,
                          "modes_at_free_wheel_nm": at_free_wheel.modes,
                          "components_at_sync_nm": result["at_sync"].components,
                     "total_at_sync_nm": result["at_sync"].total,
                     "open_clutch_at_free_wheel": result["open_clutch_at_free_wheel"],
                     "open_clutch_at_sync": result["open_clutch_at_sync"],
                     "extrapolated": bool(result["extrapolation_reasons"]),
                     "extrapolation_reasons": result["extrapolation_reasons"]})
    else:
        model = result["model"]
        console.print(f"[bold]gear {target}[/] synchronised with gear {engaged} engaged at {temperature:g} °C; "
                      f"sleeve {output_speed_rpm:g} rpm, engine {model.engine_speed / RPM:.0f} rpm", markup=True)
        console.print(f"free-wheeling speed: [bold]{result['free_wheel'] / RPM:.1f} rpm[/] "
                      f"(locked to the engine it would turn at {model.locked_speed / RPM:.1f} rpm)", markup=True)
        console.print(_open_clutch_state_line(result["open_clutch_at_free_wheel"], result["open_clutch_at_sync"]),
                      highlight=False)
        table = _table("Drag at the synchroniser [N m] (positive accelerates the target gear)")
        for column in ("component", "mode", "at free-wheel [N m]", "at synchronism [N m]"):
            table.add_column(column, justify="left" if column in ("component", "mode") else "right")
        for name in COMPONENTS:
            mode = "relative" if name in ("open_clutch", "concentric_shafts", "intershaft_bearings") else "absolute"
            table.add_row(COMPONENT_LABELS[name], mode, f"{at_free_wheel.components[name]:+.4f}",
                          f"{result['at_sync'].components[name]:+.4f}")
        table.add_row(Text("total", style="bold"), "", f"{at_free_wheel.total:+.4f}", f"{result['at_sync'].total:+.4f}")
        console.print(table)
        for reason in result["extrapolation_reasons"]:
            console.print(f"[yellow]extrapolated[/]: {escape(reason)}", markup=True, highlight=False)
    with _outputs() as files:
        _write_csv(result["frame"], csv, files)
        if plot is not None:
            from dctsync import plots

            figure = plots.drag_against_speed(result["frame"], output_speed_rpm, result["free_wheel"] / RPM,
                                              f"gear {target} synchronised, gear {engaged} engaged, {temperature:g} °C")
            _save_figure(figure, plot, files)


# ----------------------------------------------------------------------------- shift


@app.command(short_help="Simulate one synchroniser engagement (phases I-VI).")
def shift(shift_name: str = typer.Argument(..., metavar="FROM-TO", help="Shift, e.g. 4-3 (gear 4 engaged, 3 synchronised)."),
          temperature: float = typer.Option(40.0, "--temperature", "-t", help="Oil temperature [°C]."),
          output_speed_rpm: Optional[float] = typer.Option(None, "--output-speed-rpm", help="Sleeve (output shaft) speed [rpm] (default 1500 when no operating point is given)."),
          engine_speed_rpm: Optional[float] = typer.Option(None, "--engine-speed-rpm", help="Operating point: engine speed in the engaged gear [rpm]."),
          vehicle_speed_kmh: Optional[float] = typer.Option(None, "--vehicle-speed-kmh", help="Operating point: vehicle speed [km/h]."),
          sleeve_force_n: Optional[float] = typer.Option(None, "--sleeve-force-n", help="Settled actuator force [N] (default: the transmission's)."),
          force_profile: Optional[str] = typer.Option(None, "--force-profile", help="Actuator force law: constant, ramp, first_order or table (default: the transmission's)."),
          rise_time_s: Optional[float] = typer.Option(None, "--rise-time-s", help="Ramp rise time [s]."),
          time_constant_s: Optional[float] = typer.Option(None, "--time-constant-s", help="First-order time constant [s]."),
          dead_time_s: Optional[float] = typer.Option(None, "--dead-time-s", help="Dead time of the ramp or first-order law [s]."),
          initial_speed_rpm: Optional[float] = typer.Option(None, "--initial-speed-rpm", help="Target speed at start [rpm] (default: free-wheeling)."),
          dog_alignment: float = typer.Option(0.5, "--dog-alignment", help="Sleeve tooth position at dog contact, fraction of pitch from a gap centre [0, 1)."),
          open_flow_l_min: Optional[float] = typer.Option(None, "--open-flow-l-min", help="Flow to the open clutch pack from the start [L/min] (default: its cooling strategy's at the temperature)."),
          flow_cut_s: Optional[float] = typer.Option(None, "--flow-cut-s", help="Cut the open clutch's flow to 0 at this time from the shift's start [s]; -0.5: half a second before it."),
          clutch_opened_s: Optional[float] = typer.Option(None, "--clutch-opened-s", help="The open clutch was released this long before the shift [s, < 0]: its film starts steady with the pack's slipping flow, then gets the open flow."),
          initial_film: str = typer.Option("steady", "--initial-film", help="The open clutch's film at the start: steady, full or empty."),
          engine: str = typer.Option("compiled", "--engine", help="compiled or reference."),
          plot: Optional[Path] = typer.Option(None, "--plot", help="Write the engagement figure (png/svg/pdf)."),
          csv: Optional[Path] = typer.Option(None, "--csv", help="Write the trace as CSV (time_s unique and increasing; one row per event)."),
          dt_ms: Optional[float] = typer.Option(None, "--dt-ms", help="With --csv: write the trace on this fixed time step [ms] (0.0001 to 10), events kept as rows."),
          as_json: bool = typer.Option(False, "--json", help="Print outcome, events and metrics as JSON."),
          transmission: Optional[Path] = TRANSMISSION_OPTION):
    """Simulate one synchroniser engagement, e.g. 'dctsync shift 4-3 --temperature 40 --plot shift.png'."""
    from dctsync.shift import MAX_RESAMPLED_ROWS, simulate_shift

    inputs = [("--transmission", transmission)]
    _check_output(plot, "--plot", FIGURE_FORMATS, inputs)
    _check_output(csv, "--csv", (".csv",), inputs)
    if csv is not None and plot is not None and _same_file(csv, plot):
        raise BadInput(f"--csv = {echo_path(csv)}: is the --plot file too; give two names")
    if dt_ms is not None and csv is None:
        raise BadInput("--dt-ms: sets the step of the --csv trace; add --csv FILE")
    if dt_ms is not None and not 1e-4 <= dt_ms <= 10.0:
        raise BadInput(f"--dt-ms = {dt_ms:g}: must be between 0.0001 and 10 ms")
    if sleeve_force_n is not None:
        from dctsync.shift import check_sleeve_force

        with _as_options(OPTION_OF):
            check_sleeve_force(sleeve_force_n)  # before any work: the rule of simulate_shift
    trans = _transmission(transmission)
    _check_force_law(trans, force_profile, {"--rise-time-s": rise_time_s, "--time-constant-s": time_constant_s,
                                            "--dead-time-s": dead_time_s})
    law = {key: value for key, value in (("law", force_profile), ("rise_time_s", rise_time_s),
                                         ("time_constant_s", time_constant_s), ("dead_time_s", dead_time_s)) if value is not None}
    flow = _open_clutch_options(trans, shift_name, temperature, open_flow_l_min, flow_cut_s, clutch_opened_s)
    options = dict(engine_speed_rpm=engine_speed_rpm, vehicle_speed_kmh=vehicle_speed_kmh, sleeve_force_n=sleeve_force_n,
                   force_profile=law or None, initial_target_speed_rpm=initial_speed_rpm, dog_alignment=dog_alignment,
                   engine=engine, initial_film=initial_film, **flow)
    _say_if_compiling("shift", engine)
    with _as_options({**OPTION_OF, "shift": "FROM-TO", **FLOW_OPTION_OF}):
        result = simulate_shift(trans, shift_name, temperature, output_speed_rpm,
                                record=plot is not None or csv is not None, **options)
        advice = None
        if result.outcome not in ("engaged", "did_not_finish"):
            from dctsync.advice import engagement_advice

            advice = engagement_advice(trans, shift_name, temperature, output_speed_rpm=output_speed_rpm, **options)
    if dt_ms is not None and result.outcome != "did_not_finish" and result.resampled_rows(dt_ms * 1e-3) > MAX_RESAMPLED_ROWS:
        raise BadInput(f"--dt-ms = {dt_ms:g}: the {result.events[-1]['time_s'] * 1e3:.4g} ms run would give "
                       f"{result.resampled_rows(dt_ms * 1e-3):,} rows, more than the {MAX_RESAMPLED_ROWS:,} allowed; "
                       f"use --dt-ms {result.finest_step_s() * 1e3:.2g} or more")
    if as_json:
        _print_json({**result.to_dict(), **({"advice": advice} if advice is not None else {})})
    if result.outcome == "did_not_finish":  # a failure of ours, not a result: nothing written, exit 1
        errors.print(f"error: {result.shift} at {result.temperature_c:g} °C did not finish: {result.reason}",
                     markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(1)
    if not as_json:
        _print_shift(result)
        if advice is not None:
            console.print(f"[bold]to engage[/]: {escape(advice['text'])}", markup=True, highlight=False)
        _print_thermal(result, trans.gear(result.target_gear).synchroniser)
    with _outputs() as files:
        if csv is not None:
            _write_csv(result.trace if dt_ms is None else result.resample(dt_ms * 1e-3), csv, files)
        if plot is not None:
            from dctsync import plots

            _save_figure(plots.engagement_figure(result), plot, files)


#: API keywords of the open clutch's flow options, as ``shift`` names them.
FLOW_OPTION_OF = {"flow_changes": "--flow-cut-s/--clutch-opened-s"}


def _open_clutch_options(trans: Transmission, shift_name: str, temperature: float, open_flow_l_min, flow_cut_s,
                         clutch_opened_s) -> dict:
    """``simulate_shift`` keywords of the open clutch's flow options of ``shift``."""
    changes = []
    if clutch_opened_s is not None:
        if not -60.0 <= clutch_opened_s < 0.0:
            raise BadInput(f"--clutch-opened-s = {clutch_opened_s:g}: must be before the shift, between -60 and 0 s")
        if open_flow_l_min is not None:
            raise BadInput("--clutch-opened-s: the film starts with the pack's slipping flow; leave out --open-flow-l-min")
        from dctsync.cooling import open_pack

        try:
            _, target = trans.shift_pair(shift_name)
            trans.check_temperature(temperature)
        except ValueError:
            return {}  # simulate_shift refuses the shift or the temperature with its own message
        strategy = open_pack(trans, target)[1].cooling
        open_flow_l_min = strategy.slipping_flow(temperature, trans.fluid_model)
        changes.append((clutch_opened_s, strategy.open_flow(temperature, trans.fluid_model)))
    if flow_cut_s is not None:
        if clutch_opened_s is not None and not flow_cut_s > clutch_opened_s:
            raise BadInput(f"--flow-cut-s = {flow_cut_s:g}: must be after --clutch-opened-s = {clutch_opened_s:g}")
        changes.append((flow_cut_s, 0.0))
    return {"open_flow_l_min": open_flow_l_min, "flow_changes": changes}


def _print_extrapolated_rows(frame) -> None:
    """Below a table marked with *: each reason and the rows (shift at temperature) it concerns."""
    rows_of: dict = {}
    for row in frame.itertuples():
        for reason in filter(None, row.extrapolation_reasons.split(" | ")):
            rows_of.setdefault(reason, []).append(f"{row.shift} at {row.temperature_c:g} °C")
    for reason, rows in rows_of.items():
        console.print(f"[yellow]extrapolated[/] (* {escape(', '.join(rows))}): {escape(reason)}", markup=True, highlight=False)


#: The force laws that read each time option (docs/actuator.md); any other law would ignore it.
LAWS_OF_OPTION = {"--rise-time-s": ("ramp",), "--time-constant-s": ("first_order",), "--dead-time-s": ("ramp", "first_order")}


def _check_force_law(trans: Transmission, force_profile: Optional[str], times: dict) -> None:
    """Refuse a time option the force law would ignore, and a table law without a table in the file."""
    from dctsync.transmission import FORCE_PROFILES, MAX_FORCE_TABLE_POINTS

    law = trans.actuator.force_profile if force_profile is None else force_profile
    if law not in FORCE_PROFILES:
        return  # simulate_shift refuses it with the laws it knows
    for option, value in times.items():
        if value is not None and law not in LAWS_OF_OPTION[option]:
            which = (f"--force-profile {law}" if force_profile is not None
                     else f"the transmission's force law, {law} (actuator.force_profile; or give --force-profile)")
            laws = LAWS_OF_OPTION[option]
            raise BadInput(f"{option}: is used only by the {' and '.join(laws)} force law{'s' if len(laws) > 1 else ''}, "
                           f"not by {which}")
    points = len(trans.actuator.force_table_times_s)
    if law == "table" and points < 2:
        raise BadInput(f"--force-profile = 'table': the table comes from actuator.force_table_times_s and "
                       f"actuator.force_table_fractions in the --transmission file, 2 to {MAX_FORCE_TABLE_POINTS} "
                       f"points; it has {points}")


def _say_if_compiling(command_name: str, engine: str) -> None:
    """Tell the person that the engine compiles first when numba's cache is cold (minutes, once)."""
    from dctsync import _compiling

    if engine in _compiling.KINDS and _compiling.is_cold(engine):
        errors.print(f"{command_name}: {_compiling.notice((engine,))}", markup=False, highlight=False, soft_wrap=True)


def _print_shift(result):
    m = result.metrics
    law = ", ".join([f"{result.force_profile['law']} law"] + [
        f"{key} {value if isinstance(value, list) else format(value, 'g')}"
        for key, value in result.force_profile.items() if key != "law"])  # ramp law, dead_time_s 0, rise_time_s 0.005
    colour = "green" if result.outcome == "engaged" else "red"
    clutch = result.open_clutch
    console.print(f"[bold]{result.shift}[/] at {result.temperature_c:g} °C: [bold {colour}]{result.outcome}[/] — {escape(result.reason)}",
                  markup=True)
    console.print(f"target gear from {m['initial_target_speed_rpm']:.1f} rpm to the sleeve's {m['sleeve_speed_rpm']:.0f} rpm; "
                  f"engine {m['engine_speed_rpm']:.0f} rpm in gear {result.engaged_gear}, "
                  f"{m['engine_speed_after_shift_rpm']:.0f} rpm in gear {result.target_gear} after; force {m['sleeve_force_n']:.0f} N "
                  f"({escape(law)}); "
                  f"T_C {m['cone_torque_nm']:.1f} N m, T_I {m['index_torque_nm']:.1f} N m")
    console.print(_open_clutch_line(clutch), highlight=False)
    for reason in result.extrapolation_reasons:
        console.print(f"[yellow]extrapolated[/]: {escape(reason)}", markup=True, highlight=False)
    timeline = _table("Phase timeline")
    for column in ("phase", "name", "from [ms]", "duration [ms]"):
        timeline.add_column(column, justify="right" if "ms" in column else "left")
    events = result.events
    for event, following in zip(events, events[1:]):
        timeline.add_row(event["phase"], event["name"], f"{event['time_s'] * 1e3:.2f}",
                         f"{(following['time_s'] - event['time_s']) * 1e3:.2f}")
    console.print(timeline)
    metrics = _table("Metrics")
    metrics.add_column("quantity")
    metrics.add_column("value", justify="right")
    rows = [
        ("speed-matching time [ms]", (("speed_matching_time_s", ".2f", 1e3),)),
        ("engagement time [ms]", (("engagement_time_s", ".2f", 1e3),)),
        ("cone friction work [J]", (("cone_friction_work_j", ".4g", 1.0),)),
        ("specific friction work [J/mm²]", (("specific_friction_work_j_mm2", ".4g", 1.0),)),
        ("mean / peak friction power [W/mm²]", (("mean_friction_power_w_mm2", ".4f", 1.0), ("peak_friction_power_w_mm2", ".4f", 1.0))),
        ("mean drag (signed: + accelerates the gear) / peak |drag| in speed matching [N m]",
         (("mean_drag_nm", "+.3f", 1.0), ("peak_drag_nm", ".3f", 1.0))),
        ("largest |slip| after unblocking [rpm]", (("max_slip_after_unblocking_rpm", ".4g", 1.0),)),
        ("ring impact energy [J]", (("ring_impact_energy_j", ".3f", 1.0),)),
        ("synchronising force (mean in III) [N]", (("synchronising_force_n", ".1f", 1.0),)),
        ("peak dog-chamfer force [N] / second-bump ratio [-]", (("dog_peak_contact_force_n", ".1f", 1.0),
                                                                ("second_bump_ratio", ".3f", 1.0))),
        ("dog contact impulse [N s]", (("dog_contact_impulse_n_s", ".3f", 1.0),)),
    ]
    for name, parts in rows:
        values = [_shown(result, metric, form, scale) for metric, form, scale in parts]
        reasons = sorted({result.why_undefined(metric) for metric, _, _ in parts} - {""})
        metrics.add_row(name, " / ".join(values) + "".join(f" ({reason})" for reason in reasons))
    console.print(metrics)
    classical = Table(title="Classical estimate (Socin & Walters) beside the simulation")
    for column in ("case", "time [ms]", "energy [J]", "time ratio [-]", "energy ratio [-]"):
        classical.add_column(column, justify="right")
    classical.add_row("simulated", _shown(result, "speed_matching_time_s", ".2f", 1e3),
                      _shown(result, "cone_friction_work_j", ".3f"),
                      *(["1", "1"] if math.isfinite(m["speed_matching_time_s"]) else [NOT_APPLICABLE] * 2))
    notes = {result.why_undefined(metric) for metric in ("speed_matching_time_s", "cone_friction_work_j")}
    force = m["synchronising_force_n"]
    varying = math.isfinite(force) and force != m["sleeve_force_n"]
    with_force = f" at {force:.0f} N mean force" if varying else ""
    for case, label in (("design", "2 N m design drag"), ("mean_drag", "simulated mean drag")):
        label += with_force
        keys = (f"classical_{case}_time_s", f"classical_{case}_energy_j", f"classical_{case}_time_ratio",
                f"classical_{case}_energy_ratio")
        classical.add_row(label, _shown(result, keys[0], ".2f", 1e3), *(_shown(result, key, ".3f") for key in keys[1:]))
        notes |= {result.why_undefined(key) for key in keys}
    console.print(classical)
    if varying:
        console.print(f"The classical rows are computed with the mean force in speed matching ({force:.0f} N), "
                      f"not the settled {m['sleeve_force_n']:.0f} N: the force law varies it there.", highlight=False)
    for note in sorted(notes - {""}):
        console.print(f"{NOT_APPLICABLE}: {note}", highlight=False)


#: Oil temperatures of ``drag --idle`` [°C]: the winter idle of issue 20 beside the warm one.
IDLE_TEMPERATURES_C = (-20.0, 0.0, 20.0, 40.0)


def _print_idle(trans: Transmission, temperatures, csv: Optional[Path], as_json: bool) -> None:
    """``drag --idle``: the drag both open packs put on the idling engine (:func:`dctsync.cooling.idle_drag`)."""
    import pandas as pd

    from dctsync._units import with_units
    from dctsync.cooling import idle_drag

    with _as_options(OPTION_OF):
        rows = [idle_drag(trans, t) for t in temperatures]
    frame = with_units(pd.DataFrame(rows)[["temperature_c", "engine_speed_rpm", "odd_nm", "even_nm", "total_nm",
                                          "odd_flow_l_min", "even_flow_l_min", "odd_oil_fraction", "even_oil_fraction"]])
    if as_json:
        _print_json(frame.to_dict(orient="records"))
    else:
        table = _table(f"Open-clutch drag on the idling engine ({rows[0]['engine_speed_rpm']:g} rpm, both input shafts "
                       "held: vehicle at rest, gears preselected; films steady)")
        for column in ("T [°C]", "odd pack [N m]", "even pack [N m]", "both [N m]", "flow odd / even [L/min]",
                       "oil in the gaps odd / even [-]"):
            table.add_column(column, justify="right")
        for row in rows:
            shares = ("—" if row["odd_oil_fraction"] is None else
                      f"{row['odd_oil_fraction']:.3f} / {row['even_oil_fraction']:.3f}")
            table.add_row(f"{row['temperature_c']:g}", f"{row['odd_nm']:.2f}", f"{row['even_nm']:.2f}",
                          f"{row['total_nm']:.2f}", f"{row['odd_flow_l_min']:.3g} / {row['even_flow_l_min']:.3g}", shares)
        console.print(table)
        if rows[0]["odd_oil_fraction"] is None:
            console.print("—: the paper variant's film (Yuan's, of the printed equations) has no oil share", highlight=False)
        outside = [f"{row['temperature_c']:g}" for row in rows if row["temperature_c"] < trans.fluid_model.fitted_range_c[0]
                   or row["temperature_c"] > trans.fluid_model.fitted_range_c[1]]
        if outside:
            console.print(f"[yellow]extrapolated[/] (at {', '.join(outside)} °C): "
                          f"{escape(trans.fluid_model.extrapolation_reason())}", markup=True, highlight=False)
    with _outputs() as files:
        _write_csv(frame, csv, files)


def _open_clutch_state_line(free_wheel: dict, sync: dict) -> str:
    """The open clutch's flow and steady film at the free-wheeling speed and at synchronism (``drag``)."""
    grooves = "smooth plates" if free_wheel["grooves"] == "none" else f"{free_wheel['grooves']} grooves"
    text = f"open clutch ({free_wheel['pack']} pack, {grooves}): {free_wheel['flow_l_min']:.3g} L/min"
    if free_wheel["oil_fraction"] is not None:
        text += (f"; its steady film covers {free_wheel['oil_fraction']:.1%} of the gaps at the free-wheeling speed, "
                 f"{sync['oil_fraction']:.1%} at synchronism")
    if free_wheel["film_time_constant_s"] is not None:
        text += f" (time constant {free_wheel['film_time_constant_s']:.3g} s there)"
    return text


def _open_clutch_line(clutch: dict) -> str:
    """The open clutch's flow and film in one line (:func:`dctsync.cooling.film_summary`)."""
    film = {"dynamic": "its film fills and drains in time", "steady": "its film steady",
            "paper": "Yuan's film of the printed equations"}[clutch["film"]]
    grooves = "smooth plates" if clutch["grooves"] == "none" else f"{clutch['grooves']} grooves"
    text = f"open clutch ({clutch['pack']} pack, {grooves}, {film}): {clutch['flow_l_min']:.3g} L/min"
    for change in clutch["flow_changes"]:
        text += f", {change['flow_l_min']:.3g} L/min from {change['time_s'] * 1e3:+.0f} ms"
    if clutch["oil_fraction_start"] is not None:
        text += (f"; oil covers {clutch['oil_fraction_start']:.1%} of its gaps at the start, "
                 f"{clutch['oil_fraction_end']:.1%} at the end")
    if clutch["film_time_constant_s"] is not None:
        text += f"; film time constant {clutch['film_time_constant_s']:.3g} s"
    return text


def _print_thermal(result, synchroniser):
    """The thermal load of the cones against their material's limits (dctsync.thermal)."""
    from dctsync.thermal import THERMAL_LIMITS, cone_material

    material = cone_material(synchroniser.cone_material)
    table = _table(f"Thermal load ({material.key} cones)")
    for column in ("quantity", "value", "limit", "margin"):
        table.add_column(column, justify="left" if column == "quantity" else "right")
    m = result.metrics
    rows = [("specific friction work [J/mm²]", "specific_friction_work"), ("mean friction power [W/mm²]", "friction_power"),
            ("ring bulk temperature rise [K]", "ring_bulk_temperature_rise_k"), ("flash temperature rise [K]", "flash_temperature_rise_k")]
    notes = set()
    for label, name in rows:
        limit, metric, margin = THERMAL_LIMITS.get(name, (None, name, None))
        table.add_row(label, _shown(result, metric, ".4g" if limit else ".3g"), format(m[limit], "g") if limit else NOT_APPLICABLE,
                      _shown(result, margin, "+.0%") if margin else NOT_APPLICABLE)
        notes |= {result.why_undefined(metric), result.why_undefined(margin) if margin else ""}
    console.print(table)
    if result.thermal_limit_exceeded:
        console.print(f"[bold red]thermal limit exceeded[/]: {result.thermal_limit.replace('_', ' ')} "
                      f"(margin {result.thermal_margin:+.0%}); the outcome above is the engine's", markup=True)
    elif math.isfinite(result.thermal_margin):
        console.print(f"thermal: within the {material.key} limits, margin {result.thermal_margin:+.0%} "
                      f"({result.thermal_limit.replace('_', ' ')} binds)", highlight=False)
    else:
        console.print(f"thermal: {NOT_APPLICABLE} ({result.why_undefined('thermal_margin')})", highlight=False)
    notes.add("no published limit on the temperatures: estimates beside the limits (docs/thermal.md)")
    for note in sorted(notes - {""}):
        console.print(f"{NOT_APPLICABLE}: {note}", highlight=False)


def _shown(result, metric: str, form: str, scale: float = 1.0) -> str:
    """A metric for people: formatted, or "—" where it does not apply (the reason goes beside it)."""
    return NOT_APPLICABLE if result.why_undefined(metric) else format(result.metrics[metric] * scale, form)


# ----------------------------------------------------------------------------- studies


@app.command(short_help="Reproduce the paper: figures, tables, report.html.")
def reproduce(out: Path = typer.Option(..., "--out", help="Output folder."),
              transmission: Optional[Path] = TRANSMISSION_OPTION,
              fmt: str = typer.Option("png", "--format", help="png, svg or pdf."),
              quick: bool = typer.Option(False, "--quick", help="Fewer plot points, smaller images and the reduced robustness study (same code path), for CI."),
              no_sensitivity: bool = typer.Option(False, "--no-sensitivity", help="Skip the robustness study (+-20 % of every assumed parameter)."),
              force: bool = typer.Option(False, "--force", help="Write into a folder that is not empty (replacing an earlier reproduction).")):
    """Reproduce the paper's study on both model variants (the paper's figures 3-12 and a figure 13 beyond it, CSVs,
    comparison.md, robustness, report.html).

    Example: 'dctsync reproduce --out results' then open 'results/report.html'.
    """
    from dctsync.studies.reproduce import output_problem, run

    if fmt not in ("png", "svg", "pdf"):
        raise BadInput(f"--format = {echo(fmt)}: must be png, svg or pdf")
    if out.exists() and not out.is_dir():
        raise BadInput(f"--out = {echo_path(out)}: is a file; give a folder")
    problem = output_problem(out, quick, force)
    if problem:
        raise BadInput(f"--out = {echo_path(out)}: {problem}")
    run(out, _transmission(transmission), fmt=fmt, quick=quick, transmission_path=transmission,
        with_sensitivity=not no_sensitivity, force=force)


@app.command(short_help="Fit the sleeve force to the 20 ms speed matching.")
def calibrate(transmission: Optional[Path] = TRANSMISSION_OPTION,
              as_json: bool = typer.Option(False, "--json", help="Print JSON.")):
    """Fit the sleeve force of each model variant to the 20 ms speed matching (docs/reproduction.md), e.g. 'dctsync calibrate --json'."""
    from dctsync.studies.calibration import calibrate as run_calibration

    trans = _transmission(transmission)
    _say_if_compiling("calibrate", "compiled")
    result = run_calibration(trans)
    if as_json:
        _print_json(result)
        return
    table = _table("Sleeve force per model variant, fitted to the 4-3 speed matching at 40 °C (20 ms)")
    for column in ("variant", "sleeve force [N]", "40 °C speed matching [ms]", "0 °C engagement [ms], predicted"):
        table.add_column(column, justify="right")
    for variant, fitted in result.items():
        cold = fitted["engagement_time_0c_s"]
        table.add_row(variant, f"{fitted['sleeve_force_n']:.2f}", f"{fitted['speed_matching_time_40c_s'] * 1e3:.2f}",
                      f"{cold * 1e3:.1f}" if cold is not None else f"not engaged ({fitted['outcome_0c']})")
    console.print(table)
    for variant, fitted in result.items():
        for when in ("40c", "0c"):
            for reason in fitted[f"extrapolation_reasons_{when}"]:
                console.print(f"[yellow]extrapolated[/] ({variant}, {when[:-1]} °C): {escape(reason)}", markup=True, highlight=False)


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


# ----------------------------------------------------------------------------- fmu


@app.command(short_help="Export the drag at a synchroniser as an FMU.")
def fmu(shift_name: str = typer.Argument(..., metavar="FROM-TO", help="Shift, e.g. 4-3 (gear 4 engaged, 3 synchronised)."),
        out: Path = typer.Option(..., "--out", help="The .fmu file to write."),
        transmission: Optional[Path] = TRANSMISSION_OPTION,
        fmi: int = typer.Option(2, "--fmi", help="FMI version: 2 or 3."),
        grid: Optional[Path] = typer.Option(None, "--grid", help="Grid TOML: input box and table tolerance (docs/fmu.md)."),
        force: bool = typer.Option(False, "--force", help="Overwrite an existing --out file."),
        allow_large: bool = typer.Option(False, "--allow-large", help="Build a table of more than 2,000,000 (slip, torque) pairs."),
        as_json: bool = typer.Option(False, "--json", help="Print what was built as JSON.")):
    """Export the drag at the target synchroniser as an FMU that needs no Python (docs/fmu.md).

    Example: 'dctsync fmu 4-3 --out drag.fmu' (add '--fmi 3' for FMI 3.0).
    """
    from dctsync.fmu import MissingToolError, export
    from dctsync.fmu.export import MISSING_TOOL_EXIT_CODE
    from dctsync.fmu.table import read_grid

    _check_output(out, "--out", (".fmu",))
    if fmi not in FMI_VERSIONS:
        raise BadInput(f"--fmi = {fmi}: must be {' or '.join(map(str, FMI_VERSIONS))}")
    if out.exists() and not force:
        raise BadInput(f"--out = {str(out)!r}: exists; add --force to overwrite it")
    trans = _transmission(transmission)
    grid_spec = read_grid(grid)
    trans.shift_pair(shift_name)
    errors.print("estimating the table, tabulating the drag elements and compiling the FMU ...")

    def progress(line):
        errors.print(f"fmu: {line}", markup=False, highlight=False, soft_wrap=True)

    try:
        result = export(trans, shift_name, out, fmi_version=fmi, grid=grid_spec, force=force, allow_large=allow_large,
                        progress=progress)
    except MissingToolError as error:
        errors.print(f"error: {error}", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(MISSING_TOOL_EXIT_CODE) from None
    except RuntimeError as error:
        errors.print(f"error: {'; '.join(str(error).splitlines())}", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(1) from None
    table = result.table
    summary = {"fmu": str(result.path), "fmi_version": result.fmi_version, "platforms": result.platforms,
               "shift": table.shift, "temperature_nodes": int(table.temperatures_c.size), "elements": len(table.names),
               "table_values": table.n_values, "header_bytes": result.header_bytes,
               "target_speed_rpm": list(table.box.target_speed_rpm), "sleeve_speed_rpm": list(table.box.sleeve_speed_rpm),
               "temperature_c": list(table.box.temperature_c),
               "table_seconds": round(result.table_seconds, 2), "compile_seconds": round(result.compile_seconds, 2)}
    fitted_low, fitted_high = trans.fluid_model.fitted_range_c
    box_low, box_high = table.box.temperature_c
    # the FMU flags each such input at run time (out_of_range); what the box holds is said here once
    summary["extrapolation_reasons"] = ([f"{trans.fluid_model.extrapolation_reason()}: the box's {box_low:g} to "
                                         f"{box_high:g} °C reaches beyond it, where the FMU's out_of_range output is 1"]
                                        if box_low < fitted_low or box_high > fitted_high else [])
    if as_json:
        print(json.dumps(summary, indent=2))
        return
    kinds = "co-simulation and model exchange" if fmi == 2 else "co-simulation"
    console.print(f"wrote {out}: FMI {fmi}.0 {kinds}, binaries for {', '.join(result.platforms)}"
                  + ("" if any("win" in p for p in result.platforms) else " (no win64: x86_64-w64-mingw32-gcc not found)"))
    console.print(f"table: {len(table.names)} drag elements x {table.temperatures_c.size} temperatures, "
                  f"{table.n_values:,} (slip, torque) pairs; box: target {table.box.target_speed_rpm[0]:g} to "
                  f"{table.box.target_speed_rpm[1]:.0f} rpm, sleeve {table.box.sleeve_speed_rpm[0]:g} to "
                  f"{table.box.sleeve_speed_rpm[1]:.0f} rpm, {table.box.temperature_c[0]:g} to {table.box.temperature_c[1]:g} °C; "
                  f"built in {result.table_seconds:.1f} s + {result.compile_seconds:.1f} s compile")
    for reason in summary["extrapolation_reasons"]:
        console.print(f"[yellow]extrapolated[/]: {escape(reason)}", markup=True, highlight=False)


# ----------------------------------------------------------------------------- size


SIZING_FILES = {"designs": "sizing_designs.csv", "cases": "sizing_cases.csv", "comparison": "sizing_comparison.csv",
                "transmission": "sized_transmission.toml"}


@app.command(short_help="Size the synchronisers and the actuator force.")
def size(spec: Optional[Path] = typer.Argument(None, metavar="SPEC.toml", help="Sizing spec (default: the bundled example_sizing.toml)."),
         transmission: Optional[Path] = typer.Option(None, "--transmission", help="Transmission TOML file, or 'reference' for the bundled one (default: the spec's)."),
         constant_drag_nm: Optional[float] = typer.Option(None, "--constant-drag-nm", help="Also size with this constant drag resisting synchronisation [N m] (2: the classical design value) and compare."),
         out: Optional[Path] = typer.Option(None, "--out", help="Folder for the CSV tables and the sized transmission: new or empty (or --force)."),
         plot: Optional[Path] = typer.Option(None, "--plot", help="Write the feasible-region figure (png/svg/pdf)."),
         force: bool = typer.Option(False, "--force", help="Write into an --out folder that is not empty."),
         as_json: bool = typer.Option(False, "--json", help="Print the designs and cases as JSON.")):
    """Size the synchronisers and the actuator force for every shift and temperature (docs/design.md).

    Example: 'dctsync size --out sizing --plot sizing/region.png --constant-drag-nm 2'. The bundled
    spec (shifts, temperatures, requirements, design variables) is used when SPEC is omitted; copy it
    from 'python -c "import dctsync.design.spec as s; print(s.example_spec_path())"'.
    """
    from dctsync import design
    from dctsync.design.spec import load_spec

    inputs = [("--transmission", _reference_as_none(transmission)), ("SPEC", spec)]
    _check_output(plot, "--plot", FIGURE_FORMATS, inputs, created=(out,))  # the figure may go into the new --out folder
    if constant_drag_nm is not None:
        design.check_drag(constant_drag_nm, "--constant-drag-nm")  # the rule of design.size(drag=...)
    if out is not None:
        if out.exists() and not out.is_dir():
            raise BadInput(f"--out = {echo_path(out)}: is a file; give a folder")
        if out.is_dir() and any(out.iterdir()) and not force:
            raise BadInput(f"--out = {echo_path(out)}: is not empty; choose a new or empty folder (or --force to overwrite its tables)")
        for option, path in inputs:
            if path is not None and out.is_dir() and any(_same_file(out / name, path) for name in SIZING_FILES.values()):
                raise BadInput(f"--out = {echo_path(out)}: would overwrite the {option} file; choose another folder")
    trans = None if transmission is None else _transmission(transmission)
    problem = load_spec(spec, transmission=trans, what="SPEC")
    trans = problem.load_transmission()
    options = dict(shifts=problem.shift_list(), temperatures_c=problem.temperatures(), requirements=problem.to_requirements(),
                   variables=problem.bounds(), force_sharing=problem.force_sharing, progress=True, **problem.operating_point())
    from dctsync import _compiling

    compiling = _compiling.warm_up(("sizing", "compiled"), lambda line: errors.print(
        f"size: {line}", markup=False, highlight=False, soft_wrap=True))
    results = [design.size(trans, drag="model", region=plot is not None, **options)]
    if constant_drag_nm is not None:
        results.append(design.size(trans, drag=constant_drag_nm, region=False, **options))
    comparison = design.comparison_table(*results) if len(results) == 2 else None
    if as_json:
        payload = {"sleeve_force_n": results[0].sleeve_force_n, "designs": results[0].designs.to_dict(orient="records"),
                   "cases": results[0].cases.to_dict(orient="records")}
        if comparison is not None:
            payload["constant_drag"] = {"drag_nm": constant_drag_nm, "sleeve_force_n": results[1].sleeve_force_n,
                                        "designs": results[1].designs.to_dict(orient="records"),
                                        "cases": results[1].cases.to_dict(orient="records")}
            payload["comparison"] = comparison.to_dict(orient="records")
        _print_json(payload)
    else:
        for result in results:
            _print_sizing(result, trans.name)
        if comparison is not None:
            _print_comparison(comparison, constant_drag_nm)
    written = []
    created = out is not None and not out.exists()
    try:
        with _outputs(announce=False) as files:  # the tables, the transmission and the figure: all or none
            if out is not None:
                with _writing("--out", out):
                    out.mkdir(parents=True, exist_ok=True)
                tables = {"designs": pd_concat_drag([r.designs for r in results], results),
                          "cases": pd_concat_drag([r.cases for r in results], results)}
                if comparison is not None:
                    tables["comparison"] = comparison
                for key, frame in tables.items():
                    with _writing("--out", out / SIZING_FILES[key]), files.writing(out / SIZING_FILES[key]) as temporary:
                        frame.to_csv(temporary, index=False)
                    written.append(out / SIZING_FILES[key])
                if results[0].transmission is not None:
                    with _writing("--out", out / SIZING_FILES["transmission"]):
                        files.write_text(out / SIZING_FILES["transmission"], results[0].transmission.to_toml_string())
                    written.append(out / SIZING_FILES["transmission"])
            if plot is not None and results[0].region is not None:
                from dctsync import plots

                _save_figure(plots.sizing_region(results[0].region, results[0].requirements), plot, files)
                written.append(plot)
    except BadInput:
        if created and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # the folder this call created: nothing is left of a failed write
        raise
    if plot is not None and results[0].region is None:
        errors.print("no figure: no design met every requirement, so there is no optimum to draw around", highlight=False)
    seconds = sum(r.seconds for r in results)
    runs = sum(r.runs for r in results)
    errors.print(f"size: {runs:,} engagements in {seconds:.0f} s{_compiling.compiled_note(compiling)}; "
                 + (f"wrote {', '.join(str(p) for p in written)}" if written else "nothing written (add --out DIR)"),
                 markup=False, highlight=False, soft_wrap=True)
    if out is not None and results[0].transmission is not None:
        hardest = results[0].cases.sort_values("binding_margin").iloc[0]
        replay = command("dctsync", "shift", hardest["shift"], "--temperature", f"{hardest['temperature_c']:g}",
                         "--output-speed-rpm", f"{hardest['output_speed_rpm']:.1f}",
                         "--sleeve-force-n", f"{hardest['sleeve_force_n']:.1f}",
                         "--transmission", out / SIZING_FILES["transmission"], "--plot", "shift.png")
        errors.print(f"next: {replay}", markup=False, highlight=False, soft_wrap=True)
    if not results[0].feasible:
        errors.print("no design within the bounds meets every requirement: see the cases marked 'no' (widen the bounds or relax a requirement)",
                     markup=False, highlight=False, soft_wrap=True)


def pd_concat_drag(frames, results):
    """The tables of each sizing, one below the other, with a ``drag`` column naming the drag."""
    import pandas as pd

    return pd.concat([frame.assign(drag="component model" if r.drag == "model" else f"constant {float(r.drag):g} N m")
                      for frame, r in zip(frames, results)], ignore_index=True)


def _number(value, form: str) -> str:
    return format(value, form) if isinstance(value, (int, float)) and math.isfinite(value) else NOT_APPLICABLE


#: Short names of the requirements in the printed tables, and the unit of each one's value.
REQUIREMENT_LABELS = {"engagement_time": ("time", "s", ".4f"), "mean_friction_power": ("power", "W/mm²", ".3f"),
                      "specific_friction_work": ("work", "J/mm²", ".4f"), "blocking_margin": ("T_C/T_I", "", ".3f"),
                      "engaged": ("engaged", "", "")}


def _print_sizing(result, given: str) -> None:
    """The sized designs, each above the design it started from (the transmission given, named ``given``)."""
    drag = "component drag model" if result.drag == "model" else f"constant {float(result.drag):g} N m drag"
    table = _table(f"Sized synchronisers, {drag} (second row: as given in {given})")
    for column in ("gear", "shifts", "force [N]", "cones", "d_m [mm]", "ψ [deg]", "ζ [deg]", "area [mm²]", "T_C/T_I"):
        table.add_column(column, justify="left" if column == "shifts" else "right")
    for row in result.designs.itertuples():
        table.add_row(str(row.gear), row.shifts, _number(row.sleeve_force_n_sized, ".0f"), _number(row.n_cones_sized, ".0f"),
                      _number(row.mean_cone_diameter_mm_sized, ".1f"), _number(row.cone_angle_deg_sized, ".2f"),
                      _number(row.chamfer_angle_deg_sized, ".2f"), _number(row.cone_area_mm2_sized, ".0f"),
                      _number(row.blocking_margin_sized, ".3f"))
        table.add_row("", "as given", f"{row.sleeve_force_n_reference:.0f}", str(row.n_cones_reference),
                      f"{row.mean_cone_diameter_mm_reference:g}", f"{row.cone_angle_deg_reference:g}",
                      f"{row.chamfer_angle_deg_reference:g}", f"{row.cone_area_mm2_reference:.0f}",
                      f"{row.blocking_margin_reference:.3f}", end_section=True)
    console.print(table)
    for row in result.designs.itertuples():
        if not row.feasible:
            console.print(f"gear {row.gear}: not sized: {row.why_infeasible}", highlight=False)
    cases = _table(f"Binding requirement per shift and temperature ({drag}; verified with simulate_shift)")
    for column in ("shift", "T [°C]", "meets all", "sets", "binding", "value", "limit", "margin [%]"):
        cases.add_column(column, justify="right" if column in ("T [°C]", "value", "limit", "margin [%]") else "left")
    for row in result.cases.to_dict(orient="records"):
        binding = row.get("binding_requirement") or ""
        label, unit, form = REQUIREMENT_LABELS.get(binding, ("", "", ".3g"))
        value, limit = row.get("binding_value", math.nan), row.get("binding_limit", math.nan)
        failed = REQUIREMENT_LABELS.get(row.get("failed_requirement") or "", ("",))[0]
        verdict = "yes" if row["meets_all"] else f"no: {failed}" + (f" ({row['outcome']})" if row["outcome"] != "engaged" else "")
        held = row.get("fails_with_less_force") or ""
        edge = row.get("sets") == "force" and held and not held.startswith(binding)  # an outcome edge, not a margin
        if edge:  # "engaged (block_out)": with 1 % less force the run would not engage, it would block out
            outcome = held[len("engaged ("):-1] if held.startswith("engaged (") else held
            label, unit = f"1 % less force: {outcome.replace('_', ' ')}", ""
        cases.add_row(row["shift"], f"{row['temperature_c']:g}" + (" *" if row.get("extrapolated") else ""), verdict, {"cone area": "area"}.get(row.get("sets") or "", row.get("sets") or ""),
                      f"{label} [{unit}]" if unit else label, "" if edge or not label else _number(value, form),
                      "" if edge or not label else _number(limit, form),
                      "" if edge else _number(100.0 * row.get("binding_margin", math.nan), ".1f"))
    console.print(cases)
    if "extrapolation_reasons" in result.cases:
        _print_extrapolated_rows(result.cases.assign(extrapolation_reasons=result.cases["extrapolation_reasons"].fillna("")))


def _print_comparison(comparison, drag_nm: float) -> None:
    suffix = [c for c in comparison.columns if c.startswith("sleeve_force_n_constant")][0].replace("sleeve_force_n", "")
    table = _table(f"How the component drag changes the design: component model / constant {drag_nm:g} N m")
    for column in ("gear", "shifts", "force [N]", "cones", "d_m [mm]", "area [mm²]", "area as given [mm²]"):
        table.add_column(column, justify="left" if column == "shifts" else "right")
    for row in comparison.to_dict(orient="records"):
        def pair(name, form):
            return f"{_number(row[name + '_component_drag'], form)} / {_number(row[name + suffix], form)}"
        table.add_row(str(row["gear"]), row["shifts"], pair("sleeve_force_n", ".0f"), pair("n_cones", ".0f"),
                      pair("mean_cone_diameter_mm", ".1f"), pair("cone_area_mm2", ".0f"), f"{row['cone_area_mm2_reference']:.0f}")
    console.print(table)


# ----------------------------------------------------------------------------- entry point


def _schema_range(path: str) -> str:
    """What a transmission field's refusal allows: ``between 0 and 0.2 s`` (and the range's note)."""
    from dctsync._config import range_note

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
    from dctsync.reflection import SLEEVE_SPEED_RANGE_RPM
    from dctsync.shift import DOG_ALIGNMENT_ALLOWED, INITIAL_SPEED_RANGE_RPM, sleeve_force_allowed

    needs_transmission = {"--temperature", "-t", "--engine-speed-rpm"}
    trans = _command_transmission(argv) if any(option in needs_transmission for option, _ in _option_values(argv, needs_transmission)) \
        else reference_transmission()
    low, high = trans.fluid.valid_range_c
    temperature = f"between {low:g} and {high:g} °C (the fluid table's validity range)"
    command = next((token for token in argv if not token.startswith("-")), "")
    output = (f"between {SLEEVE_SPEED_RANGE_RPM[0]:g} and {SLEEVE_SPEED_RANGE_RPM[1]:g} rpm" if command == "drag"
              else operating.allowed(trans, "output_speed_rpm"))
    return {"--temperature": temperature, "-t": temperature, "--output-speed-rpm": output,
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
NUMERIC_OPTIONS = frozenset({"--temperature", "-t", "--output-speed-rpm", "--vehicle-speed-kmh", "--engine-speed-rpm",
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


if __name__ == "__main__":
    main()
