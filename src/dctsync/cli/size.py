"""``dctsync size``: the synchronisers and the actuator force sized to a spec.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from dctsync._text import NOT_APPLICABLE, command
from dctsync.cli.common import (
    FIGURE_FORMATS,
    BadInput,
    _check_out_folder,
    _check_output,
    _outputs,
    _print_extrapolated_rows,
    _print_json,
    _reference_as_none,
    _save_figure,
    _table,
    _transmission,
    _writing,
    app,
    console,
    errors,
)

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
    _check_out_folder(out, force, inputs, SIZING_FILES.values(), "tables")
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
        replay = command("dctsync", "shift", hardest["shift"], "--temperature-c", f"{hardest['temperature_c']:g}",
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
                      "engaged": ("engaged", "", ""), "dog_peak_contact_force": ("second-bump peak", "N", ".0f"),
                      "second_bump_ratio": ("second bump / F_sync", "", ".2f")}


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
