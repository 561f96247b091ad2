"""``reflexsim sweep``: one race per grid point, written as CSV."""

from __future__ import annotations

import csv

from reflexsim.cli import main
from reflexsim.tune import pot_to_trip_c


def test_sweep_pot_ratio_csv(tmp_path, board):
    out = tmp_path / "sweep.csv"
    assert main(["sweep", "comparator.pot_ratio=0.55:0.65:3", "--csv", str(out)]) == 0
    with out.open(encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["comparator.pot_ratio"]) for r in rows] == [0.55, 0.6, 0.65]
    trips = [float(r["reflex_trip_temp_c"]) for r in rows]
    # Each row's simulated trip is at (just above) its closed-form trip temperature; the
    # contact time constant of 1 s makes the comparator's delay worth well under 0.2 K.
    for r, t in zip(rows, trips, strict=True):
        assert 0.0 <= t - pot_to_trip_c(float(r["comparator.pot_ratio"]), board) < 0.2
    assert trips == sorted(trips)


def test_sweep_bad_axis(capsys):
    assert main(["sweep", "comparator.pot_ratio=0.5:0.6"]) == 2
    assert "FIELD=START:STOP:N" in capsys.readouterr().err
    assert main(["sweep", "nosuch.field=0:1:2"]) == 2
