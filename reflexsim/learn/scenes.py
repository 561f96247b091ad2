"""Procedural stove-top scenes (paper, Sec. V and Fig. 6) whose look follows their heat.

A scene is an RGB image (320×240 by default) of a light enamel stove top with 2–4 round
hotplates. Each plate has a thermal history: it was switched on (towards a setpoint) or off
(from the temperature it had reached) some time ago, and its surface temperature relaxes
first-order with the plate's time constant, so a plate switched on recently is still cool and
one switched off recently is still hot. Plates span ambient to hot (25–95 °C on defaults).
Two cues are in the picture:

- the **power light** beside each plate (bright red when switched on, dark when off): the
  control state, which is not the temperature;
- the **surface glow**, graded: the plate's colour moves from dark grey at ambient towards a
  dull red in proportion to its excess temperature (full at :attr:`SceneSpec.glow_full_c`),
  as a hob's residual-heat shading does.

Blocks with a square green marker on top stand at random positions, some on plates; an object
on a plate has the plate's temperature, any other the ambient. Whether an object *hurts* is
not decided here: that is the board's reflex on a grasp of limited duration (:mod:`.pain`),
so the hot set depends on the board's trip temperature and thermal lag.
:meth:`Scene.hot_mask` marks the pixels of the plates a given rule calls hot. Optional
distractors (coloured clutter) and "unseen" objects (other shapes and colours, no green
marker) are for the generalisation test of Fig. 9b.

Layout rules (so the picture is unambiguous, as on the paper's set-up):

- at least one plate is switched on and one is off;
- an object stands wholly on one plate or wholly off every plate;
- another plate's power light is always well beyond a plate's own light
  (:data:`INDICATOR_SEPARATION_PX`).

Scenes are saved as ``STEM.png`` (the image) and ``STEM.json`` (the generator settings, seed
and ground truth: every plate's temperature and every object's) with matplotlib's PNG codec.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np

from ..validation import ParameterError, check_fields, param

__all__ = [
    "SceneSpec",
    "Plate",
    "SceneObject",
    "Scene",
    "generate_scene",
    "render_block",
    "save_scene",
    "load_scene",
    "hot_mask_of",
    "object_footprint",
    "rerender",
    "plate_colour",
    "INDICATOR_GAP_PX",
    "INDICATOR_RADIUS_PX",
    "INDICATOR_SEPARATION_PX",
    "BLOCK_PER_MARKER",
]

#: Distance from a plate's rim to its indicator light's edge (px).
INDICATOR_GAP_PX = 8.0
#: Radius of an indicator light (px).
INDICATOR_RADIUS_PX = 6.0
#: Any other plate's indicator is at least ``2 r + INDICATOR_SEPARATION_PX`` from a plate's
#: centre (px): then every point of a plate is nearer its own light than any other light by a
#: margin (own light ≤ 2 r away from an object on the plate, another light ≥ r + 54 px).
INDICATOR_SEPARATION_PX = 40.0
#: Block side over marker side: the green marker covers the top face but a thin rim of it.
BLOCK_PER_MARKER = 1.25
#: Minimum free space between the edges of two plates (px).
PLATE_CLEARANCE_PX = 16.0
#: Free space kept between objects, plates' rims and indicators (px).
OBJECT_CLEARANCE_PX = 4.0

_ENAMEL = (206.0, 204.0, 198.0)
_PLATE = (38.0, 38.0, 41.0)
_PLATE_RING = (58.0, 58.0, 62.0)
#: Surface colour of a plate at full glow (a dull red, as a hob's residual-heat shading).
_GLOW = (196.0, 58.0, 34.0)
_GLOW_RING = (214.0, 84.0, 52.0)
_PLATE_RIM = (120.0, 120.0, 124.0)
_LIGHT_ON = (236.0, 32.0, 28.0)
_LIGHT_OFF = (66.0, 48.0, 48.0)
_BLOCK = (232.0, 222.0, 196.0)
_MARKER = (38.0, 168.0, 62.0)
#: Colours of unseen objects and distractors: none green (not a marker), none indicator-red.
_OTHER_COLOURS = ((52.0, 92.0, 196.0), (226.0, 196.0, 40.0), (134.0, 64.0, 160.0),
                  (150.0, 96.0, 54.0), (40.0, 150.0, 170.0))
_UNSEEN_KINDS = ("disc", "triangle", "bar")
_MAX_TRIES = 2000


@dataclass(frozen=True, slots=True)
class SceneSpec:
    """Settings of the scene generator (pixel sizes at the default 320×240)."""

    width_px: int = param(320, "px", 160, 1280, integer=True, doc="image width")
    height_px: int = param(240, "px", 120, 960, integer=True, doc="image height")
    plates_min: int = param(2, "plates", 2, 4, integer=True, doc="fewest hotplates")
    plates_max: int = param(4, "plates", 2, 4, integer=True, doc="most hotplates")
    plate_radius_min_px: float = param(30.0, "px", 10.0, 200.0, doc="smallest plate radius")
    plate_radius_max_px: float = param(38.0, "px", 10.0, 200.0, doc="largest plate radius")
    blocks_min: int = param(3, "objects", 0, 12, integer=True, doc="fewest green-marked blocks")
    blocks_max: int = param(5, "objects", 0, 12, integer=True, doc="most green-marked blocks")
    marker_min_px: float = param(14.0, "px", 6.0, 60.0, doc="smallest green marker side")
    marker_max_px: float = param(18.0, "px", 6.0, 60.0, doc="largest green marker side")
    p_on_plate: float = param(0.5, "1", 0.0, 1.0, doc="chance that an object stands on a plate")
    p_beside_plate: float = param(0.5, "1", 0.0, 1.0,
                                  doc="chance that an object off the plates stands just beside "
                                      "one (within 10 px of its rim), as things do on a stove")
    unseen: int = param(0, "objects", 0, 8, integer=True,
                        doc="unseen objects (other shapes and colours, no marker)")
    distractors_max: int = param(1, "objects", 0, 8, integer=True,
                                 doc="most distractors (clutter off the plates)")
    ambient_c: float = param(25.0, "degC", -20.0, 45.0, doc="stove-top and cold-object temperature")
    setpoint_min_c: float = param(60.0, "degC", 30.0, 300.0,
                                  doc="lowest setpoint of a plate switched on (and lowest "
                                      "temperature a plate switched off started from)")
    setpoint_max_c: float = param(95.0, "degC", 30.0, 300.0,
                                  doc="highest setpoint of a plate switched on")
    plate_tau_s: float = param(300.0, "s", 1.0, 1e5,
                               doc="thermal time constant of a plate's surface")
    history_max_s: float = param(900.0, "s", 0.0, 1e6,
                                 doc="longest time since a plate was switched (uniform draw)")
    glow_full_c: float = param(100.0, "degC", 31.0, 1000.0,
                               doc="plate temperature of full glow (the cue grows linearly "
                                   "from ambient to here)")
    noise: float = param(3.0, "DN", 0.0, 40.0, doc="camera noise standard deviation (8-bit levels)")

    def __post_init__(self) -> None:
        check_fields(self)
        for lo, hi in (("plates_min", "plates_max"), ("blocks_min", "blocks_max"),
                       ("marker_min_px", "marker_max_px"),
                       ("plate_radius_min_px", "plate_radius_max_px"),
                       ("setpoint_min_c", "setpoint_max_c")):
            if getattr(self, lo) > getattr(self, hi):
                raise ParameterError(lo, getattr(self, lo), f"must not exceed {hi} = "
                                                            f"{getattr(self, hi)!r}")
        if self.glow_full_c <= self.ambient_c:
            raise ParameterError("glow_full_c", self.glow_full_c,
                                 f"must exceed ambient_c = {self.ambient_c!r} degC")


@dataclass(frozen=True, slots=True)
class Plate:
    """A round hotplate and its power light (pixel coordinates, x right, y down).

    ``on`` is the switch (the power light), ``temp_c`` the surface temperature (°C) after
    ``since_s`` seconds in that state.
    """

    cx: float
    cy: float
    radius_px: float
    on: bool
    temp_c: float
    light_x: float
    light_y: float
    since_s: float = 0.0


@dataclass(frozen=True, slots=True)
class SceneObject:
    """An object in the scene and its ground truth.

    ``kind`` is ``"block"`` (green-marked, what the learner is trained on), an unseen kind
    (``"disc"``, ``"triangle"``, ``"bar"``) or ``"distractor"``. ``marker_px`` is 0 for objects
    without a green marker; ``plate`` is the index of the plate it stands on, or -1;
    ``temp_c`` (°C) is that plate's temperature, or the ambient.
    """

    kind: str
    cx: float
    cy: float
    size_px: float
    marker_px: float
    colour: tuple[float, float, float]
    plate: int
    temp_c: float

    @property
    def marker_box(self) -> tuple[float, float, float, float]:
        """Green marker box ``(x0, y0, x1, y1)`` in px (empty for objects without one)."""
        h = self.marker_px / 2.0
        return (self.cx - h, self.cy - h, self.cx + h, self.cy + h)


@dataclass(frozen=True, slots=True, eq=False)
class Scene:
    """A rendered scene: ``image`` (H, W, 3) uint8 and its ground truth."""

    image: np.ndarray
    plates: tuple[Plate, ...]
    objects: tuple[SceneObject, ...]
    seed: int
    spec: SceneSpec = field(default_factory=SceneSpec)

    def hot_mask(self, plate_hot) -> np.ndarray:
        """Pixels (H, W) bool of the plates ``plate_hot`` calls hot.

        ``plate_hot`` is a sequence of bool (one per plate) or a callable of a plate
        temperature (°C) returning bool, e.g. a :class:`~.pain.PainSensor`'s verdict.
        """
        if callable(plate_hot):
            plate_hot = [bool(plate_hot(p.temp_c)) for p in self.plates]
        return hot_mask_of(self.plates, self.spec.width_px, self.spec.height_px, plate_hot)

    @property
    def blocks(self) -> tuple[SceneObject, ...]:
        """The green-marked blocks."""
        return tuple(o for o in self.objects if o.kind == "block")

    def object_at(self, x: float, y: float) -> SceneObject | None:
        """The block whose marker contains the point ``(x, y)`` px (what a grasp there holds)."""
        for o in self.blocks:
            x0, y0, x1, y1 = o.marker_box
            if x0 - 1.0 <= x <= x1 + 1.0 and y0 - 1.0 <= y <= y1 + 1.0:
                return o
        return None


# ---------------------------------------------------------------------------------------------
# rendering primitives (float RGB canvas, anti-aliased by a one-pixel soft edge)


def _disc_alpha(xx, yy, cx, cy, r):
    return np.clip(r - np.hypot(xx - cx, yy - cy) + 0.5, 0.0, 1.0)


def _square_alpha(xx, yy, cx, cy, side):
    h = side / 2.0
    return (np.clip(h - np.abs(xx - cx) + 0.5, 0.0, 1.0)
            * np.clip(h - np.abs(yy - cy) + 0.5, 0.0, 1.0))


def _triangle_alpha(xx, yy, cx, cy, side):
    # Upward equilateral triangle centred on (cx, cy): intersection of three half-planes.
    h = side * math.sqrt(3.0) / 2.0
    top, base = cy - 2.0 * h / 3.0, cy + h / 3.0
    a = np.clip(base - yy + 0.5, 0.0, 1.0)
    slope = side / (2.0 * h)
    left = (xx - (cx - slope * (yy - top))) * math.cos(math.atan(slope))
    right = ((cx + slope * (yy - top)) - xx) * math.cos(math.atan(slope))
    return a * np.clip(left + 0.5, 0.0, 1.0) * np.clip(right + 0.5, 0.0, 1.0) \
        * (yy >= top - 0.5)


def _paint(canvas, alpha, colour):
    a = alpha[..., None]
    canvas *= 1.0 - a
    canvas += a * np.asarray(colour)


def plate_colour(temp_c: float, spec: SceneSpec) -> tuple[np.ndarray, np.ndarray]:
    """Surface and coil-ring colours (RGB, 0–255) of a plate at ``temp_c`` (°C).

    The glow fraction ``(T - ambient) / (glow_full_c - ambient)``, clipped to [0, 1], blends
    the cold colours into the glowing ones.
    """
    a = float(np.clip((temp_c - spec.ambient_c) / (spec.glow_full_c - spec.ambient_c), 0.0, 1.0))
    body = (1.0 - a) * np.asarray(_PLATE) + a * np.asarray(_GLOW)
    ring = (1.0 - a) * np.asarray(_PLATE_RING) + a * np.asarray(_GLOW_RING)
    return body, ring


def _draw_plate(canvas, xx, yy, p: Plate, spec: SceneSpec):
    body, ring_colour = plate_colour(p.temp_c, spec)
    _paint(canvas, _disc_alpha(xx, yy, p.cx, p.cy, p.radius_px + 2.0), _PLATE_RIM)
    _paint(canvas, _disc_alpha(xx, yy, p.cx, p.cy, p.radius_px), body)
    d = np.hypot(xx - p.cx, yy - p.cy)
    for frac in (0.35, 0.6, 0.85):  # the coil's concentric rings
        ring = np.clip(1.2 - np.abs(d - frac * p.radius_px), 0.0, 1.0)
        _paint(canvas, ring, ring_colour)
    r = INDICATOR_RADIUS_PX
    if p.on:
        glow = np.exp(-((xx - p.light_x) ** 2 + (yy - p.light_y) ** 2) / (2.0 * (1.6 * r) ** 2))
        _paint(canvas, 0.5 * glow, _LIGHT_ON)
    _paint(canvas, _disc_alpha(xx, yy, p.light_x, p.light_y, r + 1.5), _PLATE_RIM)
    _paint(canvas, _disc_alpha(xx, yy, p.light_x, p.light_y, r), _LIGHT_ON if p.on else _LIGHT_OFF)


def render_block(canvas: np.ndarray, cx: float, cy: float, marker_px: float) -> None:
    """Draw a green-marked block (shadow, body, marker) onto a float RGB ``canvas`` in place."""
    h, w = canvas.shape[:2]
    side = marker_px * BLOCK_PER_MARKER
    r = int(math.ceil(side / 2.0 + 4.0))
    x0, x1 = max(0, int(cx) - r), min(w, int(cx) + r + 1)
    y0, y1 = max(0, int(cy) - r), min(h, int(cy) + r + 1)
    if x0 >= x1 or y0 >= y1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1].astype(float)
    sub = canvas[y0:y1, x0:x1]
    shadow = _square_alpha(xx, yy, cx + 1.5, cy + 1.5, side)
    _paint(sub, 0.35 * shadow, (0.0, 0.0, 0.0))
    _paint(sub, _square_alpha(xx, yy, cx, cy, side), _BLOCK)
    _paint(sub, _square_alpha(xx, yy, cx, cy, marker_px), _MARKER)


def _draw_other(canvas, xx, yy, o: SceneObject):
    if o.kind == "disc":
        alpha = _disc_alpha(xx, yy, o.cx, o.cy, o.size_px / 2.0)
    elif o.kind == "triangle":
        alpha = _triangle_alpha(xx, yy, o.cx, o.cy, o.size_px)
    else:  # "bar" and "distractor": a flat rectangle twice as wide as high
        h = o.size_px / 4.0
        alpha = (np.clip(o.size_px / 2.0 - np.abs(xx - o.cx) + 0.5, 0.0, 1.0)
                 * np.clip(h - np.abs(yy - o.cy) + 0.5, 0.0, 1.0))
    _paint(canvas, 0.3 * np.roll(alpha, (1, 1), axis=(0, 1)), (0.0, 0.0, 0.0))
    _paint(canvas, alpha, o.colour)


def _render(spec: SceneSpec, plates, objects, rng: np.random.Generator) -> np.ndarray:
    h, w = spec.height_px, spec.width_px
    yy, xx = np.mgrid[0:h, 0:w].astype(float)
    shade = 1.0 - 0.06 * (yy / h) + 0.03 * (xx / w)  # soft light from the top left
    canvas = np.empty((h, w, 3))
    canvas[:] = np.asarray(_ENAMEL)
    canvas *= shade[..., None]
    for p in plates:
        _draw_plate(canvas, xx, yy, p, spec)
    for o in objects:
        if o.kind == "block":
            render_block(canvas, o.cx, o.cy, o.marker_px)
        else:
            _draw_other(canvas, xx, yy, o)
    if spec.noise > 0.0:
        canvas += rng.normal(0.0, spec.noise, canvas.shape)
    return np.clip(np.rint(canvas), 0, 255).astype(np.uint8)


def hot_mask_of(plates: tuple[Plate, ...], width_px: int, height_px: int,
                plate_hot) -> np.ndarray:
    """Per-pixel mask (H, W) bool: pixel centres inside a plate whose ``plate_hot`` is true."""
    yy, xx = np.mgrid[0:height_px, 0:width_px].astype(float)
    mask = np.zeros((height_px, width_px), dtype=bool)
    for p, hot in zip(plates, plate_hot, strict=True):
        if hot:
            mask |= np.hypot(xx - p.cx, yy - p.cy) <= p.radius_px
    return mask


def object_footprint(scene: Scene) -> np.ndarray:
    """Pixels (H, W) bool whose colour the scene's objects (shadows included) change: the
    scene rendered without noise, with and without its objects, compared."""
    spec = replace(scene.spec, noise=0.0)
    rng = _noise_rng(scene.seed)  # unused without noise
    bare = _render(spec, scene.plates, (), rng)
    full = _render(spec, scene.plates, scene.objects, rng)
    return np.any(bare != full, axis=2)


# ---------------------------------------------------------------------------------------------
# layout


def _layout_plates(spec: SceneSpec, rng: np.random.Generator) -> tuple[Plate, ...]:
    w, h = spec.width_px, spec.height_px
    n = int(rng.integers(spec.plates_min, spec.plates_max + 1))
    reach = INDICATOR_GAP_PX + 2.0 * INDICATOR_RADIUS_PX + 4.0
    for _ in range(_MAX_TRIES):
        placed: list[tuple[float, float, float, float, float]] = []
        for _ in range(_MAX_TRIES):
            if len(placed) == n:
                break
            r = float(rng.uniform(spec.plate_radius_min_px, spec.plate_radius_max_px))
            cx = float(rng.uniform(r + 4.0, w - r - 4.0))
            cy = float(rng.uniform(r + 4.0, h - r - 4.0))
            ang = float(rng.uniform(0.0, 2.0 * math.pi))
            dl = r + INDICATOR_GAP_PX + INDICATOR_RADIUS_PX
            lx, ly = cx + dl * math.cos(ang), cy + dl * math.sin(ang)
            if not (reach <= lx <= w - reach and reach <= ly <= h - reach):
                continue
            if all(_plates_compatible((cx, cy, r, lx, ly), q) for q in placed):
                placed.append((cx, cy, r, lx, ly))
        if len(placed) == n:
            break
    else:  # pragma: no cover - only for specs far from the defaults
        raise ParameterError("plates_max", spec.plates_max,
                             f"cannot place {n} plates in a {w}×{h} image; use fewer or smaller")
    n_on = int(rng.integers(1, n))  # at least one on and one off
    on = np.zeros(n, dtype=bool)
    on[rng.choice(n, size=n_on, replace=False)] = True
    out = []
    for i, (cx, cy, r, lx, ly) in enumerate(placed):
        t0, since = _plate_temperature(spec, bool(on[i]), rng)
        out.append(Plate(cx, cy, r, bool(on[i]), t0, lx, ly, since))
    return tuple(out)


def _plate_temperature(spec: SceneSpec, on: bool, rng) -> tuple[float, float]:
    """Surface temperature (°C) and time in the present state (s) of one plate.

    Switched on ``t`` s ago from ambient towards a setpoint, or switched off ``t`` s ago from a
    temperature it had reached; first order with ``plate_tau_s`` either way.
    """
    since = float(rng.uniform(0.0, spec.history_max_s))
    level = float(rng.uniform(spec.setpoint_min_c, spec.setpoint_max_c))
    decay = math.exp(-since / spec.plate_tau_s)
    amb = spec.ambient_c
    temp = level + (amb - level) * decay if on else amb + (level - amb) * decay
    return round(temp, 3), since


def _plates_compatible(a, b) -> bool:
    (ax, ay, ar, alx, aly), (bx, by, br, blx, bly) = a, b
    if math.hypot(ax - bx, ay - by) < ar + br + PLATE_CLEARANCE_PX:
        return False
    # The other plate's light must sit well beyond this plate's own light.
    if math.hypot(ax - blx, ay - bly) < 2.0 * ar + INDICATOR_SEPARATION_PX:
        return False
    if math.hypot(bx - alx, by - aly) < 2.0 * br + INDICATOR_SEPARATION_PX:
        return False
    return math.hypot(alx - blx, aly - bly) >= 4.0 * INDICATOR_RADIUS_PX


def _square_clear_of_disc(cx, cy, half, dx, dy, r, clearance) -> bool:
    # Distance from the disc centre to the nearest point of the axis-aligned square.
    qx = max(abs(dx - cx) - half, 0.0)
    qy = max(abs(dy - cy) - half, 0.0)
    return math.hypot(qx, qy) >= r + clearance


def _place_objects(spec: SceneSpec, plates, rng) -> list[SceneObject]:
    w, h = spec.width_px, spec.height_px
    n_blocks = int(rng.integers(spec.blocks_min, spec.blocks_max + 1))
    n_dis = int(rng.integers(0, spec.distractors_max + 1))
    kinds = ["block"] * n_blocks + [str(rng.choice(_UNSEEN_KINDS)) for _ in range(spec.unseen)] \
        + ["distractor"] * n_dis
    placed: list[SceneObject] = []
    for kind in kinds:
        for _ in range(_MAX_TRIES):
            obj = _try_object(kind, spec, plates, placed, rng, w, h)
            if obj is not None:
                placed.append(obj)
                break
        else:  # pragma: no cover - only for crowded specs
            raise ParameterError("blocks_max", spec.blocks_max, "cannot place that many objects "
                                 "without overlaps; use fewer")
    return placed


def _try_object(kind, spec, plates, placed, rng, w, h) -> SceneObject | None:
    if kind == "block":
        marker = float(rng.uniform(spec.marker_min_px, spec.marker_max_px))
        size = marker * BLOCK_PER_MARKER
        colour = _MARKER
    else:
        marker = 0.0
        size = float(rng.uniform(1.1, 1.5) * spec.marker_max_px)
        colour = _OTHER_COLOURS[int(rng.integers(len(_OTHER_COLOURS)))]
    half = size / 2.0 + 1.5  # the shadow
    on_plate = kind != "distractor" and rng.random() < spec.p_on_plate
    if on_plate:
        k = int(rng.integers(len(plates)))
        p = plates[k]
        reach = p.radius_px - half * math.sqrt(2.0) - 2.0
        rho, ang = reach * math.sqrt(rng.random()), rng.uniform(0.0, 2.0 * math.pi)
        cx, cy = p.cx + rho * math.cos(ang), p.cy + rho * math.sin(ang)
    else:
        k = -1
        if kind != "distractor" and rng.random() < spec.p_beside_plate:
            p = plates[int(rng.integers(len(plates)))]
            rho = p.radius_px + 2.0 + OBJECT_CLEARANCE_PX + half * float(rng.uniform(1.0, 1.5)) \
                + float(rng.uniform(0.0, 10.0))
            ang = rng.uniform(0.0, 2.0 * math.pi)
            cx, cy = p.cx + rho * math.cos(ang), p.cy + rho * math.sin(ang)
            if not (half + 2.0 <= cx <= w - half - 2.0 and half + 2.0 <= cy <= h - half - 2.0):
                return None
        else:
            cx = float(rng.uniform(half + 2.0, w - half - 2.0))
            cy = float(rng.uniform(half + 2.0, h - half - 2.0))
        if not all(_square_clear_of_disc(cx, cy, half, p.cx, p.cy, p.radius_px + 2.0,
                                         OBJECT_CLEARANCE_PX) for p in plates):
            return None
    for p in plates:
        if not _square_clear_of_disc(cx, cy, half, p.light_x, p.light_y,
                                     INDICATOR_RADIUS_PX + 1.5, OBJECT_CLEARANCE_PX):
            return None
    for o in placed:
        oh = o.size_px / 2.0 + 1.5
        if abs(o.cx - cx) < oh + half + OBJECT_CLEARANCE_PX \
                and abs(o.cy - cy) < oh + half + OBJECT_CLEARANCE_PX:
            return None
    temp = plates[k].temp_c if k >= 0 else spec.ambient_c
    return SceneObject(kind, float(cx), float(cy), float(size), marker, colour, k, float(temp))


def generate_scene(seed: int, spec: SceneSpec | None = None) -> Scene:
    """A random stove scene.

    Parameters
    ----------
    seed : int
        Seed of every random choice (layout, temperatures, camera noise).
    spec : SceneSpec, optional
        Generator settings (defaults: 320×240, 2–4 plates, 3–5 blocks, no unseen objects).
    """
    spec = spec or SceneSpec()
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5CE7E]))
    plates = _layout_plates(spec, rng)
    objects = tuple(_place_objects(spec, plates, rng))
    image = _render(spec, plates, objects, _noise_rng(seed))
    return Scene(image, plates, objects, int(seed), spec)


def _noise_rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), 0x501CE]))


def rerender(scene: Scene, plate_temps_c) -> Scene:
    """``scene`` with its plates at ``plate_temps_c`` (°C, one per plate), same layout and noise.

    Objects on a plate take its new temperature. For probing what a detector makes of a
    temperature everything else held fixed.
    """
    temps = [float(t) for t in plate_temps_c]
    if len(temps) != len(scene.plates):
        raise ValueError(f"expected {len(scene.plates)} plate temperatures, got {len(temps)}")
    plates = tuple(replace(p, temp_c=t) for p, t in zip(scene.plates, temps, strict=True))
    objects = tuple(replace(o, temp_c=temps[o.plate] if o.plate >= 0 else o.temp_c)
                    for o in scene.objects)
    image = _render(scene.spec, plates, objects, _noise_rng(scene.seed))
    return Scene(image, plates, objects, scene.seed, scene.spec)


# ---------------------------------------------------------------------------------------------
# PNG + JSON


def _paths(stem: str | Path) -> tuple[Path, Path]:
    stem = Path(stem)
    base = stem.with_suffix("") if stem.suffix in (".png", ".json") else stem
    return base.with_name(base.name + ".png"), base.with_name(base.name + ".json")


def save_scene(scene: Scene, stem: str | Path) -> tuple[Path, Path]:
    """Write ``STEM.png`` and ``STEM.json``; returns the two paths."""
    img_p, json_p = _paths(stem)
    mpimg.imsave(img_p, scene.image)
    meta = {"seed": scene.seed, "spec": asdict(scene.spec),
            "plates": [asdict(p) for p in scene.plates],
            "objects": [asdict(o) for o in scene.objects]}
    json_p.write_text(json.dumps(meta, indent=1, allow_nan=False), encoding="utf-8")
    return img_p, json_p


def _read_png_u8(path: Path) -> np.ndarray:
    arr = mpimg.imread(path)
    if arr.dtype != np.uint8:  # matplotlib returns PNG samples as floats in [0, 1]
        arr = np.rint(np.asarray(arr) * 255.0).astype(np.uint8)
    return arr[..., :3]


def load_scene(stem: str | Path) -> Scene:
    """Read a scene written by :func:`save_scene`.

    Raises
    ------
    ParameterError
        A file is missing or the JSON does not describe a scene.
    """
    img_p, json_p = _paths(stem)
    for p in (img_p, json_p):
        if not p.is_file():
            raise ParameterError("scene", str(p), "file not found")
    try:
        meta = json.loads(json_p.read_text(encoding="utf-8"))
        spec = SceneSpec(**meta["spec"])
        plates = tuple(Plate(**p) for p in meta["plates"])
        objects = tuple(SceneObject(**{**o, "colour": tuple(o["colour"])})
                        for o in meta["objects"])
        seed = int(meta["seed"])
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ParameterError("scene", str(json_p), f"not a scene description ({exc})") from None
    image = _read_png_u8(img_p)
    if image.shape[:2] != (spec.height_px, spec.width_px):
        raise ParameterError("scene", str(img_p), f"image size {image.shape[1]}×"
                             f"{image.shape[0]} does not match the JSON's "
                             f"{spec.width_px}×{spec.height_px}")
    return Scene(image, plates, objects, seed, spec)
