"""Per-chunk validation of the sampled factors (issue 11 item 5): vectorised, one bounded message per refused sample."""

from __future__ import annotations

import numpy as np
import pytest

from dctsync import operating
from dctsync.sweep import batch
from dctsync.sweep.runner import _check_scalars
from dctsync.transmission import TransmissionError, reference_transmission

TEETH = "gears.*.synchroniser.dog_teeth"
FRICTION = "gears.*.synchroniser.cone_friction"


def _samples(**columns):
    n = 6
    data = {"sample": np.arange(n), "temperature_c": np.full(n, 40.0), "output_speed_rpm": np.full(n, 1500.0),
            "sleeve_force_n": np.full(n, np.nan), "dog_alignment": np.full(n, 0.5), TEETH: np.full(n, 30.0),
            FRICTION: np.linspace(0.08, 0.11, n)}
    for name, changes in columns.items():
        for index, value in changes.items():
            data[name][index] = value
    return data


def test_each_refused_sample_names_its_first_refused_factor_and_range():
    samples = _samples(temperature_c={1: -100.0, 4: np.nan}, output_speed_rpm={2: 0.0, 1: 0.0},
                       sleeve_force_n={3: 1e6}, dog_alignment={5: 1.0})
    fast = {path: batch.fast_field(path) for path in (TEETH, FRICTION)}
    messages = _check_scalars(samples, reference_transmission(), fast).tolist()
    assert messages == [
        "",
        "temperature_c = -100.0: must be between -40 and 150 °C (the fluid table's validity range)",  # first of two
        "output_speed_rpm = 0.0: must be between 1 and 20000 rpm",
        "sleeve_force_n = 1000000.0: must be between 1 and 20000 N",
        "temperature_c = nan: must be between -40 and 150 °C (the fluid table's validity range)",
        "dog_alignment = 1.0: must be in [0, 1), a fraction of the tooth pitch",
    ]


def test_a_fast_integer_field_refuses_fractions_once_per_value():
    samples = _samples(**{TEETH: {1: 30.5, 4: 30.5, 5: 31.25}, "temperature_c": {4: -100.0}})
    fast = {TEETH: batch.fast_field(TEETH), FRICTION: batch.fast_field(FRICTION)}
    messages = _check_scalars(samples, reference_transmission(), fast).tolist()
    fraction = "must be a valid integer, got a number with a fractional part"
    assert messages[1] == f"{TEETH} = 30.5: {fraction}"
    assert messages[4].startswith("temperature_c = -100.0")  # a sample refused earlier keeps its first message
    assert messages[5] == f"{TEETH} = 31.25: {fraction}"
    assert messages[0] == messages[2] == messages[3] == ""


@pytest.mark.parametrize("name, values", [
    ("engine_speed_rpm", [650.0, 700.0, 1499.9, 2500.0, 5999.0, 6500.0, 9000.0, np.inf, 2500.0, np.nan, np.nan]),
    ("output_speed_rpm", [0.5, 1.0, 300.0, 1200.0, 2999.9, 20000.0, 25000.0, -5.0, 1200.0, np.nan]),
    ("vehicle_speed_kmh", [0.1, 10.0, 55.5, 130.0, 401.0, np.nan]),
])
@pytest.mark.parametrize("shift", ["4-3", "1-2", "6-5"])
def test_output_speeds_of_a_chunk_equal_output_speed_rpm_one_by_one(name, values, shift):
    # The sweeps' vectorised operating points: each speed is output_speed_rpm's for that value, each
    # refused value carries that function's one-line refusal.
    transmission = reference_transmission()
    speeds, messages = operating.output_speeds_rpm(transmission, shift, name, np.array(values))
    refused = 0
    for value, speed, message in zip(values, speeds, messages):
        try:
            expected = operating.output_speed_rpm(transmission, shift, **{name: value})
        except (TransmissionError, ValueError) as error:
            refused += 1
            assert np.isnan(speed) and message.startswith(name) and message.endswith(str(error).split(": ", 1)[-1])
            continue
        assert speed == expected and message == ""
    assert 0 < refused < len(values)
    for value, message in zip(values, messages):  # a value that is no number is refused with the range too
        if not np.isfinite(value):
            assert "must be a finite number between" in message, message
