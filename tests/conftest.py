"""Fixtures shared by the test modules."""

from __future__ import annotations

import pytest

from satsta.design import design_gains, load_design
from satsta.vehicle import load_vehicle


@pytest.fixture(scope="session")
def leonard():
    """The Leonard-class preset, used as both plant and estimate unless a test says otherwise."""
    return load_vehicle("leonard")


@pytest.fixture(scope="session")
def gains(leonard):
    """The designed gains of the four laws for the Leonard-class preset."""
    return design_gains(leonard, load_design("leonard"))
