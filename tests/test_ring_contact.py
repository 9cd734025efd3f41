"""The compliant ring-chamfer contact (issue 24 item 2; docs/engine.md, "Compliant ring-chamfer contact").

The sleeve's arrival on the blocked ring's chamfers is a linear spring-damper whose force presses the cone until the
contact has settled; then the rigid III takes over. Its large-stiffness limit is the rigid stop plus the cone's
friction impulse of that stop, its first force peak follows the forced linear oscillator, energy balances with the
contact's dissipation, and both engines agree.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from contact_oscillator import oscillator_peak

from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.reflection import RPM, build_drag_model
from dctsync.shift import RTOL, shift_parameters, simulate_shift

SLEEVE = 1500.0 * RPM
START = 1100.0 * RPM  # the 4-3 downshift's target idler, below the sleeve
DRAG = -0.5  # a constant drag [N m]: speed matching's duration in closed form
SYNC = "gears.2.synchroniser"  # gear 3, the 4-3's target


def _compliant(reference, **fields):
    values = {f"{SYNC}.ring_contact": "compliant"}
    values.update({f"{SYNC}.{name}": value for name, value in fields.items()})
    return reference.with_values(values)


def _engine_run(transmission):
    """A recorded compiled run of the 4-3 at a constant drag and no sleeve damping: ``(P, C, times, states, phases)``."""
    transmission = transmission.with_values({"actuator.sleeve_damping_n_s_m": 0.0})
    model = build_drag_model(transmission, 3, 4, SLEEVE, 40.0)
    P = shift_parameters(transmission, 3, SLEEVE, drag=DRAG)
    atol = hybrid.absolute_tolerances(SLEEVE, 0.5 * P[hybrid.P_INERTIA] * (START - SLEEVE) ** 2)
    outcome, C, _, times, states, phases, n = compiled.simulate(START, P, model.arrays, RTOL["compiled"], atol, True,
                                                                50_000)
    assert hybrid.OUTCOMES[int(outcome)] == "engaged"
    return P, C, times[:n], states[:n], phases[:n]


def _speed_matching_time(C):
    return C[hybrid.C_ENTRY_TIME + hybrid.UNBLOCKING] - C[hybrid.C_ENTRY_TIME + hybrid.SPEED_MATCHING]


def _ring_force(states, P):
    return np.array([hybrid.ring_contact_force(np.ascontiguousarray(y), P) for y in states])


def test_the_rigid_stop_plus_its_cone_friction_impulse_is_the_limit_of_a_stiff_contact(reference):
    """The massless ring passes the contact force to the cone: over the contact the cone takes the sleeve's impulse
    ``m v0 + F t - m v`` where the plastic stop passes none, and turns the gear by ``(T_C/F) m v0 / I`` more toward
    synchronism. At a constant drag D speed matching is then shorter than the rigid model's by exactly
    ``(T_C/F) m (v0 - v_s) / |T_C d + D|`` (``v_s`` the sleeve's speed the settling removes, backward at e = 0:
    ``ring_impact_energy_j`` = ½ m v_s²), whatever the stiffness (1e-12 s); the engagement time converges to the
    rigid one less that as 1/k (the sleeve rests F/k deeper). The omitted share is 2.35 ms of III (10 %) here."""
    rigid_P, rigid_C, *_ = _engine_run(reference)
    mass, force, cone = rigid_P[hybrid.P_MASS], rigid_P[hybrid.P_FORCE], rigid_P[hybrid.P_CONE]
    net = abs(rigid_C[hybrid.C_CONE_DIRECTION] * cone + DRAG)

    def shortening(C, energy):  # the cone's share of the momentum m v, v from ½ m v² = energy
        return cone / force * math.sqrt(2.0 * mass * energy) / net

    share = shortening(rigid_C, rigid_C[hybrid.C_RING_IMPACT_ENERGY])  # m v0 of the rigid stop
    assert share > 2e-3  # the plastic stop leaves out milliseconds of speed matching
    gaps = []
    for stiffness in (1e3, 1e4):
        P, C, *_ = _engine_run(_compliant(reference, ring_contact_stiffness_n_um=stiffness,
                                          ring_contact_restitution=0.0))
        assert C[hybrid.C_RING_BOUNCES] == 0.0  # critically damped: no bounce
        residual = shortening(C, C[hybrid.C_RING_IMPACT_ENERGY])
        assert 0.0 < residual < 1e-3 * share  # the settling's remainder
        assert _speed_matching_time(C) == pytest.approx(_speed_matching_time(rigid_C) - share - residual, abs=1e-12)
        gaps.append(abs(C[hybrid.C_END_TIME] - (rigid_C[hybrid.C_END_TIME] - share - residual)))
    assert gaps[1] < 1e-7
    assert gaps[0] / gaps[1] == pytest.approx(10.0, rel=0.1)  # 1/k


@pytest.mark.parametrize("stiffness, restitution", [(1e3, 1.0), (1e3, 0.5), (4e3, 0.5)])
def test_first_force_peak_follows_the_forced_linear_oscillator(reference, stiffness, restitution):
    """The ring contact's largest force is its first, the closed form of ``m δ'' + c δ' + k δ = F`` from δ = 0 and the
    sleeve's arrival speed (within 1e-3: the steps sample it at 1/100 of the contact period, 5e-4 at worst); the
    metric and its ratio to the sleeve force are that peak."""
    P, C, times, states, phases = _engine_run(_compliant(reference, ring_contact_stiffness_n_um=stiffness,
                                                         ring_contact_restitution=restitution))
    first = int(np.flatnonzero(phases == hybrid.SPEED_MATCHING)[0])
    end = first + int(np.argmin(phases[first:] == hybrid.SPEED_MATCHING))
    if restitution == 1.0:
        assert C[hybrid.C_RING_BOUNCES] > 0.0 and phases[end] == hybrid.RING_ROTATION  # it bounced off the ring
    forces = _ring_force(states[first:end], P)
    v0 = states[first, hybrid.V]
    mass, k, c = P[hybrid.P_MASS], P[hybrid.P_RING_STIFFNESS], P[hybrid.P_RING_DAMPING]
    peak = oscillator_peak(k, c, mass, P[hybrid.P_FORCE] / mass, v0)
    assert v0 > 0.0 and states[first, hybrid.X] == pytest.approx(P[hybrid.P_X_CHAMFER], abs=1e-11)
    assert forces.max() == pytest.approx(peak, rel=1e-3)
    assert C[hybrid.C_RING_PEAK_FORCE] == pytest.approx(peak, rel=1e-3)
    if restitution == 1.0:
        assert peak == pytest.approx(P[hybrid.P_FORCE] + math.sqrt(P[hybrid.P_FORCE] ** 2 + k * mass * v0 * v0),
                                     rel=1e-6)


@pytest.mark.parametrize("restitution", [0.5, 0.0])
def test_energy_balances_with_the_contact_dissipation(reference, restitution):
    """From the first touch-down to the settling: Δ(½ m v² + ½ k δ² + ½ I s²) = ∫ F v - ∫ c v² - ∫ T_C(N) |s| + ∫ D s,
    the cone torque that of the contact force, the integrals by the trapezoid rule on the steps (capped at 1/100 of
    the contact period); the settling removes the remaining ½ m v² (ring_impact_energy_j, below 1e-6 of the
    arrival's: the deviation's energy is at most (1e-3)² of its start). Within 4e-3 of the damper's dissipation:
    the trapezoid rule's error on the critically damped decay is (2 h ω)²/12 = 1.3e-3 for each of the damper's and
    the cone's integrals (measured 2.8e-3 at e = 0, 1.4e-3 at e = 0.5)."""
    P, C, times, states, phases = _engine_run(_compliant(reference, ring_contact_restitution=restitution))
    first = int(np.flatnonzero(phases == hybrid.SPEED_MATCHING)[0])
    moving = (states[:, hybrid.V] != 0.0) & np.isin(phases, (hybrid.RING_ROTATION, hybrid.SPEED_MATCHING))
    last = int(np.flatnonzero(moving[:np.flatnonzero(phases == hybrid.UNBLOCKING)[0]])[-1])
    rows = np.arange(first, last + 1)
    t, x, v = times[rows], states[rows, hybrid.X], states[rows, hybrid.V]
    slip = states[rows, hybrid.OMEGA] - SLEEVE
    touching = (phases[rows] == hybrid.SPEED_MATCHING)
    delta = np.where(touching, x - P[hybrid.P_X_CHAMFER], 0.0)
    force = np.where(touching, _ring_force(states[rows], P), 0.0)
    m, k, c, inertia = P[hybrid.P_MASS], P[hybrid.P_RING_STIFFNESS], P[hybrid.P_RING_DAMPING], P[hybrid.P_INERTIA]
    cone = P[hybrid.P_CONE] * force / P[hybrid.P_FORCE]  # the contact's signed force (docs/engine.md)
    supplied = np.trapezoid(P[hybrid.P_FORCE] * v + DRAG * slip, t)
    damper = np.trapezoid(np.where(touching, c * v * v, 0.0), t)
    friction = np.trapezoid(cone * np.abs(slip), t)
    energy = 0.5 * m * v * v + 0.5 * k * delta * delta + 0.5 * inertia * slip * slip
    balance = energy[-1] - energy[0] - (supplied - damper - friction)
    arrival = 0.5 * m * v[0] * v[0]
    assert damper > 0.1 * arrival and abs(balance) < 4e-3 * damper
    assert 0.0 <= C[hybrid.C_RING_IMPACT_ENERGY] < 1e-6 * arrival


