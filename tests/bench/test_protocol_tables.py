"""The firmware against the tables of its PROTOCOL.md (commands, keys and their ranges), the
line-length, byte and extra-argument rules, and the ranges against the sketch's own header
and :data:`reflexsim.params.FIRMWARE_LIMITS`."""

from __future__ import annotations

import re
import shutil

import pytest

from reflexsim.device import frame, unframe
from reflexsim.mcu.build import BuildError, build_firmware
from reflexsim.mcu.fwconfig import FIRMWARE_DIR
from reflexsim.mcu.simavr import Mcu
from reflexsim.params import FIRMWARE_LIMITS

PROTOCOL = (FIRMWARE_DIR / "PROTOCOL.md").read_text(encoding="utf-8")
HEADER = (FIRMWARE_DIR / "reflex_gripper.h").read_text(encoding="utf-8")
#: Simulated time allowed for one reply (s): a 64-byte line and its reply cross the UART in
#: about 12 ms at 93.5 µs per byte (simavr's 11 bit-times); replies print within 1 ms.
REPLY_WITHIN_S = 0.1
BOOT_S = 0.05
#: The input buffer's documented size (bytes, checksum included).
LINE_MAX = int(re.search(r"line buffer holds (\d+) bytes", PROTOCOL)[1])


def _table(title_regex: str) -> list[list[str]]:
    """Rows (cells stripped) of the first markdown table after a line matching the regex."""
    lines = PROTOCOL.splitlines()
    start = next(i for i, ln in enumerate(lines) if re.search(title_regex, ln))
    rows = []
    for ln in lines[start + 1:]:
        if ln.startswith("|"):
            rows.append([c.strip() for c in ln.strip().strip("|").split("|")])
        elif rows:
            break
    return rows[2:]  # header and separator off


COMMANDS = [(re.sub(r"`", "", r[0]).split()[0], r[0].count("<")) for r in
            _table(r"^## Host → device commands")]
KEYS = _table(r"^Keys \(")
N_WRITABLE = int(re.search(r"`SET` only the first (\w+)", PROTOCOL)[1]
                 .replace("six", "6"))
WRITABLE = [(r[0].strip("`"), *map(int, r[2].split(".."))) for r in KEYS[:N_WRITABLE]]
READ_ONLY = [k.strip(" `") for r in KEYS[N_WRITABLE:] for k in r[0].split(",")]


class Console:
    """The firmware in simavr with a line-oriented host side."""

    def __init__(self, elf) -> None:
        self.m = Mcu(elf)
        self.m.run_until(BOOT_S)
        self.m.take_uart_text()

    def send(self, data: bytes) -> list[str]:
        """Send raw bytes, run until a reply (OK/ERR) arrives; every line seen (unframed)."""
        self.m.uart_send(data)
        t_end = self.m.t_s + REPLY_WITHIN_S
        text = ""
        while not re.search(r"(^|\n)(OK|ERR)[^\n]*\n", text):
            assert self.m.t_s < t_end, f"no reply to {data!r}; got {text!r}"
            self.m.run_until(t_end, stop_on_uart=True)
            text += self.m.take_uart_text()
        return [unframe(ln) for ln in text.split("\r\n") if ln]

    def reply(self, text: str) -> str:
        return next(ln for ln in self.send(frame(text)) if ln.startswith(("OK", "ERR")))


@pytest.fixture()
def console(firmware) -> Console:
    return Console(firmware.elf)


def test_tables_were_read():
    assert {c for c, _ in COMMANDS} >= {"PING", "SET", "GET", "STREAM", "OPEN"}
    assert dict((c, n) for c, n in COMMANDS)["SET"] == 2
    assert len(WRITABLE) == 6 and "stream_hz" in READ_ONLY


def test_ranges_agree_with_header_and_params():
    defines = {m[1]: int(m[2]) for m in
               re.finditer(r"#define RG_(\w+) \(?(-?\d+)\)?", HEADER)}
    table = {k: (lo, hi) for k, lo, hi in WRITABLE}
    for key, (lo, hi) in FIRMWARE_LIMITS.items():
        suffix = "_CX100" if key.endswith("_cx100") else ""  # RG_THRESHOLD_MIN_CX100
        stem = key.upper().removesuffix(suffix)
        assert defines[f"{stem}_MIN{suffix}"] == lo and defines[f"{stem}_MAX{suffix}"] == hi
        if key in table:
            assert table[key] == (lo, hi), key


