"""Fixtures for the firmware/simavr tests: one real avr-gcc build per session."""

from __future__ import annotations

import pytest

from reflexsim.mcu.build import BuildResult, build_firmware
from reflexsim.mcu.simavr import Mcu


@pytest.fixture(scope="session")
def fw_cache(tmp_path_factory) -> object:
    """A fresh cache folder, so the session really compiles the sketch once."""
    return tmp_path_factory.mktemp("reflexsim-cache")


@pytest.fixture(scope="session")
def firmware(fw_cache) -> BuildResult:
    """The sketch built with the committed (default) config header."""
    return build_firmware(cache=fw_cache)


@pytest.fixture()
def mcu(firmware) -> Mcu:
    """A freshly reset ATmega328P running the firmware (5 V supply and AVCC)."""
    return Mcu(firmware.elf)


def run_until_text(m: Mcu, needle: str, t_max_s: float) -> str:
    """Run ``m`` (stopping at each UART byte) until its output has a whole line containing
    ``needle``."""
    text = ""
    while needle not in text or "\n" not in text[text.index(needle):]:
        if m.t_s >= t_max_s:
            raise AssertionError(f"{needle!r} not seen by t = {t_max_s} s; got {text!r}")
        m.run_until(t_max_s, stop_on_uart=True)
        text += m.take_uart_text()
    return text
