"""Features of a candidate object for the thin detector: colour contrasts around it.

The inductive bias is general and stated once: *what an object stands in tells whether it is
hot, at some scale proportional to the object's own apparent size*. Nothing here knows what
a scene contains (no plate sizes, colours or light positions). The detector's default model
(:class:`~.classifier.ThinParams`) uses only the nearest scale, the **frame** below (what the
object stands on); the scale pyramid of the box and annuli is the earlier default, kept
selectable (``rings``, ``box``), and both are measured in ``benchmarks/bench_learn.py``:

- **Scales.** Regions are the paper's context box (the marker box enlarged 1.4×, Sec. IV-A)
  and annuli around the grasp point whose radii form a geometric series from the 1.4× box's
  circumcircle in steps of √2 (:data:`PYRAMID_STEPS` steps), all in units of the marker's
  side ``s``: ``0.99 s, 1.4 s, 1.98 s, 2.8 s, 3.96 s``. Which scales matter, and how much,
  is what the classifier's weights learn.
- **Context.** Each region is described by its mean colour minus the picture's median colour
  (the dominant surface), in opponent channels as vision systems use them: luminance
  ``(R + G + B) / 3``, red–green ``R − G`` and yellow–blue ``(R + G) / 2 − B`` (each in
  [0, 1] units). The features are contrasts with the scene rather than absolute colours:
  independent of the camera's colour balance and of what the background happens to be.
  Graded cues stay graded (a mean responds linearly to a colour that grows with
  temperature), so a linear classifier can put its boundary anywhere. The classifier
  standardises them with scales learned from its training data.
- **What the object stands on** (``near_median=True``, off by default). A mean mixes: a block
  whose centre is just inside a plate's rim has a nearest annulus that is part plate, part
  enamel, and its mean looks like a cooler plate or like the enamel. The *median* colour of
  the nearest annulus (the surface at the object's own scale) is the colour of the majority of
  the object's surroundings, which for a rim that is nearly straight at that scale is the
  surface under the grasp point: a robust statistic, as a median filter keeps an edge sharp.
  Measured on seeds 0-9 (``python benchmarks/bench_learn.py --ablation``) it did not help
  enough to be the default; the figures are in ``benchmarks/bench_learn.py``.
- **How the surround is split** (``near_quantiles=True``, off by default). Beside the mean,
  the lower and upper quartiles (:data:`NEAR_QUANTILES`) of each opponent channel over the
  nearest annulus: a robust description of *what part of* the object's surround is like.
  Where a mean of a surround that is half plate, half enamel looks like neither, the quartile
  on the plate's side still has the plate's own colour, whatever the plate and the enamel
  are; which quartile matters, and with what sign, is the classifier's to learn. Six more
  columns (:func:`feature_names`).

- **The frame: what the object stands on, at its own scale** (``frame=True``). The median
  opponent colour of the surface just outside the 1.4× box (which holds the object itself):
  :data:`FRAME_ANGLES` directions from the grasp point, equally weighted, each sampled at
  :data:`FRAME_STEPS` times the distance to the box's edge in that direction (all within
  one √2 step of the pyramid, :data:`FRAME_SCALE`). The median over directions is the colour
  of the majority of the object's immediate surroundings: across a straight edge, the
  colour on the grasp point's side, whatever the edge's orientation (a square annulus would
  over-weight its corners on a diagonal edge). The inductive bias is the one stated above,
  taken at its nearest scale: an object is as hot as the surface under it, and the surface
  under it is hidden by the object, so it is read just outside it, robustly.

Speed: a candidate's annuli are one ``bincount`` each channel over its window, sampled every
:data:`RING_STRIDE` pixels (the annuli cover hundreds of pixels, so their means change by far
less than the camera noise); the picture's median is taken on the same lattice.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from .detect import Box, enlarge

__all__ = ["BOX_SCALE", "PYRAMID_STEPS", "RING_RADII", "N_REGIONS", "N_FEATURES", "RING_STRIDE",
           "NEAR_QUANTILES", "FRAME_SCALE", "FRAME_ANGLES", "FRAME_STEPS",
           "candidate_features", "scene_colour",
           "feature_names"]

#: The paper's enlargement of the green marker box (Sec. IV-A).
BOX_SCALE = 1.4
#: Annuli of the scale pyramid beyond the 1.4× box.
PYRAMID_STEPS = 4
#: Radii of the annuli' edges in marker sides: the 1.4× box's circumcircle (0.7 √2 s) times
#: powers of √2.
RING_RADII = tuple(0.5 * BOX_SCALE * math.sqrt(2.0) ** (k + 1) for k in range(PYRAMID_STEPS + 1))
#: Regions per candidate: the 1.4× box and the annuli.
N_REGIONS = 1 + PYRAMID_STEPS
#: Features per candidate: luminance, red–green and yellow–blue contrast of each region.
N_FEATURES = 3 * N_REGIONS
#: Sampling stride (px) of the annuli and of the picture's median colour.
RING_STRIDE = 2
#: Quantiles of the nearest annulus' opponent colour added by ``near_quantiles``: the quartiles.
NEAR_QUANTILES = (0.25, 0.75)
#: Farthest reach of the ``frame`` samples over the 1.4× box's edge: one √2 pyramid step.
FRAME_SCALE = math.sqrt(2.0)


def feature_names(near_median: bool = False, near_quantiles: bool = False,
                  frame: bool = False) -> list[str]:
    """Names of the :func:`candidate_features` columns (``box_lum``, ``ring1_rg``, ...);
    with ``near_median`` the nearest annulus' are ``ring1_lum_median``, ...); with
    ``near_quantiles`` six more follow (``ring1_lum_q25``, ..., ``ring1_yb_q75``); with
    ``frame`` three more (``frame_lum_median``, ``frame_rg_median``, ``frame_yb_median``)."""
    regions = ["box"] + [f"ring{k + 1}" for k in range(PYRAMID_STEPS)]
    channels = ("lum", "rg", "yb")
    names = [f"{r}_{c}" for r in regions for c in channels]
    if near_median:
        names[3:6] = [f"{n}_median" for n in names[3:6]]
    if near_quantiles:
        names += [f"ring1_{c}_q{round(100 * q)}" for q in NEAR_QUANTILES for c in channels]
    if frame:
        names += [f"frame_{c}_median" for c in channels]
    return names


def scene_colour(image: np.ndarray) -> np.ndarray:
    """The picture's median colour (3,) in [0, 1], on the :data:`RING_STRIDE` lattice."""
    sub = np.asarray(image)[::RING_STRIDE, ::RING_STRIDE, :3].reshape(-1, 3)
    return np.median(sub, axis=0) / 255.0


