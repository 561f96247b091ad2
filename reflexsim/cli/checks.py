"""Checks the command-line faces share: numbers with a unit and a range, output paths that
must be writable before any work starts, and work-size estimates that are refused or
confirmed.

Every failure is a :class:`~reflexsim.cli.UserError` (or an ``argparse`` type error) whose one
line names the option, its unit and the allowed range; the CLI exits with status 2.
"""

from __future__ import annotations

import argparse
import math
import os
import stat
import sys
from collections.abc import Callable
from pathlib import Path

from ..errors import UserError

__all__ = [
    "number",
    "check_writable",
    "check_writable_dir",
    "check_work",
    "SEED_MAX",
    "PORT_MAX",
]

#: numpy's ``default_rng`` takes any non-negative integer; 2⁶⁴ − 1 keeps seeds printable in
#: JSON and CSV without loss.
SEED_MAX = 2**64 - 1
#: TCP ports are 16-bit.
PORT_MAX = 65535


def _range_text(lo: float, hi: float, lo_open: bool, hi_open: bool, unit: str) -> str:
    if lo == -math.inf and hi == math.inf:
        return f"any finite number ({unit})" if unit else "any finite number"
    left, right = "(" if lo_open else "[", ")" if hi_open else "]"
    return f"{left}{_fmt(lo)}, {_fmt(hi)}{right} {unit}".rstrip()


def _fmt(x: float) -> str:
    """Integers in full (a seed's 2**64 - 1), other numbers short."""
    return str(x) if isinstance(x, int) else f"{x:g}"


