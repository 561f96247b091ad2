"""The paper's reflex board as a composition of parts wired by their ports.

Each part (:mod:`reflexsim.blocks`) declares its states, ports, flows, guards and
transitions; here they are only instantiated from :class:`~reflexsim.params.BoardParams`
and wired:

.. code-block:: text

    contact.contact ─► thermal.contact          (the object touches the finger)
    thermal.temp ────► comparator.temp          (the bead through its divider)
                     └► hbridge.temp            (reported with reflex.fired)
    comparator.sink ─► node.sink                (open collector on the pull-up node)
    node.vcomp ──────► timer555.trigger
    timer555.vq ─────► fet_inverter.gate, q_in.in, q_sense.in
    fet_inverter.vqbar ► qbar_in.in
    q_in.out ────────► hbridge.q      qbar_in.out ─► hbridge.qbar
    hbridge.drive ───► motor.drive    motor.released ─► contact.released

The MCU's pins (``cmd1``, ``cmd2`` to the bridge, ``reset_n`` to the 555) are the board's
``pins``; what it reads (the ADC input ``adc``, ``q_sense``, the ``released`` sensor, the
bead ``temp`` and the finger ``gap``) are its ``sensors``. :class:`reflexsim.engine.Simulator`
runs it; this module says nothing about time.
"""

from __future__ import annotations

from .blocks import comparator as cmp
from .blocks import fet_inverter as fet
from .blocks import gripper as grp
from .blocks import hbridge as hb
from .blocks import thermal as th
from .blocks import thermistor as ntc
from .blocks import timer555 as t555
from .hybrid import Board, LogicInput, Part, Threshold, register_builder
from .params import BoardParams

__all__ = ["ReflexBoard", "paper_board", "Threshold", "SIGNALS", "WIRES", "PINS", "SENSORS"]

#: Recorded signals of the paper's board and their units, in trace order.
SIGNALS: tuple[tuple[str, str], ...] = (
    ("temp_bead_c", "degC"),
    ("v_div", "V"),
    ("v_threshold", "V"),
    ("v_comp", "V"),
    ("v_cap", "V"),
    ("v_q", "V"),
    ("v_qbar", "V"),
    ("cmd1", "1"),
    ("cmd2", "1"),
    ("reset_n", "1"),
    ("in1", "1"),
    ("in2", "1"),
    ("v_motor", "V"),
    ("i_motor", "A"),
    ("omega_out", "rad/s"),
    ("gap_m", "m"),
)

#: The paper board's wiring, ``(output, input)``.
WIRES: tuple[tuple[str, str], ...] = (
    ("contact.contact", "thermal.contact"),
    ("thermal.temp", "comparator.temp"),
    ("thermal.temp", "hbridge.temp"),
    ("comparator.sink", "node.sink"),
    ("node.vcomp", "timer555.trigger"),
    ("timer555.vq", "fet_inverter.gate"),
    ("timer555.vq", "q_in.in"),
    ("timer555.vq", "q_sense.in"),
    ("fet_inverter.vqbar", "qbar_in.in"),
    ("q_in.out", "hbridge.q"),
    ("qbar_in.out", "hbridge.qbar"),
    ("hbridge.drive", "motor.drive"),
    ("motor.released", "contact.released"),
)

#: The MCU's outputs into the board.
PINS = {"cmd1": "hbridge.cmd1", "cmd2": "hbridge.cmd2", "reset_n": "timer555.reset_n"}
#: What a controller reads of the board.
SENSORS = {"adc": "thermal.v_div", "temp": "thermal.temp", "q_sense": "q_sense.out",
           "released": "motor.released", "gap": "motor.gap_m"}


class ReflexBoard(Board):
    """The paper's board (Fig. 3) built from parameters: one :class:`~reflexsim.hybrid.Board`.

    Parameters
    ----------
    p : BoardParams
        All parameters (``hbridge.override_enabled`` connects the reflex).
    extra_parts, extra_wires : sequence, optional
        Parts and wires added to (or, by reusing a name, replacing) the paper's: the way a
        variant is built (see ``examples/two_thermistors.py``).
    drop_wires : sequence of (str, str), optional
        Wires of the paper's board a variant removes.
    trace : sequence of str, optional
        Recorded signals (default: :data:`SIGNALS`, then any the extra parts add).
    """

    def __init__(self, p: BoardParams, *, extra_parts=(), extra_wires=(), drop_wires=(),
                 trace=None) -> None:
        s, sc = p.supply, p.scenario
        self.v_logic = s.logic_v
        self.divider = ntc.NtcDivider(p.thermistor, s.logic_v, p.comparator.bias_current_a)
        thermal = th.BeadThermal("thermal", p.thermal, self.divider, sc.object_temp_c,
                                 sc.ambient_c)
        comp = cmp.Comparator("comparator", p.comparator, s.logic_v, self.divider)
        motor = grp.GripperDrive("motor", p.motor, p.gripper, sc.object_width_m,
                                 sc.release_clearance_m)
        parts: dict[str, Part] = {
            "contact": grp.ObjectContact("contact", sc.contact_s, sc.object_temp_c),
            "thermal": thermal,
            "comparator": comp,
            "node": cmp.OpenCollectorNode("node", p.comparator, s.logic_v),
            "timer555": t555.Timer555("timer555", p.timer555),
            "fet_inverter": fet.FetInverter("fet_inverter", p.fet, s.logic_v),
            "q_in": LogicInput("q_in", p.hbridge.v_in_rise_v, p.hbridge.v_in_fall_v, False),
            "qbar_in": LogicInput("qbar_in", p.hbridge.v_in_rise_v, p.hbridge.v_in_fall_v,
                                  True),
            "q_sense": LogicInput("q_sense", p.brain.input_rise_v, p.brain.input_fall_v,
                                  False),
            "hbridge": hb.OverrideBridge("hbridge", p.hbridge, s.motor_v),
            "motor": motor,
        }
        for part in extra_parts:
            parts[part.name] = part
        dropped = set(drop_wires)
        wires = [w for w in WIRES if w not in dropped] + list(extra_wires)
        order = list(parts.values())
        self.v_trip, self.v_release = comp.v_trip, comp.v_release
        self.t_trip_c, self.t_release_c = comp.t_trip_c, comp.t_release_c
        self.thermal = thermal
        self.gpr = motor.gpr
        self._motor = motor
        if trace is None:
            known = {n for n, _ in SIGNALS}
            trace = [n for n, _ in SIGNALS] + [n for part in order for n, _ in part.signals
                                                if n not in known]
        super().__init__(order, wires, pins=PINS, sensors=SENSORS, trace=trace, params=p)

    @classmethod
    def from_params(cls, p: BoardParams) -> ReflexBoard:
        """The paper's board for ``p``."""
        return cls(p)

    def bead_target_c(self, contact: bool) -> float:
        """Temperature (°C) the bead settles at in contact with the object or in air,
        self-heating included."""
        return self.thermal.bead_target_c(contact)

    def divider_v(self, temp_c):
        """Divider voltage (V) at bead temperature ``temp_c`` (°C)."""
        return self.divider.voltage_v(temp_c)

    def gap_m(self, theta):
        """Finger gap (m) at motor angle ``theta`` (rad)."""
        return self._motor.gap_m(theta)


def paper_board(p: BoardParams) -> ReflexBoard:
    """The paper's board for ``p`` (a fresh one: parts hold their modes)."""
    return ReflexBoard(p)


register_builder(BoardParams, paper_board)
