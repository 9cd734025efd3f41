"""The sliding direction of a compliant dog contact: does the tooth tip's velocity along the flank reverse? (issue 24)

The tip's velocity along the flank, relative to the gear, is ``u = v cos ζ + r d slip sin ζ`` (``v`` the sleeve's
speed, ``d`` the flank's direction, ``slip`` the gear's speed over the sleeve's; its normal part is ``δ' sin ζ``),
positive in the rigid VI's sliding. The engine's chamfer friction follows its sign and the tip sticks where the
friction can hold it (docs/engine.md, "Sliding direction and stick"); an engine that fixed the direction at each
landing (the one before, run from its own source tree: it has no ``C_SLIDE``) made the friction do work where
``u < 0``.

For each shift, temperature, stiffness and restitution this prints, over the dog alignments, the landings (and
those with u < 0 at the touch-down), the contacts in which u changes sign, the longest time with u < 0 inside one
contact, the least u over the contact's speed scale ``max |u|``, the friction's work at u < 0 as a share of its
whole (generated, not dissipated, where the direction is fixed) and the largest stick ratio ``μ F_n K / |A|`` at a
sign change of u (at least 1: the friction holds the tip). The steps inside a contact are at most 1/100 of its period
while its impact is resolved, so a reversal lasting longer than a few of them cannot fall between two rows.
``--save`` keeps every case's figures, ``--compare`` prints the metrics' largest changes against a saved run (the
second-bump peak, the speed kick, the engagement time, the energy balance's chamfer-friction term) and the engine's
reversals and sticks.

    python benchmarks/dog_slide_direction.py [--shifts 4-3 3-4 2-1] [--temperatures 0 40]
                                             [--alignments 0.05 0.15 ... 0.95] [--stiffness default 50]
                                             [--restitution 0 0.5 1] [--engine compiled] [--save F] [--compare F]
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from dctsync import shift as shift_module
from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.reflection import RPM
from dctsync.shift import MAX_RECORDS, RTOL
from dctsync.transmission import reference_transmission


def contact_rows(times, states, phases, P, C):
    """Per row of the run's trace in VI: (time [s], u [m/s], normal force F_n [N], contact index), from the trace.

    The flank's direction of a row is that of the tooth's alignment (as at its landing); the normal force is the
    axial one over ``a = sin ζ + μ cos ζ``.
    """
    angle = math.atan(P[hybrid.P_TAN_DOG])
    lever = P[hybrid.P_R_DOG] / P[hybrid.P_TAN_DOG]
    rows = np.flatnonzero(phases == hybrid.DOG_INDEXING)
    t, u, normal, contact = (np.empty(rows.size) for _ in range(4))
    index = -1
    for j, row in enumerate(rows):
        y = np.ascontiguousarray(states[row])
        if j == 0 or row != rows[j - 1] + 1 or phases[row - 1] != hybrid.DOG_INDEXING:
            index += 1  # a landing: the rows before it are not in contact
        direction = 1.0 if hybrid._alignment(y, P, C) < 0.5 else -1.0
        slip = y[hybrid.OMEGA] - P[hybrid.P_SLEEVE_SPEED]
        t[j] = times[row]
        u[j] = y[hybrid.V] * math.cos(angle) + P[hybrid.P_R_DOG] * direction * slip * math.sin(angle)
        penetration = hybrid._penetration(y, P, C)
        rate = y[hybrid.V] - lever * direction * slip
        normal[j] = (P[hybrid.P_DOG_STIFFNESS] * penetration + P[hybrid.P_DOG_DAMPING] * rate) / P[hybrid.P_A_DOG]
        contact[j] = index
    return t, u, normal, contact


def stick_ratio(y, t, P, C, arrays, mu):
    """``μ F_n K / |A_t|`` at a zero of u: the tip sticks when it is at least 1.

    ``A_t`` is the tangential relative acceleration without friction, ``c v'/... `` of the two bodies (the sleeve of
    mass m, the gear of ``M = I/r²`` along the flank's circumference), ``K = cos² ζ/m + sin² ζ/M`` the tangential
    acceleration per unit tangential force: the friction can hold the tip only if ``μ F_n K >= |A_t|``.
    """
    y = np.ascontiguousarray(y)
    kind, dk, dc, params, on_idler, target_cone = arrays
    derivative = np.empty(hybrid.N_STATE)
    drag = hybrid.rhs(hybrid.DOG_INDEXING, t, y, P, C, kind, dk, dc, params, on_idler, target_cone,
                      np.empty(kind.shape[0]), derivative)
    angle = math.atan(P[hybrid.P_TAN_DOG])
    s, c, r = math.sin(angle), math.cos(angle), P[hybrid.P_R_DOG]
    m, big = P[hybrid.P_MASS], P[hybrid.P_INERTIA] / r ** 2
    direction = 1.0 if hybrid._alignment(y, P, C) < 0.5 else -1.0
    lever = r / P[hybrid.P_TAN_DOG]
    rate = y[hybrid.V] - lever * direction * (y[hybrid.OMEGA] - P[hybrid.P_SLEEVE_SPEED])
    normal = (P[hybrid.P_DOG_STIFFNESS] * hybrid._penetration(y, P, C) + P[hybrid.P_DOG_DAMPING] * rate) / P[hybrid.P_A_DOG]
    force = P[hybrid.P_FORCE] * hybrid.force_fraction(t, P) - P[hybrid.P_DAMPING] * y[hybrid.V]
    free = c / m * (force - s * normal) + s / big * (c * normal + direction * drag / r)
    return mu * normal * (c * c / m + s * s / big) / abs(free)


def measure(transmission, shift, temperature_c, alignment, engine):
    """One engagement's sliding record: a dict of the figures the table prints, or None when no tooth landed."""
    prepared = shift_module._prepare(transmission, shift, temperature_c, None, None, None, None, None, None,
                                     alignment, None, engine, 0.5)
    P = prepared.P.copy()
    integrator = compiled
    if engine == "reference":
        from dctsync.engine import reference as integrator
    outcome, C, _, times, states, phases, n = integrator.simulate(prepared.initial_speed, P, prepared.arrays,
                                                                  RTOL[engine], prepared.atol, True, MAX_RECORDS)
    if not C[hybrid.C_DOG_LANDINGS] > 0.0:
        return None
    t, u, normal, contact = contact_rows(times[:n], states[:n], phases[:n], P, C)
    mu = transmission.gear(prepared.target).synchroniser.dog_chamfer_friction
    reversals, longest, landing_negative, stick = 0, 0.0, 0, 0.0
    rows = np.flatnonzero(phases[:n] == hybrid.DOG_INDEXING)
    for index in np.unique(contact):
        inside = contact == index
        tc, uc = t[inside], u[inside]
        landing_negative += uc[0] < 0.0
        if np.any(uc > 0.0) and np.any(uc < 0.0):
            reversals += 1
        for j in np.flatnonzero(inside)[:-1]:  # the stick criterion at each sign change of u
            if u[j] * u[j + 1] < 0.0 and normal[j] > 0.0:
                stick = max(stick, stick_ratio(states[rows[j]], times[rows[j]], P, C, prepared.arrays, mu))
        negative = uc < 0.0
        if negative.any() and tc.size > 1:  # the time with u < 0, by the rows' intervals
            longest = max(longest, float(np.sum(np.diff(tc)[negative[:-1]])))
    follows = hasattr(hybrid, "C_SLIDE")  # an engine whose friction follows the sliding direction
    whole = wrong = friction_j = 0.0
    for index in np.unique(contact):  # each contact on its own rows (not across the flights between them)
        inside = contact == index
        if inside.sum() < 2:
            continue
        tc, uc, nc = t[inside], u[inside], normal[inside]
        power = mu * np.abs(nc) * uc  # the fixed direction's friction power: dissipates only where u > 0
        whole += np.trapezoid(np.abs(power), tc)
        wrong += np.trapezoid(np.where(uc < 0.0, -power, 0.0), tc)
        # the energy balance's chamfer-friction term as the engine has it: mu F_n u, signed by the engine's direction
        friction_j += float(np.trapezoid(mu * nc * (np.abs(uc) if follows else uc), tc))
    return {"outcome": hybrid.OUTCOMES[int(outcome)], "landings": int(C[hybrid.C_DOG_LANDINGS]),
            "landing_negative": landing_negative, "reversals": reversals, "longest_s": longest,
            "stick": stick, "friction_j": friction_j, "time_s": C[hybrid.C_END_TIME],
            "engine_reversals": C[hybrid.C_SLIDE_REVERSALS] if follows else np.nan,
            "engine_sticks": C[hybrid.C_STICKS] if follows else np.nan, "least_u": float(u.min() / np.abs(u).max()), "wrong_share": wrong / whole if whole > 0.0 else 0.0,
            "peak_n": C[hybrid.C_DOG_PEAK_FORCE], "kick_rpm": C[hybrid.C_DOG_KICK] / RPM}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shifts", nargs="+", default=["4-3", "3-4", "2-1"])
    parser.add_argument("--temperatures", nargs="+", type=float, default=[0.0, 40.0])
    parser.add_argument("--alignments", nargs="+", type=float, default=[round(0.05 + 0.1 * i, 2) for i in range(10)])
    parser.add_argument("--stiffness", nargs="+", default=["default", "50"],
                        help="dog_contact_stiffness_n_um values; 'default' for the teeth' own")
    parser.add_argument("--restitution", nargs="+", type=float, default=[0.0, 0.5, 1.0])
    parser.add_argument("--engine", default="compiled", choices=["compiled", "reference"])
    parser.add_argument("--save", help="write every case's figures to this JSON file")
    parser.add_argument("--compare", help="a --save file of another engine: print the metrics' changes against it")
    args = parser.parse_args(argv)
    saved = {}
    base = reference_transmission()
    print("u: the tip's velocity along the flank, positive in the rigid VI's sliding; per shift, temperature, "
          "stiffness [N/um] and restitution, over the alignments:")
    print("landings (u<0 at touch-down) | contacts with u changing sign | longest u<0 in a contact [us] | "
          "least u/max|u| | friction work at u<0 / friction's whole | largest stick ratio at a zero of u")
    total_reversals = 0
    for shift in args.shifts:
        for stiffness in args.stiffness:
            for restitution in args.restitution:
                values = {"gears.*.synchroniser.dog_contact": "compliant",
                          "gears.*.synchroniser.dog_contact_restitution": restitution}
                if stiffness != "default":
                    values["gears.*.synchroniser.dog_contact_stiffness_n_um"] = float(stiffness)
                transmission = base.with_values(values)
                for temperature_c in args.temperatures:
                    results = [measure(transmission, shift, temperature_c, a, args.engine) for a in args.alignments]
                    for a, r in zip(args.alignments, results):
                        saved[f"{shift} {temperature_c:g} {stiffness} {restitution:g} {a:g}"] = r
                    landed = [r for r in results if r is not None]
                    if not landed:
                        print(f"{shift} {temperature_c:4.0f} C  k {stiffness:>7}  e {restitution:3.1f}: no landing")
                        continue
                    reversals = sum(r["reversals"] for r in landed)
                    total_reversals += reversals
                    worst = min(landed, key=lambda r: r["least_u"])
                    print(f"{shift} {temperature_c:4.0f} C  k {stiffness:>7}  e {restitution:3.1f}: "
                          f"{sum(r['landings'] for r in landed):3d} ({sum(r['landing_negative'] for r in landed)}) | "
                          f"{reversals:3d} | {1e6 * max(r['longest_s'] for r in landed):8.2f} | "
                          f"{worst['least_u']:+.3f} | {max(r['wrong_share'] for r in landed):.2e} | {max(r['stick'] for r in landed):.3f}")
    print(f"contacts in which the sliding direction reversed: {total_reversals}")
    if args.save:
        with open(args.save, "w") as stream:
            json.dump(saved, stream, default=float)
    if args.compare:
        compare(saved, args.compare)


