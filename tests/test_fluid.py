"""Tests of dctsync.fluid: the paper's ATF table (Table 1) and user fluid tables."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from dctsync.fluid import (
    PAPER_TABLE_1,
    REFERENCE_RANGE_C,
    Fluid,
    FluidProperties,
    atf_properties,
    reference_atf,
    vogel_viscosity,
)

# The paper's Table 1 (printed "Table 4", Kemp & Linden ATF), transcribed independently of the
# module: T [°C] -> density [kg/m³], dynamic viscosity [Pa s], kinematic viscosity [m²/s],
# surface tension [N/m].
TABLE_1 = {
    0.0: {"density": 881.2, "dynamic_viscosity": 0.239, "kinematic_viscosity": 2.7e-4, "surface_tension": 0.036},
    40.0: {"density": 853.4, "dynamic_viscosity": 0.029, "kinematic_viscosity": 3.4e-5, "surface_tension": 0.033},
    60.0: {"density": 839.4, "dynamic_viscosity": 0.015, "kinematic_viscosity": 1.8e-5, "surface_tension": 0.032},
}

in_range = st.floats(min_value=REFERENCE_RANGE_C[0], max_value=REFERENCE_RANGE_C[1], allow_nan=False)


@pytest.mark.parametrize("temperature_c", sorted(TABLE_1))
@pytest.mark.parametrize("quantity", ["density", "dynamic_viscosity", "kinematic_viscosity", "surface_tension"])
def test_reference_atf_reproduces_paper_table_1_within_1_percent(temperature_c, quantity):
    # Paper Table 1; the printed kinematic viscosities are rounded to two figures, so 1 %.
    value = getattr(atf_properties(temperature_c), quantity)
    assert value == pytest.approx(TABLE_1[temperature_c][quantity], rel=0.01)


def test_module_table_is_the_paper_table():
    # The constant the fit is built from must be the paper's numbers (Table 1).
    for index, temperature_c in enumerate(PAPER_TABLE_1["temperature_c"]):
        row = TABLE_1[temperature_c]
        assert PAPER_TABLE_1["density_kg_m3"][index] == row["density"]
        assert PAPER_TABLE_1["dynamic_viscosity_pa_s"][index] == row["dynamic_viscosity"]
        assert PAPER_TABLE_1["surface_tension_n_m"][index] == row["surface_tension"]


def test_vogel_fit_passes_exactly_through_the_three_viscosities():
    # Three points, three Vogel parameters: the fit is an interpolation (module docstring).
    viscosity = atf_properties(np.array([0.0, 40.0, 60.0])).dynamic_viscosity
    np.testing.assert_allclose(viscosity, [0.239, 0.029, 0.015], rtol=1e-10)


def test_three_point_vogel_is_the_closed_form_and_refuses_points_on_no_vogel_curve():
    # (t1 - t0)(t2 - C) = R (t2 - t0)(t1 - C) with R = (l0 - l1)/(l0 - l2): a Vogel law through any three
    # viscosities that fall convexly enough; its middle point lies on the curve to rounding
    from dctsync.fluid import fit_vogel, vogel_viscosity

    a, b, c = fit_vogel([0.0, 40.0, 60.0], [0.239, 0.029, 0.015])
    assert vogel_viscosity(40.0, a, b, c) == pytest.approx(0.029, rel=1e-13)
    assert c - 273.15 == pytest.approx(-100.05, abs=0.01)  # docs/models.md
    # log(mu) falling linearly or concavely in T has no Vogel curve with C below the table
    with pytest.raises(ValueError, match="dynamic_viscosity: these three points lie on no Vogel curve"):
        fit_vogel([0.0, 40.0, 60.0], [0.1, 0.09, 0.01])


def test_viscosity_strictly_decreasing_over_validity_range():
    temperatures = np.linspace(-40.0, 150.0, 3801)
    viscosity = atf_properties(temperatures).dynamic_viscosity
    assert np.all(np.diff(viscosity) < 0.0)
    assert np.all(np.isfinite(viscosity)) and np.all(viscosity > 0.0)


@given(in_range, in_range)
def test_viscosity_falls_between_any_two_temperatures(t1, t2):
    # Strict fall once the temperatures differ by more than float resolution of T + 273.15 K.
    assume(abs(t1 - t2) > 1e-6)
    low, high = sorted((t1, t2))
    assert atf_properties(low).dynamic_viscosity > atf_properties(high).dynamic_viscosity


def test_vogel_temperature_lies_below_the_validity_range():
    # A Vogel law diverges at T = c; it must do so below -40 °C for the range to be usable.
    assert reference_atf().vogel[2] - 273.15 < REFERENCE_RANGE_C[0]


@given(st.lists(in_range, min_size=1, max_size=20))
def test_kinematic_viscosity_is_exactly_dynamic_over_density(temperatures):
    properties = atf_properties(np.array(temperatures))
    np.testing.assert_array_equal(properties.kinematic_viscosity, properties.dynamic_viscosity / properties.density)


@given(in_range)
def test_kinematic_viscosity_is_exactly_dynamic_over_density_scalar(temperature_c):
    properties = atf_properties(temperature_c)
    assert properties.kinematic_viscosity == properties.dynamic_viscosity / properties.density


@pytest.mark.parametrize("temperature_c", [-40.001, 150.001, -273.0, 1000.0, [20.0, 151.0], np.array([-41.0, 0.0])])
def test_out_of_range_temperature_is_refused_naming_the_range(temperature_c):
    with pytest.raises(ValueError) as caught:
        atf_properties(temperature_c)
    message = str(caught.value)
    assert "temperature_c" in message and "-40" in message and "150" in message


@pytest.mark.parametrize("temperature_c", [-40.0, 150.0])
def test_range_ends_are_accepted(temperature_c):
    properties = atf_properties(temperature_c)
    assert properties.temperature_c == temperature_c
    assert properties.dynamic_viscosity > 0.0 and properties.surface_tension > 0.0


@pytest.mark.parametrize("temperature_c", [math.nan, [0.0, math.nan], np.array([[40.0], [math.nan]])])
def test_nan_temperature_is_refused(temperature_c):
    with pytest.raises(ValueError, match="NaN"):
        atf_properties(temperature_c)


def test_infinite_temperature_is_refused():
    with pytest.raises(ValueError, match="temperature_c"):
        atf_properties(math.inf)


@pytest.mark.parametrize("shape", [(1,), (7,), (2, 3), (2, 1, 4)])
def test_array_in_gives_same_shape_arrays_out(shape):
    temperatures = np.linspace(-10.0, 120.0, int(np.prod(shape))).reshape(shape)
    properties = atf_properties(temperatures)
    for name in ("temperature_c", "density", "dynamic_viscosity", "kinematic_viscosity", "surface_tension"):
        value = getattr(properties, name)
        assert isinstance(value, np.ndarray) and value.shape == shape, name
    # Element by element, the array answer equals the scalar answer.
    flat = temperatures.ravel()
    for index in (0, flat.size - 1):
        assert properties.dynamic_viscosity.ravel()[index] == pytest.approx(
            atf_properties(float(flat[index])).dynamic_viscosity, rel=1e-14)


def test_scalar_in_gives_floats_out():
    properties = atf_properties(40.0)
    for name in ("density", "dynamic_viscosity", "kinematic_viscosity", "surface_tension"):
        assert isinstance(getattr(properties, name), float), name


# ----------------------------------------------------------------------------- user tables


@st.composite
def vogel_tables(draw):
    """Tables drawn from an exact Vogel viscosity law and straight density/surface-tension lines."""
    a = draw(st.floats(-10.0, -6.0))
    b = draw(st.floats(400.0, 1200.0))
    c = draw(st.floats(120.0, 200.0))  # K, below the -40 °C start of the validity range
    size = draw(st.integers(3, 6))
    temperatures = sorted(draw(st.lists(st.floats(-30.0, 140.0), min_size=size, max_size=size,
                                        unique_by=lambda t: round(t, 0))))
    density_slope = draw(st.floats(0.4, 0.9))
    tension_slope = draw(st.floats(2e-5, 9e-5))
    t = np.array(temperatures)
    return {
        "vogel": (a, b, c),
        "temperature_c": t,
        "density": 900.0 - density_slope * t,
        "dynamic_viscosity": vogel_viscosity(t, a, b, c),
        "surface_tension": 0.038 - tension_slope * t,
    }


@settings(max_examples=40, deadline=None)
@given(vogel_tables())
def test_user_fluid_table_reproduces_its_own_points(table):
    fluid = Fluid(table["temperature_c"], table["density"], table["dynamic_viscosity"], table["surface_tension"],
                  name="user oil")
    properties = fluid.properties(table["temperature_c"])
    assert isinstance(properties, FluidProperties)
    # Exact Vogel / linear data: the fit recovers them (least squares on c for > 3 points, so 1e-6).
    np.testing.assert_allclose(properties.dynamic_viscosity, table["dynamic_viscosity"], rtol=1e-6)
    np.testing.assert_allclose(properties.density, table["density"], rtol=1e-10)
    np.testing.assert_allclose(properties.surface_tension, table["surface_tension"], rtol=1e-9)
    np.testing.assert_array_equal(properties.kinematic_viscosity, properties.dynamic_viscosity / properties.density)
    # Same interface as the reference fluid: atf_properties(..., fluid=...) answers for the user table.
    via_function = atf_properties(table["temperature_c"], fluid=fluid)
    np.testing.assert_array_equal(via_function.dynamic_viscosity, properties.dynamic_viscosity)


def test_user_fluid_refuses_temperatures_outside_its_own_range():
    fluid = Fluid([20.0, 50.0, 80.0], [870.0, 850.0, 830.0], [0.06, 0.02, 0.009], [0.034, 0.032, 0.030],
                  valid_range_c=(0.0, 100.0))
    assert fluid.properties(50.0).dynamic_viscosity == pytest.approx(0.02, rel=1e-10)  # its own point
    with pytest.raises(ValueError, match=r"between 0 and 100"):
        fluid.properties(-5.0)


@pytest.mark.parametrize("temperature_c", [[0.0, 40.0], [40.0], [0.0, 40.0, 40.0]])
def test_fewer_than_three_distinct_temperatures_refused(temperature_c):
    rows = len(temperature_c)
    with pytest.raises(ValueError, match="three"):
        Fluid(temperature_c, [880.0] * rows, np.linspace(0.2, 0.02, rows), [0.035] * rows)


def test_viscosity_rising_with_temperature_refused():
    with pytest.raises(ValueError, match="dynamic_viscosity"):
        Fluid([0.0, 40.0, 60.0], [880.0, 850.0, 840.0], [0.015, 0.029, 0.239], [0.036, 0.033, 0.032])


def test_mismatched_columns_refused():
    with pytest.raises(ValueError, match="density"):
        Fluid([0.0, 40.0, 60.0], [880.0, 850.0], [0.239, 0.029, 0.015], [0.036, 0.033, 0.032])


def test_nan_in_user_table_refused():
    with pytest.raises(ValueError, match="NaN"):
        Fluid([0.0, 40.0, 60.0], [880.0, math.nan, 840.0], [0.239, 0.029, 0.015], [0.036, 0.033, 0.032])


def test_reference_fit_is_valid_over_the_table_only():
    # paper Table 1 spans 0-60 °C: below 0 °C the three-point Vogel fit is an extrapolation
    assert reference_atf().fitted_range_c == (0.0, 60.0)


def test_a_fourth_point_is_used_and_widens_the_fitted_range():
    # four points on an exact Vogel law (A = -9.6, B = 800 K, C = 170 K): least squares in ln mu recovers it
    temperatures = np.array([-20.0, 0.0, 40.0, 60.0])
    viscosity = vogel_viscosity(temperatures, -9.6, 800.0, 170.0)
    fluid = Fluid(temperatures, [895.0, 881.2, 853.4, 839.4], viscosity, [0.037, 0.036, 0.033, 0.032])
    assert fluid.fitted_range_c == (-20.0, 60.0)
    a, b, c = fluid.vogel
    assert (a, b, c) == pytest.approx((-9.6, 800.0, 170.0), rel=1e-5)
    assert fluid.properties(-10.0).dynamic_viscosity == pytest.approx(float(vogel_viscosity(-10.0, -9.6, 800.0, 170.0)),
                                                                       rel=1e-6)


def test_a_measured_cold_viscosity_changes_the_cold_prediction():
    # the paper's table plus a (hypothetical) -20 °C measurement 20 % below the three-point extrapolation:
    # the least-squares fit moves toward it and no longer passes exactly through the three original points
    reference = reference_atf()
    extrapolated = reference.properties(-20.0).dynamic_viscosity
    table = {key: list(values) for key, values in PAPER_TABLE_1.items()}
    fluid = Fluid([-20.0, *table["temperature_c"]], [897.0, *table["density_kg_m3"]],
                  [0.8 * extrapolated, *table["dynamic_viscosity_pa_s"]], [0.037, *table["surface_tension_n_m"]])
    cold = fluid.properties(-20.0).dynamic_viscosity
    assert 0.8 * extrapolated < cold < extrapolated
    residuals = np.log(fluid.properties(np.array(table["temperature_c"])).dynamic_viscosity / np.array(table["dynamic_viscosity_pa_s"]))
    assert np.abs(residuals).max() > 1e-6


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-40.0, 150.0), min_size=1, max_size=8))
def test_kept_scalar_properties_are_those_of_a_fresh_evaluation(temperatures):
    """A repeated scalar temperature is answered from the kept result: equal to the array evaluation,
    elementwise and bit for bit (the memo only saves work)."""
    fluid = reference_atf()
    again = [fluid.properties(t) for t in temperatures + temperatures]
    fresh = fluid.properties(np.array(temperatures))
    for i, t in enumerate(temperatures + temperatures):
        j = i % len(temperatures)
        assert again[i].dynamic_viscosity == fresh.dynamic_viscosity[j]
        assert again[i].density == fresh.density[j]
        assert again[i].surface_tension == fresh.surface_tension[j]
        assert again[i].extrapolated == bool(fresh.extrapolated[j])


def test_a_refused_temperature_is_refused_every_time():
    fluid = reference_atf()
    for _ in range(2):
        with pytest.raises(ValueError, match="temperature_c"):
            fluid.properties(200.0)
