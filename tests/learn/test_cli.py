"""``reflexsim learn`` and ``reflexsim heatmap``: board options, model files, many seeds."""

from __future__ import annotations

import json

import pytest

from reflexsim.cli import main
from reflexsim.learn.seeds import SeedTask, open_executor, run_seeds
from reflexsim.params import BoardParams


def test_learn_save_then_heatmap_from_the_model(tmp_path, capsys):
    png, fig8, model = tmp_path / "fig7.png", tmp_path / "fig8.png", tmp_path / "m.npz"
    assert main(["learn", "--configs", "4", "--seed", "3", "--json", "--no-progress",
                 "--plot", str(png), "--fig8", str(fig8), "--save", str(model)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["configs"]) == 4
    assert set(doc) == {"configs", "latter_half_perfect", "hot_picks_total"}
    assert png.stat().st_size > 10_000 and model.stat().st_size > 500
    assert fig8.stat().st_size > 10_000  # seed 3 trains in its first configuration
    out = tmp_path / "fig9.png"
    assert main(["heatmap", "--seed", "1", "--model", str(model), "--json", "--out",
                 str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"grid", "iou", "on_mean", "off_mean"}
    assert len(doc["grid"]) == 15 and all(len(r) == 15 for r in doc["grid"])
    assert 0.0 <= doc["iou"] <= 1.0
    assert out.stat().st_size > 10_000


def test_board_options_change_the_pain(tmp_path, capsys):
    # A reference pot near the top: the reflex never fires, so nothing ever hurts.
    toml = tmp_path / "numb.toml"
    toml.write_text("[comparator]\npot_ratio = 0.98\n", encoding="utf-8")
    for extra in (["--params", str(toml)], ["--set", "comparator.pot_ratio=0.98"]):
        assert main(["learn", "--configs", "3", "--seed", "3", "--json", "--no-progress",
                     *extra]) == 0
        assert json.loads(capsys.readouterr().out)["hot_picks_total"] == 0
    assert main(["learn", "--configs", "3", "--seed", "3", "--json", "--no-progress"]) == 0
    assert json.loads(capsys.readouterr().out)["hot_picks_total"] > 0


@pytest.mark.parametrize("argv, text", [
    (["learn", "--set", "comparator.pot_ratio=2"], "comparator.pot_ratio"),
    (["learn", "--set", "nonsense"], "--set"),
    (["learn", "--seeds", "5:2"], "--seeds"),
    (["heatmap", "--model", "/nonexistent/m.npz"], "model"),
])
def test_bad_input_is_one_line_exit_2(argv, text, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert text in err and err.count("\n") == 1 and "Traceback" not in err


def test_exploration_option_reaches_the_loop(capsys):
    from reflexsim.learn.loop import LoopParams, run_learning

    assert main(["learn", "--configs", "6", "--seed", "4", "--json", "--no-progress",
                 "--exploration", "uncertainty"]) == 0
    doc = json.loads(capsys.readouterr().out)
    want = run_learning(4, LoopParams(configs=6, exploration="uncertainty")).to_json()
    # (the uniform run of seed 4 differs: tests/learn/test_exploration.py)
    assert doc == json.loads(json.dumps(want))


def test_bad_configs_and_grasp_are_usage_errors(capsys):
    for argv, text in ((["learn", "--configs", "0"], "--configs"),
                       (["learn", "--grasp", "-1"], "--grasp"),
                       (["learn", "--exploration", "greedy"], "--exploration"),
                       (["heatmap", "--exploration", "greedy"], "--exploration")):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
        assert text in capsys.readouterr().err


def test_many_seeds_same_on_any_executor(tmp_path, capsys):
    tasks = [SeedTask(s, 3, BoardParams()) for s in (0, 1)]
    ref = run_seeds(tasks)
    with open_executor("thread", 2) as ex:
        assert run_seeds(tasks, ex) == ref
    png = tmp_path / "seeds.png"
    assert main(["learn", "--seeds", "0:2", "--configs", "3", "--executor", "dask", "--jobs",
                 "1", "--json", "--plot", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["seeds"] == 2
    assert [r["latter_half_perfect"] for r in doc["per_seed"]] == \
        [r.latter_half_perfect for r in ref]
    assert doc["share_perfect_latter_half"] == sum(r.perfect for r in ref) / 2
    assert png.stat().st_size > 10_000
