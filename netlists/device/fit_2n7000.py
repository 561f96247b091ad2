"""Fit the level-3 2N7000 card (2n7000_l3.lib) to the onsemi 2N7000 datasheet's typical figures.

Targets (onsemi 2N7000/D, electrical characteristics, typical column):
V_GS(th) = 2.1 V at V_DS = V_GS, I_D = 1 mA; R_DS(on) = 1.2 ohm at V_GS = 10 V, I_D = 0.5 A;
R_DS(on) = 1.8 ohm at V_GS = 4.5 V, I_D = 75 mA; g_FS = 320 mS at V_DS = 10 V, I_D = 200 mA.
Free: VTO, KP, THETA (mobility degradation) and RD (= 2 RS, drift region and contacts).
Runs real ngspice; prints the card. Run: python netlists/device/fit_2n7000.py
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from reflexsim.spice import run_cli

CARD = ("LEVEL=3 VTO={vto:.6g} KP={kp:.6g} THETA={theta:.6g} RD={rd:.6g} RS={rs:.6g} "
        "VMAX=0 ETA=0 KAPPA=0.02 TOX=100n")


def measure(vto: float, kp: float, theta: float, rd: float) -> np.ndarray:
    card = CARD.format(vto=vto, kp=kp, theta=theta, rd=rd, rs=rd / 2)
    text = f"""fit
.model M2N7000 NMOS ({card})
Ith 0 a 1m
M1 a a 0 0 M2N7000
I10 0 b 0.5
VG10 g10 0 10
M2 b g10 0 0 M2N7000
I45 0 c 75m
VG45 g45 0 4.5
M3 c g45 0 0 M2N7000
VDS d 0 10
VGS g 0 3
M4 d g 0 0 M2N7000
.options reltol=1e-6
.dc VGS 2.5 6 0.005
.save v(a) v(b) v(c) i(VDS)
.end
"""
    tr = run_cli(text, "fit_2n7000", sweep=True)
    vth, r10, r45 = tr["a"][0], tr["b"][0] / 0.5, tr["c"][0] / 0.075
    i_d = -tr["i(vds)"]
    gm = np.gradient(i_d, tr.t_s)
    gfs = float(np.interp(0.2, i_d, gm))
    return np.array([vth, r10, r45, gfs])


TARGET = np.array([2.1, 1.2, 1.8, 0.32])


def main() -> None:
    def resid(x):
        return measure(*x) / TARGET - 1.0

    sol = least_squares(resid, [2.0, 0.3, 0.05, 0.5], bounds=([1.0, 0.01, 0.0, 0.0],
                                                                [3.0, 10.0, 2.0, 5.0]),
                        diff_step=1e-3)
    vto, kp, theta, rd = sol.x
    print(".model M2N7000 NMOS (" + CARD.format(vto=vto, kp=kp, theta=theta, rd=rd, rs=rd / 2)
          + ")")
    print("figures (vth, rds10, rds4.5, gfs):", measure(*sol.x), "targets:", TARGET)


if __name__ == "__main__":
    main()
