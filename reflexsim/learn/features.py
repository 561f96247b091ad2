"""Features of a candidate object for the thin detector: colour statistics at several scales.

Every pixel is put in one of :data:`N_CLASSES` coarse colour classes (dark, grey, light, and
five hue sectors of saturated colours). For a candidate, the features are the class fractions
over the paper's context box (the marker box enlarged 1.4×) and over discs of growing radius
around the grasp point (:data:`CONTEXT_RADII_PX`), each mapped through ``log(f + eps)`` to
[0, 1]. Nothing here says which colours or scales matter: the classifier learns that.

The plate context (:func:`plate_context`) answers "what am I standing on" from the picture: the
round dark regions are found (:func:`find_plates`), and a candidate inside one gets the colours
of that plate's surroundings (where a stove has its indicator light) as a contrast with the
other plates' surroundings in the same picture. The thin detector uses, by default
(:attr:`~.classifier.ThinParams.context`), the 1.4× box and the plate context; pasted cutouts
of the heatmap get exactly the same computation.

Speed: the class of a pixel is looked up in a table over 6-bit-per-channel colours (built once),
and a candidate's disc fractions are one ``bincount`` over its window with a precomputed ring
template, so a heatmap's thousand candidates cost a fraction of a second.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import ndimage

from .detect import Box, enlarge

__all__ = ["N_CLASSES", "CONTEXT_RADII_PX", "BOX_SCALE", "N_FEATURES", "N_LOCAL_FEATURES",
           "N_PLATE_FEATURES", "SURROUND_GAIN", "CONTEXTS", "PlateRegion", "feature_columns",
           "colour_classes", "candidate_features", "find_plates", "plate_context"]

#: Colour classes: 0 dark, 1 grey, 2 light, 3 red, 4 orange–yellow, 5 green, 6 cyan–blue,
#: 7 purple–magenta.
N_CLASSES = 8
#: Radii (px) of the context discs around the grasp point.
CONTEXT_RADII_PX = (24.0, 48.0, 72.0, 96.0)
#: The paper's enlargement of the green marker box (Sec. IV-A).
BOX_SCALE = 1.4
#: Least area (px) of a dark region that counts as a hotplate: the smallest default plate
#: (radius 30 px) is about 2800 px even with two blocks on it; an indicator light is ~110 px.
PLATE_MIN_AREA_PX = 700
#: The annulus beyond a plate's rim, as (inner, outer) distances from the rim (px), whose colours
#: are the plate's surroundings: where a stove puts the plate's indicator light. Another plate's
#: light is never this close (:data:`~.scenes.INDICATOR_SEPARATION_PX`).
PLATE_SURROUND_PX = (3.0, 28.0)
#: Width (px) of the soft edge of the "on a plate" value across a plate's rim.
PLATE_EDGE_PX = 4.0
#: Gain of the surroundings' contrast features: the log-mapped fraction of an indicator light
#: in a plate's surroundings differs by about 0.4 between lights on and off; the gain brings
#: that contrast to about ±0.5, the range of the box features, so that plain Adam steps move
#: both kinds of weight alike.
SURROUND_GAIN = 2.5
#: Features of the plate context: "on a plate" and the plate surroundings' class fractions.
N_PLATE_FEATURES = 1 + N_CLASSES
N_LOCAL_FEATURES = N_CLASSES * (1 + len(CONTEXT_RADII_PX))
N_FEATURES = N_LOCAL_FEATURES + N_PLATE_FEATURES
#: Floor of a fraction before the log (a colour covering 0.1 % of a region is "present").
_EPS = 1e-3
#: Bits kept per colour channel for the class look-up table.
_BITS = 6


def _classes_exact(img: np.ndarray) -> np.ndarray:
    """Colour class (uint8, 0..7) of every pixel of an (..., 3) uint8 image or batch.

    Thresholds on value ``v = max/255`` and saturation ``s = (max-min)/max``: dark below
    v = 0.3; unsaturated (s < 0.35) grey below v = 0.65, light above; saturated pixels by hue
    sector from which channel is largest and how the other two compare.
    """
    img = np.asarray(img)
    r = img[..., 0].astype(np.int16)
    g = img[..., 1].astype(np.int16)
    b = img[..., 2].astype(np.int16)
    mx = np.maximum(np.maximum(r, g), b)
    mn = np.minimum(np.minimum(r, g), b)
    d = mx - mn
    out = np.full(mx.shape, 2, dtype=np.uint8)
    out[mx < 166] = 1
    sat = (100 * d.astype(np.int32) >= 35 * mx.astype(np.int32)) & (mx >= 77)
    max_r = (r == mx)
    max_g = (g == mx) & ~max_r
    max_b = ~max_r & ~max_g
    hue = np.empty(mx.shape, dtype=np.uint8)
    # red is the largest: red unless green or blue clearly lead the other (|h| > 0.05)
    hue[max_r] = 3
    hue[max_r & (10 * (g - b) > 3 * d)] = 4
    hue[max_r & (10 * (b - g) > 3 * d)] = 7
    # green is the largest: h = (2 + (b - r)/d)/6; the marker band 0.22–0.45 is "green"
    hue[max_g] = 5
    hue[max_g & (100 * (b - r) < -68 * d)] = 4
    hue[max_g & (10 * (b - r) > 7 * d)] = 6
    # blue is the largest: h = (4 + (r - g)/d)/6; beyond 0.75 it is purple
    hue[max_b] = 6
    hue[max_b & (10 * (r - g) > 5 * d)] = 7
    out[sat] = hue[sat]
    out[mx < 77] = 0
    return out


@lru_cache(maxsize=1)
def _lut() -> np.ndarray:
    levels = (np.arange(2 ** _BITS) << (8 - _BITS)) + (1 << (7 - _BITS))  # bin centres
    r, g, b = np.meshgrid(levels, levels, levels, indexing="ij")
    rgb = np.stack([r, g, b], axis=-1).astype(np.uint8)
    return _classes_exact(rgb).ravel()


def colour_classes(images: np.ndarray) -> np.ndarray:
    """Colour class (uint8, 0..7) of every pixel of an (..., 3) uint8 image or batch.

    The class of a colour is that of the centre of its 6-bit-per-channel bin (see
    :func:`_classes_exact` for the thresholds).
    """
    img = np.asarray(images, dtype=np.uint8)
    shift = 8 - _BITS
    r = (img[..., 0] >> shift).astype(np.uint32)
    g = (img[..., 1] >> shift).astype(np.uint32)
    b = (img[..., 2] >> shift).astype(np.uint32)
    return np.take(_lut(), (r << (2 * _BITS)) | (g << _BITS) | b)


@lru_cache(maxsize=1)
def _ring_template() -> tuple[int, np.ndarray]:
    """Half-size and ring index (times K) of every pixel of a candidate's context window."""
    half = int(math.ceil(CONTEXT_RADII_PX[-1]))
    yy, xx = np.mgrid[-half:half + 1, -half:half + 1]
    d = np.hypot(xx, yy)
    ring = np.searchsorted(np.asarray(CONTEXT_RADII_PX), d, side="left")  # len(radii) = outside
    return half, (ring * N_CLASSES).astype(np.intp)


