"""The pain label: what the gripper's reflex says about a grasp (paper, Alg. 1, l. 16).

A grasp is a contact of limited duration: the finger's thermistor touches the object at
``scenario.contact_s`` and holds it for ``grasp_s`` seconds. The grasp hurt iff the reflex
fired, i.e. the H-bridge override went forward (the ``reflex.fired`` event of the engine)
before the contact ended. Because the bead heats with the contact time constant, an object only
a little above the trip temperature does not hurt within a short grasp: the hot set depends on
the board's trip temperature *and* its thermal lag.

Every batch of grasps is one call of :func:`reflexsim.vector.reflex_batch` (the reflex path of
many variants at once in numpy) with the objects' temperatures as the per-variant
``scenario.object_temp_c`` and the simulated time ending with the grasp; the MCU holds the grip
meanwhile (``simulate(board, brain=False)``, which the vector engine is tested against). The
label is thus the board's own verdict, whatever its parameters make of a temperature.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..params import BoardParams, ParameterError
from ..vector import reflex_batch

__all__ = ["PAIN_KIND", "GRASP_S", "PickResult", "PainSensor", "pain_batch",
           "pain_boundary_c", "BOUNDARY_TOL_K"]

#: The event kind that is the pain label.
PAIN_KIND = "reflex.fired"
#: Default grasp duration (s): 1.5 contact time constants of the default bead, so thermal lag
#: matters (the bead reaches 78 % of the object's excess temperature).
GRASP_S = 1.5
#: Resolution of :func:`pain_boundary_c` (K).
BOUNDARY_TOL_K = 1e-3


@dataclass(frozen=True, slots=True)
class PickResult:
    """A grasp of an object at ``temp_c`` (°C): ``pain``, and when the reflex fired (s)."""

    temp_c: float
    pain: bool
    fired_s: float | None


def _check_grasp(grasp_s: float) -> float:
    g = float(grasp_s)
    if not (math.isfinite(g) and 0.0 < g <= 1e4):
        raise ParameterError("grasp_s", grasp_s, "must be in (0, 1e4] s")
    return g


def pain_batch(board: BoardParams, temps_c: Sequence[float] | np.ndarray,
               grasp_s: float = GRASP_S) -> tuple[np.ndarray, np.ndarray]:
    """Pain (bool) and reflex time (s, NaN without pain) of grasps of objects at ``temps_c``.

    One :func:`~reflexsim.vector.reflex_batch` call over all temperatures.
    """
    grasp_s = _check_grasp(grasp_s)
    temps = np.asarray(temps_c, dtype=float).ravel()
    if temps.size == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    end = board.scenario.contact_s + grasp_s
    out = reflex_batch(board, {"scenario.object_temp_c": temps, "scenario.duration_s": end},
                       n=temps.size)
    t_fwd = out["t_forward_s"]
    pain = np.isfinite(t_fwd) & (t_fwd <= end)
    return pain, np.where(pain, t_fwd, np.nan)


def pain_boundary_c(board: BoardParams, grasp_s: float = GRASP_S, *,
                    hi_c: float = 300.0) -> float | None:
    """Least object temperature (°C) whose grasp hurts on ``board``: the simulated trip
    temperature at the grasp duration (bisection on batches of the vector engine).

    ``None`` if even ``hi_c`` does not hurt.
    """
    lo = board.scenario.ambient_c
    if pain_batch(board, [lo], grasp_s)[0][0]:
        return float(lo)
    if not pain_batch(board, [hi_c], grasp_s)[0][0]:
        return None
    hi = float(hi_c)
    while hi - lo > BOUNDARY_TOL_K:  # 64 points per batch: ~6 bits per call
        grid = np.linspace(lo, hi, 66)[1:-1]
        hurt = pain_batch(board, grid, grasp_s)[0]
        k = int(np.argmax(hurt)) if hurt.any() else grid.size
        lo = float(grid[k - 1]) if k > 0 else lo
        hi = float(grid[k]) if k < grid.size else hi
    return hi


class PainSensor:
    """Pain labels of grasps simulated on a board, memoised by temperature.

    Parameters
    ----------
    board : BoardParams, optional
        The board (defaults). Per grasp only the object temperature and the simulated time
        (contact start plus ``grasp_s``) change.
    grasp_s : float
        Duration of a grasp's contact (s).
    """

    __slots__ = ("_board", "grasp_s", "_cache", "runs", "batches")

    def __init__(self, board: BoardParams | None = None, grasp_s: float = GRASP_S) -> None:
        self._board = board or BoardParams()
        self.grasp_s = _check_grasp(grasp_s)
        self._cache: dict[float, PickResult] = {}
        #: Grasps simulated so far, and the vector batches they took.
        self.runs = 0
        self.batches = 0

    @property
    def board(self) -> BoardParams:
        return self._board

    def picks(self, temps_c: Sequence[float]) -> list[PickResult]:
        """Results of grasps of objects at ``temps_c`` (°C), in order (one batch for the new)."""
        keys = [float(t) for t in temps_c]
        new = [t for t in dict.fromkeys(keys) if t not in self._cache]
        if new:
            pain, fired = pain_batch(self._board, new, self.grasp_s)
            self.runs += len(new)
            self.batches += 1
            for t, p, f in zip(new, pain, fired, strict=True):
                self._cache[t] = PickResult(t, bool(p), float(f) if p else None)
        return [self._cache[t] for t in keys]

    def pain(self, temps_c: Sequence[float]) -> list[bool]:
        """Whether each grasp hurt: the reflex fired within the contact."""
        return [r.pain for r in self.picks(temps_c)]

    def __call__(self, temp_c: float) -> bool:
        """Whether one grasp at ``temp_c`` (°C) hurts (for :meth:`~.scenes.Scene.hot_mask`)."""
        return self.pain([temp_c])[0]

    def boundary_c(self) -> float | None:
        """:func:`pain_boundary_c` of this sensor's board and grasp."""
        return pain_boundary_c(self._board, self.grasp_s)
