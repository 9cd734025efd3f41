"""Tests of dctsync.reflection: drags reflected to the target idler, modes, free-wheeling speed."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dctsync.drag import bearing_drag_harris, windage_drag_diab
from dctsync.reflection import (
    ABSOLUTE_COMPONENTS,
    BEARING,
    CONE_FILM,
    COMPONENTS,
    RELATIVE_COMPONENTS,
    RPM,
    NoEquilibriumError,
    ShiftDragModel,
    breakdown,
    build_drag_model,
    drag_at_synchroniser,
    free_wheel_speed_rpm,
    solve_free_wheel,
)
from dctsync.transmission import TransmissionError, reference_transmission

SHIFTS = ("4-3", "3-4", "2-1", "5-6")
TEMPERATURES = (0.0, 40.0, 60.0)
OUTPUT_SPEED = 1500.0 * RPM  # sleeve speed of the paper's 3-4 upshift [rad/s]


def _model(transmission, shift, temperature_c=40.0, components=None, output_speed=OUTPUT_SPEED):
    engaged, target = transmission.shift_pair(shift)
    return build_drag_model(transmission, target, engaged, output_speed, temperature_c, components)


def _oil(transmission, temperature_c):
    return transmission.fluid_model.properties(temperature_c)


idler_speeds = st.floats(min_value=5.0, max_value=600.0, allow_nan=False)


# ----------------------------------------------------------------------------- reflection


@settings(max_examples=30, deadline=None)
@given(idler_speeds, st.sampled_from(SHIFTS))
def test_support_bearing_reflects_by_shaft_over_idler_speed(target_speed, shift):
    reference = reference_transmission()
    model = _model(reference, shift, components=["support_bearings"])
    target = reference.gear(model.target_gear)
    (bearing,) = [b for b in reference.bearings if target.input_shaft in b.between and "housing" in b.between]
    assert model.names == [bearing.name]  # the open shaft's support bearing only
    shaft_speed = target.ratio * target_speed  # open input shaft turns ratio x the idler
    f0, f1 = bearing.coefficients
    source = bearing_drag_harris(shaft_speed, _oil(reference, 40.0).kinematic_viscosity,
                                 bearing.pitch_diameter_mm / 1000, f0, bearing.load_n, f1)
    reflected = breakdown(model, target_speed).elements_nm[bearing.name]
    # spec §2: C at the part is C * omega_part / omega_target at the idler, opposing the motion.
    assert reflected == pytest.approx(-source * shaft_speed / target_speed, rel=1e-12)
    # Power balance: reflected torque x idler speed = source torque x part speed.
    assert reflected * target_speed == pytest.approx(-source * shaft_speed, rel=1e-12)


@settings(max_examples=30, deadline=None)
@given(idler_speeds, st.sampled_from(SHIFTS), st.sampled_from(TEMPERATURES))
def test_open_shaft_pinion_windage_reflects_by_shaft_over_idler_speed(target_speed, shift, temperature_c):
    reference = reference_transmission()
    model = _model(reference, shift, temperature_c, components=["windage"])
    target = reference.gear(model.target_gear)
    density, kinematic_viscosity = reference.gear_medium.properties(_oil(reference, temperature_c).density)
    elements = breakdown(model, target_speed).elements_nm
    pinions = [gear for gear in reference.gears if gear.input_shaft == target.input_shaft]
    assert len(pinions) == 3
    for gear in pinions:
        shaft_speed = target.ratio * target_speed
        source = windage_drag_diab(shaft_speed, gear.pinion_pitch_radius, gear.face_width_mm / 1000, gear.pinion_teeth,
                                   gear.transverse_pressure_angle, gear.pinion_addendum_coefficient,
                                   density, kinematic_viscosity,
                                   tooth_coefficient=reference.gear_medium.windage_tooth_coefficient)
        reflected = elements[f"windage G{gear.number} pinion"]
        assert reflected == pytest.approx(-source * shaft_speed / target_speed, rel=1e-12)
        assert reflected * target_speed == pytest.approx(-source * shaft_speed, rel=1e-12)


@settings(max_examples=20, deadline=None)
@given(idler_speeds, st.sampled_from(SHIFTS))
def test_other_idler_windage_reflects_by_its_speed_ratio(target_speed, shift):
    reference = reference_transmission()
    # An idler on the open shaft that is not the target turns target.ratio / gear.ratio x the target.
    model = _model(reference, shift, components=["windage"])
    target = reference.gear(model.target_gear)
    density, kinematic_viscosity = reference.gear_medium.properties(_oil(reference, 40.0).density)
    elements = breakdown(model, target_speed).elements_nm
    for gear in reference.gears:
        if gear.input_shaft != target.input_shaft:
            continue
        idler_speed = target_speed * target.ratio / gear.ratio
        source = windage_drag_diab(idler_speed, gear.wheel_pitch_radius, gear.face_width_mm / 1000, gear.wheel_teeth,
                                   gear.transverse_pressure_angle, gear.wheel_addendum_coefficient,
                                   density, kinematic_viscosity,
                                   tooth_coefficient=reference.gear_medium.windage_tooth_coefficient)
        reflected = elements[f"windage G{gear.number} wheel"]
        assert reflected * target_speed == pytest.approx(-source * idler_speed, rel=1e-12)
        if gear.number == target.number:
            assert reflected == pytest.approx(-source, rel=1e-12)  # the target idler itself: k = 1


def test_idler_needle_bearing_turns_at_idler_minus_output_shaft_speed(reference):
    # spec §2: an idler needle bearing's speed is the idler's relative to its output shaft.
    model = _model(reference, "4-3", components=["idler_bearings"])
    target = reference.gear(model.target_gear)
    target_speed = 0.6 * model.sleeve_speed
    (bearing,) = [b for b in reference.bearings if f"idler_{target.number}" in b.between]
    f0, f1 = bearing.coefficients
    relative = target_speed - model.sleeve_speed  # the sleeve turns with the output shaft
    source = bearing_drag_harris(relative, _oil(reference, 40.0).kinematic_viscosity,
                                 bearing.pitch_diameter_mm / 1000, f0, bearing.load_n, f1)
    reflected = breakdown(model, target_speed).elements_nm[bearing.name]
    assert source < 0.0 and reflected > 0.0  # a slower idler is dragged up toward the output shaft
    assert reflected == pytest.approx(-source, rel=1e-12)


# ----------------------------------------------------------------------------- modes


@pytest.mark.parametrize("shift", SHIFTS)
@pytest.mark.parametrize("component", RELATIVE_COMPONENTS)
def test_relative_terms_change_sign_with_clutch_slip(reference, shift, component):
    model = _model(reference, shift, components=[component])
    offsets = np.array([0.02, 0.1, 0.3])
    below = breakdown(model, model.locked_speed * (1 - offsets))
    above = breakdown(model, model.locked_speed * (1 + offsets))
    assert np.all(below.clutch_slip_rpm > 0.0) and np.all(above.clutch_slip_rpm < 0.0)
    # Relative drags pull the open shaft toward engine speed: the sign of the slip.
    assert np.all(below.components_nm[component] > 0.0)
    assert np.all(above.components_nm[component] < 0.0)
    # Every relative term is odd in the slip (same |slip| on both sides at equal offsets), except the
    # corrected open clutch: its drum turns with the engine, and plates at engine + slip and
    # engine - slip pump the film out differently (docs/models.md). Yuan's (the paper variant),
    # driven by the slip alone, is odd.
    if component == "open_clutch":
        model = _model(reference.with_values({"model_variant": "paper"}), shift, components=[component])
        below = breakdown(model, model.locked_speed * (1 - offsets))
        above = breakdown(model, model.locked_speed * (1 + offsets))
    np.testing.assert_allclose(below.components_nm[component], -above.components_nm[component], rtol=1e-12)


@pytest.mark.parametrize("shift", SHIFTS)
@pytest.mark.parametrize("temperature_c", TEMPERATURES)
def test_relative_only_free_wheel_is_engine_speed_reflected(reference, shift, temperature_c):
    model = _model(reference, shift, temperature_c, components=RELATIVE_COMPONENTS)
    engaged, target = reference.shift_pair(shift)
    # omega_engine = ratio_engaged * omega_output(engaged); locked = omega_engine / ratio_target.
    final = reference.final_drive
    engaged_output = OUTPUT_SPEED / final[reference.gear(target).output_shaft] * final[reference.gear(engaged).output_shaft]
    expected = reference.gear(engaged).ratio * engaged_output / reference.gear(target).ratio
    assert model.locked_speed == pytest.approx(expected, rel=1e-14)
    assert solve_free_wheel(model) == pytest.approx(model.locked_speed, rel=1e-9)


@pytest.mark.parametrize("shift", SHIFTS)
def test_free_wheel_leaves_locked_speed_without_open_clutch(reference, shift):
    without_clutch = [name for name in COMPONENTS if name != "open_clutch"]
    model = _model(reference, shift, components=without_clutch)
    speed = solve_free_wheel(model)
    assert abs(speed / model.locked_speed - 1.0) > 0.01  # at least 1 % away (1.7-30 % here)


def test_modes_partition_the_components():
    assert set(RELATIVE_COMPONENTS) == {"open_clutch", "concentric_shafts", "intershaft_bearings"}
    assert set(RELATIVE_COMPONENTS) | set(ABSOLUTE_COMPONENTS) == set(COMPONENTS)
    assert not set(RELATIVE_COMPONENTS) & set(ABSOLUTE_COMPONENTS)


# ----------------------------------------------------------------------------- breakdown sums


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-200.0, 800.0, allow_nan=False), min_size=1, max_size=12),
       st.floats(-50.0, 50.0, allow_nan=False), st.sampled_from(SHIFTS), st.booleans())
def test_breakdown_sums_to_total(speeds, cone_torque, shift, target_cone_film):
    reference = reference_transmission()
    model = _model(reference, shift)
    result = breakdown(model, np.array(speeds), cone_torque, target_cone_film)
    total = result.total_nm
    scale = np.abs(np.array(list(result.elements_nm.values()))).sum(axis=0) + 1e-300
    for parts in (result.components_nm, result.modes_nm, result.elements_nm):
        summed = np.sum(list(parts.values()), axis=0)
        assert np.all(np.abs(summed - total) <= 1e-12 * scale)
    assert set(result.components_nm) == set(COMPONENTS)
    assert set(result.modes_nm) == {"absolute", "relative"}


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(-200.0, 800.0, allow_nan=False), min_size=2, max_size=8), st.sampled_from(SHIFTS))
def test_array_and_scalar_speeds_give_the_same_numbers(speeds, shift):
    reference = reference_transmission()
    model = _model(reference, shift)
    as_array = breakdown(model, np.array(speeds))
    assert as_array.total_nm.shape == (len(speeds),)
    for index, speed in enumerate(speeds):
        single = breakdown(model, speed)
        assert isinstance(single.total_nm, float)
        assert single.total_nm == as_array.total_nm[index]
        for name in COMPONENTS:
            assert single.components_nm[name] == as_array.components_nm[name][index]


def test_breakdown_keeps_a_2d_shape(reference):
    model = _model(reference, "4-3")
    speeds = np.linspace(50.0, 250.0, 6).reshape(2, 3)
    result = breakdown(model, speeds)
    assert result.total_nm.shape == (2, 3) and result.components_nm["windage"].shape == (2, 3)
    assert result.total_nm[1, 2] == breakdown(model, float(speeds[1, 2])).total_nm


def test_drag_at_synchroniser_equals_breakdown_of_built_model(reference):
    speeds_rpm = np.array([800.0, 1400.0, 2100.0])
    direct = drag_at_synchroniser(reference, 3, 4, target_speed_rpm=speeds_rpm, output_speed_rpm=1500.0,
                                  temperature_c=40.0, cone_torque_nm=5.0)
    built = breakdown(build_drag_model(reference, 3, 4, 1500.0 * RPM, 40.0), speeds_rpm * RPM, 5.0)
    np.testing.assert_array_equal(direct.total_nm, built.total_nm)


def test_target_cone_film_switch_removes_exactly_the_target_cones(reference):
    model = _model(reference, "4-3")
    on = breakdown(model, 100.0, target_cone_film=True)
    off = breakdown(model, 100.0, target_cone_film=False)
    assert on.elements_nm["cone film G3"] != 0.0 and off.elements_nm["cone film G3"] == 0.0
    assert on.elements_nm["cone film G1"] == off.elements_nm["cone film G1"] != 0.0


# ----------------------------------------------------------------------------- free-wheeling


@pytest.mark.parametrize("shift", SHIFTS)
@pytest.mark.parametrize("temperature_c", TEMPERATURES)
def test_free_wheel_residual_below_1e_9(reference, shift, temperature_c):
    model = _model(reference, shift, temperature_c)
    speed = solve_free_wheel(model)
    assert abs(breakdown(model, speed).total_nm) < 1e-9  # N m, the documented tolerance
    engaged, target = reference.shift_pair(shift)
    assert free_wheel_speed_rpm(reference, target, engaged, output_speed_rpm=OUTPUT_SPEED / RPM,
                                temperature_c=temperature_c) == pytest.approx(speed / RPM, rel=1e-15)


def _balance_points(model, cells=200_000):
    """Every sign change of the net drag over the model's bracket, by a fine scan [rad/s]."""
    low, high = model.equilibrium_bracket()
    speeds = np.linspace(low, high, cells + 1)
    signs = np.sign(breakdown(model, speeds).total_nm)
    changes = np.nonzero(signs[:-1] != signs[1:])[0]
    return 0.5 * (speeds[changes] + speeds[changes + 1])


