"""``dctsync shift``: one synchroniser engagement (phases I-VI), printed, as JSON, as CSV and as a figure.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer
from rich.markup import escape
from rich.table import Table

from dctsync._config import echo_path
from dctsync._text import NOT_APPLICABLE
from dctsync.cli.common import (
    FIGURE_FORMATS,
    OPTION_OF,
    TRANSMISSION_OPTION,
    BadInput,
    _as_options,
    _check_output,
    _outputs,
    _print_json,
    _same_file,
    _save_figure,
    _say_if_compiling,
    _table,
    _transmission,
    _write_csv,
    app,
    console,
    errors,
)

if TYPE_CHECKING:  # the models load when a command runs, not for --help or --version
    from dctsync.transmission import Transmission


@app.command(short_help="Simulate one synchroniser engagement (phases I-VI).")
def shift(shift_name: str = typer.Argument(..., metavar="FROM-TO", help="Shift, e.g. 4-3 (gear 4 engaged, 3 synchronised)."),
          temperature: float = typer.Option(40.0, "--temperature-c", "--temperature", "-t", help="Oil temperature [°C]."),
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
          fit_file: Optional[Path] = typer.Option(None, "--fit", help="A fit.json of 'dctsync fit': also give the engagement-time interval over its parameters' uncertainty (docs/fit.md)."),
          fit_samples: int = typer.Option(200, "--fit-samples", help="With --fit: draws of the fitted parameters (1 to 20000)."),
          transmission: Optional[Path] = TRANSMISSION_OPTION):
    """Simulate one synchroniser engagement, e.g. 'dctsync shift 4-3 --temperature-c 40 --plot shift.png'."""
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
    fitted = _fit_record(fit_file, fit_samples, trans)
    _check_force_law(trans, force_profile, {"--rise-time-s": rise_time_s, "--time-constant-s": time_constant_s,
                                            "--dead-time-s": dead_time_s})
    law = {key: value for key, value in (("law", force_profile), ("rise_time_s", rise_time_s),
                                         ("time_constant_s", time_constant_s), ("dead_time_s", dead_time_s)) if value is not None}
    flow = _open_clutch_options(trans, shift_name, temperature, open_flow_l_min, flow_cut_s, clutch_opened_s)
    options = dict(engine_speed_rpm=engine_speed_rpm, vehicle_speed_kmh=vehicle_speed_kmh, sleeve_force_n=sleeve_force_n,
                   force_profile=law or None, initial_target_speed_rpm=initial_speed_rpm, dog_alignment=dog_alignment,
                   engine=engine, initial_film=initial_film, **flow)
    with _as_options({**OPTION_OF, "shift": "FROM-TO", **FLOW_OPTION_OF}):
        trans.shift_pair(shift_name)  # refused before a cold cache is announced (simulate_shift checks them again)
        trans.check_temperature(temperature, one=True)
        _say_if_compiling("shift", engine)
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
    interval = None
    if fitted is not None and result.outcome != "did_not_finish":
        from dctsync.fit.propagation import engagement_interval

        interval = engagement_interval(trans, fitted, shift_name, temperature, result.metrics["sleeve_speed_rpm"],
                                       sleeve_force_n=result.metrics["sleeve_force_n"], samples=fit_samples)
    if as_json:
        friction = cone_friction_used(result, trans.gear(result.target_gear).synchroniser)
        _print_json({**result.to_dict(), "cone_friction_used": friction, **({"advice": advice} if advice is not None else {}),
                     **({"fit_interval": interval} if interval is not None else {})})
    if result.outcome == "did_not_finish":  # a failure of ours, not a result: nothing written, exit 1
        errors.print(f"error: {result.shift} at {result.temperature_c:g} °C did not finish: {result.reason}",
                     markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(1)
    if not as_json:
        _print_shift(result, trans.gear(result.target_gear).synchroniser)
        if advice is not None:
            console.print(f"[bold]to engage[/]: {escape(advice['text'])}", markup=True, highlight=False)
        _print_thermal(result, trans.gear(result.target_gear).synchroniser)
        if interval is not None:
            _print_interval(interval)
    with _outputs() as files:
        if csv is not None:
            _write_csv(result.trace if dt_ms is None else result.resample(dt_ms * 1e-3), csv, files)
        if plot is not None:
            from dctsync import plots

            _save_figure(plots.engagement_figure(result), plot, files)


def _fit_record(fit_file: Optional[Path], samples: int, trans: Transmission):
    """The fit.json ``--fit`` names, checked before any work (None without it); a transmission whose fitted fields
    differ from the fit's values is named, since the interval is drawn about the fit's values."""
    if fit_file is None:
        return None
    from dctsync.fit.parameters import FitParameter
    from dctsync.fit.propagation import MAX_SAMPLES, check_against, read_fit

    if not 1 <= samples <= MAX_SAMPLES:
        raise BadInput(f"--fit-samples = {samples}: must be between 1 and {MAX_SAMPLES}")
    record = read_fit(fit_file)
    check_against(record, trans)
    for q, value in zip(record["parameters"], record["values"]):
        current = FitParameter.current_value(q, trans)
        if abs(current - value) > 1e-9 * max(abs(value), 1e-12):
            errors.print(f"shift: --fit: the --transmission file has {q.path} = {current:.6g}, the fit {value:.6g}: the "
                         "interval is drawn about the fit's values (give the fitted_transmission.toml the fit wrote)",
                         markup=False, highlight=False, soft_wrap=True)
    return record


def _print_interval(interval: dict) -> None:
    """The engagement- and speed-matching-time intervals over the fit's uncertainty."""
    for stem, label in (("engagement_time", "engagement time"), ("speed_matching_time", "speed-matching time")):
        if interval[f"{stem}_runs"]:
            console.print(f"{label} over the fit's uncertainty ({interval[f'{stem}_runs']} of {interval['samples']} draws of "
                          f"{', '.join(interval['parameters'])}): {interval[f'{stem}_median_s'] * 1e3:.3f} ms, 95 % interval "
                          f"{interval[f'{stem}_low_s'] * 1e3:.3f} to {interval[f'{stem}_high_s'] * 1e3:.3f} ms", highlight=False)
        else:
            console.print(f"{label} over the fit's uncertainty: no draw engaged", highlight=False)
    others = {name: count for name, count in interval["outcome_counts"].items() if name != "engaged"}
    if others:
        console.print("draws that did not engage: " + ", ".join(f"{count} {name}" for name, count in others.items())
                      + " (their times are left out; docs/engine.md explains each outcome)", highlight=False)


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


