"""2N7000 NOT gate: the 555 output on the gate, a pull-up resistor on the drain, Q̄ at the drain.

The FET is a switch that closes when V_GS rises above V_GS(th) (onsemi 2N7000: 0.8 min,
2.1 typ, 3.0 V max). Its on-resistance scales like a level-1 MOSFET in the linear region,
``R(V_GS) = R_ref (V_ref - V_th) / (V_GS - V_th)``, from 1.2 Ω typical at 10 V. The drain
node is a pull-up against the switch, loaded by a capacitance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..validation import check_fields, param

__all__ = ["FetInverterParams", "rds_on_ohm", "drain_flow"]


@dataclass(frozen=True, slots=True)
class FetInverterParams:
    """2N7000 inverter with drain pull-up."""

    vgs_th_v: float = param(2.1, "V", 0.8, 3.0, doc="gate threshold (2N7000: 0.8/2.1/3.0 V)")
    rds_on_ref_ohm: float = param(1.2, "ohm", 0.01, 100.0,
                                  doc="on-resistance at rds_on_ref_vgs_v "
                                      "(2N7000: 1.2 Ω typ at 10 V)")
    rds_on_ref_vgs_v: float = param(10.0, "V", 3.0, 20.0, doc="gate voltage of rds_on_ref_ohm")
    pullup_ohm: float = param(10e3, "ohm", 10.0, 10e6, doc="drain pull-up to the logic supply")
    load_c_f: float = param(100e-12, "F", 0.0, 1e-6, lo_open=True,
                            doc="drain node capacitance (C_oss ~ 25 pF + wiring + bridge input)")

    def __post_init__(self) -> None:
        check_fields(self)


def rds_on_ohm(vgs_v: float, p: FetInverterParams) -> float:
    """On-resistance (Ω) at gate voltage ``vgs_v``; ``inf`` at or below threshold."""
    if vgs_v <= p.vgs_th_v:
        return math.inf
    return p.rds_on_ref_ohm * (p.rds_on_ref_vgs_v - p.vgs_th_v) / (vgs_v - p.vgs_th_v)


def drain_flow(vgs_v: float, supply_v: float, p: FetInverterParams) -> tuple[float, float]:
    """Drain node dynamics ``dv/dt = a v + b`` (1/s, V/s) with the gate at ``vgs_v``."""
    g = 1.0 / p.pullup_ohm + 1.0 / rds_on_ohm(vgs_v, p)
    return -g / p.load_c_f, supply_v / (p.pullup_ohm * p.load_c_f)
