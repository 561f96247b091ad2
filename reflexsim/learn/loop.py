"""Algorithm 1 of the paper: the epsilon-greedy iterative learning process.

Per stove configuration the :class:`Learner` takes the camera image, detects the green-marked
objects and their grasp points, gets ``p_i = P(hot)`` from its detector (0 for an object with
no matching detection, and for every object before the first training), computes the predicted
reward (1) and the optimal actions (2), and draws the applied actions epsilon-greedily (3) with
``epsilon = exp(-gamma n)`` (4), ``n`` the number of trainings so far. Every pick is executed by
the :class:`Robot`, which simulates the grasp on the reflex board (:mod:`.pain`: one batch of
the vector engine per configuration, the picked objects' true temperatures, a contact of
limited duration) and hands back only the pain label, and for a painful grasp when the
reflex fired (a fraction of the grasp: what the gripper feels besides "it hurt", kept with
the hot label for the detector's latency levels); a painful pick sets
``q_pick,hot = r_pick,hot`` and a painless one ``q_pick,cold = r_pick,cold``. If a pick
hurt, the image with its labels is augmented 14 times (Table I), split 10:4 into training
and validation images, appended to the expanding data set, and the detector is trained on all
of it from its current weights, keeping the best validation weights; then ``n`` grows by one.

Choices where the paper is silent (each is tested):

- **The empty Q table.** An entry no experience has filled yet counts as 0 in (1): an unknown
  outcome is neither reward nor penalty. With ties in (2) resolved towards picking, a robot
  that knows only ``q_pick,hot`` still picks objects it does not believe hot (``p = 0``), and
  one that knows nothing acts on epsilon alone (``epsilon = 1`` until the first training).
- **The random action** of (3) is pick or leave with equal probability
  (``exploration="uniform"``, the default). ``exploration="uncertainty"`` directs it by the
  detector's uncertainty, as the paper's Sec. VI proposes ("if the training loss data can be
  used to guide exploration"): the number of objects explored is drawn as in (3) (each with
  probability epsilon), but *which* objects are explored is drawn without replacement with
  weights that peak where ``p_i`` is at the decision threshold ``p* = q_cold / (q_cold -
  q_hot)`` of (2) (:func:`uncertainty_weights`); an explored object takes a random action as
  in (3). Objects believed hot are otherwise never picked, so the labels near
  the learned boundary come only from exploration. Until both Q entries are known there is
  no threshold and every object weighs the same. The default stays ``"uniform"``, chosen on
  seeds 0–9 (``python benchmarks/run.py --json learn``, keys ``seeds_latter_half_ge_14_*``
  and their ``*_uncertainty`` twins): with the scale-pyramid detector "uncertainty" brought
  the learned boundary within 1 K on more seeds (5 against 1 of 10) but reached 14 of 15 on
  fewer (4 against 6); with the frame detector both reach 14 of 15 on 9 of 10, so the
  paper's uniform exploration stays.
- **Labels besides l_hot.** The thin detector classifies candidates, so it needs negatives.
  By default (``negatives="picked"``) they are the objects picked without pain: labels the
  board gave. ``negatives="all"`` makes every detected object not in l_hot a negative of its
  image, as YOLO treats unlabelled regions; then an object left alone because it was believed
  hot becomes a cold label, and the belief "everything on a plate is hot" can never be
  corrected. ``negatives="unbelieved"`` labels the unpicked objects cold except those believed
  hot. Measured on seeds 0–5 (30 configurations, default board; latter-half perfect summed
  over the seeds, agreement with the board on held-out grasps): "all" 35–45 and 0.76–0.93,
  "unbelieved" 47–65 and 0.85–0.98, "picked" with ``keep="picked"`` 76 and 0.96–0.98.
- **Which scenes enter the data set.** The paper adds a scene after a painful pick. By default
  (``keep="picked"``) every scene with a pick is added, since a painless pick is a label
  too: without it a plate that looks like the hot ones but is cold is never a negative.
  Training still happens only after pain (l. 27), so ``n`` and ``epsilon`` follow the paper.
- **The reward error of Fig. 7** uses the Q table the decision was made with, and ``R``, the
  best reward the configuration allowed, counts ``r_pick,cold`` per object whose grasp would
  not hurt on this board (the evaluation asks the board about every object; the learner is
  told only about its picks).

The learner never sees the ground truth: only images, its own detections and pain labels. The
ground truth is read by the :class:`Robot` (to know which object a grasp holds and how hot it
is) and by the per-configuration metrics.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..validation import ParameterError, check_fields, choice, param
from .augment import Augmentation, AugmentParams, apply_augmentation, draw_augmentation
from .classifier import FitReport, HotDetector, ThinDetector, TrainingImage
from .detect import MarkerDetection, box_iou, detect_markers, enlarge
from .features import BOX_SCALE
from .pain import PainSensor
from .scenes import Scene, SceneSpec, generate_scene

__all__ = ["LoopParams", "QTable", "predicted_reward", "optimal_actions", "epsilon",
           "epsilon_greedy", "uncertainty_weights", "directed_epsilon_greedy",
           "decision_threshold", "UNCERTAINTY_FLOOR", "Learner", "Robot", "ConfigRecord",
           "LearningRun", "run_learning", "scene_seed"]


@dataclass(frozen=True, slots=True)
class LoopParams:
    """Settings of Algorithm 1 (the paper's values by default)."""

    configs: int = param(30, "configurations", 1, 10000, integer=True,
                         doc="stove configurations to run (paper: 30)")
    gamma: float = param(0.3, "1", 0.0, 100.0, doc="epsilon decay per training, eq. (4)")
    r_hot: float = param(-2.0, "reward", -1e6, 0.0, hi_open=True, doc="r_pick,hot")
    r_cold: float = param(1.0, "reward", 0.0, 1e6, lo_open=True, doc="r_pick,cold")
    images_per_scene: int = param(14, "images", 2, 1000, integer=True,
                                  doc="augmented images per observed scene")
    train_images: int = param(10, "images", 1, 999, integer=True,
                              doc="of which training images (the rest validate): 10:4")
    negatives: str = choice("picked", ("picked", "all", "unbelieved"),
                            doc="negatives: every object not labelled hot (YOLO background), "
                                "or only objects picked without pain")
    match_iou: float = param(0.5, "1", 0.0, 1.0, lo_open=True,
                             doc="least IoU for a detection to belong to an object")
    keep: str = choice("picked", ("picked", "pain"),
                       doc="scenes added to the data set: those with a painful pick (the "
                           "paper), or every scene with a pick (painless picks are labels "
                           "too); training still happens only after pain")
    exploration: str = choice("uniform", ("uniform", "uncertainty"),
                              doc="which objects eq. (3) explores: each with probability "
                                  "epsilon, or as many drawn with weights peaking at the "
                                  "decision threshold of (2)")

    def __post_init__(self) -> None:
        check_fields(self)
        if self.train_images >= self.images_per_scene:
            raise ParameterError("train_images", self.train_images,
                                 f"must be below images_per_scene = {self.images_per_scene}")


@dataclass(frozen=True, slots=True)
class QTable:
    """The immediate reward table; ``None`` is an entry no experience has filled yet."""

    pick_hot: float | None = None
    pick_cold: float | None = None

    def hot(self) -> float:
        """``q_pick,hot`` as used in (1): 0 while empty."""
        return 0.0 if self.pick_hot is None else self.pick_hot

    def cold(self) -> float:
        """``q_pick,cold`` as used in (1): 0 while empty."""
        return 0.0 if self.pick_cold is None else self.pick_cold


def _pick_value(p: np.ndarray, q: QTable) -> np.ndarray:
    return p * q.hot() + (1.0 - p) * q.cold()


def predicted_reward(a: ArrayLike, p: ArrayLike, q: QTable) -> float:
    """Eq. (1): ``R_pred = sum_i r(a_i, p_i, Q)``, ``r = p q_hot + (1 - p) q_cold`` if picked."""
    picked = np.asarray(a, dtype=bool)
    return float(np.sum(np.where(picked, _pick_value(np.asarray(p, dtype=float), q), 0.0)))


def optimal_actions(p: ArrayLike, q: QTable) -> np.ndarray:
    """Eq. (2): the reward is a sum over objects, so pick iff ``r(1, p_i) >= r(0, p_i) = 0``."""
    return (_pick_value(np.asarray(p, dtype=float), q) >= 0.0).astype(int)


def epsilon(n: int, gamma: float) -> float:
    """Eq. (4): ``exp(-gamma n)``."""
    return math.exp(-gamma * n)


def epsilon_greedy(a_opt: ArrayLike, eps: float, rng: np.random.Generator) -> np.ndarray:
    """Eq. (3): per object the optimal action with probability 1 - eps, else a random one."""
    best = np.asarray(a_opt, dtype=int)
    explore = rng.random(best.size) < eps
    random_a = rng.integers(0, 2, best.size)
    return np.where(explore, random_a, best)


#: Least weight of an object in :func:`uncertainty_weights` (relative to 1 at the threshold),
#: so an object the detector is sure of can still be explored.
UNCERTAINTY_FLOOR = 0.05


def decision_threshold(q: QTable) -> float | None:
    """``p*`` where (2) flips from pick to leave, ``q_cold / (q_cold - q_hot)``; ``None``
    until both entries are known."""
    if q.pick_hot is None or q.pick_cold is None:
        return None
    return q.pick_cold / (q.pick_cold - q.pick_hot)


def uncertainty_weights(p: ArrayLike, threshold: float | None) -> np.ndarray:
    """Exploration weights (M,): 1 at ``p = threshold``, falling linearly to
    :data:`UNCERTAINTY_FLOOR` at the farther of p = 0 and p = 1; all 1 without a threshold."""
    p = np.asarray(p, dtype=float)
    if threshold is None:
        return np.ones(p.size)
    span = max(threshold, 1.0 - threshold)
    return np.maximum(1.0 - np.abs(p - threshold) / span, UNCERTAINTY_FLOOR)


def directed_epsilon_greedy(a_opt: ArrayLike, p: ArrayLike, eps: float, threshold: float | None,
                            rng: np.random.Generator) -> np.ndarray:
    """Eq. (3) directed by uncertainty: ``k`` objects explored, ``k`` drawn as in (3) (each
    object with probability ``eps``), chosen by :func:`uncertainty_weights`; each takes a
    random action (pick or leave) as in (3)."""
    best = np.asarray(a_opt, dtype=int)
    k = int(np.sum(rng.random(best.size) < eps))
    if k == 0:
        return best.copy()
    w = uncertainty_weights(p, threshold)
    chosen = rng.choice(best.size, size=k, replace=False, p=w / w.sum())
    out = best.copy()
    out[chosen] = rng.integers(0, 2, k)
    return out


def scene_seed(seed: int, k: int) -> int:
    """Seed of configuration ``k`` of a run with ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(k), 0x5CE]).generate_state(1)[0])


@dataclass(frozen=True, slots=True)
class Perception:
    """What the learner sees in one image: the markers and ``p_i`` for each."""

    markers: tuple[MarkerDetection, ...]
    p: np.ndarray


class Learner:
    """The robot's mind in Algorithm 1: sees images and pain, never the ground truth.

    Parameters
    ----------
    detector : HotDetector
        The hot-object detector (its weights are the paper's ``w``).
    params : LoopParams
    seed : int
        Seed of the epsilon-greedy draws and of the augmentation.
    """

    def __init__(self, detector: HotDetector, params: LoopParams, seed: int,
                 augment: AugmentParams | None = None) -> None:
        self.detector = detector
        self.params = params
        self.augment = augment or AugmentParams()
        self.q = QTable()
        self.n = 0
        self.dataset: list[TrainingImage] = []
        #: The augmentations of the latest training, one per image of ``dataset[-k:]``.
        self.last_augmentations: list[Augmentation] = []
        ss = np.random.SeedSequence([int(seed), 0xA16])
        policy_ss, aug_ss = ss.spawn(2)
        self._policy_rng = np.random.default_rng(policy_ss)
        self._aug_rng = np.random.default_rng(aug_ss)

    def perceive(self, image: np.ndarray) -> Perception:
        """Lines 8–9: the objects and their ``p_i`` (0 without a matching detection)."""
        markers = tuple(detect_markers(image))
        p = np.zeros(len(markers))
        if markers and self.detector.trained:
            dets = self.detector.detect([image])[0]
            for i, m in enumerate(markers):
                big = enlarge(m.box, BOX_SCALE)
                ious = [(box_iou(big, d.box), d.confidence) for d in dets]
                ok = [c for iou, c in ious if iou >= self.params.match_iou]
                p[i] = max(ok) if ok else 0.0
        return Perception(markers, p)

    def decide(self, perception: Perception) -> tuple[np.ndarray, np.ndarray, float]:
        """Lines 10–13: optimal actions, applied actions and the epsilon used."""
        a_opt = optimal_actions(perception.p, self.q)
        eps = epsilon(self.n, self.params.gamma)
        if self.params.exploration == "uncertainty":
            a = directed_epsilon_greedy(a_opt, perception.p, eps, decision_threshold(self.q),
                                        self._policy_rng)
        else:
            a = epsilon_greedy(a_opt, eps, self._policy_rng)
        return a_opt, a, eps

    def feel(self, pain: bool) -> None:
        """Lines 17–23: a pick's pain label fills the Q table."""
        if pain:
            self.q = QTable(self.params.r_hot, self.q.pick_cold)
        else:
            self.q = QTable(self.q.pick_hot, self.params.r_cold)

    def learn(self, image: np.ndarray, perception: Perception,
              labels: dict[int, bool],
              latencies: dict[int, float] | None = None) -> FitReport | None:
        """Lines 27–33: augment, grow the data set and train if any pick hurt.

        ``latencies``: per painful pick, when the reflex fired after the contact began, as a
        fraction of the grasp's duration (what the gripper felt besides "it hurt"); kept with
        the hot labels (:attr:`~.classifier.TrainingImage.hot_latency`).
        """
        hot = [perception.markers[i].box for i, pain in labels.items() if pain]
        hot_lat = [float((latencies or {}).get(i, 1.0)) for i, pain in labels.items() if pain]
        if not hot and not (self.params.keep == "picked" and labels):
            return None
        if self.params.negatives == "picked":
            cold = [perception.markers[i].box for i, pain in labels.items() if not pain]
        elif self.params.negatives == "unbelieved":
            # Left alone because believed hot: no evidence either way, so no label.
            believed = optimal_actions(perception.p, self.q) == 0
            cold = [m.box for i, m in enumerate(perception.markers)
                    if not labels.get(i, False) and (i in labels or not believed[i])]
        else:
            cold = [m.box for i, m in enumerate(perception.markers) if not labels.get(i, False)]
        boxes = hot + cold
        order = self._aug_rng.permutation(self.params.images_per_scene)
        self.last_augmentations = []
        for k in range(self.params.images_per_scene):
            aug = draw_augmentation(self._aug_rng, self.augment)
            self.last_augmentations.append(aug)
            img, mapped = apply_augmentation(image, boxes, aug)
            h, w = img.shape[:2]
            # A label whose object left the picture is dropped, as a cropping pipeline does.
            inside = [b.x0 >= -0.5 and b.y0 >= -0.5 and b.x1 <= w - 0.5 and b.y1 <= h - 0.5
                      for b in mapped]
            split = "train" if order[k] < self.params.train_images else "val"
            self.dataset.append(TrainingImage(
                img, tuple(b for b, ok in zip(mapped[:len(hot)], inside, strict=False) if ok),
                tuple(b for b, ok in zip(mapped[len(hot):], inside[len(hot):], strict=True)
                      if ok), split,
                tuple(t for t, ok in zip(hot_lat, inside, strict=False) if ok)))
        if not hot:  # kept for its painless picks; training waits for pain (l. 27)
            return None
        report = self.detector.fit(self.dataset, seed=self.n)
        self.n += 1
        return report


class Robot:
    """Executes picks in a scene: the grasp holds whatever block its point lands on.

    The robot reads the scene's ground truth the way the physical gripper "reads" the world: to
    know which object it holds and how hot that object is. It returns only the pain label
    and, for a grasp that hurt, when the reflex fired (:meth:`latencies`).
    """

    def __init__(self, pain: PainSensor) -> None:
        self.pain = pain

    def pick_all(self, scene: Scene, markers: Sequence[MarkerDetection]) -> list[bool]:
        """Pain labels of picking each marker's object (a grasp on nothing holds air: no pain)."""
        objs = [scene.object_at(m.grasp_x, m.grasp_y) for m in markers]
        temps = [o.temp_c if o is not None else scene.spec.ambient_c for o in objs]
        return self.pain.pain(temps)

    def latencies(self, scene: Scene, markers: Sequence[MarkerDetection]) -> list[float | None]:
        """When each grasp's reflex fired after the contact began, as a fraction of the
        grasp's duration (``None`` without pain): the same memoised simulations as
        :meth:`pick_all`, what the gripper feels of a painful grasp besides its label."""
        objs = [scene.object_at(m.grasp_x, m.grasp_y) for m in markers]
        temps = [o.temp_c if o is not None else scene.spec.ambient_c for o in objs]
        start = self.pain.board.scenario.contact_s
        return [None if r.fired_s is None else (r.fired_s - start) / self.pain.grasp_s
                for r in self.pain.picks(temps)]

    def would_hurt(self, scene: Scene, markers: Sequence[MarkerDetection]) -> list[bool]:
        """The ground truth for evaluation: whether a grasp of each marker's object would hurt.

        The same simulation as :meth:`pick_all` (memoised), never shown to the learner.
        """
        return self.pick_all(scene, markers)


@dataclass(frozen=True, slots=True)
class ConfigRecord:
    """One stove configuration of a run (Fig. 7's time series)."""

    index: int
    scene_seed: int
    epsilon: float
    trained: bool
    iteration: int  # n after this configuration
    R: float
    r_pred_opt: float
    r_pred_applied: float
    error_opt: float
    error_applied: float
    n_objects: int
    picked: int
    hot_picked: int
    tp_confidence: float | None
    fp_confidence: float | None
    fit: FitReport | None


@dataclass(frozen=True, slots=True, eq=False)
class LearningRun:
    """A whole run: the records, weight snapshots after each training, summary figures."""

    seed: int
    params: LoopParams
    records: tuple[ConfigRecord, ...]
    snapshots: tuple[tuple[int, Any], ...] = field(default=())  # (iteration n, state)
    pain_runs: int = 0
    #: The first training's configuration: its index, the images (with labels and split) and
    #: the Table I augmentation of each (Fig. 8).
    example: tuple[int, tuple[TrainingImage, ...], tuple[Augmentation, ...]] | None = None

    @property
    def latter_half_perfect(self) -> int:
        """Configurations in the second half (16–30 of 30) assessed perfectly (error_opt = 0)."""
        half = len(self.records) // 2
        return sum(1 for r in self.records[half:] if r.error_opt == 0.0)

    @property
    def hot_picks_total(self) -> int:
        return sum(r.hot_picked for r in self.records)

    def to_json(self) -> dict[str, Any]:
        """The ``reflexsim learn --json`` document."""
        return {"configs": [{"epsilon": r.epsilon, "trained": r.trained,
                             "error_opt": r.error_opt, "error_applied": r.error_applied,
                             "R": r.R, "hot_picked": r.hot_picked} for r in self.records],
                "latter_half_perfect": self.latter_half_perfect,
                "hot_picks_total": self.hot_picks_total}


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def run_learning(seed: int, params: LoopParams | None = None, *,
                 detector: HotDetector | None = None, pain: PainSensor | None = None,
                 scene_spec: SceneSpec | None = None,
                 on_config: Callable[[ConfigRecord], None] | None = None) -> LearningRun:
    """Run Algorithm 1 over ``params.configs`` random stove configurations.

    Parameters
    ----------
    seed : int
        Seed of everything random: scenes, epsilon-greedy draws, augmentation, training.
    params : LoopParams, optional
    detector : HotDetector, optional
        Defaults to a fresh :class:`~.classifier.ThinDetector` seeded from ``seed``.
    pain : PainSensor, optional
        Defaults to one on the default board.
    scene_spec : SceneSpec, optional
        Scene generator settings.
    on_config : callable, optional
        Called with each :class:`ConfigRecord` as it completes (progress bars).
    """
    params = params or LoopParams()
    detector = detector if detector is not None else ThinDetector(seed=int(seed))
    pain = pain or PainSensor()
    learner = Learner(detector, params, seed)
    robot = Robot(pain)
    records: list[ConfigRecord] = []
    snapshots: list[tuple[int, Any]] = []
    example = None
    for k in range(params.configs):
        s_seed = scene_seed(seed, k)
        scene = generate_scene(s_seed, scene_spec)
        seen = learner.perceive(scene.image)
        q_decision = learner.q
        a_opt, a, eps = learner.decide(seen)
        picked = [i for i in range(len(a)) if a[i] == 1]
        outcomes = robot.pick_all(scene, [seen.markers[i] for i in picked])
        labels = dict(zip(picked, outcomes, strict=True))
        felt = robot.latencies(scene, [seen.markers[i] for i in picked])
        lat = {i: t for i, t in zip(picked, felt, strict=True) if t is not None}
        for i in picked:
            learner.feel(labels[i])
        report = learner.learn(scene.image, seen, labels, lat)
        if report is not None:
            snapshots.append((learner.n, detector.state()))
            if example is None:
                k_img = len(learner.last_augmentations)
                example = (k, tuple(learner.dataset[-k_img:]),
                           tuple(learner.last_augmentations))
        # Evaluation only (never shown to the learner): would each detected object hurt?
        hot = np.array(robot.would_hurt(scene, seen.markers), dtype=bool)
        best = float(np.sum(np.where(hot, 0.0, params.r_cold)))
        r_opt = predicted_reward(a_opt, seen.p, q_decision)
        r_app = predicted_reward(a, seen.p, q_decision)
        det = seen.p > 0.0
        rec = ConfigRecord(
            index=k, scene_seed=s_seed, epsilon=eps, trained=report is not None,
            iteration=learner.n, R=best, r_pred_opt=r_opt, r_pred_applied=r_app,
            error_opt=abs(best - r_opt), error_applied=abs(best - r_app),
            n_objects=len(seen.markers), picked=len(picked), hot_picked=int(sum(outcomes)),
            tp_confidence=_mean([float(x) for x in seen.p[det & hot]]),
            fp_confidence=_mean([float(x) for x in seen.p[det & ~hot]]),
            fit=report)
        records.append(rec)
        if on_config is not None:
            on_config(rec)
    return LearningRun(int(seed), params, tuple(records), tuple(snapshots), pain.runs, example)
