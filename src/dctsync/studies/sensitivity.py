"""Robustness of the paper's conclusions: one-at-a-time ±20 % of every assumed parameter, per variant.

Every numeric parameter whose provenance starts with ``assumed`` is a factor (:func:`factors`); a
parameter repeated over gears, clutches, bearings or output shafts with the same value is one
factor (all copies move together: ``gears.*.synchroniser.dog_teeth``), copies with different values
are separate factors (``gears.0.face_width_mm``; ``gears.{2,4}.…`` where some copies share a value).
A gear's two tooth counts move together (:data:`COUPLED`: the transmission requires them to keep
the paper's ratio), so that factor scales the gear's size. Zero values (the unshifted addendum
coefficients, the bearings' zero loads) have no ±20 % and are left out; integer counts (teeth,
friction interfaces) are rounded to the nearest integer. The sleeve force stays at its calibrated value,
so a perturbation moves the 20 ms of the calibration too.

For each factor and each direction the study simulates the cases of :data:`CASES` (the 4→3
downshift at 40, 0 and 60 °C from the 40 °C free-wheeling speed, the 3→4 upshift from its
free-wheeling speed and from 1300 rpm) and records the headline results of :data:`HEADLINES`. It
then re-evaluates every claim of :mod:`dctsync.studies.claims` that reads only those cases: a claim
whose verdict changes under any perturbation is *fragile*. Calibrated and context rows have no
verdict to flip and are not tested; the claims about every adjacent shift (the classical
comparison, Figs 3–7) are outside the study.

A perturbation the transmission's validation refuses (a value outside its allowed range) is
recorded with the reason instead of a result.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import pandas as pd

from dctsync.reflection import COMPONENT_LABELS
from dctsync.studies import claims as cl
from dctsync.studies.evidence import (
    D0,
    D40,
    D60,
    DOWNSHIFT,
    PAPER_UPSHIFT_START_RPM,
    U40,
    U1300,
    UPSHIFT,
    Case,
    Evidence,
    engagement_ms,
    run_cases,
)
from dctsync.transmission import Transmission

RELATIVE_STEP = 0.20
CASES = (
    Case(D40, DOWNSHIFT, 40.0),
    Case(D0, DOWNSHIFT, 0.0, start_from=D40),
    Case(D60, DOWNSHIFT, 60.0, start_from=D40),
    Case(U40, UPSHIFT, 40.0),
    Case(U1300, UPSHIFT, 40.0, PAPER_UPSHIFT_START_RPM),
)
#: Numeric headline results [s]: column, label, case key, metric (tables for people show them in ms).
HEADLINES = (
    ("speed_matching_4_3_40c_s", "4→3 speed matching, 40 °C", D40, "speed_matching"),
    ("engagement_4_3_40c_s", "4→3 engagement, 40 °C", D40, "engagement"),
    ("speed_matching_4_3_0c_s", "4→3 speed matching, 0 °C", D0, "speed_matching"),
    ("engagement_4_3_0c_s", "4→3 engagement, 0 °C", D0, "engagement"),
    ("speed_matching_3_4_40c_s", "3→4 speed matching, 40 °C", U40, "speed_matching"),
    ("engagement_3_4_40c_s", "3→4 engagement, 40 °C", U40, "engagement"),
)
#: Factors of the reduced study of ``--quick``: the drag sources and the actuator.
QUICK_PREFIXES = ("clutches.", "gear_medium.", "mesh_friction_coefficient", "actuator.", "concentric_shafts.")
_INDEX = re.compile(r"^(gears|bearings|output_shafts)\.(\d+)\.|^(clutches)\.([a-z_]+)\.")


#: Fields a validation ties together, moved as one (the tooth counts must keep the paper's ratio).
COUPLED = ("pinion_teeth", "wheel_teeth")


@dataclass(frozen=True)
class Factor:
    """One assumed parameter (or several copies of it with the same value) moved together."""

    name: str
    paths: tuple[str, ...]
    #: The nominal value of each path.
    values: tuple[float, ...]
    provenance: str = ""

    @property
    def note(self) -> str:
        return "" if len(self.paths) == 1 else f"{len(self.paths)} fields moved together"

    @property
    def nominal(self) -> str:
        distinct = list(dict.fromkeys(self.values))
        return "/".join(f"{value:g}" for value in distinct)

    def updates(self, scale: float) -> dict:
        """The perturbed value of every path (integers rounded to the nearest integer)."""
        return {path: (int(round(value * scale)) if isinstance(value, int) else value * scale)
                for path, value in zip(self.paths, self.values)}


def _generic(path: str) -> tuple[str, str]:
    """(generic path with ``*`` for the repeated index, the index) of a field path."""
    match = _INDEX.match(path)
    if not match:
        return path, ""
    head, index = (match.group(1), match.group(2)) if match.group(1) else (match.group(3), match.group(4))
    return f"{head}.*.{path[match.end():]}", index


def factors(transmission: Transmission, quick: bool = False) -> list[Factor]:
    """The assumed numeric parameters of ``transmission`` as factors (see the module docstring)."""
    units: dict[tuple, list] = {}  # (generic, index) -> [(path, value, provenance)]
    for path, value, provenance in transmission.parameter_rows():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value == 0:
            continue
        if not provenance.strip().lower().startswith("assumed"):
            continue
        if quick and not path.startswith(QUICK_PREFIXES):
            continue
        generic, index = _generic(path)
        leaf = path.rsplit(".", 1)[-1]
        if leaf in COUPLED:
            generic = generic.rsplit(".", 1)[0] + "." + "+".join(COUPLED)
        units.setdefault((generic, index), []).append((path, value, provenance))
    groups: dict[tuple, list] = {}
    for (generic, index), fields in units.items():
        values = tuple(value for _, value, _ in fields)
        groups.setdefault((generic, values), []).append((index, fields))
    copies: dict[str, int] = {}
    for generic, _ in groups:
        copies[generic] = copies.get(generic, 0) + 1
    result = []
    for (generic, _), members in groups.items():
        fields = [field for _, unit in members for field in unit]
        if len(members) == 1 and members[0][0] and copies[generic] > 1:
            name = generic.replace("*", members[0][0])
        elif len(members) == 1 and not members[0][0]:
            name = generic
        elif copies[generic] == 1:
            name = generic
        else:
            name = generic.replace("*", "{" + ",".join(index for index, _ in members) + "}")
        result.append(Factor(name, tuple(path for path, _, _ in fields), tuple(value for _, value, _ in fields),
                             fields[0][2]))
    return result


def headlines(evidence: Evidence) -> dict:
    """The headline results of one (perturbed or nominal) set of simulations."""
    row = {}
    for column, _, key, metric in HEADLINES:
        result = evidence[key]
        value = (result.metrics["speed_matching_time_s"] if metric == "speed_matching"
                 else engagement_ms(result) * 1e-3)
        row[column] = value if math.isfinite(value) else math.inf  # never reached
    down = evidence.down
    row["largest_absolute"] = COMPONENT_LABELS[down["absolute_ranking"][0]]
    row["clutch_leads_relative"] = down["largest_relative"] == "open_clutch"
    return row


def evidence_for(transmission: Transmission) -> Evidence:
    """The study's cases simulated on ``transmission`` (compiled engine, traces kept for the claims)."""
    return Evidence(transmission, run_cases(transmission, CASES))


