"""The hybrid model of one synchroniser engagement: phases, right-hand sides, guards, transitions.

Both integrators (:mod:`dctsync.engine.reference` on ``scipy.integrate.solve_ivp`` and
:mod:`dctsync.engine.compiled` in numba) integrate *these* functions, so they share one model.

One room, on purpose (about 880 lines, some 180 of them this specification): the right-hand sides, guards and
transitions are numba functions that call each other at every step of the compiled engine (:func:`rhs` reads the
force law, :func:`drag_torque` and the cone and index torques; :func:`transition` lands on the dog teeth and locks).
Split into modules, those calls would cross modules in the inner loop, where ``cache=True`` does not see an edit of
a callee; the actuator's force law and the dog contact are sections here, not rooms.
A phase is integrated with every discontinuous choice (friction direction, chamfer flank) fixed
at its entry; it ends when one of its guards crosses zero upward, located by root-finding; the
next phase is decided by :func:`transition` from the state at the guard. There is no ``sign(slip)``
inside a right-hand side, so nothing can chatter (spec §7).

State ``y``: sleeve position x [m], sleeve velocity v [m/s], target idler speed omega [rad/s],
angle of the idler relative to the sleeve theta [rad], and three integrals over speed matching
(phase III): cone friction work [J], ``∫ drag dt`` [N m s] and the work of the drag in the
sleeve's frame ``∫ slip * drag dt`` [J].

Phases (``slip = omega - sleeve speed``):

I. Free travel. Entry: start. The sleeve accelerates under force F against damping; the target
   side feels every drag, its own unloaded cone film included. Exit: x reaches the cone station.
II. Ring rotation. Entry: the sleeve presses the ring onto the cone. The ring, carried by the
   cone, turns with the gear through its play while the sleeve covers the pre-synchronisation
   travel to the ring chamfers; a ring of negligible inertia transmits no torque, so only drag
   acts on the gear. Exit: the ring has turned by its play (either way), or the sleeve reaches
   the chamfers first (the loaded cone then snaps the ring to its blocking position).
III. Speed matching. Entry: the ring blocks and stops the sleeve (plastic contact); refused as
   ``no_blocking`` when T_I > T_C (eq 16), and ended as ``no_synchronisation`` (reason 9) at once when
   the drag outweighs the cone there or at a speed short of synchronism (:func:`_stall_speed`), where
   the drag is a function of the speed alone (not with an open-clutch film that fills and drains: the
   time limit decides then). The cone slips with T_C in the direction fixed at entry (toward
   synchronism; on exact synchronism, the way the drag will pull). Exit: slip reaches zero. There the
   cone sticks and the ring and gear turn together under T_I plus the drag (eq 17): unblocking
   when ``T_I + T_D > 0`` (drag signed toward unblocking), else ``block_out``. With a compliant ring contact the
   sleeve arrives without a velocity jump: a spring-damper on the chamfers presses the cone with its force
   (:func:`ring_contact_force`) until it has settled, then the rigid III above takes over (guard 3: the largest
   compression, the settling, or the separation -> II again, the ring blocked, a bounce).
IV. Ring unblocking. The sleeve slides over the ring chamfers: its travel and the gear's rotation
   relative to it are one degree of freedom (``x = x_cone + r q / tan zeta``). Exit: the ring is
   back at neutral (q = play) -> V; or the relative motion reverses (the drag has grown above the
   index torque) -> ``block_out``.
V. Free travel to the dog teeth: the cone is unloaded (its film drags again) and drag can pull
   the gear out of synchronism. Exit: x reaches the dog-tooth station. There a slip above the
   clash threshold is a ``clash``; the sleeve then flies on over the chamfer zone until its tip
   reaches the flank under it: over the gap window it locks (a slip above the clash threshold
   there is a ``clash``: the teeth meet for the first time), otherwise it lands on the chamfer flank
   (a slip above the threshold is a ``clash``; else -> VI), with a plastic impact that makes the
   velocities obey the flank constraint.
VI. Dog-chamfer indexing: as IV with the dog chamfer, the flank (direction) fixed at entry.
   Exit: the teeth line up with the gaps -> VII (the slip there is the chamfer's own indexing
   motion: an impact whose energy is reported, not a clash); or the gear pushes the sleeve back
   over the chamfer apex -> V again, to land on the neighbouring flank (more than three times is a
   ``clash``).
VII. Engagement travel (reported as part of phase VI): the teeth overlap, the gear is locked to
   the sleeve; the sleeve travels to full engagement -> ``engaged``.

Every phase also ends at the time limit -> ``timeout`` (reason 8), or ``no_synchronisation`` (reason 9)
when the drag has stalled speed matching. A non-finite parameter, torque or state, a vanishing step or
an exhausted step budget ends the run as ``did_not_finish``, never as a timeout.

0. Before the shift (run only when the open clutch's flow changes before it, ``P[P_START_TIME] < 0``): the
   sleeve waits in neutral and the target side free-wheels, every drag on it, while the open clutch's
   film fills or drains. Exit: t reaches 0 -> I.

The open clutch's film (state ``FILM``, r_f^2 of each gap) is integrated in every phase where the drag
table holds a ``corrected`` clutch whose film fills and drains (:func:`dctsync.reflection.film_rate`); its
supply follows the schedule of ``P`` (:func:`pack_flow`).

A phase may start with a guard already past zero (the tooth tip pushed back onto a chamfer apex
sits on the flank surface within the drift of the integrated constraint). :func:`transition`
settles this at the entry, at the same instant (:func:`_guard_at_entry`): a guard that holds there
fires now; one on its boundary and moving back is armed just inside it. The integrators therefore
only ever see guards that start at or below zero.
"""

from __future__ import annotations


import numba
import numpy as np

from dctsync import cone_friction as law
from dctsync.reflection import film_rate, film_term_row, full_film, net_drag, steady_film

# Phases (index 7 is the engagement travel, reported under VI; 0 the wait before the shift, run only when the
# open clutch's flow changes before it).
NEUTRAL, FREE_TRAVEL, RING_ROTATION, SPEED_MATCHING, UNBLOCKING, TO_DOG, DOG_INDEXING, ENGAGEMENT = 0, 1, 2, 3, 4, 5, 6, 7
PHASE_LABELS = {0: "0", 1: "I", 2: "II", 3: "III", 4: "IV", 5: "V", 6: "VI", 7: "VI"}
PHASE_NAMES = {0: "before the shift", 1: "free travel", 2: "ring rotation", 3: "speed matching", 4: "ring unblocking",
               5: "travel to dog teeth", 6: "dog-tooth indexing", 7: "engagement travel"}

# Outcomes (negative return values of transition()).
ENGAGED, BLOCK_OUT, NO_BLOCKING, CLASH, TIMEOUT, DID_NOT_FINISH, NO_SYNCHRONISATION = 1, 2, 3, 4, 5, 6, 7
OUTCOMES = {ENGAGED: "engaged", BLOCK_OUT: "block_out", NO_BLOCKING: "no_blocking", CLASH: "clash", TIMEOUT: "timeout",
            DID_NOT_FINISH: "did_not_finish", NO_SYNCHRONISATION: "no_synchronisation"}
REASONS = {
    0: "",
    1: "the sleeve reached full engagement",
    2: "at synchronism the drag defeats the index torque: the ring cannot unblock",
    3: "at synchronism the drag exceeds the static cone torque: the gear cannot be held synchronous",
    4: "during unblocking the drag grew above the index torque and reversed the ring",
    5: "the index torque exceeds the cone torque (eq 16 fails): the sleeve passes an unsynchronised ring",
    6: "the slip at dog-tooth contact exceeds the clash threshold",
    7: "the teeth ratcheted over the dog-chamfer apexes",
    8: "not engaged within the time limit",
    9: "the drag outweighs the cone torque: the speeds cannot match",
    10: "the integration could not continue: a non-finite parameter, torque or state, or a vanishing step",
    11: "the teeth met in the gap window, without chamfer indexing, with a slip above the clash threshold",
    12: "the slip when the sleeve tooth lands on a dog chamfer exceeds the clash threshold",
    13: "the phase transitions at one instant did not settle",
    14: "the step budget ran out before the time limit",
}
#: The reason of ``no_synchronisation``: speed matching stalled, found at III's entry (the drag outweighs the cone
#: torque there or short of synchronism) or at the time limit (the net torque toward synchronism below
#: STALL_FRACTION of the cone's); ``timeout`` is the time limit reached otherwise (reason 8).
STALL_REASON = 9

N_STATE = 8
X, V, OMEGA, THETA, WORK, DRAG_INT, SLIP_DRAG_INT, FILM = range(N_STATE)

# Parameter vector P. The force and the torques it sets (cone, static cone, ring and dog index) are
# those of the settled actuator force sleeve_force_n; at time t each is multiplied by the force
# fraction of the actuator's force law (:func:`force_fraction`), which the slots from P_PROFILE hold.
(P_FORCE, P_MASS, P_DAMPING, P_INERTIA, P_SLEEVE_SPEED, P_CONE, P_CONE_STATIC, P_INDEX, P_X_CONE,
 P_PLAY, P_R_RING, P_TAN_RING, P_A_RING, P_B_RING, P_X_DOG, P_R_DOG, P_TAN_DOG, P_A_DOG, P_B_DOG,
 P_DOG_INDEX, P_PITCH, P_WINDOW_HALF, P_ALIGNMENT, P_CLASH_SLIP, P_ENGAGE_TRAVEL, P_TIME_LIMIT,
 P_CONSTANT_FLAG, P_CONSTANT_DRAG, P_X_CHAMFER, P_PROFILE, P_DEAD_TIME, P_RISE_TIME, P_TIME_CONSTANT,
 P_TABLE_POINTS) = range(34)
