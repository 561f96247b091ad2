"""The hot-object detector: a protocol a YOLO model could implement, and a thin numpy one.

:class:`HotDetector` is what Algorithm 1 needs from the paper's YOLOv5: ``detect`` returns, per
image, boxes of objects it believes hot with a confidence; ``fit`` trains on the expanding data
set starting from the current weights and keeps the epoch with the best validation loss;
``state``/``load_state`` snapshot and restore the weights.

:class:`ThinDetector` implements it with numpy: candidates are the green markers
(:mod:`.detect`), each described by the colour contrast with the picture of what it stands on
(the frame just outside its 1.4× box, by default) or of its 1.4× box and a scale pyramid of
annuli around it (:mod:`.features`); logistic regression (or a small MLP,
``hidden > 0``) gives P(hot). A trained detector is saved to and loaded from ``.npz``
(:meth:`ThinDetector.save`, :meth:`ThinDetector.load`). The loss can weigh hot labels
``pos_weight`` times (YOLOv5's ``cls_pw``/``obj_pw``), for label sets where unpicked hot
objects are negatives of their image and the hot labels are outnumbered by look-alikes.
Like YOLO it reports only detections at or above a confidence threshold, and nothing at all
before its first training, so the learning loop's ``p = 0`` rule applies unchanged.

Settings for a block pasted across a plate's rim (the heatmap's weak band, see
:func:`~.evaluate.rim_profile`) and for the learned boundary (:mod:`.features` describes the
regions): ``near_median``, ``near_quantiles``, ``context_jitter``, ``rings``,
``interactions``, ``hidden``, ``weight_decay``, ``pos_weight``, ``box`` and ``frame`` change
what the model sees or how it is fitted; ``latency_levels`` (with ``latency_model``) lets
each painful grasp say *how soon* it hurt, as the reflex's time after the contact began
(:attr:`TrainingImage.hot_latency`, a fraction of the grasp): every grasp also labels the
grasps of j/J of its duration (hurt iff the reflex had fired by then), one cumulative-logit
model with shared weights; with ``latency_model = "dose"`` the levels' biases are linear in
the inverse of the level's duration (a grasp hurts once contact time times excess heat
reaches a dose), two parameters in all, so the many hot grasps far above the boundary help
place the full grasp's threshold. The measured effect of every setting on seeds 0-9 (and
why the defaults are what they are) is in ``benchmarks/bench_learn.py``.
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..errors import UnreadableFileError
from ..files import read_regular_file
from ..validation import ParameterError, check_fields, choice, flag, param
from .detect import Box, detect_markers, enlarge
from .features import BOX_SCALE, PYRAMID_STEPS, candidate_features, feature_names

__all__ = ["HotDetection", "TrainingImage", "FitReport", "HotDetector", "ThinParams",
           "ThinDetector", "CONF_THRESHOLD", "MODEL_FORMAT", "MODEL_MAX_BYTES",
           "INTERACTION_COLUMNS", "LEGACY_PARAMS"]

#: Detections below this confidence are not reported (YOLOv5 ``detect.py`` default conf-thres).
CONF_THRESHOLD = 0.25
#: Version tag of :meth:`ThinDetector.save` files.
MODEL_FORMAT = "reflexsim-thin-1"
#: Largest model file :meth:`ThinDetector.load` reads (bytes): a saved detector is a few kB.
MODEL_MAX_BYTES = 16 << 20
#: Least feature standard deviation used to standardise (a feature constant over the first
#: training's data keeps its raw scale).
SD_FLOOR = 1e-3
#: Settings a model file written before they existed was made with (read when missing).
LEGACY_PARAMS: dict[str, Any] = {"box": True, "frame": False, "restandardise": False,
                                 "latency_levels": 0, "latency_model": "free", "rings": 4,
                                 "weight_decay": 1e-3}
#: Features whose pairwise products ``interactions`` adds: the first nine, the 1.4× box's and
#: the two nearest annuli' (what the object stands in), 45 products with the squares.
INTERACTION_COLUMNS = 9


@dataclass(frozen=True, slots=True)
class HotDetection:
    """A box (px, the 1.4× enlarged marker box) believed to hold a hot object, with P(hot)."""

    box: Box
    confidence: float


@dataclass(frozen=True, slots=True, eq=False)
class TrainingImage:
    """One (augmented) training or validation image with its labels.

    ``hot`` are the boxes of objects that hurt (the paper's l_hot); ``cold`` are boxes known not
    to be hot (objects picked without pain). Boxes are marker boxes in this image's pixels.
    """

    image: np.ndarray
    hot: tuple[Box, ...]
    cold: tuple[Box, ...]
    split: str  # "train" or "val"
    #: Per hot box (same order; may be empty: not known): when its grasp's reflex fired
    #: after the contact began, as a fraction of the grasp's duration.
    hot_latency: tuple[float, ...] = ()


@dataclass(frozen=True, slots=True)
class FitReport:
    """Result of one training: the best losses (mean binary cross-entropy) and epochs run."""

    train_loss: float
    val_loss: float
    best_epoch: int
    epochs: int
    n_train: int
    n_val: int


@runtime_checkable
class HotDetector(Protocol):
    """What the learning loop needs from a hot-object detector."""

    @property
    def trained(self) -> bool:
        """Whether the detector has been trained at least once."""

    def detect(self, images: Sequence[np.ndarray]) -> list[list[HotDetection]]:
        """Detections (confidence ≥ a threshold) in each (H, W, 3) uint8 image of a batch."""

    def fit(self, dataset: Sequence[TrainingImage], *, seed: int) -> FitReport:
        """Train on ``dataset`` from the current weights; keep the best validation weights."""

    def state(self) -> Any:
        """A snapshot of the weights (for :meth:`load_state`)."""

    def load_state(self, state: Any) -> None:
        """Restore a snapshot from :meth:`state`."""


@dataclass(frozen=True, slots=True)
class ThinParams:
    """Training settings of the thin detector (the paper's batch size and epochs by default)."""

    hidden: int = param(0, "units", 0, 256, integer=True,
                        doc="hidden tanh units; 0 (default): logistic regression, which "
                            "generalises best from the loop's few labelled scenes")
    epochs: int = param(100, "epochs", 1, 10000, integer=True, doc="epochs per training (paper)")
    batch_images: int = param(10, "images", 1, 1000, integer=True,
                              doc="images per mini-batch (paper: batch size 10)")
    learning_rate: float = param(0.1, "1", 0.0, 1.0, lo_open=True,
                                 doc="Adam step size: 0.1 lets the first training (10 images, "
                                     "one batch per epoch, 100 steps) reach confident weights")
    weight_decay: float = param(0.0, "1", 0.0, 1.0,
                                doc="L2 penalty on the weights (0 by default: with the frame's "
                                    "few features a sharp step between the labels serves the "
                                    "loop's two thresholds, 0.25 and 1/3, best; 1e-3 before)")
    init_scale: float = param(0.1, "1", 0.0, 10.0, doc="standard deviation of the initial weights")
    pos_weight: float = param(1.0, "1", 0.0, 100.0, lo_open=True,
                              doc="weight of a hot label in the loss (as YOLOv5's cls_pw and "
                                  "obj_pw); 1 with the loop's default labels (picked objects "
                                  "only), which are not outnumbered by look-alikes")
    conf_threshold: float = param(CONF_THRESHOLD, "1", 0.0, 1.0,
                                  doc="least reported confidence (YOLOv5 default 0.25)")
    near_median: bool = flag(False, doc="describe the nearest annulus by its median colour "
                                        "(what the object stands on) instead of its mean")
    context_jitter: float = param(0.0, "marker sides", 0.0, 2.0,
                                  doc="training only: each labelled candidate's regions are "
                                      "taken around its grasp point moved by up to this many "
                                      "marker sides in x and y (uniform), so training crops "
                                      "also straddle their context")
    rings: int = param(0, "annuli", 0, PYRAMID_STEPS, integer=True,
                       doc="annuli of the scale pyramid the model uses, nearest first (none "
                           "by default: the frame says what the object stands on; 4, all of "
                           "them, was the default before the frame)")
    near_quantiles: bool = flag(False, doc="add the quartiles of the nearest annulus' colour "
                                           "to its mean (:mod:`.features`)")
    interactions: bool = flag(False, doc="logistic regression (or the MLP) also over the "
                                         "pairwise products of the standardised features of "
                                         "the box and the two nearest annuli, so that 'on a "
                                         "plate' and 'red' need not add linearly")

    box: bool = flag(False, doc="use the 1.4× box's colour (the paper's context box, mostly "
                                "the block itself, so its colour varies little and its "
                                "standardised weight amplifies noise and glare); off by "
                                "default, on before the frame")
    frame: bool = flag(True, doc="use the median colour of the frame just outside the 1.4× "
                                 "box (:mod:`.features`): the surface the object stands on, "
                                 "at the object's own scale (the default)")
    restandardise: bool = flag(True, doc="standardise the features with every training's "
                                         "data (the weights mapped so that the model's "
                                         "function is unchanged), not only the first's (on "
                                         "by default: a first training of one labelled "
                                         "object would fix scales of camera noise)")
    latency_levels: int = param(4, "levels", 0, 32, integer=True,
                                doc="0 (off): one label per grasp (hurt or not). J > 1 (4 by "
                                    "default): each "
                                    "grasp also labels the J - 1 shorter grasps of j/J of its "
                                    "duration (hurt iff the reflex fired by then), with one "
                                    "bias per level and shared weights (a cumulative-logit "
                                    "model); P(hot) is the full duration's")
    latency_model: str = choice("dose", ("free", "dose"),
                                doc="the levels' biases: one free bias each, or 'dose': "
                                    "linear in the inverse of the level's duration (a "
                                    "grasp hurts once contact time times the excess "
                                    "heat reaches a dose, so the hotness a grasp of "
                                    "fraction f needs grows as 1/f), two parameters in all")

    def __post_init__(self) -> None:
        check_fields(self)
        if self.rings == 0 and not self.box and not self.frame:
            raise ParameterError("rings", self.rings, "leaves no feature: keep the box "
                                 "(box = true) or add the frame (frame = true)")
        if self.interactions and self.restandardise:
            raise ParameterError("restandardise", self.restandardise, "cannot be combined "
                                 "with interactions (their products do not map linearly)")
        if self.interactions and 3 * (1 + self.rings) < INTERACTION_COLUMNS:
            raise ParameterError("rings", self.rings, "must be at least 2 annuli with "
                                 "interactions (their products are of the box and two annuli)")


def _sigmoid(z):
    return 0.5 * (1.0 + np.tanh(0.5 * z))  # overflow-free logistic


@dataclass(slots=True)
class _Weights:
    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray

    def copy(self) -> _Weights:
        return _Weights(self.w1.copy(), self.b1.copy(), self.w2.copy(), self.b2.copy())

    def arrays(self) -> list[np.ndarray]:
        return [self.w1, self.b1, self.w2, self.b2]


@dataclass(slots=True)
class _Cached:
    image: TrainingImage  # kept so the id() key cannot be reused while cached
    x: np.ndarray
    y: np.ndarray


@dataclass(slots=True)
class ThinDetector:
    """Numpy MLP over green-marker candidates (see the module docstring)."""

    params: ThinParams = field(default_factory=ThinParams)
    seed: int = 0
    _w: _Weights = field(init=False, repr=False)
    _cols: np.ndarray = field(init=False, repr=False)
    _trained: bool = False
    _cache: dict[int, _Cached] = field(default_factory=dict)
    _mu: np.ndarray = field(init=False, repr=False)
    _sd: np.ndarray = field(init=False, repr=False)
    _n_featured: int = 0  # training images featured so far (seeds their context jitter)

    def __post_init__(self) -> None:
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, 0x7A1]))
        h, s = self.params.hidden, self.params.init_scale
        names = self._feature_names()
        dropped = {f"ring{k + 1}" for k in range(self.params.rings, PYRAMID_STEPS)}
        if not self.params.box:
            dropped.add("box")
        self._cols = np.array([i for i, n in enumerate(names)
                               if n.split("_")[0] not in dropped], dtype=np.intp)
        n_raw = self._cols.size
        self._mu, self._sd = np.zeros(n_raw), np.ones(n_raw)
        n_in = n_raw + (len(_PAIRS[0]) if self.params.interactions else 0) \
            + self._n_level_cols()
        if h == 0:  # logistic regression: a linear "hidden layer" of one unit, fixed identity out
            self._w = _Weights(rng.normal(0.0, s, (n_in, 1)), np.zeros(1),
                               np.ones(1), np.zeros(1))
        else:
            self._w = _Weights(rng.normal(0.0, s, (n_in, h)), np.zeros(h),
                               rng.normal(0.0, s, h), np.zeros(1))

    # -- protocol ------------------------------------------------------------------------

    @property
    def trained(self) -> bool:
        return self._trained

    def state(self) -> tuple[bool, list[np.ndarray]]:
        return self._trained, [a.copy() for a in (*self._w.arrays(), self._mu, self._sd)]

    def load_state(self, state: tuple[bool, list[np.ndarray]]) -> None:
        trained, arrays = state
        arrays = [np.array(a, dtype=float) for a in arrays]
        expected = [a.shape for a in (*self._w.arrays(), self._mu, self._sd)]
        if [a.shape for a in arrays] != expected:
            raise ValueError(f"weight shapes {[a.shape for a in arrays]}, expected {expected}")
        if not all(np.isfinite(a).all() for a in arrays) or not (arrays[5] > 0).all():
            raise ValueError("non-finite weights or a non-positive feature scale")
        self._trained = bool(trained)
        self._w = _Weights(*arrays[:4])
        self._mu, self._sd = arrays[4], arrays[5]

    def detect(self, images: Sequence[np.ndarray]) -> list[list[HotDetection]]:
        if not self._trained:
            return [[] for _ in images]
        out = []
        for img in images:
            boxes = [m.box for m in detect_markers(img)]
            p = self.probabilities(img, boxes)
            thr = self.params.conf_threshold
            out.append([HotDetection(enlarge(b, BOX_SCALE), float(q))
                        for b, q in zip(boxes, p, strict=True) if q >= thr])
        return out

    def fit(self, dataset: Sequence[TrainingImage], *, seed: int) -> FitReport:
        train = [self._features(t) for t in dataset if t.split == "train"]
        val = [self._features(t) for t in dataset if t.split == "val"]
        live = {id(t) for t in dataset}
        self._cache = {k: v for k, v in self._cache.items() if k in live}
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, int(seed), 0xF17]))
        if train and (not self._trained or self.params.restandardise):
            # Feature scales from the first training's data (then fixed, so later trainings
            # continue from weights that mean the same thing); with ``restandardise`` from
            # every training's, the weights mapped so that the model's function is unchanged.
            xt = np.concatenate([c.x for c in train])[:, :self._cols.size]
            if xt.shape[0] > 1:
                mu, sd = xt.mean(axis=0), np.maximum(xt.std(axis=0), SD_FLOOR)
                if self._trained:
                    self._rescale(mu, sd)
                self._mu, self._sd = mu, sd
        n_x = self._cols.size + self._n_level_cols()
        xv = np.concatenate([c.x for c in val]) if val else np.zeros((0, n_x))
        yv = np.concatenate([c.y for c in val]) if val else np.zeros(0)
        p = self.params
        w = self._w.copy()
        m = [np.zeros_like(a) for a in w.arrays()]
        v = [np.zeros_like(a) for a in w.arrays()]
        step = 0
        best = (np.inf, np.inf, 0, w.copy())
        order = np.arange(len(train))
        for epoch in range(1, p.epochs + 1):
            rng.shuffle(order)
            losses, counts = [], []
            for start in range(0, len(order), p.batch_images):
                chunk = [train[i] for i in order[start:start + p.batch_images]]
                x = np.concatenate([c.x for c in chunk])
                y = np.concatenate([c.y for c in chunk])
                if y.size == 0:
                    continue
                loss, grads = self._loss_grad(w, x, y)
                losses.append(loss * y.size)
                counts.append(y.size)
                step += 1
                for k, (a, g) in enumerate(zip(w.arrays(), grads, strict=True)):
                    if self.params.hidden == 0 and k >= 2:
                        continue  # logistic regression: the output map stays the identity
                    m[k] = 0.9 * m[k] + 0.1 * g
                    v[k] = 0.999 * v[k] + 0.001 * g * g
                    mh = m[k] / (1.0 - 0.9 ** step)
                    vh = v[k] / (1.0 - 0.999 ** step)
                    a -= p.learning_rate * mh / (np.sqrt(vh) + 1e-8)
            train_loss = float(np.sum(losses) / max(np.sum(counts), 1))
            val_loss = self._loss_grad(w, xv, yv, grad=False)[0] if yv.size else train_loss
            if val_loss < best[1]:
                best = (train_loss, val_loss, epoch, w.copy())
            best = (min(best[0], train_loss), *best[1:])
        self._w = best[3]
        self._trained = True
        n_train = int(sum(c.y.size for c in train))
        return FitReport(float(best[0]), float(best[1]), int(best[2]), p.epochs, n_train,
                         int(yv.size))

    # -- files -----------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write the weights, settings and feature names to ``path`` (``.npz``)."""
        path = Path(path)
        meta = {"format": MODEL_FORMAT, "params": asdict(self.params), "seed": self.seed,
                "trained": self._trained, "features": self._feature_names()}
        with path.open("wb") as fh:
            arrays: dict[str, Any] = {f"w{k}": a for k, a in enumerate(self.state()[1])}
            np.savez(fh, meta=np.array(json.dumps(meta)), **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> ThinDetector:
        """A detector from a file written by :meth:`save`.

        Raises
        ------
        ParameterError
            The file is missing, not a model, or made for other features.
        """
        path = Path(path)
        try:
            data = read_regular_file(path, MODEL_MAX_BYTES, "a model file")
        except UnreadableFileError as exc:
            raise ParameterError("model", str(path), exc.reason) from None
        try:
            with np.load(io.BytesIO(data), allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                arrays = [np.array(z[f"w{k}"], dtype=float) for k in range(6)]
        except (OSError, ValueError, EOFError, zipfile.BadZipFile):
            # (numpy's own message for a file that is no archive suggests unpickling it:
            # never; say what the file is not instead)
            raise ParameterError("model", str(path), "not a reflexsim model (not an .npz "
                                 "archive of arrays)") from None
        except KeyError as exc:
            raise ParameterError("model", str(path), f"not a reflexsim model ({exc})") from None
        if not isinstance(meta, dict) or meta.get("format") != MODEL_FORMAT:
            raise ParameterError("model", str(path), "made for other features; retrain it "
                                 "with `reflexsim learn --save`")
        try:
            params = ThinParams(**{**LEGACY_PARAMS, **meta["params"]})
        except ParameterError as exc:
            raise ParameterError("model", str(path), f"holds bad settings ({exc})") from None
        except (KeyError, TypeError, ValueError) as exc:
            raise ParameterError("model", str(path), f"a damaged reflexsim model ({exc!r})"
                                 ) from None
        if meta.get("features") != feature_names(params.near_median, params.near_quantiles,
                                                 params.frame):
            raise ParameterError("model", str(path), "made for other features; retrain it "
                                 "with `reflexsim learn --save`")
        try:
            det = cls(params, seed=int(meta["seed"]))
            det.load_state((bool(meta["trained"]), arrays))
        except (KeyError, TypeError, ValueError) as exc:
            raise ParameterError("model", str(path), f"a damaged reflexsim model ({exc!r})"
                                 ) from None
        return det

    # -- the model -----------------------------------------------------------------------

    def probabilities(self, image: np.ndarray, boxes: Sequence[Box]) -> np.ndarray:
        """P(hot) (M,) of the candidates at the marker ``boxes`` of one image."""
        if not boxes:
            return np.zeros(0)
        x = candidate_features(image, boxes, near_median=self.params.near_median,
                               near_quantiles=self.params.near_quantiles,
                               frame=self.params.frame)[:, self._cols]
        return self.predict_features(x)

    def predict_features(self, x: np.ndarray) -> np.ndarray:
        """P(hot) of feature rows ``x`` (M, one column per :meth:`_feature_names`)."""
        return _sigmoid(self._logits(self._w, x)[0])

    def _feature_names(self) -> list[str]:
        """Names of the features the model was made for (all, whichever it uses)."""
        return feature_names(self.params.near_median, self.params.near_quantiles,
                             self.params.frame)

    def _inputs(self, x: np.ndarray) -> np.ndarray:
        """Standardised features, with their :data:`INTERACTION_COLUMNS` products if asked,
        then the level indicators of ``latency_levels`` (zero, the full grasp, if ``x`` has
        only the features)."""
        n_raw = self._cols.size
        z = (x[:, :n_raw] - self._mu) / self._sd
        if self.params.interactions:
            i, j = _PAIRS
            z = np.concatenate([z, z[:, i] * z[:, j]], axis=1)
        n_lev = self._n_level_cols()
        if n_lev:
            lev = x[:, n_raw:] if x.shape[1] > n_raw else np.zeros((x.shape[0], n_lev))
            z = np.concatenate([z, lev], axis=1)
        return z

    def _logits(self, w: _Weights, x: np.ndarray):
        a = self._inputs(x) @ w.w1 + w.b1
        hdn = a if self.params.hidden == 0 else np.tanh(a)
        return hdn @ w.w2 + w.b2[0], hdn

    def _loss_grad(self, w: _Weights, x, y, grad: bool = True):
        z, hdn = self._logits(w, x)
        x = self._inputs(x)
        # Binary cross-entropy from logits: log(1 + e^z) - y z, stably.
        wt = 1.0 + (self.params.pos_weight - 1.0) * y
        loss = float(np.mean(wt * (np.logaddexp(0.0, z) - y * z)))
        decay = self.params.weight_decay  # the L2 term is in the gradient, not the reported loss
        if not grad:
            return loss, None
        n = y.size
        dz = wt * (_sigmoid(z) - y) / n
        gw2 = hdn.T @ dz + decay * w.w2
        gb2 = np.array([dz.sum()])
        da = np.outer(dz, w.w2)
        if self.params.hidden != 0:
            da *= 1.0 - hdn ** 2
        gw1 = x.T @ da + decay * w.w1
        n_lev = self._n_level_cols()
        if n_lev:  # the level biases are biases: not decayed
            gw1[-n_lev:] -= decay * w.w1[-n_lev:]
        gb1 = da.sum(axis=0)
        return loss, [gw1, gb1, gw2, gb2]

    def _features(self, t: TrainingImage) -> _Cached:
        hit = self._cache.get(id(t))
        if hit is not None and hit.image is t:
            return hit
        boxes = list(t.hot) + list(t.cold)
        if self.params.context_jitter > 0.0 and t.split == "train" and boxes:
            boxes = self._jitter(boxes)
        x = candidate_features(t.image, boxes, near_median=self.params.near_median,
                               near_quantiles=self.params.near_quantiles,
                               frame=self.params.frame)[
            :, self._cols] if boxes else np.zeros((0, self._cols.size))
        y = np.concatenate([np.ones(len(t.hot)), np.zeros(len(t.cold))])
        if self.params.latency_levels > 1:
            x, y = self._levels(t, x, y)
        c = _Cached(t, x, y)
        self._cache[id(t)] = c
        return c

    def _rescale(self, mu: np.ndarray, sd: np.ndarray) -> None:
        """Map the first layer onto the standardisation ``(mu, sd)`` keeping the function:
        ``z' w' + b' = z w + b`` for every input (the level columns are not standardised)."""
        n = self._cols.size
        old = (mu - self._mu) / self._sd
        self._w.b1 = self._w.b1 + old @ self._w.w1[:n]
        self._w.w1 = self._w.w1.copy()
        self._w.w1[:n] *= (sd / self._sd)[:, None]

    def _n_level_cols(self) -> int:
        """Input columns of the latency levels: J - 1 indicators ("free"), one ("dose")."""
        j = self.params.latency_levels
        if j <= 1:
            return 0
        return 1 if self.params.latency_model == "dose" else j - 1

    def _levels(self, t: TrainingImage, x: np.ndarray, y: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """Rows of ``x`` (M, F) repeated per level j = 1..J of ``latency_levels`` with J - 1
        indicator columns (level J, the full grasp, has none set); the label of level j is
        whether the grasp would have hurt within j/J of its duration: a hot box whose reflex
        fired at fraction ``f`` of the grasp is hot at the levels ``j/J >= f``; a cold one is
        cold at every level (a shorter grasp of a painless object is painless too). An image
        without latencies (``hot_latency`` empty while it has hot boxes) has only the full
        grasp's rows."""
        n_lev = self.params.latency_levels
        n_hot = len(t.hot)
        if len(t.hot_latency) != n_hot:  # when the reflex fired is not known: the full grasp
            return np.concatenate([x, np.zeros((x.shape[0], self._n_level_cols()))],
                                  axis=1), y
        lat = np.ones(y.size)
        lat[:n_hot] = np.asarray(t.hot_latency, dtype=float)
        xs, ys = [], []
        for j in range(1, n_lev + 1):
            if self.params.latency_model == "dose":
                ind = np.full((x.shape[0], 1), 1.0 - n_lev / j)
            else:
                ind = np.zeros((x.shape[0], n_lev - 1))
                if j < n_lev:
                    ind[:, j - 1] = 1.0
            xs.append(np.concatenate([x, ind], axis=1))
            ys.append(np.where(y > 0, (lat <= j / n_lev + 1e-9).astype(float), 0.0))
        return np.concatenate(xs), np.concatenate(ys)

    def _jitter(self, boxes: list[Box]) -> list[Box]:
        """``boxes`` each moved by up to ``context_jitter`` marker sides in x and y (uniform),
        from a stream seeded by the detector's seed and the count of images featured."""
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, self._n_featured,
                                                            0x717]))
        self._n_featured += 1
        j = self.params.context_jitter
        out = []
        for b in boxes:
            s = 0.5 * (b.width + b.height)
            dx, dy = rng.uniform(-j * s, j * s, 2)
            out.append(Box(b.x0 + dx, b.y0 + dy, b.x1 + dx, b.y1 + dy))
        return out


#: Column pairs (i <= j) of the :data:`INTERACTION_COLUMNS` products.
_PAIRS = np.triu_indices(INTERACTION_COLUMNS)
