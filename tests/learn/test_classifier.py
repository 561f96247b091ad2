"""The thin detector: protocol, training, snapshots."""

from __future__ import annotations

import numpy as np

from reflexsim.learn.classifier import CONF_THRESHOLD, HotDetector, ThinDetector, ThinParams
from reflexsim.learn.detect import detect_markers
from reflexsim.learn.scenes import generate_scene

from .conftest import labelled

#: Most misjudged blocks allowed in the 30 held-out scenes (126 blocks): the logistic model
#: over the box and plate context, trained on 20 labelled scenes, misjudged none; one is
#: allowed for a block on a plate's very rim.
MAX_ERRORS = 1


def test_is_a_hot_detector():
    assert isinstance(ThinDetector(), HotDetector)


def test_untrained_detects_nothing():
    assert ThinDetector().detect([generate_scene(0).image]) == [[]]


def test_learns_hot_from_labelled_scenes(trained_detector):
    errors = total = 0
    for seed in range(900, 930):
        s = generate_scene(seed)
        ms = detect_markers(s.image)
        p = trained_detector.probabilities(s.image, [m.box for m in ms])
        for m, q in zip(ms, p, strict=True):
            hot = s.object_at(m.grasp_x, m.grasp_y).hot
            total += 1
            errors += (hot and q < 1 / 3) or (not hot and q >= CONF_THRESHOLD)
    assert total > 60
    assert errors <= MAX_ERRORS


def test_detect_reports_only_confident_boxes(trained_detector):
    hits = 0
    for seed in range(900, 910):
        s = generate_scene(seed)
        dets = trained_detector.detect([s.image])[0]
        assert all(d.confidence >= CONF_THRESHOLD for d in dets)
        hits += sum(s.object_at(d.box.cx, d.box.cy).hot for d in dets)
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
