"""The forced linear oscillator of the compliant contacts (tests/test_dog_contact.py, tests/test_ring_contact.py)."""

from __future__ import annotations

import math

import numpy as np


def oscillator_peak(k, c, mass, accel, v0):
    """Largest ``k δ + c δ'`` over the first half damped period of ``m δ'' + c δ' + k δ = m A`` from δ = 0, δ' = v0
    (underdamped), on the exact solution [N]."""
    omega = math.sqrt(k / mass)
    zeta = c / (2.0 * math.sqrt(k * mass))
    root = complex(-zeta * omega, omega * math.sqrt(1.0 - zeta * zeta))
    static = mass * accel / k
    a = complex(-static / 2.0, (-static / 2.0 * root.real - v0 / 2.0) / root.imag)
    t = np.linspace(0.0, math.pi / root.imag, 200_001)
    wave = a * np.exp(root * t)
    delta = static + 2.0 * wave.real
    rate = 2.0 * (root * wave).real
    return float(np.max(k * delta + c * rate))
