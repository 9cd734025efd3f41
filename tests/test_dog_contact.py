"""The compliant dog-tooth contact (issue 24 item 2; docs/engine.md, "Compliant dog-tooth contact").

The sleeve tooth landing on a dog chamfer is a linear spring-damper; the rigid, plastic landing is its limit of
large stiffness, its first force peak follows the closed form of a forced linear oscillator, energy balances with
the contact's dissipation, and both engines agree.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from contact_oscillator import oscillator_peak

from dctsync.engine import compiled
from dctsync.engine import model as hybrid
from dctsync.engine import reference as reference_engine
from dctsync.reflection import RPM, build_drag_model
from dctsync.shift import RTOL, shift_parameters, simulate_shift
from dctsync.synchroniser import restitution_damping_ratio

SLEEVE = 1500.0 * RPM
START = 1100.0 * RPM  # the 4-3 downshift's target idler, below the sleeve
DRAG = -0.5  # a constant drag [N m] for the runs whose balance is checked in closed form
SYNC = "gears.2.synchroniser"  # gear 3, the 4-3's target


def _compliant(reference, **fields):
    values = {f"{SYNC}.dog_contact": "compliant"}
    values.update({f"{SYNC}.{name}": value for name, value in fields.items()})
    return reference.with_values(values)


@pytest.fixture(scope="module")
def run(reference):
    cache = {}

    def simulate(transmission=None, dog_alignment=0.4, engine="compiled", **fields):
        key = (id(transmission), dog_alignment, engine, tuple(sorted(fields.items())))
        if key not in cache:
            chosen = transmission if transmission is not None else _compliant(reference, **fields)
            cache[key] = simulate_shift(chosen, "4-3", 40.0, dog_alignment=dog_alignment, engine=engine, record=False)
        return cache[key]

    return simulate


def _engine_run(transmission, dog_alignment=0.4, sleeve_force_n=None, engine="compiled"):
    """A recorded run of the 4-3 at a constant drag and no sleeve damping: ``(P, C, times, states, phases)``."""
    transmission = transmission.with_values({"actuator.sleeve_damping_n_s_m": 0.0})
    model = build_drag_model(transmission, 3, 4, SLEEVE, 40.0)
    P = shift_parameters(transmission, 3, SLEEVE, dog_alignment=dog_alignment, drag=DRAG, sleeve_force_n=sleeve_force_n)
    atol = hybrid.absolute_tolerances(SLEEVE, 0.5 * P[hybrid.P_INERTIA] * (START - SLEEVE) ** 2)
    integrator = compiled if engine == "compiled" else reference_engine
    outcome, C, _, times, states, phases, n = integrator.simulate(START, P, model.arrays, RTOL[engine], atol, True,
                                                                  20_000)
    assert hybrid.OUTCOMES[int(outcome)] == "engaged"
    return P, C, times[:n], states[:n], phases[:n]


def _levers(P):
    """(λ sleeve travel per radian [m], κ torque per axial force [m], effective mass of the penetration [kg])."""
    lever = P[hybrid.P_R_DOG] / P[hybrid.P_TAN_DOG]
    ratio = P[hybrid.P_R_DOG] * P[hybrid.P_B_DOG] / P[hybrid.P_A_DOG]
    return lever, ratio, 1.0 / (1.0 / P[hybrid.P_MASS] + lever * ratio / P[hybrid.P_INERTIA])


def _flank_direction(y, P, C):
    return 1.0 if hybrid._alignment(y, P, C) < 0.5 else -1.0


def _first_peak(P, C, landing):
    """The first force peak of the forced linear oscillator from the touch-down ``landing`` (state) [N].

    ``m δ'' + c δ' + k δ = m A`` from δ = 0, δ' = v0 (the penetration's rate at the touch-down), with
    ``A = F/m - λ d D/I`` the penetration's acceleration by the actuator and the drag (no sleeve damping):
    ``N = k δ + c δ'``, its largest over the first half damped period, on the exact solution.
    """
    lever, _, mass = _levers(P)
    k, c = P[hybrid.P_DOG_STIFFNESS], P[hybrid.P_DOG_DAMPING]
    direction = _flank_direction(landing, P, C)
    v0 = landing[hybrid.V] - lever * direction * (landing[hybrid.OMEGA] - P[hybrid.P_SLEEVE_SPEED])
    accel = P[hybrid.P_FORCE] / P[hybrid.P_MASS] - lever * direction * DRAG / P[hybrid.P_INERTIA]
    return oscillator_peak(k, c, mass, accel, v0), v0, mass, accel


# ----------------------------------------------------------------------------- limits


def test_the_rigid_landing_is_the_limit_of_a_stiff_critically_damped_frictionless_contact(run, reference):
    """Frictionless chamfers, e = 0: the engagement time and the dog impulse converge to the rigid model's as 1/k, the
    speed kick as 1/sqrt(k) (the compression lasts ~1/ω). Tolerances at k = 1e4 N/µm: 1e-8 s, 1e-6 and 3e-3 relative
    (measured 4.4e-9 s, 2.7e-7, 3.5e-3 at 1e4 → 1.1e-3 at 1e5 for the kick)."""
    frictionless = {"dog_chamfer_friction": 0.0}
    rigid = run(reference.with_values({f"{SYNC}.dog_chamfer_friction": 0.0})).metrics
    assert rigid["dog_bounce_count"] == 0.0 and rigid["dog_contact_count"] == 1.0
    gaps = []
    for stiffness in (1e3, 1e4):
        m = run(dog_contact_stiffness_n_um=stiffness, dog_contact_restitution=0.0, **frictionless).metrics
        assert m["dog_bounce_count"] == 0.0 and m["dog_contact_count"] == 1.0  # critically damped: no bounce
        gaps.append((abs(m["engagement_time_s"] - rigid["engagement_time_s"]),
                     abs(m["dog_contact_impulse_n_s"] / rigid["dog_contact_impulse_n_s"] - 1.0),
                     abs(m["dog_speed_kick_rpm"] / rigid["dog_speed_kick_rpm"] - 1.0)))
    (time_1, impulse_1, kick_1), (time_2, impulse_2, kick_2) = gaps
    assert time_2 < 1e-8 and impulse_2 < 1e-6 and kick_2 < 5e-3
    assert time_1 / time_2 == pytest.approx(10.0, rel=0.05)  # 1/k
    assert impulse_1 / impulse_2 == pytest.approx(10.0, rel=0.05)
    assert kick_1 / kick_2 == pytest.approx(math.sqrt(10.0), rel=0.1)  # 1/sqrt(k)


def test_chamfer_friction_during_the_impact_lowers_the_kick_the_rigid_landing_neglects(run, reference):
    """The rigid landing is frictionless (it keeps the momentum along the flank); a stiff contact on a chamfer with
    friction passes the torque κ N = r b/a N, not λ N: its kick is lower by about κ/λ."""
    rigid = run(reference).metrics
    stiff = run(dog_contact_stiffness_n_um=1e4, dog_contact_restitution=0.0).metrics
    sync = reference.gear(3).synchroniser
    angle, mu = math.radians(sync.dog_chamfer_angle_deg), sync.dog_chamfer_friction
    share = (math.cos(angle) - mu * math.sin(angle)) / (math.sin(angle) + mu * math.cos(angle)) * math.tan(angle)
    assert mu > 0.0 and stiff["dog_speed_kick_rpm"] < rigid["dog_speed_kick_rpm"]
    # the kick of a plastic impact with effective inertia I + m λ κ (instead of I + m λ²)
    assert stiff["dog_speed_kick_rpm"] / rigid["dog_speed_kick_rpm"] == pytest.approx(share, rel=0.05)


def test_restitution_limits(run):
    """e = 1: no damping, e -> 0: critical damping (no bounce); more restitution, more bounces."""
    assert restitution_damping_ratio(1.0) == 0.0 and restitution_damping_ratio(0.0) == 1.0
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="restitution"):
            restitution_damping_ratio(bad)
    assert restitution_damping_ratio(1e-12) == pytest.approx(1.0, abs=0.02)
    e = 0.5  # the relation ζ(e) inverts e = exp(-ζ π / sqrt(1 - ζ²))
    zeta = restitution_damping_ratio(e)
    assert math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta)) == pytest.approx(e, rel=1e-14)
    bounces = [run(dog_contact_restitution=r).metrics["dog_bounce_count"] for r in (0.0, 0.5, 1.0)]
    assert bounces[0] == 0.0 and bounces[1] > 0.0 and bounces[2] > 0.0


@pytest.mark.parametrize("restitution", [1.0, 0.5])
def test_the_first_bounce_leaves_at_the_closed_form_speed(reference, restitution):
    """The separation is a located event where the penetration returns to zero; the tooth leaves at the rate of the
    forced oscillator's solution there: ``-v0`` exactly for e = 1 (the undamped motion about the static
    penetration is symmetric), and the closed form's (found on the exact solution) for e = 0.5. On frictionless
    chamfers: with friction the tip's sliding along the flank reverses in the rebound, and the friction with it (the
    closed form's constant κ holds only up to there; measured with μ = 0.1: -1.662 instead of -1.701 m/s at e = 1)."""
    with_friction = _engine_run(_compliant(reference, dog_contact_stiffness_n_um=1e3, dog_contact_restitution=1.0))[1]
    assert with_friction[hybrid.C_SLIDE_REVERSALS] > 0.0
    transmission = _compliant(reference, dog_contact_stiffness_n_um=1e3, dog_contact_restitution=restitution,
                              dog_chamfer_friction=0.0)
    P, C, times, states, phases = _engine_run(transmission)
    first = int(np.flatnonzero(phases == hybrid.DOG_INDEXING)[0])
    leave = first + int(np.argmin(phases[first:] == hybrid.DOG_INDEXING)) - 1  # the last row of the first contact
    assert phases[leave + 1] == hybrid.TO_DOG  # it bounced
    y = np.ascontiguousarray(states[leave])
    lever = P[hybrid.P_R_DOG] / P[hybrid.P_TAN_DOG]
    assert abs(hybrid._penetration(y, P, C)) < 1e-12 * 1e3  # within the event tolerance (1e-12 s) at ~1 m/s
    rate = y[hybrid.V] - lever * _flank_direction(y, P, C) * (y[hybrid.OMEGA] - SLEEVE)
    _, v0, mass, accel = _first_peak(P, C, states[first])
    if restitution == 1.0:
        assert rate == pytest.approx(-v0, rel=1e-6)
        return
    k, c = P[hybrid.P_DOG_STIFFNESS], P[hybrid.P_DOG_DAMPING]
    omega, zeta = math.sqrt(k / mass), c / (2.0 * math.sqrt(k * mass))
    root = complex(-zeta * omega, omega * math.sqrt(1.0 - zeta * zeta))
    static = mass * accel / k
    a = complex(-static / 2.0, (-static / 2.0 * root.real - v0 / 2.0) / root.imag)
    delta = lambda t: static + 2.0 * (a * np.exp(root * t)).real  # noqa: E731
    lo, hi = 0.5 * math.pi / root.imag, 1.5 * math.pi / root.imag  # δ > 0 at lo, < 0 at hi (a bounce)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if delta(mid) > 0.0 else (lo, mid)
    expected = 2.0 * (root * a * np.exp(root * lo)).real
    assert times[leave] - times[first] == pytest.approx(lo, rel=1e-6)
    assert rate == pytest.approx(expected, rel=1e-6)


