"""Speed of the emulated Nano (``reflexsim serve``): simulated seconds per wall second.

The emulator is paced to the wall clock; where this ratio is below 1 it cannot keep up, and
device-clock latencies measured against it over the serial link (host-brain path) shrink by
that factor. Measured in process (no pty), in ``SLICE_S`` slices as the server runs.
"""

from __future__ import annotations

import time

from reflexsim.device import frame
from reflexsim.mcu.build import build_firmware
from reflexsim.mcu.serve import SLICE_S, EmulatedNano, Scenario
from reflexsim.params import BoardParams


def _advance(n: EmulatedNano, dt_s: float) -> float:
    t_end = n.t_s + dt_s
    w0 = time.perf_counter()
    while n.t_s < t_end:
        n.advance(min(n.t_s + SLICE_S, t_end))
        n.take_output()
    return dt_s / (time.perf_counter() - w0)


def run(quick: bool) -> dict:
    b = BoardParams()
    elf = build_firmware(b).elf
    n = EmulatedNano(b, elf, Scenario(b.scenario.object_temp_c, b.scenario.ambient_c, 0.05))
    idle = _advance(n, 0.3 if quick else 1.0)
    n.feed(frame("GRIP"))
    trial = _advance(n, 1.0)  # contact, heating, reflex, brain open at PWM, reset
    return {"realtime_factor_idle": round(idle, 3), "realtime_factor_trial": round(trial, 3)}
