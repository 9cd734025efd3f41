"""Shared fixtures: the bundled reference transmission, loaded once, and fresh copies of its data."""

from __future__ import annotations

import copy

import pytest

from dctsync.transmission import reference_transmission


@pytest.fixture(scope="session")
def reference():
    """The bundled reference transmission (paper Tables 1-3 plus assumed geometry)."""
    return reference_transmission()


@pytest.fixture(scope="session")
def steady_reference():
    """The reference transmission with its open clutches' films steady (``clutches.*.film = "steady"``): the drag
    is then a function of the target speed alone, which phase III's quadrature needs, and the surrogate covers
    every term (with the film in time it keeps the open clutch's term exact)."""
    return reference_transmission().with_values({"clutches.*.film": "steady"})


@pytest.fixture(scope="session")
def _reference_dict(reference):
    return reference.to_dict()


@pytest.fixture
def reference_dict(_reference_dict):
    """A fresh, mutable copy of the reference transmission's file data."""
    return copy.deepcopy(_reference_dict)


@pytest.fixture(autouse=True)
def _exact_drag_unless_a_test_repeats_a_case():
    """Each test starts with no drag surrogate built (``simulate_shift``'s policy counts runs per case):
    a test sees the surrogate only if it repeats one case itself, as a user's script would."""
    from dctsync import shift

    shift._SURROGATE_USES.clear()