@pytest.mark.parametrize("shift", SHIFTS)
@pytest.mark.parametrize("temperature_c", TEMPERATURES)
def test_free_wheel_is_a_stable_balance(reference, shift, temperature_c):
    # Sign convention: positive accelerates the target gear, so at a stable free-wheeling speed
    # the net drag is negative just above it and positive just below it.
    model = _model(reference, shift, temperature_c)
    speed = solve_free_wheel(model)
    offsets = np.geomspace(1e-3, 1.0, 20)  # rad/s
    assert np.all(breakdown(model, speed + offsets).total_nm < 0.0)
    assert np.all(breakdown(model, speed - offsets).total_nm > 0.0)


@pytest.mark.parametrize("shift", SHIFTS)
@pytest.mark.parametrize("temperature_c", TEMPERATURES)
def test_net_drag_positive_below_all_balances_and_negative_above(reference, shift, temperature_c):
    # Sign convention: positive accelerates the target gear. Below the lowest balance every drag
    # pushes the gear up, above the highest every drag pulls it down, through zero and negative
    # idler speeds; between balances the sign alternates (an odd number of balances).
    model = _model(reference, shift, temperature_c)
    balances = _balance_points(model)
    assert balances.size % 2 == 1
    offsets = np.geomspace(1e-2, 1500.0, 60)  # rad/s
    assert np.all(breakdown(model, balances[-1] + offsets).total_nm < 0.0)
    assert np.all(breakdown(model, balances[0] - offsets).total_nm > 0.0)
    middles = 0.5 * (balances[:-1] + balances[1:])
    signs = np.sign(np.atleast_1d(breakdown(model, middles).total_nm)) if middles.size else np.array([])
    assert np.all(signs == np.where(np.arange(middles.size) % 2 == 0, -1.0, 1.0))


