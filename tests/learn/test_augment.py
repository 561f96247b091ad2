"""Table I augmentation."""

from __future__ import annotations

import numpy as np
import pytest

from reflexsim.learn.augment import (
    Augmentation,
    AugmentParams,
    apply_augmentation,
    draw_augmentation,
)
from reflexsim.learn.detect import box_iou, detect_markers
from reflexsim.learn.scenes import generate_scene

N_DRAWS = 4000
#: 4.5 binomial standard deviations at p = 0.5 (sd 0.0079): a false alarm is ~1e-5 per check.
FREQ_ATOL = 0.036
#: A mapped box bounds the rotated marker, whose HSV box is a little smaller at 7°.
MIN_IOU = 0.8


def test_identity_keeps_image_and_boxes():
    s = generate_scene(1)
    boxes = [m.box for m in detect_markers(s.image)]
    img, out = apply_augmentation(s.image, boxes, Augmentation())
    assert np.array_equal(img, s.image) and out == boxes


def test_draw_frequencies_match_table_1():
    rng = np.random.default_rng(3)
    p = AugmentParams()
    draws = [draw_augmentation(rng, p) for _ in range(N_DRAWS)]
    rot = np.mean([d.angle_deg != 0.0 for d in draws])
    sca = np.mean([d.scale != 1.0 for d in draws])
    flip = np.mean([d.flip_x or d.flip_y for d in draws])
    assert rot == pytest.approx(p.p_rotate, abs=FREQ_ATOL)
    assert sca == pytest.approx(p.p_scale, abs=FREQ_ATOL)
    assert flip == pytest.approx(p.p_flip, abs=FREQ_ATOL)
    assert max(abs(d.angle_deg) for d in draws) <= p.rotate_deg
    assert all(1 - p.scale <= d.scale <= 1 + p.scale for d in draws)


@pytest.mark.parametrize("aug", [Augmentation(7.0, 1.05, True, False),
                                 Augmentation(-6.0, 0.95, False, True),
                                 Augmentation(0.0, 1.0, True, True)],
                         ids=["r+s+fx", "r-s-fy", "fxy"])
def test_boxes_follow_the_image(aug):
    s = generate_scene(4)
    boxes = [m.box for m in detect_markers(s.image)]
    img, mapped = apply_augmentation(s.image, boxes, aug)
    seen = [m.box for m in detect_markers(img)]
    h, w = img.shape[:2]
    inside = [b for b in mapped if b.x0 >= 0 and b.y0 >= 0 and b.x1 <= w - 1 and b.y1 <= h - 1]
    assert len(inside) >= len(mapped) - 1
    for b in inside:
        assert max(box_iou(b, q) for q in seen) >= MIN_IOU
