"""Bring your own sketch: examples/minimal_brain (other pins, another .ino name, a minimal
"open when analogRead exceeds N" loop) builds, races and times as its code implies."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.blocks.thermistor import divider_temperature_c
from reflexsim.cli import main
from reflexsim.mcu.build import BuildError, build_firmware, find_sketch
from reflexsim.mcu.cosim import simulate_cosim
from reflexsim.params import BoardParams, load_toml

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "minimal_brain"
PIN_TOML = EXAMPLE / "board.toml"
#: The sketch's THRESHOLD_CODE: it opens when analogRead() > 700.
THRESHOLD_CODE = 700
ADC_CLOCK_S = 128 / 16e6           # Arduino's ADC prescaler 128 at 16 MHz: 8 µs
#: From the sample-and-hold instant (1.5 ADC clocks after the start) to the result: 11.5
#: ADC clocks of the 13-clock conversion (ATmega328P datasheet, 24.4).
SH_TO_RESULT_S = 11.5 * ADC_CLOCK_S
#: Arduino's Timer0 overflow interrupt (millis(), every 1.024 ms) can fall into any pass of
#: loop(): under 110 cycles with its entry and exit.
TIMER0_ISR_S = 110 / 16e6
#: After the result: analogRead's return, the compare and one digitalWrite (under 160
#: cycles), and perhaps one Timer0 interrupt.
CODE_AFTER_RESULT_S = 160 / 16e6 + TIMER0_ISR_S
#: One pass of loop(): a 13-clock conversion plus under 60 cycles of call, mux set-up and
#: compare (analogRead busy-waits on ADSC), and perhaps one Timer0 interrupt.
LOOP_PERIOD_MAX_S = 13 * ADC_CLOCK_S + 60 / 16e6 + TIMER0_ISR_S
#: Bridge propagation from the command pin to the forward state (DRV8871 t_PD ≈ 1 µs).
BRIDGE_DELAY_MAX_S = 2e-6


@pytest.fixture(scope="module")
def board() -> BoardParams:
    return load_toml(PIN_TOML)


@pytest.fixture(scope="module")
def own_elf(fw_cache, board) -> Path:
    return build_firmware(board, cache=fw_cache, sketch_dir=EXAMPLE).elf


def test_example_declares_other_pins_and_ino_name(board):
    assert find_sketch(EXAMPLE) == "open_when_hot.ino" != f"{EXAMPLE.name}.ino"
    defaults = BoardParams().mcu
    for f in ("cmd1_pin", "cmd2_pin", "reset_n_pin", "q_sense_pin", "thermistor_adc"):
        assert getattr(board.mcu, f) != getattr(defaults, f), f


def test_find_sketch_rules(tmp_path):
    (tmp_path / "a.ino").write_text("void setup(){}\nvoid loop(){}\n")
    assert find_sketch(tmp_path) == "a.ino"
    (tmp_path / "b.ino").write_text("")
    with pytest.raises(BuildError, match="none named"):
        find_sketch(tmp_path)
    (tmp_path / f"{tmp_path.name}.ino").write_text("")
    assert find_sketch(tmp_path) == f"{tmp_path.name}.ino"
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(BuildError, match="no .ino"):
        find_sketch(empty)
    with pytest.raises(BuildError, match="not a folder"):
        find_sketch(tmp_path / "a.ino")


def _intel_hex_data_bytes(path: Path) -> int:
    """Data bytes of an Intel HEX file, each record's checksum verified."""
    n = 0
    lines = path.read_text().split()
    for line in lines:
        assert line.startswith(":")
        raw = bytes.fromhex(line[1:])
        assert sum(raw) % 256 == 0, line  # record checksum: all bytes sum to 0 mod 256
        if raw[3] == 0x00:
            n += raw[0]
    assert lines[-1] == ":00000001FF"  # end-of-file record
    return n


