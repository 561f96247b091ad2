"""Monte Carlo: determinism by seed and agreement with analytic propagation."""

from __future__ import annotations

import json
import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import norm

from reflexsim.blocks.timer555 import pulse_width_s
from reflexsim.cli import main
from reflexsim.montecarlo import CHUNK, MonteCarloSpec, load_spec, run_montecarlo, write_csv
from reflexsim.params import ParameterError
from reflexsim.tune import pot_to_trip_c

N = 40_000
#: Acceptance band in standard errors: a correct estimator falls outside ±4 SE with
#: probability 6e-5, and the seeds are fixed, so the test is deterministic anyway.
N_SE = 4.0

ZERO = dict(r25_tol=0.0, beta_tol=0.0, r_fixed_tol=0.0, offset_tol_v=0.0, pot_tol=0.0,
            r_timing_tol=0.0, c_timing_tol=0.0)


def test_same_seed_same_numbers_any_jobs(board):
    n = 2 * CHUNK + 123  # three chunks
    a = run_montecarlo(board, n, seed=7)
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
    with pytest.raises(ParameterError, match="unknown key"):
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
