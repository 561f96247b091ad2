"""A crashing sketch must not corrupt the host process.

simavr 1.6 logs a data access outside the RAM (a stack overflow, a wild pointer) and flags a
crash, but then performs it: Debian's build writes ``avr->data[addr]`` for any 16-bit
address, up to 62 KiB past its 2 KiB RAM buffer, into the Python heap. A later garbage
collection then met a corrupted list and the interpreter died (a CI run segfaulted in
test_user_sketches). The shim gives the buffers every address an instruction can reach;
these tests run the real crashing sketches, and once under valgrind's memcheck, which names
any access outside a heap block.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from reflexsim.mcu.build import build_firmware
from reflexsim.mcu.simavr import FirmwareCrashed, Mcu

SKETCHES = Path(__file__).resolve().parent / "data" / "sketches"
#: Every address an AVR data access can name (16 bits), and every flash byte a 16-bit word
#: address reaches (ijmp, lpm) plus one 32-bit opcode.
DATA_SPAN, FLASH_SPAN = 0x10000, 0x20000 + 4
#: Where wild_write stores its byte (tests/mcu/data/sketches/wild_write).
WILD_ADDR, WILD_BYTE = 0xF00D, 0x5A
#: A reading far above the sketches' trip code (600): 4.5 V of 5 V is code 921.
HOT_V = 4.5


def crash(elf: Path) -> Mcu:
    m = Mcu(elf)
    m.set_adc(0, HOT_V)
    with pytest.raises(FirmwareCrashed):
        m.run_until(0.5)
    return m


def test_the_buffers_hold_every_reachable_address(mcu):
    data, flash = mcu.buffer_bytes
    assert data >= DATA_SPAN and flash >= FLASH_SPAN


def test_a_wild_write_crashes_and_lands_in_the_simulators_memory(fw_cache):
    m = crash(build_firmware(cache=fw_cache, sketch_dir=SKETCHES / "wild_write").elf)
    assert "invalid write address" in m.log().lower(), m.log()
    assert m.read_io(WILD_ADDR) == WILD_BYTE


_SCRIPT = textwrap.dedent("""
    import gc, sys
    from reflexsim.mcu.simavr import FirmwareCrashed, Mcu
    for elf in sys.argv[1:]:
        m = Mcu(elf)
        m.set_adc(0, {hot})
        try:
            m.run_until(0.5)
        except FirmwareCrashed:
            pass
        else:
            sys.exit("no crash: " + elf)
        del m
        gc.collect()
    """).format(hot=HOT_V)


def test_crashing_sketches_touch_no_memory_outside_the_simulator(fw_cache, tmp_path):
    """Under memcheck, the stack overflow, the wild write and the runaway PC raise no invalid
    access from libsimavr or the shim (the Python interpreter's own reports are not ours to
    judge)."""
    assert shutil.which("valgrind"), "valgrind is missing: `make system-packages` installs it"
    elves = [str(build_firmware(cache=fw_cache, sketch_dir=SKETCHES / name).elf)
             for name in ("crash_stack", "wild_write", "null_call")]
    log = tmp_path / "memcheck.log"
    env = dict(os.environ, PYTHONMALLOC="malloc")
    proc = subprocess.run(["valgrind", "--tool=memcheck", "--num-callers=12",
                           f"--log-file={log}", sys.executable, "-c", _SCRIPT, *elves],
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    reports = memcheck_reports(log.read_text())
    assert reports, "memcheck wrote no report (did it run?)"
    ours = [r for r in reports if r[0].startswith("Invalid")
            and any("libsimavr" in line or "_reflexsim_simavr" in line for line in r)]
    assert not ours, "\n\n".join("\n".join(r) for r in ours[:5])


def memcheck_reports(text: str) -> list[list[str]]:
    """valgrind's log as blocks of lines (its ``==pid==`` prefix cut), one per report."""
    blocks: list[list[str]] = [[]]
    for line in text.splitlines():
        body = line.split("== ", 1)[1] if line.startswith("==") and "== " in line else line
        if body.strip():
            blocks[-1].append(body.strip())
        elif blocks[-1]:
            blocks.append([])
    return [b for b in blocks if b]
