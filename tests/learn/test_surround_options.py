"""The detector's surround options: the nearest annulus' quartiles and pairwise interactions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.learn.classifier import INTERACTION_COLUMNS, ThinDetector, ThinParams
from reflexsim.learn.detect import Box, detect_markers
from reflexsim.learn.features import (
    N_FEATURES,
    NEAR_QUANTILES,
    RING_RADII,
    candidate_features,
    feature_names,
)
from reflexsim.learn.scenes import generate_scene

from .conftest import PYRAMID, assert_gradient_matches_differences, labelled

#: A straight edge at most this far from the grasp point (in inner radii of the nearest
#: annulus) leaves at least about 40 % of the annulus on either side, well above the 25 % a
#: quartile needs to fall inside one side's pixels.
EDGE_MARGIN = 0.25
_OPP = np.array([[1 / 3, 1 / 3, 1 / 3], [1.0, -1.0, 0.0], [0.5, 0.5, -1.0]])
QUART = slice(N_FEATURES, N_FEATURES + 3 * len(NEAR_QUANTILES))


@settings(max_examples=25, deadline=None)
@given(side=st.integers(12, 20), frac=st.floats(0.0, EDGE_MARGIN), sign=st.sampled_from([-1, 1]),
       inside=st.tuples(*[st.integers(0, 255)] * 3), outside=st.tuples(*[st.integers(0, 255)] * 3))
def test_quartiles_are_the_colours_of_both_sides_of_a_rim(side, frac, sign, inside, outside):
    """Across a straight edge near the grasp point (a noiseless picture), each channel's lower
    quartile is the lesser of the two sides' colours and the upper one the greater, exactly,
    while the mean mixes them; the other columns are the default features, unchanged."""
    cx, cy = 120, 60
    img = np.empty((120, 400, 3), dtype=np.uint8)
    img[:] = outside
    img[:, :cx + sign * int(round(frac * RING_RADII[0] * side))] = inside
    box = Box(cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2)
    x = candidate_features(img, [box], near_quantiles=True)[0]
    bg = np.median(img[::2, ::2].reshape(-1, 3), axis=0) / 255.0
    a, b = _OPP @ (np.asarray(inside) / 255.0 - bg), _OPP @ (np.asarray(outside) / 255.0 - bg)
    q = x[QUART].reshape(len(NEAR_QUANTILES), 3)
    np.testing.assert_allclose(q[0], np.minimum(a, b), atol=1e-12)
    np.testing.assert_allclose(q[1], np.maximum(a, b), atol=1e-12)
    np.testing.assert_array_equal(x[:N_FEATURES], candidate_features(img, [box])[0])


def test_quartile_names_and_shape():
    names = feature_names(near_quantiles=True)
    assert names[:N_FEATURES] == feature_names() and len(names) == len(set(names))
    assert names[QUART] == ["ring1_lum_q25", "ring1_rg_q25", "ring1_yb_q25",
                            "ring1_lum_q75", "ring1_rg_q75", "ring1_yb_q75"]
    s = generate_scene(3)
    boxes = [m.box for m in detect_markers(s.image)]
    x = candidate_features(s.image, boxes, near_quantiles=True)
    assert x.shape == (len(boxes), len(names))
    # on a real (noisy) scene the lower quartile is below the upper one in every channel
    q = x[:, QUART].reshape(len(boxes), len(NEAR_QUANTILES), 3)
    assert np.all(q[:, 0] < q[:, 1])


@pytest.mark.parametrize("hidden", [0, 4])
def test_interaction_gradient_matches_finite_differences(hidden):
    det = ThinDetector(ThinParams(**{**PYRAMID, "interactions": True, "near_quantiles": True,
                                     "hidden": hidden, "weight_decay": 0.0}), seed=2)
    n = len(feature_names(near_quantiles=True))
    rng = np.random.default_rng(1)
    x = rng.random((12, n))
    y = (rng.random(12) < 0.4).astype(float)
    det._mu, det._sd = rng.random(n), 0.5 + rng.random(n)
    w = det._w.copy()
    n_pairs = INTERACTION_COLUMNS * (INTERACTION_COLUMNS + 1) // 2
    assert w.w1.shape[0] == n + n_pairs
    # raw columns and the first and last product
    assert_gradient_matches_differences(det, w, x, y, (0, 7, n, n + n_pairs - 1))
    # the products are those of the standardised columns
    z = (x - det._mu) / det._sd
    np.testing.assert_allclose(det._inputs(x)[:, n + 1], z[:, 0] * z[:, 1])


def test_options_round_trip_through_a_model_file(tmp_path):
    data = [labelled(generate_scene(k), "train" if k < 3 else "val") for k in range(4)]
    det = ThinDetector(ThinParams(**{**PYRAMID, "near_quantiles": True, "interactions": True,
                                     "epochs": 20}), seed=4)
    det.fit(data, seed=0)
    back = ThinDetector.load(det.save(tmp_path / "m.npz"))
    img = generate_scene(52).image
    boxes = [m.box for m in detect_markers(img)]
    assert back.params == det.params
    assert np.array_equal(back.probabilities(img, boxes), det.probabilities(img, boxes))
    # a default detector's file is not read as one with the options
    plain = ThinDetector(ThinParams(**{**PYRAMID, "epochs": 5}), seed=4)
    plain.fit(data, seed=0)
    assert not ThinDetector.load(plain.save(tmp_path / "p.npz")).params.near_quantiles


@pytest.mark.parametrize("rings", [1, 2, 3, 4])
def test_rings_keep_the_box_and_the_nearest_annuli(rings):
    det = ThinDetector(ThinParams(**{**PYRAMID, "rings": rings, "near_quantiles": True}), seed=0)
    names = feature_names(near_quantiles=True)
    kept = [names[i] for i in det._cols]
    assert kept[:3 * (1 + rings)] == names[:3 * (1 + rings)]
    assert kept[3 * (1 + rings):] == names[QUART]  # the quartiles are the nearest annulus'
    assert det._w.w1.shape[0] == len(kept)


def test_rings_change_the_prediction_and_bad_rings_name_the_parameter(tmp_path):
    from reflexsim.validation import ParameterError

    data = [labelled(generate_scene(k), "train" if k < 3 else "val") for k in range(4)]
    img = generate_scene(52).image
    boxes = [m.box for m in detect_markers(img)]
    det = ThinDetector(ThinParams(**{**PYRAMID, "rings": 2, "epochs": 20}), seed=4)
    det.fit(data, seed=0)
    back = ThinDetector.load(det.save(tmp_path / "r.npz"))
    assert np.array_equal(back.probabilities(img, boxes), det.probabilities(img, boxes))
    full = ThinDetector(ThinParams(**{**PYRAMID, "epochs": 20}), seed=4)
    full.fit(data, seed=0)
    assert not np.allclose(full.probabilities(img, boxes), det.probabilities(img, boxes))
    for bad in (-1, 5):  # (0 is the frame-only default)
        with pytest.raises(ParameterError, match="rings"):
            ThinParams(rings=bad)
    with pytest.raises(ParameterError, match="rings.*interactions"):
        ThinParams(**{**PYRAMID, "rings": 1, "interactions": True})