@pytest.mark.parametrize("shift", SHIFTS)
@pytest.mark.parametrize("temperature_c", TEMPERATURES)
def test_free_wheel_is_the_balance_reached_from_zero_clutch_slip(reference, shift, temperature_c):
    # The Yuan clutch drag peaks at small slip and then falls, so absolute drags can win again
    # further from the locked speed: the net drag may balance at three speeds (2-1 at 40 °C with
    # the reference file). The free-wheeling speed is the first balance met from zero slip.
    model = _model(reference, shift, temperature_c)
    speed = solve_free_wheel(model)
    balances = _balance_points(model)
    push = np.sign(breakdown(model, model.locked_speed).total_nm)
    ahead = balances[(balances - model.locked_speed) * push > 0.0]
    nearest = ahead[np.argmin(np.abs(ahead - model.locked_speed))]
    assert speed == pytest.approx(nearest, abs=np.ptp(model.equilibrium_bracket()) / 200_000)  # one scan cell
    between = np.linspace(model.locked_speed, speed, 202)[1:-1]
    assert np.all(np.sign(breakdown(model, between).total_nm) == push)


def test_no_drag_at_all_has_no_equilibrium(reference):
    model = _model(reference, "4-3", components=[])
    assert model.kind.size == 0
    with pytest.raises(NoEquilibriumError, match="no drag acts"):
        solve_free_wheel(model)
    with pytest.raises(NoEquilibriumError):
        free_wheel_speed_rpm(reference, 3, 4, output_speed_rpm=1500.0, temperature_c=40.0, components=[])


