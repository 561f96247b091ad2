"""Component-tolerance Monte Carlo, vectorised over variants.

Each variant is one board built from imperfect parts. Its metrics come from the same closed
forms the behavioural engine uses, evaluated with numpy over a whole chunk of variants at once
(no Python loop over variants):

- trip temperature: the NTC (Beta model) with sampled ``R25`` and ``B``, the fixed resistor,
  the comparator offset and the potentiometer setting error, through the loaded divider with
  the comparator's bias current (:mod:`reflexsim.blocks.thermistor`);
- 555 pulse width ``ln 3 · R · C`` with sampled ``R`` and ``C``;
- false trips at ambient: Gaussian sensor noise of ``noise_v_rms`` on the divider, with
  ``noise_bandwidth_hz · window_s`` independent samples over the observation window, gives a
  per-variant probability of at least one crossing; a seeded uniform draw decides whether that
  variant false-trips.

Tolerances are "±tol" figures: with ``distribution = "normal"`` the ±tol is 3 σ, with
``"uniform"`` values are spread evenly over ±tol. Work is split into fixed-size chunks, each
with its own child of ``numpy.random.SeedSequence(seed)``, so the numbers depend on the seed
only, never on ``jobs`` or the executor. Any :class:`concurrent.futures.Executor` can run the
chunks (a process pool for ``--jobs``, or e.g. a Dask ``distributed.Client`` executor via
``client.get_executor()``)::

    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(2) as ex:
        res = run_montecarlo(BoardParams(), 100_000, seed=1, executor=ex)

Release time per variant (with the motor) is not computed in this version.
"""

from __future__ import annotations

import csv
import math
import tomllib
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.special import log_ndtr

from .blocks.thermistor import KELVIN, T25_K
from .params import BoardParams, ParameterError
from .validation import check_fields, choice, param

__all__ = ["MonteCarloSpec", "MonteCarloResult", "load_spec", "sample_chunk",
           "run_montecarlo", "write_csv", "CHUNK", "METRICS"]

#: Variants per chunk (fixed so results do not depend on the number of workers).
CHUNK = 8192
LN3 = math.log(3.0)
METRICS = ("trip_temp_c", "pulse_width_s", "false_trip_prob")


@dataclass(frozen=True, slots=True)
class MonteCarloSpec:
    """Component tolerances and the yield spec."""

    distribution: str = choice("normal", ("normal", "uniform"),
                               doc="shape of each tolerance (normal: ±tol is 3 sigma)")
    r25_tol: float = param(0.01, "1", 0.0, 0.5, doc="NTC R25 tolerance (NTCLE100E3: ±1 %)")
    beta_tol: float = param(0.01, "1", 0.0, 0.2, doc="NTC B25/85 tolerance (±1 %)")
    r_fixed_tol: float = param(0.01, "1", 0.0, 0.5, doc="divider resistor tolerance (1 % part)")
    offset_tol_v: float = param(5e-3, "V", 0.0, 50e-3,
                                doc="comparator offset spread about its nominal (LM393 5 mV max)")
    pot_tol: float = param(0.002, "1", 0.0, 0.2,
                           doc="potentiometer setting error (absolute wiper ratio)")
    r_timing_tol: float = param(0.05, "1", 0.0, 0.5, doc="555 timing resistor (5 % part)")
    c_timing_tol: float = param(0.10, "1", 0.0, 0.8, doc="555 timing capacitor (10 % part)")
    noise_v_rms: float = param(5e-3, "V", 0.0, 1.0, doc="sensor noise on the divider node")
    noise_bandwidth_hz: float = param(1e3, "Hz", 0.0, 1e9, lo_open=True,
                                      doc="noise bandwidth (independent samples per second)")
    window_s: float = param(3600.0, "s", 0.0, 1e9, lo_open=True,
                            doc="observation window at ambient for false trips")
    trip_spec_k: float = param(2.0, "K", 0.0, 100.0, lo_open=True,
                               doc="yield: trip within ± this of the nominal trip temperature")
    pulse_spec_rel: float = param(0.2, "1", 0.0, 1.0, lo_open=True,
                                  doc="yield: 555 pulse within ± this fraction of nominal")

    def __post_init__(self) -> None:
        check_fields(self)