def tested_claims() -> list:
    """Claims the robustness study re-evaluates: those reading only :data:`CASES`."""
    return [claim for claim in cl.CLAIMS if cl.evaluable(claim, [case.key for case in CASES])]


def study(transmission: Transmission, variant: str, nominal: dict, quick: bool = False, progress=None,
          factor_list=None) -> pd.DataFrame:
    """One variant's sensitivity table.

    Parameters
    ----------
    transmission : Transmission
        The variant's transmission, with its calibrated sleeve force.
    variant : str
        Its name, for the table.
    nominal : dict
        ``{claim id: Measure}`` of the unperturbed transmission (the verdicts a flip is judged against).
    quick : bool
        Only the factors of :data:`QUICK_PREFIXES`.
    progress : callable, optional
        Called with no argument after each perturbation.
    factor_list : list of Factor, optional
        Instead of :func:`factors` (for a study of chosen parameters).

    Returns
    -------
    pandas.DataFrame
        One row for the nominal and one per factor and direction: ``variant``, ``factor``, ``paths``,
        ``note``, ``nominal_value``, ``change`` (−20 % / +20 %), ``value``, ``status`` (``run`` or
        why it was refused), the headline columns (:data:`HEADLINES`, ``largest_absolute``,
        ``clutch_leads_relative``), ``delta_<headline>`` for each numeric headline, and
        ``flipped_claims`` (ids whose verdict differs from ``nominal``, ``;``-separated).
    """
    checked = [claim for claim in tested_claims() if nominal[claim.id].verdict not in ("calibrated", "context")]
    base = headlines(evidence_for(transmission))
    rows = [{"variant": variant, "factor": "nominal", "paths": "", "note": "", "nominal_value": "", "change": "0 %",
             "value": "", "status": "run", **base, "flipped_claims": ""}]
    for factor in (factor_list if factor_list is not None else factors(transmission, quick)):
        for sign in (-1.0, 1.0):
            updates = factor.updates(1.0 + sign * RELATIVE_STEP)
            row = {"variant": variant, "factor": factor.name, "paths": " ".join(factor.paths), "note": factor.note,
                   "nominal_value": factor.nominal, "change": f"{sign * RELATIVE_STEP * 100:+.0f} %",
                   "value": "/".join(f"{value:g}" for value in dict.fromkeys(updates.values()))}
            try:
                evidence = evidence_for(transmission.with_values(updates))
            except (ValueError, ArithmeticError) as error:  # the transmission's validation, or no free-wheeling speed
                row["status"] = "refused: " + " ".join(str(error).split())[:160]
                rows.append(row)
                if progress:
                    progress()
                continue
            row["status"] = "run"
            row.update(headlines(evidence))
            measured = cl.evaluate(checked, evidence)
            row["flipped_claims"] = ";".join(claim.id for claim in checked
                                             if measured[claim.id].verdict != nominal[claim.id].verdict)
            rows.append(row)
            if progress:
                progress()
    table = pd.DataFrame(rows)
    for column, _, _, _ in HEADLINES:
        table[f"delta_{column}"] = [change(value, base[column]) for value in table[column]]
    return table


