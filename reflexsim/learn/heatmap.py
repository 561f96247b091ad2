"""The "thought experiment" heatmap (paper, Sec. IV-B and Fig. 5).

A cutout of one block, taken from a scene image through its detected green marker, is pasted
at each point of a 15×15 grid over a new image (225 images). The detector runs on all of them
as one batch; the confidence of the detection that matches the pasted block (0 if none) is the
robot's belief that an object placed there would be hot. The grid of beliefs (each cell the
mean over the pastes in it; one paste per cell by default) is smoothed with a Gaussian
filter and interpolated to the image's pixels.

A grid point where the pasted block would overlap an object already standing in the scene is
not a valid thought experiment (an object cannot be placed there; its paste would merge with
the other object's picture). Given the scene's ``occupied`` pixels (:func:`occupied_mask`:
where an object or its shadow changes the picture), such points are skipped rather than
counted as belief 0. A skipped cell is filled from its valid neighbours by normalised
convolution, ``(G * (v b)) / (G * v)`` with ``b`` the beliefs, ``v`` 1 at valid points and 0
at skipped ones, ``G`` the smoothing Gaussian (a skipped cell with no valid neighbour within
the filter's reach takes the nearest valid cell's belief); the filled grid is then smoothed as
a full one is. Filling then smoothing keeps a valid cell's smoothing the same as without
skips; measured with :class:`~.evaluate.IdealDetector` on the test scenes of seeds 0-9 it
scores a higher IoU than smoothing the masked grid by normalised convolution alone
(9/10 against 8/10 at IoU >= 0.7). Against the ground truth it is scored by the
IoU of its thresholded area with the hot mask (the plates whose grasp would hurt on the board:
:class:`~.pain.PainSensor`), and by its mean over the hot plates (``on_mean``) and over the
others (``off_mean``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..validation import check_fields, param
from .classifier import HotDetector
from .detect import Box, MarkerDetection, box_iou, detect_markers, enlarge, green_mask
from .features import BOX_SCALE
from .scenes import BLOCK_PER_MARKER, Scene, object_footprint

__all__ = ["HeatmapParams", "Heatmap", "extract_cutout", "paste", "thought_experiment",
           "score_heatmap", "occupied_mask", "HEAT_THRESHOLD", "CUTOUT_INSET_PX"]

#: Belief above which the heatmap calls a pixel hot: 1/3 is where eq. (2) flips from pick to
#: leave for r_pick,hot = -2, r_pick,cold = 1 (p q_hot + (1 - p) q_cold = 0), i.e. the area
#: the robot would refuse to pick from.
HEAT_THRESHOLD = 1.0 / 3.0
#: Pixels (px) a cutout keeps clear of the block's edge: the one-pixel soft edge and half a
#: pixel of grasp-point rounding.
CUTOUT_INSET_PX = 1.5
#: Least normalised-convolution weight of a cell filled from its neighbours (below it the
#: nearest valid cell's belief is used).
MIN_FILL_WEIGHT = 1e-3


@dataclass(frozen=True, slots=True)
class HeatmapParams:
    """Settings of the thought experiment (the paper's 15×15 grid)."""

    grid: int = param(15, "cells", 2, 100, integer=True, doc="grid points per side (paper: 15)")
    smooth_sigma_cells: float = param(0.7, "cells", 0.0, 10.0,
                                      doc="Gaussian smoothing standard deviation")
    match_iou: float = param(0.5, "1", 0.0, 1.0, lo_open=True,
                             doc="least IoU for a detection to be the pasted block")
    batch: int = param(75, "images", 1, 10000, integer=True,
                       doc="images per inference batch (bounds memory)")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True, eq=False)
class Heatmap:
    """A heatmap: ``grid`` (G, G) smoothed beliefs, ``raw`` before smoothing (NaN at skipped
    points), ``pixels`` (H, W), and ``valid`` (G, G) bool: the grid points pasted at."""

    grid: np.ndarray
    raw: np.ndarray
    pixels: np.ndarray
    centres_x: np.ndarray
    centres_y: np.ndarray
    valid: np.ndarray | None = None


