"""Monte Carlo: determinism by seed and agreement with analytic propagation."""

from __future__ import annotations

import json
import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import norm

from reflexsim import montecarlo
from reflexsim.blocks.timer555 import pulse_width_s
from reflexsim.cli import main
from reflexsim.montecarlo import CHUNK, MonteCarloSpec, load_spec, run_montecarlo, write_csv
from reflexsim.params import ParameterError
from reflexsim.tuning import pot_to_trip_c

N = 40_000
#: Acceptance band in standard errors: a correct estimator falls outside ±4 SE with
#: probability 6e-5, and the seeds are fixed, so the test is deterministic anyway.
N_SE = 4.0

ZERO = dict(r25_tol=0.0, beta_tol=0.0, r_fixed_tol=0.0, offset_tol_v=0.0, pot_tol=0.0,
            r_timing_tol=0.0, c_timing_tol=0.0)


def test_same_seed_same_numbers_any_jobs(board, monkeypatch):
    n = 2 * CHUNK + 123  # three chunks
    a = run_montecarlo(board, n, seed=7)
    # two real worker processes, however few the variants
    monkeypatch.setattr(montecarlo, "MIN_VARIANTS_PER_WORKER", 1)
    b = run_montecarlo(board, n, seed=7, jobs=2)
    with ThreadPoolExecutor(2) as ex:
        c = run_montecarlo(board, n, seed=7, executor=ex)
    for k in a.columns:
        np.testing.assert_array_equal(a.columns[k], b.columns[k])
        np.testing.assert_array_equal(a.columns[k], c.columns[k])
    assert a.summary() == b.summary()
    d = run_montecarlo(board, n, seed=8)
    assert not np.array_equal(a.columns["trip_temp_c"], d.columns["trip_temp_c"])


@pytest.mark.parametrize("dist", ["normal", "uniform"])
def test_pulse_width_matches_analytic_propagation(board, dist):
    tol_r, tol_c = 0.05, 0.10
    spec = MonteCarloSpec(distribution=dist, r_timing_tol=tol_r, c_timing_tol=tol_c)
    res = run_montecarlo(board, N, seed=3, spec=spec)
    x = res.columns["pulse_width_s"]
    # sigma of one part: normal ±tol = 3 sigma; uniform over ±tol: tol/sqrt(3).
    k = 3.0 if dist == "normal" else math.sqrt(3.0)
    s_r, s_c = tol_r / k, tol_c / k
    nominal = pulse_width_s(board.timer555)
    # Independent mean-one factors: E[RC] = R0 C0 exactly, and the relative variance of a
    # product is (1+sR²)(1+sC²) - 1 = sR² + sC² + sR² sC².
    rel_sigma = math.sqrt(s_r**2 + s_c**2 + (s_r * s_c) ** 2)
    se_mean = rel_sigma * nominal / math.sqrt(N)
    assert abs(x.mean() - nominal) < N_SE * se_mean
    rel_std = x.std(ddof=1) / nominal
    # Standard error of a sample standard deviation ≈ sigma / sqrt(2N) (near-normal data;
    # doubled to cover the product's excess kurtosis, which is modest at these spreads).
    se_std = 2.0 * rel_sigma / math.sqrt(2 * N)
    assert abs(rel_std - rel_sigma) < N_SE * se_std
    # The first-order rule of the brief is within that band too.
    assert abs(rel_std - math.hypot(s_r, s_c)) < N_SE * se_std


def test_zero_tolerance_is_the_nominal_board(board):
    res = run_montecarlo(board, 100, seed=0, spec=MonteCarloSpec(**ZERO))
    trip = pot_to_trip_c(board.comparator.pot_ratio, board)
    np.testing.assert_allclose(res.columns["trip_temp_c"], trip, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.columns["pulse_width_s"], pulse_width_s(board.timer555),
                               rtol=1e-12)


