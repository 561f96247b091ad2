"""The frame feature (what an object stands on) and the latency levels (when the reflex fired)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.learn.classifier import ThinDetector, ThinParams, TrainingImage
from reflexsim.learn.detect import Box, detect_markers
from reflexsim.learn.features import (
    BOX_SCALE,
    FRAME_SCALE,
    N_FEATURES,
    candidate_features,
    feature_names,
)
from reflexsim.learn.loop import LoopParams, Robot, run_learning
from reflexsim.learn.pain import PainSensor
from reflexsim.learn.scenes import generate_scene
from reflexsim.validation import ParameterError

from .conftest import SENSOR, assert_gradient_matches_differences, labelled

FRAME = slice(N_FEATURES, N_FEATURES + 3)
OPP = np.array([[1 / 3, 1 / 3, 1 / 3], [1.0, -1.0, 0.0], [0.5, 0.5, -1.0]])
#: A straight edge this many pixels (or more) from the grasp point leaves the frame's far side
#: a clear minority: the frame's samples are symmetric about the grasp point (opposite
#: directions, equal distances), so the near side holds each far sample's mirror image and
#: the samples between the edge and its mirror line (several directions at 2 px).
EDGE_MIN_PX = 2


def _edge_image(width, height, cx, cy, angle, dist, inside, outside):
    """``inside`` colour where ``(x - cx, y - cy)`` projects on the direction ``angle`` to
    less than ``dist`` px, ``outside`` elsewhere: a straight edge ``dist`` px from (cx, cy)."""
    yy, xx = np.mgrid[0:height, 0:width]
    n = (xx - cx) * np.cos(angle) + (yy - cy) * np.sin(angle)
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = outside
    img[n < dist] = inside
    return img


@settings(max_examples=40, deadline=None)
@given(side=st.integers(12, 20), frac=st.floats(0.0, 1.0), angle=st.floats(0.0, 2 * np.pi),
       inside=st.tuples(*[st.integers(0, 255)] * 3), outside=st.tuples(*[st.integers(0, 255)] * 3))
def test_frame_median_is_the_colour_on_the_grasp_points_side(side, frac, angle, inside,
                                                             outside):
    """In a noiseless picture cut by a straight edge of any orientation anywhere from
    EDGE_MIN_PX of the grasp point to the frame's reach, the frame's median is exactly the
    colour on the grasp point's side; the other columns are unchanged."""
    cx, cy = 120.0, 60.0
    reach = 0.5 * BOX_SCALE * FRAME_SCALE * side * np.sqrt(2.0)
    dist = EDGE_MIN_PX + frac * (reach - EDGE_MIN_PX)
    img = _edge_image(400, 120, cx, cy, angle, dist, inside, outside)
    box = Box(cx - side / 2, cy - side / 2, cx + side / 2, cy + side / 2)
    x = candidate_features(img, [box], frame=True)[0]
    bg = np.median(img[::2, ::2].reshape(-1, 3), axis=0) / 255.0
    np.testing.assert_allclose(x[FRAME], OPP @ (np.asarray(inside) / 255.0 - bg), atol=1e-12)
    np.testing.assert_array_equal(x[:N_FEATURES], candidate_features(img, [box])[0])


def test_frame_ignores_the_object_and_is_zero_outside_the_picture():
    """The object itself (inside the 1.4× box) never enters the frame: painting the box
    another colour leaves the frame's median as it was; a box wholly outside has none."""
    img = np.full((100, 100, 3), 90, dtype=np.uint8)
    box = Box(42.0, 42.0, 58.0, 58.0)  # marker side 16: 1.4× box 38.8..61.2
    a = candidate_features(img, [box], frame=True)[0][FRAME]
    img[39:62, 39:62] = (10, 200, 30)
    b = candidate_features(img, [box], frame=True)[0][FRAME]
    np.testing.assert_array_equal(a, b)
    far = candidate_features(img, [Box(-500, -500, -484, -484)], frame=True)[0]
    np.testing.assert_array_equal(far[FRAME], 0.0)


def test_frame_names_and_model_round_trip(tmp_path):
    names = feature_names(frame=True)
    assert names[:N_FEATURES] == feature_names()
    assert names[N_FEATURES:] == ["frame_lum_median", "frame_rg_median", "frame_yb_median"]
    data = [labelled(generate_scene(k), "train" if k < 3 else "val") for k in range(4)]
    det = ThinDetector(ThinParams(frame=True, rings=0, box=False, epochs=20), seed=4)
    assert det._cols.tolist() == list(range(N_FEATURES, N_FEATURES + 3))  # the frame only
    det.fit(data, seed=0)
    back = ThinDetector.load(det.save(tmp_path / "m.npz"))
    img = generate_scene(52).image
    boxes = [m.box for m in detect_markers(img)]
    assert back.params.frame and not back.params.box and back.params.rings == 0
    assert np.array_equal(back.probabilities(img, boxes), det.probabilities(img, boxes))


