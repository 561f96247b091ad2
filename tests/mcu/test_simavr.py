"""The simavr binding with the real firmware: quirks of simavr 1.6 pinned down."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from reflexsim.device import frame
from reflexsim.mcu.simavr import Mcu, datasheet_code, simavr_millivolts
from reflexsim.mcu.vcd import pin_changes_to_signals, read_vcd, write_vcd

from .conftest import run_until_text

F_CPU = 16_000_000
ADCL, ADCSRA, ADSC = 0x78, 0x7A, 1 << 6
#: Arduino's 115200 Bd setting: UBRR0 = 16 with U2X, 8 cycles per bit count.
UBRR, CYCLES_PER_BIT = 16, 8
#: A byte of output as simavr 1.6 times it: 11 bit-times (it counts a parity bit in 8N1).
SIMAVR_BITS_PER_BYTE = 11
#: PWM frequency and its allowed error (issue: within 1 %).
PWM_HZ, PWM_RTOL = 16e6 / 64 / 256, 0.01
#: analogRead window from the datasheet: 13 ADC clocks at 125 kHz plus up to 1 clock sync.
ADC_MIN_S, ADC_MAX_S = 104e-6, 112e-6
#: Cycles from a conversion start until the firmware has read ADCL/ADCH: the first
#: conversion takes 25 ADC clocks (3200 cycles), later ones 13 (1664).
READ_DONE_CYCLES = 3600
BOOT_S = 0.05  # banner + config (~180 bytes at 93.5 µs) are out within 17 ms


def _hot_mcu(elf, v_hot=3.5, t_end=0.05):
    """Run the firmware with A0 at ``v_hot`` (well above 40 °C) so it opens with PWM."""
    m = Mcu(elf)
    m.watch(["D5", "D6", "D7"])
    while m.t_s < t_end:
        m.run_until(t_end, stop_on_adc=True)
        if m.adc_starts:
            m.set_adc(0, v_hot)
        m.adc_starts.clear()
    return m


def _next_conversion(m: Mcu, t_max_s=0.05):
    m.adc_starts.clear()
    m.run_until(t_max_s, stop_on_adc=True)
    assert m.adc_starts, "no conversion started"
    return m.adc_starts[-1].cycle


def test_banner_and_config_line(mcu):
    text = run_until_text(mcu, "eeprom=", BOOT_S)
    assert text.startswith("# reflex_gripper 1.0.0")
    assert "threshold_cx100=4000" in text and "eeprom=defaults" in text


@pytest.mark.parametrize("v_in", [0.0, 0.7, 2.5, 3.3, 4.99], ids=lambda v: f"{v}V")
def test_adc_scale_corrected_to_datasheet(mcu, v_in):
    c0 = _next_conversion(mcu)
    mcu.set_adc(0, v_in)
    mcu.run(c0 + READ_DONE_CYCLES)  # past the conversion (1664 cycles) and the firmware's ADCL read
    code = mcu.read_io(ADCL) | mcu.read_io(ADCL + 1) << 8
    assert code == datasheet_code(v_in, 5.0) == min(1023, int(v_in * 1024 / 5.0))


def test_adc_quirk_simavr_scales_by_1023(mcu):
    c0 = _next_conversion(mcu)
    mcu.set_adc_raw_mv(0, 2500)  # uncorrected: simavr's own scale
    mcu.run(c0 + READ_DONE_CYCLES)
    code = mcu.read_io(ADCL) | mcu.read_io(ADCL + 1) << 8
    assert code == 2500 * 1023 // 5000 == 511  # the ATmega328P gives 512
    assert simavr_millivolts(2.5, 5000) * 1023 // 5000 == 512


def test_vref_quirk_defaults_to_3v3_without_millivolts(firmware):
    m = Mcu(firmware.elf, vcc_v=0.0)  # leaves avr->vcc/avcc/aref at 0
    c0 = _next_conversion(m)
    m.set_adc_raw_mv(0, 3300)
    m.run(c0 + READ_DONE_CYCLES)
    assert (m.read_io(ADCL) | m.read_io(ADCL + 1) << 8) == 1023  # full scale at 3.3 V


def test_analog_read_duration(mcu):
    _next_conversion(mcu)  # the first, 25-clock conversion comes at boot; take a later one
    c0 = _next_conversion(mcu)
    mcu.run(c0 + 1500)
    while mcu.read_io(ADCSRA) & ADSC:
        mcu.run(mcu.cycle + 1)
    dt = (mcu.cycle - c0) / F_CPU
    assert ADC_MIN_S <= dt <= ADC_MAX_S, dt


def test_uart_quirk_11_bit_times_per_byte(mcu):
    mcu.run_until(BOOT_S)
    gaps = np.diff([b.cycle for b in mcu.uart_out[5:60]])
    expected = (UBRR + 1) * CYCLES_PER_BIT * SIMAVR_BITS_PER_BYTE  # 1496 cycles = 93.5 µs
    # The firmware refills the TX buffer from the UDRE interrupt: each byte follows the
    # previous one by the byte time plus the ISR's latency (< 60 cycles).
    assert expected <= np.median(gaps) < expected + 60


def test_pwm_on_d6_frequency_and_duty(firmware):
    m = _hot_mcu(firmware.elf)
    d6 = [c for c in m.pin_changes if c.pin == "D6"]
    rises = np.array([c.cycle for c in d6 if c.level == 1][1:])
    falls = np.array([c.cycle for c in d6 if c.level == 0 and c.cycle > rises[0]])
    assert len(rises) > 20
    period_s = np.diff(rises) / F_CPU
    assert np.all(np.abs(1.0 / period_s / PWM_HZ - 1.0) <= PWM_RTOL)
    high = (falls[: len(rises) - 1] - rises[: len(rises) - 1]) / F_CPU
    assert np.allclose(high / period_s, (153 + 1) / 256, atol=1 / 256)
    text = m.take_uart_text()
    assert " detect " in text and " open pwm=153" in text


def test_runs_are_deterministic(firmware):
    a, b = _hot_mcu(firmware.elf, t_end=0.02), _hot_mcu(firmware.elf, t_end=0.02)
    assert a.pin_changes == b.pin_changes and a.uart_out == b.uart_out


def test_uart_input_with_flow_control(mcu):
    run_until_text(mcu, "eeprom=", BOOT_S)
    n = 40
    mcu.uart_send(frame("PING") * n)  # 360 bytes: more than the 64-byte input FIFO
    text = ""
    while text.count("OK PING*") < n:
        assert mcu.t_s < 0.2, text
        mcu.run_until(0.2, stop_on_uart=True)
        text += mcu.take_uart_text()
    assert mcu.uart_xoff_count >= 1 and mcu.uart_pending == 0


def _settings_record(threshold_cx100, hysteresis_cx100, pwm, open_ms, config_id):
    body = struct.pack("<HHhhBH", 0x5247, config_id, threshold_cx100, hysteresis_cx100, pwm,
                       open_ms)
    s = 0x5A
    for byte in body:
        s = ((s << 1 | s >> 7) & 0xFF) ^ byte
    return body + bytes([s])


def test_eeprom_defaults_written_then_loaded(firmware, mcu):
    from reflexsim.mcu.fwconfig import config_id
    from reflexsim.params import BoardParams

    run_until_text(mcu, "eeprom=", BOOT_S)
    cid = config_id(BoardParams())
    assert mcu.eeprom(12)[:12] == _settings_record(4000, 200, 153, 400, cid)
    m = Mcu(firmware.elf)
    m.load_eeprom(_settings_record(4500, 150, 100, 250, cid))
    text = run_until_text(m, "eeprom=", BOOT_S)
    assert "threshold_cx100=4500 hysteresis_cx100=150 pwm=100 open_ms=250" in text
    assert "eeprom=loaded" in text
    m.uart_send(frame("SET threshold_cx100 4200"))
    run_until_text(m, "OK SET threshold_cx100 4200*", 0.1)
    assert struct.unpack("<h", m.eeprom(6)[4:6])[0] == 4200


def test_vcd_export(firmware, tmp_path):
    m = _hot_mcu(firmware.elf, t_end=0.02)
    path = write_vcd(tmp_path / "pins.vcd", pin_changes_to_signals(m.pin_changes, F_CPU),
                     end_s=0.02)
    text = path.read_text()
    assert "$timescale 1 ps $end" in text and "$var wire 1" in text and " D6 $end" in text
    first_d6 = next(c for c in m.pin_changes if c.pin == "D6")
    d6 = read_vcd(path)["reflexsim.D6"]
    assert (first_d6.cycle * 62500, str(first_d6.level)) in d6  # 62.5 ns a cycle, exact in ps
