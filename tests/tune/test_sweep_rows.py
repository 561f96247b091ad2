"""The sweep's library half (moved out of the command handler): rows for boards that cannot
run, and the CSV cells of a row."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from reflexsim.params import BoardParams, check_runnable, with_value
from reflexsim.sweep import COLUMNS, RULES, csv_cells, runnable_rows


def test_a_board_that_trips_at_rest_gets_an_empty_row_with_the_reason():
    """Ambient 45 °C is above the default ~39.6 °C trip level: no race, the note says why
    (the same words check_runnable uses) and no design rule is flagged."""
    hot = with_value(BoardParams(), "scenario.ambient_c", 45.0)
    try:
        check_runnable(hot)
    except ValueError as exc:
        why = str(exc)
    else:  # pragma: no cover - the premise of the test
        raise AssertionError("a 45 °C ambient should trip the default board at rest")
    ((combo, row),) = list(runnable_rows([((45.0,), hot)]))
    assert combo == (45.0,)
    assert row["note"] == why
    assert all(row[r] is False for r in RULES)
    assert all(row[c] is None for c in COLUMNS if c not in RULES and c != "note")


@given(combo=st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1,
                      max_size=3),
       x=st.floats(allow_nan=False, allow_infinity=False), flag=st.booleans(),
       text=st.text(max_size=10))
def test_cells_read_back_exactly(combo, x, flag, text):
    """Floats in full precision (read back bit for bit), booleans as true/false, None as an
    empty cell, the axis values first."""
    row = dict.fromkeys(COLUMNS)
    row["reflex_trip_s"] = x
    row["rule_current"] = flag
    row["note"] = text
    cells = csv_cells(combo, row)
    assert len(cells) == len(combo) + len(COLUMNS)
    assert [float(c) for c in cells[:len(combo)]] == combo
    tail = dict(zip(COLUMNS, cells[len(combo):], strict=True))
    got = float(tail["reflex_trip_s"])
    assert got == x and math.copysign(1.0, got) == math.copysign(1.0, x)
    assert tail["rule_current"] == ("true" if flag else "false")
    assert tail["note"] == text and tail["reflex_release_s"] == ""
