"""Stove scenes: determinism, ground truth, layout rules, PNG + JSON round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reflexsim.learn.scenes import (
    INDICATOR_GAP_PX,
    INDICATOR_RADIUS_PX,
    INDICATOR_SEPARATION_PX,
    SceneSpec,
    generate_scene,
    hot_mask_of,
    load_scene,
    save_scene,
)
from reflexsim.validation import ParameterError

SEEDS = range(40)


def test_same_seed_same_scene():
    a, b = generate_scene(7), generate_scene(7)
    assert np.array_equal(a.image, b.image)
    assert a.plates == b.plates and a.objects == b.objects


def test_different_seeds_differ():
    assert not np.array_equal(generate_scene(1).image, generate_scene(2).image)


@pytest.mark.parametrize("seed", SEEDS)
def test_ground_truth_and_layout(seed):
    s = generate_scene(seed, SceneSpec(unseen=2, distractors_max=2))
    assert s.image.shape == (240, 320, 3) and s.image.dtype == np.uint8
    assert 2 <= len(s.plates) <= 4
    assert any(p.on for p in s.plates) and not all(p.on for p in s.plates)
    for o in s.objects:
        on = [i for i, p in enumerate(s.plates) if math.hypot(o.cx - p.cx, o.cy - p.cy)
              <= p.radius_px]
        assert on == ([o.plate] if o.plate >= 0 else [])
        assert o.hot == (o.plate >= 0 and s.plates[o.plate].on)
        assert (o.temp_c > s.spec.ambient_c) == o.hot
    own = INDICATOR_GAP_PX + INDICATOR_RADIUS_PX
    for i, p in enumerate(s.plates):
        assert math.hypot(p.light_x - p.cx, p.light_y - p.cy) == pytest.approx(p.radius_px + own)
        for j, q in enumerate(s.plates):
            if i != j:
                d = math.hypot(q.light_x - p.cx, q.light_y - p.cy)
                assert d >= 2 * p.radius_px + INDICATOR_SEPARATION_PX
    assert np.array_equal(s.hot_mask, hot_mask_of(s.plates, 320, 240))
    assert s.hot_mask.any()


def test_unseen_objects_have_no_marker_and_truth():
    s = generate_scene(3, SceneSpec(unseen=4))
    unseen = [o for o in s.objects if o.kind in ("disc", "triangle", "bar")]
    assert len(unseen) == 4
    assert all(o.marker_px == 0.0 for o in unseen)


def test_save_load_round_trip(tmp_path):
    s = generate_scene(11, SceneSpec(unseen=1))
    paths = save_scene(s, tmp_path / "scene")
    assert all(p.is_file() for p in paths)
    t = load_scene(tmp_path / "scene")
    assert np.array_equal(t.image, s.image)
    assert np.array_equal(t.hot_mask, s.hot_mask)
    assert t.plates == s.plates and t.objects == s.objects and t.seed == s.seed
    assert t.spec == s.spec


def test_load_missing_file_is_parameter_error(tmp_path):
    with pytest.raises(ParameterError, match="file not found"):
        load_scene(tmp_path / "nothing")


def test_bad_spec_names_field():
    with pytest.raises(ParameterError, match="plates_min"):
        SceneSpec(plates_min=4, plates_max=3)
    with pytest.raises(ParameterError, match="p_on_plate"):
        SceneSpec(p_on_plate=1.5)
