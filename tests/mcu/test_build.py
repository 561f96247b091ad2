"""The sketch builds with the real avr-gcc and runs in the plain simavr program."""

from __future__ import annotations

import json
import subprocess

import pytest

from reflexsim.cli import main
from reflexsim.mcu import build as build_mod
from reflexsim.mcu.build import NANO_FLASH_BYTES, NANO_RAM_BYTES, ToolchainError, build_firmware
from reflexsim.mcu.fwconfig import (
    CONFIG_HEADER,
    forward_fraction,
    pwm_value,
    render_config_header,
    table_temperature_c,
    temperature_table_cx100,
)
from reflexsim.params import BoardParams, with_value

#: Linear interpolation of the 16-code table against the exact divider inverse over the
#: range of useful thresholds (0–80 °C): the curvature grows with temperature, the worst
#: chord there (at 80 °C) is 0.07 K, a seventh of the ±0.5 °C the threshold must meet
#: (near 100 °C it reaches 0.26 K).
TABLE_INTERP_ATOL_C = 0.08
#: Table rounding to 0.01 °C plus the sketch's 1/64-code fixed point.
FIXED_POINT_ATOL_C = 0.02


def test_committed_config_header_matches_generator():
    assert CONFIG_HEADER.read_text(encoding="utf-8") == render_config_header(BoardParams())


def test_config_follows_params():
    b = with_value(BoardParams(), "brain.threshold_c", 47.5)
    assert "#define RG_THRESHOLD_CX100 4750" in render_config_header(b)


@pytest.mark.parametrize("duty", [0.1, 0.4, 0.75], ids=lambda d: f"duty{d}")
def test_pwm_value_gives_forward_fraction(duty):
    # One Timer0 step is 1/256 of the period; rounding leaves at most half a step.
    assert abs(forward_fraction(pwm_value(duty)) - duty) <= 0.5 / 256


def test_temperature_table_matches_divider_inverse():
    from reflexsim.blocks.thermistor import divider_temperature_c

    b = BoardParams()
    table = temperature_table_cx100(b)
    for code in range(200, 1000, 7):
        v = (code + 0.5) * b.supply.logic_v / 1024
        exact = float(divider_temperature_c(v, b.supply.logic_v, b.comparator.bias_current_a,
                                            b.thermistor))
        if 0.0 <= exact <= 80.0:
            got = table_temperature_c(code, table)
            assert abs(got - exact) <= TABLE_INTERP_ATOL_C + FIXED_POINT_ATOL_C, code


def test_build_reports_sizes_within_nano(firmware):
    assert firmware.elf.is_file()
    assert 0 < firmware.flash_bytes <= NANO_FLASH_BYTES
    assert 0 < firmware.ram_bytes <= NANO_RAM_BYTES
    assert firmware.warnings == (), firmware.warnings


def test_build_is_cached_by_content(firmware, fw_cache):
    again = build_firmware(cache=fw_cache)
    assert again.cached and again.elf == firmware.elf
    other = build_firmware(with_value(BoardParams(), "brain.threshold_c", 45.0), cache=fw_cache)
    assert other.content_hash != firmware.content_hash


def test_missing_toolchain_says_how_to_install(monkeypatch):
    monkeypatch.setattr(build_mod.shutil, "which", lambda name: None)
    with pytest.raises(ToolchainError, match="apt-get install gcc-avr"):
        build_mod.find_toolchain()


def test_cli_firmware_build_json(capsys, monkeypatch, fw_cache):
    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    assert main(["firmware", "build", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["flash_bytes"] <= report["flash_max_bytes"] == NANO_FLASH_BYTES
    assert report["elf"].endswith("reflex_gripper.elf")


def test_cli_config_check(capsys):
    assert main(["firmware", "config", "--check"]) == 0
    assert "up to date" in capsys.readouterr().out


def test_plain_simavr_prints_banner(firmware):
    proc = subprocess.Popen(["simavr", "-m", "atmega328p", "-f", "16000000", str(firmware.elf)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        seen = []
        for line in proc.stdout:  # blocks on the program's output, not on a clock
            seen.append(line)
            if "reflex_gripper" in line:
                break
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()
    assert any("# reflex_gripper 1.0.0" in s for s in seen), seen
