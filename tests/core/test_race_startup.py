"""What ``reflexsim race --json`` loads and computes: no scipy, no matplotlib, and the brain
run not continued when no output needs its trace (the JSON unchanged)."""

from __future__ import annotations

import json
import subprocess
import sys

from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.params import BoardParams, with_value
from reflexsim.race import run_race

#: Runs the CLI in a fresh interpreter, then reports (on stderr, after the command's own
#: output) which of the heavy packages it imported.
_PROBE = """
import json, sys
from reflexsim.cli import main
rc = main(sys.argv[1:])
heavy = sorted(m for m in sys.modules if m.split('.')[0] in ('scipy', 'matplotlib'))
sys.stderr.write('HEAVY=' + json.dumps(heavy) + '\\n')
raise SystemExit(rc)
"""


def _heavy_modules(args: list[str], cwd) -> tuple[list[str], str]:
    out = subprocess.run([sys.executable, "-c", _PROBE, *args], capture_output=True,
                         text=True, cwd=cwd, timeout=120)
    assert out.returncode == 0, out.stderr
    line = [s for s in out.stderr.splitlines() if s.startswith("HEAVY=")]
    assert len(line) == 1, out.stderr
    return json.loads(line[0].removeprefix("HEAVY=")), out.stdout


def test_race_json_imports_neither_scipy_nor_matplotlib(tmp_path):
    heavy, stdout = _heavy_modules(["race", "--json"], tmp_path)
    assert heavy == []
    summary = json.loads(stdout)
    assert summary["reflex"]["outcome"] == summary["brain"]["outcome"] == "released"
    assert summary["design_rules"]  # computed from the reflex run's trace


def test_the_probe_sees_what_a_plot_imports(tmp_path):
    """The same probe with ``--plot``: matplotlib is imported (so the check above can fail),
    and still no scipy."""
    heavy, _ = _heavy_modules(["race", "--json", "--plot", str(tmp_path / "r.png")], tmp_path)
    assert any(m.startswith("matplotlib") for m in heavy)
    assert not any(m.startswith("scipy") for m in heavy)
    assert (tmp_path / "r.png").stat().st_size > 0


@given(st.floats(45.0, 90.0), st.floats(0.6, 0.72))
@settings(max_examples=6, deadline=None, derandomize=True)
def test_json_is_the_same_without_the_brain_runs_trace(object_c, pot):
    """``traced=("reflex",)`` (what ``race --json`` asks for) gives the JSON of the fully
    recorded race, to the last digit, off the defaults too; the brain run then ends at its
    decision."""
    p = with_value(with_value(BoardParams(), "scenario.object_temp_c", object_c),
                   "comparator.pot_ratio", pot)
    full = run_race(p)
    lean = run_race(p, traced=("reflex",))
    assert json.dumps(lean.to_dict()) == json.dumps(full.to_dict())
    assert lean.brain_run.trace.t_s.size == 0 < full.brain_run.trace.t_s.size
    assert lean.reflex_run.trace.t_s[-1] == full.reflex_run.trace.t_s[-1]
