"""`reflexsim crosscheck` on the command line: block selection, progress on stderr only."""

from __future__ import annotations

import json

from reflexsim.cli import main


def test_block_selection_and_progress(capsys, tmp_path):
    assert main(["crosscheck", "--block", "comparator", "--block", "timer555", "--json",
                 "--plot-dir", str(tmp_path)]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)  # stdout is the JSON alone
    assert out["all_pass"]
    assert {c["block"] for c in out["checks"]} == {"comparator", "timer555"}
    assert "verify:" in cap.err and "/2 [" in cap.err
    assert f"wrote {tmp_path / 'verify_timer555.png'}" in cap.err
    assert main(["crosscheck", "--block", "comparator", "--quiet"]) == 0
    cap = capsys.readouterr()
    assert "crosscheck:" not in cap.err and "checks pass" in cap.out
    assert main(["crosscheck", "--block", "nope"]) == 2
    assert "unknown block; allowed: comparator" in capsys.readouterr().err