def test_trip_spread_follows_pot_error(board):
    """Only the wiper error: sigma_T = sigma_ratio · V / (dV/dT) to first order."""
    from reflexsim.blocks.thermistor import divider_slope_v_per_k

    tol = 0.003
    spec = MonteCarloSpec(**{**ZERO, "pot_tol": tol})
    res = run_montecarlo(board, N, seed=5, spec=spec)
    trip0 = pot_to_trip_c(board.comparator.pot_ratio, board)
    slope = float(divider_slope_v_per_k(trip0, board.supply.logic_v,
                                        board.comparator.bias_current_a, board.thermistor))
    sigma = tol / 3.0 * board.supply.logic_v / slope
    s = res.columns["trip_temp_c"].std(ddof=1)
    # First-order propagation; the curvature over ±3 sigma (0.3 K) is far below the 4 SE band.
    assert abs(s - sigma) < N_SE * 2.0 * sigma / math.sqrt(2 * N)


def test_false_trip_rate_matches_noise_model(board):
    """Ambient just below the trip point: rate equals 1 - (1 - Q(m/σ))^n within binomial SE."""
    from reflexsim.blocks.thermistor import divider_voltage_v

    trip0 = pot_to_trip_c(board.comparator.pot_ratio, board)
    b = replace(board, scenario=replace(board.scenario, ambient_c=trip0 - 0.15))
    spec = MonteCarloSpec(**{**ZERO, "noise_v_rms": 5e-3, "noise_bandwidth_hz": 1.0,
                              "window_s": 10.0})
    res = run_montecarlo(b, N, seed=11, spec=spec)
    v_trip = board.comparator.pot_ratio * board.supply.logic_v + board.comparator.offset_v
    m = v_trip - float(divider_voltage_v(b.scenario.ambient_c, b.supply.logic_v,
                                         b.comparator.bias_current_a, b.thermistor))
    p = 1.0 - (1.0 - norm.sf(m / 5e-3)) ** 10
    assert 0.05 < p < 0.95  # the scenario really exercises the noise model
    rate = res.summary()["false_trip_rate"]
    assert abs(rate - p) < N_SE * math.sqrt(p * (1 - p) / N)