#: The force laws that read each time option (docs/actuator.md); any other law would ignore it.
LAWS_OF_OPTION = {"--rise-time-s": ("ramp",), "--time-constant-s": ("first_order",), "--dead-time-s": ("ramp", "first_order")}


def _check_force_law(trans: Transmission, force_profile: Optional[str], times: dict) -> None:
    """Refuse a time option the force law would ignore, and a table law without a table in the file."""
    from dctsync.sections import FORCE_PROFILES, MAX_FORCE_TABLE_POINTS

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


def cone_friction_used(result, synchroniser) -> dict:
    """The cone friction law a run used and the range of its dynamic coefficient over speed matching
    (:func:`dctsync.cone_friction.speed_matching_range`; NaN without one), for the text and the JSON."""
    from dctsync.cone_friction import speed_matching_range

    from dctsync.synchroniser import cone_torque

    low, high = speed_matching_range(synchroniser, result.temperature_c, result.metrics, result.final_slip_rpm)
    nominal = cone_torque(result.metrics["sleeve_force_n"], synchroniser.n_cones, synchroniser.cone_friction,
                          synchroniser.mean_cone_radius, math.radians(synchroniser.cone_angle_deg))
    return {"law": synchroniser.cone_friction_law,
            "cone_material": synchroniser.cone_material if synchroniser.cone_friction_law == "material" else None,
            "lowest_friction": low, "highest_friction": high, "over": "speed matching",
            "nominal_cone_friction": synchroniser.cone_friction,
            # the mu of cone_torque_nm (and of T_C/T_I): the law's where the ring blocks (III's entry)
            "blocking_friction": synchroniser.cone_friction * result.metrics["cone_torque_nm"] / nominal}


def _print_shift(result, synchroniser):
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
    if synchroniser.cone_friction_law != "constant" and math.isfinite(m["speed_matching_slip_rpm"]):
        used = cone_friction_used(result, synchroniser)
        low, high = used["lowest_friction"], used["highest_friction"]
        console.print(f"cone friction: {synchroniser.cone_friction_law} law"
                      f"{f' ({synchroniser.cone_material})' if synchroniser.cone_friction_law == 'material' else ''}, "
                      f"mu {low:.4f} to {high:.4f} over speed matching (T_C above is at mu "
                      f"{used['blocking_friction']:.4f}, where the ring blocks)", highlight=False)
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
        ("gear speed kick at the dog teeth [rpm]", (("dog_speed_kick_rpm", "+.2f", 1.0),)),
        ("dog-chamfer landings / bounces [-]", (("dog_contact_count", ".0f", 1.0), ("dog_bounce_count", ".0f", 1.0))),
    ]
    if synchroniser.ring_contact == "compliant":  # a rigid ring has no contact force of its own to show
        rows.insert(rows.index(("ring impact energy [J]", (("ring_impact_energy_j", ".3f", 1.0),))) + 1, (
            "peak ring-chamfer force [N] / first-bump ratio [-] / ring bounces [-]",
            (("ring_peak_contact_force_n", ".1f", 1.0), ("first_bump_ratio", ".2f", 1.0),
             ("ring_bounce_count", ".0f", 1.0))))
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
