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


def test_sweep_design_rules_and_plot(tmp_path, capsys):
    out = tmp_path / "s.csv"
    # A 10 nF timing capacitor: a 1.1 ms pulse, far shorter than the ~22 ms the fingers need;
    # a 1 A current limit, below the ~1.8 A the motor draws at 30 V.
    args = ["sweep", "timer555.c_timing_f=1e-8:2.2e-6:2", "motor.current_limit_a=1:2:2",
            "--csv", str(out), "--plot", str(tmp_path / "p")]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "timer555.c_timing_f=1e-08, motor.current_limit_a=1: the 555 pulse ends" in err
    assert "c_timing_f=2.2e-06, motor.current_limit_a=1: the overdrive's peak motor current" in err
    assert "c_timing_f=2.2e-06, motor.current_limit_a=2:" not in err
    with out.open(encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["rule_pulse_short"] for r in rows] == ["true", "true", "false", "false"]
    # Even the 1.1 ms pulse outlasts the current's rise to its running peak (~1.79 A).
    assert [r["rule_current"] for r in rows] == ["true", "false", "true", "false"]
    assert all(r["rule_heating"] == "false" for r in rows)
    assert (tmp_path / "p" / "sweep.png").read_bytes()[:4] == b"\x89PNG"