def _edges(lo: float, hi: float) -> tuple[int, int]:
    # Pixel j covers [j - 0.5, j + 0.5): the pixels whose centre lies in [lo, hi].
    return int(math.ceil(lo)), int(math.floor(hi)) + 1


def candidate_features(classes: np.ndarray, boxes: Sequence[Box]) -> np.ndarray:
    """Features (M, :data:`N_FEATURES`) float64 of M candidates in one image.

    Parameters
    ----------
    classes : ndarray (H, W) uint8
        The image's colour classes (:func:`colour_classes`).
    boxes : sequence of Box, length M
        Marker boxes (px); the grasp point is the box centre.
    """
    h, w = classes.shape
    half, tmpl = _ring_template()
    n_r = len(CONTEXT_RADII_PX)
    out = np.empty((len(boxes), N_LOCAL_FEATURES))
    for i, box in enumerate(boxes):
        big = enlarge(box, BOX_SCALE)
        x0, x1 = _edges(big.x0, big.x1)
        y0, y1 = _edges(big.y0, big.y1)
        crop = classes[max(y0, 0):max(min(y1, h), 0), max(x0, 0):max(min(x1, w), 0)]
        local = np.bincount(crop.ravel(), minlength=N_CLASSES)[:N_CLASSES]
        out[i, :N_CLASSES] = local / max(crop.size, 1)
        cx, cy = int(round(box.cx)), int(round(box.cy))
        wx0, wx1 = max(cx - half, 0), min(cx + half + 1, w)
        wy0, wy1 = max(cy - half, 0), min(cy + half + 1, h)
        if wx0 >= wx1 or wy0 >= wy1:
            out[i, N_CLASSES:] = 0.0
            continue
        t = tmpl[wy0 - cy + half:wy1 - cy + half, wx0 - cx + half:wx1 - cx + half]
        counts = np.bincount((t + classes[wy0:wy1, wx0:wx1]).ravel(),
                             minlength=(n_r + 1) * N_CLASSES)[:n_r * N_CLASSES]
        disc = np.cumsum(counts.reshape(n_r, N_CLASSES), axis=0)
        out[i, N_CLASSES:] = (disc / np.maximum(disc.sum(axis=1, keepdims=True), 1)).ravel()
    local = np.log(out + _EPS) / -math.log(_EPS) + 1.0
    return np.concatenate([local, plate_context(classes, boxes)], axis=1)


