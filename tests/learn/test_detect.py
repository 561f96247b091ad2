"""HSV detection of the green markers."""

from __future__ import annotations

import numpy as np
import pytest

from reflexsim.learn.detect import Box, box_iou, detect_markers, enlarge, green_mask, green_mask_hsv
from reflexsim.learn.scenes import SceneSpec, generate_scene

#: Grasp point error (px): the marker's anti-aliased edge pixels straddle the HSV band, which
#: moves the region's centroid by a fraction of a pixel.
GRASP_ATOL_PX = 0.6
#: Box side error (px): one edge pixel column/row in or out of the band.
SIDE_ATOL_PX = 1.5


@pytest.mark.parametrize("seed", range(25))
def test_every_block_found_and_nothing_else(seed):
    s = generate_scene(seed, SceneSpec(unseen=3, distractors_max=2))
    found = detect_markers(s.image)
    assert len(found) == len(s.blocks)
    for m in found:
        o = s.object_at(m.grasp_x, m.grasp_y)
        assert o is not None and o.kind == "block"
        assert abs(m.grasp_x - o.cx) <= GRASP_ATOL_PX and abs(m.grasp_y - o.cy) <= GRASP_ATOL_PX
        assert abs(m.box.width - o.marker_px) <= SIDE_ATOL_PX


def test_integer_mask_matches_hsv_reference_on_scenes():
    for seed in range(5):
        img = generate_scene(seed, SceneSpec(unseen=3)).image
        assert np.array_equal(green_mask(img), green_mask_hsv(img))


def test_integer_mask_matches_hsv_reference_on_noise():
    img = np.random.default_rng(0).integers(0, 256, (200, 200, 3), dtype=np.uint8)
    # float32 HSV rounds at the exact band edges; allow those pixels only (< 0.1 %).
    assert np.mean(green_mask(img) != green_mask_hsv(img)) < 1e-3


def test_box_helpers():
    a = Box(0, 0, 10, 10)
    assert box_iou(a, a) == 1.0
    assert box_iou(a, Box(20, 20, 30, 30)) == 0.0
    assert box_iou(a, Box(5, 0, 15, 10)) == pytest.approx(50 / 150)
    b = enlarge(a, 1.4)
    assert (b.width, b.cx, b.cy) == (pytest.approx(14.0), 5.0, 5.0)


def test_bad_image_shape():
    with pytest.raises(ValueError, match="shape"):
        detect_markers(np.zeros((10, 10)))