def test_tooth_friction_alone_has_no_equilibrium(reference):
    # Unloaded (no cone torque, no idler drag) the mesh loses nothing: the net drag is zero at
    # every speed. Before the fix the solver returned the bracket's lower end as a "root".
    model = _model(reference, "4-3", components=["tooth_friction"])
    assert breakdown(model, np.array([-50.0, 10.0, 300.0])).total_nm.tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(NoEquilibriumError, match="no drag acts"):
        solve_free_wheel(model)


def _hand_model(kinds, dk, dc, params):
    rows = np.zeros((len(kinds), 11))
    for index, row in enumerate(params):
        rows[index, : len(row)] = row
    return ShiftDragModel(
        target_gear=3, engaged_gear=4, temperature_c=40.0, sleeve_speed=100.0, engine_speed=100.0,
        locked_speed=100.0, inertia=0.0143, target_ratio=1.0,
        kind=np.array(kinds, dtype=np.int64), dk=np.array(dk, dtype=float), dc=np.array(dc, dtype=float),
        params=rows, on_idler=np.zeros(len(kinds), dtype=np.bool_), target_cone=np.zeros(len(kinds), dtype=np.bool_),
        names=[f"e{i}" for i in range(len(kinds))], components=["cone_films"] * len(kinds))


def test_one_signed_net_drag_has_no_equilibrium():
    # A single element cannot be one-signed: its reflected torque -T(dk w + dc) dk is odd about
    # its own zero w = -dc/dk. Two linear films of opposite viscosity centred 100 rad/s apart sum
    # to a constant -4 pi |mu| R^3 L / h * 100: one-signed at every speed.
    film = (1.0, 0.0475, 0.0045, 0.00024)  # n_cones, R_C, L, h (reference synchroniser)
    model = _hand_model([CONE_FILM, CONE_FILM], [1.0, 1.0], [0.0, -100.0], [film + (0.029,), film + (-0.029,)])
    constant = -4.0 * np.pi * 0.029 * 0.0475 ** 3 * 0.0045 / 0.00024 * 100.0
    np.testing.assert_allclose(breakdown(model, np.array([-300.0, 0.0, 50.0, 400.0])).total_nm, constant, rtol=1e-12)
    with pytest.raises(NoEquilibriumError, match="never changes sign"):
        solve_free_wheel(model)