#: Feature sets: ``"plates"`` the 1.4× box and the plate surroundings' contrast (without the
#: bare "on a plate" value, which by itself says nothing about heat and which the box shows
#: anyway); ``"discs"`` the 1.4× box and the context discs; ``"all"`` both (still without
#: the bare "on").
CONTEXTS = ("plates", "discs", "all")


def feature_columns(context: str) -> np.ndarray:
    """Column indices of :func:`candidate_features` that feature set ``context`` uses."""
    box = np.arange(N_CLASSES)
    discs = np.arange(N_CLASSES, N_LOCAL_FEATURES)
    plates = np.arange(N_LOCAL_FEATURES + 1, N_FEATURES)  # "on" itself: see plate_context
    parts = {"plates": (box, plates), "discs": (box, discs), "all": (box, discs, plates)}
    if context not in parts:
        raise ValueError(f"context must be one of {CONTEXTS}, got {context!r}")
    return np.concatenate(parts[context])


@dataclass(frozen=True, slots=True)
class PlateRegion:
    """A round dark region of an image (a hotplate candidate) and its surroundings.

    ``surround`` are the colour-class fractions (log-mapped like the other features) of the
    annulus :data:`PLATE_SURROUND_PX` beyond its rim.
    """

    cx: float
    cy: float
    radius_px: float
    surround: np.ndarray


def find_plates(classes: np.ndarray) -> list[PlateRegion]:
    """The round dark regions of an image's colour classes (H, W), largest first.

    A dark connected region of at least :data:`PLATE_MIN_AREA_PX` with its holes filled (the
    objects standing on it) is a plate: its centre and radius come from its bounding box (the
    larger side, so an object cutting into the rim does not shrink it).
    """
    h, w = classes.shape
    labels, n = ndimage.label(classes == 0)
    if n == 0:
        return []
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    out = []
    for k, sl in enumerate(ndimage.find_objects(labels)):
        if sizes[k + 1] < PLATE_MIN_AREA_PX:
            continue
        ys, xs = sl
        bw, bh = xs.stop - xs.start, ys.stop - ys.start
        if not 0.6 <= bw / bh <= 1.67:  # not round: no plate
            continue
        r = 0.5 * max(bw, bh)
        cx = 0.5 * (xs.start + xs.stop - 1)
        cy = 0.5 * (ys.start + ys.stop - 1)
        lo, hi = r + PLATE_SURROUND_PX[0], r + PLATE_SURROUND_PX[1]
        x0, x1 = max(int(cx - hi), 0), min(int(cx + hi) + 2, w)
        y0, y1 = max(int(cy - hi), 0), min(int(cy + hi) + 2, h)
        yy, xx = np.ogrid[y0:y1, x0:x1]
        d = np.hypot(xx - cx, yy - cy)
        ring = classes[y0:y1, x0:x1][(d >= lo) & (d <= hi)]
        frac = np.bincount(ring, minlength=N_CLASSES)[:N_CLASSES] / max(ring.size, 1)
        out.append(PlateRegion(cx, cy, r, np.log(frac + _EPS) / -math.log(_EPS) + 1.0))
    out.sort(key=lambda p: -p.radius_px)
    return out


def plate_context(classes: np.ndarray, boxes: Sequence[Box]) -> np.ndarray:
    """Plate features (M, :data:`N_PLATE_FEATURES`) of M candidates in one image.

    For the plate whose rim is nearest a candidate's grasp point: ``on``, 1 well inside it and
    0 well outside (a ramp :data:`PLATE_EDGE_PX` wide across the rim), then ``on`` times the
    contrast of that plate's surroundings with the other plates' in the same picture: each
    class fraction minus its midrange over the picture's plates, times
    :data:`SURROUND_GAIN`. All 0 in an image without plates. What the contrast means (a red
    light where the other plates have a dark one) is for the classifier to learn; the
    contrast makes it independent of the camera's colour balance and of the mix of plates.
    """
    out = np.zeros((len(boxes), N_PLATE_FEATURES))
    plates = find_plates(classes)
    if not plates or not boxes:
        return out
    centres = np.array([[p.cx, p.cy] for p in plates])
    radii = np.array([p.radius_px for p in plates])
    surround = np.array([p.surround for p in plates])
    # Relative to the midrange over the picture's plates: + for the odd ones out on one side,
    # - on the other, the same whatever the mix of on and off plates.
    mid = 0.5 * (surround.max(axis=0) + surround.min(axis=0))
    contrast = SURROUND_GAIN * (surround - mid)
    for i, box in enumerate(boxes):
        dist = np.hypot(centres[:, 0] - box.cx, centres[:, 1] - box.cy) - radii
        j = int(np.argmin(dist))
        on = float(np.clip(0.5 - dist[j] / PLATE_EDGE_PX, 0.0, 1.0))
        out[i, 0] = on
        out[i, 1:] = on * contrast[j]
    return out