#: Force table: P[P_TABLE_TIMES + k] time [s], P[P_TABLE_FRACTIONS + k] fraction of the force, k < P_TABLE_POINTS.
MAX_TABLE_POINTS = 16
P_TABLE_TIMES = 34
P_TABLE_FRACTIONS = P_TABLE_TIMES + MAX_TABLE_POINTS
# The open clutch's supply and film (docs/engine.md, "The open clutch's film"): the run's start time [s] (< 0 when
# the supply changes before the shift: phase 0 runs from there), the film state r_f^2 at the start [m^2] (-1: the
# steady film at the start speed), and a schedule of changes of the pack's flow: from P[P_FLOW_TIMES + k] [s] the
# pack gets P[P_FLOW_RATES + k] [m^3/s], k < P_FLOW_POINTS, the times increasing; before the first change it gets
# the flow the drag table was built with.
P_START_TIME = P_TABLE_FRACTIONS + MAX_TABLE_POINTS
P_INITIAL_FILM = P_START_TIME + 1
P_FLOW_POINTS = P_START_TIME + 2
MAX_FLOW_POINTS = 8
P_FLOW_TIMES = P_START_TIME + 3
P_FLOW_RATES = P_FLOW_TIMES + MAX_FLOW_POINTS
# The cone friction law (dctsync.cone_friction: its layout, from this slot): the cone torques P_CONE and
# P_CONE_STATIC are those of cone_friction and cone_static_friction; the law scales them by the mu of the moment.
P_MU_FIRST = P_FLOW_RATES + MAX_FLOW_POINTS
# The compliant dog-tooth contact (docs/engine.md, "Compliant dog-tooth contact"): its axial stiffness [N/m] (0: the
# rigid, plastic contact), its damping coefficient [N s/m] and the largest integrator step while a tooth is in
# contact [s] (a fraction of the contact's period, so that the steps resolve the force peak).
P_DOG_STIFFNESS = P_MU_FIRST + law.N_SLOTS
P_DOG_DAMPING = P_DOG_STIFFNESS + 1
P_DOG_MAX_STEP = P_DOG_STIFFNESS + 2
# The compliant ring-chamfer contact (docs/engine.md, "Compliant ring-chamfer contact"), the same three: the sleeve's
# arrival on the blocked ring's chamfers at III's entry (0: the rigid, plastic stop).
P_RING_STIFFNESS = P_DOG_STIFFNESS + 3
P_RING_DAMPING = P_DOG_STIFFNESS + 4
P_RING_MAX_STEP = P_DOG_STIFFNESS + 5
N_PARAMS = P_DOG_STIFFNESS + 6
#: Codes of the force laws in P[P_PROFILE] (the order of dctsync.sections.FORCE_PROFILES).
CONSTANT_FORCE, RAMP_FORCE, FIRST_ORDER_FORCE, TABLE_FORCE = 0, 1, 2, 3

# Context vector C (written by transitions).
(C_THETA_ENTRY, C_DIRECTION, C_Q_TARGET, C_Q_MIN, C_X_END, C_THETA_CONTACT, C_CONTACTS, C_SLIP_LOCK,
 C_PEAK_DRAG, C_MAX_SLIP_AFTER, C_SLIP_MATCH_START, C_SLIP_DOG, C_REASON, C_END_TIME,
 C_DOG_CONTACT_SEEN, C_CONE_DIRECTION) = range(16)
C_RING_BLOCKED = 16  # phase II: the ring has reached its blocking position (slot 16 + 0 is free)
C_ENTRY_TIME = 16  # C[16 + phase] = entry time of that phase (phases 1..7), -1 if never entered
C_LANDING_ENERGY = 28  # largest kinetic energy lost in one landing of a sleeve tooth on a dog chamfer [J]
C_LOCK_ENERGY = 29  # kinetic energy of the slip lost when the teeth lock [J]
C_RING_IMPACT_ENERGY = 30  # kinetic energy of the sleeve stopped by the ring chamfers, ½ m v² [J]
C_DOG_IMPULSE = 31  # axial impulse of the dog teeth on the sleeve: landings plus chamfer contact [N s]
C_DOG_PEAK_FORCE = 32  # largest axial contact force of the dog chamfers on the sleeve in VI [N]
C_PEAK_POWER = 33  # largest cone friction power in III, T_C |slip| at the force of the instant [W]
# The largest |drag| over the stall scan's samples at III's entry, the entry and synchronism included (the
# samples of _peak_drag from the entry to the sleeve speed; NaN with the clutch's film in time); and the
# cone torque it was sampled at [N m]
C_SCAN_PEAK = 34
C_SCAN_CONE = 35
C_FILM_ROW = 36  # row of the drag table whose clutch film the state integrates (reflection.film_term_row), or -1
C_SHIFT_START_SPEED = 37  # target speed when the sleeve starts, t = 0 (after phase 0, if any) [rad/s]
C_MATCH_START_SPEED = 38  # target speed at III's entry, the start of its peak-drag samples [rad/s]
# The dog-chamfer landings (docs/engine.md, "Compliant dog-tooth contact"): landings of a sleeve tooth on a flank,
# the bounces off it (compliant contact only), the gear speed kick of the largest magnitude over one landing's
# impact [rad/s] (rigid: the plastic impact's jump; compliant: the change from touch-down to the largest
# compression), the gear speed at the touch-down, 1 while a compliant contact is still compressing, and 1 while
# the tooth flies after a bounce (its next landing or lock is not a first meeting of the teeth). 1 while a compliant
# contact's impact is being resolved (from the touch-down until it has settled: the integrators' steps are capped
# then), and the time it settles [s] (:func:`_settle_time`; set at the largest compression).
C_DOG_LANDINGS = 39
C_DOG_BOUNCES = 40
C_DOG_KICK = 41
C_KICK_START_SPEED = 42
C_COMPRESSING = 43
C_IN_BOUNCE = 44
C_RESOLVING = 45
C_SETTLE_TIME = 46
# The largest step while a compliant contact's impact is resolved [s] (the dog's or the ring's P_*_MAX_STEP); 1 while
# the compliant ring contact acts in III (until it has settled or the speeds match); its largest axial force [N],
# the sleeve's bounces off the ring's chamfers and its landings on them. (The rigid III's force is the actuator's.)
C_STEP_CAP = 47
C_RING_CONTACT = 48
C_RING_PEAK_FORCE = 49
C_RING_BOUNCES = 50
C_RING_LANDINGS = 51
# The compliant dog contact's sliding (docs/engine.md, "Compliant dog-tooth contact"): +1 while the tooth tip slides
# along the flank as in the rigid VI (the chamfer friction of P_A_DOG, P_B_DOG), -1 while it slides back (the friction
# reversed), 0 while the friction holds it (stuck); set at each landing and changed where the sliding velocity passes
# zero or the stick ends (guard 4). The reversals and the sticks counted, and the drag at the stick's start [N m]
# (guard 4 of a stuck tip reads it: the guards see no drag; the gear's speed is held while it sticks).
C_SLIDE = 52
C_SLIDE_REVERSALS = 53
C_STICKS = 54
C_STICK_DRAG = 55
C_GUARD_OFFSET = 56  # C[56 + guard]: a guard armed on its boundary at the phase's entry is measured from there
N_CONTEXT = 61

MAX_APEX_CROSSINGS = 3
#: At the time limit in speed matching, a net torque toward synchronism below this fraction of the
#: cone torque means the drag has stalled the gear (reason 9) rather than merely slowed it.
STALL_FRACTION = 0.01
N_GUARDS = 5
#: A guard within this time of its boundary at a phase's entry, at its entry rate, is on the boundary
#: [s]: far above the event location (1e-12 s) and the drift of the integrated chamfer constraints
#: (~1e-12 m at ~0.01 m/s), far below any time scale of the engagement (microseconds).
ENTRY_RESOLUTION = 1e-9
#: An armed guard starts this far (as time at its entry rate) inside its boundary [s], so that no
#: integrator can report a root at the entry instant itself; below the event location tolerance.
ENTRY_MARGIN = 1e-13
#: Forward time step of the rate probe of the guards at a phase's entry [s].
ENTRY_PROBE = 1e-10
#: Events taken at one instant before the transitions must have settled.
MAX_ENTRY_EVENTS = 16


@numba.njit(cache=True, inline="always")
def force_fraction(t, P):
    """Actuator force at time ``t`` as a fraction of the settled force ``P[P_FORCE]`` [-].

    constant: 1 from the start (the paper's §2.3); ramp: 0 until the dead time ``t_d``, then linear
    to 1 over the rise time (a step at ``t_d`` when it is 0); first_order: ``1 - exp(-(t - t_d)/tau)``
    after ``t_d``, which tends to 1 and never reaches it; table: linear between the points, the first
    and the last value held outside them. Exactly 1.0 for the constant law, so that its results are
    bit-identical to an engine without force laws.
    """
    profile = P[P_PROFILE]
    if profile == CONSTANT_FORCE:
        return 1.0
    if profile == TABLE_FORCE:
        n = int(P[P_TABLE_POINTS])
        if t <= P[P_TABLE_TIMES]:
            return P[P_TABLE_FRACTIONS]
        for k in range(1, n):
            t_k = P[P_TABLE_TIMES + k]
            if t <= t_k:
                t_j = P[P_TABLE_TIMES + k - 1]
                f_j = P[P_TABLE_FRACTIONS + k - 1]
                return f_j + (P[P_TABLE_FRACTIONS + k] - f_j) * (t - t_j) / (t_k - t_j)
        return P[P_TABLE_FRACTIONS + n - 1]
    since = t - P[P_DEAD_TIME]
    if since <= 0.0:
        return 0.0
    if profile == RAMP_FORCE:
        return 1.0 if since >= P[P_RISE_TIME] else since / P[P_RISE_TIME]
    return -np.expm1(-since / P[P_TIME_CONSTANT])


@numba.njit(cache=True)
def force_fraction_integral(t, P):
    """``∫_0^t force_fraction dt`` [s]: the actuator's impulse up to ``t`` over the settled force."""
    profile = P[P_PROFILE]
    if profile == CONSTANT_FORCE:
        return t
    if profile == TABLE_FORCE:
        n = int(P[P_TABLE_POINTS])
        total = P[P_TABLE_FRACTIONS] * min(t, P[P_TABLE_TIMES])
        for k in range(1, n):
            t_j, t_k = P[P_TABLE_TIMES + k - 1], P[P_TABLE_TIMES + k]
            if t <= t_j:
                return total
            f_j = P[P_TABLE_FRACTIONS + k - 1]
            end = min(t, t_k)
            slope = (P[P_TABLE_FRACTIONS + k] - f_j) / (t_k - t_j)
            total += (end - t_j) * (f_j + 0.5 * slope * (end - t_j))
        return total + P[P_TABLE_FRACTIONS + n - 1] * max(t - P[P_TABLE_TIMES + n - 1], 0.0)
    since = t - P[P_DEAD_TIME]
    if since <= 0.0:
        return 0.0
    if profile == RAMP_FORCE:
        rise = P[P_RISE_TIME]
        return since - 0.5 * rise if since >= rise else 0.5 * since * since / rise
    tau = P[P_TIME_CONSTANT]
    return since + tau * np.expm1(-since / tau)


