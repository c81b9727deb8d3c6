"""Fixtures: the chapter VI design models, built from the scenario files (weights in TOML)."""

from __future__ import annotations

import pytest

from ._helpers import DesignCase, design_case


@pytest.fixture(scope="session")
def heli() -> DesignCase:
    return design_case("helicopter-failure")


@pytest.fixture(scope="session")
def dutch() -> DesignCase:
    return design_case("dutch-roll-oscillation")
