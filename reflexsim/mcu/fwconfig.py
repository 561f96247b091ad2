"""The sketch's ``reflex_config.h``, generated from :class:`~reflexsim.params.BoardParams`.

The firmware types no board figure itself: threshold, hysteresis, PWM value, timing, the
ADC-code-to-temperature table and the pin map (``[mcu]``: ``RG_PIN_*``, ``RG_UART_BAUD``;
not part of :func:`config_id`, which ties EEPROM settings to the figures) all come from here,
so the firmware, the behavioural models and the netlists share one source of truth. The
committed header holds the defaults and a test checks it equals
:func:`render_config_header` of ``BoardParams()``; regenerate it with
``reflexsim firmware config --write``.

Temperature table: ``RG_TABLE_LEN`` entries in 0.01 °C for ADC codes ``0, 16, 32, ..., 1024``,
each the bead temperature whose divider voltage lies at the *centre* of that code's bin,
``(code + 0.5) · V_ref / 1024`` (ATmega328P datasheet: code = ⌊V · 1024 / V_ref⌋), clipped to
the NTC's usable −55…150 °C. The firmware interpolates linearly between entries. The table
and the other figures are computed by :mod:`reflexsim.firmware_model` (re-exported here),
which the behavioural brain uses too.
"""

from __future__ import annotations

import hashlib

from ..firmware_model import (
    TABLE_LEN,
    TABLE_SHIFT_CODES,
    TABLE_STEP,
    TEMP_MAX_C,
    TEMP_MIN_C,
    comparator_trip_temperature_c,
    forward_fraction,
    pwm_value,
    rearm_temperature_c,
    table_temperature_c,
    temperature_table_cx100,
)
from ..params import BoardParams
from ..resources import data_dir

__all__ = [
    "FIRMWARE_DIR",
    "CONFIG_HEADER",
    "TABLE_STEP",
    "TABLE_LEN",
    "TEMP_MIN_C",
    "TEMP_MAX_C",
    "pwm_value",
    "forward_fraction",
    "rearm_temperature_c",
    "comparator_trip_temperature_c",
    "temperature_table_cx100",
    "table_temperature_c",
    "render_config_header",
    "config_id",
    "arduino_pin",
    "pin_map_defines",
]

#: The sketch folder (opens in the Arduino IDE as is).
FIRMWARE_DIR = data_dir("firmware") / "reflex_gripper"
#: The generated header inside it.
CONFIG_HEADER = FIRMWARE_DIR / "reflex_config.h"

def _body(board: BoardParams) -> list[str]:
    b = board.brain
    table = temperature_table_cx100(board)
    rows = []
    for i in range(0, TABLE_LEN, 8):
        rows.append("  " + ", ".join(f"{x:6d}" for x in table[i:i + 8]) + ",")
    return [
        f"#define RG_SAMPLE_PERIOD_US {round(b.sample_period_s * 1e6)}UL"
        "  // brain.sample_period_s",
        f"#define RG_AVERAGING {b.averaging}  // brain.averaging",
        f"#define RG_THRESHOLD_CX100 {round(b.threshold_c * 100)}  // brain.threshold_c",
        f"#define RG_HYSTERESIS_CX100 {round(b.hysteresis_c * 100)}  // brain.hysteresis_c",
        f"#define RG_PWM_VALUE {pwm_value(b.drive_duty)}  // brain.drive_duty = {b.drive_duty:g}"
        f" (forward {forward_fraction(pwm_value(b.drive_duty)):.4f})",
        f"#define RG_OPEN_TIME_MS {max(1, round(b.open_time_s * 1e3))}  // brain.open_time_s",
        f"#define RG_RESET_DELAY_US {round(b.reset_delay_s * 1e6)}UL  // brain.reset_delay_s",
        f"#define RG_REARM_CX100 {round(rearm_temperature_c(board) * 100)}"
        "  // comparator release temperature - brain.reset_margin_c",
        f"// comparator trips at {comparator_trip_temperature_c(board):.2f} degC "
        f"(V_ref {board.supply.logic_v:g} V = AVCC)",
        f"#define RG_TABLE_STEP {TABLE_STEP}",
        f"#define RG_TABLE_SHIFT {TABLE_SHIFT_CODES + 6}  // log2(step) + 6 fraction bits",
        f"#define RG_TABLE_LEN {TABLE_LEN}",
        "// temperature (0.01 degC) at the bin centre of ADC codes 0, 16, ..., 1024",
        "static const int16_t RG_TEMP_TABLE[RG_TABLE_LEN] PROGMEM = {",
        *rows,
        "};",
    ]


def arduino_pin(name: str) -> str:
    """The Arduino pin number (``"5"``) or analog macro (``"A0"``) of a Nano pin name."""
    return name[1:] if name.startswith("D") else name


def pin_map_defines(board: BoardParams) -> list[str]:
    """``#define RG_PIN_* / RG_UART_BAUD`` lines of the ``[mcu]`` table (a sketch may use
    them; the project's sketch takes its pin map from them)."""
    m = board.mcu
    return [
        "// pin map ([mcu] table of the parameters)",
        f"#define RG_PIN_CMD1 {arduino_pin(m.cmd1_pin)}  // mcu.cmd1_pin = {m.cmd1_pin}",
        f"#define RG_PIN_CMD2 {arduino_pin(m.cmd2_pin)}  // mcu.cmd2_pin = {m.cmd2_pin}",
        f"#define RG_PIN_RESET_N {arduino_pin(m.reset_n_pin)}  // mcu.reset_n_pin = "
        f"{m.reset_n_pin}",
        f"#define RG_PIN_Q_SENSE {arduino_pin(m.q_sense_pin)}  // mcu.q_sense_pin = "
        f"{m.q_sense_pin}",
        f"#define RG_PIN_RELEASE_SENSE {arduino_pin(m.release_sense_pin)}  "
        f"// mcu.release_sense_pin = {m.release_sense_pin}",
        f"#define RG_PIN_THERMISTOR A{m.thermistor_adc}  // mcu.thermistor_adc",
        f"#define RG_UART_BAUD {m.uart_baud}UL  // mcu.uart_baud",
    ]


def config_id(board: BoardParams) -> int:
    """16-bit identifier of the generated figures (stored with the EEPROM settings)."""
    digest = hashlib.sha256("\n".join(_body(board)).encode()).digest()
    return int.from_bytes(digest[:2], "big")


def render_config_header(board: BoardParams) -> str:
    """The text of ``reflex_config.h`` for ``board``."""
    lines = [
        "/* reflex_config.h — GENERATED by reflexsim from BoardParams; do not edit by hand.",
        " * Regenerate: reflexsim firmware config --write [--params FILE] */",
        "#ifndef REFLEX_CONFIG_H",
        "#define REFLEX_CONFIG_H",
        "#include <avr/pgmspace.h>",
        "#include <stdint.h>",
        "",
        f"#define RG_CONFIG_ID 0x{config_id(board):04X}u",
        *_body(board),
        *pin_map_defines(board),
        "",
        "#endif",
    ]
    return "\n".join(lines) + "\n"

