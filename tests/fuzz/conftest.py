"""The fuzz suite prints its totals (tried, clear errors, tracebacks, hangs, silent accepts)
at the end of every run that collected it."""

from __future__ import annotations

from .tally import FAILURES, TALLY, summary


def pytest_terminal_summary(terminalreporter):
    if not TALLY["tried"]:
        return
    terminalreporter.write_sep("-", "fuzz counts")
    terminalreporter.write_line(summary())
    for f in FAILURES:
        terminalreporter.write_line("  " + f)
