"""Object detection by HSV segmentation of the green block markers (paper, Sec. IV-A).

The image is converted to HSV; pixels whose hue, saturation and value fall in the marker's
green band are grouped into connected regions, and every region that is big enough and about
square is one object: its bounding box and its centroid (the grasp point). This is what the
robot knows about an object before it has any belief about its temperature.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.colors import rgb_to_hsv
from scipy import ndimage

__all__ = ["Box", "MarkerDetection", "green_mask", "green_mask_hsv", "detect_markers", "enlarge",
           "box_iou", "HUE_BAND", "MIN_SATURATION", "MIN_VALUE", "MIN_AREA_PX"]

#: Hue band of the green markers (HSV hue in [0, 1): 0.17–0.45 is yellow-green to cyan-green).
HUE_BAND = (0.22, 0.45)
#: Least saturation of a marker pixel: excludes the grey stove and the cream blocks.
MIN_SATURATION = 0.4
#: Least value (brightness) of a marker pixel: excludes dark plate pixels with a noisy hue.
MIN_VALUE = 0.3
#: Smallest marker region (px): a 6×6 marker is the smallest :class:`~.scenes.SceneSpec` allows.
MIN_AREA_PX = 30
#: Bounding-box aspect ratio range of a square marker (rotation by 7° and scaling keep it ≈ 1).
ASPECT_RANGE = (0.6, 1.67)
#: Least fraction of the bounding box a marker fills (a square rotated 45° fills 0.5).
MIN_FILL = 0.45


@dataclass(frozen=True, slots=True)
class Box:
    """Axis-aligned box ``[x0, x1) × [y0, y1)`` in pixel coordinates (x right, y down)."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def cx(self) -> float:
        return 0.5 * (self.x0 + self.x1)

    @property
    def cy(self) -> float:
        return 0.5 * (self.y0 + self.y1)

    @property
    def width(self) -> float:
        return self.x1 - self.x0

    @property
    def height(self) -> float:
        return self.y1 - self.y0


@dataclass(frozen=True, slots=True)
class MarkerDetection:
    """One detected green marker: its box, grasp point (px) and area (px)."""

    box: Box
    grasp_x: float
    grasp_y: float
    area_px: int


def green_mask_hsv(image: np.ndarray) -> np.ndarray:
    """Reference form of :func:`green_mask` through a float HSV conversion (slower)."""
    hsv = rgb_to_hsv(np.asarray(image, dtype=np.float32) / np.float32(255.0))
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    return (h >= HUE_BAND[0]) & (h <= HUE_BAND[1]) & (s >= MIN_SATURATION) & (v >= MIN_VALUE)


def green_mask(image: np.ndarray) -> np.ndarray:
    """Marker pixels of an (H, W, 3) uint8 image, or a batch (N, H, W, 3): bool, same shape[:-1].

    The HSV band test evaluated in integers, without converting the image: a hue in
    :data:`HUE_BAND` (inside 1/6–1/2) needs green to be the largest channel, and then
    ``h = (2 + (B - R) / (G - min)) / 6``, ``s = (G - min) / G`` and ``v = G / 255``.
    :func:`green_mask_hsv` is the same test through :func:`matplotlib.colors.rgb_to_hsv`.
    """
    img = np.asarray(image)
    r = img[..., 0].astype(np.int32)
    g = img[..., 1].astype(np.int32)
    b = img[..., 2].astype(np.int32)
    d = g - np.minimum(r, b)
    # Scaled by 100 so the thresholds stay exact integers (they have two decimals).
    lo, hi = round(100 * (6 * HUE_BAND[0] - 2)), round(100 * (6 * HUE_BAND[1] - 2))
    diff = 100 * (b - r)
    return ((g >= r) & (g >= b) & (d > 0)
            & (100 * d >= round(100 * MIN_SATURATION) * g)
            & (100 * g >= round(100 * MIN_VALUE) * 255)
            & (diff >= lo * d) & (diff <= hi * d))


def _regions(mask: np.ndarray) -> list[MarkerDetection]:
    labels, n = ndimage.label(mask)
    if n == 0:
        return []
    out = []
    for k, sl in enumerate(ndimage.find_objects(labels)):
        ys, xs = sl
        w, h = xs.stop - xs.start, ys.stop - ys.start
        if w * h < MIN_AREA_PX:
            continue
        iy, ix = np.nonzero(labels[sl] == k + 1)
        area = int(iy.size)
        if area < MIN_AREA_PX or not ASPECT_RANGE[0] <= w / h <= ASPECT_RANGE[1] \
                or area < MIN_FILL * w * h:
            continue
        # Pixel (i, j) is centred on the coordinates (x=j, y=i), as in :mod:`.scenes`.
        box = Box(xs.start - 0.5, ys.start - 0.5, xs.stop - 0.5, ys.stop - 0.5)
        out.append(MarkerDetection(box, float(ix.mean()) + xs.start, float(iy.mean()) + ys.start,
                                   area))
    out.sort(key=lambda d: (d.box.y0, d.box.x0))
    return out


def detect_markers(image: np.ndarray) -> list[MarkerDetection]:
    """Green markers in one (H, W, 3) uint8 image, sorted top to bottom, left to right."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] < 3:
        raise ValueError(f"expected an (H, W, 3) image, got shape {image.shape}")
    return _regions(green_mask(image[..., :3]))


def enlarge(box: Box, factor: float) -> Box:
    """``box`` scaled by ``factor`` about its centre (the paper's 1.4× context box)."""
    hw, hh = 0.5 * factor * box.width, 0.5 * factor * box.height
    return Box(box.cx - hw, box.cy - hh, box.cx + hw, box.cy + hh)


def box_iou(a: Box, b: Box) -> float:
    """Intersection over union of two boxes (0 when disjoint)."""
    iw = max(0.0, min(a.x1, b.x1) - max(a.x0, b.x0))
    ih = max(0.0, min(a.y1, b.y1) - max(a.y0, b.y0))
    inter = iw * ih
    union = a.width * a.height + b.width * b.height - inter
    return inter / union if union > 0.0 else 0.0
