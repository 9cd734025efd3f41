"""The open clutch's oil at a shift: its flow over time, its film, and the drag an idling engine carries.

A pack's cooling strategy (:class:`dctsync.clutch_sections.CoolingStrategy`) gives the flow an open pack gets
at each oil temperature; a shift may change it over time (``flow_changes``: a cut before the shift, the
cooling of a clutch that was just released), and the ``corrected`` model integrates the film each gap holds
(:func:`dctsync.drag.clutch_film_time_constant`). This module checks those operating inputs once, where they
enter (:func:`flow_schedule`, :func:`initial_film_state`), writes them into the engine's parameter vector
(:func:`film_slots`), and reads the film back out for people (:func:`film_columns`, :func:`film_summary`).

:func:`idle_drag` is the load both open packs put on an idling engine with the vehicle at rest and gears
preselected (both input shafts held): the everyday check of a clutch model against cold oil.
"""

from __future__ import annotations

import math

import numpy as np

from dctsync import _validation as check
from dctsync.drag.clutch_film_dynamics import clutch_film_time_constant, clutch_oil_fraction
from dctsync.drag.clutch_flow_limited import _clutch_supply_radius_squared_kernel
from dctsync.drag.clutch_pack import clutch_pack_drag
from dctsync.engine import model as hybrid
from dctsync.reflection import CLUTCH as _CLUTCH_KIND
from dctsync.reflection import RPM, corrected_clutch_row, steady_film
from dctsync.transmission import CLUTCH_OF_SHAFT, Transmission

L_MIN = 1.0 / 60000.0  # m^3/s per L/min
#: Initial film states a shift may start from: its steady state, a full gap, a dry gap.
INITIAL_FILMS = ("steady", "full", "empty")
#: Range of a flow change's time relative to the shift's start [s].
FLOW_CHANGE_TIMES_S = (-60.0, 10.0)
#: The open clutches as the first reproduction assumed them, for :meth:`Transmission.with_values`: a steady full
#: cooling flow of 1 L/min at every temperature, smooth plates, a film that answers at once. Issue 20 found
#: this wrong for cold oil (an idling car would carry ~150 N m of drag at 0 °C); the reproduction keeps it for
#: the ``paper`` variant, whose printed equations know no strategy (docs/reproduction.md).
FIRST_REPRODUCTION_CLUTCHES = {"clutches.*.cooling": {"open_flow_l_min": 1.0, "temperature_law": "constant"},
                               "clutches.*.grooves": {"pattern": "none"}, "clutches.*.film": "steady"}


def _flow_range():
    return Transmission.plausible_range("clutches.odd.cooling.open_flow_l_min")


def check_open_flow(value, name: str = "open_flow_l_min") -> float:
    """An open pack's flow [L/min] inside the cooling strategy's plausible range, or ``ValueError``."""
    low, high = _flow_range()
    return float(check.in_range(name, value, low, high, "L/min"))


def flow_schedule(flow_changes, name: str = "flow_changes") -> tuple[tuple[float, float], ...]:
    """``flow_changes`` checked: ``((time_s, flow_l_min), ...)``, at most :data:`MAX_FLOW_POINTS`, times
    increasing strictly inside :data:`FLOW_CHANGE_TIMES_S` (relative to the shift's start), flows inside the
    cooling strategy's range."""
    if flow_changes is None:
        return ()
    try:
        changes = [tuple(change) for change in flow_changes]
    except TypeError:
        raise ValueError(f"{name} = {flow_changes!r}: must be a sequence of (time_s, flow_l_min) pairs") from None
    if len(changes) > hybrid.MAX_FLOW_POINTS:
        raise ValueError(f"{name} has {len(changes)} changes: at most {hybrid.MAX_FLOW_POINTS}")
    checked = []
    for index, change in enumerate(changes):
        where = f"{name}[{index}]"
        if len(change) != 2:
            raise ValueError(f"{where} = {change!r}: must be a (time_s, flow_l_min) pair")
        time_s = float(check.in_range(f"{where} time_s", change[0], *FLOW_CHANGE_TIMES_S, "s"))
        flow = check_open_flow(change[1], f"{where} flow_l_min")
        if checked and not time_s > checked[-1][0]:
            raise ValueError(f"{where} time_s = {time_s:g}: must be later than the change before it "
                             f"({checked[-1][0]:g} s); changes come in time order")
        checked.append((time_s, flow))
    return tuple(checked)


