"""Features of the thin detector: the plate context and the feature sets."""

from __future__ import annotations

import numpy as np
import pytest

from reflexsim.learn.classifier import ThinDetector, ThinParams
from reflexsim.learn.cli import UNSEEN_SPEC
from reflexsim.learn.detect import Box, detect_markers
from reflexsim.learn.features import (
    N_CLASSES,
    N_FEATURES,
    N_LOCAL_FEATURES,
    candidate_features,
    colour_classes,
    feature_columns,
    find_plates,
    plate_context,
)
from reflexsim.learn.heatmap import first_cutout
from reflexsim.learn.scenes import generate_scene

#: Plate centre and radius from the dark region's bounding box: pixel quantisation and the
#: one-pixel soft rim bound the error (measured ≤ 0.63 px over 60 scenes).
PLATE_GEOMETRY_TOL_PX = 1.0
RED = 1 + 3  # plate_context column of the red class (after "on")


def _scenes():
    return [generate_scene(s, UNSEEN_SPEC if s % 2 else None) for s in range(200, 230)]


def test_find_plates_recovers_every_plate():
    for s in _scenes():
        found = find_plates(colour_classes(s.image))
        assert len(found) == len(s.plates)
        for p in s.plates:
            q = min(found, key=lambda q: np.hypot(q.cx - p.cx, q.cy - p.cy))
            assert np.hypot(q.cx - p.cx, q.cy - p.cy) <= PLATE_GEOMETRY_TOL_PX
            assert q.radius_px == pytest.approx(p.radius_px, abs=PLATE_GEOMETRY_TOL_PX)


def test_plate_context_is_the_visual_evidence_of_heat():
    # "on a plate" and "its surroundings are redder than the other plates'" is exactly "hot":
    # the evidence is in the picture, the classifier only has to weigh it.
    n = 0
    for s in _scenes():
        ms = detect_markers(s.image)
        f = plate_context(colour_classes(s.image), [m.box for m in ms])
        for m, row in zip(ms, f, strict=True):
            o = s.object_at(m.grasp_x, m.grasp_y)
            assert row[0] == (1.0 if o.plate >= 0 else 0.0)
            assert (row[0] > 0.5 and row[RED] > 0.0) == o.hot
            n += 1
    assert n > 60


def test_plate_context_without_plates_is_zero():
    blank = np.full((120, 160), 2, dtype=np.uint8)  # all "light"
    f = plate_context(blank, [Box(10, 10, 20, 20)])
    assert f.shape == (1, 1 + N_CLASSES) and not f.any()


def test_candidate_features_shape_and_feature_sets():
    s = generate_scene(3)
    boxes = [m.box for m in detect_markers(s.image)]
    x = candidate_features(colour_classes(s.image), boxes)
    assert x.shape == (len(boxes), N_FEATURES) and np.all(np.isfinite(x))
    plates = feature_columns("plates")
    assert plates.size == N_CLASSES + N_CLASSES  # box + surroundings ("on" left out)
    assert N_LOCAL_FEATURES not in plates
    assert feature_columns("all").size == N_FEATURES - 1  # all but the bare "on"
    with pytest.raises(ValueError, match="context"):
        feature_columns("nope")


def test_cutout_carries_no_background():
    # A block that stood on a plate must not bring dark plate pixels along to the heatmap.
    for seed in range(6):
        cut = first_cutout(generate_scene(seed).image)
        assert not np.any(colour_classes(cut) == 0)


def test_pos_weight_gradient_matches_finite_differences():
    det = ThinDetector(ThinParams(pos_weight=3.0, weight_decay=0.0), seed=2)
    rng = np.random.default_rng(0)
    x = rng.random((12, det._cols.size))
    y = (rng.random(12) < 0.3).astype(float)
    w = det._w.copy()
    _, grads = det._loss_grad(w, x, y)
    h = 1e-6
    for k in range(5):
        wp, wm = w.copy(), w.copy()
        wp.w1[k, 0] += h
        wm.w1[k, 0] -= h
        num = (det._loss_grad(wp, x, y, grad=False)[0]
               - det._loss_grad(wm, x, y, grad=False)[0]) / (2 * h)
        assert grads[0][k, 0] == pytest.approx(num, rel=1e-5, abs=1e-9)
