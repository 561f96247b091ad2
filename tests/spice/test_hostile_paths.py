"""No path text reaches a netlist: netlists copied below a hostile folder name still run, and
nothing in the name executes (includes are inlined, ngspice runs in a private temp folder)."""

from __future__ import annotations

import shutil

import pytest

from reflexsim.spice import run_cli, run_shared
from reflexsim.spice.template import NETLIST_DIR, render
from reflexsim.validation import ParameterError

#: A folder name with a space, quotes, a semicolon and a newline followed by a control block
#: that would create the marker file if ngspice ever read it.
HOSTILE = "a b'c\";d\n.control\nshell touch MARKER\n.endc\n"


@pytest.fixture()
def hostile_copy(tmp_path):
    root = tmp_path / HOSTILE / "netlists"
    shutil.copytree(NETLIST_DIR, root)
    return root


@pytest.mark.parametrize("backend", ["cli", "shared"])
def test_netlists_below_a_hostile_path_run_and_inject_nothing(hostile_copy, tmp_path,
                                                              monkeypatch, backend):
    monkeypatch.chdir(tmp_path)
    text = render(hostile_copy / "ne555.cir", None, {"tb_stop": 0.35, "tb_max_step": 2e-3})
    assert "MARKER" not in text and str(tmp_path) not in text
    tr = (run_cli if backend == "cli" else run_shared)(text, "ne555.cir")
    assert tr["out"].max() > 3.0  # the monostable fired: the inlined subcircuit was used
    assert not list(tmp_path.rglob("MARKER"))


def test_an_include_outside_the_netlist_folder_is_refused(tmp_path):
    (tmp_path / "x.cir").write_text(".include ../../etc/passwd\n.end\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="below"):
        render(tmp_path / "x.cir")
