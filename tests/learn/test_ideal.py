"""The ideal references of the goals: a ground-truth detector and shifted board verdicts."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.learn import experiments as learn_cli
from reflexsim.learn.detect import detect_markers
from reflexsim.learn.evaluate import IdealDetector, ideal_latter_half
from reflexsim.learn.heatmap import HEAT_THRESHOLD, score_heatmap, thought_experiment
from reflexsim.learn.loop import scene_seed
from reflexsim.learn.scenes import generate_scene

from .conftest import SENSOR

#: Configurations per run (the paper's 30); the latter half is the last 15.
CONFIGS = 30
#: IoU floor of the ideal belief on one test scene: 21x16 px grid cells smoothed by 0.7 cells
#: blur the rim of a 30-38 px plate (measured 0.70-0.86 on the test scenes of seeds 0-9).
IDEAL_IOU_FLOOR = 0.65
#: Grid points this close to a plate's rim (px) are not compared: the detected grasp point of
#: a paste is within a pixel of the grid point (rounding of the paste and of the marker box).
RIM_PX = 1.5
#: A shift beyond every object's excess over the boundary (K; setpoints are at most 95 °C, the
#: boundary above the 25 °C ambient): the verdict is then "nothing hurts".
FAR_K = 100.0


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), d1=st.floats(0.1, 3.0), extra=st.floats(0.1, 5.0))
def test_shifted_verdict_loses_configurations_monotonically(seed, d1, extra):
    d2 = d1 + extra
    up0, up1, up2, dn1, dn2 = ideal_latter_half(seed, SENSOR, [0.0, d1, d2, -d1, -d2], CONFIGS)
    assert up0 == CONFIGS // 2  # the board's own verdict is perfect
    # a boundary moved further misjudges a superset of the objects
    assert up2 <= up1 <= up0 and dn2 <= dn1 <= up0


@pytest.mark.parametrize("seed", [3, 101])
def test_verdict_that_nothing_hurts_matches_the_ground_truth(seed):
    # Independent count: configurations whose blocks are all below the board's boundary
    # (found by bisection on the reflex, not by the shifted verdict).
    edge = SENSOR.boundary_c()
    want = sum(all(o.temp_c < edge for o in generate_scene(scene_seed(seed, k)).blocks)
               for k in range(CONFIGS // 2, CONFIGS))
    assert ideal_latter_half(seed, SENSOR, [FAR_K], CONFIGS) == [want]
    assert 0 < want < CONFIGS // 2  # the case says something: some configurations hurt


def test_ideal_detector_heatmap_follows_the_plates_that_hurt():
    seed = 1
    scene = learn_cli.test_scene(seed, 0, SENSOR)
    ideal = IdealDetector(scene, SENSOR)
    cut = learn_cli.cutout_for(seed)
    heat = thought_experiment(ideal, scene.image, cut)
    half = cut.shape[0] / 2.0 + 1.0
    h, w = scene.image.shape[:2]
    checked = 0
    for j, y in enumerate(heat.centres_y):
        for i, x in enumerate(heat.centres_x):
            rim = min(abs(np.hypot(x - p.cx, y - p.cy) - p.radius_px) for p in scene.plates)
            # a paste touching another object merges with it (no match): not compared
            clear = all(max(abs(x - o.cx), abs(y - o.cy)) > half + o.size_px / 2.0 + 2.0
                        for o in scene.objects)
            if half <= x <= w - 1 - half and half <= y <= h - 1 - half and rim > RIM_PX \
                    and clear:
                # the paste is found and matched wherever it lies wholly in the picture
                assert heat.raw[j, i] == ideal.belief(round(x), round(y))
                checked += 1
    assert checked > 100
    assert np.any(heat.raw == 1.0) and np.any(heat.raw == 0.0)
    score = score_heatmap(heat, scene, SENSOR)
    assert score["off_mean"] < HEAT_THRESHOLD < score["on_mean"]
    assert score["iou"] >= IDEAL_IOU_FLOOR


def test_ideal_detector_reports_every_marker_and_is_not_trainable():
    scene = generate_scene(5)
    ideal = IdealDetector(scene, SENSOR)
    dets = ideal.detect([scene.image])[0]
    assert len(dets) == len(detect_markers(scene.image))
    assert {d.confidence for d in dets} <= {0.0, 1.0}
    with pytest.raises(TypeError, match="not trained"):
        ideal.fit([], seed=0)


@pytest.mark.parametrize("seed", [1, 2])
def test_rim_profile_of_the_ideal_belief_is_a_step_at_the_rim(seed):
    from reflexsim.learn.evaluate import rim_profile

    scene = learn_cli.test_scene(seed, 0, SENSOR)
    _, heat, _, _ = learn_cli.evaluate_heatmap(IdealDetector(scene, SENSOR), seed, SENSOR)
    prof = rim_profile(heat, scene, SENSOR)
    # the belief that is right everywhere: 1 on the plate up to its rim, 0 beyond it
    assert prof["interior"][0] == 1.0 and prof["rim"][0] == 1.0 and prof["outside"][0] == 0.0
    assert all(n > 0 for _, n in prof.values())
    assert sum(n for _, n in prof.values()) <= int(heat.valid.sum())