@numba.njit(cache=True)
def largest_force_fraction_ahead(t, P):
    """The largest force fraction the actuator reaches from ``t`` on [-] (1 for the monotone laws)."""
    if P[P_PROFILE] != TABLE_FORCE:
        return 1.0
    largest = force_fraction(t, P)
    for k in range(int(P[P_TABLE_POINTS])):
        if P[P_TABLE_TIMES + k] > t:
            largest = max(largest, P[P_TABLE_FRACTIONS + k])
    return largest


@numba.njit(cache=True)
def sleeve_contact_force(phase, t, y, dy, P):
    """Axial force of the ring or dog chamfers on the sleeve [N], positive against its travel.

    ``F(t) - c v - m dv/dt`` from the sleeve's own motion (``dy`` the state's rate): the ring
    chamfers carry the whole actuator force in speed matching (III), the chamfers the rest of it while
    the sleeve slides over them (IV, VI); zero in free travel (I, II, V, engagement travel).
    """
    if phase == SPEED_MATCHING or phase == UNBLOCKING or phase == DOG_INDEXING:
        return P[P_FORCE] * force_fraction(t, P) - P[P_DAMPING] * y[V] - P[P_MASS] * dy[V]
    return 0.0


def _drag_torque(omega, cone_torque, cone_film, clutch_film, P, kind, dk, dc, params, on_idler, target_cone, scratch):
    """Net drag at the target idler [N m]: the transmission's, or the constant of ``P``.

    ``cone_film``: the target's own cones are unloaded (:func:`phase_film`); ``clutch_film``: the open clutch's
    film state r_f^2 [m^2], NaN for its steady film (:func:`clutch_film`).
    """
    if P[P_CONSTANT_FLAG] != 0.0:
        return P[P_CONSTANT_DRAG]
    return net_drag(omega, cone_torque, cone_film, clutch_film, kind, dk, dc, params, on_idler, target_cone, scratch)


#: :func:`_drag_torque` inlined where every step evaluates it (the right-hand side, the quadrature's integrands).
drag_torque = numba.njit(inline="always")(_drag_torque)
#: :func:`_drag_torque` compiled once and called where a run evaluates it a few times (the transitions, the stall
#: scan, the peak drag): inlined there, each call site compiled the whole drag again, which was most of a first
#: run's compile time (issue 22; ``benchmarks/compile_profile.py``), for no speed a run could measure.
drag_torque_call = numba.njit(cache=True)(_drag_torque)


@numba.njit(cache=True)
def phase_film(phase):
    """Whether the target's own cones are unloaded (their film shear is a drag) in ``phase``."""
    return phase == NEUTRAL or phase == FREE_TRAVEL or phase == TO_DOG or phase == DOG_INDEXING


@numba.njit(cache=True, inline="always")
def clutch_film(y, C):
    """The open clutch's film state the drag reads: ``y[FILM]`` where the state integrates it, else NaN (steady)."""
    return y[FILM] if C[C_FILM_ROW] >= 0.0 else np.nan


@numba.njit(cache=True, inline="always")
def pack_flow(t, P):
    """Flow to the open pack at time ``t`` [m^3/s]: the schedule's last change at or before ``t``; NaN (the flow
    the drag table was built with) before the first."""
    flow = np.nan
    for k in range(int(P[P_FLOW_POINTS])):
        if P[P_FLOW_TIMES + k] <= t:
            flow = P[P_FLOW_RATES + k]
    return flow


@numba.njit(cache=True, inline="always")
def friction_ratio(slip, fraction, P):
    """The cone friction coefficient of the moment over ``cone_friction`` [-]: exactly 1.0 for the constant law.

    ``slip`` the idler's speed relative to the sleeve [rad/s], ``fraction`` the force fraction: the sliding speed
    at the mean cone radius and the mean contact pressure of the force (:mod:`dctsync.cone_friction`).
    """
    if P[P_MU_FIRST + law.LAW] == law.CONSTANT_LAW:
        return 1.0
    pressure = P[P_FORCE] * fraction * P[P_MU_FIRST + law.PRESSURE_PER_NEWTON]
    mu = law.friction_coefficient(abs(slip) * P[P_MU_FIRST + law.RADIUS], P[P_MU_FIRST + law.TEMPERATURE], pressure,
                                  P, P_MU_FIRST)
    return mu / P[P_MU_FIRST + law.REFERENCE]


@numba.njit(cache=True, inline="always")
def static_friction_ratio(fraction, P):
    """The static cone friction coefficient of the moment over ``cone_static_friction`` [-] (1.0: constant law)."""
    if P[P_MU_FIRST + law.LAW] == law.CONSTANT_LAW:
        return 1.0
    pressure = P[P_FORCE] * fraction * P[P_MU_FIRST + law.PRESSURE_PER_NEWTON]
    mu = law.static_friction_coefficient(P[P_MU_FIRST + law.TEMPERATURE], pressure, P, P_MU_FIRST)
    return mu / P[P_MU_FIRST + law.STATIC_REFERENCE]


@numba.njit(cache=True, inline="always")
def cone_torque_at(cone, slip, fraction, P):
    """The signed cone torque of the moment [N m]: ``cone`` (the torque at ``cone_friction`` and the force
    ``fraction``) scaled by :func:`friction_ratio` at ``slip`` [rad/s]; ``cone`` itself for the constant law."""
    if P[P_MU_FIRST + law.LAW] == law.CONSTANT_LAW:
        return cone
    return cone * friction_ratio(slip, fraction, P)


@numba.njit(cache=True, inline="always")
def cone_and_index(phase, P, C, fraction, slip):
    """(torque the synchroniser passes to the idler, index torque magnitude) in ``phase`` [N m].

    The first is the cone torque in III (with the friction of the moment, at ``slip`` [rad/s]), and the index torque carried through the stuck cone (IV)
    or the dog-chamfer torque (VI); it loads the target mesh and, in III, drives the gear. All are
    proportional to the actuator force: ``fraction`` of the settled one.
    """
    if phase == SPEED_MATCHING:
        return cone_torque_at(C[C_CONE_DIRECTION] * P[P_CONE] * fraction, slip, fraction, P), P[P_INDEX] * fraction
    if phase == UNBLOCKING:
        return C[C_DIRECTION] * P[P_INDEX] * fraction, P[P_INDEX] * fraction
    if phase == DOG_INDEXING:  # the dog torque passes the target mesh
        return C[C_DIRECTION] * P[P_DOG_INDEX] * fraction, P[P_DOG_INDEX] * fraction
    return 0.0, 0.0


@numba.njit(cache=True)
def rhs(phase, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, out):
    """Time derivative of the state in ``phase``; returns the net drag [N m] (0 in engagement travel)."""
    slip = y[OMEGA] - P[P_SLEEVE_SPEED]
    for i in range(N_STATE):
        out[i] = 0.0
    out[THETA] = slip
    row = int(C[C_FILM_ROW])
    if row >= 0:  # the open clutch's film fills and drains whatever the sleeve does
        out[FILM] = film_rate(y[OMEGA], y[FILM], pack_flow(t, P), params, row)
    fraction = force_fraction(t, P)
    force = P[P_FORCE] * fraction
    if phase == ENGAGEMENT:  # the gear is locked to the sleeve: the drag acts on nothing the state holds
        out[X] = y[V]
        out[V] = (force - P[P_DAMPING] * y[V]) / P[P_MASS]
        return 0.0
    # A compliant ring contact in III: the (massless) ring passes the contact's axial force to the cone, not the
    # actuator's, signed as the sleeve feels it: the linear law's pull (N < 0) is its artefact, kept so that the cone
    # takes exactly the sleeve's impulse (the rigid stop's limit); mu is taken at the force's magnitude.
    ring = phase == SPEED_MATCHING and C[C_RING_CONTACT] != 0.0
    ring_force = ring_contact_force(y, P) if ring else 0.0
    cone_fraction = ring_force / P[P_FORCE] if ring else fraction
    if ring:
        cone = cone_torque_at(C[C_CONE_DIRECTION] * P[P_CONE] * cone_fraction, slip, abs(cone_fraction), P)
    else:
        cone, _ = cone_and_index(phase, P, C, fraction, slip)
    # A compliant contact: the spring-damper's axial force on the sleeve and its torque on the gear. The target mesh
    # is loaded by the dog torque of the rigid contact as before (cone_and_index): its load-dependent loss takes no
    # share of the impact's force peak, which the rigid model's impulse does not pass either (its limit).
    compliant = phase == DOG_INDEXING and P[P_DOG_STIFFNESS] > 0.0
    contact = dog_contact_force(y, P, C) if compliant else 0.0
    drag = drag_torque(y[OMEGA], cone, phase_film(phase), clutch_film(y, C), P, kind, dk, dc, params, on_idler,
                       target_cone, scratch)
    if phase == NEUTRAL:  # the sleeve waits in neutral; the target side free-wheels
        out[OMEGA] = drag / P[P_INERTIA]
    elif phase == FREE_TRAVEL or phase == TO_DOG:
        out[X] = y[V]
        out[V] = (force - P[P_DAMPING] * y[V]) / P[P_MASS]
        out[OMEGA] = drag / P[P_INERTIA]
    elif phase == RING_ROTATION:
        out[X] = y[V]
        out[V] = (force - P[P_DAMPING] * y[V]) / P[P_MASS]
        out[OMEGA] = drag / P[P_INERTIA]
    elif phase == SPEED_MATCHING:
        if ring:  # the sleeve moves against the contact's spring-damper
            out[X] = y[V]
            out[V] = (force - P[P_DAMPING] * y[V] - ring_force) / P[P_MASS]
        out[OMEGA] = (cone + drag) / P[P_INERTIA]
        out[WORK] = P[P_CONE] * cone_fraction * friction_ratio(slip, abs(cone_fraction), P) * abs(slip)
        out[DRAG_INT] = drag
        out[SLIP_DRAG_INT] = slip * drag
    elif compliant:  # two degrees of freedom, coupled by the contact force only
        out[X] = y[V]
        if C[C_SLIDE] > 0.0:
            out[V] = (force - P[P_DAMPING] * y[V] - contact) / P[P_MASS]
            out[OMEGA] = (C[C_DIRECTION] * P[P_R_DOG] * P[P_B_DOG] / P[P_A_DOG] * contact + drag) / P[P_INERTIA]
        elif C[C_SLIDE] == 0.0:  # stuck: the friction force holding the sliding velocity is within mu F_n
            free, per_force, _, normal, sin, cos = _stick_terms(t, y, P, C, drag)
            held = free / per_force
            out[V] = (force - P[P_DAMPING] * y[V] - normal * sin - held * cos) / P[P_MASS]
            out[OMEGA] = (C[C_DIRECTION] * P[P_R_DOG] * (normal * cos - held * sin) + drag) / P[P_INERTIA]
        else:  # the tip slides back along the flank: the friction reversed (the same normal force contact / a)
            axial, torque = _backward_shares(P)
            out[V] = (force - P[P_DAMPING] * y[V] - axial * contact) / P[P_MASS]
            out[OMEGA] = (C[C_DIRECTION] * torque * contact + drag) / P[P_INERTIA]
    else:  # UNBLOCKING or rigid DOG_INDEXING: sleeve travel tied to the relative rotation
        if phase == UNBLOCKING:
            radius, tangent, a, b = P[P_R_RING], P[P_TAN_RING], P[P_A_RING], P[P_B_RING]
        else:
            radius, tangent, a, b = P[P_R_DOG], P[P_TAN_DOG], P[P_A_DOG], P[P_B_DOG]
        direction = C[C_DIRECTION]
        lever = radius / tangent  # sleeve travel per radian of relative rotation
        effective_inertia = P[P_INERTIA] + P[P_MASS] * radius * lever * b / a
        push = radius * b / a * (force - P[P_DAMPING] * y[V])
        out[OMEGA] = (direction * push + drag) / effective_inertia
        out[X] = y[V]
        out[V] = direction * lever * out[OMEGA]
    return drag