def test_coulomb_jump_is_not_reported_as_equilibrium():
    # A bearing without its low-speed ramp (ramp speed 0) carries a constant torque: the net drag
    # jumps across zero at w = 0.3 rad/s instead of passing through it.
    bearing = (3.4e-5, 0.05, 2.0, 0.0, 0.0, 0.0)  # nu, d_m, f0, load, f1, ramp
    model = _hand_model([BEARING], [1.0], [-0.3], [bearing])
    with pytest.raises(NoEquilibriumError, match="jumps across zero"):
        solve_free_wheel(model)


# ----------------------------------------------------------------------------- temperature


@pytest.mark.parametrize("shift", SHIFTS)
def test_open_clutch_drag_falls_with_temperature(reference, shift):
    # Viscosity falls about 16 x from 0 to 60 °C (Table 1); the open-clutch drag must follow.
    models = [_model(reference, shift, temperature_c, components=["open_clutch"]) for temperature_c in TEMPERATURES]
    locked = models[0].locked_speed
    assert all(model.locked_speed == locked for model in models)
    speeds = locked * (1.0 + np.array([-0.6, -0.2, -0.05, -0.01, 0.01, 0.05, 0.2, 0.6]))
    cold, warm, hot = (np.abs(breakdown(model, speeds).components_nm["open_clutch"]) for model in models)
    assert np.all(cold > warm) and np.all(warm > hot) and np.all(hot > 0.0)


# ----------------------------------------------------------------------------- refusals


def test_unknown_component_refused(reference):
    with pytest.raises(TransmissionError, match="windgae"):
        build_drag_model(reference, 3, 4, OUTPUT_SPEED, 40.0, components=["windgae"])


def test_same_shaft_pair_refused(reference):
    with pytest.raises(TransmissionError, match="both on"):
        build_drag_model(reference, 3, 1, OUTPUT_SPEED, 40.0)


def test_nan_speed_refused(reference):
    model = _model(reference, "4-3")
    with pytest.raises(ValueError, match="NaN"):
        breakdown(model, np.array([100.0, np.nan]))


def test_tiny_and_zero_speeds_give_finite_drag(reference):
    # Regression: a subnormal idler speed made the windage Reynolds number underflow to 0 and
    # the torque NaN (inf * 0). The drag there must be finite, and exactly 0 for windage at 0.
    model = _model(reference, "4-3")
    speeds = np.array([0.0, 5e-324, -5e-324, 1e-310, -1e-200])
    result = breakdown(model, speeds)
    assert np.all(np.isfinite(result.total_nm))
    assert np.all(np.abs(result.components_nm["windage"]) < 1e-250)  # ~ w^1.5, and exactly 0 at 0
    assert result.components_nm["windage"][0] == 0.0


