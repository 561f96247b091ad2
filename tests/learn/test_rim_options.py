"""The detector's rim options: the nearest annulus' median and the training context jitter."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.learn.classifier import ThinDetector, ThinParams, TrainingImage
from reflexsim.learn.detect import Box, detect_markers
from reflexsim.learn.features import RING_RADII, candidate_features, feature_names
from reflexsim.learn.scenes import generate_scene
from reflexsim.validation import ParameterError

from .conftest import PYRAMID, labelled

NEAR = slice(3, 6)  # the nearest annulus' luminance, red-green and yellow-blue columns
#: Lattice pixels (stride 2) of the nearest annulus a straight edge this far (px) from the
#: grasp point leaves on its far side are a clear minority: the annulus spans radii
#: 0.99-1.4 marker sides, so at 1/4 of its inner radius the minority is about 40 % of it.
EDGE_MARGIN = 0.25


def _edge_image(width, height, cx, edge_x, inside, outside):
    """Uniform ``outside`` colour with ``inside`` for x < ``edge_x`` (a straight rim)."""
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = outside
    img[:, :edge_x] = inside
    return img


@settings(max_examples=25, deadline=None)
@given(side=st.integers(12, 20), frac=st.floats(EDGE_MARGIN, 0.9), sign=st.sampled_from([-1, 1]),
       inside=st.tuples(*[st.integers(0, 255)] * 3), outside=st.tuples(*[st.integers(0, 255)] * 3))
def test_near_median_is_the_colour_under_the_grasp_point(side, frac, sign, inside, outside):
    """The median of the nearest annulus is exactly the colour on the grasp point's side of a
    straight edge (a noiseless picture), wherever the edge cuts the annulus; the mean mixes."""
    cx, cy = 120, 60
    edge_x = cx + sign * int(round(frac * RING_RADII[0] * side))
    img = _edge_image(400, 120, cx, edge_x, inside, outside)
    box = Box(cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2)
    med = candidate_features(img, [box], near_median=True)[0]
    mean = candidate_features(img, [box])[0]
    opp = np.array([[1 / 3, 1 / 3, 1 / 3], [1.0, -1.0, 0.0], [0.5, 0.5, -1.0]])
    bg = np.median(img[::2, ::2].reshape(-1, 3), axis=0) / 255.0
    under = np.asarray(inside if sign > 0 else outside) / 255.0
    np.testing.assert_allclose(med[NEAR], opp @ (under - bg), atol=1e-12)
    # every other column is the mean-based feature, unchanged
    np.testing.assert_array_equal(np.delete(med, NEAR), np.delete(mean, NEAR))


def test_near_median_names_and_default_unchanged():
    assert feature_names(near_median=True)[NEAR] == ["ring1_lum_median", "ring1_rg_median",
                                                      "ring1_yb_median"]
    assert feature_names(near_median=True)[:3] == feature_names()[:3]
    s = generate_scene(3)
    boxes = [m.box for m in detect_markers(s.image)]
    x = candidate_features(s.image, boxes)
    assert np.array_equal(x, candidate_features(s.image, boxes, near_median=False))
    # on a real scene the median differs from the mean somewhere (noise, coil rings, rims)
    assert not np.array_equal(x[:, NEAR], candidate_features(s.image, boxes,
                                                             near_median=True)[:, NEAR])


def test_near_median_model_file_round_trip(tmp_path):
    data = [labelled(generate_scene(k), "train" if k < 3 else "val") for k in range(4)]
    det = ThinDetector(ThinParams(**{**PYRAMID, "near_median": True, "epochs": 20}), seed=4)
    det.fit(data, seed=0)
    back = ThinDetector.load(det.save(tmp_path / "m.npz"))
    img = generate_scene(52).image
    boxes = [m.box for m in detect_markers(img)]
    assert back.params.near_median
    assert np.array_equal(back.probabilities(img, boxes), det.probabilities(img, boxes))


@settings(max_examples=20, deadline=None)
@given(jitter=st.floats(0.01, 2.0), seed=st.integers(0, 2**31 - 1))
def test_context_jitter_moves_boxes_within_bounds_and_is_seeded(jitter, seed):
    boxes = [Box(10.0, 20.0, 26.0, 36.0), Box(50.0, 60.0, 64.0, 74.0)]
    a = ThinDetector(ThinParams(context_jitter=jitter), seed=seed)
    b = ThinDetector(ThinParams(context_jitter=jitter), seed=seed)
    ja, jb = a._jitter(boxes), b._jitter(boxes)
    assert ja == jb and a._jitter(boxes) != ja  # seeded, and a fresh draw per image
    for old, new in zip(boxes, ja, strict=True):
        side = 0.5 * (old.width + old.height)
        assert (new.width, new.height) == pytest.approx((old.width, old.height))
        assert abs(new.cx - old.cx) <= jitter * side and abs(new.cy - old.cy) <= jitter * side


def test_context_jitter_only_on_training_images():
    scene = generate_scene(7)
    t = labelled(scene, "train")
    v = TrainingImage(t.image, t.hot, t.cold, "val")
    plain = ThinDetector(seed=1)
    jit = ThinDetector(ThinParams(context_jitter=0.5), seed=1)
    assert np.array_equal(jit._features(v).x, plain._features(v).x)
    assert not np.array_equal(jit._features(t).x, plain._features(t).x)
    data = [labelled(generate_scene(k), "train" if k < 3 else "val") for k in range(4)]
    r1 = ThinDetector(ThinParams(context_jitter=0.5, epochs=10), seed=2).fit(data, seed=0)
    r2 = ThinDetector(ThinParams(context_jitter=0.5, epochs=10), seed=2).fit(data, seed=0)
    assert r1 == r2


def test_bad_context_jitter_names_the_parameter():
    with pytest.raises(ParameterError, match="context_jitter"):
        ThinParams(context_jitter=-0.1)
    with pytest.raises(ParameterError, match="context_jitter"):
        ThinParams(context_jitter=3.0)
