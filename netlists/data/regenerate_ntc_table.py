"""Regenerate ntcle100e3103_rt.csv from the Vishay NTCLE100E3 datasheet's curve equation.

Vishay publishes the R-T characteristic of each NTCLE100E3 material as the extended
Steinhart-Hart equation 1/T = A1 + B1 ln(R/R25) + C1 ln²(R/R25) + D1 ln³(R/R25) with one
coefficient set per B25/85 value; the datasheet's R-T tables are printed from it. For the
B25/85 = 3977 K material of the 10 kΩ NTCLE100E3103 (Vishay document 29049): A1 = 3.354016e-3,
B1 = 2.569850e-4, C1 = 2.620131e-6, D1 = 6.383091e-8 (1/K). Run: python regenerate_ntc_table.py
"""

from __future__ import annotations

import math
from pathlib import Path

A1, B1, C1, D1 = 3.354016e-3, 2.569850e-4, 2.620131e-6, 6.383091e-8
R25 = 10_000.0


def resistance_ohm(temp_c: float) -> float:
    """Invert the cubic in x = ln(R/R25) by Newton's method (monotonic, converges fast)."""
    inv_t = 1.0 / (temp_c + 273.15)
    x = 0.0
    for _ in range(60):
        f = A1 + x * (B1 + x * (C1 + x * D1)) - inv_t
        x -= f / (B1 + x * (2 * C1 + 3 * x * D1))
    return R25 * math.exp(x)


def main() -> None:
    lines = ["# Vishay NTCLE100E3103 (10 kOhm, B25/85 = 3977 K): zero-power resistance vs",
             "# temperature, from the datasheet's extended Steinhart-Hart curve (document",
             "# 29049, material 3977 K; see regenerate_ntc_table.py). The R25 and B25/85",
             "# tolerances are not included: this is the nominal curve.",
             "temp_c,r_ohm"]
    for t in range(0, 101, 5):
        lines.append(f"{t},{resistance_ohm(float(t)):.1f}")
    Path(__file__).with_name("ntcle100e3103_rt.csv").write_text("\n".join(lines) + "\n",
                                                               encoding="utf-8")


if __name__ == "__main__":
    main()
