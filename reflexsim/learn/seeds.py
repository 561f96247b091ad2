"""Many learning runs at once: one seed per task on any :class:`concurrent.futures.Executor`.

Each task is a whole Algorithm 1 run (:func:`~.loop.run_learning`) on the given board and
grasp, followed by the agreement of its detector with the board on held-out grasps; it
depends on its seed only, so any executor (threads, processes, a Dask cluster's
``client.get_executor()``) gives the same numbers as a plain loop.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass

from ..params import BoardParams, ParameterError
from .classifier import ThinDetector
from .evaluate import agreement, held_out_scenes
from .loop import LoopParams, run_learning
from .pain import GRASP_S, PainSensor

__all__ = ["SeedTask", "SeedResult", "run_seed", "run_seeds", "summarise", "open_executor",
           "EXECUTORS", "HELD_OUT_SCENES", "parse_seed_range", "MAX_SEEDS"]

#: Executor kinds of ``reflexsim learn --executor``.
EXECUTORS = ("serial", "thread", "process", "dask")
#: Held-out scenes per seed for the agreement figure.
HELD_OUT_SCENES = 20


@dataclass(frozen=True, slots=True)
class SeedTask:
    """One run: seed, configurations, board, grasp duration (s), loop settings."""

    seed: int
    configs: int
    board: BoardParams
    grasp_s: float = GRASP_S
    loop: LoopParams | None = None


@dataclass(frozen=True, slots=True)
class SeedResult:
    """Figures of one run."""

    seed: int
    configs: int
    latter_half_perfect: int
    latter_half: int
    trainings: int
    hot_picks: int
    agreement: float

    @property
    def perfect(self) -> bool:
        """Every configuration of the latter half judged perfectly."""
        return self.latter_half_perfect == self.latter_half


def run_seed(task: SeedTask) -> SeedResult:
    """Run one seed (top level, so process pools and Dask can pickle it)."""
    from dataclasses import replace

    loop = replace(task.loop or LoopParams(), configs=task.configs)
    det = ThinDetector(seed=task.seed)
    sensor = PainSensor(task.board, task.grasp_s)
    run = run_learning(task.seed, loop, detector=det, pain=sensor)
    share = agreement(det, sensor, held_out_scenes(HELD_OUT_SCENES))[0]
    n = len(run.records)
    return SeedResult(task.seed, n, run.latter_half_perfect, n - n // 2,
                      sum(r.trained for r in run.records), run.hot_picks_total, share)


def run_seeds(tasks: Sequence[SeedTask], executor: Executor | None = None) -> list[SeedResult]:
    """Results of ``tasks`` in order, on ``executor`` (its ``map``) or in this process."""
    if executor is None:
        return [run_seed(t) for t in tasks]
    return list(executor.map(run_seed, tasks))


def summarise(results: Sequence[SeedResult], near: int = 1) -> dict:
    """Share of seeds with a perfect latter half, and with at most ``near`` misses."""
    n = len(results)
    perfect = sum(r.perfect for r in results)
    close = sum(r.latter_half - r.latter_half_perfect <= near for r in results)
    return {"seeds": n, "perfect_latter_half": perfect,
            "share_perfect_latter_half": perfect / n if n else float("nan"),
            f"latter_half_within_{near}": close,
            f"share_latter_half_within_{near}": close / n if n else float("nan"),
            "per_seed": [{"seed": r.seed, "latter_half_perfect": r.latter_half_perfect,
                          "of": r.latter_half, "trainings": r.trainings,
                          "hot_picks": r.hot_picks, "agreement": round(r.agreement, 4)}
                         for r in results]}


@contextmanager
def open_executor(kind: str, jobs: int = 0):
    """An executor of ``kind`` (:data:`EXECUTORS`) with ``jobs`` workers (0: every core);
    ``None`` for ``"serial"``. ``"dask"`` starts a :class:`distributed.LocalCluster`."""
    if kind not in EXECUTORS:
        raise ParameterError("executor", kind, f"must be one of {', '.join(EXECUTORS)}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 0:
        raise ParameterError("jobs", jobs, "must be an integer >= 0 workers (0: one per core)")
    workers = jobs or os.cpu_count() or 1
    if kind == "serial":
        yield None
    elif kind == "thread":
        with ThreadPoolExecutor(max_workers=workers) as ex:
            yield ex
    elif kind == "process":
        with ProcessPoolExecutor(max_workers=workers) as ex:
            yield ex
    else:
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - dask is a test dependency
            raise ParameterError("executor", kind, "needs dask: pip install "
                                 "'reflexsim[dask]'") from None
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            yield client.get_executor()


#: Most seeds one ``--seeds`` run takes (its task list and results are held in memory).
MAX_SEEDS = 100_000


_SEEDS_FORM = ("must be START:STOP, whole seeds with 0 <= START < STOP <= 2**64 (seeds "
               "START..STOP-1), or one seed N")


def parse_seed_range(text: str) -> range:
    """``"A:B"`` → ``range(A, B)`` (B > A ≥ 0), or ``"N"`` → ``range(N, N + 1)``."""
    lo, sep, hi = str(text).partition(":")
    try:
        a = int(lo)
        b = int(hi) if sep else a + 1
    except ValueError:
        raise ParameterError("--seeds", text, _SEEDS_FORM) from None
    if a < 0 or b <= a:
        raise ParameterError("--seeds", text, f"{_SEEDS_FORM}; an empty or reversed range "
                             "runs nothing")
    if b - 1 > 2**64 - 1:
        raise ParameterError("--seeds", text, "seeds must be below 2**64")
    if b - a > MAX_SEEDS:
        raise ParameterError("--seeds", text, f"at most {MAX_SEEDS:,} seeds in one run")
    return range(a, b)
