"""Shared plumbing of the bench scripts: port option, flushed CSV rows, summary, plot,
Ctrl-C and vanished-port handling.

Every script runs unchanged against a Nano with the sketch flashed (``--port /dev/ttyUSB0``)
or against ``reflexsim serve`` (``--port /dev/pts/N`` or ``--port socket://127.0.0.1:5555``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

try:
    from reflexsim.cli.checks import check_writable, number
    from reflexsim.cli.options import one_line
    from reflexsim.device import Device, DeviceError
    from reflexsim.errors import UserError
except ModuleNotFoundError as _exc:  # run by a Python that does not have reflexsim installed
    sys.exit(f"{Path(sys.argv[0]).name}: cannot import {_exc.name!r}; run the bench scripts "
             "with the project's virtualenv: `make setup`, then `source .venv/bin/activate` "
             "(or call .venv/bin/python bench/...), or `pip install` reflexsim")

__all__ = ["base_parser", "BenchParser", "CsvLog", "summarize", "wait_ready", "run_main",
           "plot_columns", "fmt", "number", "SECONDS", "TRIALS", "TEMP_C", "HZ"]

#: Exit codes: interrupted by Ctrl-C (the shell's 128 + SIGINT) and lost device.
EXIT_INTERRUPTED = 130
EXIT_DEVICE = 1
EXIT_USAGE = 2


#: Malformed lines from the device printed as warnings; the rest are only counted.
MALFORMED_SHOWN = 5

#: A wait (s): positive and finite (a NaN deadline would never pass: the script would hang).
SECONDS = number("s", 0.0, 1e6, lo_open=True)
#: A number of trials.
TRIALS = number("trials", 1, 1_000_000, integer=True)
#: A temperature the firmware can hold (°C; its table's range, RG_THRESHOLD_MIN/MAX_CX100).
TEMP_C = number("degC", -40.0, 150.0)
#: A telemetry rate the firmware accepts (``STREAM`` 1..1000 Hz).
HZ = number("Hz", 1, 1000, integer=True)


class BenchParser(argparse.ArgumentParser):
    """argparse whose errors are one line (no usage block), exit 2."""

    def error(self, message: str):  # type: ignore[override]
        print(f"{self.prog}: error: {one_line(message)} (see --help)", file=sys.stderr)
        sys.exit(EXIT_USAGE)


def base_parser(description: str, default_out: str) -> argparse.ArgumentParser:
    """Options every bench script shares."""
    p = BenchParser(description=description)
    p.add_argument("--port", required=True, metavar="URL",
                   help="pyserial URL: /dev/ttyUSB0, /dev/pts/N, socket://HOST:PORT")
    p.add_argument("--out", default=default_out, metavar="FILE.csv",
                   help=f"CSV written row by row (default {default_out})")
    p.add_argument("--plot", metavar="FILE.png", help="plot file (default: next to --out)")
    p.add_argument("--no-plot", action="store_true", help="skip the plot")
    p.add_argument("--summary", metavar="FILE.json", help="also write the summary as JSON")
    p.add_argument("--timeout", type=SECONDS, default=30.0, metavar="S",
                   help="longest wait for one step of a trial (s)")
    p.add_argument("--boot-timeout", type=SECONDS, default=5.0, metavar="S",
                   help="wait this long for the device to answer after opening (s)")
    p.add_argument("--no-progress", "--quiet", action="store_true", help="no progress bar")
    return p


def fmt(v: Any) -> Any:
    """CSV cell: floats with µs resolution, None as empty."""
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6f}" if math.isfinite(v) else ""
    return v


class CsvLog:
    """A CSV file whose every row is flushed to disk as it is written."""

    def __init__(self, path: str | Path, columns: Sequence[str]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.columns = list(columns)
        self._f = self.path.open("w", newline="", encoding="utf-8")
        self._w = csv.DictWriter(self._f, fieldnames=self.columns)
        self._w.writeheader()
        self._f.flush()
        self.rows: list[dict[str, Any]] = []

    def write(self, row: dict[str, Any]) -> None:
        self._w.writerow({k: fmt(row.get(k)) for k in self.columns})
        self._f.flush()
        self.rows.append(row)

    def close(self) -> None:
        self._f.close()


def summarize(rows: Iterable[dict[str, Any]], columns: Sequence[str]) -> dict[str, Any]:
    """Median and spread (min, max, interquartile range, standard deviation) per column."""
    rows = list(rows)
    out: dict[str, Any] = {"n_rows": len(rows)}
    for c in columns:
        xs = sorted(float(r[c]) for r in rows if isinstance(r.get(c), int | float)
                    and math.isfinite(float(r[c])))
        if not xs:
            out[c] = None
            continue
        q = statistics.quantiles(xs, n=4, method="inclusive") if len(xs) > 1 else [xs[0]] * 3
        out[c] = {"n": len(xs), "median": statistics.median(xs), "min": xs[0], "max": xs[-1],
                  "iqr": q[2] - q[0], "stdev": statistics.stdev(xs) if len(xs) > 1 else 0.0}
    return out


def print_summary(summary: dict[str, Any], unit_ms: Sequence[str] = ()) -> None:
    print(f"summary over {summary['n_rows']} rows:")
    for k, v in summary.items():
        if not isinstance(v, dict):
            continue
        scale, unit = (1e3, "ms") if k in unit_ms else (1.0, "")
        print(f"  {k:<22} median {v['median'] * scale:10.3f} {unit:<2}  min "
              f"{v['min'] * scale:.3f}  max {v['max'] * scale:.3f}  IQR {v['iqr'] * scale:.3f}"
              f"  (n={v['n']})")


def wait_ready(dev: Device, timeout_s: float, poll_s: float = 0.05,
               max_temp_c: float = math.inf) -> dict[str, Any]:
    """Poll ``STATUS`` until the device can grip: not hot, reflex handed back, and the
    firmware's temperature below ``max_temp_c`` (°C)."""
    deadline = time.monotonic() + timeout_s
    while True:
        st = dev.status()
        if not st.get("hot") and not st.get("reflex") and not st.get("reset") \
                and st.get("temp_cx100", 0) / 100.0 < max_temp_c:
            return st
        if time.monotonic() >= deadline:
            raise DeviceError(f"device not ready within {timeout_s:g} s (still hot or the "
                              f"reflex not handed back): {st}")
        dev.next_event(poll_s)  # wait on the link, not on a sleep


