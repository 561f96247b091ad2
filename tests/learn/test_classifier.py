"""The thin detector: protocol, training on board-labelled scenes, snapshots, model files."""

from __future__ import annotations

import numpy as np
import pytest

from reflexsim.learn.classifier import CONF_THRESHOLD, HotDetector, ThinDetector, ThinParams
from reflexsim.learn.detect import detect_markers
from reflexsim.learn.evaluate import agreement, held_out_scenes, learned_boundary_c
from reflexsim.learn.scenes import generate_scene
from reflexsim.validation import ParameterError

from .conftest import SENSOR, labelled

#: Least agreement with the board on 162 held-out grasps for the detector trained on 48 fully
#: labelled scenes (measured 0.994: one block near the boundary temperature is misjudged).
MIN_AGREEMENT = 0.97
#: The learned boundary against the board's (measured 0.46 K below it): the glow changes by
#: 2.1 DN of red per K, and the labelled examples nearest the boundary are a few K apart.
BOUNDARY_TOL_K = 2.0


def test_is_a_hot_detector():
    assert isinstance(ThinDetector(), HotDetector)


def test_untrained_detects_nothing():
    assert ThinDetector().detect([generate_scene(0).image]) == [[]]


def test_learns_the_boards_hot_set_from_labelled_scenes(trained_detector):
    share, n, *_ = agreement(trained_detector, SENSOR, held_out_scenes(40))
    assert n > 100
    assert share >= MIN_AGREEMENT
    edge = learned_boundary_c(trained_detector, held_out_scenes(8, 1000))
    assert edge == pytest.approx(SENSOR.boundary_c(), abs=BOUNDARY_TOL_K)


def test_detect_reports_only_confident_boxes(trained_detector):
    hits = 0
    for seed in range(900, 910):
        s = generate_scene(seed)
        dets = trained_detector.detect([s.image])[0]
        assert all(d.confidence >= CONF_THRESHOLD for d in dets)
        hits += sum(SENSOR(s.object_at(d.box.cx, d.box.cy).temp_c) for d in dets)
    assert hits > 0


def test_fit_is_deterministic_and_state_round_trips():
    data = [labelled(generate_scene(k), "train" if k < 3 else "val") for k in range(4)]
    a, b = ThinDetector(ThinParams(hidden=8), seed=1), ThinDetector(ThinParams(hidden=8), seed=1)
    ra, rb = a.fit(data, seed=0), b.fit(data, seed=0)
    assert ra == rb and ra.val_loss <= ra.train_loss + 1.0
    img = generate_scene(50).image
    boxes = [m.box for m in detect_markers(img)]
    pa = a.probabilities(img, boxes)
    assert np.array_equal(pa, b.probabilities(img, boxes))
    snap = a.state()
    a.fit(data, seed=1)
    a.load_state(snap)
    assert np.array_equal(a.probabilities(img, boxes), pa)


def test_model_file_round_trip(tmp_path, trained_detector):
    path = trained_detector.save(tmp_path / "m.npz")
    back = ThinDetector.load(path)
    img = generate_scene(51).image
    boxes = [m.box for m in detect_markers(img)]
    assert np.array_equal(back.probabilities(img, boxes),
                          trained_detector.probabilities(img, boxes))
    assert back.params == trained_detector.params and back.trained


def test_bad_model_files_name_the_parameter(tmp_path):
    with pytest.raises(ParameterError, match="model.*file not found"):
        ThinDetector.load(tmp_path / "none.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ParameterError, match="not a reflexsim model"):
        ThinDetector.load(junk)
