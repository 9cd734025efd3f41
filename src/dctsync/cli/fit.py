"""``dctsync fit``: transmission fields fitted to a user's rig measurements, with their uncertainty (docs/fit.md).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import List, Optional

import typer

from dctsync.cli.common import (
    TRANSMISSION_OPTION,
    BadInput,
    _check_out_folder,
    _outputs,
    _reference_as_none,
    _say_if_compiling,
    _table,
    _transmission,
    _writing,
    app,
    console,
    errors,
)

#: The files ``--out`` receives (and one figure per measured column of each file: fit_<file>_<column>.png).
FIT_FILES = {"transmission": "fitted_transmission.toml", "json": "fit.json", "table": "fit_table.csv",
             "correlation": "fit_correlation.csv"}
#: The measurement options and the kind each reads.
MEASUREMENT_OPTIONS = {"--clutch-drag": "clutch_drag", "--spin-down": "spin_down", "--shift-trace": "shift_trace"}


@app.command(short_help="Fit transmission fields to rig measurements, with uncertainty.")
def fit(parameter: List[str] = typer.Option([], "--parameter", help="A transmission field to fit, PATH or PATH=LOW:HIGH (bounds default to the schema's plausible range); repeat for several."),
        clutch_drag: List[Path] = typer.Option([], "--clutch-drag", help="Open-clutch drag file (CSV or Parquet: slip_speed_rpm, temperature_c, drag_torque_nm, pack; optionally supply_flow_l_min); repeatable."),
        spin_down: List[Path] = typer.Option([], "--spin-down", help="Spin-down file (time_s, target_speed_rpm, output_speed_rpm, temperature_c, shift); repeatable."),
        shift_trace: List[Path] = typer.Option([], "--shift-trace", help="Shift trace file (time_s, target_speed_rpm, sleeve_speed_rpm, temperature_c, shift; optionally sleeve_force_n, sleeve_travel_mm); repeatable."),
        loss: str = typer.Option("huber", "--loss", help="Loss on the residuals normalised by their noise: huber (default), soft_l1, cauchy, arctan or linear."),
        starts: int = typer.Option(4, "--starts", help="Number of starts inside the bounds (the transmission's values first)."),
        seed: int = typer.Option(0, "--seed", help="Seed of the starts."),
        intervals: str = typer.Option("profile", "--intervals", help="95 % intervals by profile likelihood (profile) or from the Jacobian (wald, faster)."),
        out: Optional[Path] = typer.Option(None, "--out", help="Folder for fitted_transmission.toml, fit.json, fit_table.csv, fit_correlation.csv and the figures: new or empty (or --force)."),
        force: bool = typer.Option(False, "--force", "--overwrite", help="Write into an --out folder that is not empty (never over a file given as input)."),
        as_json: bool = typer.Option(False, "--json", help="Print the fit as JSON (fit.json's content)."),
        transmission: Optional[Path] = TRANSMISSION_OPTION):
    """Fit transmission fields to measurement files by robust least squares (docs/fit.md).

    Example: 'dctsync fit --transmission my_dct.toml --parameter clutches.odd.clearance_mm
    --parameter clutches.odd.cooling.open_flow_l_min=0:2 --clutch-drag rig.csv --out fitted'; then
    'dctsync shift 4-3 --transmission fitted/fitted_transmission.toml --fit fitted/fit.json'.
    """
    from dctsync.fit import fit as run_fit
    from dctsync.fit.measurements import read_measurement

    given = [(option, path) for option, paths in (("--clutch-drag", clutch_drag), ("--spin-down", spin_down),
                                                 ("--shift-trace", shift_trace)) for path in paths]
    if not given:
        raise BadInput("no measurement file: give --clutch-drag, --spin-down or --shift-trace FILE (docs/fit.md)")
    if not parameter:
        raise BadInput("no --parameter: name the transmission fields to fit, e.g. --parameter clutches.odd.clearance_mm")
    inputs = [("--transmission", _reference_as_none(transmission))] + given
    figures = _figure_names(given)
    _check_out_folder(out, force, inputs, [*FIT_FILES.values(), *figures.values()], "fit files")
    trans = _transmission(transmission)
    measurements = [read_measurement(path, MEASUREMENT_OPTIONS[option], what=option) for option, path in given]
    if any(m.kind == "shift_trace" for m in measurements):
        _say_if_compiling("fit", "compiled")
    result = run_fit(trans, parameter, measurements, loss=loss, starts=starts, seed=seed, intervals=intervals,
                     progress=lambda line: errors.print(f"fit: {line}", markup=False, highlight=False, soft_wrap=True))
    if as_json:
        print(result.to_json())
    else:
        _print_fit(result)
    if out is None:
        errors.print("nothing written (add --out DIR for the fitted transmission, fit.json, the tables and the figures)",
                     markup=False, highlight=False)
        return
    created = not out.exists()
    try:
        with _outputs() as files:
            with _writing("--out", out):
                out.mkdir(parents=True, exist_ok=True)
            files.write_text(out / FIT_FILES["transmission"], result.transmission.to_toml_string())
            files.write_text(out / FIT_FILES["json"], result.to_json() + "\n")
            with files.writing(out / FIT_FILES["table"]) as temporary:
                result.table().to_csv(temporary, index=False)
            with files.writing(out / FIT_FILES["correlation"]) as temporary:
                result.correlation().to_csv(temporary, index_label="parameter")
            from dctsync import plots

            for curve in result.curves():
                name = figures[(curve["path"], curve["channel"])]
                with _writing("--out", out / name), files.writing(out / name) as temporary:
                    plots.save(plots.fit_figure(curve), temporary, fmt="png")
    except BadInput:
        if created and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # the folder this call created: nothing is left of a failed write
        raise
    errors.print(f"next: dctsync shift 4-3 --transmission {out / FIT_FILES['transmission']} --fit {out / FIT_FILES['json']}",
                 markup=False, highlight=False, soft_wrap=True)


def _figure_names(given) -> dict:
    """``{(path, column): file name}`` of each measured column's figure, unique within the folder."""
    from dctsync.fit.measurements import MEASURED

    names, seen = {}, set()
    for option, path in given:
        for channel in MEASURED[MEASUREMENT_OPTIONS[option]]:
            stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(path).stem)[:80]
            name, number = f"fit_{stem}_{channel}.png", 2
            while name in seen:
                name, number = f"fit_{stem}_{number}_{channel}.png", number + 1
            seen.add(name)
            names[(str(path), channel)] = name
    return names


