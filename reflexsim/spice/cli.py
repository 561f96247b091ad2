"""``reflexsim verify`` (solver verification, alias ``crosscheck``) and ``reflexsim validate``.

``verify`` runs the behavioural equations transcribed into ngspice B-sources against the exact
engine: it proves the solver. ``validate`` compares every part model with references it was
not derived from (device-level netlists, published tables, the user's vendor models).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..params import SET_HELP
from ..progress import add_quiet_option

__all__ = ["register", "format_table", "plot_overlays", "format_validation_table"]


def register(subparsers) -> None:
    """Add the ``verify`` (alias ``crosscheck``) and ``validate`` subcommands."""
    p = subparsers.add_parser(
        "verify", aliases=["crosscheck"],
        help="solver verification: the behavioural engine against ngspice on the same equations",
        description="Run the B-source transcriptions of the behavioural models (every part and "
                    "the whole board) in ngspice and compare them with the exact engine on "
                    "named metrics. This verifies the solver; it does not validate a model "
                    "(see `reflexsim validate`).")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="DIR", help="write waveform overlays (PNG) per part")
    p.add_argument("--params", metavar="FILE", help="board parameters (TOML)")
    p.add_argument("--set", action="append", default=[], metavar="PART.FIELD=VALUE",
                   help=SET_HELP)
    p.add_argument("--block", action="append", metavar="NAME",
                   help="only this block (repeatable): comparator, timer555, fet_inverter, "
                        "divider, hbridge, motor or board (the whole board netlist)")
    add_quiet_option(p)
    p.set_defaults(handler=_handle_verify)

    v = subparsers.add_parser(
        "validate", help="validate every part model against independent references",
        description="Compare each behavioural part model with references it was not written "
                    "from: device-level netlists (transistor-level NE555 and LM393, a level-3 "
                    "2N7000, discrete H-bridges), the NTC's published R-T table and the motor's "
                    "published figures; optionally with your own vendor models.")
    v.add_argument("--json", action="store_true", help="print the result as JSON")
    v.add_argument("--plot-dir", metavar="DIR", help="write overlays (PNG) per part")
    v.add_argument("--params", metavar="FILE", help="board parameters (TOML)")
    v.add_argument("--set", action="append", default=[], metavar="PART.FIELD=VALUE",
                   help=SET_HELP)
    v.add_argument("--part", action="append", metavar="NAME",
                   help="only this part (repeatable): ntc, motor, hbridge, ne555, lm393, 2n7000")
    add_quiet_option(v)
    v.add_argument("--model", metavar="PART=FILE[:NAME]", action="append", default=[],
                   help="a vendor model to validate against (repeatable); PART is ne555, "
                        "lm393 or 2n7000; NAME picks one subcircuit/model of a library file")
    v.set_defaults(handler=_handle_validate)


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]], n_pass: int) -> str:
    rows = [header, *rows]
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip()
             for r in rows]
    lines.append(f"{n_pass}/{len(rows) - 1} checks pass")
    return "\n".join(lines)


def format_table(result) -> str:
    """Fixed-width text table of the solver-verification checks."""
    rows = [(c.block, c.metric, f"{c.behavioural:.6g}", f"{c.spice:.6g}", f"{c.error:.2e}",
             f"{c.tolerance:.1e}", c.unit, "ok" if c.passed else "FAIL") for c in result.checks]
    head = "solver verification: behavioural engine vs ngspice on the same equations\n"
    return head + _table(("block", "metric", "behavioural", "ngspice (same eqs)", "error",
                          "tol", "unit", ""), rows, sum(c.passed for c in result.checks))


def format_validation_table(result) -> str:
    """Fixed-width text table of the validation checks (errors in their own unit)."""
    rows = [(c.part, c.metric, c.reference, f"{c.behavioural:.5g}", f"{c.value_ref:.5g}",
             f"{c.error:+.3g} {c.unit}", f"{c.tolerance:.3g} {c.unit}",
             "ok" if c.passed else "FAIL", c.why) for c in result.checks]
    return _table(("part", "metric", "reference", "behavioural", "reference value", "error",
                   "tolerance", "pass", "tolerance because"), rows,
                  sum(c.passed for c in result.checks))


def plot_overlays(result, folder: str | Path, prefix: str = "verify") -> list[Path]:
    """One PNG per block: behavioural (solid) and reference (dashed) waveforms."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    by_block: dict[str, list] = {}
    for o in result.overlays:
        by_block.setdefault(o.block, []).append(o)
    paths = []
    other = "ngspice (same equations)" if prefix == "verify" else "reference"
    for block, items in by_block.items():
        fig, axes = plt.subplots(len(items), 1, figsize=(8, 2.8 * len(items)), squeeze=False)
        for ax, o in zip(axes[:, 0], items, strict=True):
            ax.plot(o.t_behavioural, o.behavioural, label="behavioural", lw=1.6)
            ax.plot(o.t_spice, o.spice, "--", label=other, lw=1.2)
            ax.set_ylabel(f"{o.signal} [{o.unit}]")
            ax.set_xlabel(getattr(o, "x_label", "t [s]"))
            ax.legend(loc="best")
        fig.suptitle(f"{'solver verification' if prefix == 'verify' else 'validation'}: {block}")
        fig.tight_layout()
        path = folder / f"{prefix}_{block}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _board(args):
    from ..params import BoardParams, apply_sets, load_toml

    return apply_sets(load_toml(args.params) if args.params else BoardParams(), args.set)


