"""Reader for ngspice raw files (binary or ASCII, real transient plots) into a :class:`Trace`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import RawFileError
from ..trace import Trace

__all__ = ["RawFileError", "read_raw", "unit_of"]


def unit_of(vector_name: str, kind: str = "") -> str:
    """Unit of an ngspice vector from its name (``v(x)`` → V, ``i(x)``/``#branch`` → A)."""
    n = vector_name.lower()
    if n == "time" or kind == "time":
        return "s"
    if n.startswith("i(") or n.endswith("#branch") or kind == "current":
        return "A"
    return "V"


def read_raw(path: str | Path, sweep: bool = False) -> list[tuple[str, Trace]]:
    """Every plot in a raw file as ``(plotname, Trace)``; signals keep ngspice's names.

    Only real plots are supported: transients (``time`` as the scale), or with ``sweep`` any
    increasing scale (a ``.dc`` sweep), which then stands in the Trace's time axis.
    """
    blob = Path(path).read_bytes()
    plots: list[tuple[str, Trace]] = []
    pos = 0
    while pos < len(blob):
        header: dict[str, str] = {}
        variables: list[tuple[str, str]] = []
        while True:
            end = blob.find(b"\n", pos)
            if end < 0:
                raise RawFileError(f"{path}: truncated header")
            line = blob[pos:end].decode("latin-1")
            pos = end + 1
            key, _, val = line.partition(":")
            key = key.strip().lower()
            if key == "variables":
                nvar = int(header["no. variables"])
                for _ in range(nvar):
                    end = blob.find(b"\n", pos)
                    parts = blob[pos:end].decode("latin-1").split()
                    pos = end + 1
                    variables.append((parts[1], parts[2] if len(parts) > 2 else ""))
                continue
            if key in ("binary", "values"):
                break
            header[key] = val.strip()
        if "complex" in header.get("flags", "").lower():
            raise RawFileError(f"{path}: complex data is not supported")
        nvar, npts = int(header["no. variables"]), int(header["no. points"])
        if key == "binary":
            count = nvar * npts
            data = np.frombuffer(blob, dtype="<f8", count=count, offset=pos).reshape(npts, nvar)
            pos += 8 * count
        else:
            rows = []
            for _ in range(npts):
                vals = []
                for _k in range(nvar):
                    end = blob.find(b"\n", pos)
                    fields = blob[pos:end].split()
                    pos = end + 1
                    vals.append(float(fields[-1]))
                rows.append(vals)
            data = np.array(rows, dtype=float).reshape(npts, nvar)
            while pos < len(blob) and blob[pos:pos + 1] in (b"\n", b"\r"):
                pos += 1
        if variables[0][0].lower() != "time" and not sweep:
            raise RawFileError(f"{path}: plot {header.get('plotname')!r} is not a transient")
        names = tuple(v[0] for v in variables[1:])
        units = tuple(unit_of(n, k) for n, k in variables[1:])
        t = (data[:, 0].copy() if sweep  # ngspice may store -0.0 / tiny reversals in time
             else np.maximum.accumulate(np.abs(data[:, 0])))
        plots.append((header.get("plotname", ""), Trace(t, names, units, data[:, 1:].T.copy())))
    return plots
