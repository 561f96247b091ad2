"""Outcome counting for the fuzz suite: every hostile input tried is classified as a clear
error, a traceback, a hang or a silent accept (or a correct accept of a valid input), and the
session's totals are printed at the end of the run (see ``conftest.py``).

Run ``python -m pytest tests/fuzz -q`` to see the counts.
"""

from __future__ import annotations

import contextlib
import io
import signal
import traceback
from collections import Counter
from dataclasses import dataclass

from reflexsim.cli import main

__all__ = ["TALLY", "FAILURES", "Outcome", "run_cli", "record", "summary", "HANG_S", "OUTCOMES"]

#: Longest a refused command may take (s): validation happens before any work, so a bad input
#: is answered in well under a second even on a busy machine; more is counted as a hang.
HANG_S = 20
OUTCOMES = ("clear_error", "traceback", "hang", "silent_accept", "accepted_valid")
#: Totals over the session, by outcome; ``tried`` counts every input.
TALLY: Counter = Counter()
#: The first few failures, for the summary.
FAILURES: list[str] = []


@dataclass(frozen=True)
class Outcome:
    """What one input did."""

    kind: str
    rc: int | None
    stderr: str
    detail: str = ""
    stdout: str = ""


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang()


def run_cli(argv: list[str], *, bad: bool) -> Outcome:
    """Run ``reflexsim argv`` in this process and classify it.

    ``bad``: the input is invalid (it must be refused with a one-line error, exit 2; a
    failed build may add the compiler's diagnostics as an indented block below that line).
    """
    err, out = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_S)
    rc: int | None = None
    detail = ""
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            try:
                rc = main(argv)
            except SystemExit as exc:  # argparse
                rc = int(exc.code or 0) if not isinstance(exc.code, str) else 2
    except _Hang:
        kind = "hang"
    except BaseException:  # noqa: BLE001 - that is what is being counted
        kind = "traceback"
        detail = traceback.format_exc(limit=3)
    else:
        text = err.getvalue().strip()
        lines = text.splitlines()
        if rc == 2 and "Traceback" not in text and (len(lines) == 1 or _is_block(lines)):
            kind = "clear_error"
        elif rc == 0 and bad:
            kind = "silent_accept"
        elif rc == 0:
            kind = "accepted_valid"
        else:
            kind = "traceback"  # a non-zero exit without one clear line counts as a failure
            detail = f"rc={rc}, {len(lines)} stderr lines"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    o = Outcome(kind, rc, err.getvalue(), detail, out.getvalue())
    record(o.kind, " ".join(argv)[:120] + (f" -> {detail}" if detail else ""))
    return o


def _is_block(lines: list[str]) -> bool:
    """An error line and a tool's diagnostics under it (what a failed build prints)."""
    return lines[0].startswith("reflexsim: error: ") and all(
        ln.startswith("  | ") for ln in lines[1:])


def record(kind: str, what: str = "") -> None:
    """Count one tried input with outcome ``kind`` (one of :data:`OUTCOMES`)."""
    assert kind in OUTCOMES, kind
    TALLY["tried"] += 1
    TALLY[kind] += 1
    if kind in ("traceback", "hang", "silent_accept") and len(FAILURES) < 20:
        FAILURES.append(f"{kind}: {what}")


def summary() -> str:
    """One line of totals."""
    t = TALLY
    return (f"fuzz: tried {t['tried']}, clear errors {t['clear_error']}, tracebacks "
            f"{t['traceback']}, hangs {t['hang']}, silent accepts {t['silent_accept']} "
            f"(valid inputs accepted {t['accepted_valid']})")
