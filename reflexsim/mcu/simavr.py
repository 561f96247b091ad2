"""A deterministic ATmega328P running real firmware in libsimavr 1.6 (through :mod:`.shim`).

:class:`Mcu` runs the core to a cycle or until the next watched pin change, ADC conversion
start, ADC sample-and-hold instant or UART byte; records pin changes with cycle stamps
(buffered in C, drained in batches); raises ADC inputs at the sampling instant; moves UART
bytes both ways (host bytes enter the 64-byte input FIFO only while simavr signals XON);
can replay a recorded stimulus from C (:meth:`Mcu.replay`); and never waits for the wall
clock.

simavr 1.6 quirks, each corrected or accepted here and pinned by a test in ``tests/mcu``:

- **Vref**: the ADC falls back to 3.3 V when ``avr->vcc/avcc/aref`` are 0 — :class:`Mcu` sets
  all three in millivolts (5 V default).
- **ADC scale**: simavr converts ``code = mV · 1023 / Vref`` where the ATmega328P gives
  ``⌊V · 1024 / Vref⌋`` — :meth:`Mcu.set_adc` raises the millivolt value that makes simavr
  return the datasheet's code (:func:`simavr_millivolts`).
- **Sampling instant**: the result is computed from the last millivolts raised when the
  firmware reads ADCL; :attr:`Mcu.adc_sample_delay_cycles` (1.5 ADC clocks after the start,
  the datasheet's sample-and-hold) tells a host when to raise the value. Conversions take
  13 ADC clocks (25 for the first): 104 µs at 125 kHz; simavr has no prescaler sync delay.
- **UART timing** (accepted): a byte costs 11 bit-times (simavr counts a parity bit in 8N1),
  93.5 µs at Arduino's 115200 setting (UBRR 16, U2X: 117647 Bd) instead of 85 µs; the
  output callback fires when the firmware writes UDR (frame start).
- **PORT writes on a PWM pin** (corrected): simavr raises every output pin of a port with
  its PORT bit whenever PORT is written, so a ``digitalWrite`` on D7 set D6 (Timer0's OC0A,
  mid-PWM) to its PORT bit until the timer's next edge. On the chip the connected compare
  output overrides PORT (datasheet 15.5.3); the shim undoes such a raise at once
  (:attr:`Mcu.timer_pin_writes_undone` counts them).
- **Sleep**: the default sleep callback and the UART's poll-sleep call ``usleep``; both are
  disabled.
- **Level-triggered INT0/INT1** (corrected): while ``ISC`` = 00 (the reset value, before a
  sketch calls ``attachInterrupt``), a host driving D2/D3 low starts a cycle timer that
  re-reads the pin *every cycle* until it goes high, interrupt enabled or not, which more
  than doubled the cost of simulating the firmware. :class:`Mcu` turns simavr's
  ``strict_lvl_trig`` off (``strict_level_int=False``): a low level then requests INT0 once,
  like a falling edge; pass ``True`` for firmware that relies on a held low level.
- **PWM**: Timer0 fast PWM toggles OC0A/OC0B (D6/D5); Timer1/Timer2 phase-correct PWM pins do
  not move in 1.6, which is why the sketch puts its PWM on D6.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .shim import (
    STOP_ADC,
    STOP_DONE,
    STOP_FULL,
    STOP_PIN,
    STOP_SAMPLE,
    STOP_UART,
    ShimError,
    load_shim,
)

__all__ = [
    "Mcu",
    "FirmwareHalted",
    "FirmwareCrashed",
    "PinChange",
    "AdcStart",
    "UartByte",
    "Sample",
    "StopReason",
    "pin_id",
    "simavr_millivolts",
    "datasheet_code",
    "ADC_CLOCK_DIV",
    "ADMUX_ADDR",
    "ADC_STEPS",
    "ADC_FULL_CODE",
]

_PORTS = "BCD"
ADMUX_ADDR = 0x7C       # ATmega328P ADMUX (REFS1:0 in bits 7:6)
ADC_CLOCK_DIV = 128     # Arduino's init(): ADPS = 111, 16 MHz / 128 = 125 kHz
INTERNAL_VREF_MV = 1100  # simavr's ADC_VREF_V110 for REFS = 11
_BUF = 4096
ADC_STEPS = 1024        # ATmega328P: code = ⌊V_in · 1024 / V_ref⌋
ADC_FULL_CODE = 1023    # the top code, and simavr's scale (⌊mV · 1023 / V_ref⌋)
_ADC_MUX_SINGLE = 2  # avr_adc.h: NONE, NOISE, SINGLE, ...
_CPU_DONE = 6  # sim_avr.h: cpu_Limbo, Stopped, Running, Sleeping, Step, StepDone, Done, Crashed
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


# The records drained from the shim are named tuples: a run builds thousands of them, at
# half a frozen dataclass's cost each (250 against 525 ns here).
class PinChange(NamedTuple):
    """A pin level change at ``cycle``; ``external`` if the host drove it; ``driven`` False
    if the firmware made the pin an input (DDR bit clear: ``pinMode(INPUT)``), whose
    ``level`` is then its pull-up (1: ``INPUT_PULLUP``, PORT bit set) or none (0,
    high-impedance)."""

    cycle: int
    pin: str
    level: int
    external: bool
    driven: bool = True


class AdcStart(NamedTuple):
    """An ADC conversion started at ``cycle`` on single-ended ``channel``; its sample-and-hold
    is ``delay`` cycles later (1.5 ADC clocks of the prescaler the firmware set)."""

    cycle: int
    channel: int
    delay: int = 3 * 128 // 2


class UartByte(NamedTuple):
    """A byte the firmware wrote to UDR0 at ``cycle``."""

    cycle: int
    value: int


class Sample(NamedTuple):
    """An ADC sample-and-hold instant in serve mode (:meth:`Mcu.serve_samples`): at
    ``cycle`` on ``channel``; ``served`` if the shim raised ``mv`` (simavr's scale) from the
    schedule, else the host must raise the value before the firmware reads it."""

    cycle: int
    channel: int
    mv: int
    served: bool


@dataclass(frozen=True, slots=True)
class StopReason:
    """Why :meth:`Mcu.run` returned (several may be true; none = reached the cycle)."""

    pin: bool
    adc: bool
    uart: bool
    buffer_full: bool
    done: bool
    sample: bool = False

    @classmethod
    def from_mask(cls, m: int) -> StopReason:
        return cls(bool(m & STOP_PIN), bool(m & STOP_ADC), bool(m & STOP_UART),
                   bool(m & STOP_FULL), bool(m & STOP_DONE), bool(m & STOP_SAMPLE))


def pin_id(name: str) -> tuple[int, int]:
    """``(port index into "BCD", bit)`` of an Arduino Nano pin: ``"D0"``–``"D13"``,
    ``"A0"``–``"A5"`` or a port bit like ``"PD5"``."""
    n = name.upper()
    if n.startswith("P") and len(n) == 3 and n[1] in _PORTS and n[2] in "01234567":
        return _PORTS.index(n[1]), int(n[2])
    if n[:1] in "DA" and n[1:].isdigit():
        k = int(n[1:])
        if n[0] == "D" and 0 <= k <= 7:
            return 2, k
        if n[0] == "D" and 8 <= k <= 13:
            return 0, k - 8
        if n[0] == "A" and 0 <= k <= 5:
            return 1, k
    raise ValueError(f"unknown pin {name!r}; use D0–D13, A0–A5 or PB0..PD7")


def _pin_name(port: int, bit: int) -> str:
    if port == 2:
        return f"D{bit}"
    if port == 0 and bit <= 5:
        return f"D{bit + 8}"
    if port == 1 and bit <= 5:
        return f"A{bit}"
    return f"P{_PORTS[port]}{bit}"


def datasheet_code(v_in: float, vref_v: float) -> int:
    """The ATmega328P's conversion: ``⌊V_in · 1024 / V_ref⌋`` clipped to 0..1023."""
    if not math.isfinite(v_in):
        raise ValueError(f"ADC input must be finite, got {v_in!r} V")
    return int(min(1023, max(0, math.floor(v_in * 1024.0 / vref_v))))


def simavr_millivolts(v_in: float, vref_mv: int) -> int:
    """Millivolts to raise so simavr 1.6 (``⌊mV · 1023 / Vref⌋``) returns the datasheet's
    code for ``v_in`` (V): the smallest integer ``mV ≥ code · Vref / 1023``."""
    code = datasheet_code(v_in, vref_mv / 1000.0)
    mv = -(-code * vref_mv // 1023)
    return int(mv)


class Mcu:
    """One emulated ATmega328P running an ELF.

    Parameters
    ----------
    elf : path
        Firmware ELF (e.g. :func:`reflexsim.mcu.build.build_firmware` ``.elf``).
    freq_hz : int
        Core clock (Hz), 16 MHz on the Nano.
    vcc_v, aref_v : float
        Supply (also AVCC) and AREF voltages (V).
    strict_level_int : bool
        simavr's per-cycle polling of a low INT0/INT1 pin in level mode (see the module
        notes); off by default.
    """

    def __init__(self, elf: str | Path, *, freq_hz: int = 16_000_000, vcc_v: float = 5.0,
                 aref_v: float | None = None, mcu: str = "atmega328p",
                 strict_level_int: bool = False) -> None:
        self._ffi, self._lib = load_shim()
        elf = Path(elf)
        if not elf.is_file():
            raise ShimError(f"firmware ELF {elf} not found")
        self.elf = elf
        self.freq_hz = int(freq_hz)
        self.vcc_mv = round(vcc_v * 1000)
        self.aref_mv = round((vcc_v if aref_v is None else aref_v) * 1000)
        self._lib.rs_log_clear()
        sim = self._lib.rs_new(str(elf).encode(), mcu.encode(), self.freq_hz, self.vcc_mv,
                               self.vcc_mv, self.aref_mv)
        if sim == self._ffi.NULL:
            raise ShimError(f"simavr could not load {elf} for {mcu}: "
                            f"{self._ffi.string(self._lib.rs_log()).decode(errors='replace')}")
        self._sim = self._ffi.gc(sim, self._lib.rs_free)
        if strict_level_int:
            self._lib.rs_set_strict_level_int(self._sim, 1)
        self._lib.rs_set_sample_delay(self._sim, 0)  # 1.5 ADC clocks of ADCSRA's prescaler
        self._pins = self._ffi.new("rs_pin_event[]", _BUF)
        self._adc = self._ffi.new("rs_adc_event[]", 256)
        self._tx = self._ffi.new("rs_tx_byte[]", _BUF)
        self._state3 = self._ffi.new("uint8_t[3]")
        self._smp = self._ffi.new("rs_sample_event[]", _BUF)
        self._resets = self._ffi.new("uint64_t[]", 256)
        self._mask = 0
        self._sched_end = 0  # the shim's schedule end (rs_sched_end), as last set
        self.pin_changes: list[PinChange] = []
        self.adc_starts: list[AdcStart] = []
        self.uart_out: list[UartByte] = []
        #: Sample-and-hold instants in serve mode (:meth:`serve_samples`), in order.
        self.sample_log: list[Sample] = []
        #: Cycles of the MCU resets since the power-on one (the watchdog's, or any other):
        #: each left every pin an input (high-impedance) until the firmware drove it again.
        self.resets: list[int] = []

    # ------------------------------------------------------------------ time
    @property
    def cycle(self) -> int:
        """Cycles executed (or slept) since reset."""
        return int(self._lib.rs_cycle(self._sim))

    @property
    def t_s(self) -> float:
        """Simulated time (s) since reset."""
        return self.cycle / self.freq_hz

    def cycles(self, t_s: float) -> int:
        """The cycle at time ``t_s`` (s), rounded up."""
        return math.ceil(t_s * self.freq_hz - 1e-9)

    @property
    def adc_sample_delay_cycles(self) -> int:
        """Cycles from a conversion start to its sample-and-hold (1.5 ADC clocks) at Arduino's
        prescaler of 128; the shim follows the prescaler in ADCSRA (:attr:`AdcStart.delay`)."""
        return 3 * ADC_CLOCK_DIV // 2

    # ------------------------------------------------------------------ run
    def watch(self, pins: Iterable[str], *, stop: bool = True) -> None:
        """Record level changes of ``pins`` (Arduino names); ``stop``: :meth:`run` returns
        at each change."""
        for name in pins:
            port, bit = pin_id(name)
            if self._lib.rs_watch_pin(self._sim, port, bit, int(stop)) != 0:
                raise ValueError(f"cannot watch pin {name}")

    def run(self, until_cycle: int, *, stop_on_pin: bool = False, stop_on_adc: bool = False,
            stop_on_uart: bool = False, stop_on_sample: bool = False) -> StopReason:
        """Run until ``until_cycle`` or the first requested event; collect what happened into
        :attr:`pin_changes`, :attr:`adc_starts` and :attr:`uart_out`.

        ``stop_on_sample`` stops at the sample-and-hold instant of each single-ended
        conversion (:attr:`adc_sample_delay_cycles` after its start), when its input must be
        raised. An instruction can overshoot ``until_cycle`` by its length (≤ 5 cycles).
        """
        mask = (STOP_PIN if stop_on_pin else 0) | (STOP_ADC if stop_on_adc else 0) \
            | (STOP_UART if stop_on_uart else 0) | (STOP_SAMPLE if stop_on_sample else 0)
        if mask != self._mask:
            self._lib.rs_set_stop_mask(self._sim, mask)
            self._mask = mask
        while True:
            m = self._lib.rs_run(self._sim, int(until_cycle))
            self._drain()
            if m & STOP_DONE:
                raise self.stopped_error()
            if m & ~STOP_FULL or self.cycle >= until_cycle:
                return StopReason.from_mask(m)

    def run_until(self, t_s: float, **stops: bool) -> StopReason:
        """:meth:`run` to time ``t_s`` (s)."""
        return self.run(self.cycles(t_s), **stops)

    def run_mask(self, until_cycle: int) -> int:
        """:meth:`run` with the stop conditions already set, returning the raw stop mask
        (``shim.STOP_*`` bits; the co-simulation's inner loop)."""
        while True:
            m = self._lib.rs_run(self._sim, until_cycle)
            self._drain()
            if m & STOP_DONE:
                raise self.stopped_error()
            if m != STOP_FULL:  # a stop, or (no reason) the cycle reached
                return m

    def set_stops(self, *, pin: bool = False, adc: bool = False, uart: bool = False,
                  sample: bool = False) -> None:
        """Set the stop conditions :meth:`run_mask` uses (as :meth:`run`'s ``stop_on_*``)."""
        mask = (STOP_PIN if pin else 0) | (STOP_ADC if adc else 0) \
            | (STOP_UART if uart else 0) | (STOP_SAMPLE if sample else 0)
        if mask != self._mask:
            self._lib.rs_set_stop_mask(self._sim, mask)
            self._mask = mask

    # ------------------------------------------------------------------ served samples
    def serve_samples(self, channel: int) -> None:
        """Serve mode: the shim raises ADC ``channel``'s value at each sample-and-hold
        instant from the schedule (:meth:`load_schedule`) without stopping, logs every
        instant in :attr:`sample_log` (instead of :attr:`adc_starts`) and stops at an
        instant it cannot serve (outside the schedule, at or after
        :meth:`set_schedule_end`, another ADC reference, or after a watched output pin
        changed in the same run) so that the host serves it. Other channels read 0 V."""
        if not 0 <= channel <= 7:
            raise ValueError(f"ADC channel must be 0..7, got {channel}")
        self._lib.rs_serve(self._sim, channel)

    def load_schedule(self, lo, hi, mv, refs: int) -> None:
        """Serve-mode schedule: samples at cycles ``lo[k] <= c <= hi[k]`` (sorted, disjoint
        intervals) read ``mv[k]`` millivolts (simavr's scale) while ADMUX selects reference
        ``refs`` (REFS1:0), up to the end set by :meth:`set_schedule_end` (initially 0: none)."""
        ffi = self._ffi
        lo = np.ascontiguousarray(lo, dtype=np.uint64)
        hi = np.ascontiguousarray(hi, dtype=np.uint64)
        mv = np.ascontiguousarray(mv, dtype=np.uint32)
        n = len(mv)
        if not len(lo) == len(hi) == n:
            raise ValueError("schedule arrays lo, hi and mv must have one length")
        arrays = (ffi.from_buffer("uint64_t[]", lo), ffi.from_buffer("uint64_t[]", hi),
                  ffi.from_buffer("uint32_t[]", mv)) if n else (ffi.NULL,) * 3
        if self._lib.rs_sched_load(self._sim, *arrays, n, int(refs)) != 0:
            raise ShimError("out of memory loading the ADC schedule")

    def set_schedule_end(self, cycle: int) -> None:
        """Samples at or after ``cycle`` are not served from the schedule."""
        c = min(int(cycle), 2**64 - 1)
        if c != self._sched_end:  # the co-simulation sets it before every run
            self._lib.rs_sched_end(self._sim, c)
            self._sched_end = c

    @property
    def cycle_timer_count(self) -> int:
        """Cycle timers simavr has pending (its pool holds 64)."""
        return int(self._lib.rs_cycle_timer_count(self._sim))

    @property
    def samples(self) -> int:
        """ADC sample-and-hold instants passed so far (single-ended conversions)."""
        return int(self._lib.rs_samples(self._sim))

    def replay(self, adc_mv: Iterable[tuple[int, int]],
               pins: Iterable[tuple[int, str, int]]) -> None:
        """Feed a recorded stimulus from C, with no host calls while running: the ``k``-th
        ADC sample-and-hold instant raises ``adc_mv[k] = (channel, mV)`` (simavr's scale,
        e.g. :func:`simavr_millivolts`), and each ``(cycle, pin, level)`` drives an input
        pin at the first instruction boundary at or after ``cycle``. Both are applied
        between instructions, exactly where a host applies them between :meth:`run`
        calls, so a replay of a co-simulation's inputs reproduces its MCU run."""
        ffi = self._ffi
        mv = list(adc_mv)
        pn = sorted(pins, key=lambda x: x[0])
        ids = [pin_id(name) for _, name, _ in pn]
        arrays = (ffi.new("uint32_t[]", [int(v) for _, v in mv] or [0]),
                  ffi.new("uint8_t[]", [int(c) for c, _ in mv] or [0]),
                  ffi.new("uint64_t[]", [int(c) for c, _, _ in pn] or [0]),
                  ffi.new("uint8_t[]", [p for p, _ in ids] or [0]),
                  ffi.new("uint8_t[]", [b for _, b in ids] or [0]),
                  ffi.new("uint8_t[]", [1 if lv else 0 for _, _, lv in pn] or [0]))
        if self._lib.rs_replay_load(self._sim, arrays[0], arrays[1], len(mv), arrays[2],
                                    arrays[3], arrays[4], arrays[5], len(pn)) != 0:
            raise ShimError("out of memory loading the replay stimulus")

    @property
    def replay_left(self) -> int:
        """Replay entries (ADC values and pin changes) not applied yet."""
        return int(self._lib.rs_replay_left(self._sim))

    def _drain(self) -> None:
        lib, sim = self._lib, self._sim
        have = lib.rs_buffered(sim)
        if not have:
            return
        n = lib.rs_take_pins(sim, self._pins, _BUF) if have & 1 else 0
        while n:
            self.pin_changes.extend(
                PinChange(int(e.cycle), _pin_name(e.port, e.pin), int(e.level), bool(e.external),
                          bool(e.driven))
                for e in self._pins[0:n])
            n = lib.rs_take_pins(sim, self._pins, _BUF) if n == _BUF else 0
        n = lib.rs_take_adc(sim, self._adc, 256) if have & 2 else 0
        while n:
            self.adc_starts.extend(AdcStart(int(e.cycle), int(e.src), int(e.delay))
                                   for e in self._adc[0:n]
                                   if e.kind == _ADC_MUX_SINGLE)
            n = lib.rs_take_adc(sim, self._adc, 256) if n == 256 else 0
        n = lib.rs_take_tx(sim, self._tx, _BUF) if have & 4 else 0
        while n:
            self.uart_out.extend(UartByte(int(e.cycle), int(e.byte)) for e in self._tx[0:n])
            n = lib.rs_take_tx(sim, self._tx, _BUF) if n == _BUF else 0
        n = lib.rs_take_samples(sim, self._smp, _BUF) if have & 16 else 0
        while n:
            self.sample_log.extend(Sample(int(e.cycle), int(e.channel), int(e.mv),
                                          bool(e.served)) for e in self._smp[0:n])
            n = lib.rs_take_samples(sim, self._smp, _BUF) if n == _BUF else 0
        n = lib.rs_take_resets(sim, self._resets, 256) if have & 32 else 0
        while n:
            self.resets.extend(int(c) for c in self._resets[0:n])
            n = lib.rs_take_resets(sim, self._resets, 256) if n == 256 else 0
        if have & 8 and lib.rs_lost(sim):
            raise ShimError("shim event buffer overflowed (events lost)")

    # ------------------------------------------------------------------ I/O
    def pin_level(self, name: str) -> int:
        """Last level seen on a watched pin (-1 if never seen)."""
        port, bit = pin_id(name)
        return int(self._lib.rs_pin_level(self._sim, port, bit))

    def port_state(self, port: str) -> tuple[int, int, int]:
        """``(PORTx, DDRx, PINx)`` register values of port ``"B"``, ``"C"`` or ``"D"``."""
        self._lib.rs_port_state(self._sim, _PORTS.index(port.upper()), self._state3)
        return int(self._state3[0]), int(self._state3[1]), int(self._state3[2])

    def is_output(self, name: str) -> bool:
        """Whether the firmware has made ``name`` an output (DDR bit set)."""
        port, bit = pin_id(name)
        return bool(self.port_state(_PORTS[port])[1] >> bit & 1)

    def was_output(self, name: str) -> bool:
        """Whether the firmware has ever made ``name`` an output (a reset since, e.g. by
        the watchdog, makes it an input again: :meth:`is_output` is then False)."""
        port, bit = pin_id(name)
        return bool(self._lib.rs_ddr_ever(self._sim, port) >> bit & 1)

    def set_pin(self, name: str, level: int | bool) -> None:
        """Drive an input pin from outside (the board)."""
        port, bit = pin_id(name)
        self._lib.rs_set_pin(self._sim, port, bit, 1 if level else 0)

    def vref_mv(self) -> int:
        """The ADC reference (mV) the firmware has selected in ADMUX."""
        refs = self.read_io(ADMUX_ADDR) >> 6
        return {0: self.aref_mv, 1: self.vcc_mv, 3: INTERNAL_VREF_MV}.get(refs, self.vcc_mv)

    def set_adc(self, channel: int, v_in: float) -> int:
        """Set ADC ``channel``'s input to ``v_in`` (V), corrected so the firmware reads the
        datasheet's code; returns that code."""
        if not 0 <= channel <= 7:
            raise ValueError(f"ADC channel must be 0..7, got {channel}")
        vref = self.vref_mv()
        self._lib.rs_set_adc_mv(self._sim, channel, simavr_millivolts(v_in, vref))
        return datasheet_code(v_in, vref / 1000.0)

    def set_adc_raw_mv(self, channel: int, mv: int) -> None:
        """Raise ``mv`` millivolts on an ADC channel without correction (simavr's own scale)."""
        self._lib.rs_set_adc_mv(self._sim, channel, int(mv))

    @property
    def buffer_bytes(self) -> tuple[int, int]:
        """Bytes simavr's data and flash buffers hold: every address an instruction can
        reach (64 KiB of data, 128 KiB of flash and one opcode), so a sketch that crashes on
        a wild pointer or a stack overflow writes only memory the simulator owns."""
        out = self._ffi.new("uint64_t[2]")
        self._lib.rs_buffer_bytes(self._sim, out)
        return int(out[0]), int(out[1])

    def read_io(self, addr: int) -> int:
        """A data-space byte (register, I/O or SRAM) at ``addr``."""
        return int(self._lib.rs_read_data(self._sim, addr))

    def uart_send(self, data: bytes) -> int:
        """Queue bytes for the firmware's UART0 RX (delivered under XON/XOFF); returns how
        many were accepted. Bytes beyond the host queue's depth are dropped and counted in
        :attr:`uart_dropped`, as an adapter loses what the Nano cannot take."""
        if not data:
            return 0
        return int(self._lib.rs_uart_send(self._sim, self._ffi.from_buffer(data), len(data)))

    def uart_set_depth(self, n: int) -> int:
        """Depth (bytes, 1..65535) of the queue of host bytes waiting for the wire."""
        return int(self._lib.rs_uart_set_limit(self._sim, int(n)))

    @property
    def uart_dropped(self) -> int:
        """Host bytes dropped because the queue was full."""
        return int(self._lib.rs_uart_dropped(self._sim))

    @property
    def timer_pin_writes_undone(self) -> int:
        """PORT writes simavr passed to a pin Timer0's compare output drives, undone (the
        chip's compare output overrides PORT; see the module notes)."""
        return int(self._lib.rs_oc_glitches(self._sim))

    @property
    def uart_pending(self) -> int:
        """Host bytes not yet accepted by the UART FIFO (XOFF or FIFO full)."""
        return int(self._lib.rs_uart_pending(self._sim))

    @property
    def uart_xoff_count(self) -> int:
        """How many times the UART signalled XOFF (input FIFO full)."""
        return int(self._lib.rs_uart_xoffs(self._sim))

    def take_uart_text(self) -> str:
        """All bytes received from the firmware so far as text (and forget them)."""
        text = bytes(b.value for b in self.uart_out).decode("latin-1")
        self.uart_out.clear()
        return text

    @property
    def eeprom_waits(self) -> tuple[int, int, int]:
        """EEPROM accesses the chip would have made wait for a write (started within its
        3.3 ms; simavr 1.6 completes a write at once): ``(count, first cycle, last
        cycle)``."""
        out = self._ffi.new("uint64_t[3]")
        self._lib.rs_eeprom_waits(self._sim, out)
        return int(out[0]), int(out[1]), int(out[2])

    def eeprom(self, size: int = 256, offset: int = 0) -> bytes:
        """``size`` EEPROM bytes from ``offset`` (must end below address 1023: simavr 1.6's
        bounds check rejects the last byte)."""
        if not 0 < size or offset < 0 or offset + size >= 1024:
            raise ValueError("EEPROM range must lie within 0..1022")
        buf = self._ffi.new("uint8_t[]", size)
        self._lib.rs_eeprom(self._sim, buf, offset, size, 0)
        return bytes(buf)

    def load_eeprom(self, data: bytes, offset: int = 0) -> None:
        """Preload EEPROM bytes (before or while running)."""
        if offset + len(data) >= 1024:
            raise ValueError("EEPROM image must end below address 1023 (simavr bounds check)")
        buf = self._ffi.new("uint8_t[]", data)
        self._lib.rs_eeprom(self._sim, buf, offset, len(data), 1)

    def log(self) -> str:
        """simavr warnings and errors logged so far."""
        return self._ffi.string(self._lib.rs_log()).decode(errors="replace")

    def stopped_error(self) -> ShimError:
        """What to raise when simavr stopped the core for good: :class:`FirmwareHalted`
        (``cpu_Done``: it slept with interrupts disabled, nothing can wake it) or
        :class:`FirmwareCrashed` (``cpu_Crashed``: an invalid opcode or a write outside the
        RAM, e.g. a stack overflow), one line with the time, the cycle and simavr's reason."""
        state, cycle = int(self._lib.rs_state(self._sim)), self.cycle
        at = f"t = {cycle / self.freq_hz:.6f} s (cycle {cycle})"
        if state == _CPU_DONE:
            return FirmwareHalted(f"the firmware went to sleep with interrupts disabled at {at}"
                                  ": nothing can wake it (simavr stops the core there)",
                                  cycle=cycle)
        lines = [_ANSI.sub("", ln).strip() for ln in self.log().splitlines()]
        lines = [ln for ln in lines if ln and ln != "avr_sadly_crashed"]
        core = [ln.removeprefix("CORE:").strip(" *") for ln in lines if "CORE" in ln]
        why = "; ".join(core or lines) or f"simavr state {state}"
        hint = " (a stack overflow, or a write through a bad pointer)" \
            if "out of ram" in why.lower() else ""
        if not core and not lines:
            # simavr 1.6 logs no reason when the program counter runs past the flash.
            why = f"simavr stopped the core (state {state}) with no reason logged, as it " \
                "does when the program counter leaves the flash"
            hint = " (a call through a bad function pointer, or a corrupted return address)"
        return FirmwareCrashed(f"the firmware crashed at {at}: {why}{hint}", cycle=cycle)


class FirmwareHalted(ShimError):
    """The core stopped for good without crashing (slept with interrupts disabled).

    Attributes
    ----------
    cycle : int
        The cycle it stopped at.
    """

    def __init__(self, message: str, *, cycle: int) -> None:
        super().__init__(message)
        self.cycle = cycle


class FirmwareCrashed(ShimError):
    """The core crashed (invalid opcode, a write outside the RAM).

    Attributes
    ----------
    cycle : int
        The cycle it crashed at.
    """

    def __init__(self, message: str, *, cycle: int) -> None:
        super().__init__(message)
        self.cycle = cycle
