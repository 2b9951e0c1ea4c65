"""Shared fixtures."""

from __future__ import annotations

import pytest

from safezone.scenario import load_scenario


@pytest.fixture(scope="session")
def default_scenario():  # type: ignore[no-untyped-def]
    """The built-in default scenario."""
    return load_scenario("default")
