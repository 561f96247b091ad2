"""``reflexsim serve``: an emulated gripper Nano on a pseudo-terminal or a TCP socket."""

from __future__ import annotations

import argparse
import sys

from ..errors import ParameterError, UserError
from .checks import PORT_MAX, number
from .options import board_from_args, common, path_text

__all__ = ["register"]


def _check_host(host: str) -> None:
    """``--host`` is an address this machine can listen on, checked before the firmware is
    built (an empty host would silently mean every interface)."""
    import socket

    if not host.strip():
        raise UserError(f"--host {host!r}: give an address to listen on (127.0.0.1 for this "
                        "machine only, 0.0.0.0 for every interface)")
    try:
        socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (OSError, UnicodeError, ValueError, TypeError) as exc:
        raise UserError(f"--host {host!r}: not an address to listen on "
                        f"({getattr(exc, 'strerror', None) or exc})") from None


def _serve(args: argparse.Namespace) -> int:
    from ..mcu.serve import (
        EmulatedNano,
        PtyPort,
        Scenario,
        TcpPort,
        check_scenario_value,
        scenario_board,
        serve,
    )
    from .checks import check_writable
    from .firmware import elf_for

    if args.tcp is not None:
        _check_host(args.host)
    board = board_from_args(args)
    sc = board.scenario
    flags = {"object_temp_c": "--object-temp", "ambient_c": "--ambient",
             "contact_delay_s": "--contact-delay"}
    values = {"object_temp_c": sc.object_temp_c if args.object_temp is None
              else args.object_temp,
              "ambient_c": sc.ambient_c if args.ambient is None else args.ambient,
              "contact_delay_s": sc.contact_s if args.contact_delay is None
              else args.contact_delay}
    for name, v in values.items():  # the same rules as the control lines, named by flag
        try:
            check_scenario_value(name, v)
        except ParameterError as exc:
            raise UserError(f"{flags[name]}: {exc.message}") from None
    scenario = Scenario(**values, grip_places=not args.no_grip_places)
    scenario_board(board, scenario)  # cross-part rules (an ambient above the trip level)
    if args.events:
        check_writable(args.events, "--events")
    elf = elf_for(args, board)
    nano = EmulatedNano(board, elf, scenario)
    if args.place_now:
        nano.place()
    try:
        port = PtyPort() if args.pty else TcpPort(args.tcp, args.host)
    except OSError as exc:
        raise UserError(f"cannot open the {'pty' if args.pty else 'TCP port'}: {exc}") from None
    control = None if args.no_control else sys.stdin
    code = serve(nano, port, fast=args.fast, speed=args.speed, duration_s=args.duration,
                 control=control, events_path=args.events, quit_on_eof=args.quit_on_eof)
    if args.events and code == 0:
        print(f"wrote {args.events}", file=sys.stderr)
    return code


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``serve`` command."""
    from ..mcu.control import CONTROL_HELP

    p = subparsers.add_parser(
        "serve", help="emulated Nano (firmware in simavr + board) on a pty or TCP port",
        description="Run the reflex_gripper firmware in simavr as the brain of the simulated "
                    "board and expose its UART as a serial port. The first output line is the "
                    "port: a pty path, or socket://HOST:PORT for pyserial. The firmware's GRIP "
                    "places the object (thermal contact after --contact-delay).",
        epilog=CONTROL_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--pty", action="store_true", help="expose the UART as a pseudo-terminal")
    g.add_argument("--tcp", type=number("", 0, PORT_MAX, integer=True), metavar="PORT",
                   help="expose the UART on a TCP port (0: any free port)")
    p.add_argument("--host", default="127.0.0.1", help="TCP address to listen on")
    p.add_argument("--fast", action="store_true",
                   help="run as fast as possible instead of pacing to the wall clock")
    p.add_argument("--speed", type=number("x real time", 0.0, 1e6, lo_open=True), default=1.0,
                   help="pace to this multiple of real time (default 1)")
    p.add_argument("--duration", type=number("s", 0.0, 1e7, lo_open=True, allow_inf=True),
                   default=float("inf"), metavar="S",
                   help="stop after S simulated seconds (default: run until signalled)")
    common(p, params_help="board TOML")
    from .firmware import add_firmware_options

    add_firmware_options(p)
    p.add_argument("--object-temp", type=float, metavar="DEGC",
                   help="object temperature (default scenario.object_temp_c)")
    p.add_argument("--ambient", type=float, metavar="DEGC",
                   help="ambient temperature (default scenario.ambient_c)")
    p.add_argument("--contact-delay", type=float, metavar="S",
                   help="GRIP to thermal contact (default scenario.contact_s)")
    p.add_argument("--no-grip-places", action="store_true",
                   help="GRIP does not place the object (use the 'place' control line)")
    p.add_argument("--place-now", action="store_true", help="place an object at start")
    p.add_argument("--events", metavar="FILE.jsonl", type=path_text,
                   help="stream the board's and firmware's events (all sessions) there as "
                        "JSON Lines, flushed as they come (a killed serve keeps them)")
    p.add_argument("--no-control", action="store_true", help="do not read control lines "
                                                             "from stdin")
    p.add_argument("--quit-on-eof", action="store_true",
                   help="stop when stdin (the control input) ends, e.g. when the program "
                        "that started the serve through a pipe exits")
    p.set_defaults(handler=_serve)