# ----------------------------------------------------------------------------- variants and validity


def test_paper_fig_8b_open_clutch_drag_grows_with_slip_in_the_4_3_speed_matching(reference):
    # paper Fig 8b: in the 4-3 downshift at 40 °C slip and clutch drag grow together while the idler is
    # brought from its free-wheeling speed up to the sleeve (1500 rpm); both variants
    for variant in ("corrected", "paper"):
        transmission = reference.with_values({"model_variant": variant})
        model = _model(transmission, "4-3", 40.0)
        start = solve_free_wheel(model)
        speeds = np.linspace(start, model.sleeve_speed, 400)
        result = breakdown(model, speeds)
        slip = np.abs(result.clutch_slip_rpm)
        drag = np.abs(result.components_nm["open_clutch"])
        assert np.all(np.diff(slip) > 0.0), variant
        assert np.all(np.diff(drag) > 0.0), variant


def test_paper_variant_shears_one_gap_with_the_pack_flow(reference):
    from dctsync.drag import clutch_drag_yuan

    paper = reference.with_values({"model_variant": "paper"})
    model = _model(paper, "4-3", 40.0, components=["open_clutch"])
    assert model.variant == "paper"
    clutch = paper.clutches["odd"]
    oil = _oil(paper, 40.0)
    slip = 300.0 * RPM
    speed = (model.engine_speed + slip) / model.target_ratio  # open shaft ahead of the drum by `slip`
    one_gap = clutch_drag_yuan(slip, clutch.inner_radius_mm / 1000, clutch.outer_radius_mm / 1000, clutch.clearance_mm / 1000,
                               1, clutch.cooling.open_flow(40.0, paper.fluid_model) / 60000, oil.density, oil.dynamic_viscosity, oil.surface_tension,
                               np.radians(clutch.contact_angle_deg), variant="paper")
    assert breakdown(model, speed).components_nm["open_clutch"] == pytest.approx(-one_gap * model.target_ratio, rel=1e-12)


def test_reference_values_lie_in_their_documented_ranges(reference):
    # issue 9 item 2: in-range assumptions (paper §2: 0.1-0.2 mm per gap; 4-6 friction plates)
    for side in ("odd", "even"):
        clutch = reference.clutches[side]
        assert 0.1 <= clutch.clearance_mm <= 0.3
        assert 8 <= clutch.n_interfaces <= 12
        assert reference.provenance_of(f"clutches.{side}.clearance_mm").startswith("assumed: 0.1-0.3 mm")
    assert reference.provenance_of("gear_medium.windage_tooth_coefficient").startswith("assumed")
    calibrated = [path for path, _, source in reference.parameter_rows() if source.startswith("calibrated")]
    assert calibrated == ["actuator.sleeve_force_n"]


def test_cold_oil_below_the_table_is_flagged_as_extrapolated(reference):
    from dctsync.validity import validity_notes

    for temperature_c, expected in ((-20.0, True), (0.0, False), (40.0, False), (60.0, False), (80.0, True)):
        model = _model(reference, "4-3", temperature_c)
        notes = [note for note in validity_notes(reference, model, solve_free_wheel(model)) if "Nahme" not in note]
        assert bool(notes) is expected, (temperature_c, notes)
        assert all("fluid" in note for note in notes)


def test_cold_films_are_flagged_where_viscous_heating_thins_them(reference):
    # The isothermal open clutch and cone films at a Nahme number above 1 (docs/models.md, cold oil): at 0 °C and
    # below on the reference's 4-3, not at 20 °C and above
    from dctsync.validity import validity_notes

    for temperature_c, expected in ((-20.0, True), (0.0, True), (20.0, False), (40.0, False), (80.0, False)):
        model = _model(reference, "4-3", temperature_c)
        heated = [note for note in validity_notes(reference, model, solve_free_wheel(model)) if "Nahme" in note]
        assert bool(heated) is expected, (temperature_c, heated)


