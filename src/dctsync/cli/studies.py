"""``dctsync reproduce`` and ``dctsync calibrate``: the paper's study and the sleeve-force fit.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.markup import escape

from dctsync._config import echo, echo_path
from dctsync.cli.common import (
    TRANSMISSION_OPTION,
    BadInput,
    _print_json,
    _say_if_compiling,
    _table,
    _transmission,
    app,
    console,
)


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