def open_pack(transmission: Transmission, target_gear: int):
    """``(name, Clutch)`` of the pack that is open while ``target_gear`` is synchronised."""
    name = CLUTCH_OF_SHAFT[transmission.gear(target_gear).input_shaft]
    return name, transmission.clutches[name]


def film_is_dynamic(transmission: Transmission, target_gear: int) -> bool:
    """Whether the engine integrates the open pack's film in time for ``target_gear`` (``corrected``, ``dynamic``)."""
    return transmission.model_variant == "corrected" and open_pack(transmission, target_gear)[1].film == "dynamic"


def initial_film_state(transmission: Transmission, target_gear: int, initial_film: str) -> float:
    """The engine's initial film slot for ``initial_film`` (:data:`INITIAL_FILMS`): -1 (steady), r_o^2 or 0 [m^2]."""
    if initial_film not in INITIAL_FILMS:
        raise ValueError(f"initial_film = {initial_film!r}: must be one of {', '.join(INITIAL_FILMS)}")
    if initial_film == "steady":
        return -1.0
    if not film_is_dynamic(transmission, target_gear):
        raise ValueError(f"initial_film = {initial_film!r}: only a film that fills and drains in time starts away from "
                         "its steady state (model_variant = 'corrected' and the open pack's film = 'dynamic')")
    outer = open_pack(transmission, target_gear)[1].outer_radius_mm / 1000.0
    return outer * outer if initial_film == "full" else 0.0


def film_slots(P: np.ndarray, changes: tuple, initial_film: float) -> None:
    """Write the flow schedule (``((time_s, flow_l_min), ...)`` from :func:`flow_schedule`) and the initial film
    slot into the engine's parameter vector ``P`` (its start time: the first change when that is before 0)."""
    P[..., hybrid.P_START_TIME] = min([0.0] + [time_s for time_s, _ in changes])
    P[..., hybrid.P_INITIAL_FILM] = initial_film
    P[..., hybrid.P_FLOW_POINTS] = len(changes)
    for k, (time_s, flow) in enumerate(changes):
        P[..., hybrid.P_FLOW_TIMES + k] = time_s
        P[..., hybrid.P_FLOW_RATES + k] = flow * L_MIN


def pack_flows_l_min(P: np.ndarray, times: np.ndarray, start_flow_l_min: float) -> np.ndarray:
    """Flow to the open pack at each of ``times`` [L/min] by the schedule in ``P`` (``start_flow_l_min`` before it)."""
    flows = np.full(np.shape(times), float(start_flow_l_min))
    for k in range(int(P[hybrid.P_FLOW_POINTS])):
        flows[np.asarray(times) >= P[hybrid.P_FLOW_TIMES + k]] = P[hybrid.P_FLOW_RATES + k] / L_MIN
    return flows


def film_states(model, C: np.ndarray, states: np.ndarray) -> np.ndarray:
    """The open clutch's film state r_f^2 at each recorded row [m^2]: the integrated one, or the steady one of a
    film held steady at each row's speed; NaN for the ``paper`` variant (Yuan's film has no such state)."""
    omega = states[:, hybrid.OMEGA]
    if C[hybrid.C_FILM_ROW] >= 0.0:
        return states[:, hybrid.FILM].copy()
    row = corrected_clutch_row(model.table, model.kind.shape[0])
    if row < 0:
        return np.full(omega.shape, np.nan)
    return np.array([steady_film(float(w), np.nan, model.table, row) for w in omega])


def film_columns(model, transmission: Transmission, P: np.ndarray, C: np.ndarray, times: np.ndarray,
                 states: np.ndarray, start_flow_l_min: float) -> dict:
    """Trace columns of the open clutch: its flow [L/min], its full film's reach [mm] and its oil share [-]."""
    _, clutch = open_pack(transmission, model.target_gear)
    films = film_states(model, C, states)
    inner, outer = clutch.inner_radius_mm / 1000.0, clutch.outer_radius_mm / 1000.0
    known = np.isfinite(films)
    radius = np.full(films.shape, np.nan)
    share = np.full(films.shape, np.nan)
    if known.any():
        radius[known] = np.sqrt(np.clip(films[known], inner * inner, outer * outer)) * 1000.0
        share[known] = clutch_oil_fraction(films[known], inner, outer)
    return {"open_clutch_flow_l_min": pack_flows_l_min(P, times, start_flow_l_min),
            "open_clutch_film_radius_mm": radius, "open_clutch_oil_fraction": share}