@numba.njit(cache=True)
def guards(phase, t, y, P, C, out):
    """Guard values of ``phase``; a guard fires when it crosses zero upward."""
    out[0] = t - P[P_TIME_LIMIT]
    out[1] = -1.0
    out[2] = -1.0
    out[3] = -1.0
    out[4] = -1.0
    slip = y[OMEGA] - P[P_SLEEVE_SPEED]
    turned = y[THETA] - C[C_THETA_ENTRY]
    if phase == NEUTRAL:
        out[1] = t  # the shift starts at t = 0
    elif phase == FREE_TRAVEL:
        out[1] = y[X] - P[P_X_CONE]
    elif phase == RING_ROTATION:
        if C[C_RING_BLOCKED] == 0.0:
            out[1] = abs(turned) - P[P_PLAY]
        out[2] = y[X] - P[P_X_CHAMFER]
    elif phase == SPEED_MATCHING:
        out[1] = C[C_CONE_DIRECTION] * slip
        if C[C_RING_CONTACT] != 0.0:  # compliant ring contact: the largest compression, then the separation or settling
            out[3] = _contact_guard(-y[V], P[P_X_CHAMFER] - y[X], t, C)
    elif phase == UNBLOCKING:
        out[1] = C[C_DIRECTION] * turned - P[P_PLAY]
        out[2] = -C[C_DIRECTION] * slip
    elif phase == TO_DOG:
        if C[C_DOG_CONTACT_SEEN] == 0.0:
            out[1] = y[X] - P[P_X_DOG]  # the sleeve's tooth tips reach the chamfer apexes
        else:
            out[1] = y[X] - P[P_X_DOG] - _flank_depth(_alignment(y, P, C), P)
    elif phase == DOG_INDEXING:
        q = C[C_DIRECTION] * turned
        out[1] = q - C[C_Q_TARGET]
        out[2] = C[C_Q_MIN] - q
        if P[P_DOG_STIFFNESS] > 0.0:  # compliant: the largest compression, then the separation (or the settling)
            out[3] = _contact_guard(-_penetration_rate(y, P, C), -_penetration(y, P, C), t, C)
            if C[C_SLIDE] != 0.0:  # the sliding velocity along the flank passes zero
                out[4] = -C[C_SLIDE] * _slide_rate(y, P, C)
            else:  # the stuck tip's friction reaches mu F_n
                free, per_force, mu, normal, _, _ = _stick_terms(t, y, P, C, C[C_STICK_DRAG])
                out[4] = abs(free) - mu * normal * per_force
    elif phase == ENGAGEMENT:
        out[1] = y[X] - C[C_X_END]
    for i in range(N_GUARDS):
        out[i] -= C[C_GUARD_OFFSET + i]


@numba.njit(cache=True, inline="always")
def _contact_guard(minus_rate, minus_penetration, t, C):
    """Guard 3 of a compliant contact (dog or ring): the largest compression (the penetration's rate falls to zero)
    while it compresses; then the separation (the penetration returns to zero) or, while its impact is being
    resolved, the settling at ``C[C_SETTLE_TIME]``, whichever comes first."""
    if C[C_COMPRESSING] != 0.0:
        return minus_rate
    if C[C_RESOLVING] != 0.0:
        return max(minus_penetration, t - C[C_SETTLE_TIME])
    return minus_penetration


@numba.njit(cache=True)
def _alignment(y, P, C):
    """Sleeve tooth position over the dog teeth, fraction of pitch from a gap centre, in [0, 1)."""
    return (P[P_ALIGNMENT] - (y[THETA] - C[C_THETA_CONTACT]) / P[P_PITCH]) % 1.0


@numba.njit(cache=True)
def _flank_depth(alignment, P):
    """Axial depth below the apexes of the chamfer flank under the sleeve tooth tip [m].

    Zero on an apex (alignment 0.5), growing along the flank to the gap window's edge; over the
    window (``|alignment| < half window``) there is no flank and the depth is that of the window
    edge, where the teeth overlap.
    """
    from_apex = min(abs(0.5 - alignment), 0.5 - P[P_WINDOW_HALF])
    return P[P_R_DOG] / P[P_TAN_DOG] * from_apex * P[P_PITCH]


@numba.njit(cache=True)
def _penetration(y, P, C):
    """Axial penetration of the sleeve tooth tip into the dog-chamfer flank under it [m] (phase V's landing guard)."""
    return y[X] - P[P_X_DOG] - _flank_depth(_alignment(y, P, C), P)


@numba.njit(cache=True)
def _penetration_rate(y, P, C):
    """Rate of :func:`_penetration` on the flank of ``C[C_DIRECTION]`` [m/s]: ``v - λ d slip``, ``λ = r/tan ζ``."""
    return y[V] - P[P_R_DOG] / P[P_TAN_DOG] * C[C_DIRECTION] * (y[OMEGA] - P[P_SLEEVE_SPEED])


@numba.njit(cache=True)
def _dog_sin_cos(P):
    """(sin ζ, cos ζ) of the dog chamfer angle ζ (from ``P[P_TAN_DOG]``)."""
    cos = 1.0 / np.sqrt(1.0 + P[P_TAN_DOG] * P[P_TAN_DOG])
    return P[P_TAN_DOG] * cos, cos


@numba.njit(cache=True)
def _slide_rate(y, P, C):
    """Sliding velocity of the sleeve tooth tip along the dog-chamfer flank of ``C[C_DIRECTION]``, relative to the
    gear [m/s]: ``u = v cos ζ + r d slip sin ζ``, positive in the rigid VI's sliding (``v = λ d slip``), whose
    friction ``P[P_A_DOG]``, ``P[P_B_DOG]`` hold (the normal rate is ``δ' sin ζ``)."""
    sin, cos = _dog_sin_cos(P)
    return y[V] * cos + P[P_R_DOG] * C[C_DIRECTION] * (y[OMEGA] - P[P_SLEEVE_SPEED]) * sin


@numba.njit(cache=True)
def _backward_shares(P):
    """(axial force, gear torque [m]) per :func:`dog_contact_force` while the tip slides back along the flank.

    The contact's normal force is ``F_n = N / a`` (``a = sin ζ + μ cos ζ``, ``b = cos ζ - μ sin ζ``, the forward
    sliding's); sliding back, the friction ``μ F_n`` turns round: the axial force is ``F_n (sin ζ - μ cos ζ)``, the
    torque ``r F_n (cos ζ + μ sin ζ)``, i.e. ``(2 sin ζ - a) / a`` and ``r (2 cos ζ - b) / a`` of N.
    """
    sin, cos = _dog_sin_cos(P)
    return (2.0 * sin - P[P_A_DOG]) / P[P_A_DOG], P[P_R_DOG] * (2.0 * cos - P[P_B_DOG]) / P[P_A_DOG]


@numba.njit(cache=True)
def _dog_inverse_mass(P, C):
    """1/m_eff of the dog contact's penetration [1/kg]: ``1/m + λ κ / I`` sliding forward, with the reversed
    friction's shares (:func:`_backward_shares`) sliding back."""
    lever = P[P_R_DOG] / P[P_TAN_DOG]
    if C[C_SLIDE] >= 0.0:  # (stuck: the forward sliding's, an estimate for the settling time)
        return 1.0 / P[P_MASS] + lever * (P[P_R_DOG] * P[P_B_DOG] / P[P_A_DOG]) / P[P_INERTIA]
    axial, torque = _backward_shares(P)
    return axial / P[P_MASS] + lever * torque / P[P_INERTIA]


