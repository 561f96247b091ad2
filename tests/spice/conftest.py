"""Fixtures of the ngspice tests: one real crosscheck run shared by the module's tests."""

from __future__ import annotations

import pytest

from reflexsim.params import BoardParams


@pytest.fixture(scope="session")
def crosscheck_result():
    """The full crosscheck (every part and the whole board) on default parameters."""
    from reflexsim.spice.crosscheck import run_crosscheck

    return run_crosscheck(BoardParams())