# ----------------------------------------------------------------------------- the second bump


@pytest.mark.parametrize("stiffness, restitution", [(1e3, 1.0), (1e3, 0.5), (4e3, 0.5)])
def test_first_force_peak_follows_the_forced_linear_oscillator(reference, stiffness, restitution):
    """The largest dog force is the first landing's, the closed form of the spring-damper from the touch-down state
    (within 1e-3: the steps sample it at 1/100 of the contact period, 5e-4 at worst); for e = 1 it is
    ``m A + sqrt((m A)² + k m v0²)``, ~ v0 sqrt(k m_eff) when the approach dominates."""
    transmission = _compliant(reference, dog_contact_stiffness_n_um=stiffness, dog_contact_restitution=restitution)
    P, C, times, states, phases = _engine_run(transmission)
    first = int(np.flatnonzero(phases == hybrid.DOG_INDEXING)[0])
    contact = (phases == hybrid.DOG_INDEXING) & (np.arange(phases.size) >= first)
    end = first + int(np.argmin(contact[first:]))  # the first contact's rows (it bounces off or indexes on)
    forces = [hybrid.dog_contact_force(np.ascontiguousarray(y), P, C) for y in states[first:end]]
    peak, v0, mass, accel = _first_peak(P, C, states[first])
    assert v0 > 0.0
    assert max(forces) == pytest.approx(peak, rel=1e-3)
    if restitution == 1.0:
        k = P[hybrid.P_DOG_STIFFNESS]
        assert peak == pytest.approx(mass * accel + math.sqrt((mass * accel) ** 2 + k * mass * v0 * v0), rel=1e-6)
        assert peak == pytest.approx(v0 * math.sqrt(k * mass), rel=0.1)