def load_spec(path: str | Path) -> MonteCarloSpec:
    """Read a :class:`MonteCarloSpec` from TOML (flat keys or a ``[montecarlo]`` table)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError("spec", str(path), "file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError("spec", str(path), f"not valid TOML: {exc}") from None
    data = data.get("montecarlo", data)
    names = {f.name for f in fields(MonteCarloSpec)}
    for k in data:
        if k not in names:
            raise ParameterError(f"montecarlo.{k}", data[k],
                                 "unknown key; allowed: " + ", ".join(sorted(names)))
    kw = {k: float(v) if isinstance(v, int) and not isinstance(v, bool) else v
          for k, v in data.items()}
    try:
        return replace(MonteCarloSpec(), **kw)
    except ParameterError as exc:
        raise exc.with_prefix("montecarlo") from None


def _spread(rng: np.random.Generator, n: int, tol: float, dist: str) -> np.ndarray:
    """Zero-mean deviations of ``n`` parts with ±``tol``."""
    if dist == "normal":
        return rng.standard_normal(n) * (tol / 3.0)
    return rng.uniform(-tol, tol, n)


def sample_chunk(board: BoardParams, spec: MonteCarloSpec, n: int,
                 seed: np.random.SeedSequence | int) -> dict[str, np.ndarray]:
    """Sample ``n`` variants and evaluate their metrics (vectorised).

    Returns
    -------
    dict of numpy.ndarray
        Sampled parts (``r25_ohm``, ``beta_k``, ``r_fixed_ohm``, ``offset_v``, ``pot_ratio``,
        ``r_timing_ohm``, ``c_timing_f``) and metrics (``trip_temp_c`` in °C, NaN if the
        variant never trips; ``pulse_width_s``; ``false_trip_prob``; ``false_trip`` bool).
    """
    if board.thermistor.model != "beta":
        raise ParameterError("thermistor.model", board.thermistor.model,
                             "the Monte Carlo samples R25 and B: use the beta model")
    rng = np.random.default_rng(seed)
    d = spec.distribution
    tp, cp, t5 = board.thermistor, board.comparator, board.timer555
    v = board.supply.logic_v
    r25 = tp.r25_ohm * (1.0 + _spread(rng, n, spec.r25_tol, d))
    beta = tp.beta_k * (1.0 + _spread(rng, n, spec.beta_tol, d))
    rf = tp.r_fixed_ohm * (1.0 + _spread(rng, n, spec.r_fixed_tol, d))
    vos = cp.offset_v + _spread(rng, n, spec.offset_tol_v, d)
    pot = np.clip(cp.pot_ratio + _spread(rng, n, spec.pot_tol, d), 0.0, 1.0)
    rt = t5.r_timing_ohm * (1.0 + _spread(rng, n, spec.r_timing_tol, d))
    ct = t5.c_timing_f * (1.0 + _spread(rng, n, spec.c_timing_tol, d))
    u = rng.random(n)

    g_load = 1.0 / rf + 1.0 / tp.adc_input_ohm
    ib = cp.bias_current_a
    v_trip = pot * v + vos
    with np.errstate(divide="ignore", invalid="ignore"):
        g_ntc = (v_trip * g_load - ib) / (v - v_trip)
        ok = (g_ntc > 0) & (v_trip < v)
        inv_t = 1.0 / T25_K + np.log(1.0 / (g_ntc * r25)) / beta
        trip = np.where(ok, 1.0 / inv_t - KELVIN, np.nan)
    # Divider at ambient (no self-heating), and the noise margin to the trip threshold.
    t_amb_k = board.scenario.ambient_c + KELVIN
    g_amb = np.exp(-beta * (1.0 / t_amb_k - 1.0 / T25_K)) / r25
    v_amb = (v * g_amb + ib) / (g_amb + g_load)
    n_samples = spec.noise_bandwidth_hz * spec.window_s
    margin = v_trip - v_amb
    if spec.noise_v_rms > 0:
        # log P(one sample exceeds) = log Phi(-margin/sigma); P(any of n) = 1 - (1 - p)^n.
        log_p = log_ndtr(-margin / spec.noise_v_rms)
        p_any = -np.expm1(n_samples * np.log1p(-np.exp(log_p)))
    else:
        p_any = (margin <= 0).astype(float)
    p_any = np.where(margin <= 0, 1.0, p_any)
    return {
        "r25_ohm": r25, "beta_k": beta, "r_fixed_ohm": rf, "offset_v": vos, "pot_ratio": pot,
        "r_timing_ohm": rt, "c_timing_f": ct,
        "trip_temp_c": trip, "pulse_width_s": LN3 * rt * ct,
        "false_trip_prob": p_any, "false_trip": u < p_any,
    }


def _chunk_task(args: tuple) -> dict[str, np.ndarray]:
    board, spec, n, seed = args
    return sample_chunk(board, spec, n, seed)


@dataclass(frozen=True)
class MonteCarloResult:
    """All variants of one Monte Carlo run."""

    columns: dict[str, np.ndarray]
    board: BoardParams
    spec: MonteCarloSpec
    seed: int

    @property
    def n(self) -> int:
        """Number of variants."""
        return int(self.columns["trip_temp_c"].size)

    def nominal(self) -> dict[str, float]:
        """Metrics of the nominal board (zero tolerances)."""
        zero = replace(self.spec, r25_tol=0.0, beta_tol=0.0, r_fixed_tol=0.0, offset_tol_v=0.0,
                       pot_tol=0.0, r_timing_tol=0.0, c_timing_tol=0.0)
        c = sample_chunk(self.board, zero, 1, 0)
        return {k: float(c[k][0]) for k in ("trip_temp_c", "pulse_width_s")}

    def passing(self) -> np.ndarray:
        """Per-variant yield verdict against the spec."""
        nom = self.nominal()
        c = self.columns
        with np.errstate(invalid="ignore"):
            trip_ok = np.abs(c["trip_temp_c"] - nom["trip_temp_c"]) <= self.spec.trip_spec_k
        pulse_ok = (np.abs(c["pulse_width_s"] / nom["pulse_width_s"] - 1.0)
                    <= self.spec.pulse_spec_rel)
        return trip_ok & pulse_ok & ~c["false_trip"]

    def summary(self) -> dict[str, Any]:
        """JSON-ready statistics: mean, std and percentiles per metric, false trips, yield."""
        metrics = {}
        for k in METRICS:
            x = self.columns[k]
            x = x[np.isfinite(x)]
            q = np.percentile(x, [1, 5, 50, 95, 99]) if x.size else [math.nan] * 5
            metrics[k] = {"mean": float(np.mean(x)) if x.size else math.nan,
                          "std": float(np.std(x, ddof=1)) if x.size > 1 else math.nan,
                          "p01": float(q[0]), "p05": float(q[1]), "p50": float(q[2]),
                          "p95": float(q[3]), "p99": float(q[4])}
        ft = int(np.count_nonzero(self.columns["false_trip"]))
        return {"n": self.n, "seed": self.seed, "metrics": metrics, "nominal": self.nominal(),
                "never_trips": int(np.count_nonzero(~np.isfinite(self.columns["trip_temp_c"]))),
                "false_trips": ft, "false_trip_rate": ft / self.n,
                "yield": float(np.mean(self.passing())),
                "spec": {f.name: getattr(self.spec, f.name) for f in fields(self.spec)}}


def run_montecarlo(board: BoardParams | None, n: int, *, seed: int = 0,
                   spec: MonteCarloSpec | None = None, jobs: int = 1,
                   executor: Executor | None = None) -> MonteCarloResult:
    """Run ``n`` variants.

    Parameters
    ----------
    board : BoardParams or None
        Nominal board (defaults if ``None``).
    n : int
        Number of variants (≥ 1).
    seed : int
        Seed; the same seed gives the same numbers whatever ``jobs`` or ``executor``.
    jobs : int
        Worker processes when no ``executor`` is given (1: in this process).
    executor : concurrent.futures.Executor, optional
        Runs the chunks (its ``map``); e.g. a Dask client's ``get_executor()``.
    """
    board = board or BoardParams()
    spec = spec or MonteCarloSpec()
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError("n", n, "number of variants must be an integer ≥ 1")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ParameterError("jobs", jobs, "must be an integer ≥ 1")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ParameterError("seed", seed, "must be a non-negative integer")
    n = int(n)
    sizes = [CHUNK] * (n // CHUNK) + ([n % CHUNK] if n % CHUNK else [])
    seeds = np.random.SeedSequence(int(seed)).spawn(len(sizes))
    tasks = [(board, spec, k, s) for k, s in zip(sizes, seeds, strict=True)]
    if executor is not None:
        parts = list(executor.map(_chunk_task, tasks))
    elif jobs > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(max_workers=min(jobs, len(tasks))) as ex:
            parts = list(ex.map(_chunk_task, tasks))
    else:
        parts = [_chunk_task(t) for t in tasks]
    cols = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return MonteCarloResult(cols, board, spec, int(seed))


def write_csv(result: MonteCarloResult, path: str | Path) -> None:
    """Write one row per variant (parts and metrics) to ``path``."""
    names = list(result.columns)
    cols = [result.columns[k] for k in names]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["variant", *names])
        for i in range(result.n):
            w.writerow([i, *(repr(bool(c[i])) if c.dtype == bool else repr(float(c[i]))
                             for c in cols)])
