"""Features of the thin detector: a scale pyramid of colour contrasts with the picture."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.learn.classifier import ThinDetector, ThinParams
from reflexsim.learn.detect import Box, detect_markers
from reflexsim.learn.features import (
    N_FEATURES,
    RING_RADII,
    candidate_features,
    feature_names,
    scene_colour,
)
from reflexsim.learn.heatmap import first_cutout
from reflexsim.learn.scenes import SceneSpec, generate_scene, rerender

from .conftest import PYRAMID, assert_gradient_matches_differences

RG = [feature_names().index(f"ring{k}_rg") for k in range(1, 3)]


def test_shape_names_and_geometric_scales():
    s = generate_scene(3)
    boxes = [m.box for m in detect_markers(s.image)]
    x = candidate_features(s.image, boxes)
    assert x.shape == (len(boxes), N_FEATURES) and np.all(np.isfinite(x))
    assert len(feature_names()) == N_FEATURES == len(set(feature_names()))
    ratios = np.array(RING_RADII[1:]) / np.array(RING_RADII[:-1])
    np.testing.assert_allclose(ratios, np.sqrt(2.0), rtol=1e-12)
    assert RING_RADII[0] == pytest.approx(0.7 * np.sqrt(2.0))  # the 1.4x box's circumcircle


def test_no_scene_constants_in_the_features():
    # The features module must not import the scene generator or restate its layout.
    from pathlib import Path

    import reflexsim.learn.features as f

    src = Path(f.__file__).read_text(encoding="utf-8")
    assert "scenes" not in src and "PLATE" not in src and "INDICATOR" not in src


@settings(max_examples=15, deadline=None)
@given(shift=st.integers(-30, 30), seed=st.integers(0, 50))
def test_contrast_ignores_a_uniform_colour_shift(shift, seed):
    """Mean minus median: adding a constant to every channel (away from clipping) changes
    nothing but rounding."""
    s = generate_scene(seed)
    img = s.image.astype(int)
    if img.min() + shift < 0 or img.max() + shift > 255:
        return
    boxes = [m.box for m in detect_markers(s.image)]
    a = candidate_features(s.image, boxes)
    b = candidate_features((img + shift).astype(np.uint8), boxes)
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_red_green_contrast_grows_with_plate_temperature():
    # A graded cue stays graded: the annuli's red-green contrast of blocks on plates rises
    # monotonically with the plate temperature.
    checked = 0
    for seed in range(8):
        s = generate_scene(seed)
        on = [m.box for m in detect_markers(s.image)
              if s.object_at(m.grasp_x, m.grasp_y).plate >= 0]
        if not on:
            continue
        rows = [candidate_features(rerender(s, [t] * len(s.plates)).image, on)[:, RG]
                for t in (25.0, 45.0, 65.0, 85.0)]
        assert np.all(np.diff(np.stack(rows), axis=0) > 0)
        checked += len(on)
    assert checked >= 5


def test_background_is_the_picture_median_and_outside_is_zero():
    s = generate_scene(0)
    np.testing.assert_allclose(scene_colour(s.image), np.median(
        s.image[::2, ::2].reshape(-1, 3), axis=0) / 255.0)
    far = candidate_features(s.image, [Box(-500, -500, -484, -484)])
    assert not far.any()


def test_cutout_carries_no_background():
    # A block that stood on a plate must not bring plate pixels along to the heatmap: every
    # cutout pixel is the block's cream or the marker's green.
    for seed in range(6):
        scene = generate_scene(seed, SceneSpec(p_on_plate=0.9, blocks_max=3))
        cut = first_cutout(scene.image).astype(int)
        assert np.all(cut.max(axis=2) > 120)


def test_pos_weight_gradient_matches_finite_differences():
    det = ThinDetector(ThinParams(**{**PYRAMID, "pos_weight": 3.0, "weight_decay": 0.0}), seed=2)
    rng = np.random.default_rng(0)
    x = rng.random((12, N_FEATURES))
    y = (rng.random(12) < 0.3).astype(float)
    det._mu, det._sd = rng.random(N_FEATURES), 0.5 + rng.random(N_FEATURES)
    w = det._w.copy()
    assert_gradient_matches_differences(det, w, x, y, range(5))