def change(value: float, nominal: float) -> float:
    """``value - nominal`` [s], where a time never reached is infinite: 0 when neither is reached, ±inf when one is."""
    if math.isinf(value) and math.isinf(nominal):
        return 0.0
    return value - nominal


def fragile_claims(table: pd.DataFrame) -> dict:
    """``{claim id: [factor and change that flips it, ...]}`` from a sensitivity table."""
    fragile: dict[str, list] = {}
    for _, row in table[table["status"] == "run"].iterrows():
        for claim_id in filter(None, str(row["flipped_claims"] or "").split(";")):
            fragile.setdefault(claim_id, []).append(f"{row['factor']} {row['change']}")
    return fragile


def ranking_changes(table: pd.DataFrame) -> pd.DataFrame:
    """Rows where the component ranking (largest absolute drag, clutch among relative) differs from nominal."""
    nominal = table[table["factor"] == "nominal"].iloc[0]
    runs = table[table["status"] == "run"]
    return runs[(runs["largest_absolute"] != nominal["largest_absolute"])
                | (runs["clutch_leads_relative"] != nominal["clutch_leads_relative"])]


def largest_relative_change(group: pd.DataFrame, nominal: pd.Series) -> float:
    """Largest |change| / nominal of any headline time over a factor's rows [-]; infinite when a time is lost."""
    changes = [0.0]
    for column, _, _, _ in HEADLINES:
        base = nominal[column]
        if not math.isfinite(base):
            continue
        for value in group.loc[group["status"] == "run", column].astype(float):
            changes.append(math.inf if not math.isfinite(value) else abs(value - base) / abs(base))
    return max(changes)


def split_by_effect(part: pd.DataFrame, threshold: float = 0.01):
    """One variant's factors: those that matter, largest effect first, and the names of the rest.

    A factor matters when it moves a headline time by ``threshold`` (relative) or more, changes
    the component ranking, flips a claim, or was refused. Returns ``(groups, quiet_names)``, each
    group the factor's rows.
    """
    nominal = part[part["factor"] == "nominal"].iloc[0]
    shown, quiet = [], []
    for factor, group in part[part["factor"] != "nominal"].groupby("factor", sort=False):
        runs = group[group["status"] == "run"]
        ranking = ((runs["largest_absolute"] != nominal["largest_absolute"])
                   | (runs["clutch_leads_relative"] != nominal["clutch_leads_relative"])).any()
        flips = runs["flipped_claims"].fillna("").astype(str).str.len().gt(0).any()
        refused = (group["status"] != "run").any()
        if largest_relative_change(group, nominal) >= threshold or ranking or flips or refused:
            shown.append(group)
        else:
            quiet.append(factor)
    shown.sort(key=lambda group: -largest_relative_change(group, nominal))
    return shown, quiet
