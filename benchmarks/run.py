"""Run reflexsim's speed measurements and print them (``--json`` for machine reading).

Every ``benchmarks/bench_*.py`` module exposes ``run(quick: bool) -> dict``; each entry is a
ratio measured in one run against its reference, or a wall time. A module may add its goal
verdicts (``goals_met``) for the closing notes; nothing here fails a build.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # the benchmarks share benchmarks/_timing.py


def _modules(only: list[str] | None):
    for path in sorted(HERE.glob("bench_*.py")):
        name = path.stem.removeprefix("bench_")
        if only and name not in only:
            continue
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        yield name, mod


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (smoke run)")
    ap.add_argument("--out", metavar="FILE",
                    help="also write the JSON, with the command, date and machine, to FILE "
                         "(docs/benchmarks.json is the run the README quotes)")
    ap.add_argument("only", nargs="*", help="benchmark names (default: all)")
    args = ap.parse_args(argv)
    results = {}
    for name, mod in _modules(args.only):
        print(f"running {name} ...", file=sys.stderr)
        results[name] = mod.run(quick=args.quick)
    if args.out:
        import datetime
        import os
        import platform

        out = Path(args.out)
        # One file for the README's figures: benchmarks run now replace their own entries and
        # keep the others, each with the date and command of its run.
        record = json.loads(out.read_text(encoding="utf-8")) if out.exists() else {}
        record.setdefault("results", {}).update(results)
        stamp = {"command": "python benchmarks/run.py " + " ".join(argv or sys.argv[1:]),
                 "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                 "machine": f"{platform.machine()}, {os.cpu_count()} cores, "
                            f"Python {platform.python_version()}", "quick": args.quick}
        record.setdefault("runs", {}).update({name: stamp for name in results})
        out.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {args.out}", file=sys.stderr)
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        for name, res in results.items():
            print(f"[{name}]")
            for k, v in res.items():
                print(f"  {k}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
