"""``reflexsim firmware ...``: build the sketch, generate its config header; the ``--sketch`` /
``--elf`` options other commands share."""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from .options import add_json_option, board_from_args, common, path_text

__all__ = ["register", "add_firmware_options", "firmware_for", "elf_for"]


def _board(args: argparse.Namespace):
    """``None`` (the committed header) unless ``--params`` or ``--set`` is given."""
    if not args.params and not args.set:
        return None
    return board_from_args(args)


def add_firmware_options(p: argparse.ArgumentParser) -> None:
    """``--sketch DIR`` / ``--elf FILE``: the brain's firmware instead of the project's."""
    g = p.add_mutually_exclusive_group()
    g.add_argument("--sketch", metavar="DIR", type=path_text,
                   help="an Arduino sketch folder to build and run as the brain (any .ino "
                        "name; its pins are the [mcu] table of the parameters)")
    g.add_argument("--elf", metavar="FILE", type=path_text,
                   help="a firmware ELF already built for the ATmega328P (16 MHz) to run")


def firmware_for(args: argparse.Namespace, board):
    """The :class:`~reflexsim.mcu.build.BuildResult` that ``--sketch`` / ``--elf`` (or
    neither: the project's sketch) select, built for ``board``."""
    from ..mcu.build import build_firmware, prebuilt_firmware
    from ..mcu.fwconfig import FIRMWARE_DIR

    if getattr(args, "elf", None):
        return prebuilt_firmware(args.elf)
    sketch = getattr(args, "sketch", None)
    return build_firmware(board, sketch_dir=Path(sketch) if sketch else FIRMWARE_DIR,
                          force=getattr(args, "force", False))


def elf_for(args: argparse.Namespace, board) -> Path:
    """The ELF path of :func:`firmware_for` (what ``race --engine cosim`` and ``serve`` run)."""
    return firmware_for(args, board).elf


def _build(args: argparse.Namespace) -> int:
    from ..mcu.build import NANO_FLASH_BYTES, NANO_RAM_BYTES, avrdude_command
    from ..params import BoardParams

    board = _board(args)
    if args.output_dir:
        from .checks import check_writable_dir

        check_writable_dir(args.output_dir, "--output-dir")  # before the build
    if board is None and args.sketch:
        board = BoardParams()  # another sketch gets the generated header of the defaults
    res = firmware_for(args, board)
    elf, hex_path = res.elf, res.hex
    if args.output_dir:
        out = Path(args.output_dir)
        out.mkdir(parents=True, exist_ok=True)
        elf = Path(shutil.copy2(res.elf, out / res.elf.name))
        hex_path = Path(shutil.copy2(res.hex, out / res.hex.name))
        print(f"wrote {elf}", file=sys.stderr)
        print(f"wrote {hex_path}", file=sys.stderr)
    flash_cmd = avrdude_command(hex_path, args.port)
    for line in res.warnings:
        print(line, file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps({"sketch": res.sketch, "elf": str(elf), "hex": str(hex_path),
                          "avrdude": flash_cmd, "content_hash": res.content_hash,
                          "flash_bytes": res.flash_bytes, "flash_max_bytes": NANO_FLASH_BYTES,
                          "ram_bytes": res.ram_bytes, "ram_max_bytes": NANO_RAM_BYTES,
                          "warnings": list(res.warnings), "cached": res.cached}, indent=2))
        return 0
    print(elf)
    print(f"hex:   {hex_path}")
    print(f"flash: {res.flash_bytes} of {NANO_FLASH_BYTES} bytes "
          f"({100 * res.flash_bytes / NANO_FLASH_BYTES:.1f} %)")
    print(f"RAM:   {res.ram_bytes} of {NANO_RAM_BYTES} bytes "
          f"({100 * res.ram_bytes / NANO_RAM_BYTES:.1f} %) static; the rest is stack")
    print("cached" if res.cached else "built", f"({len(res.warnings)} warning lines)")
    print(f"flash a Nano: {flash_cmd}")
    print("  (Nanos with the old bootloader: -b 57600)")
    return 0


#: Largest config header ``firmware config --check`` reads (bytes): the generated one is
#: a few KiB.
HEADER_MAX_BYTES = 1 << 20


def _read_header(path: Path) -> str | None:
    """The text of the header ``firmware config --check`` compares, or None if there is
    none; a folder, FIFO, device, huge or non-UTF-8 file is a one-line error."""
    from ..errors import UnreadableFileError, UserError
    from ..files import read_regular_file

    try:
        data = read_regular_file(path, HEADER_MAX_BYTES, "the header file")
    except UnreadableFileError as exc:
        if exc.kind == "missing":
            return None
        raise UserError(f"--output {path}: {exc.reason}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UserError(f"--output {path}: not UTF-8 text (byte {exc.start}), so not the "
                        "generated header; `reflexsim firmware config --write` replaces "
                        "it") from None


def _config(args: argparse.Namespace) -> int:
    from ..errors import UserError
    from ..mcu.fwconfig import CONFIG_HEADER, render_config_header
    from ..params import BoardParams

    text = render_config_header(_board(args) or BoardParams())
    target = Path(args.output) if args.output else CONFIG_HEADER
    if args.check:
        current = _read_header(target)
        if current is None:
            raise UserError(f"{target} does not exist; run `reflexsim firmware config "
                            "--write` (or --output FILE) to generate it")
        if current != text:
            raise UserError(f"{target} is out of date; run `reflexsim firmware config --write`")
        print(f"{target} is up to date")
    elif args.write or args.output:
        from .checks import check_writable

        check_writable(target, "--output")
        target.write_text(text, encoding="utf-8")
        print(f"wrote {target}", file=sys.stderr)
    else:
        print(text, end="")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``firmware`` command group."""
    p = subparsers.add_parser("firmware", help="build the Arduino sketch, generate its config",
                              description="The reflex_gripper Arduino sketch (the brain).")
    common(p, board=False)
    sub = p.add_subparsers(dest="firmware_command", metavar="ACTION")
    sub.required = True

    b = sub.add_parser("build", help="compile the sketch with avr-gcc (cached ELF and HEX)",
                       description="Compile firmware/reflex_gripper (or --sketch DIR) for the "
                                   "Arduino Nano (ATmega328P, 16 MHz) against Debian's Arduino "
                                   "core; print the ELF and HEX paths, a flash/RAM report and "
                                   "the avrdude command that flashes a Nano.")
    common(b, params_help="board TOML; generates the config header from it instead of the "
                          "committed one")
    add_firmware_options(b)
    b.add_argument("--output-dir", metavar="DIR", type=path_text,
                   help="also copy the ELF and HEX into DIR")
    b.add_argument("--port", default="/dev/ttyUSB0", type=path_text,
                   help="serial port in the printed avrdude command (default /dev/ttyUSB0)")
    b.add_argument("--force", action="store_true", help="rebuild even if cached")
    add_json_option(b, "print the report as JSON")
    b.set_defaults(handler=_build)

    c = sub.add_parser("config", help="generate reflex_config.h from the board parameters",
                       description="Print, write or check the sketch's generated config header.")
    common(c, params_help="board TOML (default: built-in defaults)")
    g = c.add_mutually_exclusive_group()
    g.add_argument("--write", action="store_true", help="write the header into the sketch")
    g.add_argument("--check", action="store_true", help="fail if the header is out of date")
    c.add_argument("--output", metavar="FILE", type=path_text,
                   help="header path (default: the sketch's)")
    c.set_defaults(handler=_config)
