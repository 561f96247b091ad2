"""Every shipped netlist runs as is in plain ``ngspice -b`` and carries the params' defaults."""

from __future__ import annotations

import math
import re
import subprocess

import pytest

from reflexsim.params import BoardParams
from reflexsim.spice.template import NETLIST_DIR, board_values, netlist_params

NETLISTS = sorted(NETLIST_DIR.glob("*.cir"))
#: ngspice output lines that report a failure (measurements included: each testbench's
#: default stimulus must produce every measurement it declares).
FAILURE = re.compile(r"error|failed|abort|too small|singular", re.IGNORECASE)


@pytest.mark.parametrize("path", NETLISTS, ids=[p.stem for p in NETLISTS])
def test_runs_in_plain_ngspice_batch(path):
    proc = subprocess.run(["ngspice", "-b", path.name], cwd=NETLIST_DIR, capture_output=True,
                          text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    bad = [ln for ln in (proc.stdout + proc.stderr).splitlines() if FAILURE.search(ln)]
    assert bad == []
    # every .meas printed a number
    meas = re.findall(r"^\.meas\s+tran\s+(\w+)", path.read_text(), re.MULTILINE | re.IGNORECASE)
    for name in meas:
        assert re.search(rf"^{name.lower()}\s+=\s+[-+0-9.e]+", proc.stdout, re.MULTILINE), name


@pytest.mark.parametrize("path", NETLISTS, ids=[p.stem for p in NETLISTS])
def test_defaults_are_the_board_defaults(path):
    declared = netlist_params(path.read_text())
    board = board_values(BoardParams())
    shared = [k for k in declared if k in board]
    assert shared, "a netlist must take its figures from BoardParams"
    for k in shared:
        assert math.isclose(float(declared[k]), board[k], rel_tol=1e-12, abs_tol=0.0), k
    # every non-stimulus parameter is a board parameter (no second copy of a figure)
    others = [k for k in declared if k not in board and not k.startswith("tb_")]
    assert others == []


def test_expected_parts_present():
    stems = {p.stem for p in NETLISTS}
    assert {"comparator", "ne555", "fet_inverter", "ntc_divider", "hbridge", "motor",
            "reflex_board"} <= stems
    text = (NETLIST_DIR / "lib" / "ne555.sub").read_text()
    assert ".subckt NE555 gnd trig out reset ctrl thresh dis vcc" in text
    assert ".subckt LM393 inp inn out vcc gnd" in (NETLIST_DIR / "lib" / "lm393.sub").read_text()
    assert ".subckt FETINV in out vdd gnd" in (NETLIST_DIR / "lib" / "fet_inverter.sub").read_text()
