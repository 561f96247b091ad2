"""Fixtures of the learning tests: scenes and a detector trained on fully labelled scenes."""

from __future__ import annotations

import pytest

from reflexsim.learn.classifier import ThinDetector, ThinParams, TrainingImage
from reflexsim.learn.detect import detect_markers
from reflexsim.learn.scenes import generate_scene


def labelled(scene, split):
    """A training image with every block labelled from the ground truth (tests only)."""
    ms = detect_markers(scene.image)
    hot = tuple(m.box for m in ms if scene.object_at(m.grasp_x, m.grasp_y).hot)
    cold = tuple(m.box for m in ms if not scene.object_at(m.grasp_x, m.grasp_y).hot)
    return TrainingImage(scene.image, hot, cold, split)


@pytest.fixture(scope="session")
def trained_detector():
    """A thin detector fitted on 26 fully labelled scenes (20 train, 6 validation)."""
    data = [labelled(generate_scene(500 + k), "train" if k < 20 else "val") for k in range(26)]
    # No augmentation here, so few batches per epoch: more epochs and a larger step.
    det = ThinDetector(ThinParams(epochs=300, learning_rate=0.05), seed=0)
    det.fit(data, seed=0)
    return det
