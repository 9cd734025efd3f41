"""simulate_shift with a new oil temperature per call (issue 22 item 4): what a case fixes is kept, only the
temperature's entries are recomputed, and every number is what a cleared cache (a fresh process) gives, bit for bit."""

import math

import numpy as np
import pytest

from dctsync import shift as shift_module
from dctsync import validity
from dctsync.drag_model import _build_drag_model, at_temperature, fluid_entries
from dctsync.fluid import reference_atf
from dctsync.reflection import RPM
from dctsync.shift import shift_parameters, simulate_shift
from dctsync.transmission import reference_transmission

SYNC = "gears.*.synchroniser."


@pytest.fixture(scope="module")
def reference():
    return reference_transmission()


@pytest.fixture(scope="module")
def variants(reference):
    """The reference, the paper's variant, a material friction law (which reads the temperature) and a table cooling
    law (whose flow does)."""
    return {
        "reference": reference,
        "paper": reference.with_values({"model_variant": "paper"}),
        "material": reference.with_values({SYNC + "cone_friction_law": "material"}),
        "table cooling": reference.with_values({"clutches.*.cooling.temperature_law": "table",
                                                "clutches.*.cooling.table_temperatures_c": [-40.0, 20.0, 150.0],
                                                "clutches.*.cooling.table_factors": [3.0, 1.5, 0.5]}),
    }


def _clear(transmission):
    shift_module.clear_caches()
    transmission.fluid_model._properties_at.clear()


def _bits(value):
    """A result's numbers as bytes (NaN equal to NaN, -0.0 unequal to 0.0), its texts and flags as they are."""
    if isinstance(value, float):
        return ("float", np.float64(value).tobytes())
    if isinstance(value, dict):
        return tuple((key, _bits(item)) for key, item in value.items())
    if isinstance(value, (list, tuple)):
        return tuple(_bits(item) for item in value)
    return (type(value).__name__, value)


def _summary(result):
    return _bits({"outcome": result.outcome, "reason": result.reason, "metrics": result.metrics,
                  "events": result.events, "extrapolation_reasons": result.extrapolation_reasons,
                  "thermal_limit": result.thermal_limit, "temperature_c": result.temperature_c,
                  "open_clutch": result.open_clutch})


def _warm(transmission, shifts):
    """Each case's first call (built in full: the template) and its second temperature (built in full: the map
    checked), so that a third temperature takes the fast path."""
    for shift in shifts:
        for temperature in (25.0, 26.0):
            simulate_shift(transmission, shift, temperature, 1200.0, record=False, surrogate=False)


def test_a_case_run_at_one_temperature_builds_its_model_once(reference, monkeypatch):
    _clear(reference)
    builds = []
    original = shift_module._build_drag_model
    monkeypatch.setattr(shift_module, "_build_drag_model", lambda *a, **k: builds.append(a[4]) or original(*a, **k))
    for _ in range(3):
        simulate_shift(reference, "4-3", 33.0, record=False)
    assert builds == [33.0]
    simulate_shift(reference, "4-3", 34.0, record=False)  # the second temperature: a full build checks the map
    simulate_shift(reference, "4-3", 35.0, record=False)  # the third: the fast path
    assert builds == [33.0, 34.0]


def test_a_new_temperature_gives_what_a_cleared_cache_gives(variants):
    rng = np.random.default_rng(22)
    shifts = ["4-3", "3-4", "2-1", "5-6"]
    compared = set()
    for name, transmission in variants.items():
        _clear(transmission)
        _warm(transmission, shifts)
        for i in range(12):
            shift = shifts[i % len(shifts)]
            temperature = float(rng.uniform(-10.0, 60.0)) if i % 3 else float(rng.uniform(-40.0, 150.0))
            force = None if i % 2 else float(rng.normal(400.0, 60.0))
            kwargs = {"sleeve_force_n": force, "dog_alignment": float(rng.uniform(0.0, 1.0)), "record": False,
                      "surrogate": False}
            new = simulate_shift(transmission, shift, temperature, 1200.0, **kwargs)
            assert all(isinstance(case[2], tuple) for case in shift_module._CASES.values())  # the fast path ran
            _clear(transmission)
            fresh = simulate_shift(transmission, shift, temperature, 1200.0, **kwargs)
            assert _summary(new) == _summary(fresh), (name, shift, temperature)
            _warm(transmission, shifts)
            compared.add(new.outcome)
            compared.update(new.extrapolation_reasons)
    assert "engaged" in compared
    assert any(reason.startswith("fluid: temperature outside") for reason in compared)  # a reason that can be false