def test_clutch_slip_beyond_its_validity_is_flagged(reference):
    from dctsync.drag.clutch import VALIDITY
    from dctsync.validity import validity_checks

    model = _model(reference, "4-3", 40.0)
    slip_limit = VALIDITY["slip_rpm"][1] * RPM
    # start the idler so far below the engine's that the open clutch slips past the limit
    start = (model.engine_speed - 1.1 * slip_limit) / model.target_ratio
    checks = validity_checks(reference, model, 40.0, [model.locked_speed, start])
    slip_reason = next(reason for reason in checks if reason.startswith("open clutch: slip"))
    assert checks[slip_reason].tolist() == [False, True]


def test_a_fluid_table_with_a_cold_point_removes_the_cold_flag(reference):
    from dctsync.validity import validity_notes

    fluid = reference.fluid
    wider = reference.with_values({
        "fluid.temperature_c": [-20.0, *fluid.temperature_c], "fluid.density_kg_m3": [897.0, *fluid.density_kg_m3],
        "fluid.dynamic_viscosity_pa_s": [1.2, *fluid.dynamic_viscosity_pa_s],
        "fluid.surface_tension_n_m": [0.037, *fluid.surface_tension_n_m]})
    model = _model(wider, "4-3", -20.0)
    assert wider.fluid_model.fitted_range_c == (-20.0, 60.0)
    assert [note for note in validity_notes(wider, model, solve_free_wheel(model)) if "Nahme" not in note] == []


def test_simulate_shift_carries_the_extrapolation_flag(reference):
    from dctsync.shift import simulate_shift

    cold = simulate_shift(reference, "3-4", -20.0, record=False)
    assert cold.extrapolated and any("fluid" in reason for reason in cold.extrapolation_reasons)
    assert cold.to_dict()["extrapolated"] is True
    assert cold.to_dict()["extrapolation_reasons"] == cold.extrapolation_reasons
    warm = simulate_shift(reference, "3-4", 40.0, record=False)
    assert not warm.extrapolated and warm.to_dict()["extrapolation_reasons"] == []


# ----------------------------------------------------------------------------- flat scalar access


def _element_by_its_own_kernel(kind, delta, row):
    """One element's torque from its drag model's kernel, handed the row as positional arguments."""
    from dctsync.drag.bearing import _bearing_drag_harris_kernel
    from dctsync.drag.clutch import _clutch_pack_drag_kernel
    from dctsync.drag.couette import _concentric_shaft_drag_kernel
    from dctsync.drag.windage import _windage_drag_from_tooth_term_kernel
    from dctsync.reflection import ANNULUS, CLUTCH, WINDAGE
    from dctsync.synchroniser import _cone_film_torque_kernel

    if kind == BEARING:
        torque = _bearing_drag_harris_kernel(delta, *row[:5])
        u = abs(delta) / row[5]
        return torque * u * u * (3.0 - 2.0 * u) if u < 1.0 else torque
    if kind == CLUTCH:  # its film steady
        return _clutch_pack_drag_kernel(delta, *row[:16], np.nan)
    kernel, count = {WINDAGE: (_windage_drag_from_tooth_term_kernel, 8), ANNULUS: (_concentric_shaft_drag_kernel, 5),
                     CONE_FILM: (_cone_film_torque_kernel, 5)}[kind]
    return kernel(delta, *row[:count])


@pytest.mark.parametrize("shift, temperature_c", [("4-3", 40.0), ("2-1", -20.0), ("5-6", 100.0)])
def test_flat_scalar_access_gives_each_kernel_its_own_row(reference, shift, temperature_c):
    """The compiled element loop reads the table by (element, column) scalars, not row views: each
    element's reflected torque equals its kernel called with its row (to 1e-14 relative: the compiled
    bearing step may round its last bit differently from Python's), over 2,000 random
    idler speeds from -2 to 3 times the locked speed (both signs of every slip, the bearing steps and
    the clutch film's edge)."""
    from dctsync.reflection import MESH

    model = _model(reference, shift, temperature_c)
    rng = np.random.default_rng(2026)
    speeds = rng.uniform(-2.0, 3.0, 2000) * model.locked_speed
    per_element = breakdown(model, speeds, 0.0, True).elements_nm
    for e, name in enumerate(model.names):
        if model.kind[e] == MESH:
            continue
        row = tuple(float(v) for v in model.params[e])
        expected = np.array([-_element_by_its_own_kernel(int(model.kind[e]), model.dk[e] * w + model.dc[e], row)
                             * model.dk[e] for w in speeds])
        np.testing.assert_allclose(per_element[name], expected, rtol=1e-14, atol=0.0, err_msg=name)
