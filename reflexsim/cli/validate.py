"""``reflexsim validate``: every part model against references it was not derived from
(device-level netlists, published tables, the user's vendor models)."""

from __future__ import annotations

from ..plot import plot_overlays
from .options import add_json_option, add_plot_dir_option, board_from_args, common
from .verify import report, table

__all__ = ["register", "format_validation_table", "plot_overlays", "VALIDATED_PARTS"]

#: Parts ``validate --part`` selects (the order they run in).
VALIDATED_PARTS = ("ntc", "motor", "hbridge", "ne555", "lm393", "2n7000")


def register(subparsers) -> None:
    """Add the ``validate`` subcommand."""
    v = subparsers.add_parser(
        "validate", help="validate every part model against independent references",
        description="Compare each behavioural part model with references it was not written "
                    "from: device-level netlists (transistor-level NE555 and LM393, a level-3 "
                    "2N7000, discrete H-bridges), the NTC's published R-T table and the motor's "
                    "published figures; optionally with your own vendor models.")
    common(v, quiet=())
    add_json_option(v)
    add_plot_dir_option(v, "write overlays (PNG) per part into DIR")
    v.add_argument("--part", action="append", metavar="NAME",
                   help="only this part (repeatable): " + ", ".join(VALIDATED_PARTS))
    v.add_argument("--model", metavar="PART=FILE[:NAME]", action="append", default=[],
                   help="a vendor model to validate against (repeatable); PART is ne555, "
                        "lm393 or 2n7000; NAME picks one subcircuit/model of a library file")
    v.set_defaults(handler=_handle_validate)


def format_validation_table(result) -> str:
    """Fixed-width text table of the validation checks (errors in their own unit)."""
    rows = [(c.part, c.metric, c.reference, f"{c.behavioural:.5g}", f"{c.value_ref:.5g}",
             f"{c.error:+.3g} {c.unit}", f"{c.tolerance:.3g} {c.unit}",
             "ok" if c.passed else "FAIL", c.why) for c in result.checks]
    return table(("part", "metric", "reference", "behavioural", "reference value", "error",
                  "tolerance", "pass", "tolerance because"), rows,
                 sum(c.passed for c in result.checks))


def _handle_validate(args) -> int:
    from ..errors import UserError
    from ..spice.validate import run_validation
    from ..spice.vendor import parse_model_option
    from .checks import check_writable_dir
    from .progress import progress

    board = board_from_args(args)
    if args.plot_dir:
        check_writable_dir(args.plot_dir, "--plot-dir")
    parts = args.part or None
    unknown = sorted(set(parts or ()) - set(VALIDATED_PARTS))
    if unknown:
        raise UserError(f"--part {unknown[0]}: unknown part; allowed: "
                        f"{', '.join(VALIDATED_PARTS)}")
    models = [parse_model_option(m) for m in args.model]
    n = len([p for p in VALIDATED_PARTS if parts is None or p in parts]) + len(models)
    with progress(n, "validate", "part", quiet=args.quiet) as bar:
        def tick(part: str) -> None:
            bar.set_postfix_str(part)
            bar.update(1)

        result = run_validation(board, vendor_models=models, parts=parts, on_part=tick)
    return report(result, args, format_validation_table(result), "validate")
