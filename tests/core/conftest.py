"""Fixtures for the core (behavioural board) tests."""

from __future__ import annotations

from dataclasses import replace

import pytest

from reflexsim.params import BoardParams
from reflexsim.race import run_race


@pytest.fixture(scope="session")
def board() -> BoardParams:
    """Default parameters."""
    return BoardParams()


@pytest.fixture(scope="session")
def race(board):
    """The default race (both paths), run once per session."""
    return run_race(board)


def with_section(board: BoardParams, section: str, **values) -> BoardParams:
    """``board`` with fields of one section replaced."""
    return replace(board, **{section: replace(getattr(board, section), **values)})
