"""The part vocabulary and the board composition: wiring checks, layering of the modules."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from reflexsim.blocks.comparator import OpenCollectorNode
from reflexsim.board import PINS, SENSORS, WIRES, ReflexBoard, paper_board
from reflexsim.engine import SimulationError, Simulator
from reflexsim.hybrid import Board, LogicInput, Part, Port, affine, build_board

PKG = Path(__file__).resolve().parents[2] / "reflexsim"


def _parts(p):
    b = ReflexBoard(p)
    return list(b.parts)


def test_wiring_a_state_to_a_level_input_is_refused(board):
    parts = _parts(board)
    with pytest.raises(ValueError, match="cannot wire 'timer555.vq' .continuous. to "
                                         "'hbridge.cmd1' .level."):
        Board(parts, [("timer555.vq", "hbridge.cmd1")])


def test_a_static_map_is_not_wired_as_a_state(board):
    with pytest.raises(ValueError, match="cannot wire 'thermal.v_div': a static map"):
        Board(_parts(board), [("thermal.v_div", "comparator.temp")])


def test_an_input_driven_twice_is_refused(board):
    parts = _parts(board)
    with pytest.raises(ValueError, match="driven by two outputs"):
        Board(parts, [("q_in.out", "hbridge.q"), ("qbar_in.out", "hbridge.q")])


def test_unknown_parts_and_ports_are_named(board):
    parts = _parts(board)
    with pytest.raises(ValueError, match="no part named 'nope'"):
        Board(parts, [("nope.out", "hbridge.q")])
    with pytest.raises(KeyError, match="part 'hbridge' has no port 'x'"):
        Board(parts, [("q_in.out", "hbridge.x")])
    with pytest.raises(ValueError, match="is an input, not an output"):
        Board(parts, [("hbridge.cmd1", "hbridge.q")])


def test_a_part_name_is_unique(board):
    with pytest.raises(ValueError, match="two parts are named 'q_in'"):
        Board([LogicInput("q_in", 1.0, 0.5), LogicInput("q_in", 1.0, 0.5)], [])


def test_the_paper_board_is_a_wiring_of_its_parts(board):
    b = paper_board(board)
    assert {f"{w.src}.{w.src_port}" for w in b.wires} | {f"{w.dst}.{w.dst_port}"
                                                          for w in b.wires} == {
        e for w in WIRES for e in w}
    assert set(b.pins) == set(PINS) and set(b.sensors) == set(SENSORS)
    assert build_board(b) is b
    assert isinstance(build_board(board), ReflexBoard)  # registered for BoardParams
    with pytest.raises(TypeError, match="no board is registered for int"):
        build_board(3)


def test_inputs_start_at_their_sources_levels(board):
    b = paper_board(board)
    assert b.part("hbridge").io["qbar"] is True and b.part("hbridge").io["q"] is False
    assert b.part("thermal").io["contact"] == (board.scenario.contact_s <= 0.0)


def test_a_replaced_part_keeps_its_place_and_the_solver_names_shared_states(board):
    node = OpenCollectorNode("node", board.comparator, board.supply.logic_v,
                             inputs=("sink", "sink2"))
    b = ReflexBoard(board, extra_parts=[node])
    assert b.parts[3] is node
    sim = Simulator(b, record=False)
    assert list(sim._anchors) == ["temp", "vcomp", "vcap", "vq", "vqbar", "motor"]


def _imports(path: Path) -> set[str]:
    """Every reflexsim module ``path`` imports, at any level (function-level and
    TYPE_CHECKING imports included), as dotted names relative to the package."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    rel = path.relative_to(PKG).with_suffix("").parts
    here = rel[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(here[: len(here) - node.level + 1])
                mod = ".".join(base + ([node.module] if node.module else []))
            elif (node.module or "").startswith("reflexsim"):
                mod = node.module.removeprefix("reflexsim").lstrip(".")
            else:
                continue
            out.add(mod)
            if node.module is None:
                out.update(f"{mod}.{a.name}".lstrip(".") for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name.removeprefix("reflexsim.") for a in node.names
                       if a.name.startswith("reflexsim."))
    return out


@pytest.mark.parametrize("module, forbidden", [
    ("engine.py", {"board", "brain", "race", "simulate", "params", "blocks", "mcu", "spice"}),
    ("hybrid.py", {"board", "brain", "engine", "race", "simulate", "params", "blocks"}),
    ("board.py", {"engine", "brain", "race", "simulate", "mcu", "spice"}),
    *[(f"blocks/{p.name}", {"board", "engine", "brain", "race", "simulate", "mcu", "spice"})
      for p in sorted((PKG / "blocks").glob("*.py"))],
], ids=lambda x: x if isinstance(x, str) else "")
def test_modules_depend_only_downwards(module, forbidden):
    got = {m.split(".")[0] if not m.startswith("blocks") else "blocks" for m in
           _imports(PKG / module)}
    if module.startswith("blocks/"):
        got.discard("blocks")
    assert not got & forbidden, got & forbidden


class _RcNode(Part):
    """An RC node charging towards ``v_s`` while ``on``, discharging otherwise (test part)."""

    states = {"v": ("v_node",)}
    signals = (("v_node", "V"),)
    emits = ("x.rc.on", "x.rc.off")

    def __init__(self, name, r_ohm, c_f, v_s):
        super().__init__(name)
        self.ports = (Port("on", "level", "in", on_change=self._switched),)
        self.io["on"] = False
        self.tau, self.v_s = r_ohm * c_f, v_s

    def initial_state(self):
        return {"v": np.array([0.0])}

    def flow(self, state, s, x):
        return affine([[-1.0 / self.tau]], [(self.v_s if self.io["on"] else 0.0) / self.tau])

    def _switched(self, s, on):
        s.emit("x.rc.on" if on else "x.rc.off")
        s.reanchor("v")

    def record(self, value, levels):
        return {"v_node": value("v")[:, 0]}


class _DelayedInverter(Part):
    """Its input inverted, ``delay_s`` later (test part)."""

    def __init__(self, name, delay_s):
        super().__init__(name)
        self.ports = (Port("in", "level", "in", on_change=self._changed),
                      Port("out", "level", "out"))
        self.io.update({"in": False, "out": True})
        self.delay_s = delay_s

    def _changed(self, s, level):
        s.schedule(self.delay_s, lambda sc: sc.set("out", not level))


def test_a_part_emits_only_what_it_declares(board):
    sim = Simulator(paper_board(board), record=False)
    with pytest.raises(SimulationError, match="timer555 at t = 0 s: emits 'comparator.trip', "
                                              "which it does not declare"):
        sim._scopes["timer555"].emit("comparator.trip")


def test_the_boards_events_are_the_ones_its_parts_declare(race):
    declared = paper_board(race.params).emits
    for res in (race.reflex_run, race.brain_run):
        assert {e.kind for e in res.events if e.source == "board"} <= declared


def test_the_engine_solves_a_board_it_was_never_told_about():
    """An RC node, a Schmitt input and a delay fed back to the node: a relaxation
    oscillator. Its edges are the closed-form RC crossings plus the delay."""
    r, c, vs, hi, lo, d = 1e3, 1e-6, 5.0, 3.0, 1.0, 1e-4
    board = Board([_RcNode("rc", r, c, vs), LogicInput("schmitt", hi, lo),
                   _DelayedInverter("inv", d)],
                  [("rc.v", "schmitt.in"), ("schmitt.out", "inv.in"), ("inv.out", "rc.on")],
                  sensors={"temp": "rc.v"})
    sim = Simulator(board)  # the inverter's output starts high: the node charges
    sim.advance_to(0.02)
    tau = r * c
    ev = sim.events
    on, off = ev.of_kind("x.rc.on"), ev.of_kind("x.rc.off")
    # Charging from 0 V: the input reaches `hi` at -tau ln(1 - hi/vs), the node stops
    # charging `d` later; it then decays from that value, crosses `lo`, and so on.
    v_top = vs + (hi - vs) * math.exp(-d / tau)
    t_up = -tau * math.log(1.0 - hi / vs)
    t_down = tau * math.log(v_top / lo)
    assert off[0].t_s == pytest.approx(t_up + d, abs=1e-12)
    assert on[0].t_s == pytest.approx(t_up + d + t_down + d, abs=1e-12)
    v_bottom = lo * math.exp(-d / tau)
    period = tau * math.log((vs - v_bottom) / (vs - hi)) + d + t_down + d
    assert off[2].t_s - off[1].t_s == pytest.approx(period, abs=1e-12)
    res = sim.finish()
    assert res.trace.names == ("v_node",) and res.trace["v_node"].max() <= v_top + 1e-12
    np.testing.assert_allclose(sim.predict_temp_c([sim.t_s]), sim.value("v"), rtol=1e-15)