@numba.njit(cache=True)
def _stick_terms(t, y, P, C, drag):
    """(A [m/s²], K [1/kg], μ, F_n [N], sin ζ, cos ζ): what decides whether the chamfer friction holds the tooth tip.

    In the flank's frame the sleeve (mass m, axial) and the gear (``M = I / r²`` along the circumference) meet at
    the tip; without friction the tip's tangential acceleration is
    ``A = cos ζ (F - c_s v - F_n sin ζ) / m + sin ζ (F_n cos ζ + d D / r) / M`` (``drag`` D [N m]); a tangential
    force T changes it by ``-T K``, ``K = cos² ζ / m + sin² ζ / M``. Coulomb friction holds the tip iff
    ``|A| <= μ F_n K`` (``F_n > 0``), with the force ``T = A / K``; F_n is the normal force ``N / a``.
    """
    sin, cos = _dog_sin_cos(P)
    normal = dog_contact_force(y, P, C) / P[P_A_DOG]
    mu = (P[P_A_DOG] - sin) / cos
    radius = P[P_R_DOG]
    gear = P[P_INERTIA] / (radius * radius)
    axial = P[P_FORCE] * force_fraction(t, P) - P[P_DAMPING] * y[V]
    free = cos * (axial - normal * sin) / P[P_MASS] + sin * (normal * cos + C[C_DIRECTION] * drag / radius) / gear
    return free, cos * cos / P[P_MASS] + sin * sin / gear, mu, normal, sin, cos


@numba.njit(cache=True)
def _sticks(t, y, P, C, drag):
    """Whether the chamfer friction holds the tooth tip where its sliding velocity is zero (:func:`_stick_terms`)."""
    free, per_force, mu, normal, _, _ = _stick_terms(t, y, P, C, drag)
    return normal > 0.0 and abs(free) <= mu * normal * per_force


@numba.njit(cache=True)
def dog_contact_force(y, P, C):
    """Axial force of a compliant dog-chamfer flank on the sleeve [N], positive against its travel.

    A linear spring-damper (Kelvin–Voigt) on the axial penetration δ of the tooth tip into the flank:
    ``k δ + c dδ/dt`` (``P[P_DOG_STIFFNESS]``, ``P[P_DOG_DAMPING]``, set by :func:`dctsync.synchroniser.dog_contact_slots`
    from the tooth stiffness and the restitution coefficient). The contact ends where δ returns to zero (the
    relation between c and the restitution holds there), so its force may pull briefly before a bounce, as the
    linear model's does (Goldsmith; Gilardi & Sharf, Mech. Mach. Theory 37, 2002).
    """
    return P[P_DOG_STIFFNESS] * _penetration(y, P, C) + P[P_DOG_DAMPING] * _penetration_rate(y, P, C)


@numba.njit(cache=True)
def ring_contact_force(y, P):
    """Axial force of a compliant ring-chamfer contact on the sleeve [N], positive against its travel.

    The linear spring-damper of the dog contact (:func:`dog_contact_force`) on the sleeve's axial penetration into
    the blocked ring's chamfers, ``δ = x - x_chamfer`` (the ring does not turn in III: the rate is the sleeve's
    ``v``): ``k δ + c v`` (``P[P_RING_STIFFNESS]``, ``P[P_RING_DAMPING]``, :func:`dctsync.synchroniser.ring_contact_slots`).
    """
    return P[P_RING_STIFFNESS] * (y[X] - P[P_X_CHAMFER]) + P[P_RING_DAMPING] * y[V]


# _finish and _enter are inlined: called with constants (a Literal[int] each to numba), each call site
# would otherwise compile a copy of its own.
@numba.njit(inline="always")
def _finish(C, t, outcome, reason):
    C[C_REASON] = reason
    C[C_END_TIME] = t
    return -outcome


@numba.njit(inline="always")
def _enter(phase, t, y, C):
    C[C_THETA_ENTRY] = y[THETA]
    for i in range(N_GUARDS):
        C[C_GUARD_OFFSET + i] = 0.0
    if phase > NEUTRAL and C[C_ENTRY_TIME + phase] < 0.0:
        C[C_ENTRY_TIME + phase] = t
    return phase


@numba.njit(cache=True)
def _land_on_dog_teeth(t, y, P, C):
    """The sleeve tooth tip reaches the flank under it (or the window edge); returns the next phase.

    Over the gap window the teeth overlap without touching a chamfer: lock. Otherwise the teeth meet
    on the flank on the tooth's side of the apex (on the apex itself, the side the slip carries the
    gear to): a slip above the clash threshold is a ``clash``; else a plastic impact makes the
    velocities obey the flank constraint, and the kinetic energy it removes goes into the teeth.
    """
    pitch = P[P_PITCH]
    half = P[P_WINDOW_HALF]
    slip = y[OMEGA] - P[P_SLEEVE_SPEED]
    alignment = _alignment(y, P, C)
    # A tooth that bounced off a compliant flank has met the teeth already: its next landing or lock is no first
    # meeting, and the clash threshold does not apply to it.
    first_meeting = C[C_IN_BOUNCE] == 0.0
    C[C_IN_BOUNCE] = 0.0
    if alignment <= half or alignment >= 1.0 - half:
        return _lock(t, y, P, C, bool(first_meeting))
    if first_meeting and abs(slip) > P[P_CLASH_SLIP]:
        return _finish(C, t, CLASH, 12)
    if abs(alignment - 0.5) < 1e-12:
        direction = 1.0 if slip >= 0.0 else -1.0
    else:
        direction = 1.0 if alignment < 0.5 else -1.0
    # The gear turns by +q (direction +1) or -q to bring the gap under the sleeve tooth; q_min is
    # the apex of the tooth the sleeve landed on.
    from_apex = abs(0.5 - alignment) * pitch
    C[C_Q_TARGET] = (0.5 - half) * pitch - from_apex
    C[C_Q_MIN] = -from_apex
    C[C_DIRECTION] = direction
    C[C_DOG_LANDINGS] += 1.0
    if np.isnan(C[C_DOG_IMPULSE]):
        C[C_DOG_IMPULSE] = 0.0
    if P[P_DOG_STIFFNESS] > 0.0:  # compliant: the tooth touches down; the contact force takes it from here
        C[C_SLIDE] = 1.0 if _slide_rate(y, P, C) >= 0.0 else -1.0  # (a gear that turns away from the gap: back)
        C[C_COMPRESSING] = 1.0
        C[C_RESOLVING] = 1.0
        C[C_STEP_CAP] = P[P_DOG_MAX_STEP]
        C[C_KICK_START_SPEED] = y[OMEGA]
        C[C_DOG_IMPULSE] -= _axial_momentum_balance(t, y, P)
        return _enter(DOG_INDEXING, t, y, C)
    # Plastic impact onto the flank: keep the generalised momentum along the constraint.
    inertia, mass = P[P_INERTIA], P[P_MASS]
    lever = P[P_R_DOG] / P[P_TAN_DOG]
    rate = (inertia * direction * slip + mass * lever * y[V]) / (inertia + mass * lever * lever)
    before = 0.5 * inertia * slip * slip + 0.5 * mass * y[V] * y[V]
    after = 0.5 * (inertia + mass * lever * lever) * rate * rate
    if not before - after <= C[C_LANDING_ENERGY]:  # the largest landing so far (NaN before the first)
        C[C_LANDING_ENERGY] = before - after
    C[C_DOG_IMPULSE] += mass * (y[V] - lever * rate)  # the axial momentum the plastic landing removes
    _record_kick(P[P_SLEEVE_SPEED] + direction * rate - y[OMEGA], C)
    y[OMEGA] = P[P_SLEEVE_SPEED] + direction * rate
    y[V] = lever * rate
    C[C_DOG_IMPULSE] -= _axial_momentum_balance(t, y, P)
    return _enter(DOG_INDEXING, t, y, C)


@numba.njit(cache=True)
def _record_kick(kick, C):
    """Keep the gear speed kick of one landing [rad/s] if it is the largest in magnitude so far."""
    if not abs(kick) <= abs(C[C_DOG_KICK]):  # NaN before the first
        C[C_DOG_KICK] = kick


#: The compliant contact has settled this many decay times ``2 m_eff / c`` after its largest compression: the
#: deviation of a damped linear oscillator released at rest from its quasi-static penetration is at most
#: ``(1 + x) exp(-x)`` of its start at ``x`` decay times, for every damping ratio up to critical, and
#: ``(1 + 9.2335) exp(-9.2335)`` = 1e-3 (:data:`SETTLED_FRACTION`).
SETTLE_DECAY_TIMES = 9.2335
SETTLED_FRACTION = 1e-3


@numba.njit(cache=True)
def _settle_time(t, damping, inverse_mass):
    """When a compliant contact at its largest compression at ``t`` has settled [s] (inf without damping).

    Released from rest at the deviation D0 from the quasi-static penetration, the linear spring-damper's deviation is
    ``D0 exp(-σt) (cos ω_d t + σ/ω_d sin ω_d t)``, ``σ = c / (2 m_eff)`` (``damping`` c [N s/m], ``inverse_mass``
    1/m_eff [1/kg]: the dog contact's ``1/m + λ κ / I``, the ring's ``1/m``), whose magnitude is at most
    ``D0 (1 + σt) exp(-σt)`` (|sin x| <= x): below :data:`SETTLED_FRACTION` of D0 after :data:`SETTLE_DECAY_TIMES` ``/ σ``.
    """
    if damping <= 0.0:
        return np.inf
    return t + SETTLE_DECAY_TIMES / (0.5 * damping * inverse_mass)


@numba.njit(cache=True)
def _go_on_in_contact(t, y, P, C):
    """Re-enter VI in contact at ``t`` (the largest compression, the settling): the flank's travel measured from here."""
    q = C[C_DIRECTION] * (y[THETA] - C[C_THETA_ENTRY])
    C[C_Q_TARGET] -= q
    C[C_Q_MIN] -= q
    C[C_DOG_IMPULSE] -= _axial_momentum_balance(t, y, P)
    return _enter(DOG_INDEXING, t, y, C)