def test_compiled_and_reference_engines_agree(reference):
    """Event times within 1e-6 s, metrics within 1e-5, the bounces equal; the force peak, sampled at each engine's
    steps (at most 1/100 of the contact period), within 1e-3."""
    transmission = _compliant(reference)
    fast, slow = (simulate_shift(transmission, "4-3", 40.0, engine=engine, record=False)
                  for engine in ("compiled", "reference"))
    assert fast.outcome == slow.outcome == "engaged"
    for a, b in zip(fast.events, slow.events):
        assert a["time_s"] == pytest.approx(b["time_s"], abs=1e-6)
    for name in ("engagement_time_s", "speed_matching_time_s", "cone_friction_work_j", "slip_at_lock_rpm"):
        assert fast.metrics[name] == pytest.approx(slow.metrics[name], rel=1e-5), name
    assert fast.metrics["ring_bounce_count"] == slow.metrics["ring_bounce_count"] > 0.0
    for name in ("ring_peak_contact_force_n", "first_bump_ratio"):
        assert fast.metrics[name] == pytest.approx(slow.metrics[name], rel=1e-3), name
    assert fast.metrics["first_bump_ratio"] == pytest.approx(
        fast.metrics["ring_peak_contact_force_n"] / fast.metrics["sleeve_force_n"], rel=1e-12)