def plot_columns(path: str | Path, rows: list[dict[str, Any]], columns: Sequence[str],
                 title: str, x: str = "trial", ylabel: str = "time (ms)",
                 scale: float = 1e3) -> Path | None:
    """Per-row values of ``columns`` against ``x`` plus a box plot of each."""
    if not rows:
        return None
    from matplotlib.figure import Figure  # no pyplot: the caller's backend stays as it is

    fig = Figure(figsize=(10, 4))
    a1, a2 = fig.subplots(1, 2, width_ratios=[2, 1])
    data = []
    for c in columns:
        pts = [(r[x], r[c] * scale) for r in rows if isinstance(r.get(c), int | float)]
        if pts:
            a1.plot(*zip(*pts, strict=True), "o-", label=c)
        data.append([v for _, v in pts])
    a1.set_xlabel(x)
    a1.set_ylabel(ylabel)
    a1.legend()
    a1.grid(alpha=0.3)
    keep = [(c, d) for c, d in zip(columns, data, strict=True) if d]
    if keep:
        a2.boxplot([d for _, d in keep], tick_labels=[c for c, _ in keep])
        a2.tick_params(axis="x", rotation=30)
        a2.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    return path


def _restore(dev: Device, saved: dict[str, int]) -> None:
    """Stop telemetry and put back every setting the script changed."""
    dev.command("STREAM 0")
    for key, value in saved.items():
        dev.set(key, value)


def run_main(args: argparse.Namespace, columns: Sequence[str], summary_cols: Sequence[str],
             body: Callable[[Device, CsvLog], None],
             plot: Callable[[Path, list[dict[str, Any]]], Any],
             saved: dict[str, int] | None = None) -> int:
    """Open the device, run ``body``, and whatever happens keep the CSV, print the summary
    and draw the plot. Returns the exit code.

    ``saved`` is filled by ``body`` with the settings it changes (their values before); they
    are restored, and telemetry stopped, when ``body`` ends or is interrupted."""
    finish = None if saved is None else (lambda dev: _restore(dev, saved))
    try:  # every output writable before the first trial (nothing lost at the end)
        for flag, path in (("--out", args.out), ("--plot", args.plot),
                           ("--summary", args.summary)):
            if path:
                parent = Path(path).parent
                if parent.exists() and not parent.is_dir():  # "file.txt/out.csv"
                    raise UserError(f"{flag} {path}: {parent} is a file, not a directory")
                try:
                    parent.mkdir(parents=True, exist_ok=True)
                except OSError as exc:
                    raise UserError(f"{flag} {path}: cannot create its folder: "
                                    f"{exc.strerror or exc}") from None
                check_writable(path, flag)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    try:  # the device before the CSV: a wrong --port neither writes nor truncates --out
        dev = Device.open(args.port, boot_timeout_s=args.boot_timeout)
    except DeviceError as exc:
        print(f"error: --port {one_line(str(args.port))}: {one_line(str(exc))}",
              file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("interrupted before the first trial; nothing written", file=sys.stderr)
        return EXIT_INTERRUPTED
    malformed: list[str] = []

    def _noise(err: DeviceError) -> None:  # recorded, not fatal: one garbled line of many
        malformed.append(one_line(str(err)))
        if len(malformed) <= MALFORMED_SHOWN:
            print(f"warning: {malformed[-1]} (ignored)", file=sys.stderr)

    dev.on_malformed = _noise
    try:
        log = CsvLog(args.out, columns)
    except OSError as exc:
        dev.close()
        print(f"error: --out {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    code = 0
    try:
        body(dev, log)
        if finish is not None:
            finish(dev)
    except KeyboardInterrupt:
        print(f"interrupted: {len(log.rows)} rows kept in {log.path}", file=sys.stderr)
        code = EXIT_INTERRUPTED
        if finish is not None:
            try:
                finish(dev)
            except (DeviceError, KeyboardInterrupt):
                pass
    except DeviceError as exc:
        print(f"error: {exc}; {len(log.rows)} rows kept in {log.path}", file=sys.stderr)
        code = EXIT_DEVICE
    finally:
        log.close()
        dev.close()
    summary = summarize(log.rows, summary_cols)
    summary["malformed_lines"] = len(malformed)
    if len(malformed) > MALFORMED_SHOWN:
        print(f"warning: {len(malformed)} malformed lines from the device ignored in all "
              f"(the first {MALFORMED_SHOWN} shown)", file=sys.stderr)
    print_summary(summary, unit_ms=[c for c in summary_cols if c.endswith("_s")])
    if args.summary:
        Path(args.summary).write_text(json.dumps(summary, indent=2), encoding="utf-8")
        print(f"summary: {args.summary}")
    if not args.no_plot and log.rows:
        png = Path(args.plot) if args.plot else Path(args.out).with_suffix(".png")
        plot(png, log.rows)
        print(f"plot: {png}")
    print(f"csv: {log.path} ({len(log.rows)} rows)")
    return code