def _shown(value: float, pattern: str) -> str:
    """``value`` by ``pattern``, or "undefined" (a field the data do not see has no finite error or correlation)."""
    import math

    return pattern.format(value) if math.isfinite(value) else "undefined"


def _print_fit(result) -> None:
    table = _table(f"Fitted to {result.n_points} measured values ({result.loss} loss, {result.starts} starts, "
                   f"{result.interval_method} intervals)")
    for column in ("parameter", "value [unit]", "± standard error [unit]", "95 % interval [unit]", "unit"):
        table.add_column(column, justify="left" if column in ("parameter", "unit") else "right")
    for row in result.table().itertuples():
        table.add_row(row.parameter, f"{row.value:.5g}", _shown(row.standard_error, "{:.3g}"),
                      f"{row.interval_low_95:.5g} to {row.interval_high_95:.5g}", row.unit)
    console.print(table)
    correlation = result.correlation()
    if len(correlation) > 1:
        matrix = _table("Correlation of the fitted parameters [-]")
        matrix.add_column("parameter")
        for number in range(len(correlation)):
            matrix.add_column(str(number + 1), justify="right")
        for number, (path, row) in enumerate(correlation.iterrows()):
            matrix.add_row(f"{number + 1} {path}", *(_shown(value, "{:+.3f}") for value in row))
        console.print(matrix)
    for row in result.nuisance_rows():
        console.print(f"{row['name']}: {row['value_rpm']:.1f} ± {_shown(row['standard_error_rpm'], '{:.2g}')} rpm",
                      highlight=False)
    for warning in result.warnings:
        console.print(f"warning: {warning}", highlight=False)