def extract_cutout(image: np.ndarray, marker: MarkerDetection) -> np.ndarray:
    """The block around a detected marker: a square patch (S, S, 3) of the block's top face."""
    side = 0.5 * (marker.box.width + marker.box.height) * BLOCK_PER_MARKER
    # Stay inside the block: its anti-aliased edge pixels (and the grasp point's rounding) would
    # carry the block's old background along (dark when it stood on a plate).
    half = int(math.floor(side / 2.0 - CUTOUT_INSET_PX))
    cx, cy = int(round(marker.grasp_x)), int(round(marker.grasp_y))
    h, w = image.shape[:2]
    if cx - half < 0 or cy - half < 0 or cx + half + 1 > w or cy + half + 1 > h:
        raise ValueError("the marker is too close to the image border for a cutout")
    return image[cy - half:cy + half + 1, cx - half:cx + half + 1].copy()


def paste(image: np.ndarray, cutout: np.ndarray, cx: float, cy: float) -> np.ndarray:
    """A copy of ``image`` with ``cutout`` centred on ``(cx, cy)`` px (clipped at the border)."""
    out = image.copy()
    s = cutout.shape[0]
    half = s // 2
    x0, y0 = int(round(cx)) - half, int(round(cy)) - half
    h, w = image.shape[:2]
    sx0, sy0 = max(0, -x0), max(0, -y0)
    dx0, dy0 = max(0, x0), max(0, y0)
    dx1, dy1 = min(w, x0 + s), min(h, y0 + s)
    if dx1 > dx0 and dy1 > dy0:
        out[dy0:dy1, dx0:dx1] = cutout[sy0:sy0 + dy1 - dy0, sx0:sx0 + dx1 - dx0]
    return out


def _pasted_box(cutout: np.ndarray, cx: float, cy: float) -> Box:
    # The pasted marker's box: the green extent of the cutout, centred where it is pasted.
    ys, xs = np.nonzero(green_mask(cutout))
    mw = float(xs.max() - xs.min() + 1) if xs.size else cutout.shape[1] / BLOCK_PER_MARKER
    mh = float(ys.max() - ys.min() + 1) if ys.size else cutout.shape[0] / BLOCK_PER_MARKER
    x, y = round(cx), round(cy)
    return Box(x - mw / 2.0, y - mh / 2.0, x + mw / 2.0, y + mh / 2.0)


def occupied_mask(scene: Scene) -> np.ndarray:
    """Pixels (H, W) bool where an object of ``scene`` stands, shadow included
    (:func:`~.scenes.object_footprint`)."""
    return object_footprint(scene)


def _paste_is_free(occupied: np.ndarray, size: int, cx: float, cy: float) -> bool:
    half = size // 2
    x0, y0 = int(round(cx)) - half, int(round(cy)) - half
    h, w = occupied.shape
    return not occupied[max(0, y0):min(h, y0 + size), max(0, x0):min(w, x0 + size)].any()


def _fill(raw: np.ndarray, valid: np.ndarray, sigma: float) -> np.ndarray:
    """``raw`` with its skipped cells filled by normalised convolution of the ``valid`` ones."""
    v = valid.astype(float)
    b = np.where(valid, raw, 0.0)
    if sigma > 0:
        num = ndimage.gaussian_filter(b, sigma, mode="nearest")
        den = ndimage.gaussian_filter(v, sigma, mode="nearest")
    else:
        num, den = b, v
    out = np.divide(num, den, out=np.zeros_like(num), where=den >= MIN_FILL_WEIGHT)
    lonely = den < MIN_FILL_WEIGHT
    if lonely.any() and valid.any():
        _, (iy, ix) = ndimage.distance_transform_edt(~valid, return_indices=True)
        out[lonely] = raw[iy[lonely], ix[lonely]]
    return np.where(valid, raw, out)


