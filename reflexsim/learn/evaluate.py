"""Judging a trained detector against the board: agreement, learned boundary, heatmap scores.

None of this is shown to the learner; it asks the board (a :class:`~.pain.PainSensor`) what a
grasp of each object would do and compares with the detector's belief.

- :func:`agreement`: the share of held-out grasps (blocks in scenes the run never saw) on
  which "the detector believes it hot" (P ≥ :data:`HOT_PROBABILITY`) equals "the grasp hurts".
- :func:`learned_boundary_c`: the plate temperature at which the detector's belief in blocks
  standing on plates crosses :data:`HOT_PROBABILITY`, everything else in the pictures held
  fixed (:func:`~.scenes.rerender`): the boundary the classifier learned, to compare with
  the board's :func:`~.pain.pain_boundary_c`.

What the goals can ask of any detector, measured with ideal ones that read the ground truth
(references for the goals, independent of the learned model):

- :class:`IdealDetector`: a :class:`~.classifier.HotDetector` whose belief in a marker is 1
  exactly when its grasp point lies on a plate that hurts (0 otherwise); run through
  :func:`~.heatmap.thought_experiment` and :func:`~.heatmap.score_heatmap`, it gives the IoU
  a belief that is right at every paste point reaches through the 15×15 grid's smoothing and
  threshold.
- :func:`rim_profile`: where a heatmap's belief on the plates that hurt is weak: its mean
  over the grid points well inside such a plate, within a band inside its rim (where a
  pasted block overhangs the rim, a position no scene ever shows the learner: objects stand
  wholly on or off a plate), and within the band outside it.
- :func:`ideal_latter_half`: the latter-half score (configurations assessed perfectly) of a
  verdict that is the board's own with its boundary moved by ``shift_k``: how precisely the
  boundary must be learned for the 14-of-15 goal, given the temperatures the scenes draw.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .classifier import HotDetection, ThinDetector, TrainingImage
from .detect import detect_markers, enlarge
from .features import BOX_SCALE
from .pain import PainSensor
from .scenes import Scene, SceneSpec, generate_scene, rerender

__all__ = ["rim_profile", "RIM_BAND_PX", "RIM_MARGIN_K", "HOT_PROBABILITY", "HELD_OUT_BASE",
           "held_out_scenes", "agreement", "belief_curve", "learned_boundary_c",
           "BOUNDARY_PROBE_TOL_K", "IdealDetector", "ideal_latter_half"]

#: Belief at which the detector calls an object hot (a classifier's even odds).
HOT_PROBABILITY = 0.5
#: Scene seeds of held-out scenes start here (a run's scenes come from
#: :func:`~.loop.scene_seed`, 32-bit hashes; these are small integers, never those).
HELD_OUT_BASE = 7_000_000
#: Resolution of :func:`learned_boundary_c` (K): well below the 5 K goal.
BOUNDARY_PROBE_TOL_K = 0.25


def held_out_scenes(n: int, offset: int = 0, spec: SceneSpec | None = None) -> list[Scene]:
    """``n`` scenes no learning run uses (seeds from :data:`HELD_OUT_BASE` + ``offset``)."""
    return [generate_scene(HELD_OUT_BASE + offset + k, spec) for k in range(n)]


def _blocks(scene: Scene):
    out = []
    for m in detect_markers(scene.image):
        o = scene.object_at(m.grasp_x, m.grasp_y)
        if o is not None:
            out.append((m, o))
    return out


def agreement(detector: ThinDetector, sensor: PainSensor, scenes: Sequence[Scene]
              ) -> tuple[float, int, np.ndarray, np.ndarray, np.ndarray]:
    """Share of grasps where the detector's verdict equals the board's reflex.

    Returns
    -------
    share : float
    n : int
        Grasps judged (every detected block of ``scenes``).
    temps, believed, hurts : ndarray
        Per grasp: object temperature (°C), detector verdict, board verdict.
    """
    temps, believed = [], []
    for s in scenes:
        pairs = _blocks(s)
        if not pairs:
            continue
        p = detector.probabilities(s.image, [m.box for m, _ in pairs])
        temps += [o.temp_c for _, o in pairs]
        believed += list(p >= HOT_PROBABILITY)
    temps_a = np.asarray(temps, dtype=float)
    believed_a = np.asarray(believed, dtype=bool)
    hurts = np.asarray(sensor.pain(list(temps_a)), dtype=bool)
    share = float(np.mean(believed_a == hurts)) if temps_a.size else float("nan")
    return share, int(temps_a.size), temps_a, believed_a, hurts


def belief_curve(detector: ThinDetector, scenes: Sequence[Scene], temps_c: Sequence[float]
                 ) -> np.ndarray:
    """Median belief (len(temps_c),) in the blocks standing on plates, with every plate of
    every scene re-rendered at each temperature (°C)."""
    out = []
    for t in temps_c:
        ps = []
        for s in scenes:
            if not any(o.plate >= 0 for o in s.blocks):
                continue
            r = rerender(s, [t] * len(s.plates))
            pairs = [(m, o) for m, o in _blocks(r) if o.plate >= 0]
            if pairs:
                ps += list(detector.probabilities(r.image, [m.box for m, _ in pairs]))
        out.append(float(np.median(ps)) if ps else float("nan"))
    return np.asarray(out)


def learned_boundary_c(detector: ThinDetector, scenes: Sequence[Scene], *,
                       lo_c: float | None = None, hi_c: float | None = None,
                       tol_k: float = BOUNDARY_PROBE_TOL_K) -> float | None:
    """Plate temperature (°C) at which the median belief in blocks on plates reaches
    :data:`HOT_PROBABILITY`, by bisection between ``lo_c`` (default: the scenes' ambient) and
    ``hi_c`` (default: their hottest setpoint); ``None`` if the belief is below it even at
    ``hi_c``, ``lo_c`` if it is above it already there.

    The median belief rises with the plate temperature for any detector that has learned
    "redder surroundings are hotter"; bisection assumes that, as a classifier boundary does.
    """
    spec = scenes[0].spec
    lo = spec.ambient_c if lo_c is None else float(lo_c)
    hi = spec.setpoint_max_c if hi_c is None else float(hi_c)

    def above(t: float) -> bool:
        return bool(belief_curve(detector, scenes, [t])[0] >= HOT_PROBABILITY)

    if above(lo):
        return lo
    if not above(hi):
        return None
    while hi - lo > tol_k:
        mid = 0.5 * (lo + hi)
        if above(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


#: Width (px) of the bands inside and outside a plate's rim of :func:`rim_profile`: about a
#: block's half side (9-11 px on defaults), so a paste in the inner band overhangs the rim.
RIM_BAND_PX = 12.0
#: Plates within this many kelvin of the board's boundary are left out of :func:`rim_profile`
#: (there a right belief is itself uncertain).
RIM_MARGIN_K = 3.0


def rim_profile(heat, scene: Scene, sensor: PainSensor, band_px: float = RIM_BAND_PX,
                margin_k: float = RIM_MARGIN_K) -> dict[str, tuple[float, int]]:
    """Mean raw belief and count of a heatmap's valid grid points by their place relative
    to the nearest plate that hurts (more than ``margin_k`` K above the boundary).

    Returns ``{"interior": ..., "rim": ..., "outside": ...}``, each ``(mean, n)``
    (NaN mean when n = 0): more than ``band_px`` inside the rim, within ``band_px`` inside
    it, within ``band_px`` outside it. Points nearer a plate that does not hurt are skipped.
    """
    edge = sensor.boundary_c()
    hurts = sensor.pain([p.temp_c for p in scene.plates])
    valid = heat.valid if heat.valid is not None else np.ones(heat.raw.shape, dtype=bool)
    zones: dict[str, list[float]] = {"interior": [], "rim": [], "outside": []}
    for j, y in enumerate(heat.centres_y):
        for i, x in enumerate(heat.centres_x):
            if not valid[j, i]:
                continue
            k = int(np.argmin([abs(np.hypot(x - p.cx, y - p.cy) - p.radius_px)
                               for p in scene.plates]))
            p = scene.plates[k]
            if not hurts[k] or edge is None or p.temp_c - edge <= margin_k:
                continue
            inside = p.radius_px - float(np.hypot(x - p.cx, y - p.cy))
            zone = "interior" if inside > band_px else "rim" if inside > 0 else \
                "outside" if inside > -band_px else None
            if zone is not None:
                zones[zone].append(float(heat.raw[j, i]))
    return {z: (float(np.mean(v)) if v else float("nan"), len(v)) for z, v in zones.items()}


class IdealDetector:
    """A detector that knows one scene's plates and which of them hurt (a reference).

    Parameters
    ----------
    scene : Scene
        The scene whose plates are judged (the heatmap's test scene).
    sensor : PainSensor
        The board: a plate hurts iff a grasp of an object at its temperature does.

    Every green marker in an image is reported, with confidence 1 if its grasp point (the
    marker's centre, px) lies on a plate that hurts and 0 otherwise. It is never trained.
    """

    def __init__(self, scene: Scene, sensor: PainSensor) -> None:
        hurts = sensor.pain([p.temp_c for p in scene.plates])
        self._hot = [p for p, h in zip(scene.plates, hurts, strict=True) if h]

    @property
    def trained(self) -> bool:
        return True

    def belief(self, x: float, y: float) -> float:
        """1.0 if the point ``(x, y)`` px lies on a plate that hurts, else 0.0."""
        return float(any(np.hypot(x - p.cx, y - p.cy) <= p.radius_px for p in self._hot))

    def detect(self, images: Sequence[np.ndarray]) -> list[list[HotDetection]]:
        return [[HotDetection(enlarge(m.box, BOX_SCALE), self.belief(m.grasp_x, m.grasp_y))
                 for m in detect_markers(img)] for img in images]

    def fit(self, dataset: Sequence[TrainingImage], *, seed: int):
        raise TypeError("an IdealDetector reads the ground truth; it is not trained")

    def state(self):
        return None

    def load_state(self, state) -> None:
        return None


def ideal_latter_half(seed: int, sensor: PainSensor, shifts_k: Sequence[float],
                      configs: int = 30) -> list[int]:
    """Per shift (K) of ``shifts_k``: configurations of the latter half of a run with ``seed``
    that the verdict "hot iff the grasp of an object ``shift`` K cooler would hurt" (the
    board's boundary moved up by ``shift``; negative: down) assesses perfectly, i.e. agrees
    with the board on every detected object.

    The scenes are those :func:`~.loop.run_learning` draws for ``seed``; a detected marker
    that holds no block counts as a grasp at the ambient (as :class:`~.loop.Robot` does).
    """
    from .loop import scene_seed

    half = configs // 2
    temps, owner = [], []
    for k in range(half, configs):
        scene = generate_scene(scene_seed(seed, k))
        for m in detect_markers(scene.image):
            o = scene.object_at(m.grasp_x, m.grasp_y)
            temps.append(o.temp_c if o is not None else scene.spec.ambient_c)
            owner.append(k)
    hurts = np.asarray(sensor.pain(temps), dtype=bool)
    owner_a = np.asarray(owner, dtype=int)
    out = []
    for d in shifts_k:
        believed = np.asarray(sensor.pain([t - float(d) for t in temps]), dtype=bool)
        out.append((configs - half) - len(set(owner_a[hurts != believed].tolist())))
    return out