@numba.njit(cache=True)
def _compliant_contact_event(guard, t, y, P, C):
    """A guard of the compliant dog contact fired in VI (or the phase ends while it compresses); the next phase.

    While the tooth compresses the flank, every exit records the landing's speed kick. Guard 3 is the largest
    compression (the contact goes on, re-entered with the flank's travel measured from here, and settles at
    :func:`_settle_time`), then the settling (the contact goes on; the integrators' steps are no longer capped)
    or the separation: the tooth bounces off into free flight (phase V) until it lands again. Guards 1 and 2 are
    left to the rigid contact's transitions (-1 returned).
    """
    if C[C_COMPRESSING] != 0.0:
        _record_kick(y[OMEGA] - C[C_KICK_START_SPEED], C)
        if guard == 3:
            C[C_COMPRESSING] = 0.0
            C[C_SETTLE_TIME] = _settle_time(t, P[P_DOG_DAMPING], _dog_inverse_mass(P, C))
            return _go_on_in_contact(t, y, P, C)
    C[C_COMPRESSING] = 0.0
    if guard == 3 and C[C_RESOLVING] != 0.0 and t - C[C_SETTLE_TIME] >= -_penetration(y, P, C):
        C[C_RESOLVING] = 0.0  # settled (the guard's time part fired)
        return _go_on_in_contact(t, y, P, C)
    C[C_RESOLVING] = 0.0
    if guard == 3:
        C[C_DOG_BOUNCES] += 1.0
        C[C_IN_BOUNCE] = 1.0
        return _enter(TO_DOG, t, y, C)
    return -1


#: The sliding velocity a slide starts with where a stick ends [m/s]: above the ~1e-10 m/s a located event leaves, so
#: that the new slide's guard starts inside its boundary (the stick's guard reads the drag of the stick's start, and
#: the slide's rate may point back by as little as the drag moved since); 1e-9 m s of momentum on a 1 kg sleeve.
SLIDE_START_SPEED = 1e-9


@numba.njit(cache=True)
def _hold_tip(y, P, C, speed):
    """Set the tip's sliding velocity along the flank to ``speed`` [m/s] where a stick starts (0: the located event
    leaves ~1e-10 m/s) or ends, by the sleeve's speed: ``v = u / cos ζ - r d slip tan ζ``."""
    _, cos = _dog_sin_cos(P)
    y[V] = speed / cos - P[P_R_DOG] * C[C_DIRECTION] * (y[OMEGA] - P[P_SLEEVE_SPEED]) * P[P_TAN_DOG]


@numba.njit(cache=True)
def _slide_reversal(t, y, P, C, drag):
    """Guard 4 of the compliant dog contact: the tooth tip's sliding velocity along the flank is zero; the next phase.

    Where the chamfer friction can hold the tip (:func:`_sticks`) it sticks (``C[C_SLIDE] = 0``: the rhs holds its
    sliding velocity with the friction force the motion needs) until that force reaches μ F_n (guard 4 again), then
    slides the way the forces push it; else the tip slides on the other way, its friction reversed. VI is re-entered
    in contact with the flank's travel measured from here.
    """
    if C[C_SLIDE] == 0.0:  # the stick ends: the tip slides the way the forces push it
        free, _, _, _, _, _ = _stick_terms(t, y, P, C, drag)
        C[C_SLIDE] = 1.0 if free >= 0.0 else -1.0
        _hold_tip(y, P, C, C[C_SLIDE] * SLIDE_START_SPEED)
    elif _sticks(t, y, P, C, drag):
        C[C_SLIDE] = 0.0
        C[C_STICKS] += 1.0
        C[C_STICK_DRAG] = drag
        _hold_tip(y, P, C, 0.0)
    else:
        C[C_SLIDE] = -C[C_SLIDE]
        C[C_SLIDE_REVERSALS] += 1.0
    return _go_on_in_contact(t, y, P, C)


@numba.njit(cache=True)
def _ring_touch_down(P, C):
    """The sleeve touches the blocked ring's chamfers with a compliant contact: it compresses, its impact resolved."""
    C[C_RING_CONTACT] = 1.0
    C[C_COMPRESSING] = 1.0
    C[C_RESOLVING] = 1.0
    C[C_STEP_CAP] = P[P_RING_MAX_STEP]
    C[C_RING_LANDINGS] += 1.0


@numba.njit(cache=True)
def _end_ring_contact(y, P, C):
    """The rigid III takes over from the compliant ring contact: the sleeve held still where it is, its remaining
    kinetic energy removed (the ring impact energy) and the contact's flags cleared."""
    C[C_RING_IMPACT_ENERGY] = 0.5 * P[P_MASS] * y[V] * y[V]
    y[V] = 0.0
    C[C_RING_CONTACT] = 0.0
    C[C_COMPRESSING] = 0.0
    C[C_RESOLVING] = 0.0


@numba.njit(cache=True)
def _ring_contact_event(t, y, P, C):
    """Guard 3 of the compliant ring contact fired in III; the next phase.

    The largest compression (the contact goes on and settles at :func:`_settle_time`); the settling (the rigid III,
    its quadrature where it applies, takes over: :func:`_end_ring_contact`); or the separation: the sleeve bounces
    off the ring's chamfers and flies (phase II, the ring blocked) until it lands on them again.
    """
    if C[C_COMPRESSING] != 0.0:
        C[C_COMPRESSING] = 0.0
        C[C_SETTLE_TIME] = _settle_time(t, P[P_RING_DAMPING], 1.0 / P[P_MASS])
        return _enter(SPEED_MATCHING, t, y, C)
    if t - C[C_SETTLE_TIME] >= P[P_X_CHAMFER] - y[X]:  # settled (the guard's time part fired)
        _end_ring_contact(y, P, C)
        return _enter(SPEED_MATCHING, t, y, C)
    C[C_RING_CONTACT] = 0.0
    C[C_RESOLVING] = 0.0
    C[C_RING_BOUNCES] += 1.0
    C[C_RING_BLOCKED] = 1.0
    return _enter(RING_ROTATION, t, y, C)


@numba.njit(cache=True)
def _axial_momentum_balance(t, y, P):
    """``F0 ∫_0^t f dt - c x - m v`` [N s]: its change over an interval is the impulse of the contact
    force ``F - c v - m dv/dt`` on the sleeve (:func:`sleeve_contact_force`) over it, exactly."""
    return P[P_FORCE] * force_fraction_integral(t, P) - P[P_DAMPING] * y[X] - P[P_MASS] * y[V]


@numba.njit(cache=True)
def lock_impact_energy(inertia, slip):
    """Kinetic energy lost when the teeth lock the gear to the sleeve with ``slip`` [J].

    The sleeve turns with the output shaft and the vehicle, whose inertia dominates (paper §2.3): the
    lock stops the gear's relative rotation outright, a plastic impact that dissipates the whole
    relative kinetic energy ``I slip² / 2`` in the teeth.

    Parameters
    ----------
    inertia : float
        Reflected inertia of the target gear [kg m²].
    slip : float
        Target idler speed minus sleeve speed at the lock [rad/s].
    """
    return 0.5 * inertia * slip * slip


@numba.njit(cache=True)
def _lock(t, y, P, C, through_window):
    """The sleeve teeth enter the gaps: the gear is locked to the sleeve, or the teeth clash.

    A tooth that comes down ``through_window`` meets the gear's teeth for the first time at the lock,
    so the clash threshold applies to its slip as at every first meeting of the teeth. After chamfer
    indexing the slip at the lock is the indexing motion the chamfer itself drove (the chamfer's
    work ``T_dog q`` on top of the slip at landing, which was held to the threshold): it is the
    impact the dog teeth are made for, reported as its energy, not a clash (docs/engine.md).
    """
    slip = y[OMEGA] - P[P_SLEEVE_SPEED]
    C[C_SLIP_LOCK] = slip
    C[C_MAX_SLIP_AFTER] = max(C[C_MAX_SLIP_AFTER], abs(slip))
    C[C_LOCK_ENERGY] = lock_impact_energy(P[P_INERTIA], slip)
    if through_window and abs(slip) > P[P_CLASH_SLIP]:
        return _finish(C, t, CLASH, 11)
    C[C_X_END] = y[X] + P[P_ENGAGE_TRAVEL]
    y[OMEGA] = P[P_SLEEVE_SPEED]
    if y[V] < 0.0:
        y[V] = 0.0
    return _enter(ENGAGEMENT, t, y, C)


@numba.njit(cache=True)
def start(y, P, C, initial_speed, params, n_elements):
    """Initial state and context; returns the first phase, or minus ``DID_NOT_FINISH`` when a
    parameter or the initial speed is not finite.

    The run starts at ``P[P_START_TIME]``: phase 0 (:data:`NEUTRAL`) when that is before the shift, else phase
    I at 0. ``params`` is the drag table (its terms from row ``n_elements``): where it holds a clutch whose film
    fills and drains, the film state starts as ``P[P_INITIAL_FILM]``, or steady at ``initial_speed`` for the
    flow the table was built with (the flow before the schedule's first change).
    """
    for i in range(N_STATE):
        y[i] = 0.0
    y[OMEGA] = initial_speed
    for i in range(N_CONTEXT):
        C[i] = 0.0
    C[C_SHIFT_START_SPEED] = initial_speed
    for phase in range(1, 8):
        C[C_ENTRY_TIME + phase] = -1.0
    C[C_SLIP_MATCH_START] = np.nan
    C[C_SLIP_DOG] = np.nan
    C[C_SLIP_LOCK] = np.nan
    C[C_LANDING_ENERGY] = np.nan
    C[C_LOCK_ENERGY] = np.nan
    C[C_RING_IMPACT_ENERGY] = np.nan
    C[C_DOG_IMPULSE] = np.nan
    C[C_DOG_PEAK_FORCE] = np.nan
    C[C_PEAK_POWER] = np.nan
    C[C_SCAN_PEAK] = np.nan
    C[C_DOG_KICK] = np.nan
    C[C_RING_PEAK_FORCE] = np.nan
    t0 = min(P[P_START_TIME], 0.0)
    finite = np.isfinite(initial_speed)
    for i in range(N_PARAMS):
        finite = finite and np.isfinite(P[i])
    if not finite:
        return _finish(C, 0.0, DID_NOT_FINISH, 10)
    row = film_term_row(params, n_elements) if P[P_CONSTANT_FLAG] == 0.0 else -1
    C[C_FILM_ROW] = row
    if row >= 0:
        if P[P_INITIAL_FILM] >= 0.0:
            y[FILM] = P[P_INITIAL_FILM]
        else:
            y[FILM] = steady_film(initial_speed, np.nan, params, row)
    return _enter(NEUTRAL if t0 < 0.0 else FREE_TRAVEL, t0, y, C)