def number(unit: str, lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False,
           hi_open: bool = False, integer: bool = False,
           allow_inf: bool = False) -> Callable[[str], float | int]:
    """An ``argparse`` ``type=`` that accepts a finite number (an integer if ``integer``)
    in ``lo..hi`` (``unit``), and says so in one line otherwise.

    ``allow_inf`` also accepts ``inf`` as the upper end (e.g. "run until signalled")."""
    rng = _range_text(lo, hi, lo_open, hi_open, unit)

    def parse(text: str) -> float | int:
        try:
            v: float | int = int(text) if integer else float(text)
        except ValueError:
            if integer:
                try:
                    f = float(text)
                except ValueError:
                    f = math.nan
                if math.isfinite(f) and f.is_integer():
                    v = int(f)
                else:
                    raise argparse.ArgumentTypeError(
                        f"{text[:40]!r} is not a whole number; allowed {rng}") from None
            else:
                raise argparse.ArgumentTypeError(
                    f"{text[:40]!r} is not a number in {unit}; allowed {rng}") from None
        if isinstance(v, float) and not math.isfinite(v) and not (allow_inf and v == math.inf):
            raise argparse.ArgumentTypeError(f"{text[:40]!r} is not finite; allowed {rng}")
        below = v <= lo if lo_open else v < lo
        above = v >= hi if hi_open else v > hi
        if below or above:
            shown = (f"{v:g}" if isinstance(v, float) else str(v) if abs(v) < 10**20
                     else f"<{len(str(abs(v)))}-digit integer>")
            raise argparse.ArgumentTypeError(
                f"{shown}{' ' + unit if unit else ''} is outside the allowed range {rng}")
        return v

    parse.__name__ = "integer" if integer else "number"
    return parse


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_writable(path: str | os.PathLike, option: str) -> Path:
    """``path`` as a :class:`~pathlib.Path` if a file can be written there now.

    The folder must exist and be writable, and ``path`` must not be a folder. Checked before
    the work starts, so a long run is never lost to a typo in an output path.

    Raises
    ------
    UserError
        Naming ``option`` and what is wrong.
    """
    p = Path(path)
    if str(path) == "" or p.name == "":
        raise UserError(f"{option} {str(path)!r}: needs a file name")
    if p.is_dir():
        raise UserError(f"{option} {p}: is a directory, expected a file name")
    if p.is_symlink() and not p.exists():
        raise UserError(f"{option} {p}: is a symbolic link to {os.readlink(p)}, which does "
                        "not exist")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        if parent.exists():  # "file.txt/out.csv"
            raise UserError(f"{option} {p}: {parent} is a file, not a directory")
        raise UserError(f"{option} {p}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise UserError(f"{option} {p}: not writable")
    if p.exists() and not stat.S_ISREG(p.stat().st_mode) and not _is_std_stream(p):
        raise UserError(f"{option} {p}: not a regular file")
    _try_open(p, option)
    return p


def _try_open(p: Path, option: str) -> None:
    """Open ``p`` for writing the way the system will (permission bits say nothing for root,
    read-only mounts, /proc or /sys): an existing file without truncating it, a new one
    created and removed again."""
    created = not p.exists()
    try:
        fd = os.open(p, os.O_WRONLY | (os.O_CREAT | os.O_EXCL if created else 0), 0o644)
        os.close(fd)
        if created:
            os.unlink(p)
    except OSError as exc:
        raise UserError(f"{option} {p}: cannot write it: {exc.strerror or exc}") from None


def _is_std_stream(p: Path) -> bool:
    """``/dev/stdout`` and friends are character devices users write to on purpose."""
    return str(p) in ("/dev/stdout", "/dev/stderr", "/dev/null")


def check_writable_dir(path: str | os.PathLike, option: str) -> Path:
    """``path`` as a folder that exists (or can be made) and is writable; made now."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UserError(f"{option} {p}: exists and is not a directory")
    base = _nearest_existing(p)
    if not base.is_dir():
        raise UserError(f"{option} {p}: {base} is not a directory")
    if not os.access(base, os.W_OK | os.X_OK):
        raise UserError(f"{option} {p}: {base} is not writable")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"{option} {p}: cannot create it: {exc.strerror or exc}") from None
    try:  # a file in it, as the command will write (root, read-only mounts, /proc)
        import tempfile

        fd, probe = tempfile.mkstemp(dir=p, prefix=".reflexsim-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UserError(f"{option} {p}: cannot write files into it: "
                        f"{exc.strerror or exc}") from None
    return p


def check_work(what: str, seconds: float, nbytes: float, *, max_seconds: float,
               max_bytes: float, confirm: Callable[[str], bool] | None = None) -> None:
    """Refuse (or ask to confirm) work whose estimate exceeds the limits.

    Parameters
    ----------
    what : str
        The work, for the message (e.g. ``"montecarlo --n 100000000"``).
    seconds, nbytes : float
        Estimated wall time (s) and peak memory (bytes).
    max_seconds, max_bytes : float
        Limits: above ``max_bytes`` the work is refused (it cannot fit); above
        ``max_seconds`` it is refused unless ``confirm`` (given the message) says yes.
    confirm : callable, optional
        Asked when only the time limit is exceeded; default: ask on a terminal, refuse
        otherwise.

    Raises
    ------
    UserError
        The estimate, the limit and how to make the work smaller.
    """
    est = f"{what}: estimated {seconds:.3g} s and {nbytes / 2**20:.4g} MiB"
    if nbytes > max_bytes:
        raise UserError(f"{est}, more than the {max_bytes / 2**20:.4g} MiB this machine can "
                        "give it; make the run smaller")
    if seconds > max_seconds:
        ask = confirm if confirm is not None else _ask_terminal
        if not ask(f"{est} (over {max_seconds:g} s). Continue? [y/N] "):
            raise UserError(f"{est}, more than {max_seconds:g} s; refused (make the run "
                            "smaller, or confirm on a terminal)")


def _ask_terminal(prompt: str) -> bool:
    if not (sys.stdin.isatty() and sys.stderr.isatty()):
        return False
    print(prompt, end="", file=sys.stderr, flush=True)
    try:
        return sys.stdin.readline().strip().lower() in ("y", "yes")
    except (OSError, KeyboardInterrupt):
        return False
