"""Netlist templates: the ``.param`` defaults at the top of each file, overridden from params.

A netlist's parameters are named ``<section>_<field>`` after :class:`~reflexsim.params.BoardParams`
(``timer555_r_timing_ohm``); booleans become 1/0 and choices their index in the declared
choices (``hbridge_style``: 0 mosfet, 1 l298). Names starting ``tb_`` are the testbench
stimulus. Only finite numbers ever reach a netlist: every value is checked and formatted here,
before any text is handed to ngspice (a ``.control`` block could run shell commands).
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path

from ..params import BoardParams
from ..resources import data_dir
from ..validation import ParameterError, spec_of

__all__ = ["NETLIST_DIR", "netlist_path", "netlist_params", "board_values", "format_number",
           "render", "PARAM_NAME"]

#: Folder of the shipped netlists (``netlists/`` at the project root).
NETLIST_DIR = data_dir("netlists")  # the wheel's copy or the checkout's

#: A parameter name reflexsim may set: lower-case identifier.
PARAM_NAME = re.compile(r"[a-z][a-z0-9_]*\Z")

_PARAM_LINE = re.compile(r"^\.param\s+([A-Za-z_][A-Za-z0-9_]*)\s*=\s*([-+0-9.eE]+)\s*$",
                         re.MULTILINE)
_INCLUDE_LINE = re.compile(r"^(\.include\s+)(\S+)\s*$", re.MULTILINE | re.IGNORECASE)


def netlist_path(name: str | Path) -> Path:
    """Path of a shipped netlist by stem (``"ne555"``) or any existing ``.cir`` path."""
    p = Path(name)
    if p.suffix == ".cir" and p.exists():
        return p.resolve()
    cand = NETLIST_DIR / f"{p.stem}.cir"
    if not cand.exists():
        known = ", ".join(sorted(x.stem for x in NETLIST_DIR.glob("*.cir")))
        raise ParameterError("netlist", str(name), f"no such netlist; shipped: {known}")
    return cand


def netlist_params(text: str) -> dict[str, str]:
    """The literal ``.param name = <number>`` lines of a netlist (name → value text); derived
    ``{expression}`` parameters are not settable."""
    return {m.group(1): m.group(2) for m in _PARAM_LINE.finditer(text)}


def format_number(name: str, value: object) -> str:
    """Netlist text of one parameter value; anything but a finite real number is rejected.

    Raises
    ------
    ParameterError
        ``value`` is not an int/float (bools, strings, None, arrays …) or not finite.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(name, value, "netlist parameters must be finite numbers")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(name, value, "netlist parameters must be finite numbers")
    return repr(v)  # digits, '.', 'e', '-' only: nothing ngspice could read as a command


def board_values(board: BoardParams) -> dict[str, float]:
    """Every board parameter as a netlist number, keyed ``<section>_<field>``."""
    out: dict[str, float] = {}
    for sf in fields(board):
        part = getattr(board, sf.name)
        for pf in fields(part):
            spec = spec_of(pf)
            v = getattr(part, pf.name)
            if spec is not None and spec.kind == "choice":
                v = float(spec.choices.index(v))
            elif isinstance(v, bool):
                v = 1.0 if v else 0.0
            out[f"{sf.name}_{pf.name}"] = float(v)
    return out


def render(netlist: str | Path, board: BoardParams | None = None,
           overrides: Mapping[str, object] | None = None) -> str:
    """Netlist text with its ``.param`` defaults replaced.

    Parameters
    ----------
    netlist : str or Path
        Stem of a shipped netlist or a path to one.
    board : BoardParams, optional
        Source of every ``<section>_<field>`` parameter the netlist declares.
    overrides : mapping, optional
        Further values by parameter name (e.g. ``tb_*`` stimulus); each must be declared by a
        ``.param`` line of the netlist.

    Returns
    -------
    str
        The netlist text, ``.include`` paths made absolute.

    Raises
    ------
    ParameterError
        An override names no declared parameter, or a value is not a finite number.
    """
    path = netlist_path(netlist)
    text = path.read_text(encoding="utf-8")
    declared = netlist_params(text)
    values: dict[str, str] = {}
    if board is not None:
        for k, v in board_values(board).items():
            if k in declared:
                values[k] = format_number(k, v)
    for k, v in (overrides or {}).items():
        if not isinstance(k, str) or not PARAM_NAME.match(k) or k not in declared:
            raise ParameterError(str(k), v, f"not a parameter of {path.name}; it declares: "
                                            + ", ".join(declared))
        values[k] = format_number(k, v)

    def sub_param(m: re.Match[str]) -> str:
        name = m.group(1)
        return f".param {name} = {values[name]}" if name in values else m.group(0)

    def sub_include(m: re.Match[str]) -> str:
        inc = Path(m.group(2))
        return m.group(1) + str(inc if inc.is_absolute() else (path.parent / inc).resolve())

    return _INCLUDE_LINE.sub(sub_include, _PARAM_LINE.sub(sub_param, text))
