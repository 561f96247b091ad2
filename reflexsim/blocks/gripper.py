"""Rack-and-pinion parallel gripper: one pinion between two racks, one rack per finger.

Each finger moves ``r_p · θ_out`` for an output-shaft angle ``θ_out = θ / N``, so the gap
between the fingers changes by ``2 r_p θ / N``. The fingers' mass and their slide friction are
reflected to the motor shaft (the friction through the gearbox efficiency). The gap is
limited by end stops; a held object is a stop at its width.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..validation import ParameterError, check_fields, param
from .motor import MotorParams

__all__ = ["GripperParams", "gap_per_rad_m", "shaft_inertia_kg_m2", "shaft_coulomb_n_m",
           "shaft_static_n_m"]


@dataclass(frozen=True, slots=True)
class GripperParams:
    """Finger mechanism."""

    pinion_radius_m: float = param(6e-3, "m", 1e-4, 0.1,
                                   doc="pinion pitch radius (from 0.1 mm, below any pinion)")
    finger_mass_kg: float = param(0.015, "kg", 0.0, 10.0, doc="mass of one finger with its rack")
    slide_friction_n: float = param(3.0, "N", 0.0, 1000.0,
                                    doc="Coulomb friction of one finger's slide and rack")
    gap_min_m: float = param(0.0, "m", 0.0, 1.0, doc="gap at the closed end stop")
    gap_max_m: float = param(0.08, "m", 0.0, 1.0, lo_open=True, doc="gap at the open end stop")

    def __post_init__(self) -> None:
        check_fields(self)
        if self.gap_max_m <= self.gap_min_m:
            raise ParameterError("gap_max_m", self.gap_max_m,
                                 f"must exceed gap_min_m = {self.gap_min_m:g} m")


def gap_per_rad_m(g: GripperParams, m: MotorParams) -> float:
    """Change of the finger gap (m) per radian of the motor shaft."""
    return 2.0 * g.pinion_radius_m / m.gear_ratio


def shaft_inertia_kg_m2(g: GripperParams, m: MotorParams) -> float:
    """Rotor inertia plus the two fingers reflected to the motor shaft (kg·m²)."""
    return m.j_kg_m2 + 2.0 * g.finger_mass_kg * (g.pinion_radius_m / m.gear_ratio) ** 2


def _slides_n_m(g: GripperParams, m: MotorParams) -> float:
    return 2.0 * g.slide_friction_n * g.pinion_radius_m / (m.gear_ratio * m.gear_efficiency)


def shaft_coulomb_n_m(g: GripperParams, m: MotorParams) -> float:
    """Motor Coulomb friction plus the slides' friction reflected to the shaft (N·m)."""
    return m.tau_coulomb_n_m + _slides_n_m(g, m)


def shaft_static_n_m(g: GripperParams, m: MotorParams) -> float:
    """Break-away torque at the shaft (N·m): motor static friction plus the slides' (whose
    static and sliding friction are taken equal)."""
    return m.tau_static_n_m + _slides_n_m(g, m)


# ---------------------------------------------------------------------- hybrid declaration
import math  # noqa: E402  (the declaration follows the physics)

import numpy as np  # noqa: E402

from ..hybrid import Guard, Part, Port, Threshold, affine, down, up  # noqa: E402
from .hbridge import segment_at  # noqa: E402
from .motor import motor_flow  # noqa: E402

#: Flows a gripper drive keeps, one per mode it met (modes recur: forward and brake under a
#: PWM, either direction of motion); more than this many distinct ones start afresh.
MAX_MODE_FLOWS = 64


class ObjectContact(Part):
    """The held object against the finger: contact from ``contact_s``, until released.

    Parameters
    ----------
    name : str
    contact_s : float
        Contact start (s; at or before 0: from the start; ``math.inf``: no object, the
        finger is in air throughout).
    object_temp_c : float
        Object temperature (°C), reported with ``contact.start``.

    Ports: ``contact`` (level out); ``released`` (level in: the fingers cleared it).
    """

    def __init__(self, name: str, contact_s: float, object_temp_c: float) -> None:
        super().__init__(name)
        self.contact_s = contact_s
        self.object_temp_c = object_temp_c
        self.emits = ("contact.start", "contact.end")
        self.ports = (Port("contact", "level", "out"),
                      Port("released", "level", "in", on_change=self._released))
        self.io.update(contact=contact_s <= 0.0, released=False)

    def start(self, s) -> None:
        """Schedule the contact (or report it at once)."""
        if self.contact_s == math.inf:
            return  # no object: nothing to touch
        if self.contact_s > 0.0:
            s.schedule(self.contact_s, self._touch)
        else:
            s.emit("contact.start", object_temp_c=self.object_temp_c)

    def _touch(self, s) -> None:
        s.emit("contact.start", object_temp_c=self.object_temp_c)
        s.set("contact", True)

    def _released(self, s, released: bool) -> None:
        if released:
            s.emit("contact.end")
            s.set("contact", False)