@numba.njit(cache=True)
def transition(phase, guard, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch):
    """Next phase after ``guard`` fired in ``phase`` at time ``t`` (``y`` may be modified).

    Returns the next phase (> 0) or minus an outcome code. The phase returned is consistent with
    its guards at ``(t, y)`` (:func:`_guard_at_entry`): a guard that already holds at the entry is
    taken at once, at the same instant, until none does.
    """
    for _ in range(MAX_ENTRY_EVENTS):
        # int(): a constant phase or guard (Literal[int] to numba) would compile _take once per value
        phase = _take(int(phase), int(guard), t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch)
        if phase < 0:
            return phase
        guard = _guard_at_entry(phase, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch)
        if guard < 0:
            return phase
    return _finish(C, t, DID_NOT_FINISH, 13)


@numba.njit(cache=True)
def _guard_at_entry(phase, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch):
    """A guard of ``phase`` that holds already at its entry ``(t, y)``, or -1; arms the others.

    The integrators detect a guard crossing zero upward between two points, so a guard that starts a
    phase on the wrong side of zero would never fire (a sleeve tooth pushed back over a dog-chamfer
    apex re-enters phase V with its landing guard at +1e-12 m of constraint drift, and flies on past
    the teeth). Deciding this is the transition's job, as in a Modelica event iteration. A guard
    within ``ENTRY_RESOLUTION`` of zero at its rate at the entry is on its boundary: moving to the
    fired side, it holds now; moving back, it is armed, measured from ``ENTRY_MARGIN`` inside the
    boundary so that its next upward crossing is the event. A guard further past zero holds now.
    The rate is the one-sided derivative along the phase's own flow (a forward probe), which is the
    right one on a kink (the chamfer apex).
    """
    values = np.empty(N_GUARDS)
    probed = np.empty(N_GUARDS)
    derivative = np.empty(N_STATE)
    ahead = np.empty(N_STATE)
    guards(phase, t, y, P, C, values)
    rhs(phase, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch, derivative)
    for i in range(N_STATE):
        ahead[i] = y[i] + ENTRY_PROBE * derivative[i]
    guards(phase, t + ENTRY_PROBE, ahead, P, C, probed)
    for i in range(N_GUARDS):
        rate = (probed[i] - values[i]) / ENTRY_PROBE
        on_boundary = abs(values[i]) <= abs(rate) * ENTRY_RESOLUTION
        if on_boundary and rate < 0.0:
            C[C_GUARD_OFFSET + i] += values[i] - rate * ENTRY_MARGIN
        elif (on_boundary and rate > 0.0) or values[i] > 0.0:
            return i
    return -1


@numba.njit(cache=True)
def _take(phase, guard, t, y, P, C, kind, dk, dc, params, on_idler, target_cone, scratch):
    """One transition: the next phase after ``guard`` fired in ``phase``, or minus an outcome."""
    slip = y[OMEGA] - P[P_SLEEVE_SPEED]
    fraction = force_fraction(t, P)
    film = clutch_film(y, C)
    dynamic = C[C_FILM_ROW] >= 0.0
    if phase == SPEED_MATCHING and not dynamic and guard != 3:  # (with the film in time the steps' largest, from observe)
        cone = C[C_CONE_DIRECTION] * P[P_CONE] * fraction
        if y[OMEGA] == P[P_SLEEVE_SPEED] and cone == C[C_SCAN_CONE] and not np.isnan(C[C_SCAN_PEAK]):
            C[C_PEAK_DRAG] = C[C_SCAN_PEAK]  # the same samples at the same cone torque: the entry's scan has them
        else:
            C[C_PEAK_DRAG] = _peak_drag(C[C_MATCH_START_SPEED], y[OMEGA], cone, fraction, P, kind, dk, dc,
                                        params, on_idler, target_cone, scratch)
    if phase == DOG_INDEXING:  # the chamfer's axial impulse over this indexing: G(exit) - G(entry)
        C[C_DOG_IMPULSE] += _axial_momentum_balance(t, y, P)
    if guard == 0:
        if phase == SPEED_MATCHING:
            ratio = friction_ratio(slip, fraction, P)
            cone = cone_torque_at(C[C_CONE_DIRECTION] * P[P_CONE] * fraction, slip, fraction, P)
            drag = drag_torque_call(y[OMEGA], cone, False, film, P, kind, dk, dc, params, on_idler, target_cone, scratch)
            if C[C_CONE_DIRECTION] * (cone + drag) < STALL_FRACTION * P[P_CONE] * fraction * ratio:
                return _finish(C, t, NO_SYNCHRONISATION, STALL_REASON)
        return _finish(C, t, TIMEOUT, 8)
    if phase == NEUTRAL:
        C[C_SHIFT_START_SPEED] = y[OMEGA]
        return _enter(FREE_TRAVEL, t, y, C)
    if phase == FREE_TRAVEL:
        return _enter(RING_ROTATION, t, y, C)
    if phase == RING_ROTATION:
        if guard == 1:
            # The ring is at its blocking position before the sleeve reaches its chamfers: the
            # sleeve travels on (the lightly loaded cone's torque is neglected, as the ring's).
            C[C_RING_BLOCKED] = 1.0
            return RING_ROTATION
        compliant = P[P_RING_STIFFNESS] > 0.0
        if compliant and C[C_RING_LANDINGS] > 0.0:  # landing again after a bounce: the contact takes it again
            _ring_touch_down(P, C)
            return _enter(SPEED_MATCHING, t, y, C)
        if P[P_INDEX] > P[P_CONE] * friction_ratio(slip, fraction, P):  # eq 16 at the mu of the moment; the force
            return _finish(C, t, NO_BLOCKING, 5)  # cancels but for the contact pressure's share in mu
        if compliant:  # the sleeve touches the ring's chamfers: the contact's force takes it from here
            _ring_touch_down(P, C)
        else:
            C[C_RING_IMPACT_ENERGY] = 0.5 * P[P_MASS] * y[V] * y[V]
            y[V] = 0.0
        drag = drag_torque_call(y[OMEGA], 0.0, False, film, P, kind, dk, dc, params, on_idler, target_cone, scratch)
        if slip > 0.0 or (slip == 0.0 and drag > 0.0):
            direction = -1.0
        else:
            direction = 1.0
        C[C_CONE_DIRECTION] = direction
        C[C_SLIP_MATCH_START] = slip
        C[C_MATCH_START_SPEED] = y[OMEGA]
        C[C_PEAK_POWER] = P[P_CONE] * fraction * friction_ratio(slip, fraction, P) * abs(slip)
        # The torque toward synchronism grows with the force (the mesh loses less than it carries; a friction law's
        # pressure term lowers mu far less than the force raises it): a stall at the largest force the actuator
        # will still reach is a stall for the rest of the run. cone: at cone_friction, the scans' samples scale it.
        ahead = largest_force_fraction_ahead(t, P)
        cone = direction * P[P_CONE] * ahead
        entry_cone = cone_torque_at(cone, slip, ahead, P)
        drag = drag_torque_call(y[OMEGA], entry_cone, False, film, P, kind, dk, dc, params, on_idler, target_cone,
                                scratch)
        C[C_PEAK_DRAG] = abs(drag)
        if dynamic:
            # The drag depends on the film as well as the speed, and the film moves: a stall is certain at the
            # entry only where no film state from a dry to a full gap would let the speeds match
            # (_certain_stall); else the time limit decides (STALL_FRACTION).
            if direction * (entry_cone + drag) <= 0.0 and _certain_stall(y[OMEGA], direction, cone, ahead, P, C, kind, dk,
                                                                         dc, params, on_idler, target_cone, scratch):
                return _finish(C, t, NO_SYNCHRONISATION, STALL_REASON)
            C[C_SCAN_PEAK] = np.nan
            C[C_SCAN_CONE] = cone
            C[C_PEAK_DRAG] = 0.0  # the steps' largest from here (observe)
            return _enter(SPEED_MATCHING, t, y, C)
        if direction * (entry_cone + drag) <= 0.0:
            return _finish(C, t, NO_SYNCHRONISATION, STALL_REASON)
        stall, peak = _stall_speed(y[OMEGA], direction, cone, ahead, drag, P, kind, dk, dc, params, on_idler,
                                   target_cone, scratch)
        if np.isfinite(stall):
            C[C_PEAK_DRAG] = _peak_drag(y[OMEGA], stall, cone, ahead, P, kind, dk, dc, params, on_idler, target_cone,
                                        scratch)
            return _finish(C, t, NO_SYNCHRONISATION, STALL_REASON)
        # The exit samples the peak drag from this speed (C_MATCH_START_SPEED): the scan's samples, to the bit.
        C[C_SCAN_PEAK] = peak
        C[C_SCAN_CONE] = cone
        return _enter(SPEED_MATCHING, t, y, C)
    if phase == SPEED_MATCHING and guard == 3:
        return _ring_contact_event(t, y, P, C)
    if phase == SPEED_MATCHING:
        if C[C_RING_CONTACT] != 0.0:  # synchronism before the ring contact settled: the rigid IV takes over here
            _end_ring_contact(y, P, C)
        direction = C[C_CONE_DIRECTION]
        y[OMEGA] = P[P_SLEEVE_SPEED]  # the guard located slip = 0
        index = P[P_INDEX] * fraction  # the static cone and index torques at the force of this instant
        drag = drag_torque_call(y[OMEGA], direction * index, False, film, P, kind, dk, dc, params, on_idler, target_cone,
                           scratch)
        if abs(drag) > P[P_CONE_STATIC] * fraction * static_friction_ratio(fraction, P) and direction * drag < 0.0:
            return _finish(C, t, BLOCK_OUT, 3)
        if index + direction * drag <= 0.0:
            return _finish(C, t, BLOCK_OUT, 2)
        C[C_DIRECTION] = direction
        return _enter(UNBLOCKING, t, y, C)
    if phase == UNBLOCKING:
        if guard == 2:
            return _finish(C, t, BLOCK_OUT, 4)
        return _enter(TO_DOG, t, y, C)
    if phase == TO_DOG:
        C[C_MAX_SLIP_AFTER] = max(C[C_MAX_SLIP_AFTER], abs(slip))
        if C[C_DOG_CONTACT_SEEN] == 0.0:
            # The tooth tips reach the apex station: the alignment is dog_alignment here.
            C[C_DOG_CONTACT_SEEN] = 1.0
            C[C_SLIP_DOG] = slip
            C[C_THETA_CONTACT] = y[THETA]
            if abs(slip) > P[P_CLASH_SLIP]:
                return _finish(C, t, CLASH, 6)
            # The tip flies on over the chamfer zone; if it is on the flank and moving into it
            # already (tip on tip), the entry check lands it at once.
            return _enter(TO_DOG, t, y, C)
        return _land_on_dog_teeth(t, y, P, C)
    if phase == DOG_INDEXING:
        C[C_MAX_SLIP_AFTER] = max(C[C_MAX_SLIP_AFTER], abs(slip))
        if guard == 4:  # the tip's sliding velocity along the flank passed zero: it slides on the other way or sticks
            cone, _ = cone_and_index(phase, P, C, fraction, slip)
            drag = drag_torque_call(y[OMEGA], cone, True, film, P, kind, dk, dc, params, on_idler, target_cone, scratch)
            return _slide_reversal(t, y, P, C, drag)
        if P[P_DOG_STIFFNESS] > 0.0 and guard != 0:
            nxt = _compliant_contact_event(guard, t, y, P, C)
            if nxt >= 0:
                return nxt
        if guard == 1:
            return _lock(t, y, P, C, bool(False))
        # Pushed back over the apex: the tip is on the apex. Where the neighbouring flank falls away
        # faster than the sleeve follows, the sleeve flies free (phase V) until it lands again; else
        # the entry check lands it on that flank at once.
        C[C_CONTACTS] += 1.0
        if C[C_CONTACTS] > MAX_APEX_CROSSINGS:
            return _finish(C, t, CLASH, 7)
        return _enter(TO_DOG, t, y, C)
    return _finish(C, t, ENGAGED, 1)