def test_a_new_temperature_keeps_the_trace(reference):
    _clear(reference)
    simulate_shift(reference, "4-3", 30.0)
    new = simulate_shift(reference, "4-3", 17.3)
    _clear(reference)
    fresh = simulate_shift(reference, "4-3", 17.3)
    assert new.trace.columns.equals(fresh.trace.columns)
    for column in new.trace.columns:
        a, b = new.trace[column].to_numpy(), fresh.trace[column].to_numpy()
        assert (a.tobytes() == b.tobytes()) if a.dtype.kind in "fiub" else list(a) == list(b), column


@pytest.mark.parametrize("open_flow_l_min", [None, 0.7])
def test_at_temperature_is_the_full_build_bit_for_bit(variants, open_flow_l_min):
    rng = np.random.default_rng(4)
    for transmission in variants.values():
        for target, engaged in ((3, 4), (4, 3), (1, 2), (6, 5)):
            sleeve = float(rng.uniform(0.0, 3000.0)) * RPM
            template = _build_drag_model(transmission, target, engaged, sleeve, 40.0, open_flow_l_min=open_flow_l_min)
            other = _build_drag_model(transmission, target, engaged, sleeve, 71.0, open_flow_l_min=open_flow_l_min)
            entries = fluid_entries(transmission, template, other, open_flow_l_min)
            assert entries is not None
            for temperature in rng.uniform(-40.0, 150.0, 6):
                moved = at_temperature(template, transmission, float(temperature), entries, open_flow_l_min)
                built = _build_drag_model(transmission, target, engaged, sleeve, float(temperature),
                                          open_flow_l_min=open_flow_l_min)
                for field in ("kind", "dk", "dc", "params", "on_idler", "target_cone", "table", "kinks"):
                    assert getattr(moved, field).tobytes() == getattr(built, field).tobytes(), field
                assert moved.equilibrium_bracket() == built.equilibrium_bracket()
                assert moved.temperature_c == built.temperature_c and moved.names == built.names


def test_a_map_that_misses_an_entry_is_found_and_refused(reference, monkeypatch):
    """fluid_entries checks its map against a full build: one that forgets the cone films' viscosity gives None."""
    from dctsync import drag_model
    from dctsync.drag_table import CONE_FILM

    template = _build_drag_model(reference, 3, 4, 1500.0 * RPM, 40.0)
    other = _build_drag_model(reference, 3, 4, 1500.0 * RPM, 71.0)
    assert fluid_entries(reference, template, other) is not None
    monkeypatch.setitem(drag_model._FLUID_ENTRIES, CONE_FILM, ())
    assert fluid_entries(reference, template, other) is None


def test_the_cached_parameters_are_shift_parameters_at_each_temperature(variants):
    rng = np.random.default_rng(9)
    for transmission in variants.values():
        cache = {}
        sleeve = 1500.0 * RPM
        for temperature in rng.uniform(-40.0, 150.0, 5):
            for force in (None, 350.0):
                P = shift_module._parameters(transmission, 3, sleeve, force, 0.5, None, 0.5, transmission.actuator,
                                             cache, float(temperature))
                expected = shift_parameters(transmission, 3, sleeve, sleeve_force_n=force,
                                            temperature_c=float(temperature))
                assert P.tobytes() == expected.tobytes()


def test_one_float_s_fluid_properties_are_the_array_path_s():
    fluid = reference_atf()
    for temperature in np.concatenate([np.random.default_rng(1).uniform(-40.0, 150.0, 2000), [-40.0, 150.0, 0.0]]):
        one = fluid._scalar_properties(float(temperature))
        array = fluid.properties(np.asarray(temperature))  # a 0-d array: the numpy path, floats back
        for field in ("temperature_c", "density", "dynamic_viscosity", "kinematic_viscosity", "surface_tension",
                      "extrapolated"):
            assert _bits(getattr(one, field)) == _bits(getattr(array, field)), field
    assert fluid._scalar_properties(151.0) is None and fluid._scalar_properties(math.nan) is None


def test_the_validity_plan_on_floats_gives_the_array_checks(reference):
    rng = np.random.default_rng(3)
    fired = set()
    for target, engaged in ((3, 4), (4, 3), (1, 2), (6, 5)):
        for rpm in (0.0, 1500.0, 9000.0):
            model = _build_drag_model(reference, target, engaged, rpm * RPM, 40.0)
            plan = validity.validity_plan(reference, model)
            temperatures, starts = rng.uniform(-40.0, 150.0, 25), rng.uniform(-2000.0, 2000.0, 25)
            checks = validity.validity_checks(reference, model, temperatures, starts)
            for i, (temperature, start) in enumerate(zip(temperatures, starts)):
                notes = plan.notes(float(temperature), float(start))
                assert notes == [reason for reason, broken in checks.items() if broken[i]]
                fired.update(note.split(":")[0] for note in notes)
    assert {"fluid", "open clutch", "windage", "cone films", "concentric shafts"} <= fired
