"""The firmware's integer arithmetic and the figures it is built with, as pure functions.

The sketch (``firmware/reflex_gripper``) converts averaged ADC codes to temperature through a
table, compares temperatures in 0.01 °C and drives its PWM with an ``analogWrite`` value;
all of them derive from :class:`~reflexsim.params.BoardParams`. The behavioural brain
(:mod:`reflexsim.brain`) reproduces the sketch's decisions with these functions, and
:mod:`reflexsim.mcu.fwconfig` writes them into the sketch's generated header, so the model
and the firmware share one source of truth without the core importing ``mcu/``.

Temperature table: :data:`TABLE_LEN` entries in 0.01 °C for ADC codes ``0, 16, 32, ...,
1024``, each the bead temperature whose divider voltage lies at the *centre* of that code's
bin, ``(code + 0.5) · V_ref / 1024`` (ATmega328P datasheet: code = ⌊V · 1024 / V_ref⌋),
clipped to the NTC's usable −55…150 °C. The firmware interpolates linearly between entries
with 6 fraction bits (:func:`table_temperature_c`).
"""

from __future__ import annotations

import numpy as np

from .blocks.comparator import release_threshold_v, trip_threshold_v
from .blocks.thermistor import divider_temperature_c
from .params import BoardParams

__all__ = [
    "TABLE_SHIFT_CODES",
    "TABLE_STEP",
    "reset_after_edge_s",
    "TABLE_LEN",
    "TEMP_MIN_C",
    "TEMP_MAX_C",
    "ADC_FULL_SCALE",
    "pwm_value",
    "forward_fraction",
    "comparator_trip_temperature_c",
    "rearm_temperature_c",
    "temperature_table_cx100",
    "table_temperature_c",
]

TABLE_SHIFT_CODES = 4          # table step = 2**4 = 16 ADC codes
TABLE_STEP = 1 << TABLE_SHIFT_CODES
TABLE_LEN = 1024 // TABLE_STEP + 1
TEMP_MIN_C = -55.0             # NTCLE100E3 operating range
TEMP_MAX_C = 150.0
ADC_FULL_SCALE = 1024          # ATmega328P: ADC = V_in · 1024 / V_ref


def pwm_value(duty: float) -> int:
    """``analogWrite`` value on IN2 for a forward fraction ``duty`` (0..1].

    Timer0 fast PWM holds OC0A high for ``(v + 1)/256`` of each period; the bridge drives
    forward while IN2 is low, so ``v = round(256 (1 - duty) - 1)``, clipped to 0..255.
    """
    return int(min(255, max(0, round(256.0 * (1.0 - duty) - 1.0))))


def forward_fraction(value: int) -> float:
    """Forward fraction (0..1) of each PWM period for ``analogWrite`` value ``value``: IN2 high
    for ``(v + 1)/256`` of it, except that the Arduino core's ``analogWrite(pin, 0)`` writes
    the pin low instead of starting the PWM (always forward: 1)."""
    return 1.0 if value == 0 else 1.0 - (value + 1) / 256.0


def reset_after_edge_s(reset_delay_s, reflex_log_s):
    """Time (s) from Q's rising edge to the sketch pulling the 555 RESET low: its INT0
    handler stamps the edge, its loop logs the reflex (``reflex_log_s``) and then polls the
    ``reset_delay_s`` deadline, so RESET comes at the later of the two (floats or arrays)."""
    return np.maximum(reset_delay_s, reflex_log_s)


def comparator_trip_temperature_c(board: BoardParams) -> float:
    """Bead temperature (°C) at which the comparator trips (divider above its threshold)."""
    v = trip_threshold_v(board.supply.logic_v, board.comparator)
    return float(divider_temperature_c(v, board.supply.logic_v, board.comparator.bias_current_a,
                                       board.thermistor))


def rearm_temperature_c(board: BoardParams) -> float:
    """Temperature (°C) below which the firmware releases the 555 RESET: the comparator's
    release temperature minus ``brain.reset_margin_c``."""
    v = release_threshold_v(board.supply.logic_v, board.comparator)
    t = float(divider_temperature_c(v, board.supply.logic_v, board.comparator.bias_current_a,
                                    board.thermistor))
    return t - board.brain.reset_margin_c


def temperature_table_cx100(board: BoardParams) -> list[int]:
    """The firmware's table: temperature (0.01 °C) at codes ``0, 16, ..., 1024``."""
    codes = np.arange(TABLE_LEN, dtype=float) * TABLE_STEP
    v = (codes + 0.5) * board.supply.logic_v / ADC_FULL_SCALE
    t = divider_temperature_c(v, board.supply.logic_v, board.comparator.bias_current_a,
                              board.thermistor)
    # Out of reach: above the divider's top (the NTC would need zero resistance) is hotter
    # than anything, below its floor (the bias current into the fixed and ADC load with the
    # NTC open, infinitely cold) colder than anything.
    tp = board.thermistor
    v_floor = board.comparator.bias_current_a / (1.0 / tp.r_fixed_ohm + 1.0 / tp.adc_input_ohm)
    t = np.where(np.isnan(t), np.where(v <= v_floor, TEMP_MIN_C, TEMP_MAX_C), t)
    t = np.clip(t, TEMP_MIN_C, TEMP_MAX_C)
    return [int(round(x * 100.0)) for x in t]


def table_temperature_c(code: float, table: list[int]) -> float:
    """What the firmware computes (°C) for an averaged ADC ``code`` (fractional codes allowed,
    resolution 1/64 as in the sketch), reproducing its integer arithmetic."""
    q6 = int(code * 64)
    shift = TABLE_SHIFT_CODES + 6
    idx = q6 >> shift
    if idx >= TABLE_LEN - 1:
        return table[-1] / 100.0
    lo, hi = table[idx], table[idx + 1]
    frac = q6 & ((1 << shift) - 1)
    return (lo + (((hi - lo) * frac) >> shift)) / 100.0
