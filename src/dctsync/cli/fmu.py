"""``dctsync fmu``: the drag at a synchroniser as an FMU.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer
from rich.markup import escape

from dctsync.cli.common import (
    FMI_VERSIONS,
    TRANSMISSION_OPTION,
    BadInput,
    _check_output,
    _transmission,
    app,
    console,
    errors,
)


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