def test_the_peak_grows_as_the_square_root_of_the_stiffness(run):
    low, high = (run(dog_contact_stiffness_n_um=k, dog_contact_restitution=1.0).metrics["dog_peak_contact_force_n"]
                 for k in (500.0, 2000.0))
    assert high / low == pytest.approx(2.0, rel=0.03)  # sqrt(4), less the static share m A


def test_an_adverse_alignment_gives_a_second_bump_and_a_gap_window_none(run, reference):
    rigid = run(reference).metrics
    adverse = run().metrics
    window = run(dog_alignment=0.1).metrics  # over the gap window (at 0.0 the slip carries the gap away)
    assert rigid["second_bump_ratio"] < 1.0  # the rigid contact carries at most the actuator force, less inertia
    assert adverse["second_bump_ratio"] > 2.0 and adverse["dog_contact_count"] >= 1.0
    assert adverse["dog_peak_contact_force_n"] == pytest.approx(
        adverse["second_bump_ratio"] * adverse["synchronising_force_n"], rel=1e-12)
    assert window["dog_contact_count"] == 0.0 and np.isnan(window["dog_peak_contact_force_n"])
    assert np.isnan(window["dog_speed_kick_rpm"])


# ----------------------------------------------------------------------------- energy, engines


@pytest.mark.parametrize("restitution, friction", [(0.5, None), (1.0, 0.0)])
def test_energy_balances_with_the_contact_dissipation(reference, restitution, friction):
    """From the first touch-down to the lock: ΔE_kin + ½ k δ² = ∫ F v + ∫ D slip - ∫ c δ'² - ∫ N d (λ - κ) slip
    (the damper and the chamfer friction), the integrals by the trapezoid rule on the steps (in contact at most
    1/100 of its period): within 2e-3 of the contact's dissipation, or of the kinetic energy when there is none."""
    fields = {"dog_contact_restitution": restitution}
    if friction is not None:
        fields["dog_chamfer_friction"] = friction
    P, C, times, states, phases = _engine_run(_compliant(reference, **fields))
    rows = np.flatnonzero((phases == hybrid.DOG_INDEXING) | (phases == hybrid.TO_DOG))
    first = int(np.flatnonzero(phases == hybrid.DOG_INDEXING)[0])
    rows = rows[rows >= first]
    lever, ratio, _ = _levers(P)
    k, c, m, inertia = P[hybrid.P_DOG_STIFFNESS], P[hybrid.P_DOG_DAMPING], P[hybrid.P_MASS], P[hybrid.P_INERTIA]
    t, x, v = times[rows], states[rows, hybrid.X], states[rows, hybrid.V]
    slip = states[rows, hybrid.OMEGA] - SLEEVE
    touching = phases[rows] == hybrid.DOG_INDEXING
    delta, rate, force, direction = (np.zeros(rows.size) for _ in range(4))
    for j, row in enumerate(rows):
        y = np.ascontiguousarray(states[row])
        direction[j] = _flank_direction(y, P, C)
        if touching[j]:
            delta[j] = hybrid._penetration(y, P, C)
            rate[j] = v[j] - lever * direction[j] * slip[j]
            force[j] = k * delta[j] + c * rate[j]
    supplied = np.trapezoid(P[hybrid.P_FORCE] * v + DRAG * slip, t)
    damper = np.trapezoid(np.where(touching, c * rate ** 2, 0.0), t)
    friction_loss = np.trapezoid(np.where(touching, force * direction * (lever - ratio) * slip, 0.0), t)
    kinetic = 0.5 * m * (v[-1] ** 2 - v[0] ** 2) + 0.5 * inertia * (slip[-1] ** 2 - slip[0] ** 2)
    stored = 0.5 * k * delta[-1] ** 2  # (0 when the lock came in flight)
    balance = kinetic + stored - (supplied - damper - friction_loss)
    dissipated = damper + friction_loss
    assert x[-1] > x[0] and phases[rows[-1] + 1] == hybrid.ENGAGEMENT  # up to the lock
    if restitution == 1.0 and friction == 0.0:
        assert damper == 0.0 and abs(friction_loss) < 1e-12
        assert abs(balance) < 2e-3 * 0.5 * m * v[0] ** 2
    else:
        assert dissipated > 0.0 and abs(balance) < 2e-3 * dissipated


