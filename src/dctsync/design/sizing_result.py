"""What :func:`dctsync.design.sizing.size` found: :class:`SizingResult` and its tables.

The design table (one row per synchroniser, reference and sized values side by side, and why one
could not be sized), the case table (each shift and temperature verified with
:func:`dctsync.shift.simulate_shift`: the margins, the binding requirement, what fails with
:data:`LESS_FORCE` of the force and what sets it), the feasible region of the synchroniser that sets
the force (:func:`feasible_region`, drawn by :func:`dctsync.plots.sizing_region`) and the comparison
of two sizings (:func:`comparison_table`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from dctsync.design.evaluation import (
    DOG_ALIGNMENT,
    GEOMETRY,
    REQUIREMENTS,
    RTOL,
    SECOND_BUMP_REQUIREMENTS,
    Requirements,
    _check_output_speed,
    blocking_friction,
    blocking_margin,
    evaluate,
    evaluate_rows,
    first_failed,
    judge,
    requirement_margins,
    resisting_drag,
)
from dctsync.design.search import _area, _chamfer, _feasible, _frame
from dctsync.reflection import (
    RPM,
    build_drag_model,
)
from dctsync.shift import check_sleeve_force, simulate_shift
from dctsync.transmission import Transmission

#: The force of the "what fails with less force" check, as a share of the sized force.
LESS_FORCE = 0.99


@dataclass
class SizingResult:
    """What :func:`size` found (SI inside, units in the column names).

    ``designs`` has one row per synchroniser (reference and sized values side by side),
    ``cases`` one row per shift and temperature (the binding requirement at the sized design,
    verified with :func:`dctsync.shift.simulate_shift`), ``transmission`` the sized transmission,
    ``region`` the feasible region of the force-setting synchroniser for :func:`dctsync.plots.sizing_region`.
    """

    drag: object
    sleeve_force_n: float  # the actuator's: the shared force, or the largest of the per-synchroniser ones
    forces: dict  # {gear: sized force [N]}
    designs: pd.DataFrame
    cases: pd.DataFrame
    transmission: Transmission | None
    requirements: Requirements
    region: dict | None = None
    seconds: float = 0.0
    runs: int = 0
    passes: int = 1

    @property
    def feasible(self) -> bool:
        return bool(self.designs["feasible"].all()) and bool(self.cases["meets_all"].all())


def _design_table(transmission, problems, chosen, force, requirements, scans) -> pd.DataFrame:
    rows = []
    for problem in problems:
        sync = transmission.gear(problem.gear).synchroniser
        geometry = chosen[problem.gear]
        row = {"gear": problem.gear, "shifts": " ".join(sorted({c.shift for c in problem.cases})),
               "feasible": geometry is not None}
        reference_geometry = [float(getattr(sync, name)) for name in GEOMETRY]
        friction = float(np.min(blocking_friction(sync, reference_geometry, problem.blocking_states,
                                                  [transmission.actuator.sleeve_force_n])))
        reference_margin = float(blocking_margin(sync.n_cones, friction, sync.mean_cone_diameter_mm,
                                                 sync.cone_angle_deg, sync.chamfer_pitch_diameter_mm, sync.chamfer_friction,
                                                 sync.chamfer_angle_deg))
        row["sleeve_force_n_reference"] = transmission.actuator.sleeve_force_n
        row["sleeve_force_n_sized"] = force[problem.gear] if geometry is not None else math.nan
        for k, name in enumerate(GEOMETRY):
            row[f"{name}_reference"] = getattr(sync, name)
            row[f"{name}_sized"] = geometry[k] if geometry is not None else math.nan
        row["cone_area_mm2_reference"] = sync.cone_area_mm2
        row["cone_area_mm2_sized"] = (float(_area(geometry[None, :], sync.cone_half_generatrix_mm)[0])
                                      if geometry is not None else math.nan)
        row["blocking_margin_reference"] = reference_margin
        sized_friction = (float(np.min(blocking_friction(sync, geometry, problem.blocking_states, [force[problem.gear]])))
                          if geometry is not None else math.nan)
        row["blocking_margin_sized"] = (float(blocking_margin(geometry[0], sized_friction, geometry[1], geometry[2],
                                                              sync.chamfer_pitch_diameter_mm, sync.chamfer_friction,
                                                              geometry[3])) if geometry is not None else math.nan)
        if geometry is None:
            feasible = scans[problem.gear][2]
            row["why_infeasible"] = ("no geometry within the bounds meets every case at any force of the bounds"
                                     if not feasible.any() else "no one force suits every synchroniser: size with "
                                     "force_sharing = 'per_synchroniser'" if not math.isfinite(force[problem.gear])
                                     else "no geometry meets every case at the force")
        else:
            row["why_infeasible"] = ""
        rows.append(row)
    return pd.DataFrame(rows)


def _case_table(transmission, sized, problems, chosen, force, requirements, drag, time_limit_s, setter) -> pd.DataFrame:
    """Per shift and temperature: the sized design verified with simulate_shift, each margin and the binding one."""
    shared = len({value for value in force.values() if math.isfinite(value)}) <= 1
    rows = []
    chamfer_fixed = {p.gear: p.bounds["chamfer_angle_deg"][0] == p.bounds["chamfer_angle_deg"][1] for p in problems}
    for problem in problems:
        geometry = chosen[problem.gear]
        for case in problem.cases:
            row = {"shift": case.shift, "gear": problem.gear, "temperature_c": case.temperature_c,
                   "output_speed_rpm": case.output_speed_rpm}
            if geometry is None or sized is None:
                trial = force[problem.gear] if math.isfinite(force[problem.gear]) else transmission.actuator.sleeve_force_n
                probe = evaluate(transmission, case.shift, case.temperature_c, {"sleeve_force_n": [trial]},
                                 output_speed_rpm=case.output_speed_rpm, drag=drag, time_limit_s=time_limit_s,
                                 second_bump_alignments=requirements.judged_alignments())
                verdict = judge(probe, requirements, case.shift, problem.thermal_limits)
                fluid = transmission.fluid_model  # no design was run: the fluid is what this case is known to extrapolate
                notes = [fluid.extrapolation_reason()] if fluid.properties(case.temperature_c).extrapolated else []
                row.update({"outcome": probe["outcome"][0], "meets_all": False, "binding_requirement": "",
                            "failed_requirement": verdict["failed"][0] or "", "extrapolated": bool(notes),
                            "extrapolation_reasons": " | ".join(notes)})
                rows.append(row)
                continue
            constant = None
            if drag != "model":
                engaged, target = sized.shift_pair(case.shift)
                constant = resisting_drag(build_drag_model(sized, target, engaged, case.output_speed_rpm * RPM,
                                                           case.temperature_c), float(drag))
            result = simulate_shift(sized, case.shift, case.temperature_c, case.output_speed_rpm, drag=constant,
                                    sleeve_force_n=force[problem.gear], record=False, time_limit_s=time_limit_s,
                                    surrogate=False)  # exact, as the search's kernel: no call-order dependence
            metrics = dict(result.metrics)
            sync = sized.gear(problem.gear).synchroniser
            columns = {**{name: [value] for name, value in metrics.items()}, "outcome": [result.outcome],
                       "blocking_margin": [metrics["cone_torque_nm"] / metrics["index_torque_nm"]]}
            bump = _worst_bump(sized, case, force[problem.gear], constant, time_limit_s, requirements, result)
            columns.update({name: [value] for name, value in bump.items()})
            judged = requirement_margins(columns, requirements, case.shift, problem.thermal_limits)
            failed_now = first_failed(judged)[0]
            margins = {name: float(judged[name][0]) for name in REQUIREMENTS if name != "engaged" and name in judged}
            # A free chamfer is set to meet the blocking margin exactly: it is active by construction, so the
            # requirement that binds the force or the cone is the tightest of the others.
            candidates = [name for name in margins if name != "blocking_margin" or chamfer_fixed[problem.gear]]
            binding = min(candidates, key=margins.get)
            values = {"blocking_margin": metrics["cone_torque_nm"] / metrics["index_torque_nm"],
                      "engagement_time": metrics[requirements.time_metric],
                      "specific_friction_work": metrics["specific_friction_work_j_mm2"],
                      "mean_friction_power": metrics["mean_friction_power_w_mm2"],
                      "dog_peak_contact_force": bump.get("worst_dog_peak_contact_force_n"),
                      "second_bump_ratio": bump.get("worst_second_bump_ratio")}
            limits = {"blocking_margin": requirements.min_blocking_margin, "engagement_time": requirements.time_limit(case.shift),
                      "specific_friction_work": problem.thermal_limits[0], "mean_friction_power": problem.thermal_limits[1],
                      **requirements.bump_limits()}
            row.update({
                "sleeve_force_n": force[problem.gear], "outcome": result.outcome, "meets_all": failed_now == "",
                "failed_requirement": failed_now, "binding_requirement": binding,
                "binding_value": values[binding], "binding_limit": limits[binding], "binding_margin": margins[binding],
                "chamfer_set_by_blocking_margin": not chamfer_fixed[problem.gear],
                "engagement_time_s": metrics["engagement_time_s"], "speed_matching_time_s": metrics["speed_matching_time_s"],
                "specific_friction_work_j_mm2": metrics["specific_friction_work_j_mm2"],
                "mean_friction_power_w_mm2": metrics["mean_friction_power_w_mm2"],
                "blocking_margin": values["blocking_margin"], "mean_drag_nm": metrics["mean_drag_nm"],
                "peak_drag_nm": metrics["peak_drag_nm"], "cone_area_mm2": sync.cone_area_mm2,
                **bump,
                "extrapolated": result.extrapolated, "extrapolation_reasons": " | ".join(result.extrapolation_reasons),
            })
            for name, margin in margins.items():
                row[f"margin_{name}"] = margin
            # What the force is held up by: the requirement that fails with 1 % less force ("" if none does).
            less = LESS_FORCE * force[problem.gear]
            check_sleeve_force(less, "designs.sleeve_force_n")
            weaker = evaluate_rows(sized, case.shift, case.temperature_c,
                                   [[less, *(float(getattr(sync, name)) for name in GEOMETRY)]],
                                   output_speed_rpm=_check_output_speed(case.output_speed_rpm), drag=drag,
                                   time_limit_s=time_limit_s, dog_alignment=DOG_ALIGNMENT, rtol=RTOL["compiled"],
                                   second_bump_alignments=requirements.judged_alignments())
            failed = first_failed(requirement_margins(weaker, requirements, case.shift, problem.thermal_limits))[0]
            unengaged = weaker.get("bump_not_engaged_dog_alignment", [math.nan])[0]
            row["fails_with_less_force"] = failed + (f" ({weaker['outcome'][0]})" if failed == "engaged" else
                                                     f" (not engaged at dog alignment {unengaged:g})"
                                                     if failed in SECOND_BUMP_REQUIREMENTS and math.isfinite(unengaged) else "")
            rows.append(row)
    table = pd.DataFrame(rows)
    if "binding_margin" in table:
        # The force is set where 1 % less fails (the setter's case, or each synchroniser's with its own force);
        # the cone of the others by their tightest case.
        table.insert(table.columns.get_loc("binding_requirement"), "sets", "")
        for gear, members in table[table["binding_margin"].notna()].groupby("gear"):
            if gear == setter or not shared:
                held = members[members["fails_with_less_force"] != ""]
                table.loc[held.index[:1] if len(held) else members["binding_margin"].idxmin(), "sets"] = \
                    "force" if len(held) else "force bound"
            else:
                table.loc[members["binding_margin"].idxmin(), "sets"] = "cone area"
    return table


def _worst_bump(sized, case, force, constant, time_limit_s, requirements, result) -> dict:
    """The worst second bump over the judged alignments, each a :func:`simulate_shift` (empty when none is judged).

    The columns of :func:`dctsync.design.evaluation.evaluate` (``worst_*``); ``result`` is the run at
    ``DOG_ALIGNMENT``, reused where it is one of them.
    """
    alignments = list(dict.fromkeys(requirements.judged_alignments()))
    if not alignments:
        return {}
    results = [result if a == DOG_ALIGNMENT else simulate_shift(
        sized, case.shift, case.temperature_c, case.output_speed_rpm, drag=constant, sleeve_force_n=force, record=False,
        time_limit_s=time_limit_s, dog_alignment=a, surrogate=False) for a in alignments]
    runs = [r.metrics for r in results]
    failed = [a for a, r in zip(alignments, results) if r.outcome != "engaged"]
    peaks = np.array([m["dog_peak_contact_force_n"] for m in runs], dtype=float)
    ratios = np.array([m["second_bump_ratio"] for m in runs], dtype=float)
    landed = not np.isnan(peaks).all()
    return {"worst_dog_peak_contact_force_n": float(np.nanmax(peaks)) if landed else math.nan,
            "worst_second_bump_ratio": float(np.nanmax(ratios)) if not np.isnan(ratios).all() else math.nan,
            "worst_bump_dog_alignment": alignments[int(np.nanargmax(peaks))] if landed else math.nan,
            "bump_not_engaged_dog_alignment": failed[0] if failed else math.nan}


#: Labels of a design point in :func:`feasible_region`: feasible, or the first requirement it fails.
REGION_LABELS = ("feasible", *REQUIREMENTS)


def feasible_region(transmission, problem, geometry, force, force_bounds, requirements, drag, time_limit_s, counter,
                    points=(24, 14)) -> dict:
    """Which requirement fails over sleeve force × mean cone diameter, the other variables at the optimum.

    Returns ``{"sleeve_force_n", "mean_cone_diameter_mm" (grids), "label" (index into
    REGION_LABELS, shape (diameters, forces)), "optimum": (force, diameter), "gear", "n_cones",
    "cone_angle_deg", "chamfer_angle_deg"}``. The chamfer follows the diameter as in the search.
    """
    sync = transmission.gear(problem.gear).synchroniser
    d_low, d_high = problem.bounds["mean_cone_diameter_mm"]
    if d_high == d_low:
        d_low, d_high = 0.8 * d_low, min(1.2 * d_high, sync.chamfer_pitch_diameter_mm - 1.0)
    f_low, f_high = (max(force_bounds[0], force / 3.0), min(force_bounds[1], 3.0 * force)) \
        if force_bounds[1] > force_bounds[0] else (0.5 * force, 2.0 * force)
    forces = np.geomspace(f_low, f_high, points[0])
    diameters = np.linspace(d_low, d_high, points[1])
    rows = np.array([(geometry[0], d, geometry[2], 0.0) for d in diameters])
    rows[:, 3] = _chamfer(problem, sync, rows, requirements) if problem.bounds["chamfer_angle_deg"][0] != problem.bounds["chamfer_angle_deg"][1] else geometry[3]
    designs = _frame(np.repeat(rows, forces.size, axis=0), np.tile(forces, diameters.size))
    _, frames = _feasible(transmission, problem, designs, requirements, drag, time_limit_s, counter, detail=True)
    label = np.zeros(len(designs), dtype=int)
    for frame in frames:  # the first case that fails names the failure
        failed = frame["failed"].to_numpy()
        new = (label == 0) & (failed != "")
        label[new] = [REGION_LABELS.index(name) for name in failed[new]]
    return {"sleeve_force_n": forces, "mean_cone_diameter_mm": diameters, "label": label.reshape(diameters.size, forces.size),
            "optimum": (force, float(geometry[1])), "gear": problem.gear, "n_cones": int(geometry[0]),
            "cone_angle_deg": float(geometry[2]), "chamfer_angle_deg": float(geometry[3]),
            "shifts": sorted({c.shift for c in problem.cases}), "temperatures_c": sorted({c.temperature_c for c in problem.cases})}


def comparison_table(component: SizingResult, constant: SizingResult) -> pd.DataFrame:
    """The sized designs with the component drag and with a constant drag, side by side, per synchroniser."""
    keep = ["sleeve_force_n_sized", *[f"{name}_sized" for name in GEOMETRY], "cone_area_mm2_sized"]
    left = component.designs[["gear", "shifts", *[f"{name}_reference" for name in GEOMETRY], "cone_area_mm2_reference", *keep]]
    right = constant.designs[["gear", *keep]]
    suffix = f"_{float(constant.drag):g}nm".replace(".", "p")
    merged = left.rename(columns={c: c.replace("_sized", "_component_drag") for c in keep}).merge(
        right.rename(columns={c: c.replace("_sized", f"_constant{suffix}") for c in keep}), on="gear")
    return merged
