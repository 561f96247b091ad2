#!/usr/bin/env python3
"""Check or rewrite the README's figures from the commands that print them.

A figure in README.md is marked ``<!--f:SOURCE.KEY|FORMAT-->value<!--/f-->`` (the markers do
not show on a rendered page). ``SOURCE`` names what produces it:

- ``race``: ``reflexsim race --json`` on defaults (deterministic: recomputed on every check);
- ``cosim``: ``reflexsim race --engine cosim --json`` on defaults (deterministic: the real
  firmware in simavr; recomputed);
- ``verify`` and ``validate``: ``reflexsim verify --json`` and ``reflexsim validate --json``
  on defaults (deterministic: ngspice runs; recomputed), each check under
  ``check.SLUG`` (SLUG: the check's part and metric in lower case, every run of other
  characters than letters and digits one ``_``), the counts under ``counts``;
- ``bench``: the recorded benchmark run in ``docs/benchmarks.json``
  (``python benchmarks/run.py --json --out docs/benchmarks.json``, i.e. ``make benchmarks``);
  wall times and speed ratios are measured, so a check compares the README with that record,
  and rewriting takes the record as it is.

``KEY`` is a dotted path into the source's JSON (plus the derived keys below; ``.min`` and
``.max`` of a list give its range), ``FORMAT`` a Python format spec. A block
``<!--run:ARGS-->``, a fenced block, ``<!--/run-->`` holds the whole standard output of
``reflexsim ARGS`` (deterministic commands only; ``python SCRIPT ARGS`` runs a script of the
checkout, such as an example, with this Python). ``--check`` exits 1 listing every figure or
block that differs; ``--write`` rewrites them in place.

    python docs/readme_figures.py --check
    python docs/readme_figures.py --write
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BENCH_JSON = ROOT / "docs" / "benchmarks.json"
MARK = re.compile(r"<!--f:(?P<key>[\w.]+)\|(?P<fmt>[^>]*?)-->(?P<val>.*?)<!--/f-->", re.S)
#: A command's whole output: ``<!--run:ARGS-->`` a fenced block ``<!--/run-->``; ARGS are the
#: arguments of ``reflexsim`` (deterministic commands only), run from the checkout.
RUN = re.compile(r"<!--run:(?P<args>[^>]*?)-->\n```\n(?P<val>.*?)```\n<!--/run-->", re.S)


def _race() -> dict[str, Any]:
    from reflexsim.params import BoardParams
    from reflexsim.race import run_race

    d = run_race(BoardParams(), record=False).to_dict()
    r, b = d["reflex"], d["brain"]
    d["derived"] = {
        "reflex_drive_after_trip_us": (r["drive_s"] - r["trip_s"]) * 1e6,
        "reflex_motion_ms": (r["release_s"] - r["drive_s"]) * 1e3,
        "brain_decide_after_reflex_trip_ms": (b["trip_s"] - r["trip_s"]) * 1e3,
        "brain_motion_ms": (b["release_s"] - b["drive_s"]) * 1e3,
    }
    return d


def _cosim() -> dict[str, Any]:
    from reflexsim.params import BoardParams
    from reflexsim.race import run_race, run_race_cosim

    d = run_race_cosim(BoardParams())
    model = run_race(BoardParams(), record=False).to_dict()["brain"]
    fw = d["brain"]
    d["derived"] = {"model_vs_firmware_ms": 1e3 * max(abs(model["trip_s"] - fw["trip_s"]),
                                                      abs(model["drive_s"] - fw["drive_s"])),
                    "drive_diff_us": 1e6 * (model["drive_s"] - fw["drive_s"]),
                    "release_diff_us": 1e6 * (model["release_s"] - fw["release_s"]),
                    # the firmware's EV detect is stamped by micros(), which trails reset by
                    # Timer0's start (brain.pwm_origin_s)
                    "detect_diff_us": 1e6 * (model["trip_s"] - fw["trip_s"]
                                             - BoardParams().brain.pwm_origin_s)}
    return d


def slug(*words: str) -> str:
    """A check's key: its words in lower case, joined by ``_`` for any other characters."""
    return re.sub(r"[^a-z0-9]+", "_", " ".join(words).lower()).strip("_")


def _checks(command: str, part_key: str) -> dict[str, Any]:
    d = json.loads(_run_output(f"{command} --json --quiet"))
    d["check"] = {slug(c[part_key], c["metric"]): c for c in d["checks"]}
    return d


def _bench() -> dict[str, Any]:
    if not BENCH_JSON.exists():
        raise SystemExit(f"{BENCH_JSON} is missing: run make benchmarks")
    return json.loads(BENCH_JSON.read_text(encoding="utf-8"))["results"]


SOURCES = {"race": _race, "cosim": _cosim, "bench": _bench,
           "verify": lambda: _checks("verify", "block"),
           "validate": lambda: _checks("validate", "part")}


def _lookup(data: Any, path: list[str], key: str) -> Any:
    for part in path:
        if isinstance(data, list | tuple) and part in ("min", "max"):
            data = min(data) if part == "min" else max(data)  # the range of a list
        elif isinstance(data, list | tuple):
            data = data[int(part)]
        elif isinstance(data, dict) and part in data:
            data = data[part]
        else:
            raise KeyError(f"README figure {key!r}: no {part!r} in what the source gives")
    return data


def figures(text: str) -> list[tuple[re.Match, str]]:
    """Every marked figure with the value its source gives now, formatted."""
    cache: dict[str, Any] = {}
    out = []
    for m in MARK.finditer(text):
        source, *path = m["key"].split(".")
        if source not in SOURCES:
            raise KeyError(f"README figure {m['key']!r}: unknown source {source!r} "
                           f"(one of {', '.join(SOURCES)})")
        if source not in cache:
            cache[source] = SOURCES[source]()
        value = _lookup(cache[source], path, m["key"])
        out.append((m, format(value, m["fmt"])))
    return out


def _run_output(args: str) -> str:
    import shlex
    import subprocess

    words = shlex.split(args)
    if words[:1] == ["python"]:  # a script of the checkout (an example)
        cmd, shown = [sys.executable, *words[1:]], args
    else:
        cmd, shown = [sys.executable, "-m", "reflexsim.cli", *words], f"reflexsim {args}"
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=ROOT)
    if proc.returncode != 0:
        raise SystemExit(f"README command `{shown}` failed: {proc.stderr.strip()}")
    return proc.stdout


def runs(text: str) -> list[tuple[re.Match, str]]:
    """Every marked command block with the output its command prints now."""
    return [(m, _run_output(m["args"])) for m in RUN.finditer(text)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--check", action="store_true", help="exit 1 if a figure is stale")
    g.add_argument("--write", action="store_true", help="rewrite the figures in place")
    args = ap.parse_args(argv)
    text = README.read_text(encoding="utf-8")
    figs = figures(text) + runs(text)
    stale = [(m, v) for m, v in figs if m["val"] != v]
    if args.write:
        for m, v in reversed(stale):
            text = text[:m.start("val")] + v + text[m.end("val"):]
        README.write_text(text, encoding="utf-8")
        print(f"{len(figs)} figures checked, {len(stale)} rewritten in {README}")
        return 0
    for m, v in stale:
        line = text.count("\n", 0, m.start()) + 1
        what = m.groupdict().get("key") or f"reflexsim {m['args']}"
        print(f"README.md:{line}: {what} is {m['val']!r}, the command gives {v!r}")
    print(f"{len(figs)} figures checked, {len(stale)} stale")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
