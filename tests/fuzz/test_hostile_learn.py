"""Hostile inputs of ``learn`` and ``heatmap`` (found in the round-3 audit): each hung, took
all memory, was silently skipped or was a traceback before its fix. Every case is refused
before any training, so the file runs in seconds."""

from __future__ import annotations

import json

import numpy as np
import pytest

from reflexsim.errors import ParameterError
from reflexsim.learn.classifier import ThinDetector, ThinParams
from reflexsim.learn.seeds import MAX_SEEDS, parse_seed_range

from .tally import run_cli


@pytest.mark.parametrize("argv, needle", [
    (["learn", "--seeds", "0:99999999999"], "at most 100,000 seeds"),
    (["learn", "--seeds", f"{2**64}:{2**64 + 1}"], "below 2**64"),
    (["learn", "--seeds", "0:2000", "--configs", "30"], "more than 3600 s"),
    (["learn", "--seeds", "0:2", "--jobs", "99999"], "--jobs"),
    (["learn", "--seeds", "0:2", "--jobs", "-1"], "--jobs"),
    (["heatmap", "--model", ""], "--model"),
    (["learn", "--save", "", "--configs", "2"], "--save"),
    (["learn", "--fig8", "", "--configs", "2"], "--fig8"),
])
def test_refused_in_one_line(argv, needle):
    o = run_cli(argv, bad=True)
    assert o.kind == "clear_error", o
    assert needle in o.stderr, o.stderr


def test_seed_range_cap_is_the_documented_one():
    assert len(parse_seed_range(f"5:{5 + MAX_SEEDS}")) == MAX_SEEDS
    with pytest.raises(ParameterError, match="at most"):
        parse_seed_range(f"5:{6 + MAX_SEEDS}")


def _saved(tmp_path):
    return ThinDetector(ThinParams(), seed=3).save(tmp_path / "ok.npz")


def _rewrite(src, dst, *, meta=None, drop=None, arrays=None):
    """A copy of the model ``src`` at ``dst``: ``meta`` maps its settings (a dict) to new
    ones (any JSON), ``drop`` removes an array, ``arrays`` replaces some."""
    with np.load(src, allow_pickle=False) as z:
        items = {k: z[k] for k in z.files}
    if meta is not None:
        items["meta"] = np.array(json.dumps(meta(json.loads(str(items["meta"])))))
    if drop:
        items.pop(drop)
    items.update(arrays or {})
    with open(dst, "wb") as fh:
        np.savez(fh, **items)
    return dst


def _without_params(m):
    m.pop("params")
    return m


def _nan_first(ok):
    with np.load(ok, allow_pickle=False) as z:
        w0 = z["w0"].copy()
    w0[0] = np.nan
    return {"w0": w0}


@pytest.mark.parametrize("case, needle", [
    ("directory", "is a directory"),
    ("device", "not a regular file"),
    ("missing", "file not found"),
    ("garbage", "not a reflexsim model"),
    ("meta_list", "made for other features"),
    ("no_params", "damaged"),
    ("bad_params", "bad settings"),
    ("unknown_param", "damaged"),
    ("no_weight", "not a reflexsim model"),
    ("wrong_shape", "damaged"),
    ("nan_weight", "damaged"),
])
def test_damaged_model_is_one_parameter_error(tmp_path, case, needle):
    ok = _saved(tmp_path)
    bad = tmp_path / "bad.npz"
    if case == "directory":
        bad = tmp_path
    elif case == "device":
        bad = "/dev/zero"
    elif case == "missing":
        bad = tmp_path / "none.npz"
    elif case == "garbage":
        bad.write_bytes(b"PK\x03\x04 not really a zip")
    elif case == "meta_list":
        _rewrite(ok, bad, meta=lambda m: [1, 2])
    elif case == "no_params":
        _rewrite(ok, bad, meta=_without_params)
    elif case == "bad_params":
        _rewrite(ok, bad, meta=lambda m: {**m, "params": {"epochs": -5}})
    elif case == "unknown_param":
        _rewrite(ok, bad, meta=lambda m: {**m, "params": {"rm -rf": 1}})
    elif case == "no_weight":
        _rewrite(ok, bad, drop="w3")
    elif case == "wrong_shape":
        _rewrite(ok, bad, arrays={"w0": np.zeros((3, 1))})
    elif case == "nan_weight":
        _rewrite(ok, bad, arrays=_nan_first(ok))
    with pytest.raises(ParameterError, match=needle):
        ThinDetector.load(bad)


def test_saved_model_still_loads(tmp_path):
    det = ThinDetector.load(_saved(tmp_path))
    assert det.seed == 3 and not det.trained