def _handle_verify(args) -> int:
    from ..cli import UserError
    from ..cli_checks import check_writable_dir
    from ..progress import progress
    from .runner import SpiceError
    from .verification import PART_CHECKS, VerificationResult, run_verification

    board = _board(args)
    names = [*PART_CHECKS, "board"]
    unknown = sorted(set(args.block or ()) - set(names))
    if unknown:
        raise UserError(f"--block {unknown[0]}: unknown block; allowed: {', '.join(names)}")
    names = [n for n in names if not args.block or n in args.block]
    if args.plot:
        check_writable_dir(args.plot, "--plot")
    checks: list = []
    overlays: list = []
    try:
        with progress(len(names), "verify", "block", quiet=args.quiet) as bar:
            for name in names:  # one block at a time, for the progress bar
                bar.set_postfix_str(name)
                part = run_verification(board, blocks=(name,))
                checks += part.checks
                overlays += part.overlays
                bar.update(1)
    except SpiceError as exc:
        raise UserError(str(exc)) from None
    result = VerificationResult(tuple(checks), tuple(overlays))
    if args.plot:
        for p in plot_overlays(result, args.plot):
            print(f"wrote {p}", file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(format_table(result))
    return 0 if result.all_pass else 1


#: Parts ``validate --part`` selects (the order they run in).
VALIDATED_PARTS = ("ntc", "motor", "hbridge", "ne555", "lm393", "2n7000")


def _handle_validate(args) -> int:
    from ..cli import UserError
    from ..cli_checks import check_writable_dir
    from ..progress import progress
    from .runner import SpiceError
    from .validate import run_validation
    from .vendor import VendorModelError, parse_model_option

    board = _board(args)
    if args.plot_dir:
        check_writable_dir(args.plot_dir, "--plot-dir")
    parts = args.part or None
    unknown = sorted(set(parts or ()) - set(VALIDATED_PARTS))
    if unknown:
        raise UserError(f"--part {unknown[0]}: unknown part; allowed: "
                        f"{', '.join(VALIDATED_PARTS)}")
    try:
        models = [parse_model_option(m) for m in args.model]
        n = len([p for p in VALIDATED_PARTS if parts is None or p in parts]) + len(models)
        with progress(n, "validate", "part", quiet=args.quiet) as bar:
            def tick(part: str) -> None:
                bar.set_postfix_str(part)
                bar.update(1)

            result = run_validation(board, vendor_models=models, parts=parts, on_part=tick)
    except (SpiceError, VendorModelError) as exc:
        raise UserError(str(exc)) from None
    if args.plot_dir:
        for p in plot_overlays(result, args.plot_dir, prefix="validate"):
            print(f"wrote {p}", file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(format_validation_table(result))
    return 0 if result.all_pass else 1