#: An alignment past the apex (flank d = -1) onto which the gear, slower than the sleeve, lands turning away from the
#: gap: the tip slides back along the flank after the first bounce, sticks twice and slides forward once the contact
#: torque has turned the gear round (measured: 7 reversals, 2 sticks at the constant drag of _engine_run, e = 0.5).
BACK_SLIDE_ALIGNMENT = 0.65


def _sliding(P, C, states, rows):
    """(u [m/s], F_n [N], δ [m], δ' [m/s]) at ``rows`` of a run in contact: the tip's sliding velocity along the flank
    (model._slide_rate), the normal force N / a and the axial penetration and its rate."""
    u, normal, delta, rate = (np.zeros(rows.size) for _ in range(4))
    lever = P[hybrid.P_R_DOG] / P[hybrid.P_TAN_DOG]
    for j, row in enumerate(rows):
        y = np.ascontiguousarray(states[row])
        u[j] = hybrid._slide_rate(y, P, C)
        delta[j] = hybrid._penetration(y, P, C)
        rate[j] = y[hybrid.V] - lever * C[hybrid.C_DIRECTION] * (y[hybrid.OMEGA] - SLEEVE)
        normal[j] = hybrid.dog_contact_force(y, P, C) / P[hybrid.P_A_DOG]
    return u, normal, delta, rate