class GripperDrive(Part):
    """The gear motor driving the fingers: ``[i, ω, θ]`` per electrical mode (source, diode
    clamp, open; a source given in affine pieces of the current, as the bridge's brake with
    its diode, switches piece at guards on the current) and mechanical mode (moving either
    way, stuck by static friction, against a stop), with the release of the object.

    Parameters
    ----------
    name : str
    p_motor : MotorParams
    p_gripper : GripperParams
    object_width_m, release_clearance_m : float
        The object's width and the extra gap that counts as released (m).

    Ports: ``drive`` (value in: what the bridge presents, see
    :class:`~reflexsim.blocks.hbridge.OverrideBridge`); ``released`` (level out); ``motor``
    (state); ``gap_m`` (continuous out: the finger gap, m, a map of θ).
    """

    states = {"motor": ("i_motor", "omega_motor", "theta_motor")}
    signals = (("v_motor", "V"), ("i_motor", "A"), ("omega_out", "rad/s"), ("gap_m", "m"))

    def __init__(self, name: str, p_motor: MotorParams, p_gripper: GripperParams,
                 object_width_m: float, release_clearance_m: float) -> None:
        super().__init__(name)
        self.p = p_motor
        self.emits = ("release.clear", "motor.stall")
        self.ports = (Port("drive", "value", "in", on_change=self._drive),
                      Port("released", "level", "out"),
                      Port("gap_m", "continuous", "out", unit="m"))
        self.io["released"] = False
        self.gpr = gap_per_rad_m(p_gripper, p_motor)
        self.inertia = shaft_inertia_kg_m2(p_gripper, p_motor)
        self.coulomb = shaft_coulomb_n_m(p_gripper, p_motor)
        self.static = shaft_static_n_m(p_gripper, p_motor)
        self.width = object_width_m
        self.theta_open = (p_gripper.gap_max_m - object_width_m) / self.gpr
        self.theta_closed_empty = (p_gripper.gap_min_m - object_width_m) / self.gpr
        self.theta_release = release_clearance_m / self.gpr
        self.maps = {"gap_m": ("motor", lambda x: self.gap_m(x[..., 2]))}
        self.object_present = True
        self.direction = 0
        self.held: str | None = "closed"
        self.elec = "source"
        self.v_src = self.r_series = math.nan
        #: The source's affine pieces in the current and the one in force (a source that is
        #: one piece has no bounds; a brake whose diode can conduct has three).
        self.segments: tuple = ((-math.inf, math.inf, math.nan, math.nan),)
        self.segment = 0
        self._guards: dict[tuple, tuple[Guard, ...]] = {}
        self._flows: dict[tuple, object] = {}  # modes recur (PWM): one flow each

    def gap_m(self, theta):
        """Finger gap (m) at motor angle ``theta`` (rad)."""
        return self.width + self.gpr * np.asarray(theta)

    def initial_state(self):
        """At rest on the object, in the mode of the bridge's initial drive."""
        segments = self.io["drive"][4]
        self._enter(segments, segment_at(segments, 0.0))
        return {"motor": np.zeros(3)}

    def _enter(self, segments: tuple, k: int) -> None:
        """Source mode on piece ``k`` of ``segments``."""
        self.elec = "source"
        self.segments, self.segment = segments, k
        _, _, self.v_src, self.r_series = segments[k]

    def flow(self, state, s, x):
        """The affine flow of the mode."""
        key = (self.elec, self.v_src, self.r_series, self.direction)
        f = self._flows.get(key)
        if f is None:
            if len(self._flows) >= MAX_MODE_FLOWS:
                self._flows.clear()
            a, b = motor_flow(self.elec, self.v_src, self.r_series, self.direction,
                              self.inertia, self.coulomb, self.p)
            f = self._flows[key] = affine(a, b)
        return f

    def guards(self, on):
        """Current zero (clamp), the source's piece bounds, speed zero, stops, release,
        break-away, by mode."""
        lo, hi = self._bounds()
        key = (self.elec == "clamp" and (self.v_src < 0), self.elec == "clamp",
               self.direction, self.held, self.object_present, lo, hi)
        g = self._guards.get(key)
        if g is None:
            g = self._guards[key] = self._make_guards()
        return g

    def _bounds(self) -> tuple[float, float]:
        """Current range (A) of the source's piece in force (unbounded off the source)."""
        if self.elec != "source":
            return -math.inf, math.inf
        lo, hi, _, _ = self.segments[self.segment]
        return lo, hi

    def _make_guards(self) -> tuple[Guard, ...]:
        k = self.p.k_v_s_per_rad
        ts = self.static
        out: list[Guard] = []
        if self.elec == "clamp":
            out.append(Guard(Threshold("motor.current_zero", "motor", (1.0, 0.0, 0.0), 0.0,
                                       -1 if self.v_src < 0 else 1), self._current_zero))
        lo, hi = self._bounds()
        if hi < math.inf:
            out.append(up("motor.source_piece_up", "motor", hi, self._piece_up,
                          (1.0, 0.0, 0.0)))
        if lo > -math.inf:
            out.append(down("motor.source_piece_down", "motor", lo, self._piece_down,
                            (1.0, 0.0, 0.0)))
        if self.direction == 0:
            if self.held in ("stuck", "closed"):
                out.append(up("motor.breakaway_pos", "motor", ts, self._breakaway_pos,
                              (k, 0.0, 0.0)))
            if self.held in ("stuck", "open"):
                out.append(down("motor.breakaway_neg", "motor", -ts, self._breakaway_neg,
                                (k, 0.0, 0.0)))
            return tuple(out)
        d = self.direction
        out.append(Guard(Threshold("motor.speed_zero", "motor", (0.0, 1.0, 0.0), 0.0, -d),
                         self._speed_zero))
        if d > 0:
            out.append(up("motor.stop_open", "motor", self.theta_open, self._stop_open,
                          (0.0, 0.0, 1.0)))
            if self.object_present:
                out.append(up("release.clear", "motor", self.theta_release, self._release,
                              (0.0, 0.0, 1.0)))
        else:
            lvl = 0.0 if self.object_present else self.theta_closed_empty
            out.append(down("motor.stop_closed", "motor", lvl, self._stop_closed,
                            (0.0, 0.0, 1.0)))
        return tuple(out)

    # ------------------------------------------------------------------ transitions
    def _drive(self, s, drive: tuple) -> None:
        state, v_src, r_series, v_clamp, segments = drive
        i_now = float(s.value("motor")[0])
        if state == "coast":
            if i_now == 0.0:
                self.elec = "open"
            else:
                self.elec = "clamp"
                self.v_src = -math.copysign(v_clamp, i_now)
                self.r_series = 0.0
        else:
            self._enter(segments, segment_at(segments, i_now))
        s.reanchor("motor")

    def _piece_up(self, s) -> None:
        """The current passes the top of its piece (a brake diode turns on, or off)."""
        self._enter(self.segments, self.segment + 1)
        s.reanchor("motor")

    def _piece_down(self, s) -> None:
        """The current passes the bottom of its piece."""
        self._enter(self.segments, self.segment - 1)
        s.reanchor("motor")

    def _current_zero(self, s) -> None:
        x = s.value("motor").copy()
        self.elec = "open"
        x[0] = 0.0
        self._settle(s, x)

    def _release(self, s) -> None:
        x = s.value("motor").copy()
        self.object_present = False
        s.emit("release.clear", gap_m=float(self.gap_m(x[2])))
        s.set("released", True)
        self._settle(s, x)

    def _speed_zero(self, s) -> None:
        x = s.value("motor").copy()
        x[1] = 0.0
        torque = self.p.k_v_s_per_rad * x[0]
        if torque > self.static and self.direction < 0:
            self.direction = 1
        elif torque < -self.static and self.direction > 0:
            self.direction = -1
        else:
            self.direction, self.held = 0, "stuck"
        self._settle(s, x)

    def _stop_open(self, s) -> None:
        self._stop(s, "open")

    def _stop_closed(self, s) -> None:
        self._stop(s, "closed")

    def _stop(self, s, where: str) -> None:
        x = s.value("motor").copy()
        x[1] = 0.0
        self.direction = 0
        self.held = where
        s.emit("motor.stall", stop=where, gap_m=float(self.gap_m(x[2])))
        self._settle(s, x)

    def _breakaway_pos(self, s) -> None:
        self.direction, self.held = 1, None
        self._settle(s, s.value("motor").copy())

    def _breakaway_neg(self, s) -> None:
        self.direction, self.held = -1, None
        self._settle(s, s.value("motor").copy())

    def _settle(self, s, x: np.ndarray) -> None:
        if self.direction == 0:
            # Already pushed past break-away when it came to rest: it moves on at once.
            torque = self.p.k_v_s_per_rad * x[0]
            if torque > self.static and self.held in ("stuck", "closed"):
                self.direction, self.held = 1, None
            elif torque < -self.static and self.held in ("stuck", "open"):
                self.direction, self.held = -1, None
        s.reanchor("motor", x)

    def levels(self):
        """Electrical mode and source."""
        return (self.elec, self.v_src, self.r_series)

    def record(self, value, levels):
        """Terminal voltage, current, output speed, gap."""
        x = value("motor")
        i_m, om = x[:, 0], x[:, 1]
        elec, v_src, r_ser = levels
        v_motor = np.where(elec == "open", self.p.k_v_s_per_rad * om, v_src - r_ser * i_m)
        return {"v_motor": v_motor, "i_motor": i_m, "omega_out": om / self.p.gear_ratio,
                "gap_m": self.gap_m(x[:, 2])}


__all__ += ["ObjectContact", "GripperDrive", "MAX_MODE_FLOWS"]
