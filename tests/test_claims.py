"""The sign history of the drag in speed matching (``dctsync.studies.claims.aid_then_resist``)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from dctsync.studies.claims import aid_then_resist, aiding_share


def speed_matching(times, drag, slip_rpm=100.0):
    """A result whose trace is phase III only (a gear above the sleeve speed: the cone brakes it, so a
    positive drag at the idler resists)."""
    trace = pd.DataFrame({"time_s": times, "net_drag_nm": drag, "phase": "III"})
    return SimpleNamespace(trace=trace, metrics={"speed_matching_slip_rpm": slip_rpm})


@pytest.mark.parametrize("rows", [3, 4, 7, 50, 501])
def test_aiding_share_of_a_linear_drag_is_the_time_to_its_zero_whatever_the_row_spacing(rows):
    # drag(t) = 2 (t - 0.013) over 0..0.04 s: it aids (negative, the cone braking) until 0.013 s, 32.5 % of
    # the phase, exactly, as the trace interpolates linearly; classifying whole intervals gave 0 % or 50 %
    # on three rows.
    t = np.linspace(0.0, 0.04, rows)
    aiding, history = aid_then_resist(speed_matching(t, 2.0 * (t - 0.013)))
    assert aiding == pytest.approx(0.013 / 0.04, rel=1e-12)
    assert history == "aids → resists"


def test_aiding_share_on_uneven_rows_with_two_sign_changes():
    # resist -1, +3, +1, -1 at t = 0, 1, 3, 4: zeros at 0.25 and 3.5, so it aids for 0.25 + 0.5 of 4 s.
    assert aiding_share([0.0, 1.0, 3.0, 4.0], [-1.0, 3.0, 1.0, -1.0]) == pytest.approx(0.75 / 4.0, rel=1e-14)
    # the same history at the idler of a gear below the sleeve speed: the cone accelerates it, a negative drag resists
    result = speed_matching([0.0, 1.0, 3.0, 4.0], [1.0, -3.0, -1.0, 1.0], slip_rpm=-100.0)
    assert aid_then_resist(result) == (pytest.approx(0.75 / 4.0, rel=1e-14), "aids → resists → aids")


def test_aiding_share_is_all_or_nothing_without_a_sign_change_and_zero_neither_aids_nor_resists():
    assert aiding_share([0.0, 0.5, 2.0], [-2.0, -1.0, -0.5]) == 1.0
    assert aiding_share([0.0, 0.5, 2.0], [2.0, 0.0, 0.5]) == 0.0
    # ends on zero: aids over the whole first interval, not over the second
    assert aiding_share([0.0, 1.0, 2.0], [-1.0, 0.0, 0.0]) == 0.5
