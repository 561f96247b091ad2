"""Command-line start-up: ``reflexsim --help`` and every subcommand's ``--help``, as whole
processes, against the code before the CLI package (``BASELINE``) in the same run.

How the comparison is made (one run on this machine):

- each command line runs as ``python -m reflexsim.cli ... --help`` in a fresh process, the
  shortest wall time of ``REPEATS`` runs (the least disturbed by the other work on the
  machine);
- the same command lines run against ``BASELINE``, exported with ``git archive`` into a
  temporary folder and put first on ``PYTHONPATH`` (skipped, with the reason, when this is not
  a git checkout holding that commit);
- ``python -c pass`` is the floor: the interpreter's own start-up, which no CLI can beat.

Reported: the wall times (s), the slowest command line's time against the goal
``GOAL_S`` (0.3 s), and the before/after ratio of ``reflexsim --help``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: main at the start of the CLI restructuring (issue 11).
BASELINE = "96d0e3f"
#: Wall-time goal of any ``--help`` (s).
GOAL_S = 0.3
#: Command lines timed (every subcommand, and the top level).
COMMANDS = ([], ["race"], ["verify"], ["validate"], ["firmware", "build"], ["tune"],
            ["montecarlo"], ["sweep"], ["learn"], ["heatmap"], ["serve"], ["params"])


def _wall(argv: list[str], env: dict, repeats: int, cwd: str) -> float:
    """Shortest wall time (s) of ``repeats`` runs of ``argv`` in ``cwd`` (a neutral folder:
    ``python -m`` puts the working directory first on the import path)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(argv, env=env, cwd=cwd, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, check=True)
        best = min(best, time.perf_counter() - t0)
    return best


def _baseline_tree(tmp: str) -> Path | None:
    """``BASELINE``'s ``reflexsim/`` package exported into ``tmp/base`` (``None`` without
    git or the commit)."""
    try:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", BASELINE, "reflexsim"],
                                 capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    base = Path(tmp, "base")
    base.mkdir()
    subprocess.run(["tar", "-x", "-C", str(base)], input=archive, check=True)
    return base


def run(quick: bool = False) -> dict:
    repeats = 3 if quick else 7
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    with tempfile.TemporaryDirectory() as tmp:
        return _run(repeats, env, tmp)


def _run(repeats: int, env: dict, tmp: str) -> dict:
    neutral = Path(tmp, "cwd")
    neutral.mkdir()
    cwd = str(neutral)
    out: dict = {"python_startup_s": _wall([sys.executable, "-c", "pass"], env, repeats, cwd)}
    after = {" ".join(c) or "(top level)": _wall([sys.executable, "-m", "reflexsim.cli", *c,
                                                  "--help"], env, repeats, cwd)
             for c in COMMANDS}
    out["help_s"] = after
    slowest = max(after, key=after.get)
    out["slowest_help"] = slowest
    out["slowest_help_s"] = after[slowest]
    out["goal_s"] = GOAL_S
    base = _baseline_tree(tmp)
    if base is None:
        out["baseline"] = f"skipped: {BASELINE} not available from git here"
    else:
        benv = dict(env, PYTHONPATH=str(base))
        where = "import reflexsim; print(reflexsim.__file__)"
        check = subprocess.run([sys.executable, "-c", where], env=benv, cwd=cwd,
                               capture_output=True, text=True, check=True)
        assert check.stdout.startswith(str(base)), check.stdout  # the old code, not this one
        before = _wall([sys.executable, "-m", "reflexsim.cli", "--help"], benv, repeats, cwd)
        before_params = _wall([sys.executable, "-m", "reflexsim.cli", "params", "--help"],
                              benv, repeats, cwd)
        out["baseline"] = BASELINE
        out["before_help_s"] = before
        out["before_params_help_s"] = before_params
        out["speedup_help"] = before / after["(top level)"]
        out["speedup_params_help"] = before_params / after["params"]
    out["goals_met"] = {"every --help under 0.3 s": out["slowest_help_s"] < GOAL_S}
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run(quick="--quick" in sys.argv), indent=2))
