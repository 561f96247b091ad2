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
- ``"l298"``: bipolar L298-style, a saturation drop ``v_sat_v + r_sat_ohm · |i|`` (datasheet
  total drop 1.8–3.2 V at 1 A; defaults 1.2 V + 1.0 Ω ⇒ 2.2 V at 1 A); supply up to 46 V.
  The constant part of the drop opposes the driven direction (the current flows that way
  whenever the bridge drives).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ..validation import check_fields, choice, flag, param

__all__ = ["HBridgeParams", "BridgeState", "override_mux", "bridge_state", "drive_source",
           "SUPPLY_RANGE_V"]

BridgeState = Literal["forward", "reverse", "coast", "brake"]
DriverStyle = Literal["mosfet", "l298"]

#: Supply range (V) per driver style: DRV8871 6.5–45 V, L298 V_s up to 46 V (V_s ≥ V_IH + 2.5).
SUPPLY_RANGE_V: dict[str, tuple[float, float]] = {"mosfet": (6.5, 45.0), "l298": (4.5, 46.0)}


@dataclass(frozen=True, slots=True)
class HBridgeParams:
    """Override gates and H-bridge driver."""

    style: DriverStyle = choice("mosfet", ("mosfet", "l298"), doc="driver style")
    override_enabled: bool = flag(True, doc="reflex Q/Q̄ connected to the override gates")
    r_on_ohm: float = param(0.565, "ohm", 0.0, 100.0,
                            doc="MOSFET bridge HS+LS on-resistance (DRV8871: 565 mΩ typ)")
    v_sat_v: float = param(1.2, "V", 0.0, 5.0, doc="L298 constant part of the total drop")
    r_sat_ohm: float = param(1.0, "ohm", 0.0, 100.0, doc="L298 current-dependent part of the drop")
    v_diode_v: float = param(0.8, "V", 0.0, 2.0, doc="free-wheel diode forward drop (coast)")
    v_in_rise_v: float = param(1.25, "V", 0.0, 5.0,
                               doc="input switching level, rising (DRV8871: V_IH ≤ 1.5 V)")
    v_in_fall_v: float = param(0.75, "V", 0.0, 5.0,
                               doc="input switching level, falling (DRV8871: V_IL ≥ 0.5 V)")
    t_prop_s: float = param(1e-6, "s", 0.0, 1e-3,
                            doc="input-to-output propagation delay (DRV8871-class, ~1 µs)")

    def __post_init__(self) -> None:
        check_fields(self)
        if self.v_in_fall_v > self.v_in_rise_v:
            from ..validation import ParameterError

            raise ParameterError("v_in_fall_v", self.v_in_fall_v,
                                 f"must not exceed v_in_rise_v = {self.v_in_rise_v:g} V")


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
    """Thevenin source ``(V, R)`` (V, Ω) the bridge presents to the motor while it drives.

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