def compare(saved, path):
    """The largest changes of the metrics against another engine's saved run, per shift, temperature, stiffness and
    restitution over the alignments: the second-bump peak, the speed kick, the engagement time and the chamfer
    friction's term of the energy balance."""
    with open(path) as stream:
        other = json.load(stream)
    print("against", path, ": largest |change| over the alignments (peak, kick relative; time [ms]; friction work "
          "[mJ]), this engine's reversals and sticks")
    groups = {}
    for key, r in saved.items():
        if r is None or other.get(key) is None:
            continue
        o = other[key]
        group = groups.setdefault(key.rsplit(" ", 1)[0], [0.0, 0.0, 0.0, 0.0, 0, 0, []])
        group[0] = max(group[0], abs(r["peak_n"] / o["peak_n"] - 1.0))
        group[1] = max(group[1], abs(r["kick_rpm"] / o["kick_rpm"] - 1.0))
        group[2] = max(group[2], 1e3 * abs(r["time_s"] - o["time_s"]))
        group[3] = max(group[3], 1e3 * abs(r["friction_j"] - o["friction_j"]))
        group[4] += int(r["engine_reversals"]) if r["engine_reversals"] == r["engine_reversals"] else 0
        group[5] += int(r["engine_sticks"]) if r["engine_sticks"] == r["engine_sticks"] else 0
        if r["outcome"] != o["outcome"]:
            group[6].append(f"{key}: {o['outcome']} -> {r['outcome']}")
    for name, (peak, kick, time_ms, friction_mj, reversals, sticks, outcomes) in groups.items():
        print(f"{name:22s} peak {peak:.2e}  kick {kick:.2e}  time {time_ms:7.3f} ms  friction {friction_mj:8.3f} mJ  "
              f"reversals {reversals:3d}  sticks {sticks:2d}  {'; '.join(outcomes)}")


if __name__ == "__main__":
    main()
