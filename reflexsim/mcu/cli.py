"""``reflexsim firmware ...``: build the sketch, generate its config header."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..params import BoardParams, load_toml

__all__ = ["register"]


def _board(args: argparse.Namespace) -> BoardParams | None:
    return load_toml(args.params) if args.params else None


def _build(args: argparse.Namespace) -> int:
    from .build import NANO_FLASH_BYTES, NANO_RAM_BYTES, build_firmware

    res = build_firmware(_board(args), force=args.force)
    for line in res.warnings:
        print(line)
    if args.json:
        print(json.dumps({"elf": str(res.elf), "content_hash": res.content_hash,
                          "flash_bytes": res.flash_bytes, "flash_max_bytes": NANO_FLASH_BYTES,
                          "ram_bytes": res.ram_bytes, "ram_max_bytes": NANO_RAM_BYTES,
                          "warnings": list(res.warnings), "cached": res.cached}, indent=2))
        return 0
    print(res.elf)
    print(f"flash: {res.flash_bytes} of {NANO_FLASH_BYTES} bytes "
          f"({100 * res.flash_bytes / NANO_FLASH_BYTES:.1f} %)")
    print(f"RAM:   {res.ram_bytes} of {NANO_RAM_BYTES} bytes "
          f"({100 * res.ram_bytes / NANO_RAM_BYTES:.1f} %) static; the rest is stack")
    print("cached" if res.cached else "built", f"({len(res.warnings)} warning lines)")
    return 0


def _config(args: argparse.Namespace) -> int:
    from ..cli import UserError
    from .fwconfig import CONFIG_HEADER, render_config_header

    text = render_config_header(_board(args) or BoardParams())
    target = Path(args.output) if args.output else CONFIG_HEADER
    if args.check:
        current = target.read_text(encoding="utf-8") if target.is_file() else ""
        if current != text:
            raise UserError(f"{target} is out of date; run `reflexsim firmware config --write`")
        print(f"{target} is up to date")
    elif args.write:
        from ..cli_checks import check_writable

        check_writable(target, "--output")
        target.write_text(text, encoding="utf-8")
        print(target)
    else:
        print(text, end="")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``firmware`` command group."""
    p = subparsers.add_parser("firmware", help="build the Arduino sketch, generate its config",
                              description="The reflex_gripper Arduino sketch (the brain).")
    sub = p.add_subparsers(dest="firmware_command", metavar="ACTION")
    sub.required = True

    b = sub.add_parser("build", help="compile the sketch with avr-gcc (cached ELF)",
                       description="Compile firmware/reflex_gripper for the Arduino Nano "
                                   "(ATmega328P, 16 MHz) against Debian's Arduino core; print "
                                   "the ELF path and a flash/RAM report.")
    b.add_argument("--params", metavar="FILE", help="board TOML; generates the config header "
                                                    "from it instead of the committed one")
    b.add_argument("--force", action="store_true", help="rebuild even if cached")
    b.add_argument("--json", action="store_true", help="print the report as JSON")
    b.set_defaults(handler=_build)

    c = sub.add_parser("config", help="generate reflex_config.h from the board parameters",
                       description="Print, write or check the sketch's generated config header.")
    c.add_argument("--params", metavar="FILE", help="board TOML (default: built-in defaults)")
    g = c.add_mutually_exclusive_group()
    g.add_argument("--write", action="store_true", help="write the header into the sketch")
    g.add_argument("--check", action="store_true", help="fail if the header is out of date")
    c.add_argument("--output", metavar="FILE", help="header path (default: the sketch's)")
    c.set_defaults(handler=_config)
