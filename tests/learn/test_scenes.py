"""Stove scenes: determinism, thermal history, graded glow, layout rules, PNG + JSON round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.learn.scenes import (
    INDICATOR_GAP_PX,
    INDICATOR_RADIUS_PX,
    INDICATOR_SEPARATION_PX,
    SceneSpec,
    generate_scene,
    hot_mask_of,
    load_scene,
    plate_colour,
    rerender,
    save_scene,
)
from reflexsim.validation import ParameterError

SEEDS = range(40)
#: Camera noise is 3 DN per pixel; a plate's mean over ≥ 200 interior pixels has a standard
#: error below 0.22 DN, and rounding to 8 bits adds none on average: 1 DN is 4.5 errors.
MEAN_COLOUR_TOL_DN = 1.0


def test_same_seed_same_scene():
    a, b = generate_scene(7), generate_scene(7)
    assert np.array_equal(a.image, b.image)
    assert a.plates == b.plates and a.objects == b.objects


def test_different_seeds_differ():
    assert not np.array_equal(generate_scene(1).image, generate_scene(2).image)


@pytest.mark.parametrize("seed", SEEDS)
def test_ground_truth_and_layout(seed):
    s = generate_scene(seed, SceneSpec(unseen=2, distractors_max=2))
    spec = s.spec
    assert s.image.shape == (240, 320, 3) and s.image.dtype == np.uint8
    assert 2 <= len(s.plates) <= 4
    assert any(p.on for p in s.plates) and not all(p.on for p in s.plates)
    for p in s.plates:
        # first order from ambient (switched on) or from a setpoint (off) over since_s
        decay = math.exp(-p.since_s / spec.plate_tau_s)
        level = (p.temp_c - spec.ambient_c * decay) / (1 - decay) if p.on \
            else spec.ambient_c + (p.temp_c - spec.ambient_c) / decay
        assert spec.setpoint_min_c - 0.01 <= level <= spec.setpoint_max_c + 0.01
        assert 0.0 <= p.since_s <= spec.history_max_s
    for o in s.objects:
        on = [i for i, p in enumerate(s.plates) if math.hypot(o.cx - p.cx, o.cy - p.cy)
              <= p.radius_px]
        assert on == ([o.plate] if o.plate >= 0 else [])
        assert o.temp_c == (s.plates[o.plate].temp_c if o.plate >= 0 else spec.ambient_c)
    own = INDICATOR_GAP_PX + INDICATOR_RADIUS_PX
    for i, p in enumerate(s.plates):
        assert math.hypot(p.light_x - p.cx, p.light_y - p.cy) == pytest.approx(p.radius_px + own)
        for j, q in enumerate(s.plates):
            if i != j:
                d = math.hypot(q.light_x - p.cx, q.light_y - p.cy)
                assert d >= 2 * p.radius_px + INDICATOR_SEPARATION_PX
    flags = [p.temp_c > 50.0 for p in s.plates]
    assert np.array_equal(s.hot_mask(flags), hot_mask_of(s.plates, 320, 240, flags))
    assert np.array_equal(s.hot_mask(lambda t: t > 50.0), s.hot_mask(flags))


def test_temperatures_span_ambient_to_hot_and_off_plates_stay_warm():
    plates = [p for k in range(200) for p in generate_scene(k).plates]
    temps = np.array([p.temp_c for p in plates])
    assert temps.min() < 30.0 and temps.max() > 85.0
    # every 10 K band between ambient and 85 °C is populated
    assert all(np.any((temps >= lo) & (temps < lo + 10)) for lo in range(25, 85, 10))
    off_hot = [p for p in plates if not p.on and p.temp_c > 50.0]
    on_cool = [p for p in plates if p.on and p.temp_c < 40.0]
    assert off_hot and on_cool  # the power light is not the temperature


@settings(max_examples=25, deadline=None)
@given(t=st.floats(25.0, 100.0), dt=st.floats(1.0, 40.0))
def test_glow_is_graded_and_monotone(t, dt):
    spec = SceneSpec()
    lo, hi = plate_colour(t, spec)[0], plate_colour(min(t + dt, spec.glow_full_c), spec)[0]
    if t < spec.glow_full_c:
        assert hi[0] > lo[0] and hi[0] - hi[1] > lo[0] - lo[1]  # redder
    a = (t - spec.ambient_c) / (spec.glow_full_c - spec.ambient_c)
    cold, full = plate_colour(spec.ambient_c, spec)[0], plate_colour(spec.glow_full_c, spec)[0]
    np.testing.assert_allclose(lo, cold + min(a, 1.0) * (full - cold), rtol=1e-12)


def test_image_shows_the_plate_temperature():
    s = generate_scene(4)
    k = next(i for i in range(len(s.plates)) if all(o.plate != i for o in s.objects))
    p = s.plates[k]
    yy, xx = np.mgrid[0:240, 0:320]
    d = np.hypot(xx - p.cx, yy - p.cy) / p.radius_px
    inside = (d > 0.4) & (d < 0.55)  # between two coil rings
    assert inside.sum() >= 200
    for t in (25.0, 50.0, 90.0):
        r = rerender(s, [t] * len(s.plates))
        mean = r.image[inside].astype(float).mean(axis=0)
        np.testing.assert_allclose(mean, plate_colour(t, s.spec)[0], atol=MEAN_COLOUR_TOL_DN)
        assert all(o.temp_c == t for o in r.objects if o.plate >= 0)
    assert np.array_equal(rerender(s, [p.temp_c for p in s.plates]).image, s.image)
    with pytest.raises(ValueError, match="plate temperatures"):
        rerender(s, [30.0])


def test_unseen_objects_have_no_marker():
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
    with pytest.raises(ParameterError, match="glow_full_c"):
        SceneSpec(ambient_c=40.0, glow_full_c=35.0)
