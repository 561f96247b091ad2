"""Fixtures of the learning tests: scenes and a detector trained on fully labelled scenes."""

from __future__ import annotations

import pytest

from reflexsim.learn.classifier import LEGACY_PARAMS, ThinDetector, ThinParams, TrainingImage
from reflexsim.learn.detect import detect_markers
from reflexsim.learn.pain import PainSensor
from reflexsim.learn.scenes import generate_scene

#: The default board's pain sensor (grasp of the default duration).
SENSOR = PainSensor()
#: The scale-pyramid detector's settings (the defaults before the frame): for the tests of
#: the pyramid's options.
PYRAMID = dict(LEGACY_PARAMS)


def labelled(scene, split, sensor=SENSOR):
    """A training image with every block labelled by the board's reflex (tests only)."""
    ms = detect_markers(scene.image)
    hurt = sensor.pain([scene.object_at(m.grasp_x, m.grasp_y).temp_c for m in ms])
    hot = tuple(m.box for m, h in zip(ms, hurt, strict=True) if h)
    cold = tuple(m.box for m, h in zip(ms, hurt, strict=True) if not h)
    return TrainingImage(scene.image, hot, cold, split)


@pytest.fixture(scope="session")
def trained_detector():
    """A thin detector fitted on 60 fully labelled scenes (48 train, 12 validation)."""
    data = [labelled(generate_scene(500 + k), "train" if k < 48 else "val") for k in range(60)]
    # No augmentation here, so few batches per epoch: more epochs and a larger step.
    det = ThinDetector(ThinParams(epochs=300, learning_rate=0.05), seed=0)
    det.fit(data, seed=0)
    return det


#: Finite-difference step on a first-layer weight, and the agreement asked of the analytic
#: gradient (central differences: O(h^2) truncation, ~1e-10 rounding on losses of order 1).
GRAD_STEP, GRAD_RTOL, GRAD_ATOL = 1e-6, 1e-5, 1e-9


def assert_gradient_matches_differences(det, w, x, y, rows) -> None:
    """The analytic gradient of ``det``'s loss at weights ``w`` equals central finite
    differences in the first-layer weights ``w.w1[k, 0]`` for each ``k`` of ``rows``."""
    _, grads = det._loss_grad(w, x, y)
    for k in rows:
        wp, wm = w.copy(), w.copy()
        wp.w1[k, 0] += GRAD_STEP
        wm.w1[k, 0] -= GRAD_STEP
        num = (det._loss_grad(wp, x, y, grad=False)[0]
               - det._loss_grad(wm, x, y, grad=False)[0]) / (2 * GRAD_STEP)
        assert grads[0][k, 0] == pytest.approx(num, rel=GRAD_RTOL, abs=GRAD_ATOL)