#: Samples of the drag over speed matching's speed interval, its ends included (the peak drag metric).
PEAK_SAMPLES = 65


@numba.njit(cache=True)
def _sample_speed(omega_start, omega_end, i):
    """Speed of sample ``i`` of ``PEAK_SAMPLES`` evenly spaced from ``omega_start`` to ``omega_end`` [rad/s]."""
    return omega_start + (omega_end - omega_start) * i / (PEAK_SAMPLES - 1)


@numba.njit(cache=True)
def _stall_speed(omega_start, direction, cone, fraction, entry_drag, P, kind, dk, dc, params, on_idler, target_cone,
                 scratch):
    """The first sampled speed short of synchronism where the drag stalls speed matching, and the peak drag.

    In phase III the torque on the gear, cone plus drag, depends on its speed alone: the speed is a
    one-dimensional autonomous motion, which cannot pass a speed where the net torque toward
    synchronism vanishes. Where that torque is not positive at one of the ``PEAK_SAMPLES - 2``
    interior points from ``omega_start`` to the sleeve speed, the speeds can never match: the run is
    a stall (reason 9) decided at the phase's entry instead of at the time limit. A stall between two
    samples, or between the last one and synchronism, is still found at the time limit
    (:data:`STALL_FRACTION`). ``cone`` is the signed cone torque at ``cone_friction`` and the force ``fraction``
    the stall is judged at (each sample takes the friction of its slip, :func:`cone_torque_at`) and
    ``entry_drag`` the drag at ``omega_start`` with it [N m].

    Returns ``(stall speed [rad/s], NaN)`` at a stall, else ``(NaN, peak)``: ``peak`` the largest |drag|
    over the samples and both ends, which are :func:`_peak_drag`'s from ``omega_start`` to the sleeve
    speed [N m] (one more evaluation, at the last one), taken in its order.
    """
    sleeve = P[P_SLEEVE_SPEED]
    peak = max(0.0, abs(entry_drag))
    for i in range(1, PEAK_SAMPLES - 1):
        omega = _sample_speed(omega_start, sleeve, i)
        torque = cone_torque_at(cone, omega - sleeve, fraction, P)
        drag = drag_torque_call(omega, torque, False, np.nan, P, kind, dk, dc, params, on_idler, target_cone, scratch)
        if direction * (torque + drag) <= 0.0:
            return omega, np.nan
        peak = max(peak, abs(drag))
    last = _sample_speed(omega_start, sleeve, PEAK_SAMPLES - 1)
    drag = drag_torque_call(last, cone_torque_at(cone, last - sleeve, fraction, P), False, np.nan, P, kind, dk, dc,
                            params, on_idler, target_cone, scratch)
    return np.nan, max(peak, abs(drag))


@numba.njit(cache=True)
def _certain_stall(omega_start, direction, cone, fraction, P, C, kind, dk, dc, params, on_idler, target_cone, scratch):
    """Whether speed matching stalls whatever the open clutch's film does: at one of the samples of
    :func:`_stall_speed` from ``omega_start`` to the sleeve speed (both ends included) the net torque toward
    synchronism is not positive with the film at either bound, a dry gap or a full one (the clutch's drag has
    the sign of its slip and grows with its film, so one of the two bounds the torque from above).
    """
    full = full_film(params, int(C[C_FILM_ROW]))
    sleeve = P[P_SLEEVE_SPEED]
    for i in range(PEAK_SAMPLES):
        omega = _sample_speed(omega_start, sleeve, i)
        torque = cone_torque_at(cone, omega - sleeve, fraction, P)
        dry = direction * (torque + drag_torque_call(omega, torque, False, 0.0, P, kind, dk, dc, params, on_idler,
                                                     target_cone, scratch))
        wet = direction * (torque + drag_torque_call(omega, torque, False, full, P, kind, dk, dc, params, on_idler,
                                                     target_cone, scratch))
        if max(dry, wet) <= 0.0:
            return True
    return False


@numba.njit(cache=True)
def _peak_drag(omega_start, omega_end, cone, fraction, P, kind, dk, dc, params, on_idler, target_cone, scratch):
    """Largest |drag| over speed matching [N m].

    In phase III the drag depends on the speed alone, and the speed moves monotonically from
    ``omega_start`` to ``omega_end``; sampling that interval (not the integrator's steps) makes
    the peak the same whichever integrator ran. ``cone``: the signed cone torque at ``cone_friction`` and the
    force ``fraction``, each sample's at the friction of its slip (:func:`cone_torque_at`).
    """
    peak = 0.0
    sleeve = P[P_SLEEVE_SPEED]
    for i in range(PEAK_SAMPLES):
        omega = _sample_speed(omega_start, omega_end, i)
        peak = max(peak, abs(drag_torque_call(omega, cone_torque_at(cone, omega - sleeve, fraction, P), False, np.nan,
                                              P, kind, dk, dc, params, on_idler, target_cone, scratch)))
    return peak


@numba.njit(cache=True)
def observe(phase, t, y, dy, drag, P, C):
    """Per-step bookkeeping (``dy`` the state's rate at ``(t, y)``): the largest slip after unblocking,
    the largest cone friction power and ring-chamfer contact force in III and the largest dog-chamfer contact force
    in VI."""
    if phase == TO_DOG or phase == DOG_INDEXING:
        C[C_MAX_SLIP_AFTER] = max(C[C_MAX_SLIP_AFTER], abs(y[OMEGA] - P[P_SLEEVE_SPEED]))
    if phase == SPEED_MATCHING:
        fraction = force_fraction(t, P)
        pressing = fraction
        if C[C_RING_CONTACT] != 0.0:  # the compliant ring contact presses the cone
            force = ring_contact_force(y, P)
            pressing = force / P[P_FORCE]  # signed, as rhs's cone and work integrand: the pull's power is negative
        else:  # the rigid III: the sleeve stands on the ring, which carries the actuator's force
            force = P[P_FORCE] * fraction
        if not force <= C[C_RING_PEAK_FORCE]:  # NaN before the first
            C[C_RING_PEAK_FORCE] = force
        slip = y[OMEGA] - P[P_SLEEVE_SPEED]
        C[C_PEAK_POWER] = max(C[C_PEAK_POWER], P[P_CONE] * pressing * friction_ratio(slip, abs(pressing), P) * abs(slip))
        if C[C_FILM_ROW] >= 0.0:  # the drag is not a function of the speed alone: the steps' largest
            C[C_PEAK_DRAG] = max(C[C_PEAK_DRAG], abs(drag))
    elif phase == DOG_INDEXING:
        force = sleeve_contact_force(phase, t, y, dy, P)
        if not force <= C[C_DOG_PEAK_FORCE]:  # NaN before the first
            C[C_DOG_PEAK_FORCE] = force


#: Absolute tolerance of the film state r_f^2 [m^2]: 1e-12 of a 0.1 m friction radius squared.
FILM_ATOL = 1e-14


@numba.njit(cache=True)
def absolute_tolerances(sleeve_speed, energy_scale):
    """Absolute tolerances of the state components (order of :data:`N_STATE`).

    The three quadratures (cone work, ``∫ drag dt``, ``∫ slip drag dt``) feed nothing back, and a
    tolerance far below what their metrics need only makes the step controller chase the kinks of
    the drag curves (bearing thresholds, the clutch film's edge); theirs scale with the
    engagement's energy, ``energy_scale`` = ½ I slip² at the start [J].
    """
    speed_scale = max(abs(sleeve_speed), 1.0)
    energy = 1e-9 * max(energy_scale, 1e-3)
    atol = np.empty(N_STATE)
    atol[X] = 1e-12
    atol[V] = 1e-10
    atol[OMEGA] = 1e-12 * speed_scale
    atol[THETA] = 1e-12
    atol[WORK] = energy
    atol[DRAG_INT] = energy / speed_scale
    atol[SLIP_DRAG_INT] = energy
    atol[FILM] = FILM_ATOL
    return atol
