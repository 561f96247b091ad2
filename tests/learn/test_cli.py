"""``reflexsim learn`` and ``reflexsim heatmap``."""

from __future__ import annotations

import json

from reflexsim.cli import main


def test_learn_json_and_plot(tmp_path, capsys):
    png = tmp_path / "fig7.png"
    assert main(["learn", "--configs", "4", "--seed", "2", "--json", "--no-progress",
                 "--plot", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["configs"]) == 4
    assert set(doc) == {"configs", "latter_half_perfect", "hot_picks_total"}
    assert png.stat().st_size > 10_000


def test_heatmap_json_and_png(tmp_path, capsys):
    png = tmp_path / "fig9.png"
    assert main(["heatmap", "--seed", "1", "--configs", "6", "--json", "--no-progress",
                 "--out", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"grid", "iou", "on_mean", "off_mean"}
    assert len(doc["grid"]) == 15 and all(len(r) == 15 for r in doc["grid"])
    assert 0.0 <= doc["iou"] <= 1.0
    assert png.stat().st_size > 10_000


def test_bad_configs_is_a_usage_error(capsys):
    try:
        main(["learn", "--configs", "0"])
    except SystemExit as exc:
        assert exc.code == 2
    assert "--configs" in capsys.readouterr().err