def open_clutch_state(model, transmission: Transmission, target_speed: float, film: float = math.nan,
                      flow_l_min: float | None = None) -> dict:
    """The open clutch's oil at target speed ``target_speed`` [rad/s], JSON-ready.

    ``pack`` (odd/even), ``film`` (``dynamic``, ``steady`` or ``paper``: Yuan's film of the printed equations),
    ``grooves`` (the pattern), ``flow_l_min`` (``flow_l_min``, else the flow ``model`` was built with), the
    ``oil_fraction`` of its gaps (:func:`dctsync.drag.clutch_oil_fraction`) in the film state ``film`` [m^2] or,
    NaN, the steady film at that speed (None for the paper variant), and the film's time constant there [s].
    """
    name, clutch = open_pack(transmission, model.target_gear)
    mode = clutch.film if transmission.model_variant == "corrected" else "paper"
    row = corrected_clutch_row(model.table, model.kind.shape[0])
    share, tau = None, None
    if row >= 0:
        state = film if math.isfinite(film) else steady_film(float(target_speed), np.nan, model.table, row)
        share = float(clutch_oil_fraction(state, clutch.inner_radius_mm / 1000.0, clutch.outer_radius_mm / 1000.0))
        oil = transmission.fluid_model.properties(model.temperature_c)
        pumping, _, capacity = clutch.groove_factors()
        slip = model.target_ratio * float(target_speed) - model.engine_speed
        tau = float(clutch_film_time_constant(slip, clutch.inner_radius_mm / 1000.0, clutch.clearance_mm / 1000.0,
                                              oil.density, oil.dynamic_viscosity, model.engine_speed, pumping, capacity))
        tau = tau if math.isfinite(tau) else None
    clutch_rows = np.flatnonzero(model.kind == _CLUTCH_KIND)  # its element row holds the pack flow [m^3/s] in column 4
    table_flow = float(model.params[clutch_rows[0], 4]) / L_MIN if clutch_rows.size else math.nan
    return {"pack": name, "film": mode, "grooves": clutch.grooves.pattern,
            "flow_l_min": float(table_flow if flow_l_min is None else flow_l_min), "oil_fraction": share,
            "film_time_constant_s": tau}


def film_summary(model, transmission: Transmission, P: np.ndarray, C: np.ndarray, initial_speed: float,
                 final_state: np.ndarray, start_flow_l_min: float, changes: tuple) -> dict:
    """What a person needs to know of the open clutch's oil in one shift, JSON-ready.

    :func:`open_clutch_state` at the start (its ``oil_fraction`` as ``oil_fraction_start``, the flow the shift
    starts with), the ``flow_changes``, and the oil share at the end (``oil_fraction_end``).
    """
    start_film = _initial_film_value(model, P, C, initial_speed)
    state = open_clutch_state(model, transmission, initial_speed, start_film, start_flow_l_min)
    end = np.asarray(final_state, dtype=float)
    end_film = end[hybrid.FILM] if C[hybrid.C_FILM_ROW] >= 0.0 else math.nan
    state_end = open_clutch_state(model, transmission, end[hybrid.OMEGA], end_film, start_flow_l_min)
    return {"pack": state["pack"], "film": state["film"], "grooves": state["grooves"], "flow_l_min": state["flow_l_min"],
            "flow_changes": [{"time_s": t, "flow_l_min": q} for t, q in changes],
            "oil_fraction_start": state["oil_fraction"], "oil_fraction_end": state_end["oil_fraction"],
            "film_time_constant_s": state["film_time_constant_s"]}


def _initial_film_value(model, P, C, initial_speed):
    if C[hybrid.C_FILM_ROW] < 0.0:
        return math.nan
    if P[hybrid.P_INITIAL_FILM] >= 0.0:
        return float(P[hybrid.P_INITIAL_FILM])
    return float(steady_film(float(initial_speed), np.nan, model.table, int(C[hybrid.C_FILM_ROW])))