def test_a_model_without_features_is_refused():
    with pytest.raises(ParameterError, match="frame"):
        ThinParams(rings=0, box=False, frame=False)


# -- latency levels --------------------------------------------------------------------------


def _image_with_latencies(split="train"):
    t = labelled(generate_scene(3), split)
    lat = tuple(np.linspace(0.2, 1.0, len(t.hot)))
    return TrainingImage(t.image, t.hot, t.cold, split, lat), lat


@pytest.mark.parametrize("levels", [2, 4, 7])
def test_levels_label_shorter_grasps_by_the_reflex_time(levels):
    """Level j of J is "hurt within j/J of the grasp": a hot box whose reflex fired at
    fraction f is hot at the levels j/J >= f (always at the full grasp), a cold box never."""
    t, lat = _image_with_latencies()
    assert t.hot and t.cold
    det = ThinDetector(ThinParams(latency_levels=levels, latency_model="free"), seed=0)
    c = det._features(t)
    m = len(t.hot) + len(t.cold)
    n_raw = det._cols.size
    assert c.x.shape == (levels * m, n_raw + levels - 1)
    for j in range(1, levels + 1):
        rows = slice((j - 1) * m, j * m)
        ind = c.x[rows, n_raw:]
        expect = np.zeros(levels - 1)
        if j < levels:
            expect[j - 1] = 1.0
        assert (ind == expect).all()
        want = [float(f <= j / levels + 1e-9) for f in lat] + [0.0] * len(t.cold)
        assert c.y[rows].tolist() == want
        np.testing.assert_array_equal(c.x[rows, :n_raw], c.x[(levels - 1) * m:, :n_raw])


@pytest.mark.parametrize("model", ["free", "dose"])
def test_levels_predict_the_full_grasp_and_the_gradient_is_exact(model):
    """P(hot) is the full grasp's level (its level columns are 0); the analytic gradient of
    the level model matches finite differences, the level weights included."""
    t, _ = _image_with_latencies()
    det = ThinDetector(ThinParams(latency_levels=3, latency_model=model, weight_decay=1e-2),
                       seed=1)
    det.fit([t, _image_with_latencies("val")[0]], seed=0)
    c = det._features(t)
    m = len(t.hot) + len(t.cold)
    full = c.x[2 * m:, :det._cols.size]
    np.testing.assert_allclose(det.predict_features(full),
                               det.predict_features(c.x[2 * m:]), rtol=0, atol=0)
    zero = ThinDetector(ThinParams(latency_levels=3, latency_model=model, weight_decay=0.0),
                        seed=1)  # the L2 term is in the gradient only: compare without it
    zero._mu, zero._sd = det._mu, det._sd
    assert_gradient_matches_differences(zero, det._w, c.x, c.y, range(det._w.w1.shape[0]))
    # the L2 term: decay times the weights, but not on the level columns (they are biases)
    g_dec = det._loss_grad(det._w, c.x, c.y)[1][0]
    g_zero = zero._loss_grad(det._w, c.x, c.y)[1][0]
    n_lev = det._n_level_cols()
    want = 1e-2 * det._w.w1
    want[-n_lev:] = 0.0
    np.testing.assert_allclose(g_dec - g_zero, want, rtol=1e-9, atol=1e-15)


def test_dose_levels_have_one_column_linear_in_the_inverse_duration():
    """With ``latency_model="dose"`` level j of J has the one column 1 - J/j (0 at the full
    grasp), so the level's bias is b + c (1 - J/j): two parameters for all levels."""
    t, _ = _image_with_latencies()
    det = ThinDetector(ThinParams(latency_levels=4, latency_model="dose"), seed=0)
    c = det._features(t)
    m = len(t.hot) + len(t.cold)
    assert c.x.shape == (4 * m, det._cols.size + 1)
    for j in range(1, 5):
        assert (c.x[(j - 1) * m:j * m, -1] == 1.0 - 4.0 / j).all()