def test_spec_file_and_bad_input(tmp_path, board):
    f = tmp_path / "spec.toml"
    f.write_text("[montecarlo]\nr_timing_tol = 0.01\nc_timing_tol = 0.2\n", encoding="utf-8")
    spec = load_spec(f)
    assert spec.r_timing_tol == 0.01 and spec.c_timing_tol == 0.2
    f.write_text("c_timing_tol = 2.0\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="montecarlo.c_timing_tol"):
        load_spec(f)
    f.write_text("bogus = 1\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="unknown parameter"):
        load_spec(f)
    with pytest.raises(ParameterError, match="n"):
        run_montecarlo(board, 0)


def test_cli_json_and_csv(tmp_path, capsys):
    out_csv = tmp_path / "mc.csv"
    args = ["montecarlo", "--n", "500", "--seed", "4", "--json", "--csv", str(out_csv)]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out) == first
    assert first["n"] == 500 and 0.0 <= first["yield"] <= 1.0
    rows = out_csv.read_text(encoding="utf-8").splitlines()
    assert len(rows) == 501 and "trip_temp_c" in rows[0]
    res = run_montecarlo(None, 500, seed=4)
    write_csv(res, tmp_path / "again.csv")
    assert (tmp_path / "again.csv").read_text(encoding="utf-8") == "\n".join(rows) + "\n"
    # --jobs alone: every core; same numbers.
    assert main(["montecarlo", "--n", "500", "--seed", "4", "--jobs", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == first
    assert "t_release_s" in first["metrics"] and "release_latency_s" in first["nominal"]


def test_cli_outputs_limits_the_run(tmp_path, capsys):
    full_args = ["montecarlo", "--n", "300", "--seed", "2", "--json", "-q"]
    assert main(full_args) == 0
    full = json.loads(capsys.readouterr().out)
    assert main(full_args + ["--outputs", "trip,pulse", "--plot-dir", str(tmp_path)]) == 0
    part = json.loads(capsys.readouterr().out)
    # Same draws: the limited run's statistics are the full run's, and it claims no yield.
    assert part["metrics"]["trip_temp_c"] == full["metrics"]["trip_temp_c"]
    assert part["metrics"]["pulse_width_s"] == full["metrics"]["pulse_width_s"]
    assert "yield" not in part and part["outputs"] == ["pulse", "trip"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mc_pulse_width_s.png",
                                                         "mc_trip_temp_c.png"]
    assert main(["montecarlo", "--n", "10", "--outputs", "trip,heat"]) == 2
    err = capsys.readouterr().err
    assert "outputs" in err and "heat" in err and "release" in err


def test_dask_local_cluster_executor_same_numbers(board):
    """The chunks run on a Dask LocalCluster through its concurrent.futures executor."""
    from distributed import Client, LocalCluster

    n = 2 * CHUNK + 77
    ref = run_montecarlo(board, n, seed=21)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        res = run_montecarlo(board, n, seed=21, executor=client.get_executor())
    for k in ref.columns:
        np.testing.assert_array_equal(ref.columns[k], res.columns[k])
    assert np.isfinite(res.columns["t_release_s"]).all()


@pytest.mark.parametrize(("tol_field", "field", "tol"), [
    ("motor_k_tol", "motor.k_v_s_per_rad", 0.03),
    ("motor_r_tol", "motor.r_ohm", 0.03),
])
def test_release_spread_follows_motor_tolerance(board, tol_field, field, tol):
    """Only one motor figure spread: sigma_L = |dL/dx| sigma_x to first order, with the
    derivative of the vectorised engine's release latency by a central difference."""
    from reflexsim.vector import reflex_batch

    spec = MonteCarloSpec(**{**ZERO, "motor_k_tol": 0.0, "motor_r_tol": 0.0, tol_field: tol})
    n = 20_000
    res = run_montecarlo(board, n, seed=13, spec=spec)
    sec, name = field.split(".")
    x0 = getattr(getattr(board, sec), name)
    h = 1e-4 * x0
    lat = reflex_batch(board, {field: np.array([x0 - h, x0 + h])})["release_latency_s"]
    sigma = abs(lat[1] - lat[0]) / (2 * h) * x0 * tol / 3.0
    s = res.columns["release_latency_s"].std(ddof=1)
    # The latency is smooth in the motor figure: over ±3 sigma (±3 %) its curvature changes
    # the spread by well under the 4-SE statistical band checked here.
    assert abs(s - sigma) < N_SE * 2.0 * sigma / math.sqrt(2 * n)
    assert sigma > 2e-5  # the motor really moves the release time (tens of µs)


def test_release_spec_enters_the_yield(board):
    res = run_montecarlo(board, 4000, seed=9)
    summary = res.summary()
    assert summary["never_releases"] == 0
    assert set(summary["design_rules"]) == {"rule_pulse_short", "rule_current",
                                           "rule_heating"}
    lat = res.columns["release_latency_s"]
    nominal = res.nominal()["release_latency_s"]
    tight = replace(res.spec, release_spec_rel=1e-9)
    strict = type(res)(res.columns, res.board, tight, res.seed)
    # With a latency cap at the nominal value, about the slower half fails.
    assert np.array_equal(strict.passing() & (lat > nominal * (1 + 1e-9)),
                          np.zeros(res.n, dtype=bool))
    assert strict.summary()["yield"] < summary["yield"]


def test_histograms_written(tmp_path, board):
    from reflexsim.montecarlo import plot_histograms

    res = run_montecarlo(board, 500, seed=1)
    paths = plot_histograms(res, tmp_path / "h")
    assert {p.name for p in paths} >= {"mc_trip_temp_c.png", "mc_release_latency_s.png",
                                       "mc_pulse_width_s.png"}
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cells_without_a_release_say_why_and_fail_the_yield(tmp_path, board):
    """A firmware that resets the 555 20 ms after sensing Q cuts every variant's override
    before its ~22 ms travel: no release, each counted under its reason, none in yield."""
    from reflexsim.params import with_value

    cut = with_value(board, "brain.reset_delay_s", 0.02)
    res = run_montecarlo(cut, 500, seed=4)
    s = res.summary()
    assert s["never_releases"] == 500 and s["yield"] == 0.0
    (why, count), = s["no_release_reasons"].items()
    assert why.startswith("override_short") and count == 500
    assert s["design_rules"]["rule_pulse_short"] == 500
    # The override itself is the real one: the firmware's RESET ~21 ms after the fire.
    assert 0.02 < s["metrics"]["override_s"]["p50"] < 0.0225
    out = tmp_path / "mc.csv"
    write_csv(res, out)
    header, first = out.read_text().splitlines()[:2]
    assert first.split(",")[header.split(",").index("nan_reason")] == why


PARTS = {"r25_ohm", "beta_k", "r_fixed_ohm", "offset_v", "pot_ratio", "r_timing_ohm",
         "c_timing_f", "motor_k_v_s_per_rad", "motor_r_ohm"}


def test_trip_and_pulse_only_are_the_full_runs_numbers(board):
    """``outputs=("trip", "pulse")`` skips the reflex path but draws the same parts: the
    same trip temperatures and pulse widths, bit for bit, and no yield."""
    n = CHUNK + 321
    full = run_montecarlo(board, n, seed=17)
    fast = run_montecarlo(board, n, seed=17, outputs=("trip", "pulse"))
    assert set(fast.columns) == PARTS | {"trip_temp_c", "pulse_width_s"}
    for k, col in fast.columns.items():
        np.testing.assert_array_equal(col, full.columns[k], err_msg=k)
    s, s_full = fast.summary(), full.summary()
    assert "yield" not in s and s["outputs"] == ["pulse", "trip"]
    assert s["metrics"] == {k: s_full["metrics"][k] for k in ("trip_temp_c", "pulse_width_s")}
    assert s["nominal"] == {k: s_full["nominal"][k] for k in ("trip_temp_c", "pulse_width_s")}
    with pytest.raises(ParameterError, match="outputs"):
        fast.passing()
    # A comma-separated string, as a command line gives it; false trips alone.
    ft = run_montecarlo(board, 300, seed=2, outputs="false_trip")
    np.testing.assert_array_equal(ft.columns["false_trip"],
                                  run_montecarlo(board, 300, seed=2).columns["false_trip"])


@pytest.mark.parametrize("bad", [("trip", "bogus"), (), "trip,,pulse"])
def test_unknown_outputs_are_refused(board, bad):
    with pytest.raises(ParameterError, match="outputs.*choose one or more of trip, pulse"):
        run_montecarlo(board, 10, outputs=bad)


_variant = st.tuples(st.floats(1e3, 1e5), st.floats(2500.0, 5000.0), st.floats(1e3, 1e5),
                     st.floats(0.05, 0.95), st.floats(-20.0, 120.0))


@settings(max_examples=40, deadline=None)
@given(st.lists(_variant, min_size=1, max_size=20))
def test_array_form_of_the_ntc_law_is_the_scalar_one(rows):
    """The part module's divider law on per-variant arrays (the Monte Carlo's form) gives
    each variant exactly what a validated ThermistorParams of its own gives, and the trip
    temperature maps back onto its threshold."""
    from types import SimpleNamespace

    from reflexsim.blocks import thermistor as ntc

    r25, beta, rf, ratio, temp = (np.array(c) for c in zip(*rows, strict=True))
    vs, ib, radc = 5.0, 25e-9, 100e6
    arr = SimpleNamespace(r25_ohm=r25, beta_k=beta, model="beta", r_fixed_ohm=rf,
                          adc_input_ohm=radc)
    v_arr = ntc.divider_voltage_v(temp, vs, ib, arr)
    t_arr = ntc.divider_temperature_c(ratio * vs, vs, ib, arr)
    for j in range(len(rows)):
        p = ntc.ThermistorParams(r25_ohm=r25[j], beta_k=beta[j], r_fixed_ohm=rf[j],
                                 adc_input_ohm=radc)
        assert v_arr[j] == float(ntc.divider_voltage_v(temp[j], vs, ib, p))
        t_j = float(ntc.divider_temperature_c(ratio[j] * vs, vs, ib, p))
        assert t_arr[j] == t_j or (np.isnan(t_arr[j]) and np.isnan(t_j))
    # Inverse consistency: a handful of roundings through exp/log, each ~1e-16 relative,
    # amplified by dT/dV at most 1/(B/T² · V(1-V)) ~ 1e3: 1e-10 relative is safe.
    ok = np.isfinite(t_arr)
    np.testing.assert_allclose(ntc.divider_voltage_v(t_arr[ok], vs, ib, _sub(arr, ok)),
                               (ratio * vs)[ok], rtol=1e-10)


def _sub(p, mask):
    """The variants ``mask`` of an array-valued parameter view."""
    from types import SimpleNamespace

    return SimpleNamespace(**{k: v[mask] if isinstance(v, np.ndarray) else v
                              for k, v in vars(p).items()})


def test_estimate_follows_the_outputs_asked_for(board):
    """The work estimate runs the pilot with the same outputs: a trip/pulse-only run keeps
    fewer columns per variant, and memory scales with n (bytes are exact, seconds are not
    asserted: they are this machine's)."""
    from reflexsim.workload import estimate_montecarlo

    s_full, b_full = estimate_montecarlo(board, 10**6, None)
    s_tp, b_tp = estimate_montecarlo(board, 10**6, None, "trip,pulse")
    _, b_tp2 = estimate_montecarlo(board, 2 * 10**6, None, "trip,pulse")
    assert b_tp < b_full and b_tp2 == pytest.approx(2 * b_tp)
    assert s_full > 0.0 and s_tp > 0.0


@pytest.mark.parametrize("groups", [",".join(c) for k in range(1, 5) for c in
                                    __import__("itertools").combinations(
                                        ("trip", "pulse", "false_trip", "release"), k)])
def test_every_output_subset_summarises_prints_and_plots(groups, tmp_path, capsys):
    """Any subset of the output groups runs end to end: the text summary, the JSON one and
    the histograms show exactly what was evaluated, and only a full run claims a yield."""
    base = ["montecarlo", "--n", "40", "-q", "--outputs", groups]
    assert main(base + ["--plot-dir", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert main(base + ["--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    full = groups.count(",") == 3
    assert ("yield" in summary) == full and ("  yield " in text) == full
    assert ("never_trips" in summary) == ("trip" in groups.split(","))
    assert ("never_releases" in summary) == ("release" in groups.split(","))
    assert summary["n"] == 40
    drawn = {"trip_temp_c", "pulse_width_s", "override_s", "release_latency_s",
             "i_peak_overdrive_a", "winding_rise_k"} & set(summary["metrics"])
    assert {p.name for p in tmp_path.iterdir()} == {f"mc_{k}.png" for k in drawn}


def test_a_small_run_stays_in_this_process(board, monkeypatch):
    """Below MIN_VARIANTS_PER_WORKER variants a worker costs more than it saves (its start-up
    and the columns' transfer): jobs=2 runs in this process, with the same numbers."""
    def no_pool(*args, **kwargs):
        raise AssertionError("a process pool was started")

    n = montecarlo.MIN_VARIANTS_PER_WORKER * 2 - 1  # one worker's worth: in-process
    monkeypatch.setattr(montecarlo, "ProcessPoolExecutor", no_pool)
    a = run_montecarlo(board, n, seed=3, jobs=2, outputs="trip,pulse")
    monkeypatch.undo()
    b = run_montecarlo(board, n, seed=3, outputs="trip,pulse")
    np.testing.assert_array_equal(a.columns["trip_temp_c"], b.columns["trip_temp_c"])