@pytest.mark.parametrize("key,lo,hi", WRITABLE, ids=[k for k, _, _ in WRITABLE])
def test_set_range_from_table(console, key, lo, hi):
    assert console.reply("SET auto 0") == "OK SET auto 0"  # no motion while probing
    for v in (lo, hi):
        assert console.reply(f"SET {key} {v}") == f"OK SET {key} {v}"
        assert console.reply(f"GET {key}") == f"OK GET {key} {v}"
    for v in (lo - 1, hi + 1, 2**31, -(2**31) - 1):
        assert console.reply(f"SET {key} {v}").startswith("ERR 5 "), v
    assert console.reply(f"GET {key}") == f"OK GET {key} {hi}"


@pytest.mark.parametrize("key", READ_ONLY)
def test_read_only_keys(console, key):
    assert re.fullmatch(rf"OK GET {key} -?\d+", console.reply(f"GET {key}"))
    assert console.reply(f"SET {key} 1").startswith("ERR 5 ")


@pytest.mark.parametrize("cmd,nargs", COMMANDS, ids=[c for c, _ in COMMANDS])
def test_extra_argument_refused_and_does_nothing(console, cmd, nargs):
    args = ["pwm", "1", "2", "3"][:nargs] if cmd in ("SET", "GET") else ["1"] * nargs
    lines = console.send(frame(" ".join([cmd, *args, "9"])))
    assert lines[-1].startswith("ERR 4 "), lines
    assert not any(ln.startswith("EV ") for ln in lines)  # OPEN 1 2 3 does not move
    assert console.reply("STATUS").split()[6] == "drive=1"  # still holding


def test_line_of_exactly_the_buffer_size_runs(console):
    for n, want in ((LINE_MAX, "OK SET pwm 153"), (LINE_MAX + 1, "ERR 2 ")):
        text = "SET" + " " * (n - 3 - len("SET pwm 153")) + " pwm 153"
        line = frame(text)
        assert len(line) - 2 == n  # CR LF not counted
        assert console.reply(text).startswith(want), n


@pytest.mark.parametrize("byte", [0x00, 0x09, 0x1B, 0x7F, 0xFF], ids=lambda b: f"{b:02x}")
def test_non_printable_byte_refused(console, byte):
    text = f"SET pwm 7{chr(byte)} 9 9"
    body = text.encode("latin-1")
    line = body + b"*%02X\r\n" % _xor(body)
    assert console.send(line)[-1].startswith("ERR 7 ")
    assert console.reply("GET pwm") == "OK GET pwm 153"  # not executed


def _xor(data: bytes) -> int:
    s = 0
    for b in data:
        s ^= b
    return s


@pytest.mark.slow
def test_out_of_range_config_fails_the_build(tmp_path):
    """A generated figure the sketch cannot hold stops the build (static_assert), instead
    of the silent truncation to 0 ms that OPEN once had."""
    sketch = tmp_path / "reflex_gripper"
    shutil.copytree(FIRMWARE_DIR, sketch)
    cfg = sketch / "reflex_config.h"
    cfg.write_text(re.sub(r"#define RG_OPEN_TIME_MS \d+", "#define RG_OPEN_TIME_MS 65536",
                          cfg.read_text()))
    with pytest.raises(BuildError, match="brain.open_time_s out of range"):
        build_firmware(None, sketch_dir=sketch, cache=tmp_path / "cache")


def test_status_counts_dropped_bytes(console):
    def drop() -> int:
        return int(re.search(r"rx_drop=(\d+)", console.reply("STATUS"))[1])

    before = drop()
    assert console.send(b"x" * (LINE_MAX + 36) + b"\n")[-1].startswith("ERR 2 ")
    assert drop() == before + 36  # what did not fit the 64-byte buffer
