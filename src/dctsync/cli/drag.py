"""``dctsync drag``: the drag at the target synchroniser and the free-wheeling speed; ``--idle`` the open
clutches' drag on the idling engine.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer
from rich.markup import escape
from rich.text import Text

from dctsync._config import echo_path
from dctsync.cli.common import (
    FIGURE_FORMATS,
    OPTION_OF,
    TRANSMISSION_OPTION,
    BadInput,
    _as_options,
    _check_output,
    _outputs,
    _print_extrapolated_rows,
    _print_json,
    _same_file,
    _save_figure,
    _table,
    _transmission,
    _write_csv,
    app,
    console,
)

if TYPE_CHECKING:  # the models load when a command runs, not for --help or --version
    from dctsync.transmission import Transmission


@app.command(short_help="Drag at the target synchroniser; free-wheeling speed.")
def drag(target: Optional[int] = typer.Option(None, "--target", help="Gear being synchronised."),
         engaged: Optional[int] = typer.Option(None, "--engaged", help="Gear whose clutch is engaged."),
         temperature: Optional[float] = typer.Option(None, "--temperature-c", "--temperature", "-t", help="Oil temperature [°C] (default 40; with --all: 0, 40 and 60)."),
         output_speed_rpm: float = typer.Option(1500.0, "--output-speed-rpm", help="Speed of the target's output shaft (sleeve) [rpm], 0 to 20000."),
         all_shifts: bool = typer.Option(False, "--all", help="Every adjacent up- and downshift at 0, 40 and 60 °C."),
         idle: bool = typer.Option(False, "--idle", help="Both open packs' drag on the idling engine, vehicle at rest and gears preselected, at -20, 0, 20 and 40 °C."),
         plot: Optional[Path] = typer.Option(None, "--plot", help="Write the figure (png/svg/pdf)."),
         csv: Optional[Path] = typer.Option(None, "--csv", help="Write the numbers as CSV."),
         as_json: bool = typer.Option(False, "--json", help="Print JSON."),
         transmission: Optional[Path] = TRANSMISSION_OPTION):
    """Drag reflected to the target synchroniser and the free-wheeling speed.

    Example: 'dctsync drag --target 3 --engaged 4 --temperature-c 40 --plot drag.png'.
    """
    from dctsync.reflection import COMPONENT_LABELS, COMPONENTS, RPM, check_sleeve_speed_rpm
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
                          "components_at_free_wheel_nm": at_free_wheel.components_nm,
                          "modes_at_free_wheel_nm": at_free_wheel.modes_nm,
                          "components_at_sync_nm": result["at_sync"].components_nm,
                     "total_at_sync_nm": result["at_sync"].total_nm,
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
            table.add_row(COMPONENT_LABELS[name], mode, f"{at_free_wheel.components_nm[name]:+.4f}",
                          f"{result['at_sync'].components_nm[name]:+.4f}")
        table.add_row(Text("total", style="bold"), "", f"{at_free_wheel.total_nm:+.4f}", f"{result['at_sync'].total_nm:+.4f}")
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
