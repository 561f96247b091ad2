"""The README's examples run as written, and its figures are the ones the commands print."""

from __future__ import annotations

import contextlib
import io
import re
import subprocess
import sys
from pathlib import Path

import pytest

from reflexsim.params import BoardParams, load_toml
from reflexsim.race import run_race

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def _toml_example() -> str:
    """The TOML example that follows 'TOML files use one table per part'."""
    tail = README.split("TOML files use one table per part", 1)[1]
    return re.search(r"```toml\n(.*?)```", tail, flags=re.S)[1]


def test_readme_toml_example_races_to_both_releases(tmp_path):
    """The README's board (pot_ratio 0.66, C = 1 µF, object at 70 °C): the firmware's 40 °C
    threshold comes before the comparator's ~40.7 °C, so the brain opens first in the reflex
    run and the override joins it; both runs release and the speed-ups are defined."""
    f = tmp_path / "board.toml"
    f.write_text(_toml_example(), encoding="utf-8")
    board = load_toml(f)
    assert board.comparator.pot_ratio == 0.66 and board.scenario.object_temp_c == 70.0
    d = run_race(board, record=False).to_dict()
    r, b = d["reflex"], d["brain"]
    assert r["outcome"] == b["outcome"] == "released"
    assert r["first_actor"] == "brain" and r["override_s"] is not None
    assert r["drive_s"] == pytest.approx(b["drive_s"], abs=1e-6)  # the same brain decision
    assert r["release_s"] < b["release_s"]  # the override adds the full supply
    assert d["speedup_motion"] > 1.0 and d["speedup_total"] > 1.0


def test_readme_python_snippet_runs():
    """The first Python snippet (pot_ratio 0.66) prints a defined speed-up."""
    snippet = next(s for s in _blocks("python") if "pot_ratio" in s and "run_race" in s)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(snippet, "README.md", "exec"), {})  # noqa: S102 - the README's own code
    first = out.getvalue().splitlines()[0]
    assert float(first) > 1.0


def test_readme_figures_are_what_the_commands_print():
    """``python docs/readme_figures.py --check``: every marked figure in the README equals
    what its command prints now (deterministic ones are recomputed; measured ones, such as
    wall times, must match the recorded benchmark run in docs/benchmarks.json)."""
    proc = subprocess.run([sys.executable, str(ROOT / "docs" / "readme_figures.py"), "--check"],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "figures checked" in proc.stdout


def test_defaults_match_the_readme_headline():
    d = run_race(BoardParams(), record=False).to_dict()
    assert d["reflex"]["first_actor"] == "reflex" and d["speedup_motion"] > 2.0
