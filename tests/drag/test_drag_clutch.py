"""Open wet clutch drag: Yuan et al. 2007 (paper eqs 10-14, corrected) and Newtonian full film."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from dctsync.drag import clutch_drag_newtonian, clutch_drag_yuan, clutch_effective_radius_yuan

# a DCT-like pack at 40 C (paper Table 1: rho 853.4, mu 0.029, sigma 0.033)
RI, RO, H, N = 0.06, 0.08, 1.5e-4, 10
RHO, MU, SIGMA, THETA = 853.4, 0.029, 0.033, 0.3
Q = 3.3e-6  # m^3/s per gap (about 0.2 L/min)


def yuan(slip, q=Q, n=N, sigma=SIGMA):
    return clutch_drag_yuan(slip, RI, RO, H, n, q, RHO, MU, sigma, THETA)


def r_eff(slip, q=Q, sigma=SIGMA):
    return clutch_effective_radius_yuan(slip, RI, RO, H, q, RHO, MU, sigma, THETA)


def test_low_slip_yuan_equals_newtonian_within_one_percent():
    # n pi mu dw (r_o^4 - r_i^4)/(2h) = 10 pi 0.029 * 1 * (4.096e-5 - 1.296e-5) / 3e-4 = 0.0850324 N m
    newtonian = clutch_drag_newtonian(1.0, RI, RO, H, N, MU)
    assert newtonian == pytest.approx(10 * math.pi * 0.029 * (0.08**4 - 0.06**4) / 3e-4, rel=1e-12)
    assert newtonian == pytest.approx(0.0850324, rel=1e-6)
    assert yuan(1.0) == pytest.approx(newtonian, rel=0.01)
    assert yuan(1.0) >= newtonian


def test_effective_radius_is_outer_radius_at_zero_slip():
    assert r_eff(0.0) == RO
    assert r_eff(0.0, q=0.0) == RO


@pytest.mark.parametrize("q", [0.0, 1e-7, 3.3e-6, 3e-5])
def test_effective_radius_non_increasing_with_slip_and_bounded(q):
    slips = np.linspace(0.0, 5000.0, 20001)
    radii = r_eff(slips, q=q)
    assert np.all(radii <= RO)
    assert np.all(radii > RI)
    assert np.all(np.diff(radii) <= 1e-15)
    assert radii[-1] < RO  # the film does shrink at high slip


@settings(max_examples=60, deadline=None)
@given(
    ri=st.floats(0.03, 0.09), width=st.floats(0.005, 0.05), h=st.floats(5e-5, 5e-4),
    q=st.floats(0.0, 1e-4), mu=st.floats(0.005, 0.3), sigma=st.floats(0.0, 0.05),
    theta=st.floats(0.0, math.pi / 2), w1=st.floats(0.0, 3000.0), dw=st.floats(0.0, 3000.0),
)
def test_effective_radius_never_grows_with_slip_property(ri, width, h, q, mu, sigma, theta, w1, dw):
    ro = ri + width
    args = (ri, ro, h, q, 853.4, mu, sigma, theta)
    r1 = clutch_effective_radius_yuan(w1, *args)
    r2 = clutch_effective_radius_yuan(w1 + dw, *args)
    assert ri <= r2 <= r1 * (1 + 1e-12) <= ro * (1 + 1e-12)


def test_effective_radius_root_satisfies_the_pressure_balance():
    # f(r) = A (r^2 - r_i^2) - B (r - r_i) - C_s = 0 at r_eff < r_o (eq 14 with sigma restored)
    slip = 400.0
    r = r_eff(slip)
    assert r < RO
    re_i = RHO * slip * RI * H / MU  # 62.6 < 500: f = 0.09
    a = 0.5 * RHO * slip**2 * (0.09 + 0.25)
    g_r = 1.0 / (12.0 * (1.0 + 0.00069 * re_i**0.95))
    b = MU * Q / (2 * math.pi * 0.5 * (RI + RO) * H**3 * g_r)
    c = 2 * SIGMA * math.cos(THETA) / H
    assert a * (r**2 - RI**2) - b * (r - RI) - c == pytest.approx(0.0, abs=1e-9 * c)


def test_surface_tension_holds_the_film_out():
    # capillary pressure 2 sigma cos(theta)/h counters centrifugal drainage: more sigma, larger r_eff
    assert r_eff(600.0, sigma=0.05) > r_eff(600.0, sigma=0.02) > r_eff(600.0, sigma=0.0)


def test_drag_odd_in_slip_and_linear_in_interfaces():
    for slip in (0.5, 50.0, 300.0, 2000.0):
        assert yuan(-slip) == -yuan(slip)
        assert yuan(slip, n=4) == pytest.approx(0.4 * yuan(slip, n=10), rel=1e-14)
    assert yuan(0.0) == 0.0


def test_turbulent_correction_raises_drag_above_laminar_at_moderate_slip():
    # large flow keeps the film full (r_eff = r_o); then Yuan = laminar * (1 + 0.0012 Re_h^0.94)
    # integrated; checked against numerical quadrature of eq 10
    slip, q = 300.0, 1e-3
    assert r_eff(slip, q=q) == RO
    laminar = clutch_drag_newtonian(slip, RI, RO, H, N, MU)
    torque = yuan(slip, q=q)
    integrand = lambda r: 2 * math.pi * MU * slip * r**3 / H * (1 + 0.0012 * (RHO * slip * r * H / MU) ** 0.94)
    assert torque == pytest.approx(N * quad(integrand, RI, RO, epsrel=1e-12)[0], rel=1e-10)
    assert torque > 1.05 * laminar


def test_drag_falls_at_high_slip_as_film_shrinks():
    # the Yuan mechanism: peak drag, then a fall as centrifugal drainage empties the gap
    assert yuan(1000.0) < yuan(200.0)


def test_clutch_rejects_bad_input():
    with pytest.raises(ValueError, match="n_interfaces.*whole number"):
        clutch_drag_yuan(10.0, RI, RO, H, 2.5, Q, RHO, MU, SIGMA, THETA)
    with pytest.raises(ValueError, match="flow_rate"):
        clutch_drag_yuan(10.0, RI, RO, H, N, -1e-6, RHO, MU, SIGMA, THETA)
    with pytest.raises(ValueError, match="contact_angle"):
        clutch_effective_radius_yuan(10.0, RI, RO, H, Q, RHO, MU, SIGMA, 2.0)
    with pytest.raises(ValueError, match="surface_tension"):
        clutch_effective_radius_yuan(10.0, RI, RO, H, Q, RHO, MU, -0.01, THETA)


# ----------------------------------------------------------------------------- corrected model
# (flow-limited film + rivulets + mist) and the two variants of the pack drag

from dctsync.drag import clutch_drag_flow_limited, clutch_film_radius_flow_limited, clutch_pack_drag
from dctsync.drag.clutch import PAPER_CAPILLARY_FACTOR
from dctsync.fluid import atf_properties

MIST = 1.8e-5 * (1 + 2.5 * 0.03)  # the reference gear medium's mist viscosity [Pa s]
RPM = math.pi / 30.0


def pack(slip, *, temperature=40.0, h=H, n=N, flow=N * Q, variant="corrected", ri=RI, ro=RO):
    oil = atf_properties(temperature)
    return clutch_pack_drag(slip, ri, ro, h, n, flow, oil.density, oil.dynamic_viscosity, oil.surface_tension, THETA,
                            MIST, variant=variant)


def onset_slip(q, h=H, mu=MU, rho=RHO):
    # laminar f = 0.09 and G_r ~ 1/12: Q_p(r_o) = 2 pi G_r h^3 rho w^2 (f + 1/4) r_o^2 / mu = q
    return math.sqrt(q * mu * 12.0 / (2 * math.pi * h**3 * rho * 0.34 * RO**2))


def test_flow_limited_low_slip_limit_is_the_newtonian_full_film():
    # at 1 rad/s the supply fills the gap (onset near 100 rad/s): Newtonian within 1 % (turbulence factor only)
    newtonian = clutch_drag_newtonian(1.0, RI, RO, H, N, MU)
    drag = clutch_drag_flow_limited(1.0, RI, RO, H, N, Q, RHO, MU, MIST)
    assert clutch_film_radius_flow_limited(1.0, RI, RO, H, Q, RHO, MU) == RO
    assert newtonian <= drag <= 1.01 * newtonian


def test_flow_limited_film_radius_is_where_free_pumping_equals_the_supply():
    # beyond the onset: Q_p(r_q) = 2 pi G_r h^3 rho w^2 (f + 1/4) r_q^2 / mu = q exactly
    slip = 1.2 * onset_slip(Q)  # r_q falls as 1/slip and reaches r_i = 0.75 r_o at 1.33 times the onset
    r_q = clutch_film_radius_flow_limited(slip, RI, RO, H, Q, RHO, MU)
    re_i = RHO * slip * RI * H / MU
    assert re_i < 506.6
    g_r = 1.0 / (12.0 * (1.0 + 0.00069 * re_i**0.95))
    assert RI < r_q < RO
    assert 2 * math.pi * g_r * H**3 * RHO * slip**2 * 0.34 * r_q**2 / MU == pytest.approx(Q, rel=1e-12)


def test_flow_limited_drag_is_odd_continuous_and_zero_at_rest():
    slips = np.linspace(0.0, 20.0 * onset_slip(Q), 40001)
    drag = clutch_drag_flow_limited(slips, RI, RO, H, N, Q, RHO, MU, MIST)
    assert drag[0] == 0.0
    assert np.array_equal(clutch_drag_flow_limited(-slips, RI, RO, H, N, Q, RHO, MU, MIST), -drag)
    # continuous, the film-to-rivulet switch included: on a 40 001-point grid no step exceeds 1e-3 of the peak
    assert np.abs(np.diff(drag)).max() < 1e-3 * drag.max()


def test_flow_limited_keeps_shear_beyond_the_film():
    # far past the onset the film is gone but rivulets and mist still shear: more than Yuan's zero beyond r_eff,
    # and the mist alone (no supply) gives the mist's Newtonian full-film torque
    slip = 30.0 * onset_slip(Q)
    assert clutch_drag_flow_limited(slip, RI, RO, H, N, 0.0, RHO, MU, MIST) == pytest.approx(
        clutch_drag_newtonian(slip, RI, RO, H, N, MIST), rel=1e-12)
    assert clutch_drag_flow_limited(slip, RI, RO, H, N, Q, RHO, MU, MIST) > clutch_drag_newtonian(slip, RI, RO, H, N, MIST)


WIDE = dict(ri=st.floats(0.04, 0.09), width=st.floats(0.01, 0.04), h=st.floats(1e-4, 3e-4),
            flow=st.floats(0.2 / 60000, 3.0 / 60000), n=st.integers(2, 12))


@settings(max_examples=80, deadline=None)
@given(**WIDE, t1=st.floats(0.0, 59.5), dt=st.floats(0.5, 60.0), slip_rpm=st.floats(1.0, 5000.0))
def test_drag_falls_as_the_oil_warms_property(ri, width, h, flow, n, t1, dt, slip_rpm):
    # published trend (Iqbal et al. 2013 and others): at fixed slip, warmer ATF, less drag
    t2 = min(t1 + dt, 60.0)
    if t2 <= t1:
        return
    kw = dict(h=h, n=n, flow=flow, ri=ri, ro=ri + width)
    assert pack(slip_rpm * RPM, temperature=t2, **kw) < pack(slip_rpm * RPM, temperature=t1, **kw)


@settings(max_examples=80, deadline=None)
@given(**WIDE, factor=st.floats(1.05, 3.0), slip_rpm=st.floats(1.0, 5000.0), temperature=st.floats(0.0, 60.0))
def test_drag_falls_as_the_clearance_grows_property(ri, width, h, flow, n, factor, slip_rpm, temperature):
    kw = dict(n=n, flow=flow, ri=ri, ro=ri + width, temperature=temperature)
    assert pack(slip_rpm * RPM, h=h * factor, **kw) < pack(slip_rpm * RPM, h=h, **kw)


@settings(max_examples=80, deadline=None)
@given(**WIDE, more=st.integers(1, 12), slip_rpm=st.floats(1.0, 5000.0), temperature=st.floats(0.0, 60.0))
def test_drag_grows_with_the_number_of_interfaces_property(ri, width, h, flow, n, more, slip_rpm, temperature):
    # the same pack flow shared by more wetted gaps: never less drag, more wherever the mist or full film acts
    kw = dict(h=h, flow=flow, ri=ri, ro=ri + width, temperature=temperature)
    assert pack(slip_rpm * RPM, n=n + more, **kw) > pack(slip_rpm * RPM, n=n, **kw)


def _first_maximum(slips, drag):
    falling = np.flatnonzero(np.diff(drag) < 0.0)
    return (None, None) if falling.size == 0 else (slips[falling[0]], drag[falling[0]])


@settings(max_examples=60, deadline=None)
@given(**WIDE, factor=st.floats(1.2, 4.0), temperature=st.floats(0.0, 60.0))
def test_more_supply_gives_a_larger_maximum_at_a_higher_slip_property(ri, width, h, flow, n, factor, temperature):
    slips = np.linspace(1.0, 5000.0, 5000) * RPM
    kw = dict(h=h, n=n, ri=ri, ro=ri + width, temperature=temperature)
    slip_1, peak_1 = _first_maximum(slips, pack(slips, flow=flow, **kw))
    slip_2, peak_2 = _first_maximum(slips, pack(slips, flow=flow * factor, **kw))
    if slip_2 is None:  # the larger supply keeps the film full over the whole validity range
        assert slip_1 is None or pack(slips[-1], flow=flow * factor, **kw) > peak_1
        return
    assert slip_1 is not None
    assert peak_2 > peak_1 and slip_2 > slip_1


def test_flow_limited_rejects_a_mist_thicker_than_the_oil():
    with pytest.raises(ValueError, match="^mist_viscosity = .*below dynamic_viscosity"):
        clutch_drag_flow_limited(10.0, RI, RO, H, N, Q, RHO, MU, 2 * MU)


def test_paper_variant_is_yuan_as_printed_for_one_gap_with_the_pack_flow():
    oil = atf_properties(40.0)
    for slip in (10.0, 100.0, 400.0, 1500.0):
        expected = clutch_drag_yuan(slip, RI, RO, H, 1, N * Q, oil.density, oil.dynamic_viscosity, oil.surface_tension,
                                    THETA, variant="paper")
        assert pack(slip, variant="paper") == expected
    # low slip: one gap of the Newtonian pack
    assert pack(1.0, variant="paper") == pytest.approx(pack(1.0) / N, rel=0.01)


def test_paper_variant_uses_the_printed_g_r_switch_and_capillary_reading():
    # eq 14 with G_r = (1/12)(1 + 0.00069 Re^0.95), f = 0.885 Re^-0.367 from Re 500, C_s = 2 pi sigma cos / h
    slip = 4000.0  # Re_h at r_i = 853.4 * 4000 * 0.06 * 1.5e-4 / 0.029 = 1059 > 500
    r = clutch_effective_radius_yuan(slip, RI, RO, H, Q, RHO, MU, SIGMA, THETA, variant="paper")
    re_i = RHO * slip * RI * H / MU
    f = 0.885 * re_i**-0.367
    a = 0.5 * RHO * slip**2 * (f + 0.25)
    g_r = (1.0 + 0.00069 * re_i**0.95) / 12.0
    b = MU * Q / (2 * math.pi * 0.5 * (RI + RO) * H**3 * g_r)
    c = PAPER_CAPILLARY_FACTOR * SIGMA * math.cos(THETA) / H
    assert PAPER_CAPILLARY_FACTOR == pytest.approx(2 * math.pi)
    assert r < RO
    assert a * (r**2 - RI**2) - b * (r - RI) - c == pytest.approx(0.0, abs=1e-9 * c)
    # at Re 503 (between the printed 500 and the continuous 506.6) the two variants' f differ
    from dctsync.drag.clutch import _yuan_flow_coefficients_from_log
    assert _yuan_flow_coefficients_from_log(math.log(503.0), 0.0)[0] == pytest.approx(0.885 * 503.0**-0.367, rel=1e-14)
    assert _yuan_flow_coefficients_from_log(math.log(503.0), 1.0)[0] == 0.09


# ----------------------------------------------------------------------------- co-rotating plates (a DCT's drum)


def test_pumping_of_two_turning_plates_is_the_couette_poiseuille_integral():
    # laminar film, walls at w1 and w2 = w1 + dw: mean radial velocity (h^2/mu) int_0^1 rho r (w1 + dw z)^2 z(1-z)/2 dz
    # = (rho r h^2 / mu)(w1^2/12 + w1 dw/12 + dw^2/40) = (rho r h^2 / (40 mu)) w_p^2, w_p^2 = w1^2 + w2^2 + 4/3 w1 w2
    from scipy.integrate import quad

    from dctsync.drag.clutch import _pumping_speed_squared_kernel
    w1, dw = 170.0, 58.0
    integral = quad(lambda z: (w1 + dw * z) ** 2 * z * (1 - z) / 2, 0.0, 1.0)[0]
    assert _pumping_speed_squared_kernel(dw, w1) == pytest.approx(40.0 * integral, rel=1e-12)
    assert _pumping_speed_squared_kernel(dw, 0.0) == dw * dw  # one plate set at rest: the rig's slip


def test_a_turning_drum_empties_the_gap_that_the_slip_alone_would_fill():
    # the same slip with the drum at 1620 rpm (the 4-3 downshift's engine) pumps the film out far earlier
    slip = 0.5 * onset_slip(Q)
    assert clutch_film_radius_flow_limited(slip, RI, RO, H, Q, RHO, MU) == RO
    assert clutch_film_radius_flow_limited(slip, RI, RO, H, Q, RHO, MU, drum_speed=1620 * RPM) < RO
    still = clutch_drag_flow_limited(slip, RI, RO, H, N, Q, RHO, MU, MIST)
    turning = clutch_drag_flow_limited(slip, RI, RO, H, N, Q, RHO, MU, MIST, drum_speed=1620 * RPM)
    assert 0.0 < turning < still


def test_drum_drag_is_odd_under_swapping_the_plates_and_under_reversal():
    drum, slip = 170.0, 58.0
    args = (RI, RO, H, N, Q, RHO, MU, MIST)
    forward = clutch_drag_flow_limited(slip, *args, drum_speed=drum)
    assert clutch_drag_flow_limited(-slip, *args, drum_speed=drum + slip) == pytest.approx(-forward, rel=1e-12)
    assert clutch_drag_flow_limited(-slip, *args, drum_speed=-drum) == pytest.approx(-forward, rel=1e-12)
    assert clutch_drag_flow_limited(0.0, *args, drum_speed=drum) == 0.0


def test_drum_speed_nan_is_refused():
    with pytest.raises(ValueError, match="^drum_speed = .*NaN"):
        clutch_drag_flow_limited(10.0, RI, RO, H, N, Q, RHO, MU, MIST, drum_speed=float("nan"))
