"""Netlist templates: the ``.param`` defaults at the top of each file, overridden from params.

A netlist's parameters are named ``<section>_<field>`` after :class:`~reflexsim.params.BoardParams`
(``timer555_r_timing_ohm``); booleans become 1/0 and choices their index in the declared
choices (``hbridge_style``: 0 mosfet, 1 l298). Names starting ``tb_`` are the testbench
stimulus. Only finite numbers ever reach a netlist: every value is checked and formatted here,
before any text is handed to ngspice (a ``.control`` block could run shell commands).

A part's subcircuit takes its figures and its law from the part module, never from a second
copy typed into the netlist:

- a line ``* @part <section>`` marks the next line (an instance ``X…`` or the ``.subckt``
  line itself) whose ``params:`` list is written from ``<section>``'s ``spice_params``
  (:data:`PART_PARAMS`, numbers only);
- a line ``* @law <name>`` marks the next ``.func f(args) {…}``, whose body is written from
  the part module's expression builder (:data:`LAWS`), called with the ``.func``'s argument
  names.

The shipped files hold that text for the default board, so each runs as is in plain
``ngspice -b``; :func:`stale_shipped` lists the files whose text no longer matches the
part modules (a test keeps it empty; ``stale_shipped(write=True)`` rewrites them).
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Callable, Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

from ..blocks import fet_inverter, thermistor
from ..params import BoardParams
from ..resources import data_dir
from ..validation import ParameterError, spec_of

__all__ = ["NETLIST_DIR", "netlist_path", "netlist_params", "board_values", "format_number",
           "render", "inline_includes", "PARAM_NAME", "PART_PARAMS", "LAWS", "fill_parts",
           "stale_shipped"]

#: Folder of the shipped netlists (``netlists/`` at the project root).
NETLIST_DIR = data_dir("netlists")  # the wheel's copy or the checkout's

#: A parameter name reflexsim may set: lower-case identifier.
PARAM_NAME = re.compile(r"[a-z][a-z0-9_]*\Z")

_PARAM_LINE = re.compile(r"^\.param\s+([A-Za-z_][A-Za-z0-9_]*)\s*=\s*([-+0-9.eE]+)\s*$",
                         re.MULTILINE)
#: Parts whose subcircuits take their parameters from the part module: BoardParams section
#: → ``spice_params(part) -> {subcircuit parameter: number}``.
PART_PARAMS: dict[str, Callable[[Any], dict[str, float]]] = {
    "thermistor": thermistor.spice_params, "fet": fet_inverter.spice_params}
#: Laws written into subcircuits as ``.func`` bodies: name → builder of the expression text
#: from the ``.func``'s argument names.
LAWS = {"thermistor.beta_resistance": thermistor.spice_beta_expression,
        "thermistor.sh_inverse_temperature": thermistor.spice_sh_expression,
        "thermistor.inverse_temperature": thermistor.spice_inverse_temperature_expression}
_PART_MARK = re.compile(r"^(\* @part (\w+)[^\n]*\n)([^\n]*?\bparams:)[^\n]*\n((?:\+[^\n]*\n)*)",
                        re.MULTILINE)
_LAW_MARK = re.compile(r"^(\* @law ([\w.]+)[^\n]*\n)(\.func \w+\(([^)]*)\)) \{[^\n]*\}[ \t]*$",
                       re.MULTILINE)
#: What a generated expression may contain: names, numbers, operators, parentheses.
_EXPRESSION = re.compile(r"[A-Za-z0-9_.+\-*/() ]+\Z")
#: Width the generated ``params:`` lines wrap at (``+`` continuation lines).
_WIDTH = 95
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
    try:
        v = float(value)
    except (OverflowError, ValueError, TypeError):  # an int of hundreds of digits
        raise ParameterError(name, f"<{type(value).__name__} beyond the float range>",
                             "netlist parameters must be finite numbers") from None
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


def _params_text(head: str, values: dict[str, float]) -> str:
    """``head`` followed by ``name=number`` pairs, wrapped onto ``+`` lines."""
    lines, line = [], head
    for k, v in values.items():
        item = f"{k}={format_number(k, v)}"
        if len(line) + 1 + len(item) > _WIDTH:
            lines.append(line)
            line = "+"
        line += " " + item
    return "\n".join([*lines, line]) + "\n"


def fill_parts(text: str, board: BoardParams | None = None) -> str:
    """``text`` with every ``* @part`` line's ``params:`` list written from ``board``'s part
    (its module's ``spice_params``) and every ``* @law`` ``.func`` body from the part
    module's law (:data:`LAWS`); ``board=None`` writes the laws only.

    Raises
    ------
    ParameterError
        An unknown part or law name, or a value that is not a finite number.
    """
    def sub_law(m: re.Match[str]) -> str:
        name = m.group(2)
        if name not in LAWS:
            raise ParameterError("netlist law", name, "known: " + ", ".join(LAWS))
        args = [a.strip() for a in m.group(4).split(",")]
        expr = LAWS[name](*args)
        if not _EXPRESSION.match(expr):  # the builders are code, but say so if one slips
            raise ParameterError("netlist law", name, f"not a plain expression: {expr!r}")
        return f"{m.group(1)}{m.group(3)} {{{expr}}}"

    def sub_part(m: re.Match[str]) -> str:
        section = m.group(2)
        if section not in PART_PARAMS:
            raise ParameterError("netlist part", section, "known: " + ", ".join(PART_PARAMS))
        if board is None:
            return m.group(0)
        return m.group(1) + _params_text(m.group(3), PART_PARAMS[section](
            getattr(board, section)))

    return _PART_MARK.sub(sub_part, _LAW_MARK.sub(sub_law, text))


def stale_shipped(write: bool = False) -> list[Path]:
    """Shipped netlists (``*.cir`` and ``lib/*.sub``) whose part parameters or laws differ
    from what the part modules give for the default board; ``write=True`` rewrites them."""
    board = BoardParams()
    stale = []
    for path in sorted([*NETLIST_DIR.glob("*.cir"), *NETLIST_DIR.glob("lib/*.sub")]):
        text = path.read_text(encoding="utf-8")
        new = fill_parts(text, board)
        if new != text:
            stale.append(path)
            if write:
                path.write_text(new, encoding="utf-8")
    return stale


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
        The netlist text, the parts' parameters and laws written from their modules
        (:func:`fill_parts`), every ``.include`` replaced by the included file's text, so the
        result names no path at all (a checkout folder with a space, a quote or a newline
        followed by ``.control`` in its name cannot reach ngspice).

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
        for k, bv in board_values(board).items():
            if k in declared:
                values[k] = format_number(k, bv)
    for k, v in (overrides or {}).items():
        if not isinstance(k, str) or not PARAM_NAME.match(k) or k not in declared:
            raise ParameterError(str(k), v, f"not a parameter of {path.name}; it declares: "
                                            + ", ".join(declared))
        values[k] = format_number(k, v)

    def sub_param(m: re.Match[str]) -> str:
        name = m.group(1)
        return f".param {name} = {values[name]}" if name in values else m.group(0)

    return fill_parts(inline_includes(_PARAM_LINE.sub(sub_param, text), path.parent), board)


def inline_includes(text: str, folder: Path, _depth: int = 0) -> str:
    """``text`` with each ``.include REL`` line replaced by the file's text (recursively).

    Only relative paths below ``folder`` are allowed; the file's own includes resolve
    against its folder.

    Raises
    ------
    ParameterError
        An absolute or escaping include path, a missing file, or nesting deeper than 8.
    """
    if _depth > 8:
        raise ParameterError("netlist", str(folder), "includes nested deeper than 8 levels")
    root = folder.resolve()

    def sub_include(m: re.Match[str]) -> str:
        rel = Path(m.group(2).strip("\"'"))
        target = (root / rel).resolve()
        if rel.is_absolute() or root not in (target, *target.parents) or not target.is_file():
            raise ParameterError("netlist include", str(rel),
                                 f"must be an existing file below {root.name}/ given relatively")
        body = inline_includes(target.read_text(encoding="utf-8"), target.parent, _depth + 1)
        return f"* begin {rel.as_posix()}\n{body.rstrip()}\n* end {rel.as_posix()}"

    return _INCLUDE_LINE.sub(sub_include, text)
