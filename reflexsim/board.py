"""Wiring of the part models into the reflex board: continuous flows, thresholds, modes.

The board's continuous state is split into independent affine flows (the parts only couple
through discrete events): the bead temperature, the comparator output node, the 555 timing
capacitor, the 555 output, the inverter's drain, and the motor ``[i, ω, θ]``. Every coupling
is a :class:`Threshold` on one flow whose crossing changes a discrete state (a comparator
decision, the 555 latch, a logic level, the bridge state, a mechanical mode), which in turn
re-anchors the flows it feeds. :class:`~reflexsim.engine.Simulator` advances time; this
module says what happens.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .blocks import comparator as cmp
from .blocks import fet_inverter as fet
from .blocks import gripper as grp
from .blocks import hbridge as hb
from .blocks import motor as mot
from .blocks import thermal as th
from .blocks import thermistor as ntc
from .blocks import timer555 as t555
from .linear import AffineFlow, flow
from .nonlinear import WindowedFlow
from .params import BoardParams

if TYPE_CHECKING:
    from .engine import Simulator

__all__ = ["Threshold", "ReflexBoard", "FLOWS"]

#: Flow names and their state components.
FLOWS: dict[str, tuple[str, ...]] = {
    "temp": ("temp_bead_c",),
    "vcomp": ("v_comp",),
    "vcap": ("v_cap",),
    "vq": ("v_q",),
    "vqbar": ("v_qbar",),
    "motor": ("i_motor", "omega_motor", "theta_motor"),
}


@dataclass(frozen=True, slots=True)
class Threshold:
    """A level on a linear functional of one flow's state, crossed in one direction.

    Parameters
    ----------
    name : str
        What the crossing means (dispatch key), e.g. ``"comparator.trip"``.
    flow : str
        Flow name (see :data:`FLOWS`).
    c : tuple of float
        Coefficients of the functional ``c·x``.
    level : float
        Level in the functional's unit.
    direction : {1, -1}
        Upward or downward crossing.
    """

    name: str
    flow: str
    c: tuple[float, ...]
    level: float
    direction: int


def _up(name: str, flw: str, level: float, c: tuple[float, ...] = (1.0,)) -> Threshold:
    return Threshold(name, flw, c, level, 1)


def _down(name: str, flw: str, level: float, c: tuple[float, ...] = (1.0,)) -> Threshold:
    return Threshold(name, flw, c, level, -1)


class ReflexBoard:
    """The reflex board's discrete state and transition rules.

    Parameters
    ----------
    p : BoardParams
        All parameters.
    """

    def __init__(self, p: BoardParams) -> None:
        self.p = p
        s = p.supply
        self.v_logic = s.logic_v
        self.v_trip = cmp.trip_threshold_v(s.logic_v, p.comparator)
        self.v_release = cmp.release_threshold_v(s.logic_v, p.comparator)
        ib = p.comparator.bias_current_a
        self.t_trip_c = float(ntc.divider_temperature_c(self.v_trip, s.logic_v, ib, p.thermistor))
        self.t_release_c = float(ntc.divider_temperature_c(self.v_release, s.logic_v, ib,
                                                           p.thermistor))
        self.trig_level = t555.trigger_level_v(p.timer555)
        self.thresh_level = t555.threshold_level_v(p.timer555)
        self.q_high = t555.output_level_v(True, p.timer555)
        self.gpr = grp.gap_per_rad_m(p.gripper, p.motor)
        self.inertia = grp.shaft_inertia_kg_m2(p.gripper, p.motor)
        self.coulomb = grp.shaft_coulomb_n_m(p.gripper, p.motor)
        self.static = grp.shaft_static_n_m(p.gripper, p.motor)
        w = p.scenario.object_width_m
        self.theta_open = (p.gripper.gap_max_m - w) / self.gpr
        self.theta_closed_empty = (p.gripper.gap_min_m - w) / self.gpr
        self.theta_release = p.scenario.release_clearance_m / self.gpr
        # Discrete state.
        self.contact = p.scenario.contact_s <= 0.0
        self.object_present = True
        self.comp_low = False
        self.comp_pending = None  # token of a scheduled comparator output switch
        self.trig_low = False
        self.thresh_high = False
        self.q_int = False
        self.fet_on = False
        self.q_mux = False
        self.q_sense = False
        self.qbar_mux = True
        self.pins = {"cmd1": True, "cmd2": True, "reset_n": True}
        self.in1, self.in2 = hb.override_mux(True, True, False, True, p.hbridge)
        self.bridge: hb.BridgeState = hb.bridge_state(self.in1, self.in2)
        self.elec: mot.Electrical = "source"
        self.v_src, self.r_series = hb.drive_source(self.bridge, s.motor_v, p.hbridge)
        self.direction = 0
        self.held = "closed"
        self.override_active = False
        self.reflex_emitted = False
        self._drain_cache = None  # (gate epoch, WindowedFlow, its start time)
        self._gate_epoch = 0  # bumped whenever the 555 output's trajectory changes
        self.sim: Simulator | None = None

    # ------------------------------------------------------------------ set-up
    def initial_state(self) -> dict[str, np.ndarray]:
        """Consistent initial state of every flow (cold, holding the object, bridge braking)."""
        amb = self.p.scenario.ambient_c
        return {
            "temp": np.array([amb]),
            "vcomp": np.array([self.v_logic]),
            "vcap": np.array([0.0]),
            "vq": np.array([t555.output_level_v(False, self.p.timer555)]),
            "vqbar": np.array([self.v_logic]),
            "motor": np.zeros(3),
        }

    def bind(self, sim: Simulator) -> None:
        """Attach the simulator and schedule the scenario's own events."""
        self.sim = sim
        sc = self.p.scenario
        if sc.contact_s > 0.0:
            sim.schedule(sc.contact_s, self._contact_start)
        else:
            sim.emit("contact.start", object_temp_c=sc.object_temp_c)
        # A board that is already hot at power-up trips from the start.
        if sc.ambient_c >= self.t_trip_c:
            self._comparator_crossed(0.0, tripping=True)

    # ------------------------------------------------------------------ flows
    def flow_for(self, name: str, x: np.ndarray | None = None) -> AffineFlow | WindowedFlow:
        """The flow of ``name`` in the current discrete state, starting now from ``x``
        (needed only by the inverter's drain, whose turn-on is integrated numerically)."""
        p = self.p
        if name == "temp":
            tau = th.bead_tau_s(self.contact, p.thermal)
            return flow([[-1.0 / tau]], [self.bead_target_c(self.contact) / tau])
        if name == "vcomp":
            a, b = cmp.output_flow(self.comp_low, self.v_logic, p.comparator)
            return flow([[a]], [b])
        if name == "vcap":
            a, b = t555.capacitor_flow(not self.q_int, p.timer555)
            return flow([[a]], [b])
        if name == "vq":
            target = t555.output_level_v(self.q_int, p.timer555)
            tau = t555.output_tau_s(self.q_int, p.timer555)
            return flow([[-1.0 / tau]], [target / tau])
        if name == "vqbar":
            if not self.fet_on:
                a, b = fet.drain_flow(0.0, self.v_logic, p.fet)
                return flow([[a]], [b])
            return self._drain_on_flow(float(x[0]))
        if name == "motor":
            a, b = mot.motor_flow(self.elec, self.v_src, self.r_series, self.direction,
                                  self.inertia, self.coulomb, p.motor)
            return flow(a, b)
        raise KeyError(name)

    def bead_target_c(self, contact: bool) -> float:
        """Temperature (°C) the bead settles at in contact with the object or in air,
        self-heating included."""
        p = self.p
        env = p.scenario.object_temp_c if contact else p.scenario.ambient_c
        p_self = float(ntc.ntc_power_w(env, self.v_logic, p.comparator.bias_current_a,
                                       p.thermistor))
        return float(th.bead_target_c(env, p_self, p.thermal))

    def _drain_on_flow(self, v0: float) -> WindowedFlow:
        """The drain with the FET on: level-1 current under the gate's own closed-form
        trajectory for ten gate time constants, then the affine small-V_DS limit.

        Re-anchoring the drain while the gate's trajectory is unchanged reuses the solution
        (the drain's own thresholds re-anchor it inside the window)."""
        sim, p = self.sim, self.p
        gate = self._gate_epoch
        cached = self._drain_cache
        if cached is not None and cached[0] == gate:
            base, t_base = cached[1], cached[2]
            moved = base.shifted(sim.t_s - t_base)
            if abs(moved.x0 - v0) <= 1e-9 * max(1.0, abs(v0)):
                return moved
        g = sim.anchor_flow("vq")
        a, bb = float(g.a[0, 0]), float(g.b[0])
        target, tau = -bb / a, -1.0 / a
        vg0 = float(sim.value("vq")[0])
        vdd = self.v_logic

        def rhs(t: float, v: float) -> float:
            vgs = target + (vg0 - target) * math.exp(-t / tau)
            return fet.drain_dvdt(float(v), vgs, vdd, p.fet)

        ta, tb = fet.drain_flow(max(target, 0.0), vdd, p.fet)
        wf = WindowedFlow(rhs, v0, 10.0 * tau, flow([[ta]], [tb]))
        self._drain_cache = (gate, wf, sim.t_s)
        return wf

    def thresholds_for(self, name: str) -> list[Threshold]:
        """The thresholds armed on flow ``name`` in the current discrete state."""
        if name == "temp":
            if self.comp_pending is not None:
                # A decision under way is cancelled if the input falls back.
                lvl = self.t_release_c if self.comp_low else self.t_trip_c
                return [_down("comparator.cancel", "temp", lvl) if not self.comp_low
                        else _up("comparator.cancel", "temp", lvl)]
            if self.comp_low:
                return [_down("comparator.release", "temp", self.t_release_c)]
            return [_up("comparator.trip", "temp", self.t_trip_c)]
        if name == "vcomp":
            return [_up("trigger.high", "vcomp", self.trig_level) if self.trig_low
                    else _down("trigger.low", "vcomp", self.trig_level)]
        if name == "vcap":
            return [_down("threshold.low", "vcap", self.thresh_level) if self.thresh_high
                    else _up("threshold.high", "vcap", self.thresh_level)]
        if name == "vq":
            f, hbp, bp = self.p.fet, self.p.hbridge, self.p.brain
            return [
                _down("fet.off", "vq", f.vgs_th_v) if self.fet_on
                else _up("fet.on", "vq", f.vgs_th_v),
                _down("qmux.low", "vq", hbp.v_in_fall_v) if self.q_mux
                else _up("qmux.high", "vq", hbp.v_in_rise_v),
                _down("qsense.low", "vq", bp.input_fall_v) if self.q_sense
                else _up("qsense.high", "vq", bp.input_rise_v),
            ]
        if name == "vqbar":
            hbp = self.p.hbridge
            return [_down("qbarmux.low", "vqbar", hbp.v_in_fall_v) if self.qbar_mux
                    else _up("qbarmux.high", "vqbar", hbp.v_in_rise_v)]
        if name == "motor":
            return self._motor_thresholds()
        raise KeyError(name)

    def _motor_thresholds(self) -> list[Threshold]:
        k = self.p.motor.k_v_s_per_rad
        ts = self.static
        out: list[Threshold] = []
        if self.elec == "clamp":
            out.append(Threshold("motor.current_zero", "motor", (1.0, 0.0, 0.0), 0.0,
                                 -1 if self.v_src < 0 else 1))
        if self.direction == 0:
            if self.held in ("stuck", "closed"):
                out.append(_up("motor.breakaway_pos", "motor", ts, (k, 0.0, 0.0)))
            if self.held in ("stuck", "open"):
                out.append(_down("motor.breakaway_neg", "motor", -ts, (k, 0.0, 0.0)))
            return out
        d = self.direction
        out.append(Threshold("motor.speed_zero", "motor", (0.0, 1.0, 0.0), 0.0, -d))
        if d > 0:
            out.append(_up("motor.stop_open", "motor", self.theta_open, (0.0, 0.0, 1.0)))
            if self.object_present:
                out.append(_up("release.clear", "motor", self.theta_release, (0.0, 0.0, 1.0)))
        else:
            lvl = 0.0 if self.object_present else self.theta_closed_empty
            out.append(_down("motor.stop_closed", "motor", lvl, (0.0, 0.0, 1.0)))
        return out

    # ------------------------------------------------------------------ transitions
    def on_threshold(self, thr: Threshold, t: float) -> None:
        """Apply the consequences of ``thr`` being crossed at ``t`` (s)."""
        sim = self.sim
        name = thr.name
        if name == "comparator.trip":
            self._comparator_crossed(t, tripping=True)
        elif name == "comparator.release":
            self._comparator_crossed(t, tripping=False)
        elif name == "comparator.cancel":
            sim.cancel(self.comp_pending)
            self.comp_pending = None
            sim.reanchor("temp")
        elif name in ("trigger.low", "trigger.high"):
            self.trig_low = name == "trigger.low"
            sim.reanchor("vcomp")
            self._update_latch(cause="trigger")
        elif name in ("threshold.high", "threshold.low"):
            self.thresh_high = name == "threshold.high"
            sim.reanchor("vcap")
            self._update_latch(cause="threshold")
        elif name in ("fet.on", "fet.off"):
            self.fet_on = name == "fet.on"
            sim.reanchor("vq")
            sim.reanchor("vqbar")
        elif name in ("qmux.high", "qmux.low"):
            self.q_mux = name == "qmux.high"
            sim.reanchor("vq")
            enabled = self.p.hbridge.override_enabled
            if enabled and self.q_mux != self.override_active:
                self.override_active = self.q_mux
                sim.emit("override.on" if self.q_mux else "override.off")
                if self.q_mux:
                    self.reflex_emitted = False
            self._update_mux()
        elif name in ("qsense.high", "qsense.low"):
            self.q_sense = name == "qsense.high"
            sim.reanchor("vq")
        elif name in ("qbarmux.high", "qbarmux.low"):
            self.qbar_mux = name == "qbarmux.high"
            sim.reanchor("vqbar")
            self._update_mux()
        elif name.startswith("motor.") or name == "release.clear":
            self._motor_event(name, t)
        else:  # pragma: no cover - every armed threshold has a branch above
            raise KeyError(name)

    def _contact_start(self) -> None:
        self.contact = True
        self.sim.emit("contact.start", object_temp_c=self.p.scenario.object_temp_c)
        self.sim.reanchor("temp")

    def _comparator_crossed(self, t: float, tripping: bool) -> None:
        """The input crossed a threshold: schedule the output after the response delay."""
        sim = self.sim
        p = self.p
        fl = self.flow_for("temp")
        tau = -1.0 / float(fl.a[0, 0])
        target = -float(fl.b[0]) / float(fl.a[0, 0])
        t_star = self.t_trip_c if tripping else self.t_release_c
        slope = float(ntc.divider_slope_v_per_k(t_star, self.v_logic,
                                                p.comparator.bias_current_a, p.thermistor))
        overdrive = slope * (target - t_star) * (1.0 if tripping else -1.0)
        if t == 0.0 and tripping and p.scenario.ambient_c >= self.t_trip_c:
            v0 = float(ntc.divider_voltage_v(p.scenario.ambient_c, self.v_logic,
                                             p.comparator.bias_current_a, p.thermistor))
            delay = cmp.response_delay_s(max(v0 - self.v_trip, 1e-9), 0.0, p.comparator)
        else:
            delay = cmp.response_delay_s(overdrive, tau, p.comparator)
        if not math.isfinite(delay):
            sim.reanchor("temp")
            return
        self.comp_pending = sim.schedule(t + delay, lambda: self._comparator_switch(tripping))
        sim.reanchor("temp")

    def _comparator_switch(self, low: bool) -> None:
        sim = self.sim
        self.comp_pending = None
        self.comp_low = low
        temp = float(sim.value("temp")[0])
        sim.emit("comparator.trip" if low else "comparator.release", temp_bead_c=temp,
                 v_div=float(ntc.divider_voltage_v(temp, self.v_logic,
                                                   self.p.comparator.bias_current_a,
                                                   self.p.thermistor)))
        sim.reanchor("temp")
        sim.reanchor("vcomp")

    def _update_latch(self, cause: str) -> None:
        q = t555.latch(self.q_int, self.trig_low, self.thresh_high, not self.pins["reset_n"])
        if q == self.q_int:
            return
        self.q_int = q
        self._gate_epoch += 1
        sim = self.sim
        if q:
            sim.emit("monostable.fire", cause=cause)
        elif cause in ("threshold", "trigger"):  # a reset already said monostable.reset
            sim.emit("monostable.end", cause=cause)
        sim.reanchor("vcap")
        sim.reanchor("vq")
        if self.fet_on:  # the drain's turn-on follows the gate's trajectory
            sim.reanchor("vqbar")

    def set_pin(self, name: str, level: bool) -> None:
        """An MCU pin changed (``cmd1``, ``cmd2``, ``reset_n``)."""
        if self.pins[name] == level:
            return
        self.pins[name] = level
        if name == "reset_n":
            self.sim.emit("monostable.reset_release" if level else "monostable.reset")
            self._update_latch(cause="reset_release" if level else "reset")
        else:
            self._update_mux()

    def _update_mux(self) -> None:
        in1, in2 = hb.override_mux(self.pins["cmd1"], self.pins["cmd2"], self.q_mux,
                                   self.qbar_mux, self.p.hbridge)
        sim = self.sim
        if (in1, in2) != (self.in1, self.in2):
            self.in1, self.in2 = in1, in2
            state = hb.bridge_state(in1, in2)
            sim.schedule(sim.t_s + self.p.hbridge.t_prop_s, lambda: self._set_bridge(state))
        if self.override_active and not self.qbar_mux and not self.reflex_emitted:
            # Q and Q-bar now force forward whatever the MCU commands, also when the brain's
            # PWM already had the bridge forward (no bridge change marks it then).
            self.reflex_emitted = True
            sim.schedule(sim.t_s + self.p.hbridge.t_prop_s, self._override_applied)

    def _set_bridge(self, state: hb.BridgeState) -> None:
        if state == self.bridge:
            return
        sim = self.sim
        self.bridge = state
        i_now = float(sim.value("motor")[0])
        vs = self.p.supply.motor_v
        if state == "coast":
            if i_now == 0.0:
                self.elec = "open"
            else:
                self.elec = "clamp"
                self.v_src = -math.copysign(vs + 2.0 * self.p.hbridge.v_diode_v, i_now)
                self.r_series = 0.0
        else:
            self.elec = "source"
            self.v_src, self.r_series = hb.drive_source(state, vs, self.p.hbridge)
        sim.emit("bridge.state", state=state)
        sim.reanchor("motor")

    def _override_applied(self) -> None:
        """The full-supply override reaches the bridge (the reflex acts: the pain label)."""
        self.sim.emit("reflex.fired", temp_bead_c=float(self.sim.value("temp")[0]))

    def _motor_event(self, name: str, t: float) -> None:
        sim = self.sim
        x = sim.value("motor").copy()
        k = self.p.motor.k_v_s_per_rad
        ts = self.static
        if name == "motor.current_zero":
            self.elec = "open"
            x[0] = 0.0
        elif name == "release.clear":
            self.object_present = False
            self.contact = False
            sim.emit("release.clear", gap_m=float(self.gap_m(x[2])))
            sim.emit("contact.end")
            sim.reanchor("temp")
        elif name == "motor.speed_zero":
            x[1] = 0.0
            torque = k * x[0]
            if torque > ts and self.direction < 0:
                self.direction = 1
            elif torque < -ts and self.direction > 0:
                self.direction = -1
            else:
                self.direction, self.held = 0, "stuck"
        elif name in ("motor.stop_open", "motor.stop_closed"):
            x[1] = 0.0
            self.direction = 0
            self.held = "open" if name == "motor.stop_open" else "closed"
            sim.emit("motor.stall", stop=self.held, gap_m=float(self.gap_m(x[2])))
        elif name == "motor.breakaway_pos":
            self.direction, self.held = 1, None
        elif name == "motor.breakaway_neg":
            self.direction, self.held = -1, None
        if self.direction == 0:
            # Already pushed past break-away when it came to rest: it moves on at once.
            torque = k * x[0]
            if torque > ts and self.held in ("stuck", "closed"):
                self.direction, self.held = 1, None
            elif torque < -ts and self.held in ("stuck", "open"):
                self.direction, self.held = -1, None
        sim.reanchor("motor", x)

    # ------------------------------------------------------------------ outputs
    def gap_m(self, theta):
        """Finger gap (m) at motor angle ``theta`` (rad)."""
        return self.p.scenario.object_width_m + self.gpr * np.asarray(theta)

    def divider_v(self, temp_c):
        """Divider voltage (V) at bead temperature ``temp_c`` (°C)."""
        return ntc.divider_voltage_v(temp_c, self.v_logic, self.p.comparator.bias_current_a,
                                     self.p.thermistor)

    def motor_terminal_v(self, i, omega):
        """Voltage across the motor (V) in the current electrical mode."""
        if self.elec == "open":
            return self.p.motor.k_v_s_per_rad * np.asarray(omega)
        return self.v_src - self.r_series * np.asarray(i)