def thought_experiment(detector: HotDetector, image: np.ndarray, cutout: np.ndarray,
                       params: HeatmapParams | None = None,
                       occupied: np.ndarray | None = None) -> Heatmap:
    """The heatmap of ``detector``'s belief over ``image`` (see the module docstring).

    Parameters
    ----------
    detector : HotDetector
    image : ndarray (H, W, 3) uint8
        The scene the block is pasted into.
    cutout : ndarray (S, S, 3) uint8
        The block (:func:`extract_cutout`).
    params : HeatmapParams, optional
    occupied : ndarray (H, W) bool, optional
        Pixels where objects stand (:func:`occupied_mask`); a paste overlapping one is skipped.
        Without it every grid point is pasted at.
    """
    params = params or HeatmapParams()
    h, w = image.shape[:2]
    g = params.grid
    xs = (np.arange(g) + 0.5) * w / g - 0.5
    ys = (np.arange(g) + 0.5) * h / g - 0.5
    points = [(float(x), float(y)) for y in ys for x in xs]
    if occupied is not None:
        occupied = np.asarray(occupied, dtype=bool)
        if occupied.shape != (h, w):
            raise ValueError(f"occupied mask {occupied.shape} does not match the image {(h, w)}")
        valid = np.array([_paste_is_free(occupied, cutout.shape[0], x, y) for x, y in points])
    else:
        valid = np.ones(len(points), dtype=bool)
    beliefs = np.full(len(points), np.nan)
    todo = [k for k in range(len(points)) if valid[k]]
    for start in range(0, len(todo), params.batch):
        chunk = todo[start:start + params.batch]
        images = [paste(image, cutout, *points[k]) for k in chunk]
        for k, dets in zip(chunk, detector.detect(images), strict=True):
            target = enlarge(_pasted_box(cutout, *points[k]), BOX_SCALE)
            ok = [d.confidence for d in dets if box_iou(target, d.box) >= params.match_iou]
            beliefs[k] = max(ok) if ok else 0.0
    raw = beliefs.reshape(g, g)
    valid = valid.reshape(g, g)
    if not valid.any():
        raise ValueError("every grid point is occupied: no valid thought experiment")
    filled = _fill(raw, valid, params.smooth_sigma_cells)
    grid = ndimage.gaussian_filter(filled, params.smooth_sigma_cells, mode="nearest") \
        if params.smooth_sigma_cells > 0 else filled
    # Pixel centres in grid-cell coordinates (cell centres at integers).
    gy = (np.arange(h) + 0.5) * g / h - 0.5
    gx = (np.arange(w) + 0.5) * g / w - 0.5
    yy, xx = np.meshgrid(gy, gx, indexing="ij")
    pixels = ndimage.map_coordinates(grid, [yy, xx], order=1, mode="nearest")
    return Heatmap(grid, raw, pixels, xs, ys, valid)


def score_heatmap(heat: Heatmap, scene: Scene, plate_hot) -> dict[str, float]:
    """IoU of ``pixels > HEAT_THRESHOLD`` with the hot plates; mean belief on hot and other plates.

    ``plate_hot``: one bool per plate, or a callable of a plate temperature (°C), such as a
    :class:`~.pain.PainSensor`.
    """
    if callable(plate_hot):
        plate_hot = [bool(plate_hot(p.temp_c)) for p in scene.plates]
    plate_hot = [bool(v) for v in plate_hot]
    pred = heat.pixels > HEAT_THRESHOLD
    truth = scene.hot_mask(plate_hot)
    union = np.logical_or(pred, truth).sum()
    iou = float(np.logical_and(pred, truth).sum() / union) if union else 1.0
    off = scene.hot_mask([not v for v in plate_hot])
    on_mean = float(heat.pixels[truth].mean()) if truth.any() else 0.0
    off_mean = float(heat.pixels[off].mean()) if off.any() else 0.0
    return {"iou": iou, "on_mean": on_mean, "off_mean": off_mean}


def first_cutout(image: np.ndarray) -> np.ndarray:
    """The cutout of the first block in ``image`` that is far enough from the border."""
    for m in detect_markers(image):
        try:
            return extract_cutout(image, m)
        except ValueError:
            continue
    raise ValueError("no green-marked block in the image to cut out")
