"""What the firmware's registers and a run's samples say about the run's meaning: mapped
outputs never driven, PWM simavr 1.6 does not emulate on a mapped pin, a UART at another baud
rate than the board's ``[mcu] uart_baud``, a saturated or unconnected ADC input, and an MCU
that reset during the run.

Each function reads the emulated MCU's registers (ATmega328P datasheet addresses) and returns
one line per finding, for :meth:`reflexsim.mcu.cosim.FirmwareBrain.run_warnings`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..params import NANO_DIGITAL_PINS
from .simavr import Mcu

__all__ = ["UART_BAUD_TOLERANCE", "timer_pwm_warnings", "uart_warnings", "reset_warnings",
           "pin_map_warnings", "adc_warnings", "adc_channel_warnings", "input_warnings",
           "EEPROM_WRITE_S", "eeprom_warnings", "RunDiagnostics"]

#: Relative baud-rate mismatch a UART link tolerates: the receiver samples each bit in its
#: middle, so over a 10-bit frame the two clocks may drift apart by under half a bit (5 %).
UART_BAUD_TOLERANCE = 0.05

#: Timer1/Timer2 PWM outputs: pin → (TCCRnA address, COM bit shift, timer), and the
#: waveform modes (WGM) of each timer that are phase-correct (Arduino's analogWrite mode on
#: them), whose pins simavr 1.6 does not move.
#: An EEPROM write's duration on the ATmega328P (datasheet, table 8-2: 3.3 ms); an access
#: that starts before it ends waits.
EEPROM_WRITE_S = 3.3e-3

_TIMER_PWM_PINS = {"D9": (0x80, 6, 1), "D10": (0x80, 4, 1), "D11": (0xB0, 6, 2),
                   "D3": (0xB0, 4, 2)}
_PHASE_CORRECT_WGM = {1: {1, 2, 3, 8, 9, 10, 11}, 2: {1, 5}}
_UCSR0A, _UCSR0B, _UBRR0L, _UBRR0H = 0xC0, 0xC1, 0xC4, 0xC5


def timer_pwm_warnings(mcu: Mcu, pin_map: Mapping[str, str]) -> list[str]:
    """One line per mapped output (``pin_map``: MCU pin → board input) the firmware drives
    from Timer1/Timer2 in a phase-correct PWM mode (Arduino's ``analogWrite`` on D3, D9,
    D10, D11), which simavr 1.6 does not emulate: the pin stays at its PORT level."""
    out = []
    for pin, role in pin_map.items():
        if pin not in _TIMER_PWM_PINS:
            continue
        addr, shift, timer = _TIMER_PWM_PINS[pin]
        a, b = mcu.read_io(addr), mcu.read_io(addr + 1)  # TCCRnA, TCCRnB
        wgm = (a & 3) | ((b >> 1) & 0xC if timer == 1 else (b >> 1) & 4)
        if (a >> shift) & 3 and wgm in _PHASE_CORRECT_WGM[timer]:
            out.append(f"the firmware drives {pin} ({role}) with Timer{timer} PWM "
                       "(analogWrite), which simavr 1.6 does not emulate: the pin stays "
                       f"at its PORT level, so {role} never sees the PWM; put the PWM "
                       "on D5 or D6 (Timer0) or drive the pin with digitalWrite")
    return out


def uart_warnings(mcu: Mcu, uart_baud: int) -> list[str]:
    """A line if the firmware set USART0 to a baud rate more than
    :data:`UART_BAUD_TOLERANCE` away from ``uart_baud`` (Bd): a serial client at that rate
    reads garbage on the real Nano (the emulated port has no baud rate)."""
    if not mcu.read_io(_UCSR0B) & 0x18:  # RXEN0 | TXEN0: the UART is not in use
        return []
    ubrr = (mcu.read_io(_UBRR0H) & 0x0F) << 8 | mcu.read_io(_UBRR0L)
    div = 8 if mcu.read_io(_UCSR0A) & 0x02 else 16  # U2X0
    baud = mcu.freq_hz / (div * (ubrr + 1))
    if abs(baud - uart_baud) <= UART_BAUD_TOLERANCE * uart_baud:
        return []
    return [f"the firmware set its UART to {baud:.0f} Bd (UBRR0 = {ubrr}"
            f"{', U2X' if div == 8 else ''}), not mcu.uart_baud = {uart_baud}: a serial "
            "client at mcu.uart_baud cannot read it on a real Nano (set mcu.uart_baud or "
            "the sketch's Serial.begin)"]


def reset_warnings(resets_s: Sequence[float], undriven: Mapping[str, bool],
                   count: bool = True) -> list[str]:
    """A line if the MCU reset during a run (its watchdog, or another reset), naming the
    first reset's time (s, ``resets_s``), with ``count`` how many more, and the board's
    undriven input levels (``undriven``) it held from each until the firmware drove them."""
    if not resets_s:
        return []
    n = len(resets_s)
    more = f" and {n - 1} more" if count and n > 1 else ""
    levels = ", ".join(f"{k} {'high' if v else 'low'}" for k, v in undriven.items())
    return [f"the MCU reset at t = {resets_s[0]:.6f} s{more} (its watchdog, or another "
            "reset): from each reset its pins were inputs and the board held its undriven "
            f"levels ({levels}) until the firmware drove them again"]


def pin_map_warnings(mcu: Mcu, pin_map: Mapping[str, str]) -> list[str]:
    """What the firmware left of the ``[mcu]`` pin map (``pin_map``: MCU pin → board input):
    one line per mapped pin it never made an output (its board input is then never driven),
    naming the digital pins it did make outputs (a sketch written for other pins)."""
    missing = [(pin, role) for pin, role in pin_map.items() if not mcu.was_output(pin)]
    if not missing:
        return []
    others = [pin for pin in NANO_DIGITAL_PINS
              if pin not in pin_map and mcu.was_output(pin)]
    made = f"it makes {', '.join(others)} outputs" if others else "it makes no other " \
        "digital pin an output"
    return [f"the firmware never makes {pin} an output, the board's {role} in the [mcu] "
            f"pin map, so {role} is never driven ({made}; set mcu.{role}_pin to the "
            "pin the sketch uses)" for pin, role in missing]


def adc_warnings(adc_log: Sequence[tuple[int, int]], channel: int, vref_mv: int,
                 counts: tuple[int, int] | None = None) -> list[str]:
    """A line if every sample of the thermistor's ``channel`` in ``adc_log`` (``(channel,
    mV)`` per sample) read full scale (1023): the divider is above the reference
    (``vref_mv``, mV) the firmware selected. ``counts`` (samples, full-scale samples), if
    given, decides instead: each sample judged against the reference selected when it was
    taken (a sketch that switches analogReference mid-run)."""
    mine = [mv for ch, mv in adc_log if ch == channel]
    if counts is not None:
        if not counts[0] or counts[1] < counts[0]:
            return []
        mine = mine or [vref_mv]
    elif not mine or min(mine) < vref_mv:
        return []
    n = counts[0] if counts is not None else len(mine)
    return [f"every ADC sample of A{channel} ({n}) read 1023, full scale: "
            f"the divider is above the {vref_mv / 1000:g} V reference the firmware selected "
            "(analogReference), so the reading says nothing about the temperature"]


def adc_channel_warnings(adc_log: Sequence[tuple[int, int]], channel: int) -> list[str]:
    """A line if the firmware sampled ADC inputs A0..A7 other than the thermistor's
    ``channel``: nothing is connected there (they read 0 V)."""
    others = sorted({ch for ch, _ in adc_log if ch != channel and ch < 8})
    if not others:
        return []
    names = ", ".join(f"A{ch}" for ch in others)
    return [f"the firmware read {names}, where nothing is connected (0 V); the thermistor "
            f"divider is on A{channel} (mcu.thermistor_adc)"]


def input_warnings(inputs: Sequence[tuple[float, str, bool]], pin_map: Mapping[str, str],
                   undriven: Mapping[str, bool]) -> list[str]:
    """One line per mapped pin (``pin_map``: MCU pin → board input) the firmware made an input
    with its pull-up on (``inputs``: ``(t_s, pin, pulled up)`` per change, in order) where
    the board's undriven level (``undriven``) is low: the pull-up (20-50 kΩ) against the
    board's pull-down is a divider whose level the board's parameters do not give; the run
    kept the board's low level. Where the board pulls high (the paper's board), the pull-up
    agrees and nothing is told."""
    out = []
    for pin, role in pin_map.items():
        t = next((t for t, p, up in inputs if p == pin and up), None)
        if t is None or undriven.get(role, True):
            continue
        out.append(f"the firmware made {pin} ({role}) an input with its pull-up on "
                   f"(INPUT_PULLUP) at t = {t:.6f} s, where the board pulls {role} low: "
                   "the 20-50 kOhm pull-up against the board's pull-down is a divider, its "
                   f"level is not modelled and {role} was kept low")
    return out


def eeprom_warnings(mcu: Mcu, from_s: float) -> list[str]:
    """A line if the firmware accessed the EEPROM within :data:`EEPROM_WRITE_S` of a write
    at or after ``from_s`` (s: the object's contact; a settings record saved at boot is not
    told): simavr 1.6 completes each write at once, so such code runs faster here than on
    the chip, where the access waits."""
    n, first, last = mcu.eeprom_waits
    if not n or last / mcu.freq_hz < from_s:
        return []
    return [f"the firmware accessed the EEPROM {n} times within 3.3 ms of a write (t = "
            f"{first / mcu.freq_hz:.6f} s to {last / mcu.freq_hz:.6f} s): simavr 1.6 "
            "completes a write at once, the chip takes 3.3 ms and makes the next access "
            "wait (datasheet table 8-2), so this code runs faster here than on a Nano"]


class RunDiagnostics:
    """The warnings of one co-simulated run, as methods of its controller
    (:class:`~reflexsim.mcu.cosim.FirmwareBrain` inherits them): each reads the run's MCU and
    records through the attributes the controller keeps (``mcu``, ``pin_map``, ``uart_baud``,
    ``adc_log``, ``adc_channel``, ``adc_counts``, ``resets_s``, ``inputs``, ``contact_s``,
    ``frozen``) and calls the function of this module of the same name."""

    mcu: Mcu
    pin_map: dict[str, str]
    uart_baud: int
    adc_log: list[tuple[int, int]]
    adc_channel: int
    adc_counts: list[int]
    resets_s: list[float]
    inputs: list[tuple[float, str, bool]]
    contact_s: float
    frozen: tuple[float, str] | None
    _undriven: dict[str, bool]

    def pin_map_warnings(self) -> list[str]:
        """:func:`~reflexsim.mcu.diagnose.pin_map_warnings` of this MCU and pin map."""
        return pin_map_warnings(self.mcu, self.pin_map)

    def input_warnings(self) -> list[str]:
        """:func:`~reflexsim.mcu.diagnose.input_warnings` of this run."""
        return input_warnings(self.inputs, self.pin_map, self._undriven)

    def timer_pwm_warnings(self) -> list[str]:
        """:func:`~reflexsim.mcu.diagnose.timer_pwm_warnings` of this MCU and pin map."""
        return timer_pwm_warnings(self.mcu, self.pin_map)

    def uart_warnings(self) -> list[str]:
        """:func:`~reflexsim.mcu.diagnose.uart_warnings` against ``[mcu] uart_baud``."""
        return uart_warnings(self.mcu, self.uart_baud)

    def adc_warnings(self) -> list[str]:
        """:func:`~reflexsim.mcu.diagnose.adc_warnings` of the samples raised so far."""
        return adc_warnings(self.adc_log, self.adc_channel, self.mcu.vref_mv(),
                            counts=(self.adc_counts[0], self.adc_counts[1]))

    def adc_channel_warnings(self) -> list[str]:
        """:func:`~reflexsim.mcu.diagnose.adc_channel_warnings` of the samples so far."""
        return adc_channel_warnings(self.adc_log, self.adc_channel)

    def reset_warnings(self, count: bool = True) -> list[str]:
        """:func:`~reflexsim.mcu.diagnose.reset_warnings` of this run."""
        return reset_warnings(self.resets_s, self._undriven, count)

    def run_warnings(self) -> list[str]:
        """Everything that makes the run only partly meaningful: outputs never driven
        (:meth:`pin_map_warnings`), PWM simavr does not emulate, a UART at another baud
        rate, a saturated ADC, an MCU reset during the run, a pull-up against a board's
        pull-down, EEPROM accesses that would wait on the chip (from the contact on), an MCU
        stopped for good (:attr:`frozen`, always last)."""
        out = self.pin_map_warnings() + self.timer_pwm_warnings() + self.uart_warnings() \
            + self.adc_warnings() + self.adc_channel_warnings() + self.reset_warnings() \
            + self.input_warnings() + eeprom_warnings(self.mcu, self.contact_s)
        if self.frozen is not None:
            out.append(self.frozen[1])
        return out

