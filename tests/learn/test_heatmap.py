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

#: IoU floor on one unseen-object scene for the detector trained on 48 labelled scenes
#: (measured 0.43 on scene 77, 0.46-0.56 on 78-80): the 15x15 grid's 21 px cells blur the
#: plates' rims, and a block pasted near a rim sees the enamel beyond it.
MIN_IOU = 0.4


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
    scene = generate_scene(77, UNSEEN_SPEC)
    heat = thought_experiment(trained_detector, scene.image, cut)
    assert heat.grid.shape == (15, 15) and heat.pixels.shape == (240, 320)
    assert np.all((heat.grid >= 0) & (heat.grid <= 1))
    score = score_heatmap(heat, scene, SENSOR)
    assert score == score_heatmap(heat, scene, [SENSOR(p.temp_c) for p in scene.plates])
    assert score["off_mean"] < score["on_mean"]
    assert score["iou"] >= MIN_IOU