def test_firmware_build_writes_hex_and_avrdude_line(fw_cache, monkeypatch, capsys):
    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    assert main(["firmware", "build", "--sketch", str(EXAMPLE), "--params", str(PIN_TOML),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    hex_path = Path(out["hex"])
    assert out["sketch"] == "open_when_hot" and hex_path.name == "open_when_hot.hex"
    # The HEX holds the flash image: .text + .data, what avr-size reported.
    assert _intel_hex_data_bytes(hex_path) == out["flash_bytes"]
    assert out["avrdude"].startswith("avrdude -p atmega328p -c arduino -P /dev/ttyUSB0")
    assert f"flash:w:{hex_path}:i" in out["avrdude"]


def _check_opens_on_first_sample_above_code(elf: Path, board: BoardParams) -> None:
    p = replace(board, hbridge=replace(board.hbridge, override_enabled=False))
    res, brain = simulate_cosim(p, elf=elf, record=False, stop_kinds=("release.clear",))
    v = p.supply.logic_v
    # code > 700 first at V = 701 · V_ref / 1024 (datasheet code = floor(V · 1024 / V_ref)).
    t_star = float(divider_temperature_c((THRESHOLD_CODE + 1) * v / 1024, v,
                                         p.comparator.bias_current_a, p.thermistor))
    samples = list(zip(brain._temp_t, brain._temp_c, strict=True))
    k = next(i for i, (_, temp) in enumerate(samples) if temp >= t_star)
    assert samples[k - 1][1] < t_star <= samples[k][1]
    periods = [b[0] - a[0] for a, b in zip(samples[1:k], samples[2:k + 1], strict=True)]
    assert max(periods) <= LOOP_PERIOD_MAX_S  # a tight analogRead loop
    t_open = brain.first_open_cmd_s
    assert SH_TO_RESULT_S <= t_open - samples[k][0] <= SH_TO_RESULT_S + CODE_AFTER_RESULT_S
    detect = res.events.first("brain.detect")
    assert detect.data["from_pins"] is True and detect.t_s == t_open
    drive = next(e for e in res.events.of_kind("bridge.state")
                 if e.t_s >= t_open and e.data.get("state") == "forward")
    assert drive.t_s - t_open <= BRIDGE_DELAY_MAX_S
    assert res.events.first("release.clear", after_s=t_open) is not None


def test_sketch_opens_on_the_first_sample_above_its_code(own_elf, board):
    _check_opens_on_first_sample_above_code(own_elf, board)


# Away from the defaults: other objects and rooms heat the bead at other rates, so the
# crossing falls at another phase of the sketch's loop; the code's timing must hold at each.
# (Three co-simulations of ~1 s each; derandomized so the suite is deterministic.)
@settings(max_examples=3, deadline=None, derandomize=True)
@given(object_c=st.floats(60.0, 150.0), ambient_c=st.floats(10.0, 35.0))
def test_sketch_timing_over_scenarios(own_elf, board, object_c, ambient_c):
    sc = replace(board.scenario, object_temp_c=object_c, ambient_c=ambient_c)
    _check_opens_on_first_sample_above_code(own_elf, replace(board, scenario=sc))


def test_race_of_the_own_sketch_on_the_cli(fw_cache, monkeypatch, capsys):
    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    assert main(["race", "--engine", "cosim", "--sketch", str(EXAMPLE), "--params",
                 str(PIN_TOML), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["params"]["mcu.cmd1_pin"] == "D9"
    r, b = out["reflex"], out["brain"]
    assert b["release_s"] is not None and b["trip_s"] > r["trip_s"]
    # Both paths drive the bridge fully forward (no PWM) from the same brake hold, so the
    # fingers move identically: the motion speed-up is 1 to the engine's event precision.
    assert out["speedup_motion"] == pytest.approx(1.0, abs=1e-6)
    # The same firmware handed over as an ELF races identically (the emulation is exact).
    elf = build_firmware(load_toml(PIN_TOML), cache=fw_cache, sketch_dir=EXAMPLE).elf
    assert main(["race", "--engine", "cosim", "--elf", str(elf), "--params", str(PIN_TOML),
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == out


def test_pin_map_decides_the_wiring(own_elf, fw_cache):
    """The same ELF with the project's pin map ([mcu] defaults): its bridge pins are not wired,
    so the brain never opens."""
    base = BoardParams()
    p = replace(base, hbridge=replace(base.hbridge, override_enabled=False),
                scenario=replace(base.scenario, duration_s=1.2))
    res, brain = simulate_cosim(p, elf=own_elf, record=False)
    assert brain.first_open_cmd_s is None and not res.events.has("brain.detect")
    assert all(e.data.get("state") != "forward" for e in res.events.of_kind("bridge.state"))
    # ... and the run says so: each mapped output the sketch never drives, with the pins it
    # does drive (D8, D9, D10: examples/minimal_brain/board.toml).
    warnings = brain.pin_map_warnings()
    assert [w.split(",")[0] for w in warnings] == [
        f"the firmware never makes {pin} an output" for pin in ("D5", "D6", "D7")]
    assert all("it makes D8, D9, D10 outputs" in w for w in warnings), warnings
    # With its own pin map nothing is left unwired.
    _, own = simulate_cosim(replace(load_toml(PIN_TOML), scenario=p.scenario), elf=own_elf,
                            record=False)
    assert own.pin_map_warnings() == []


def test_firmware_build_of_a_prebuilt_elf(own_elf, fw_cache, monkeypatch, capsys, tmp_path):
    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    assert main(["firmware", "build", "--elf", str(own_elf), "--json", "--output-dir",
                 str(tmp_path / "out")]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    # objcopy of the same ELF: the HEX the sketch build wrote beside it, byte for byte.
    assert Path(out["hex"]).read_bytes() == own_elf.with_suffix(".hex").read_bytes()
    assert Path(out["hex"]).parent == tmp_path / "out"
    assert f"wrote {tmp_path / 'out' / 'open_when_hot.hex'}" in cap.err
    not_elf = tmp_path / "x.elf"
    not_elf.write_bytes(b"\x7fELF" + bytes(60))
    for bad, needle in ((not_elf, "not an AVR ELF"), (tmp_path / "missing.elf", "not found")):
        assert main(["race", "--engine", "cosim", "--elf", str(bad)]) == 2
        err = capsys.readouterr().err
        assert needle in err and err.count("\n") == 1
    assert main(["race", "--sketch", str(EXAMPLE)]) == 2
    assert "need --engine cosim" in capsys.readouterr().err
