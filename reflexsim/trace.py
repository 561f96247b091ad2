"""The one result type: named signals on a common time axis."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import TraceError

__all__ = ["Trace", "TraceError"]


@dataclass(frozen=True, eq=False)
class Trace:
    """Signals sampled on one time axis.

    Layout is fixed: ``data[k, j]`` is signal ``names[k]`` at time ``t_s[j]``. Time is
    non-decreasing; a repeated time stamp marks a discontinuity (the value just before and
    just after an event).

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Time (s).
    names : tuple of str
        Signal names, e.g. ``"v_div"``.
    units : tuple of str
        Unit of each signal.
    data : ndarray, shape (len(names), n)
        Values.
    """

    t_s: np.ndarray
    names: tuple[str, ...]
    units: tuple[str, ...]
    data: np.ndarray

    def __post_init__(self) -> None:
        t = np.ascontiguousarray(self.t_s, dtype=float)
        d = np.ascontiguousarray(self.data, dtype=float)
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "data", d)
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "units", tuple(self.units))
        if t.ndim != 1 or d.shape != (len(self.names), t.size):
            raise TraceError(f"data shape {d.shape} does not match {len(self.names)} signals "
                             f"× {t.size} samples")
        if len(self.units) != len(self.names):
            raise TraceError("one unit per signal is required")
        if len(set(self.names)) != len(self.names):
            raise TraceError("signal names must be unique")
        if t.size and (not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0)):
            raise TraceError("time must be finite and non-decreasing")
        bad = ~np.isfinite(d)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise TraceError(f"signal {self.names[k]!r} is {d[k, j]} at t = {t[j]:.9g} s")
        t.flags.writeable = False
        d.flags.writeable = False

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[self.names.index(name)]
        except ValueError:
            raise KeyError(f"no signal {name!r}; signals: {', '.join(self.names)}") from None

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def __len__(self) -> int:
        return self.t_s.size

    def unit(self, name: str) -> str:
        """Unit of signal ``name``."""
        return self.units[self.names.index(name)]

    def value_at(self, name: str, t_s: float) -> float:
        """Value of ``name`` at ``t_s`` by linear interpolation (the later sample at a jump)."""
        t, y = self.t_s, self[name]
        j = int(np.searchsorted(t, t_s, side="right"))
        if j == 0:
            return float(y[0])
        if j >= t.size:
            return float(y[-1])
        t0, t1 = t[j - 1], t[j]
        if t1 == t0:
            return float(y[j])
        return float(y[j - 1] + (y[j] - y[j - 1]) * (t_s - t0) / (t1 - t0))

    def window(self, t0_s: float, t1_s: float) -> Trace:
        """The samples with ``t0_s <= t <= t1_s``."""
        m = (self.t_s >= t0_s) & (self.t_s <= t1_s)
        return Trace(self.t_s[m], self.names, self.units, self.data[:, m])

    def select(self, names: Sequence[str]) -> Trace:
        """A trace with only the signals ``names`` (in that order)."""
        idx = [self.names.index(n) for n in names]
        return Trace(self.t_s, tuple(names), tuple(self.units[i] for i in idx), self.data[idx])

    def to_csv(self, path: str | Path | None = None) -> str:
        """CSV text (header ``t_s,name[unit],...``); also written to ``path`` if given."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["t_s"] + [f"{n}[{u}]" for n, u in zip(self.names, self.units, strict=True)])
        for j in range(self.t_s.size):
            w.writerow([repr(float(self.t_s[j]))] + [repr(float(v)) for v in self.data[:, j]])
        text = buf.getvalue()
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    @classmethod
    def from_csv(cls, text_or_path: str | Path) -> Trace:
        """Read a trace written by :meth:`to_csv` (text or a path)."""
        text = str(text_or_path)
        if "\n" not in text and Path(text).exists():
            text = Path(text).read_text(encoding="utf-8")
        rows = list(csv.reader(io.StringIO(text)))
        if not rows or rows[0][0] != "t_s":
            raise TraceError("not a reflexsim trace CSV (first column must be t_s)")
        names, units = [], []
        for h in rows[0][1:]:
            if not (h.endswith("]") and "[" in h):
                raise TraceError(f"column header {h!r} is not name[unit]")
            n, u = h[:-1].split("[", 1)
            names.append(n)
            units.append(u)
        vals = np.array([[float(x) for x in r] for r in rows[1:]], dtype=float).reshape(-1,
                                                                                       len(rows[0]))
        return cls(vals[:, 0], tuple(names), tuple(units), vals[:, 1:].T)
