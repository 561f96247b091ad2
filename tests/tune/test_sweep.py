"""``reflexsim sweep``: one race per grid point, written as CSV."""

from __future__ import annotations

import csv

from reflexsim.cli import main
from reflexsim.tuning import pot_to_trip_c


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
    # A firmware that resets the 555 1 ms after it senses Q ends the override long before the
    # ~22 ms the fingers need; a 1 A current limit, below the ~1.8 A the motor draws at 30 V.
    args = ["sweep", "brain.reset_delay_s=0.001:0.1:2", "motor.current_limit_a=1:2:2",
            "--csv", str(out), "--plot", str(tmp_path / "p" / "sweep.png")]
    (tmp_path / "p").mkdir()  # --plot names the file now (it took the folder before)
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "brain.reset_delay_s=0.001, motor.current_limit_a=1: the override ends" in err
    assert "reset_delay_s=0.1, motor.current_limit_a=1: the overdrive's peak motor current" in err
    assert "reset_delay_s=0.1, motor.current_limit_a=2:" not in err
    with out.open(encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["rule_pulse_short"] for r in rows] == ["true", "true", "false", "false"]
    # Even the ~2 ms override outlasts the current's rise to its running peak (~1.79 A).
    assert [r["rule_current"] for r in rows] == ["true", "false", "true", "false"]
    assert all(r["rule_heating"] == "false" for r in rows)
    # The cut override leaves the release to the brain's drive, later than with it.
    rel = [float(r["reflex_release_s"]) for r in rows]
    assert rel[0] > rel[2] and all(r["reflex_outcome"] == "released" for r in rows)
    assert (tmp_path / "p" / "sweep.png").read_bytes()[:4] == b"\x89PNG"


def test_sweep_integer_axis_and_holes_say_why(tmp_path, capsys):
    """A whole-number field sweeps in whole steps; a grid point without a value says why in
    its note (and on stderr), and the plot marks it."""
    out = tmp_path / "s.csv"
    args = ["sweep", "brain.averaging=2:8:4", "--csv", str(out)]
    assert main(args) == 0
    with out.open(encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["brain.averaging"]) for r in rows] == [2.0, 4.0, 6.0, 8.0]
    assert all(r["speedup_motion"] for r in rows)
    out2 = tmp_path / "cold.csv"
    assert main(["sweep", "scenario.object_temp_c=30:60:2", "--csv", str(out2),
                 "--plot", str(tmp_path / "q.png")]) == 0
    err = capsys.readouterr().err
    with out2.open(encoding="utf-8", newline="") as fh:
        cold, hot = list(csv.DictReader(fh))
    assert cold["reflex_release_s"] == "" and cold["reflex_outcome"] == "no_trip"
    assert "bead settles at 30.0 °C" in cold["note"] and "bead settles at 30.0 °C" in err
    assert hot["note"] == "" and hot["reflex_release_s"]
