"""``mcu/`` depends only downward, and the core's firmware model does not need ``mcu/``."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: Modules above ``mcu/`` (they may use it; it must not import them).
ABOVE_MCU = ("reflexsim.race", "reflexsim.cli", "reflexsim.tuning", "reflexsim.montecarlo",
             "reflexsim.sweep", "reflexsim.plot", "reflexsim.learn", "reflexsim.spice")


def _imported_by(module: str, then: str = "") -> list[str]:
    code = (f"import sys, json, {module}; {then}"
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('reflexsim'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)


@pytest.mark.parametrize("module", ["reflexsim.mcu.cosim", "reflexsim.mcu.serve",
                                    "reflexsim.mcu.fwconfig", "reflexsim.mcu.vcd"])
def test_mcu_imports_nothing_above_it(module):
    loaded = _imported_by(module)
    assert module in loaded
    above = [m for m in loaded if m.startswith(ABOVE_MCU)]
    assert not above, f"{module} pulls in {above}"


def test_brain_does_not_import_mcu():
    # The firmware's arithmetic is imported where it is used: compute with it.
    loaded = _imported_by("reflexsim.brain", "from reflexsim.params import BoardParams; "
                          "reflexsim.brain.firmware_constants(BoardParams()); ")
    assert "reflexsim.firmware_model" in loaded
    assert not [m for m in loaded if m.startswith("reflexsim.mcu")]


def test_fwconfig_uses_the_core_firmware_model():
    from reflexsim import firmware_model
    from reflexsim.mcu import fwconfig

    for name in ("table_temperature_c", "temperature_table_cx100", "rearm_temperature_c",
                 "pwm_value", "TABLE_LEN"):
        assert getattr(fwconfig, name) is getattr(firmware_model, name), name