def test_the_trace_s_cone_torque_follows_the_first_bump(reference):
    """The cone is pressed by the contact force while it acts: the trace's cone torque in III peaks at
    ``T_C N_peak / F``, the sleeve's contact force at the metric."""
    result = simulate_shift(_compliant(reference), "4-3", 40.0)
    trace, metrics = result.trace, result.metrics
    matching = trace["phase"] == "III"
    peak = metrics["ring_peak_contact_force_n"]
    assert trace.loc[matching, "sleeve_contact_force_n"].max() == pytest.approx(peak, rel=1e-9)
    assert trace.loc[matching, "cone_torque_nm"].abs().max() == pytest.approx(
        metrics["cone_torque_nm"] * peak / metrics["sleeve_force_n"], rel=1e-9)
    assert peak > 10.0 * metrics["sleeve_force_n"]


def test_the_default_ring_contact_is_rigid_and_sets_no_contact_slots(reference):
    P = shift_parameters(reference, 3, SLEEVE)
    assert reference.gear(3).synchroniser.ring_contact == "rigid"
    assert P[hybrid.P_RING_STIFFNESS] == P[hybrid.P_RING_DAMPING] == P[hybrid.P_RING_MAX_STEP] == 0.0
    metrics = simulate_shift(reference, "4-3", 40.0, record=False).metrics
    # the rigid stop's force is an impulse: the ring carries the actuator's force through III, the ratio 1
    assert metrics["ring_peak_contact_force_n"] == metrics["sleeve_force_n"] and metrics["first_bump_ratio"] == 1.0
    assert metrics["ring_bounce_count"] == 0.0


def test_the_sweeps_parameter_rows_carry_the_compliant_ring_contact(reference):
    """The batch's rows (sweeps, sizing) equal shift_parameters' for a compliant ring contact, fields varied per sample."""
    from dctsync.sweep import batch

    transmission = _compliant(reference)
    values = {"chamfer_friction": [0.05, 0.12], "dog_teeth": [30.0, 40.0], "dog_contact_height_mm": [1.5, 3.0],
              "ring_contact_restitution": [0.2, 0.9]}
    overrides = {("synchroniser", name): np.array(v) for name, v in values.items()}
    overrides[("actuator", "sleeve_mass_kg")] = np.array([0.3, 0.6])
    P = batch.parameter_matrix(transmission, 3, SLEEVE, np.array([380.0, 420.0]), np.array([0.1, 0.9]), 0.5, overrides)
    for i in range(2):
        updates = {f"{SYNC}.{name}": v[i] for name, v in values.items()}
        updates["actuator.sleeve_mass_kg"] = overrides[("actuator", "sleeve_mass_kg")][i]
        expected = shift_parameters(transmission.with_values(updates), 3, SLEEVE, sleeve_force_n=[380.0, 420.0][i],
                                    dog_alignment=[0.1, 0.9][i])
        assert expected[hybrid.P_RING_STIFFNESS] > 0.0
        assert np.array_equal(P[i], expected)
