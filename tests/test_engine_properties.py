"""Properties of the engine over random configurations, guards at a phase's entry, did_not_finish, dog impacts.

Issue 10: a guard already past zero when its phase starts must be decided by the transition, never
left to an integrator that only sees upward crossings; a run ends as ``timeout`` only for a physical
reason; a non-finite value is ``did_not_finish``. Issue 9 item 6: where the teeth meet, the clash
threshold applies, and the energy of every dog-tooth impact is reported.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from engine_campaign import WIDE_ENGINE, campaign, full_engagement_position

from dctsync import shift as shift_module
from dctsync.cli import main
from dctsync.engine import compiled, reference
from dctsync.engine import model as hybrid
from dctsync.reflection import RPM, build_drag_model
from dctsync.cooling import FIRST_REPRODUCTION_CLUTCHES
from dctsync.shift import METRIC_NAMES, RTOL, shift_parameters, simulate_shift

ENGINES = {"compiled": compiled, "reference": reference}
#: Issue 10's first reproducer on the bundled transmission (it timed out in both engines), and a
#: second push-back case: the issue's second (1-2 at 0 °C, alignment 0.07) now stalls in speed
#: matching under the corrected clutch physics and never reaches the dog teeth.
REPRODUCERS = [dict(shift="1-2", temperature_c=40.0, output_speed_rpm=2500.0, dog_alignment=0.56),
               dict(shift="1-2", temperature_c=20.0, output_speed_rpm=1500.0, dog_alignment=0.46)]
#: Random configurations in the suite: with zero disagreements allowed, 300 runs bound the
#: disagreement rate below 1 % (95 %, rule of three); the campaign figure for the 99.9 % claim is
#: measured on a larger sample (docs/engine.md).
SAMPLES = 300


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("case", REPRODUCERS, ids=["40C-2500rpm-0.56", "20C-0.46"])
def test_a_sleeve_pushed_back_over_an_apex_lands_again_and_engages(reference, engine, case):
    options = dict(case)
    shift = options.pop("shift")
    # 1-2 at 2500 rpm puts the reference engine at 8625 rpm, beyond its 7000: the numerics are kept on
    # a transmission whose engine is documented to 20000 rpm
    # (the clutches of the first reproduction, on which the case was found)
    result = simulate_shift(reference.with_values({**WIDE_ENGINE, **FIRST_REPRODUCTION_CLUTCHES,
                                                   "actuator.sleeve_force_n": 378.12}), shift, engine=engine, **options)
    assert result.outcome == "engaged", result.reason
    phases = result.trace["phase"].to_numpy()
    # the case is the one of the issue: indexing, pushed back into free flight, then landing again
    assert ((phases[:-1] == "VI") & (phases[1:] == "V")).any()
    assert ((phases[:-1] == "V") & (phases[1:] == "VI")).sum() >= 2
    furthest = result.trace["sleeve_position_mm"].max() / 1000.0
    assert furthest <= full_engagement_position(reference, shift) + 1e-9


@pytest.fixture(scope="module")
def random_tally():
    return campaign(SAMPLES, seed=7)


def test_random_configurations_never_carry_the_sleeve_past_the_teeth_and_the_engines_agree(random_tally):
    tally = random_tally
    assert tally.tried == SAMPLES
    assert tally.ran >= 0.9 * SAMPLES, f"{tally.refused} configurations refused by validation"
    # The sample exercises the dog teeth, including the re-landing after an apex (the old bug
    # carried the sleeve metres past the teeth in 10 of these runs and split the engines in 6).
    assert tally.reached_dog_teeth >= 100
    assert tally.pushed_back >= 5
    assert tally.problems == []  # sleeve beyond full engagement, timeout without a physical reason
    assert tally.disagreements == []
    assert tally.did_not_finish == 0


def _drag_arrays(reference_transmission, shift="4-3"):
    engaged, target = reference_transmission.shift_pair(shift)
    return build_drag_model(reference_transmission, target, engaged, 1500.0 * RPM, 40.0).arrays


def _entry(reference_transmission, phase, y, C_updates, drag=0.0):
    """(guard fired at the entry or -1, C) for ``phase`` entered at state ``y`` (constant drag)."""
    P = shift_parameters(reference_transmission, 3, 1500.0 * RPM, drag=drag)
    C = np.zeros(hybrid.N_CONTEXT)
    for key, value in C_updates.items():
        C[key] = value
    kind, dk, dc, params, on_idler, target_cone = _drag_arrays(reference_transmission)
    fired = hybrid._guard_at_entry(phase, 0.1, y, P, C, kind, dk, dc, params, on_idler, target_cone,
                                   np.empty(kind.shape[0]))
    return fired, P, C


def _on_the_apex(reference_transmission, velocity, slip, drift):
    """A sleeve tooth on a dog-chamfer apex (alignment 0.5), ``drift`` [m] past the flank surface."""
    P = shift_parameters(reference_transmission, 3, 1500.0 * RPM)
    y = np.zeros(hybrid.N_STATE)
    y[hybrid.X] = P[hybrid.P_X_DOG] + drift
    y[hybrid.V] = velocity
    y[hybrid.OMEGA] = P[hybrid.P_SLEEVE_SPEED] + slip
    return y, {hybrid.C_DOG_CONTACT_SEEN: 1.0}


def test_a_landing_guard_past_zero_by_drift_and_moving_back_is_armed_inside_its_boundary(reference):
    # The sleeve moves back (v < 0) while the flank falls away: it flies; the guard, 1.4e-12 m past
    # zero (the drift), must start below zero so that the coming landing is an upward crossing.
    y, context = _on_the_apex(reference, velocity=-0.014, slip=0.4, drift=1.4e-12)
    fired, P, C = _entry(reference, hybrid.TO_DOG, y, context)
    assert fired == -1
    values = np.empty(hybrid.N_GUARDS)
    hybrid.guards(hybrid.TO_DOG, 0.1, y, P, C, values)
    lever = P[hybrid.P_R_DOG] / P[hybrid.P_TAN_DOG]
    rate = -0.014 - lever * 0.4  # d(gap)/dt on the apex [m/s]
    assert values[1] == pytest.approx(rate * hybrid.ENTRY_MARGIN, rel=1e-3)  # just inside, < 0


def test_a_landing_guard_on_its_boundary_and_moving_in_fires_at_the_entry(reference):
    # The sleeve descends faster than the flank falls away: the tooth lands at once.
    y, context = _on_the_apex(reference, velocity=1.0, slip=0.4, drift=-1e-13)
    assert _entry(reference, hybrid.TO_DOG, y, context)[0] == 1


def test_a_guard_well_past_zero_at_the_entry_fires_whatever_its_rate(reference):
    # 0.1 mm past the flank surface is no drift: the tooth is on the flank now.
    y, context = _on_the_apex(reference, velocity=-0.014, slip=0.4, drift=1e-4)
    assert _entry(reference, hybrid.TO_DOG, y, context)[0] == 1


def test_speed_matching_entered_exactly_synchronous_ends_at_its_entry(reference):
    P = shift_parameters(reference, 3, 1500.0 * RPM)
    y = np.zeros(hybrid.N_STATE)
    y[hybrid.OMEGA] = P[hybrid.P_SLEEVE_SPEED]
    fired, _, _ = _entry(reference, hybrid.SPEED_MATCHING, y, {hybrid.C_CONE_DIRECTION: -1.0}, drag=1.0)
    assert fired == 1  # slip = 0 and the cone and drag move it to the fired side


@pytest.mark.parametrize("engine", ENGINES)
def test_a_non_finite_parameter_does_not_finish(reference, engine):
    P = shift_parameters(reference, 3, 1500.0 * RPM, drag=0.0)
    P[hybrid.P_DAMPING] = np.inf
    outcome, C, *_ = ENGINES[engine].simulate(1300.0 * RPM, P, _drag_arrays(reference), RTOL[engine],
                                             hybrid.absolute_tolerances(P[hybrid.P_SLEEVE_SPEED], 1.0), False, 1)
    assert hybrid.OUTCOMES[int(outcome)] == "did_not_finish"
    assert C[hybrid.C_REASON] == 10 and C[hybrid.C_END_TIME] == 0.0


@pytest.mark.parametrize("engine", ENGINES)
def test_a_torque_that_overflows_the_state_does_not_finish_and_is_never_a_timeout(reference, engine):
    # 1e308 N m on 0.0143 kg m^2: the acceleration overflows to infinity.
    P = shift_parameters(reference, 3, 1500.0 * RPM, drag=0.0)
    P[hybrid.P_CONSTANT_DRAG] = 1e308
    outcome, C, *_ = ENGINES[engine].simulate(1300.0 * RPM, P, _drag_arrays(reference), RTOL[engine],
                                             hybrid.absolute_tolerances(P[hybrid.P_SLEEVE_SPEED], 1.0), False, 1)
    assert hybrid.OUTCOMES[int(outcome)] == "did_not_finish"
    assert hybrid.REASONS[int(C[hybrid.C_REASON])].startswith("the integration could not continue")
    assert C[hybrid.C_END_TIME] < P[hybrid.P_TIME_LIMIT]


def test_the_cli_exits_1_with_one_line_when_the_engine_does_not_finish(capsys, monkeypatch, tmp_path):
    def broken_parameters(*args, **kwargs):
        P = shift_parameters(*args, **kwargs)
        P[hybrid.P_MASS] = np.nan
        return P

    monkeypatch.setattr(shift_module, "shift_parameters", broken_parameters)
    # simulate_shift keeps parameter vectors: none built before the patch here, none of its kept after it (a kept
    # broken vector failed every later 4-3 of the suite)
    shift_module.clear_caches()
    try:
        trace = tmp_path / "trace.csv"
        with pytest.raises(SystemExit) as stop:
            main(["shift", "4-3", "--csv", str(trace)])
        captured = capsys.readouterr()
        assert stop.value.code == 1
        assert captured.out == ""
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1 and "did not finish" in lines[0] and "non-finite" in lines[0]
        assert not trace.exists()  # nothing written for a run that did not finish
        with pytest.raises(SystemExit) as stop:
            main(["shift", "4-3", "--json"])
        assert stop.value.code == 1
        assert json.loads(capsys.readouterr().out)["outcome"] == "did_not_finish"
    finally:
        shift_module.clear_caches()


def test_sweep_reports_count_did_not_finish_as_its_own_outcome():
    # Imported here: importing the submodule at collection would rebind dctsync.sweep.report (the
    # function) to the module for test modules collected later.
    import pandas as pd

    from dctsync.sweep.report import OUTCOME_ORDER, outcome_table

    assert "did_not_finish" in OUTCOME_ORDER
    data = pd.DataFrame({"shift": ["4-3"] * 4,
                         "outcome": pd.Categorical(["engaged", "did_not_finish", "timeout", "engaged"],
                                                   categories=OUTCOME_ORDER)})
    table = outcome_table(data, ["shift"])
    assert table["did_not_finish_count"].iloc[0] == 1 and table["timeout_count"].iloc[0] == 1
    assert table["p_did_not_finish"].iloc[0] == pytest.approx(0.25)


# ----------------------------------------------------------------------------- dog-tooth impacts


def _dog_state(reference_transmission, alignment, slip_rpm, velocity=1.0):
    P = shift_parameters(reference_transmission, 3, 1500.0 * RPM, dog_alignment=alignment)
    y = np.zeros(hybrid.N_STATE)
    y[hybrid.V] = velocity
    y[hybrid.OMEGA] = P[hybrid.P_SLEEVE_SPEED] + slip_rpm * RPM
    C = np.zeros(hybrid.N_CONTEXT)
    C[hybrid.C_LANDING_ENERGY] = np.nan
    return P, y, C


@pytest.mark.parametrize(("alignment", "reason"), [(0.0, 11), (0.3, 12)], ids=["window", "flank"])
def test_teeth_meeting_above_the_clash_slip_clash_in_the_window_and_on_a_flank(reference, alignment, reason):
    P, y, C = _dog_state(reference, alignment, slip_rpm=151.0)  # reference threshold 150 rpm
    assert hybrid._land_on_dog_teeth(0.1, y, P, C) == -hybrid.CLASH
    assert C[hybrid.C_REASON] == reason
    P, y, C = _dog_state(reference, alignment, slip_rpm=149.0)
    assert hybrid._land_on_dog_teeth(0.1, y, P, C) > 0


def test_a_lock_after_chamfer_indexing_is_not_held_to_the_clash_slip(reference):
    # The slip at the lock is then the motion the chamfer drove: an impact, reported, not a clash.
    P, y, C = _dog_state(reference, 0.3, slip_rpm=170.0)
    assert hybrid._lock(0.1, y, P, C, False) == hybrid.ENGAGEMENT
    assert C[hybrid.C_LOCK_ENERGY] == pytest.approx(0.5 * P[hybrid.P_INERTIA] * (170.0 * RPM) ** 2, rel=1e-12)


def test_a_landing_dissipates_the_kinetic_energy_the_flank_constraint_removes(reference):
    P, y, C = _dog_state(reference, 0.3, slip_rpm=60.0, velocity=1.5)
    inertia, mass = P[hybrid.P_INERTIA], P[hybrid.P_MASS]
    before = 0.5 * inertia * (60.0 * RPM) ** 2 + 0.5 * mass * 1.5 ** 2
    hybrid._land_on_dog_teeth(0.1, y, P, C)
    after = 0.5 * inertia * (y[hybrid.OMEGA] - P[hybrid.P_SLEEVE_SPEED]) ** 2 + 0.5 * mass * y[hybrid.V] ** 2
    assert 0.0 < C[hybrid.C_LANDING_ENERGY] < before
    assert C[hybrid.C_LANDING_ENERGY] == pytest.approx(before - after, rel=1e-12)


def test_dog_impact_energies_are_metrics_of_every_engaged_reference_shift(reference):
    assert {"dog_landing_impact_energy_j", "dog_lock_impact_energy_j"} <= set(METRIC_NAMES)
    result = simulate_shift(reference, "3-4", 40.0, dog_alignment=0.5, record=False)  # tip on tip
    m = result.metrics
    assert result.outcome == "engaged"
    inertia = m["reflected_inertia_kgm2"]
    assert m["dog_lock_impact_energy_j"] == pytest.approx(0.5 * inertia * (m["slip_at_lock_rpm"] * RPM) ** 2, rel=1e-12)
    assert m["dog_landing_impact_energy_j"] > 0.0
    # Most of the lock energy is the chamfer's indexing work, T_dog times the indexing angle.
    sync = reference.gear(4).synchroniser
    indexing_angle = (0.5 - 0.5 * sync.dog_window_fraction) * 2.0 * np.pi / sync.dog_teeth
    assert 0.5 < m["dog_index_torque_nm"] * indexing_angle / m["dog_lock_impact_energy_j"] < 1.0


#: Runs that stall short of synchronism (drawn from a 600-run random sample of the reference
#: transmission of the first reproduction, before issue 20's cold-oil defaults): the first two reached the 0.5 s limit with more than 1 % of the cone torque still
#: toward synchronism (reason 8 before the stall was detected at the ring's blocking), the third
#: already within it (reason 9).
STALLS = [("2-1", 17.745748318806974, 3114.5563960390823, 224.06003501696108, 0.3231888628795335),
          ("3-2", 39.591693673505176, 3316.448228581669, 26.730522253140197, 0.6284619478662907),
          ("4-3", -39.29049401010557, 3371.1766002664585, 103.59299475787986, 0.26759930456378545)]


@pytest.mark.parametrize("shift, temperature_c, output_rpm, force, alignment", STALLS)
def test_a_stall_short_of_synchronism_ends_when_the_ring_blocks_whatever_the_time_limit(
        reference, shift, temperature_c, output_rpm, force, alignment):
    """Speed matching is a one-dimensional autonomous motion: it cannot pass a speed where the net
    torque toward synchronism vanishes. Such a run ends as no_synchronisation (reason 9) at the ring's blocking,
    with the same outcome, reason and end time whatever the time limit and in both engines, and the
    net torque toward synchronism really is not positive somewhere between its start and synchronism."""
    from dctsync.reflection import drag_at_synchroniser

    # 2-1 at 3115 rpm: the engine at 10745 rpm after the shift; on the first reproduction's clutches (a steady full
    # flow and a steady film), where the sample was drawn
    reference = reference.with_values({**WIDE_ENGINE, **FIRST_REPRODUCTION_CLUTCHES})
    runs = {(engine, limit): simulate_shift(reference, shift, temperature_c, output_rpm, sleeve_force_n=force,
                                            dog_alignment=alignment, engine=engine, record=False, time_limit_s=limit)
            for engine in ("compiled", "reference") for limit in (0.5, 5.0)}
    first = runs["compiled", 0.5]
    assert first.outcome == "no_synchronisation" and first.reason == hybrid.REASONS[hybrid.STALL_REASON]
    assert "speed matching" not in [event["name"] for event in first.events]
    end = first.metrics["end_time_s"]
    assert end < 0.05
    for result in runs.values():
        assert (result.outcome, result.reason) == (first.outcome, first.reason)
        assert result.metrics["end_time_s"] == pytest.approx(end, abs=1e-6)
    m = first.metrics
    engaged, target = reference.shift_pair(shift)
    sleeve = output_rpm * RPM
    slip0 = m["speed_matching_slip_rpm"] * RPM
    direction = -np.sign(slip0)
    speeds = sleeve + slip0 * np.linspace(1.0, 0.0, 257)[:-1]
    cone = direction * m["cone_torque_nm"]
    drag = drag_at_synchroniser(reference, target, engaged, target_speed_rpm=speeds / RPM, output_speed_rpm=output_rpm,
                                temperature_c=temperature_c, cone_torque_nm=cone, target_cone_film=False).total_nm
    assert (direction * (cone + drag)).min() <= 0.0