def test_the_chamfer_friction_follows_the_sliding_direction_and_energy_balances(reference):
    """The tip's sliding velocity along the flank u changes sign inside the contacts (a gear landing turned away from
    the gap, the rebound): the friction dissipates ``μ F_n |u|`` in every direction, 0 while stuck. From the first
    touch-down to the lock ``ΔE_kin + (sin ζ/a) ½ k δ² = ∫ F v + ∫ D slip - (sin ζ/a) ∫ c δ'² - ∫ μ F_n |u|`` (the
    normal law's spring and damper: F_n = N/a on the normal penetration δ sin ζ), within 2e-3 of the dissipation; the
    fixed direction's friction term ``∫ μ F_n u`` misses it by more than 10 times that."""
    P, C, times, states, phases = _engine_run(_compliant(reference), dog_alignment=BACK_SLIDE_ALIGNMENT)
    assert C[hybrid.C_SLIDE_REVERSALS] >= 2.0 and C[hybrid.C_STICKS] >= 1.0
    rows = np.flatnonzero((phases == hybrid.DOG_INDEXING) | (phases == hybrid.TO_DOG))
    rows = rows[rows >= int(np.flatnonzero(phases == hybrid.DOG_INDEXING)[0])]
    touching = phases[rows] == hybrid.DOG_INDEXING
    u, normal, delta, rate = _sliding(P, C, states, rows)
    u, normal, delta, rate = (np.where(touching, q, 0.0) for q in (u, normal, delta, rate))
    assert u.min() < -0.05 and u.max() > 0.05  # both ways, at speeds far above the event location
    sin, cos = hybrid._dog_sin_cos(P)
    share = sin / P[hybrid.P_A_DOG]
    mu = (P[hybrid.P_A_DOG] - sin) / cos
    k, c, m, inertia = P[hybrid.P_DOG_STIFFNESS], P[hybrid.P_DOG_DAMPING], P[hybrid.P_MASS], P[hybrid.P_INERTIA]
    t, v, slip = times[rows], states[rows, hybrid.V], states[rows, hybrid.OMEGA] - SLEEVE
    supplied = np.trapezoid(P[hybrid.P_FORCE] * v + DRAG * slip, t)
    damper = share * np.trapezoid(c * rate ** 2, t)
    friction = np.trapezoid(mu * normal * np.abs(u), t)
    fixed = np.trapezoid(mu * normal * u, t)
    kinetic = 0.5 * m * (v[-1] ** 2 - v[0] ** 2) + 0.5 * inertia * (slip[-1] ** 2 - slip[0] ** 2)
    balance = kinetic + share * 0.5 * k * delta[-1] ** 2 - (supplied - damper - friction)
    assert phases[rows[-1] + 1] == hybrid.ENGAGEMENT and friction > 0.0
    assert abs(balance) < 2e-3 * (damper + friction)
    assert abs(fixed - friction) > 10 * 2e-3 * (damper + friction)


