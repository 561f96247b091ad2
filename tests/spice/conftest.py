"""Fixtures of the ngspice tests: one real solver-verification run shared by the module's tests."""

from __future__ import annotations

import pytest

from reflexsim.params import BoardParams


@pytest.fixture(scope="session")
def verification_result():
    """The full solver verification (every part and the whole board) on default parameters."""
    from reflexsim.spice.verification import run_verification

    return run_verification(BoardParams())
