"""The fair reference of the co-simulation's speed: the same ELF run free, with the stimulus
a co-simulation fed it replayed from C (``benchmarks/bench_cosim.py``, ``tests/mcu``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Protocol

from .simavr import Mcu, PinChange

__all__ = ["recorded_stimulus", "replay_free_running", "RecordedRun"]


class RecordedRun(Protocol):
    """What a replay reads of a co-simulation's controller
    (:class:`~reflexsim.mcu.cosim.FirmwareBrain`)."""

    pin_log: Sequence[PinChange]
    adc_log: Sequence[tuple[int, int]]
    pin_map: Mapping[str, str]
    q_pin: str
    release_pin: str


def recorded_stimulus(brain: RecordedRun) -> tuple[list[tuple[int, int]],
                                                     list[tuple[int, str, int]]]:
    """What the board fed the MCU during a co-simulation: the ADC millivolts in sample order
    and the host-driven pin changes ``(cycle, pin, level)``, for :meth:`Mcu.replay`."""
    pins = [(c.cycle, c.pin, c.level) for c in brain.pin_log if c.external]
    return list(brain.adc_log), pins


def replay_free_running(elf: str | Path, brain: RecordedRun, t_end_s: float,
                        vcc_v: float = 5.0) -> Mcu:
    """Run ``elf`` free (no host calls while running) with the stimulus ``brain`` saw, fed
    from C: the reference for the co-simulation's speed. Returns the MCU, whose pin changes
    and UART output match the co-simulation's when the replay is faithful."""
    m = Mcu(elf, vcc_v=vcc_v)
    m.watch(brain.pin_map, stop=False)
    m.watch([brain.q_pin, brain.release_pin], stop=False)
    m.replay(*recorded_stimulus(brain))
    m.run_until(t_end_s)
    return m