def test_the_tip_sticks_while_the_friction_holds_it(reference):
    """While stuck (u held at zero, its start and end located events) the tangential force the motion needs,
    ``A / K`` (model._stick_terms), is within ``μ F_n``; the stick ends where it reaches ``μ F_n`` (1e-6 of it, the
    event's location), and the sleeve and the gear still move along the flank's normal (the spring's oscillation)."""
    P, C, times, states, phases = _engine_run(_compliant(reference), dog_alignment=BACK_SLIDE_ALIGNMENT)
    rows = np.flatnonzero(phases == hybrid.DOG_INDEXING)
    u, normal, _, rate = _sliding(P, C, states, rows)
    stuck = np.abs(u) < 1e-12
    assert stuck.sum() >= 10 and np.abs(rate[stuck]).max() > 1e-3
    margins = []
    for j in np.flatnonzero(stuck):
        y = np.ascontiguousarray(states[rows[j]])
        free, per_force, mu, force, _, _ = hybrid._stick_terms(times[rows[j]], y, P, C, DRAG)
        margins.append(abs(free / per_force) / (mu * force))
    margins = np.array(margins)
    assert margins.max() <= 1.0 + 1e-6
    ends = np.flatnonzero(stuck[:-1] & ~stuck[1:])  # the last stuck row of each stick (its end event's state)
    assert ends.size == C[hybrid.C_STICKS] and np.all(margins[np.searchsorted(np.flatnonzero(stuck), ends)] > 1 - 1e-6)


def test_the_engines_agree_where_the_tip_slides_back_and_sticks(reference):
    """Reversals and sticks counted alike, the engagement within 1e-6 s, the impulse and the kick within 1e-5, the
    peak force (sampled at each engine's steps) within 1e-3."""
    runs = [_engine_run(_compliant(reference), dog_alignment=BACK_SLIDE_ALIGNMENT, engine=engine)[1]
            for engine in ("compiled", "reference")]
    fast, slow = runs
    for slot in (hybrid.C_SLIDE_REVERSALS, hybrid.C_STICKS, hybrid.C_DOG_LANDINGS, hybrid.C_DOG_BOUNCES):
        assert fast[slot] == slow[slot] > 0.0
    assert fast[hybrid.C_END_TIME] == pytest.approx(slow[hybrid.C_END_TIME], abs=1e-6)
    for slot in (hybrid.C_DOG_IMPULSE, hybrid.C_DOG_KICK):
        assert fast[slot] == pytest.approx(slow[slot], rel=1e-5)
    assert fast[hybrid.C_DOG_PEAK_FORCE] == pytest.approx(slow[hybrid.C_DOG_PEAK_FORCE], rel=1e-3)


def test_compiled_and_reference_engines_agree(run):
    """Event times within 1e-6 s, metrics within 1e-5; the force peak, sampled at each engine's steps (at most 1/100
    of the contact period), within 1e-3."""
    for alignment in (0.3, 0.45):
        fast = run(dog_alignment=alignment)
        slow = run(dog_alignment=alignment, engine="reference")
        assert fast.outcome == slow.outcome == "engaged"
        assert [e["name"] for e in fast.events] == [e["name"] for e in slow.events]
        for a, b in zip(fast.events, slow.events):
            assert a["time_s"] == pytest.approx(b["time_s"], abs=1e-6)
        for name in ("engagement_time_s", "dog_contact_impulse_n_s", "dog_speed_kick_rpm", "slip_at_lock_rpm",
                     "dog_lock_impact_energy_j"):
            assert fast.metrics[name] == pytest.approx(slow.metrics[name], rel=1e-5), name
        for name in ("dog_contact_count", "dog_bounce_count"):
            assert fast.metrics[name] == slow.metrics[name] > 0.0
        assert fast.metrics["dog_peak_contact_force_n"] == pytest.approx(slow.metrics["dog_peak_contact_force_n"],
                                                                        rel=1e-3)


#: A long slide along the flank at a high stiffness: critically damped (no bounce), a weak actuator (120 N) and an
#: alignment far from the apex. With the step capped at 1/100 of the contact period for the whole of VI, it ran
#: out of MAX_STEPS (did_not_finish, VI ~36 ms at 0.14 µs steps).
LONG_SLIDE = {"dog_contact_stiffness_n_um": 1e5, "dog_contact_restitution": 0.0}
LONG_SLIDE_FORCE = 120.0  # [N]
LONG_SLIDE_ALIGNMENT = 0.8