@lru_cache(maxsize=256)
def _ring_index(side_q: int) -> tuple[int, np.ndarray]:
    """Half-size (px) and annulus index per lattice pixel of the window of a marker of side
    ``side_q / 4`` px (``PYRAMID_STEPS`` marks outside every annulus)."""
    side = side_q / 4.0
    edges = np.asarray(RING_RADII) * side
    half = int(math.ceil(edges[-1]))
    half -= half % RING_STRIDE
    half += RING_STRIDE
    yy, xx = np.mgrid[-half:half + 1:RING_STRIDE, -half:half + 1:RING_STRIDE]
    ring = np.searchsorted(edges, np.hypot(xx, yy), side="right") - 1
    ring = np.where((ring >= 0) & (ring < PYRAMID_STEPS), ring, PYRAMID_STEPS)
    return half, ring.astype(np.intp)


def _edges(lo: float, hi: float) -> tuple[int, int]:
    # Pixel j covers [j - 0.5, j + 0.5): the pixels whose centre lies in [lo, hi].
    return int(math.ceil(lo)), int(math.floor(hi)) + 1


def candidate_features(image: np.ndarray, boxes: Sequence[Box],
                       background: np.ndarray | None = None, *,
                       near_median: bool = False, near_quantiles: bool = False,
                       frame: bool = False) -> np.ndarray:
    """Features (M, :data:`N_FEATURES`, 6 more with ``near_quantiles``, 3 more with
    ``frame``) float64 of M candidates in one (H, W, 3) uint8 image.

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8
    boxes : sequence of Box, length M
        Marker boxes (px); the grasp point is the box centre, the marker side their mean
        width and height.
    background : ndarray (3,), optional
        The picture's colour to contrast with (default :func:`scene_colour` of ``image``).
    near_median : bool
        Describe the nearest annulus by its median opponent colour instead of its mean (see
        the module docstring).
    near_quantiles : bool
        Append the :data:`NEAR_QUANTILES` of the nearest annulus' opponent colour (see the
        module docstring).
    frame : bool
        Append the median opponent colour of the frame just outside the 1.4× box (see the
        module docstring).
    """
    img = np.asarray(image)[..., :3]
    h, w = img.shape[:2]
    bg = scene_colour(img) if background is None else np.asarray(background, dtype=float)
    out = np.zeros((len(boxes), N_REGIONS, 3))
    near = np.zeros((len(boxes), 3))  # the nearest annulus' median (opponent), when asked
    quart = np.zeros((len(boxes), len(NEAR_QUANTILES), 3))  # and its quantiles, when asked
    framed = np.zeros((len(boxes), 3))  # the frame's median (opponent), when asked
    for i, box in enumerate(boxes):
        big = enlarge(box, BOX_SCALE)
        x0, x1 = _edges(big.x0, big.x1)
        y0, y1 = _edges(big.y0, big.y1)
        crop = img[max(y0, 0):max(min(y1, h), 0), max(x0, 0):max(min(x1, w), 0)]
        if crop.size:
            out[i, 0] = crop.reshape(-1, 3).mean(axis=0) / 255.0 - bg
        if frame:
            framed[i] = _frame_median(img, big, bg)
        side = 0.5 * (box.width + box.height)
        half, ring = _ring_index(max(int(round(4.0 * side)), 4))
        cx, cy = int(round(box.cx)), int(round(box.cy))
        # Lattice points of the window inside the image.
        jx = np.arange(cx - half, cx + half + 1, RING_STRIDE)
        jy = np.arange(cy - half, cy + half + 1, RING_STRIDE)
        okx, oky = (jx >= 0) & (jx < w), (jy >= 0) & (jy < h)
        if not okx.any() or not oky.any():
            continue
        idx = ring[np.ix_(oky, okx)].ravel()
        pix = img[np.ix_(jy[oky], jx[okx])].reshape(-1, 3).astype(float)
        counts = np.bincount(idx, minlength=PYRAMID_STEPS + 1)[:PYRAMID_STEPS]
        for c in range(3):
            sums = np.bincount(idx, weights=pix[:, c], minlength=PYRAMID_STEPS + 1)
            mean = sums[:PYRAMID_STEPS] / np.maximum(counts, 1) / 255.0
            # An annulus wholly outside the picture has no contrast.
            out[i, 1:, c] = np.where(counts > 0, mean - bg[c], 0.0)
        if near_median and counts[0] > 0:
            near[i] = np.median(pix[idx == 0] @ _OPPONENT.T, axis=0) / 255.0 - _OPPONENT @ bg
        if near_quantiles and counts[0] > 0:
            quart[i] = np.quantile(pix[idx == 0] @ _OPPONENT.T, NEAR_QUANTILES, axis=0) \
                / 255.0 - _OPPONENT @ bg
    feats = out @ _OPPONENT.T
    if near_median:
        feats[:, 1] = near
    flat = feats.reshape(len(boxes), N_FEATURES)
    if near_quantiles:
        flat = np.concatenate([flat, quart.reshape(len(boxes), -1)], axis=1)
    if frame:
        flat = np.concatenate([flat, framed], axis=1)
    return flat