def test_robot_feels_when_the_reflex_fired():
    """The latency the loop hands the learner is the board's reflex time after contact, as a
    fraction of the grasp, in (0, 1] for a grasp that hurt (None otherwise), and it falls as
    the object gets hotter (the bead heats faster)."""
    robot = Robot(PainSensor())
    scene = generate_scene(11)
    temps = [SENSOR.boundary_c() + d for d in (-5.0, 0.5, 5.0, 20.0, 50.0)]
    res = robot.pain.picks(temps)
    fracs = [None if r.fired_s is None else (r.fired_s - robot.pain.board.scenario.contact_s)
             / robot.pain.grasp_s for r in res]
    assert fracs[0] is None
    hot = np.array(fracs[1:], dtype=float)
    assert ((hot > 0.0) & (hot <= 1.0)).all() and (np.diff(hot) < 0).all()
    ms = detect_markers(scene.image)
    lat = robot.latencies(scene, ms)
    hurt = robot.pick_all(scene, ms)
    assert [v is not None for v in lat] == hurt


def test_the_loop_stores_the_latencies_with_the_hot_labels(monkeypatch):
    """Every stored image carries one latency per hot box, each in (0, 1]."""
    from reflexsim.learn.loop import Learner

    seen = []
    orig = Learner.learn

    def spy(self, image, perception, labels, latencies=None):
        out = orig(self, image, perception, labels, latencies)
        seen.extend(self.dataset)
        return out

    monkeypatch.setattr(Learner, "learn", spy)
    run = run_learning(5, LoopParams(configs=6), detector=ThinDetector(
        ThinParams(latency_levels=3, epochs=5), seed=5))
    assert run.hot_picks_total > 0 and seen
    assert any(t.hot for t in seen)
    for t in seen:
        assert len(t.hot_latency) == len(t.hot)
        assert all(0.0 < f <= 1.0 for f in t.hot_latency)


def test_restandardising_keeps_the_function():
    """Mapping the weights onto new feature scales leaves every probability as it was (to
    rounding), and a second training with ``restandardise`` takes the new data's scales."""
    data = [labelled(generate_scene(k), "train" if k < 3 else "val") for k in range(4)]
    det = ThinDetector(ThinParams(frame=True, restandardise=True, epochs=20), seed=2)
    det.fit(data, seed=0)
    img = generate_scene(61).image
    boxes = [m.box for m in detect_markers(img)]
    before = det.probabilities(img, boxes)
    rng = np.random.default_rng(0)
    mu = det._mu + rng.normal(0.0, 0.1, det._mu.size)
    sd = det._sd * rng.uniform(0.5, 2.0, det._sd.size)
    det._rescale(mu, sd)
    det._mu, det._sd = mu, sd
    np.testing.assert_allclose(det.probabilities(img, boxes), before, rtol=1e-9, atol=1e-12)
    more = data + [labelled(generate_scene(k), "train") for k in range(10, 14)]
    det.fit(more, seed=1)
    xt = np.concatenate([det._features(t).x for t in more if t.split == "train"])[
        :, :det._cols.size]
    np.testing.assert_allclose(det._mu, xt.mean(axis=0), rtol=1e-12, atol=1e-15)


def test_a_model_file_from_before_the_new_settings_still_loads(tmp_path):
    """A file whose settings lack the frame, box, restandardise and latency keys (written
    before they existed) loads with the settings it was made with (LEGACY_PARAMS)."""
    import json

    from reflexsim.learn.classifier import LEGACY_PARAMS

    data = [labelled(generate_scene(k), "train" if k < 3 else "val") for k in range(4)]
    det = ThinDetector(ThinParams(**{**LEGACY_PARAMS, "epochs": 10}), seed=3)
    det.fit(data, seed=0)
    path = det.save(tmp_path / "new.npz")
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        arrays = {k: z[k] for k in z.files if k != "meta"}
    for k in ("box", "frame", "restandardise", "latency_levels", "latency_model"):
        del meta["params"][k]
    old = tmp_path / "old.npz"
    with old.open("wb") as fh:
        np.savez(fh, meta=np.array(json.dumps(meta)), **arrays)
    back = ThinDetector.load(old)
    img = generate_scene(52).image
    boxes = [m.box for m in detect_markers(img)]
    assert np.array_equal(back.probabilities(img, boxes), det.probabilities(img, boxes))


def test_an_image_without_latencies_has_only_the_full_grasp():
    t = labelled(generate_scene(3), "train")
    assert t.hot and not t.hot_latency
    det = ThinDetector(ThinParams(latency_levels=4), seed=0)
    c = det._features(t)
    assert c.x.shape[0] == len(t.hot) + len(t.cold)
    assert (c.x[:, det._cols.size:] == 0.0).all()
    assert c.y.tolist() == [1.0] * len(t.hot) + [0.0] * len(t.cold)