def test_a_long_slide_at_high_stiffness_engages_the_step_capped_only_while_the_impact_is_resolved(reference):
    """The step cap holds from the touch-down until the contact has settled (model._settle_time), then the step
    controller takes over: at 1e5 N/µm the settled contact steps at h ω ≈ 3 (Dormand–Prince's stability limit, measured
    median 3.2), 50 times the cap. At the settling, located in both engines, the penetration's rate is within the
    stated fraction (1e-3) of ω times the largest compression; the engines agree (event times 1e-6 s, metrics 1e-5)."""
    transmission = _compliant(reference, **LONG_SLIDE)
    runs = [simulate_shift(transmission, "4-3", 40.0, dog_alignment=LONG_SLIDE_ALIGNMENT, engine=engine, record=False,
                           sleeve_force_n=LONG_SLIDE_FORCE) for engine in ("compiled", "reference")]
    fast, slow = runs
    assert fast.outcome == slow.outcome == "engaged"
    assert fast.metrics["duration_VI_s"] > compiled.MAX_STEPS * shift_parameters(
        transmission, 3, SLEEVE, sleeve_force_n=LONG_SLIDE_FORCE)[hybrid.P_DOG_MAX_STEP]  # beyond the capped budget
    for a, b in zip(fast.events, slow.events):
        assert a["time_s"] == pytest.approx(b["time_s"], abs=1e-6)
    for name in ("engagement_time_s", "dog_contact_impulse_n_s", "dog_speed_kick_rpm", "slip_at_lock_rpm"):
        assert fast.metrics[name] == pytest.approx(slow.metrics[name], rel=1e-5), name
    assert fast.metrics["dog_peak_contact_force_n"] == pytest.approx(slow.metrics["dog_peak_contact_force_n"], rel=1e-3)

    P, C, times, states, phases = _engine_run(transmission, LONG_SLIDE_ALIGNMENT, LONG_SLIDE_FORCE)
    lever, _, mass = _levers(P)
    omega = math.sqrt(P[hybrid.P_DOG_STIFFNESS] / mass)
    contact = np.flatnonzero(phases == hybrid.DOG_INDEXING)
    steps = np.diff(times[contact])
    cap = P[hybrid.P_DOG_MAX_STEP]
    penetration = np.array([hybrid._penetration(np.ascontiguousarray(states[i]), P, C) for i in contact])
    deepest = int(np.argmax(penetration))
    rates = np.array([states[i, hybrid.V] - lever * _flank_direction(states[i], P, C) * (states[i, hybrid.OMEGA] - SLEEVE)
                      for i in contact])
    # the located settling: the time of the largest compression plus SETTLE_DECAY_TIMES decay times 2 m_eff / c, m_eff
    # that of the sliding direction there (the gear lands turning away from the gap: the tip slides back at first)
    sliding = C.copy()
    sliding[hybrid.C_SLIDE] = np.sign(hybrid._slide_rate(np.ascontiguousarray(states[contact[deepest]]), P, C))
    assert sliding[hybrid.C_SLIDE] == -1.0 and C[hybrid.C_SLIDE_REVERSALS] > 0.0
    mass = 1.0 / hybrid._dog_inverse_mass(P, sliding)
    settle = times[contact[deepest]] + hybrid.SETTLE_DECAY_TIMES * 2.0 * mass / P[hybrid.P_DOG_DAMPING]
    at = int(np.argmin(np.abs(times[contact] - settle)))
    assert times[contact[at]] == pytest.approx(settle, abs=1e-9)
    assert np.all(steps[:at] <= cap * (1.0 + 1e-9))  # capped from the touch-down to the settling
    assert np.median(steps[at:]) * omega > 2.0  # then the step controller's (cap: h ω = 2π/100)
    assert abs(rates[at]) < hybrid.SETTLED_FRACTION * omega * penetration[deepest]


def test_the_default_contact_is_rigid_and_sets_no_contact_slots(reference):
    P = shift_parameters(reference, 3, SLEEVE)
    assert reference.gear(3).synchroniser.dog_contact == "rigid"
    assert P[hybrid.P_DOG_STIFFNESS] == P[hybrid.P_DOG_DAMPING] == P[hybrid.P_DOG_MAX_STEP] == 0.0