def _frame_median(img: np.ndarray, big: Box, bg: np.ndarray) -> np.ndarray:
    """Median opponent colour (3,) minus the picture's, over the frame just outside ``big``
    (the 1.4× box): :data:`FRAME_ANGLES` directions from the grasp point, in each the pixels
    at :data:`FRAME_STEPS` beyond the box's edge in that direction (0 if all are outside the
    picture). Equal weight per direction, so a straight edge through the frame leaves the
    majority on the grasp point's side whatever its orientation."""
    h, w = img.shape[:2]
    cos, sin = _FRAME_DIRS
    half_w, half_h = 0.5 * big.width, 0.5 * big.height
    edge = 1.0 / np.maximum(np.abs(cos) / half_w, np.abs(sin) / half_h)  # box edge per angle
    r = edge[None, :] * np.asarray(FRAME_STEPS)[:, None]
    px = np.rint(big.cx + r * cos).astype(np.intp).ravel()
    py = np.rint(big.cy + r * sin).astype(np.intp).ravel()
    ok = (px >= 0) & (px < w) & (py >= 0) & (py < h)
    if not ok.any():
        return np.zeros(3)
    pix = img[py[ok], px[ok]].astype(float)
    return np.median(pix @ _OPPONENT.T, axis=0) / 255.0 - _OPPONENT @ bg


#: Directions of the frame's samples, and their distances from the grasp point as multiples
#: of the distance to the 1.4× box's edge in that direction (between 1 and FRAME_SCALE).
FRAME_ANGLES = 72
FRAME_STEPS = (1.05, 1.2, 1.35)
_FRAME_DIRS = (np.cos(2 * np.pi * (np.arange(FRAME_ANGLES) + 0.5) / FRAME_ANGLES),
               np.sin(2 * np.pi * (np.arange(FRAME_ANGLES) + 0.5) / FRAME_ANGLES))


#: RGB to opponent channels (luminance, red–green, yellow–blue).
_OPPONENT = np.array([[1 / 3, 1 / 3, 1 / 3], [1.0, -1.0, 0.0], [0.5, 0.5, -1.0]])
