"""The thought-experiment heatmap."""

from __future__ import annotations

import numpy as np
import pytest

from reflexsim.learn.detect import detect_markers
from reflexsim.learn.experiments import UNSEEN_SPEC
from reflexsim.learn.heatmap import (
    extract_cutout,
    first_cutout,
    paste,
    score_heatmap,
    thought_experiment,
)
from reflexsim.learn.scenes import generate_scene

from .conftest import SENSOR

#: Floor of the median IoU over four unseen-object scenes for the detector trained on 48
#: labelled scenes (measured 0.34, 0.82, 0.66, 0.75 on scenes 77-80, median 0.70; the
#: scale-pyramid detector before the frame: 0.43, 0.57, 0.46, 0.49): the 15x15 grid's 21 px
#: cells blur the plates' rims, and scene 77 has a plate 0.9 K below the board's boundary, so
#: one scene alone says little.
MIN_MEDIAN_IOU = 0.6
HEATMAP_SCENES = (77, 78, 79, 80)


def test_cutout_and_paste_make_a_detectable_block():
    src = generate_scene(0).image
    cut = first_cutout(src)
    assert cut.shape[0] == cut.shape[1] and cut.shape[2] == 3
    blank = np.full_like(src, 200)
    img = paste(blank, cut, 100.0, 80.0)
    ms = detect_markers(img)
    assert len(ms) == 1
    assert ms[0].grasp_x == pytest.approx(100.0, abs=0.6)
    assert ms[0].grasp_y == pytest.approx(80.0, abs=0.6)
    # pasting half outside the image clips without error
    assert paste(blank, cut, 0.0, 0.0).shape == src.shape


def test_cutout_near_border_is_refused():
    src = generate_scene(0).image
    m = detect_markers(src)[0]
    with pytest.raises(ValueError, match="border"):
        extract_cutout(src[:int(m.grasp_y) + 2], m)


def test_heatmap_finds_the_plates_that_hurt(trained_detector):
    cut = first_cutout(generate_scene(0).image)
    ious = []
    for k in HEATMAP_SCENES:
        scene = generate_scene(k, UNSEEN_SPEC)
        heat = thought_experiment(trained_detector, scene.image, cut)
        assert heat.grid.shape == (15, 15) and heat.pixels.shape == (240, 320)
        assert np.all((heat.grid >= 0) & (heat.grid <= 1))
        score = score_heatmap(heat, scene, SENSOR)
        assert score == score_heatmap(heat, scene, [SENSOR(p.temp_c) for p in scene.plates])
        assert score["off_mean"] < score["on_mean"]
        ious.append(score["iou"])
    assert np.median(ious) >= MIN_MEDIAN_IOU


class _Constant:
    """A detector believing every marker hot with one confidence (a unit test's fake)."""

    trained = True

    def __init__(self, p: float) -> None:
        self.p = p

    def detect(self, images):
        from reflexsim.learn.classifier import HotDetection
        from reflexsim.learn.detect import enlarge
        from reflexsim.learn.features import BOX_SCALE

        return [[HotDetection(enlarge(m.box, BOX_SCALE), self.p) for m in detect_markers(img)]
                for img in images]


def test_object_footprint_covers_the_objects_and_nothing_else():
    from dataclasses import replace

    from reflexsim.learn.scenes import object_footprint

    scene = generate_scene(77, UNSEEN_SPEC)
    mask = object_footprint(scene)
    assert all(mask[round(o.cy), round(o.cx)] for o in scene.objects)
    assert not object_footprint(replace(scene, objects=())).any()
    # each object's pixels lie within its bounding square plus its shadow's offset and edge
    yy, xx = np.mgrid[0:mask.shape[0], 0:mask.shape[1]]
    near = np.zeros_like(mask)
    for o in scene.objects:
        near |= np.maximum(np.abs(xx - o.cx), np.abs(yy - o.cy)) <= o.size_px / 2.0 + 3.0
    assert not (mask & ~near).any()


@pytest.mark.parametrize("p", [0.3, 0.8])
def test_occupied_points_are_skipped_and_filled_not_zero(p):
    from reflexsim.learn.heatmap import occupied_mask

    cut = first_cutout(generate_scene(0).image)
    scene = generate_scene(77, UNSEEN_SPEC)
    bare = thought_experiment(_Constant(p), scene.image, cut)
    heat = thought_experiment(_Constant(p), scene.image, cut, occupied=occupied_mask(scene))
    skipped = ~heat.valid
    assert skipped.any() and heat.valid.any()
    assert np.all(np.isnan(heat.raw[skipped])) and np.all(heat.raw[heat.valid] == p)
    # a belief that is p wherever a block can stand is p everywhere once skips are filled
    assert np.allclose(heat.grid, p) and np.allclose(heat.pixels, p)
    # without the mask a paste onto another block merges with it: belief 0 there
    assert np.any(bare.raw == 0.0)
