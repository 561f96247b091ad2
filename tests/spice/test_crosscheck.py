"""The crosscheck for real: every part netlist and the whole board against the behavioural
models, on defaults (one run shared through the ``crosscheck_result`` fixture)."""

from __future__ import annotations

import argparse
import json
import math

import pytest

from reflexsim.spice import cli as spice_cli

BLOCKS = ("comparator", "timer555", "fet_inverter", "divider", "hbridge", "motor", "board")


def test_every_check_passes(crosscheck_result):
    failed = [c.to_dict() for c in crosscheck_result.checks if not c.passed]
    assert failed == []
    assert crosscheck_result.all_pass


@pytest.mark.parametrize("block", BLOCKS)
def test_each_block_is_checked(crosscheck_result, block):
    mine = [c for c in crosscheck_result.checks if c.block == block]
    assert mine
    for c in mine:
        assert math.isfinite(c.error) and 0.0 < c.tolerance <= 0.6


def test_targets_are_met_where_the_issue_sets_them(crosscheck_result):
    by = {(c.block, c.metric): c for c in crosscheck_result.checks}
    # 1 % on pulse widths and board times, 2 % NRMS on waveforms
    assert by[("timer555", "monostable pulse (50 % to 50 %)")].tolerance <= 0.01
    for c in crosscheck_result.checks:
        if c.block == "board" and c.unit == "s":
            assert c.tolerance <= 0.01
        if "NRMS" in c.metric:
            assert c.tolerance <= 0.02


def test_json_layout(crosscheck_result):
    d = json.loads(json.dumps(crosscheck_result.to_dict()))
    assert set(d) == {"checks", "all_pass"}
    for c in d["checks"]:
        assert set(c) == {"block", "metric", "behavioural", "spice", "error", "tolerance",
                          "unit", "pass"}


def test_table_and_plots(crosscheck_result, tmp_path):
    table = spice_cli.format_table(crosscheck_result)
    assert f"{len(crosscheck_result.checks)}/{len(crosscheck_result.checks)} checks pass" in table
    paths = spice_cli.plot_overlays(crosscheck_result, tmp_path)
    assert {p.name for p in paths} >= {f"crosscheck_{b}.png" for b in ("timer555", "motor")}
    assert all(p.stat().st_size > 1000 for p in paths)


def test_cli_registers_crosscheck():
    ap = argparse.ArgumentParser()
    spice_cli.register(ap.add_subparsers())
    args = ap.parse_args(["crosscheck", "--json", "--plot", "out"])
    assert args.json and args.plot == "out" and callable(args.handler)