# ----------------------------------------------------------------------------- the idling engine


def idle_drag(transmission: Transmission, temperature_c: float, engine_speed_rpm: float | None = None,
              open_flow_l_min: float | None = None) -> dict:
    """Drag of both open packs on an idling engine, the vehicle at rest with gears preselected [N m].

    Both input shafts are held (by the preselected gears and the braked wheels) while the clutch drum turns
    at the engine's idle speed, so each pack slips at the full engine speed with one plate set at rest. After
    a long idle the films are steady: each pack's drag is :func:`dctsync.drag.clutch_pack_drag` of its model
    variant with the open flow of its cooling strategy at ``temperature_c`` (or ``open_flow_l_min``).

    Parameters
    ----------
    transmission : Transmission
    temperature_c : float
        Oil temperature [°C].
    engine_speed_rpm : float, optional
        Engine speed [rpm]; the transmission's ``engine.idle_speed_rpm`` when omitted.
    open_flow_l_min : float, optional
        The flow of each open pack [L/min] instead of its strategy's.

    Returns
    -------
    dict
        ``{"odd_nm", "even_nm", "total_nm", "engine_speed_rpm", "temperature_c", "odd_flow_l_min",
        "even_flow_l_min", "odd_oil_fraction", "even_oil_fraction"}`` (the oil shares None for the paper variant).
    """
    transmission.check_temperature(temperature_c)
    speed = transmission.engine.idle_speed_rpm if engine_speed_rpm is None else engine_speed_rpm
    low, high = Transmission.plausible_range("engine.idle_speed_rpm")
    speed = float(check.in_range("engine_speed_rpm", speed, low, transmission.engine.max_speed_rpm, "rpm"))
    if open_flow_l_min is not None:
        open_flow_l_min = check_open_flow(open_flow_l_min)
    oil = transmission.fluid_model.properties(float(temperature_c))
    mist = transmission.gear_medium.dynamic_viscosity
    drum = speed * RPM
    out = {"engine_speed_rpm": speed, "temperature_c": float(temperature_c)}
    total = 0.0
    for name in ("odd", "even"):
        clutch = transmission.clutches[name]
        flow = clutch.cooling.open_flow(float(temperature_c), transmission.fluid_model) if open_flow_l_min is None \
            else open_flow_l_min
        pumping, shear, _ = clutch.groove_factors()
        ri, ro, h = clutch.inner_radius_mm / 1000.0, clutch.outer_radius_mm / 1000.0, clutch.clearance_mm / 1000.0
        # plates on the held shaft at rest, the drum's at engine speed: the slip is the drum's, seen from the plates
        torque = float(clutch_pack_drag(drum, ri, ro, h, clutch.n_interfaces, flow * L_MIN, oil.density,
                                        oil.dynamic_viscosity, oil.surface_tension, math.radians(clutch.contact_angle_deg),
                                        mist, 0.0, transmission.model_variant, pumping, shear))
        share = None
        if transmission.model_variant == "corrected":
            rq2 = _supply_radius_squared(drum, ri, h, flow * L_MIN / clutch.n_interfaces, oil, pumping)
            share = float(clutch_oil_fraction(min(rq2, ro * ro) if math.isfinite(rq2) else ro * ro, ri, ro))
        out[f"{name}_nm"] = torque
        out[f"{name}_flow_l_min"] = float(flow)
        out[f"{name}_oil_fraction"] = share
        total += torque
    out["total_nm"] = total
    return out


def _supply_radius_squared(slip, inner, clearance, flow_per_gap, oil, pumping):
    return float(_clutch_supply_radius_squared_kernel(slip, inner, clearance, flow_per_gap, oil.density,
                                                      oil.dynamic_viscosity, 0.0, pumping))


__all__ = ["INITIAL_FILMS", "FIRST_REPRODUCTION_CLUTCHES", "open_clutch_state", "check_open_flow", "flow_schedule", "initial_film_state", "film_slots", "film_columns",
           "film_summary", "idle_drag", "film_is_dynamic", "open_pack"]
