"""Value Change Dump (IEEE 1364 §18) of digital signals: MCU pins and board logic levels.

Times are integer picoseconds, so 16 MHz cycle stamps (62.5 ns) are exact.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

from .simavr import PinChange

__all__ = ["write_vcd", "pin_changes_to_signals"]

_IDS = "!\"#$%&'()*+,-./:;<=>?@ABCDEFGHIJKLMNOPQRSTUVWXYZ[]^_`abcdefghijklmnopqrstuvwxyz{|}~"


def pin_changes_to_signals(changes: Iterable[PinChange], freq_hz: int,
                           rename: Mapping[str, str] | None = None
                           ) -> dict[str, list[tuple[float, int]]]:
    """Group cycle-stamped pin changes into ``{signal: [(t_s, level), ...]}``."""
    out: dict[str, list[tuple[float, int]]] = {}
    for c in changes:
        name = (rename or {}).get(c.pin, c.pin)
        out.setdefault(name, []).append((c.cycle / freq_hz, c.level))
    return out


def write_vcd(path: str | Path, signals: Mapping[str, Iterable[tuple[float, int]]], *,
              initial: Mapping[str, int] | None = None, end_s: float | None = None,
              module: str = "reflexsim") -> Path:
    """Write one-bit ``signals`` (``name -> [(t_s, level), ...]``, any order) to ``path``.

    Parameters
    ----------
    initial : mapping, optional
        Level at time 0 per signal (``x`` if absent and no change at 0).
    end_s : float, optional
        Time (s) of a final timestamp so viewers show the whole run.
    """
    names = sorted(signals)
    if len(names) > len(_IDS):
        raise ValueError(f"at most {len(_IDS)} signals")
    ids = {n: _IDS[i] for i, n in enumerate(names)}
    changes: list[tuple[int, str, int]] = []
    for n in names:
        for t, v in signals[n]:
            changes.append((round(t * 1e12), n, 1 if v else 0))
    changes.sort(key=lambda c: c[0])
    lines = ["$timescale 1ps $end", f"$scope module {module} $end"]
    lines += [f"$var wire 1 {ids[n]} {n.replace(' ', '_')} $end" for n in names]
    lines += ["$upscope $end", "$enddefinitions $end", "$dumpvars"]
    init = initial or {}
    lines += [f"{init[n] if n in init else 'x'}{ids[n]}" for n in names]
    lines.append("$end")
    last_t = None
    for t, n, v in changes:
        if t != last_t:
            lines.append(f"#{t}")
            last_t = t
        lines.append(f"{v}{ids[n]}")
    if end_s is not None and (last_t is None or round(end_s * 1e12) > last_t):
        lines.append(f"#{round(end_s * 1e12)}")
    path = Path(path)
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return path