def test_the_sweeps_parameter_rows_carry_the_compliant_contact(reference):
    """The batch's rows (sweeps, sizing) equal shift_parameters' for a compliant contact, fields varied per sample."""
    from dctsync.sweep import batch

    transmission = _compliant(reference)
    values = {"dog_chamfer_angle_deg": [55.0, 61.5], "dog_teeth": [30.0, 40.0], "dog_chamfer_friction": [0.05, 0.12],
              "dog_contact_height_mm": [1.5, 3.0], "dog_contact_restitution": [0.2, 0.9], "dog_pitch_diameter_mm": [110.0, 125.0]}
    overrides = {("synchroniser", name): np.array(v) for name, v in values.items()}
    overrides[("actuator", "sleeve_mass_kg")] = np.array([0.3, 0.6])
    P = batch.parameter_matrix(transmission, 3, SLEEVE, np.array([380.0, 420.0]), np.array([0.1, 0.9]), 0.5, overrides)
    for i in range(2):
        updates = {f"{SYNC}.{name}": v[i] for name, v in values.items()}
        updates["actuator.sleeve_mass_kg"] = overrides[("actuator", "sleeve_mass_kg")][i]
        expected = shift_parameters(transmission.with_values(updates), 3, SLEEVE, sleeve_force_n=[380.0, 420.0][i],
                                    dog_alignment=[0.1, 0.9][i])
        assert expected[hybrid.P_DOG_STIFFNESS] > 0.0
        assert np.array_equal(P[i], expected)


def test_the_trace_and_the_plot_show_the_second_bump(reference, tmp_path):
    """The trace's contact force (the plot's) peaks at the metric; the figure is written."""
    from dctsync.plots.engagement import engagement_figure

    result = simulate_shift(_compliant(reference), "4-3", 40.0, dog_alignment=0.4)
    trace = result.trace
    indexing = trace["phase"] == "VI"
    assert trace.loc[indexing, "sleeve_contact_force_n"].max() == pytest.approx(
        result.metrics["dog_peak_contact_force_n"], rel=1e-9)
    assert result.metrics["dog_peak_contact_force_n"] > 10.0 * trace["actuator_force_n"].max()
    figure = engagement_figure(result)
    figure.savefig(tmp_path / "shift.png")
    assert (tmp_path / "shift.png").stat().st_size > 0


def test_the_trace_follows_the_sliding_direction(reference):
    """The trace's contact force and index torque in VI are those of the tip's sliding at the row: where it slides
    back (u < 0) ``F_n (sin ζ - μ cos ζ)`` and ``r F_n (cos ζ + μ sin ζ)``, forward ``N`` and ``κ N`` (1e-6 of the
    peak; the force is the sleeve's own balance, the model's rhs at the row)."""
    result = simulate_shift(_compliant(reference), "4-3", 40.0, dog_alignment=BACK_SLIDE_ALIGNMENT)
    trace = result.trace
    P = shift_parameters(_compliant(reference), 3, SLEEVE, dog_alignment=BACK_SLIDE_ALIGNMENT)
    sin, cos = hybrid._dog_sin_cos(P)
    a, b, r = P[hybrid.P_A_DOG], P[hybrid.P_B_DOG], P[hybrid.P_R_DOG]
    mu = (a - sin) / cos
    rows = np.flatnonzero(trace["phase"].to_numpy() == "VI")
    speed = trace["target_speed_rpm"].to_numpy()[rows] * RPM - SLEEVE
    velocity = trace["sleeve_velocity_m_s"].to_numpy()[rows]
    u = velocity * cos + r * -1.0 * speed * sin  # the flank past the apex: d = -1
    force = trace["sleeve_contact_force_n"].to_numpy()[rows]
    torque = trace["index_torque_nm"].to_numpy()[rows]
    back, forward = u < -1e-6, u > 1e-6
    assert back.sum() > 10 and forward.sum() > 10
    scale = np.abs(force).max()
    normal_back = force[back] / (sin - mu * cos)
    assert np.abs(torque[back] - r * (cos + mu * sin) * normal_back).max() < 1e-6 * scale * r
    assert np.abs(torque[forward] - r * b / a * force[forward]).max() < 1e-6 * scale * r
