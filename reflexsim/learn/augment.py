"""Table I data augmentation: rotate 7° (p 0.7), random scale 0.05 (p 0.5), flip (p 0.9).

Each augmented image is the source image under one affine map about the image centre:
a rotation by an angle uniform in [-7°, 7°] with probability 0.7, a scaling by a factor
uniform in [0.95, 1.05] with probability 0.5 (the image keeps its size: the scene is zoomed,
as in YOLO's scale augmentation, rather than the canvas resized), and with probability 0.9 a
flip, horizontal, vertical or both with equal chance (albumentations' ``Flip``). Boxes follow
the map: the new box bounds the four mapped corners. Pixels mapped from outside the image
repeat the nearest edge pixel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..validation import check_fields, param
from .detect import Box

__all__ = ["AugmentParams", "Augmentation", "draw_augmentation", "apply_augmentation"]


@dataclass(frozen=True, slots=True)
class AugmentParams:
    """Table I of the paper."""

    rotate_deg: float = param(7.0, "deg", 0.0, 180.0, doc="rotation limit (Table I)")
    p_rotate: float = param(0.7, "1", 0.0, 1.0, doc="rotation probability (Table I)")
    scale: float = param(0.05, "1", 0.0, 0.5, doc="scale limit (Table I: RandomScale 0.05)")
    p_scale: float = param(0.5, "1", 0.0, 1.0, doc="scaling probability (Table I)")
    p_flip: float = param(0.9, "1", 0.0, 1.0, doc="flip probability (Table I)")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class Augmentation:
    """One drawn transform: rotation (deg, counter-clockwise on screen), scale, flips."""

    angle_deg: float = 0.0
    scale: float = 1.0
    flip_x: bool = False
    flip_y: bool = False

    def matrix(self, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """Forward map ``dst = A @ src + t`` in (x, y) pixel coordinates."""
        a = math.radians(self.angle_deg)
        c, s = math.cos(a), math.sin(a)
        rot = np.array([[c, s], [-s, c]])  # y points down: positive angle turns the view CCW
        flip = np.diag([-1.0 if self.flip_x else 1.0, -1.0 if self.flip_y else 1.0])
        mat = self.scale * flip @ rot
        centre = np.array([(width - 1) / 2.0, (height - 1) / 2.0])
        return mat, centre - mat @ centre


def draw_augmentation(rng: np.random.Generator, p: AugmentParams | None = None) -> Augmentation:
    """Draw one transform with the Table I probabilities."""
    p = p or AugmentParams()
    angle = float(rng.uniform(-p.rotate_deg, p.rotate_deg)) if rng.random() < p.p_rotate else 0.0
    scale = float(rng.uniform(1.0 - p.scale, 1.0 + p.scale)) if rng.random() < p.p_scale else 1.0
    fx = fy = False
    if rng.random() < p.p_flip:
        kind = int(rng.integers(3))
        fx, fy = kind in (0, 2), kind in (1, 2)
    return Augmentation(angle, scale, fx, fy)


def _map_box(box: Box, mat: np.ndarray, t: np.ndarray) -> Box:
    corners = np.array([[box.x0, box.y0], [box.x1, box.y0], [box.x0, box.y1], [box.x1, box.y1]])
    q = corners @ mat.T + t
    return Box(float(q[:, 0].min()), float(q[:, 1].min()), float(q[:, 0].max()),
               float(q[:, 1].max()))


def apply_augmentation(image: np.ndarray, boxes: list[Box] | tuple[Box, ...],
                       aug: Augmentation) -> tuple[np.ndarray, list[Box]]:
    """The augmented (H, W, 3) uint8 image and the mapped boxes.

    The boxes are mapped exactly (a rotated marker's bounding box grows a little, as the box of
    a rotated object does in a labelled data set).
    """
    h, w = image.shape[:2]
    mat, t = aug.matrix(w, h)
    if aug == Augmentation():
        return image.copy(), list(boxes)
    inv = np.linalg.inv(mat)
    # ndimage works in (row, col) = (y, x): src = inv @ (dst - t), with the axes swapped.
    swap = np.array([[0.0, 1.0], [1.0, 0.0]])
    inv_rc = swap @ inv @ swap
    off_rc = -(inv_rc @ (swap @ t))
    src = image.astype(np.float32)
    out = np.empty_like(src)
    for c in range(src.shape[2]):  # per channel: a 2-D map is ~3x cheaper than one 3-D map
        ndimage.affine_transform(src[..., c], inv_rc, offset=off_rc, order=1, mode="nearest",
                                 output=out[..., c])
    img = np.clip(np.rint(out), 0, 255).astype(np.uint8)
    return img, [_map_box(b, mat, t) for b in boxes]
