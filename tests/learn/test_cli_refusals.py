"""Every ``learn``/``heatmap`` option refuses bad input before any training: one line that
names the option, its unit and its allowed range, exit 2, never a traceback."""

from __future__ import annotations

import numpy as np
import pytest

from reflexsim.cli import main
from reflexsim.cli.learn import CONFIGS_MAX
from reflexsim.learn.loop import LoopParams
from reflexsim.validation import ParameterError


def _exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:  # argparse's usage errors
        return int(exc.code)


@pytest.mark.parametrize("argv, needles", [
    (["learn", "--configs", "0"], ["--configs", "configurations", "[1, 10000]"]),
    (["learn", "--configs", "-3"], ["--configs", "[1, 10000]"]),
    (["heatmap", "--configs", "1e9"], ["--configs", "[1, 10000]"]),
    (["learn", "--configs", "nan"], ["--configs", "whole number", "[1, 10000]"]),
    (["learn", "--configs", "2.5"], ["--configs", "whole number"]),
    (["learn", "--seed", "-1"], ["--seed", "allowed range"]),
    (["heatmap", "--seed", "nan"], ["--seed", "whole number"]),
    (["learn", "--seeds", "5:5"], ["--seeds", "0 <= START < STOP", "runs nothing"]),
    (["learn", "--seeds", "a:b"], ["--seeds", "0 <= START < STOP"]),
    (["learn", "--seeds", "9:3"], ["--seeds", "runs nothing"]),
    (["learn", "--seeds=-1:3"], ["--seeds", "0 <= START"]),
    (["learn", "--seeds", "0:nan"], ["--seeds", "START:STOP"]),
    (["learn", "--grasp", "0"], ["--grasp", "(0, 1e4] s"]),
    (["heatmap", "--grasp", "nan"], ["--grasp", "(0, 1e4] s"]),
    (["learn", "--grasp", "inf"], ["--grasp", "(0, 1e4] s"]),
    (["learn", "--jobs", "nan", "--seeds", "0:2"], ["--jobs", "[0, 4096] workers"]),
    (["learn", "--set", "scenario.ambient_c=nan"], ["scenario.ambient_c", "degC"]),
    (["heatmap", "--set", "comparator.pot_ratio=2", "--model", "x.npz"],
     ["comparator.pot_ratio"]),
])
def test_bad_values_are_one_line_exit_2(argv, needles, capsys):
    assert _exit_code(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in err, (n, err)


def test_configs_cap_is_the_loops():
    LoopParams(configs=CONFIGS_MAX)
    with pytest.raises(ParameterError, match="configs"):
        LoopParams(configs=CONFIGS_MAX + 1)


def _files(tmp_path):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    pickled = tmp_path / "object.npz"
    with open(pickled, "wb") as fh:  # an .npy file holding a pickled object
        np.save(fh, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    cut = tmp_path / "cut.npz"
    with open(cut, "wb") as fh:
        np.savez(fh, meta=np.array("{}"), w0=np.zeros(3))
    cut.write_bytes(cut.read_bytes()[:60])  # a truncated archive
    return {"junk": junk, "pickled": pickled, "cut": cut, "folder": tmp_path,
            "missing": tmp_path / "none.npz"}


@pytest.mark.parametrize("case, needle", [
    ("junk", "not a reflexsim model"), ("pickled", "not a reflexsim model"),
    ("cut", "not a reflexsim model"), ("folder", "is a directory"),
    ("missing", "file not found")])
def test_bad_model_files_are_one_line_exit_2(case, needle, tmp_path, capsys):
    path = _files(tmp_path)[case]
    assert _exit_code(["heatmap", "--model", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "model" in err, err
    # numpy's advice to unpickle an unknown file is not repeated
    assert "unsafely" not in err and "allow_pickle" not in err


@pytest.mark.parametrize("opt", ["--save", "--plot", "--fig8"])
def test_unwritable_outputs_are_refused_before_training(opt, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    for target in (blocker / "sub" / "m.npz", tmp_path / "no" / "such" / "dir" / "m.png"):
        assert _exit_code(["learn", opt, str(target), "--configs", "2", "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and opt in err, err
    assert _exit_code(["heatmap", "--out", str(blocker / "h.png"), "--no-progress"]) == 2
    assert "--plot" in capsys.readouterr().err
