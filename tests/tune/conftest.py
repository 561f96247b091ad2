"""Fixtures for the tuning and Monte Carlo tests."""

from __future__ import annotations

import pytest

from reflexsim.params import BoardParams


@pytest.fixture(scope="session")
def board() -> BoardParams:
    """Default parameters."""
    return BoardParams()
