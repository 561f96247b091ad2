"""Fit the two free figures of lm393_bjt.sub to the LM393 datasheet's response times.

Targets (TI SLCS005 / onsemi LM393/D, V_CC = 5 V, 5.1 kOhm pull-up to 5 V, 25 °C): 1.3 us for
a 100 mV input step with 5 mV overdrive, and 0.3 us "for larger overdrive signals" (taken at a
1 V overdrive, 100 mV predrive). Free: the bias reference resistor ``rref`` (all stage
currents) and the gain stage's Miller capacitance ``ccomp``. The 20 and 100 mV overdrives are
then predictions of the transistor-level circuit. The lateral PNP transit time is fixed at
10 ns (f_T ~ 16 MHz). Response time is read at the output's 50 % point (2.5 V), after the
input step. Runs real ngspice. Run: python netlists/device/fit_lm393.py
"""

from __future__ import annotations

import math
from pathlib import Path

from scipy.optimize import least_squares

from reflexsim.spice import run_cli
from reflexsim.spice.metrics import crossing_time

SUB = (Path(__file__).parent / "lm393_bjt.sub").read_text(encoding="utf-8")
REF_V, T_STEP, PREDRIVE = 2.5, 2e-6, 0.1
TFP = 10e-9


def delay_s(overdrive_v: float, ccomp: float, tfp: float, *, rising: bool = False,
            rref: float = 200e3) -> float:
    """Input step (100 mV predrive) to output 50 %; falling output (inn rising) by default."""
    s = -1.0 if rising else 1.0
    v0, v1 = REF_V - s * PREDRIVE, REF_V + s * overdrive_v
    text = f"""lm393 response
{SUB}
VCC vcc 0 5
VREF inp 0 {REF_V}
VIN inn 0 PWL(0 {v0} {T_STEP} {v0} {T_STEP + 1e-9} {v1})
XC inp inn vcc 0 out LM393BJT params: ccomp={ccomp} tfp={tfp} rref={rref}
RL vcc out 5.1k
CL out 0 15p
.tran 1n 10u 0 2n
.save v(out)
.end
"""
    tr = run_cli(text, "lm393_bjt")
    return crossing_time(tr.t_s, tr["out"], 2.5, rising=rising) - T_STEP - 0.5e-9


def main() -> None:
    tf = TFP

    def resid(x):
        cc, rr = math.exp(x[0]), math.exp(x[1])
        return [delay_s(5e-3, cc, tf, rref=rr) / 1.3e-6 - 1.0,
                delay_s(1.0, cc, tf, rref=rr) / 0.3e-6 - 1.0]

    sol = least_squares(resid, [math.log(20e-12), math.log(50e3)], diff_step=1e-2,
                        bounds=([math.log(1e-13), math.log(5e3)],
                                [math.log(1e-9), math.log(1e6)]))
    cc, rr = math.exp(sol.x[0]), math.exp(sol.x[1])
    print(f"ccomp={cc:.4g} rref={rr:.4g} tfp={tf:.4g}")
    for od in (5e-3, 20e-3, 100e-3, 1.0):
        print(f"{od * 1e3:g} mV: fall {delay_s(od, cc, tf, rref=rr) * 1e6:.3f} us, "
              f"rise {delay_s(od, cc, tf, rising=True, rref=rr) * 1e6:.3f} us")


if __name__ == "__main__":
    main()
