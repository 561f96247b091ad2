"""Value Change Dump (IEEE 1364 §18) of a simulation: MCU pins and board logic levels as
one-bit wires, the analog signals (``v_div``, ``v_cap``, ``i_motor``, ...) as ``real``
variables, written with pyvcd.

Times are integer picoseconds, so 16 MHz cycle stamps (62.5 ns) are exact; analog samples are
rounded to the picosecond (a later sample in the same picosecond wins) and written with
pyvcd's 16 significant digits.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, cast

import numpy as np

from ..trace import Trace
from .simavr import PinChange

__all__ = ["write_vcd", "pin_changes_to_signals", "trace_signals", "read_vcd", "write_race_vcd",
           "PS"]

#: VCD ticks per second (timescale 1 ps).
PS = 10**12


def pin_changes_to_signals(changes: Iterable[PinChange], freq_hz: int,
                           rename: Mapping[str, str] | None = None
                           ) -> dict[str, list[tuple[float, int]]]:
    """Group cycle-stamped pin changes into ``{signal: [(t_s, level), ...]}``."""
    out: dict[str, list[tuple[float, int]]] = {}
    for c in changes:
        name = (rename or {}).get(c.pin, c.pin)
        out.setdefault(name, []).append((c.cycle / freq_hz, c.level))
    return out


def trace_signals(trace: Trace, prefix: str = "",
                  names: Iterable[str] | None = None
                  ) -> tuple[dict[str, list[tuple[float, int]]], dict[str, tuple[np.ndarray,
                                                                                   np.ndarray]]]:
    """Split a :class:`~reflexsim.trace.Trace` into digital signals (unit ``"1"``: level
    changes only) and analog ones (``(t_s, values)`` arrays), named ``prefix + name``."""
    digital: dict[str, list[tuple[float, int]]] = {}
    analog: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name in names or trace.names:
        y = trace[name]
        key = prefix + name
        if trace.unit(name) == "1":
            level = (y > 0.5).astype(int)
            edges = np.flatnonzero(np.diff(level)) + 1
            digital[key] = [(0.0, int(level[0]))] + [(float(trace.t_s[i]), int(level[i]))
                                                    for i in edges]
        else:
            analog[key] = (np.asarray(trace.t_s, dtype=float), np.asarray(y, dtype=float))
    return digital, analog


def write_vcd(path: str | Path, signals: Mapping[str, Iterable[tuple[float, int]]], *,
              initial: Mapping[str, int] | None = None, end_s: float | None = None,
              module: str = "reflexsim",
              analog: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None) -> Path:
    """Write one-bit ``signals`` and ``analog`` real-valued ones to ``path``.

    Parameters
    ----------
    signals : mapping
        ``name -> [(t_s, level), ...]`` (any order), one-bit wires.
    initial : mapping, optional
        Level at time 0 per wire (``x`` if absent and no change at 0).
    end_s : float, optional
        Time (s) of a final timestamp so viewers show the whole run.
    module : str
        Name of the VCD scope.
    analog : mapping, optional
        ``name -> (t_s array, value array)``, written as ``real`` variables (first sample is
        the initial value).
    """
    from vcd import VCDWriter

    analog = analog or {}
    init = initial or {}
    changes: list[tuple[int, int, str, Any]] = []  # (ps, order, name, value)
    for name in sorted(signals):
        for t, v in signals[name]:
            changes.append((round(t * PS), len(changes), name, 1 if v else 0))
    for name in sorted(analog):
        t_s, y = analog[name]
        ps = np.rint(np.asarray(t_s, dtype=float) * PS).astype(np.int64)
        changes.extend((int(p), len(changes) + i, name, float(v))
                       for i, (p, v) in enumerate(zip(ps, y, strict=True)))
    changes.sort(key=lambda c: (c[0], c[1]))
    path = Path(path)
    with path.open("w", encoding="ascii") as f, \
            VCDWriter(f, timescale="1 ps", date="reflexsim") as w:
        handles = {}
        for name in sorted(set(signals) | set(analog)):
            if name in analog:
                y0 = float(analog[name][1][0]) if len(analog[name][1]) else 0.0
                handles[name] = w.register_var(module, name.replace(" ", "_"), "real", init=y0)
            else:
                handles[name] = w.register_var(module, name.replace(" ", "_"), "wire", size=1,
                                               init=init.get(name, "x"))
        last = 0
        for ps, _, name, value in changes:
            last = max(last, ps)
            w.change(handles[name], ps, value)
        end = round(end_s * PS) if end_s is not None else None
        w.close(end if end is not None and end > last else None)
    return path


def write_race_vcd(path: str | Path, runs: Mapping[str, Any], end_s: float,
                   pins: Mapping[str, Mapping[str, list[tuple[float, int]]]] | None = None
                   ) -> Path:
    """The VCD of a race: per run (``{"reflex": SimResult, "brain": SimResult}``) its traced
    signals as ``<run>_<signal>`` (digital board levels as wires, analog ones as reals), the
    reflex override state ``<run>_override`` from the events, and optional MCU pins
    (``pins[run]``: ``{name: [(t_s, level), ...]}``) as ``<run>_<name>``."""
    digital: dict[str, list[tuple[float, int]]] = {}
    analog: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    initial: dict[str, int] = {}
    for run, res in runs.items():
        trace = getattr(res, "trace", None)
        if trace is not None and len(trace):
            d, a = trace_signals(trace, f"{run}_")
            digital.update(d)
            analog.update(a)
        digital[f"{run}_override"] = [(e.t_s, 1 if e.kind == "override.on" else 0)
                                      for e in res.events.of_kind("override.on", "override.off")]
        for name, changes in (pins or {}).get(run, {}).items():
            digital[f"{run}_{name}"] = list(changes)
    initial = {k: 0 for k in digital}
    return write_vcd(path, digital, initial=initial, end_s=end_s, analog=analog)


def read_vcd(path: str | Path) -> dict[str, list[tuple[int, object]]]:
    """Every variable's changes ``[(t_ps, value), ...]`` (the ``$dumpvars`` values at the first
    timestamp), keyed by ``scope.name``, parsed with pyvcd's tokenizer."""
    from vcd.reader import TokenKind, tokenize

    ids: dict[str, list[str]] = {}
    scopes: list[str] = []
    out: dict[str, list[tuple[int, object]]] = {}
    t = 0
    with open(path, "rb") as f:
        for tok in tokenize(f):
            if tok.kind is TokenKind.SCOPE:
                scopes.append(tok.scope.ident)
            elif tok.kind is TokenKind.UPSCOPE:
                scopes.pop()
            elif tok.kind is TokenKind.VAR:
                full = ".".join([*scopes, tok.var.reference])
                ids.setdefault(tok.var.id_code, []).append(full)
                out[full] = []
            elif tok.kind is TokenKind.CHANGE_TIME:
                t = int(tok.time_change)
            elif tok.kind in (TokenKind.CHANGE_SCALAR, TokenKind.CHANGE_REAL,
                              TokenKind.CHANGE_VECTOR):
                data = cast(Any, tok.data)  # a change token's payload (id_code, value)
                for full in ids.get(data.id_code, ()):
                    out[full].append((t, data.value))
    return out
