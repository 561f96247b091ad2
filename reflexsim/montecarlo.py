"""Component-tolerance Monte Carlo, vectorised over variants.

Each variant is one board built from imperfect parts. Its metrics are evaluated with numpy over
a whole chunk of variants at once (no Python loop over variants):

- trip temperature: the NTC (Beta model) with sampled ``R25`` and ``B``, the fixed resistor,
  the comparator offset and the potentiometer setting error, through the loaded divider with
  the comparator's bias current (:mod:`reflexsim.blocks.thermistor`);
- 555 pulse width ``ln 3 · R · C`` with sampled ``R`` and ``C``;
- release time (contact to the finger gap clearing the object) and the overdrive's peak
  current and winding heating, with sampled motor constant and winding resistance, from the
  vectorised reflex path :func:`reflexsim.vector.reflex_batch` (bead heating, comparator
  delay, 555, inverter, bridge and the motor's exact ``[i, ω, θ]`` trajectory), which agrees
  with the scalar engine to 1e-12 relative;
- false trips at ambient: Gaussian sensor noise of ``noise_v_rms`` on the divider, with
  ``noise_bandwidth_hz · window_s`` independent samples over the observation window, gives a
  per-variant probability of at least one crossing; a seeded uniform draw decides whether that
  variant false-trips.

A run can be limited to some of these (``outputs=``, :data:`OUTPUT_GROUPS`): trip temperature
and pulse width alone skip the reflex path and run an order of magnitude faster, on the same
draws (the same numbers as a full run); only a full run has a yield.

Tolerances are "±tol" figures: with ``distribution = "normal"`` the ±tol is 3 σ, with
``"uniform"`` values are spread evenly over ±tol. A variant passes the yield spec when its trip
temperature, pulse width and release latency are in spec, it has no false trip and breaks no
design rule of :mod:`reflexsim.vector` (overdrive current and winding heating limits).

Work is split into fixed-size chunks, each with its own child of
``numpy.random.SeedSequence(seed)``, so the numbers depend on the seed only, never on ``jobs``
or the executor. ``jobs=0`` uses every core. Any :class:`concurrent.futures.Executor` can run
the chunks through its ``map``: a process pool, or, for a user who outgrows one machine, a Dask
``distributed`` client's executor (``pip install reflexsim[dask]``)::

    from dask.distributed import Client, LocalCluster
    from reflexsim.montecarlo import run_montecarlo
    from reflexsim.params import BoardParams

    with LocalCluster(n_workers=4) as cluster, Client(cluster) as client:
        # or Client("tcp://scheduler:8786") for a real cluster
        res = run_montecarlo(BoardParams(), 1_000_000, seed=1,
                             executor=client.get_executor())
    print(res.summary()["yield"])

The same seed gives the same numbers there as with ``jobs=1``.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, fields, replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from .blocks import thermistor as ntc
from .blocks import timer555 as t555
from .params import BoardParams, ParameterError, field_spec, read_toml, section_from_dict
from .validation import check_fields, choice, param
from .vector import NAN_REASONS, reflex_batch

__all__ = ["MonteCarloSpec", "MonteCarloResult", "load_spec", "sample_chunk",
           "run_montecarlo", "write_csv", "plot_histograms", "CHUNK", "METRICS",
           "OUTPUT_GROUPS", "check_outputs"]

#: Fewest variants a worker process is started for (``jobs``): below it the pool's start-up
#: and the transfer of the columns back cost more than the worker saves. Measured on 2 cores:
#: two workers take 1.5x the serial time at 10,000 variants, break even at about 30,000 and
#: gain 1.15-1.2x from 100,000.
MIN_VARIANTS_PER_WORKER = 40_000

#: Variants per chunk (fixed so results do not depend on the number of workers; small enough
#: that 10,000 variants keep two workers busy, large enough to amortise numpy's overhead).
CHUNK = 2048
LN3 = math.log(3.0)
#: Summarised metrics (units: °C, s, 1, s, s, A, K).
METRICS = ("trip_temp_c", "pulse_width_s", "override_s", "false_trip_prob", "t_release_s",
           "release_latency_s", "i_peak_overdrive_a", "winding_rise_k")
#: Reflex-path columns kept per variant from :func:`reflexsim.vector.reflex_batch`.
_VECTOR_COLUMNS = ("t_release_s", "release_latency_s", "i_peak_overdrive_a", "winding_rise_k",
                   "override_s", "rule_pulse_short", "rule_current", "rule_heating",
                   "nan_reason")
#: Outputs a run can be limited to (``outputs=``), and the columns each adds. ``release`` is
#: the vectorised reflex path (release time, override length, stress, design rules): by far
#: the dearest; trip temperature and pulse width alone are a few numpy operations.
OUTPUT_GROUPS: dict[str, tuple[str, ...]] = {
    "trip": ("trip_temp_c",),
    "pulse": ("pulse_width_s",),
    "false_trip": ("false_trip_prob", "false_trip"),
    "release": _VECTOR_COLUMNS,
}
#: Design rules counted in the summary (and failing the yield where marked True). An
#: override that ends before the release is a reflex that does not release: it fails.
_RULES = {"rule_pulse_short": True, "rule_current": True, "rule_heating": True}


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
    motor_k_tol: float = param(0.10, "1", 0.0, 0.5,
                               doc="motor torque/back-EMF constant spread (not published for "
                                   "the Pololu HPCB; ±10 % assumed motor to motor)")
    motor_r_tol: float = param(0.10, "1", 0.0, 0.5,
                               doc="winding resistance spread (±10 % assumed; copper also "
                                   "drifts +0.39 %/K)")
    noise_v_rms: float = param(5e-3, "V", 0.0, 1.0, doc="sensor noise on the divider node")
    noise_bandwidth_hz: float = param(1e3, "Hz", 0.0, 1e9, lo_open=True,
                                      doc="noise bandwidth (independent samples per second)")
    window_s: float = param(3600.0, "s", 0.0, 1e9, lo_open=True,
                            doc="observation window at ambient for false trips")
    trip_spec_k: float = param(2.0, "K", 0.0, 100.0, lo_open=True,
                               doc="yield: trip within ± this of the nominal trip temperature")
    pulse_spec_rel: float = param(0.2, "1", 0.0, 1.0, lo_open=True,
                                  doc="yield: real override length (the 555 pulse as the "
                                      "trigger stretches it and the firmware's RESET ends it) "
                                      "within ± this fraction of nominal")
    release_spec_rel: float = param(0.2, "1", 0.0, 10.0, lo_open=True,
                                    doc="yield: release latency (contact to release) at most "
                                        "(1 + this) × nominal")

    def __post_init__(self) -> None:
        check_fields(self)


def load_spec(path: str | Path) -> MonteCarloSpec:
    """Read a :class:`MonteCarloSpec` from TOML (flat keys or a ``[montecarlo]`` table)."""
    data = read_toml(path, "spec")
    return section_from_dict("montecarlo", data.get("montecarlo", data), MonteCarloSpec())


def _spread(rng: np.random.Generator, n: int, tol: float, dist: str) -> np.ndarray:
    """Zero-mean deviations of ``n`` parts with ±``tol``."""
    if dist == "normal":
        return rng.standard_normal(n) * (tol / 3.0)
    return rng.uniform(-tol, tol, n)


def check_outputs(outputs) -> frozenset[str]:
    """The output groups of ``outputs`` (names of :data:`OUTPUT_GROUPS`, ``None``: all).

    Raises
    ------
    ParameterError
        An unknown name, or none at all.
    """
    if outputs is None:
        return frozenset(OUTPUT_GROUPS)
    if isinstance(outputs, str):
        outputs = [x.strip() for x in outputs.split(",")]
    names = frozenset(outputs)
    bad = sorted(str(x) for x in names - set(OUTPUT_GROUPS))
    if bad or not names:
        shown = ",".join(b for b in bad if b) or ("(an empty name)" if bad else "(none)")
        raise ParameterError("outputs", shown,
                             "choose one or more of " + ", ".join(OUTPUT_GROUPS))
    return names


def sample_chunk(board: BoardParams, spec: MonteCarloSpec, n: int,
                 seed: np.random.SeedSequence | int, outputs=None) -> dict[str, np.ndarray]:
    """Sample ``n`` variants and evaluate their metrics (vectorised).

    Parameters
    ----------
    outputs : iterable of str, optional
        Output groups of :data:`OUTPUT_GROUPS` to evaluate (default: all). The draws do not
        depend on it: a variant's parts, and so its trip temperature and pulse width, are the
        same whatever is asked for.

    Returns
    -------
    dict of numpy.ndarray
        Sampled parts (``r25_ohm``, ``beta_k``, ``r_fixed_ohm``, ``offset_v``, ``pot_ratio``,
        ``r_timing_ohm``, ``c_timing_f``, ``motor_k_v_s_per_rad``, ``motor_r_ohm``) and the
        metrics of the groups asked for (``trip_temp_c`` in °C, NaN if the variant never
        trips; ``pulse_width_s``; ``false_trip_prob``; ``false_trip`` bool; the reflex path's
        columns).
    """
    groups = check_outputs(outputs)
    if board.thermistor.model != "beta":
        raise ParameterError("thermistor.model", board.thermistor.model,
                             "the Monte Carlo samples R25 and B: use the beta model")
    rng = np.random.default_rng(seed)
    d = spec.distribution
    tp, cp, t5 = board.thermistor, board.comparator, board.timer555
    v = board.supply.logic_v
    r25 = _in_range("thermistor.r25_ohm", tp.r25_ohm * (1.0 + _spread(rng, n, spec.r25_tol, d)))
    beta = _in_range("thermistor.beta_k", tp.beta_k * (1.0 + _spread(rng, n, spec.beta_tol, d)))
    rf = _in_range("thermistor.r_fixed_ohm",
                   tp.r_fixed_ohm * (1.0 + _spread(rng, n, spec.r_fixed_tol, d)))
    vos = _in_range("comparator.offset_v", cp.offset_v + _spread(rng, n, spec.offset_tol_v, d))
    pot = np.clip(cp.pot_ratio + _spread(rng, n, spec.pot_tol, d), 0.0, 1.0)
    rt = _in_range("timer555.r_timing_ohm",
                   t5.r_timing_ohm * (1.0 + _spread(rng, n, spec.r_timing_tol, d)))
    ct = _in_range("timer555.c_timing_f",
                   t5.c_timing_f * (1.0 + _spread(rng, n, spec.c_timing_tol, d)))
    u = rng.random(n)
    mk = _in_range("motor.k_v_s_per_rad",
                   board.motor.k_v_s_per_rad * (1.0 + _spread(rng, n, spec.motor_k_tol, d)))
    mr = _in_range("motor.r_ohm", board.motor.r_ohm * (1.0 + _spread(rng, n, spec.motor_r_tol, d)))
    out: dict[str, np.ndarray] = {
        "r25_ohm": r25, "beta_k": beta, "r_fixed_ohm": rf, "offset_v": vos, "pot_ratio": pot,
        "r_timing_ohm": rt, "c_timing_f": ct, "motor_k_v_s_per_rad": mk, "motor_r_ohm": mr}
    # The divider's law is the part module's, on per-variant fields.
    p_ntc: Any = SimpleNamespace(r25_ohm=r25, beta_k=beta, model="beta", r_fixed_ohm=rf,
                            adc_input_ohm=tp.adc_input_ohm)
    ib = cp.bias_current_a
    v_trip = pot * v + vos
    if "trip" in groups:
        out["trip_temp_c"] = ntc.divider_temperature_c(v_trip, v, ib, p_ntc)
    if "pulse" in groups:
        out["pulse_width_s"] = LN3 * rt * ct * t555.pulse_supply_factor(
            board.timer555.supply_v, board.timer555)
    if "false_trip" in groups:
        # Divider at ambient (no self-heating), and the noise margin to the trip threshold.
        v_amb = ntc.divider_voltage_v(board.scenario.ambient_c, v, ib, p_ntc)
        n_samples = spec.noise_bandwidth_hz * spec.window_s
        margin = v_trip - v_amb
        p_any: np.ndarray
        if spec.noise_v_rms > 0:
            from scipy.special import log_ndtr  # 0.2 s of import: only when asked for

            # log P(one sample exceeds) = log Phi(-margin/sigma); P(any of n) = 1-(1-p)^n.
            log_p = log_ndtr(-margin / spec.noise_v_rms)
            with np.errstate(divide="ignore"):  # p = 1: log(1 - p) = -inf, P(any) = 1
                p_any = -np.expm1(n_samples * np.log1p(-np.exp(log_p)))
        else:
            p_any = (margin <= 0).astype(np.float64)
        p_any = np.where(margin <= 0, 1.0, p_any)
        out["false_trip_prob"], out["false_trip"] = p_any, u < p_any
    if "release" in groups:
        # A wiper error can reach an end stop; clip into the open interval the field allows.
        eps = np.finfo(float).eps
        vec = reflex_batch(board, {
            "thermistor.r25_ohm": r25, "thermistor.beta_k": beta,
            "thermistor.r_fixed_ohm": rf, "comparator.offset_v": vos,
            "comparator.pot_ratio": np.clip(pot, eps, 1.0 - eps),
            "timer555.r_timing_ohm": rt, "timer555.c_timing_f": ct,
            "motor.k_v_s_per_rad": mk, "motor.r_ohm": mr}, n=n)
        out.update({k: vec[k] for k in _VECTOR_COLUMNS if k != "override_s"})
        out["override_s"] = vec["overdrive_s"]
    return out


def _in_range(name: str, a: np.ndarray) -> np.ndarray:
    """``a`` clipped into the declared range of the field ``name``: a tolerance drawn around a
    part at the end of its range stays a part the models accept (the nominal board was
    validated; a variant past the end is that end, as the wiper stops at its end stops)."""
    spec = field_spec(name)
    lo = math.nextafter(spec.lo, math.inf) if spec.lo_open else spec.lo
    hi = math.nextafter(spec.hi, -math.inf) if spec.hi_open else spec.hi
    return np.clip(a, lo, hi)


def _chunk_task(args: tuple) -> dict[str, np.ndarray]:
    board, spec, n, seed, outputs = args
    return sample_chunk(board, spec, n, seed, outputs)


@dataclass(frozen=True)
class MonteCarloResult:
    """All variants of one Monte Carlo run."""

    columns: dict[str, np.ndarray]
    board: BoardParams
    spec: MonteCarloSpec
    seed: int
    #: Output groups evaluated (:data:`OUTPUT_GROUPS`).
    outputs: frozenset[str] = frozenset(OUTPUT_GROUPS)

    @property
    def n(self) -> int:
        """Number of variants."""
        return int(self.columns["r25_ohm"].size)  # a drawn input: there in every run

    def nominal(self) -> dict[str, float]:
        """Metrics of the nominal board (zero tolerances)."""
        zero = replace(self.spec, r25_tol=0.0, beta_tol=0.0, r_fixed_tol=0.0, offset_tol_v=0.0,
                       pot_tol=0.0, r_timing_tol=0.0, c_timing_tol=0.0, motor_k_tol=0.0,
                       motor_r_tol=0.0)
        c = sample_chunk(self.board, zero, 1, 0, self.outputs)
        return {k: float(c[k][0]) for k in ("trip_temp_c", "pulse_width_s", "override_s",
                                            "t_release_s", "release_latency_s",
                                            "i_peak_overdrive_a", "winding_rise_k")
                if k in c}

    def passing(self) -> np.ndarray:
        """Per-variant yield verdict against the spec (NaN metrics fail).

        Raises
        ------
        ParameterError
            The run did not evaluate every output group (the yield needs them all).
        """
        if self.outputs != frozenset(OUTPUT_GROUPS):
            raise ParameterError("outputs", ",".join(sorted(self.outputs)),
                                 "the yield needs every output group: "
                                 + ", ".join(OUTPUT_GROUPS))
        nom = self.nominal()
        c = self.columns
        with np.errstate(invalid="ignore"):
            trip_ok = np.abs(c["trip_temp_c"] - nom["trip_temp_c"]) <= self.spec.trip_spec_k
            pulse_ok = (np.abs(c["override_s"] / nom["override_s"] - 1.0)
                        <= self.spec.pulse_spec_rel)
            release_ok = (c["release_latency_s"]
                          <= (1.0 + self.spec.release_spec_rel) * nom["release_latency_s"])
        ok = trip_ok & pulse_ok & release_ok & ~c["false_trip"]
        for rule, fails in _RULES.items():
            if fails:
                ok &= ~c[rule]
        return ok

    def summary(self) -> dict[str, Any]:
        """JSON-ready statistics: mean, std and percentiles per metric, false trips, yield
        (of the metrics evaluated: a run limited by ``outputs`` has no yield)."""
        metrics = {}
        for k in METRICS:
            if k not in self.columns:
                continue
            x = self.columns[k]
            x = x[np.isfinite(x)]
            q = np.percentile(x, [1, 5, 50, 95, 99]) if x.size else [None] * 5
            # A statistic without the samples it needs (no finite value; the spread of one
            # sample) is None, so the JSON stays strict (no NaN).
            metrics[k] = {"mean": float(np.mean(x)) if x.size else None,
                          "std": float(np.std(x, ddof=1)) if x.size > 1 else None,
                          **{name: None if v is None else float(v) for name, v in zip(
                              ("p01", "p05", "p50", "p95", "p99"), q, strict=True)}}
        c = self.columns
        out: dict[str, Any] = {"n": self.n, "seed": self.seed, "metrics": metrics,
                               "nominal": {k: v if math.isfinite(v) else None
                                           for k, v in self.nominal().items()}}
        if "trip" in self.outputs:
            out["never_trips"] = int(np.count_nonzero(~np.isfinite(c["trip_temp_c"])))
        if "release" in self.outputs:
            out["never_releases"] = int(np.count_nonzero(~np.isfinite(c["t_release_s"])))
            out["no_release_reasons"] = {
                NAN_REASONS[int(code)]: int(count) for code, count in zip(*np.unique(
                    c["nan_reason"], return_counts=True), strict=True) if code}
            out["design_rules"] = {k: int(np.count_nonzero(c[k])) for k in _RULES}
        if "false_trip" in self.outputs:
            ft = int(np.count_nonzero(c["false_trip"]))
            out["false_trips"], out["false_trip_rate"] = ft, ft / self.n
        if self.outputs == frozenset(OUTPUT_GROUPS):
            out["yield"] = float(np.mean(self.passing()))
        else:
            out["outputs"] = sorted(self.outputs)
        out["spec"] = {f.name: getattr(self.spec, f.name) for f in fields(self.spec)}
        return out


def _worker_imports(groups: frozenset[str]) -> None:
    """Import what :func:`sample_chunk` imports lazily for ``groups``."""
    if "false_trip" in groups:
        import scipy.special  # noqa: F401


def run_montecarlo(board: BoardParams | None, n: int, *, seed: int = 0,
                   spec: MonteCarloSpec | None = None, jobs: int = 1,
                   executor: Executor | None = None,
                   on_chunk: Callable[[int], None] | None = None,
                   outputs=None) -> MonteCarloResult:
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
        Worker processes at most when no ``executor`` is given (1: in this process; 0: one
        per core); one per :data:`MIN_VARIANTS_PER_WORKER` variants, so a small run stays in
        this process.
    executor : concurrent.futures.Executor, optional
        Runs the chunks (its ``map``); e.g. a Dask client's ``get_executor()``.
    on_chunk : callable, optional
        Called with the number of variants of each chunk as it completes (progress bars).
    outputs : iterable of str or str, optional
        Output groups to evaluate (:data:`OUTPUT_GROUPS`, or a comma-separated string);
        default all. ``("trip", "pulse")`` gives the trip temperature and the 555 pulse
        width alone, without the reflex path: the same numbers as a full run, many times
        faster.
    """
    board = board or BoardParams()
    spec = spec or MonteCarloSpec()
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError("n", n, "number of variants must be an integer ≥ 1")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 0:
        raise ParameterError("jobs", jobs, "must be an integer ≥ 0 (0: one per core)")
    if jobs == 0:
        jobs = os.cpu_count() or 1
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ParameterError("seed", seed, "must be a non-negative integer")
    groups = check_outputs(outputs)
    n = int(n)
    sizes = [CHUNK] * (n // CHUNK) + ([n % CHUNK] if n % CHUNK else [])
    seeds = np.random.SeedSequence(int(seed)).spawn(len(sizes))
    tasks = [(board, spec, k, s, groups) for k, s in zip(sizes, seeds, strict=True)]
    def done(results):
        for size, part in zip(sizes, results, strict=True):
            if on_chunk is not None:
                on_chunk(size)
            yield part

    if executor is not None:
        parts = list(done(executor.map(_chunk_task, tasks)))
    elif (workers := min(jobs, len(tasks), n // MIN_VARIANTS_PER_WORKER)) > 1:
        # The chunks' lazy imports are done here first: forked workers inherit them instead
        # of each paying them (scipy.special, 0.3 s, made two workers slower than one at
        # 10,000 variants); other start methods import once per worker.
        _worker_imports(groups)
        with ProcessPoolExecutor(max_workers=workers,
                                 initializer=_worker_imports, initargs=(groups,)) as ex:
            parts = list(done(ex.map(_chunk_task, tasks)))
    else:
        parts = list(done(_chunk_task(t) for t in tasks))
    cols = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return MonteCarloResult(cols, board, spec, int(seed), groups)


def write_csv(result: MonteCarloResult, path: str | Path) -> None:
    """Write one row per variant (parts and metrics) to ``path``."""
    names = list(result.columns)
    cols = [result.columns[k] for k in names]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["variant", *names])
        for i in range(result.n):
            w.writerow([i, *(repr(bool(c[i])) if c.dtype == bool
                             else NAN_REASONS[int(c[i])] if k == "nan_reason"
                             else repr(float(c[i])) for k, c in zip(names, cols, strict=True))])


#: Histogram panels: column, axis label, scale to the plotted unit.
_HISTS = (("trip_temp_c", "trip temperature (°C)", 1.0),
          ("pulse_width_s", "555 designed pulse width ln3·RC (ms)", 1e3),
          ("override_s", "real override length, forward to its end (ms)", 1e3),
          ("release_latency_s", "release latency, contact to release (ms)", 1e3),
          ("i_peak_overdrive_a", "overdrive peak current (A)", 1.0),
          ("winding_rise_k", "winding temperature rise over the overdrive (K)", 1.0))


def plot_histograms(result: MonteCarloResult, directory: str | Path) -> list[Path]:
    """One PNG histogram per metric in ``directory`` (created), with the nominal value and
    the spec limits; returns the paths."""
    from matplotlib.figure import Figure  # no pyplot: the caller's backend stays as it is

    out_dir = Path(directory)
    out_dir.mkdir(parents=True, exist_ok=True)
    nom = result.nominal()
    sp = result.spec
    def limits(key: str) -> tuple[float | None, ...]:
        if key == "trip_temp_c":
            return (nom[key] - sp.trip_spec_k, nom[key] + sp.trip_spec_k)
        if key == "override_s":
            return (nom[key] * (1 - sp.pulse_spec_rel), nom[key] * (1 + sp.pulse_spec_rel))
        if key == "release_latency_s":
            return (None, nom[key] * (1 + sp.release_spec_rel))
        if key == "i_peak_overdrive_a":
            return (None, result.board.motor.current_limit_a)
        if key == "winding_rise_k":
            return (None, result.board.motor.winding_rise_limit_k)
        return (None,)

    paths = []
    for key, label, scale in _HISTS:
        if key not in result.columns:  # a run limited by ``outputs`` did not evaluate it
            continue
        x = result.columns[key]
        missing = int(np.count_nonzero(~np.isfinite(x)))
        x = x[np.isfinite(x)] * scale
        fig = Figure(figsize=(6.0, 3.6), layout="constrained")
        ax = fig.subplots()
        if missing:
            why = ", ".join(f"{NAN_REASONS[int(c)].split(':')[0]} {int(k)}" for c, k in zip(
                *np.unique(result.columns["nan_reason"][~np.isfinite(result.columns[key])],
                           return_counts=True), strict=True) if c) or "see the CSV"
            ax.text(0.99, 0.97, f"{missing} variants without a value ({why})",
                    transform=ax.transAxes, ha="right", va="top", fontsize=8,
                    color="#d73027")
        if x.size:
            ax.hist(x, bins=min(80, max(10, int(math.sqrt(x.size)))), color="#4575b4")
        ax.axvline(nom[key] * scale, color="k", lw=1.2, label="nominal")
        for lim in limits(key):
            if lim is not None:
                ax.axvline(lim * scale, color="#d73027", ls="--", lw=1.0)
        ax.set_xlabel(label)
        ax.set_ylabel("variants")
        ax.set_title(f"{result.n} variants, seed {result.seed} (red: spec/limit)", fontsize=9)
        ax.legend(fontsize=8)
        p = out_dir / f"mc_{key}.png"
        fig.savefig(p, dpi=110)
        paths.append(p)
    return paths
