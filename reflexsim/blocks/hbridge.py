"""Reflex override and H-bridge.

Override (paper Fig. 2): the 555's Q and the inverter's Q̄ gate the microcontroller commands,
``IN1 = CMD1 OR Q`` and ``IN2 = CMD2 AND Q̄``, so a fired reflex forces ``V_out1 = V_cc``,
``V_out2 = GND`` (open the gripper at the full motor supply). ``override_enabled = False``
disconnects the reflex (brain-only operation).

Bridge truth table (DRV8871 datasheet, Table "H-bridge control"): 10 forward, 01 reverse,
00 coast (outputs high-impedance; inductive current returns through the body diodes), 11 brake
(both low sides on). Driver styles:

- ``"mosfet"``: DRV8871-class, the motor sees the supply through the high- plus low-side
  on-resistance (565 mΩ typ total); supply 6.5–45 V;
- ``"l298"``: bipolar L298-style, a saturation drop ``max(v_floor_v, v_sat_v + r_sat_ohm ·
  i)`` for the current ``i`` in the driven direction (:func:`l298_drop_v`; datasheet total
  drop 1.8–3.2 V at 1 A; defaults 1.2 V + 1.0 Ω ⇒ 2.2 V at 1 A, never below 2.0 V); supply up
  to 46 V. The drop opposes the driven direction (the current flows that way whenever the
  bridge drives).

The L298's low-current floor ``v_floor_v``: the affine law is fitted near the datasheet's
1 A test current, but a Darlington cannot drop less than its junctions. The conducting source
is an emitter-follower Darlington under a saturated pre-driver (``V_CE,sat(pre) + 2 V_BE``)
and the sink a saturating Darlington (``V_CE,sat(driver) + V_BE``): three base-emitter
junctions, ~0.6 V each at the tens of mA below the knee, plus two small saturated transistors
(~0.1 V each), 2.0 V. Below the knee current :func:`l298_knee_current_a` (0.8 A at the
defaults) the bridge is a constant drop (no series resistance), above it the affine law: a
driven state is two affine pieces of the current, :func:`drive_segments`, joined
continuously at the knee. ``v_floor_v ≤ v_sat_v`` puts the knee at or below zero current (the
floor then never binds while the bridge drives current its way).

Switching delay (:func:`propagation_delay_s`): the MOSFET bridge's ``t_prop_s``; the L298's
``l298_t_prop_s``, from ST's switching characteristics (V_i switching, I_L = 2 A resistive):
sources turn off T1 = 1.5 µs (fall T2 0.2 µs) and on T3 = 2.0 µs after the input, sinks off
T5 = 0.7 µs and on T7 = 1.6 µs. A coast starts when the *later* of the conducting source and
sink turns off, the source (T1): in between, the winding current circulates through the
still-on source and one upper diode, whose ~2-3 V lose a few mA against the 30 V-plus clamp
of the coast that follows. One delay serves both edges: the turn-on (T3) is 0.5 µs later
than it (not modelled apart).

Brake (both low sides on, each half the switch resistance ``r/2``): the winding current
returns through both low sides, up through one of them. Beside that switch sits a free-wheel
diode (cathode to the output): once the switch's drop ``|i| r/2`` reaches the diode's
``v_diode_v`` the diode conducts and clamps that half at ``v_diode_v``. The brake is then a
piecewise-affine source in the current, :func:`drive_segments`: ``(0, r)`` while
``|i| ≤ i_d = 2 v_d / r`` (:func:`brake_diode_current_a`), ``(∓v_d, r/2)`` beyond (continuous
at ``±i_d``, where both give ``2 v_d``). An ideal diode (no series resistance): the part's
one forward drop, as in coast.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from ..validation import check_fields, choice, flag, param

__all__ = ["HBridgeParams", "BridgeState", "override_mux", "bridge_state", "drive_source",
           "SUPPLY_RANGE_V", "Segment", "propagation_delay_s", "brake_diode_current_a",
           "drive_segments", "segment_at", "l298_drop_v", "l298_knee_current_a",
           "load_current_a", "l298_forward_pieces", "L298_V_FLOOR_V"]

BridgeState = Literal["forward", "reverse", "coast", "brake"]
DriverStyle = Literal["mosfet", "l298"]

#: Supply range (V) per driver style: DRV8871 6.5–45 V, L298 V_s up to 46 V (V_s ≥ V_IH + 2.5).
SUPPLY_RANGE_V: dict[str, tuple[float, float]] = {"mosfet": (6.5, 45.0), "l298": (4.5, 46.0)}

#: The L298's low-current drop floor (V): three base-emitter junctions of the conducting
#: Darlingtons (2 × source, 1 × sink, ~0.6 V each below the knee) plus the saturated source
#: pre-driver and sink driver (~0.1 V each); see the module notes.
L298_V_FLOOR_V = 2.0  # 3 × 0.6 V + 2 × 0.1 V


@dataclass(frozen=True, slots=True)
class HBridgeParams:
    """Override gates and H-bridge driver."""

    style: DriverStyle = choice("mosfet", ("mosfet", "l298"), doc="driver style")
    override_enabled: bool = flag(True, doc="reflex Q/Q̄ connected to the override gates")
    r_on_ohm: float = param(0.565, "ohm", 0.0, 100.0,
                            doc="MOSFET bridge HS+LS on-resistance (DRV8871: 565 mΩ typ)")
    v_sat_v: float = param(1.2, "V", 0.0, 5.0, doc="L298 constant part of the total drop")
    r_sat_ohm: float = param(1.0, "ohm", 0.0, 100.0, doc="L298 current-dependent part of the drop")
    v_floor_v: float = param(L298_V_FLOOR_V, "V", 0.0, 5.0,
                             doc="L298 low-current floor of the total drop (Darlington "
                                 "junctions: 3 V_BE + 2 V_CE,sat)")
    v_diode_v: float = param(0.8, "V", 0.0, 2.0, doc="free-wheel diode forward drop (coast)")
    v_in_rise_v: float = param(1.25, "V", 0.0, 5.0,
                               doc="input switching level, rising (DRV8871: V_IH ≤ 1.5 V)")
    v_in_fall_v: float = param(0.75, "V", 0.0, 5.0,
                               doc="input switching level, falling (DRV8871: V_IL ≥ 0.5 V)")
    t_prop_s: float = param(1e-6, "s", 0.0, 1e-3,
                            doc="MOSFET bridge input-to-output propagation delay "
                                "(DRV8871-class, ~1 µs)")
    l298_t_prop_s: float = param(1.5e-6, "s", 0.0, 1e-3,
                                 doc="L298 input-to-output delay: ST's T1 (V_i), the source "
                                     "current turn-off delay, 1.5 µs typ at 2 A")

    def __post_init__(self) -> None:
        check_fields(self)
        if self.v_in_fall_v > self.v_in_rise_v:
            from ..validation import ParameterError

            raise ParameterError("v_in_fall_v", self.v_in_fall_v,
                                 f"must not exceed v_in_rise_v = {self.v_in_rise_v:g} V")


def propagation_delay_s(p: HBridgeParams) -> float:
    """Delay (s) from a bridge input's change to the outputs' (the style's own figure, see
    the module notes)."""
    return p.t_prop_s if p.style == "mosfet" else p.l298_t_prop_s


def override_mux(cmd1: bool, cmd2: bool, q: bool, qbar: bool,
                 p: HBridgeParams) -> tuple[bool, bool]:
    """Bridge inputs ``(IN1, IN2)`` from the MCU commands and the reflex signals."""
    if not p.override_enabled:
        return cmd1, cmd2
    return cmd1 or q, cmd2 and qbar


def bridge_state(in1: bool, in2: bool) -> BridgeState:
    """Bridge state for the input pair (DRV8871 truth table)."""
    if in1 and not in2:
        return "forward"
    if in2 and not in1:
        return "reverse"
    return "brake" if in1 else "coast"


def drive_source(state: BridgeState, supply_v: float, p: HBridgeParams) -> tuple[float, float]:
    """Thevenin source ``(V, R)`` (V, Ω) the bridge presents to the motor while it drives:
    the affine law (the L298's above its knee; its floor below, :func:`drive_segments`).

    Coast is not a source (the bridge is high-impedance): see the motor's clamp mode.
    """
    if state == "coast":
        raise ValueError("coast has no Thevenin source; the motor clamps through the diodes")
    if state == "brake":
        return 0.0, (p.r_on_ohm if p.style == "mosfet" else p.r_sat_ohm)
    sign = 1.0 if state == "forward" else -1.0
    if p.style == "mosfet":
        return sign * supply_v, p.r_on_ohm
    return sign * (supply_v - p.v_sat_v), p.r_sat_ohm


class Segment(NamedTuple):
    """One affine piece of a bridge's source: for winding currents ``i_lo ≤ i ≤ i_hi`` (A)
    the bridge presents ``v_src − r_series · i`` (V, Ω)."""

    i_lo: float
    i_hi: float
    v_src: float
    r_series: float


def brake_diode_current_a(p: HBridgeParams) -> float:
    """Winding current (A, magnitude) at which the brake's free-wheel diode starts to conduct
    beside the low side the current flows up through: ``2 v_diode / r`` (``r`` the two low
    sides together); ``inf`` for an ideal switch (``r = 0``: it never drops), ``0`` for a
    zero-drop diode (it conducts at once)."""
    _, r = drive_source("brake", 0.0, p)
    if r <= 0.0:
        return math.inf
    return 2.0 * p.v_diode_v / r


def l298_drop_v(i_a, p: HBridgeParams):
    """The L298's total drop (V) at the current ``i_a`` (A, in the driven direction; scalar
    or array): ``max(v_floor_v, v_sat_v + r_sat_ohm · i)`` (module notes)."""
    return np.maximum(p.v_floor_v, p.v_sat_v + p.r_sat_ohm * np.asarray(i_a, dtype=float))


def l298_knee_current_a(p: HBridgeParams):
    """Current (A, in the driven direction) where the L298's affine drop meets its floor,
    ``(v_floor_v − v_sat_v) / r_sat_ohm``; ``-inf`` when the floor never binds (``v_floor_v ≤
    v_sat_v`` with no resistance), ``inf`` when the drop is the floor at every current
    (``r_sat_ohm = 0`` below the floor). Array-safe (fields may be per-variant arrays)."""
    dv = np.asarray(p.v_floor_v - p.v_sat_v, dtype=float)
    r = np.asarray(p.r_sat_ohm, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(r > 0.0, dv / np.where(r > 0.0, r, 1.0),
                     np.where(dv > 0.0, np.inf, -np.inf))
    return float(k) if k.ndim == 0 else k


def l298_forward_pieces(supply_v, p: HBridgeParams):
    """The driven-forward L298 source, array-safe: ``(i_k, (v_lo, r_lo), (v_hi, r_hi))``,
    the knee current (A, :func:`l298_knee_current_a`), the floor below it (``V_s −
    v_floor_v``, no series resistance) and the affine law above (``V_s − v_sat_v``,
    ``r_sat_ohm``) (V, Ω); reverse is the same with the signs of current and voltage
    turned."""
    return (l298_knee_current_a(p), (supply_v - p.v_floor_v, 0.0 * p.r_sat_ohm),
            (supply_v - p.v_sat_v, p.r_sat_ohm))


def drive_segments(state: BridgeState, supply_v: float, p: HBridgeParams,
                   ) -> tuple[Segment, ...]:
    """The bridge's source in ``state`` as affine pieces of the winding current, ordered by
    current and covering all of it (a driven MOSFET state is one piece, :func:`drive_source`;
    a driven L298 state two, its floor below the knee and the affine law above; the brake
    has three once its diode can conduct, see the module notes).

    Parameters
    ----------
    state : {"forward", "reverse", "brake"}
    supply_v : float
        Bridge supply (V).
    p : HBridgeParams

    Returns
    -------
    tuple of Segment
        ``(i_lo, i_hi, v_src, r_series)`` (A, A, V, Ω), contiguous from ``-inf`` to ``inf``.
    """
    v, r = drive_source(state, supply_v, p)
    if state != "brake":
        if p.style == "mosfet":
            return (Segment(-math.inf, math.inf, v, r),)
        i_k, (v_lo, r_lo), _ = l298_forward_pieces(supply_v, p)
        sign = 1.0 if state == "forward" else -1.0
        floor = Segment(-math.inf, math.inf, sign * v_lo, r_lo)
        if i_k == math.inf:
            return (floor,)
        if i_k == -math.inf:
            return (Segment(-math.inf, math.inf, v, r),)
        # the floor below the knee in the driven direction, the affine law above it
        if sign > 0:
            return (floor._replace(i_hi=i_k), Segment(i_k, math.inf, v, r))
        return (Segment(-math.inf, -i_k, v, r), floor._replace(i_lo=-i_k))
    i_d = brake_diode_current_a(p)
    if math.isinf(i_d):
        return (Segment(-math.inf, math.inf, v, r),)
    vd = p.v_diode_v
    if i_d == 0.0:
        # a zero-drop diode shorts the switch whenever it carries current: one half remains
        return (Segment(-math.inf, math.inf, 0.0, 0.5 * r),)
    return (Segment(-math.inf, -i_d, vd, 0.5 * r), Segment(-i_d, i_d, v, r),
            Segment(i_d, math.inf, -vd, 0.5 * r))


def load_current_a(segments: tuple[Segment, ...], r_load_ohm: float,
                   v_back_v: float = 0.0) -> float:
    """Steady current (A) the pieces drive into a load ``r_load_ohm`` (Ω, > 0) against the
    voltage ``v_back_v`` (V): the piece whose own solution ``(v_src − v_back)/(r_series +
    r_load)`` lies in its range (the source falls, the load line rises: exactly one does)."""
    for lo, hi, v, r in segments:
        i = (v - v_back_v) / (r + r_load_ohm)
        if lo <= i <= hi:
            return i
    raise ValueError("no piece holds the load's current (pieces not contiguous?)")


def segment_at(segments: tuple[Segment, ...], i_a: float) -> int:
    """Index of the piece of ``segments`` whose range holds the current ``i_a`` (A); on a
    boundary, the piece that holds zero current (the diode off: it turns on past it)."""
    hits = [k for k, (lo, hi, _, _) in enumerate(segments) if lo <= i_a <= hi]
    if not hits:
        raise ValueError(f"current {i_a!r} A outside the bridge's pieces")
    for k in hits:
        if segments[k][0] <= 0.0 <= segments[k][1]:
            return k
    return hits[0]


# ---------------------------------------------------------------------- hybrid declaration
from ..hybrid import Part, Port  # noqa: E402  (the declaration follows the physics)


class OverrideBridge(Part):
    """The override gates and the bridge: the MCU's commands, forced by Q and Q̄ when the
    override is connected, reach the bridge :func:`propagation_delay_s` later.

    Parameters
    ----------
    name : str
    p : HBridgeParams
    motor_v : float
        Bridge supply (V).

    Ports: ``cmd1``, ``cmd2`` (level in: the MCU's commands); ``q``, ``qbar`` (level in: the
    reflex); ``temp`` (continuous in: the bead, reported with ``reflex.fired``, the pain
    label); ``drive`` (value out: ``(state, v_src, r_series, v_clamp, segments)``, the bridge
    state, its Thevenin source (:func:`drive_source`: the affine law), the diode clamp
    voltage when coasting, and the source as affine pieces of the current,
    :func:`drive_segments`, which the motor follows (the brake's diode, the L298's floor);
    ``None`` in coast).
    """

    signals = (("cmd1", "1"), ("cmd2", "1"), ("in1", "1"), ("in2", "1"))
    emits = ("override.on", "override.off", "bridge.state", "reflex.fired")

    def __init__(self, name: str, p: HBridgeParams, motor_v: float) -> None:
        super().__init__(name)
        self.p = p
        self.motor_v = motor_v
        self._t_prop = propagation_delay_s(p)
        self.ports = (Port("cmd1", "level", "in", on_change=self._mux),
                      Port("cmd2", "level", "in", on_change=self._mux),
                      Port("q", "level", "in", on_change=self._q),
                      Port("qbar", "level", "in", on_change=self._mux),
                      Port("temp", "continuous", "in", unit="degC"),
                      Port("drive", "value", "out"))
        self.io.update(cmd1=True, cmd2=True, q=False, qbar=True)
        self._drives: dict[str, tuple] = {}  # one per bridge state (fixed parameters)
        self.in1, self.in2 = override_mux(True, True, False, True, p)
        self.bridge: BridgeState = bridge_state(self.in1, self.in2)
        self.io["drive"] = self.drive_of(self.bridge)
        self.override_active = False
        self.reflex_emitted = False

    def drive_of(self, state: BridgeState) -> tuple:
        """What the bridge presents to the motor in ``state``."""
        d = self._drives.get(state)
        if d is None:
            d = self._drives[state] = self._drive_of(state)
        return d

    def _drive_of(self, state: BridgeState) -> tuple:
        v_clamp = self.motor_v + 2.0 * self.p.v_diode_v
        if state == "coast":
            return (state, None, None, v_clamp, None)
        v_src, r_series = drive_source(state, self.motor_v, self.p)
        return (state, v_src, r_series, v_clamp, drive_segments(state, self.motor_v, self.p))

    def _q(self, s, q: bool) -> None:
        if self.p.override_enabled and q != self.override_active:
            self.override_active = q
            s.emit("override.on" if q else "override.off")
            if q:
                self.reflex_emitted = False
        self._mux(s)

    def _mux(self, s, _level: bool | None = None) -> None:
        io = self.io
        in1, in2 = override_mux(io["cmd1"], io["cmd2"], io["q"], io["qbar"], self.p)
        if (in1, in2) != (self.in1, self.in2):
            self.in1, self.in2 = in1, in2
            state = bridge_state(in1, in2)
            # Whose state it is: the MCU's own commands, or Q / Q-bar overriding them (a
            # brain holding 00 is driven forward by Q alone, before Q-bar falls).
            by = "mcu" if in1 == io["cmd1"] and in2 == io["cmd2"] else "reflex"
            s.schedule(self._t_prop, lambda sc: self._apply(sc, state, by))
        if self.override_active and not io["qbar"] and not self.reflex_emitted:
            # Q and Q-bar now force forward whatever the MCU commands, also when the brain's
            # PWM already had the bridge forward (no bridge change marks it then).
            self.reflex_emitted = True
            s.schedule(self._t_prop, self._override_applied)

    def _apply(self, s, state: BridgeState, by: str) -> None:
        if state == self.bridge:
            return
        self.bridge = state
        s.emit("bridge.state", state=state, by=by)
        s.set("drive", self.drive_of(state))

    def _override_applied(self, s) -> None:
        """The full-supply override reaches the bridge (the reflex acts: the pain label)."""
        s.emit("reflex.fired", temp_bead_c=float(s.value("temp")[0]))

    def levels(self):
        """Commands and bridge inputs."""
        io = self.io
        return (float(io["cmd1"]), float(io["cmd2"]), float(self.in1), float(self.in2))

    def record(self, value, levels):
        """Commands and bridge inputs."""
        return dict(zip(("cmd1", "cmd2", "in1", "in2"), levels, strict=True))


__all__ += ["OverrideBridge"]
