"""The running motor's fast closed forms (grid-free Newton from the asymptote, the current's
peak and ∫i² dt in closed form) against the general grid-bracketed refinement and composite
Gauss–Legendre quadrature of :mod:`reflexsim.vector_motor`, over the motor's parameter space.

Both sides evaluate the same 2×2 closed form, so this is solver verification: it proves the
root finding and the integrals, not the motor model (``test_vector.py`` checks that against
the scalar engine and an independent ODE solve).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from reflexsim import vector, vector_motor
from reflexsim.params import BoardParams
from reflexsim.vector import reflex_batch

#: Event times and currents: both sides converge Newton iterations on the same θ(t) to a few
#: ulp (measured 2e-16); 1e-13 leaves room for the rounding of θ's terms.
TIME_REL_TOL = 1e-13
#: ∫i² dt: the 8-node × 22-interval Gauss–Legendre rule's own error (measured ≤ 3e-12 over
#: this space); the closed form is exact to rounding.
ENERGY_REL_TOL = 1e-10
TIMES = ("t_release_s", "t_stop_open_s", "release_latency_s", "i_peak_run_a",
         "i_peak_overdrive_a")
ENERGY = ("winding_energy_j", "winding_rise_k")

N_VARIANTS = 6


def _variants(lo: float, hi: float):
    return st.lists(st.floats(lo, hi, allow_nan=False), min_size=N_VARIANTS,
                    max_size=N_VARIANTS)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(r=_variants(5.0, 40.0), k=_variants(1.5e-3, 6e-3), l_h=_variants(1e-4, 1.2e-3),
       vs=_variants(12.0, 36.0), pot=_variants(0.6, 0.7))
def test_fast_motor_matches_general_refinement(r, k, l_h, vs, pot):
    board = BoardParams()
    over = {"motor.r_ohm": np.array(r), "motor.k_v_s_per_rad": np.array(k),
            "motor.l_h": np.array(l_h), "supply.motor_v": np.array(vs),
            "comparator.pot_ratio": np.array(pot)}
    seen: list[bool] = []

    class Spy(vector_motor.Running):
        def __init__(self, *args):
            super().__init__(*args)
            seen.append(self.fast)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(vector, "Running", Spy)
        fast = reflex_batch(board, over)
    # Only batches with real modes take the fast path (complex ones always go the general
    # way, checked in test_vector.py); every variant must reach the override.
    assume(seen == [True] and np.isfinite(fast["t_forward_s"]).all())
    with pytest.MonkeyPatch.context() as mp:
        # No separation is enough: the general path for every variant.
        mp.setattr(vector_motor, "SEPARATION_MIN", np.inf)
        general = reflex_batch(board, over)
    for key in TIMES + ENERGY + ("overdrive_s",):
        f, g = fast[key], general[key]
        np.testing.assert_array_equal(np.isfinite(f), np.isfinite(g), err_msg=key)
        tol = ENERGY_REL_TOL if key in ENERGY else TIME_REL_TOL
        m = np.isfinite(g)
        np.testing.assert_allclose(f[m], g[m], rtol=tol, atol=0, err_msg=key)
    for key in ("nan_reason", "rule_pulse_short", "rule_current", "rule_heating"):
        np.testing.assert_array_equal(fast[key], general[key], err_msg=key)


def test_default_motor_takes_the_fast_path():
    """The usual overdamped motor has real, well separated modes (λ₂/λ₁ ≈ 290)."""
    a = np.array([[[-16.5e3, -3.0], [3.0e3, -3.0]]])  # [i, ω] of the order of the board's
    run = vector_motor.Running(a, np.array([[3e4, -1e2]]), np.array([[0.05, 0.0]]))
    assert run.real and run.fast
    under = vector_motor.Running(np.array([[[-10.0, -3.0], [3e3, -1.0]]]),
                                 np.array([[3e4, -1e2]]), np.array([[0.05, 0.0]]))
    assert not under.real and not under.fast
