"""Fixtures of the learning tests: scenes and a detector trained on fully labelled scenes."""

from __future__ import annotations

import pytest

from reflexsim.learn.classifier import ThinDetector, ThinParams, TrainingImage
from reflexsim.learn.detect import detect_markers
from reflexsim.learn.pain import PainSensor
from reflexsim.learn.scenes import generate_scene

#: The default board's pain sensor (grasp of the default duration).
SENSOR = PainSensor()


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
