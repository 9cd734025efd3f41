"""``dctsync fluid``, ``dctsync components`` and ``dctsync schema``: what the models and the input files are,
without a simulation.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer
from rich.markup import escape

from dctsync._config import echo
from dctsync.cli.common import (
    FIGURE_FORMATS,
    TRANSMISSION_OPTION,
    BadInput,
    _as_options,
    _as_written,
    _check_output,
    _outputs,
    _print_json,
    _save_figure,
    _table,
    _transmission,
    app,
    console,
)


@app.command(context_settings={"allow_extra_args": True}, short_help="Density, viscosity and surface tension of the ATF.")
def fluid(ctx: typer.Context,
          temperature: list[float] = typer.Option([0.0, 20.0, 40.0, 60.0], "--temperature-c", "--temperature", "-t", help="Temperatures [°C]; several may follow one flag."),
          transmission: Optional[Path] = TRANSMISSION_OPTION,
          as_json: bool = typer.Option(False, "--json", help="Print JSON.")):
    """Print the fluid's properties, e.g. 'dctsync fluid --temperature-c 0 20 40 60'."""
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
    from dctsync.transmission import Transmission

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
