"""The part modules are the one place the NTC and 2N7000 laws live: the subcircuits take their
parameters (``spice_params``) and expressions from them through the template, and ngspice,
run on a grid of operating points, gives what the Python law gives to solver precision.

Solver verification: the netlists evaluate the same equations (that is the point), so this
proves the plumbing and ngspice's DC solution, not the models (see ``test_validate.py``).
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from reflexsim.blocks import fet_inverter as fet
from reflexsim.blocks import thermistor as ntc
from reflexsim.blocks.fet_inverter import FetInverterParams
from reflexsim.params import BoardParams, with_value
from reflexsim.spice import render, run_cli
from reflexsim.spice.template import LAWS, PART_PARAMS, fill_parts, stale_shipped
from reflexsim.validation import ParameterError

#: Divider node: the same closed form in double precision on both sides, and a DC solution
#: linear in the node (two Newton iterations, reltol 1e-12): measured 2e-15.
DIV_REL_TOL = 1e-13
#: ngspice accepts a node once its last Newton step is below reltol·|v| + vntol (the
#: testbenches' .options).
SPICE_RELTOL, SPICE_VNTOL = 1e-12, 1e-15
#: NTC power V_ntc²/R (a node in W), per point: that acceptance, with the cancellation of
#: V_ntc = V_s − V_div (×(1 + 2 V_div/V_ntc) on V_ntc²) where the NTC is hot or small against
#: the fixed resistor; twice it (measured at most 0.95 of the bound over random parts).
POWER_MARGIN = 2.0
#: Steinhart–Hart: the netlist's four Newton steps on ln R against the closed-form cubic root
#: (< 1e-12 in ln R by the .sub's own bound; measured 1e-14 on the divider).
SH_REL_TOL = 1e-12
#: Drain current, per point: the internal drain node behind rs is accepted within
#: reltol·|v| + vntol, which moves the metered current by reltol·|I| + vntol·(g + 1/rs)
#: (g ≤ β·V_ov, the channel's largest conductance; no node when rs = 0); four times that,
#: plus the level-1 model's reverse-biased drain-bulk junction, which leaks its
#: IS = 1e-14 A (ngspice's default) at every point, on or off (gmin is 1e-18 S here;
#: measured 1.01e-14 A).
FET_MARGIN = 4.0
FET_LEAK_A = 2e-14
#: One grid sweep takes milliseconds; a run this long has stopped converging (s).
FET_RUN_TIMEOUT_S = 60.0


def _ntc_grid(board: BoardParams):
    tr = run_cli(render("ntc_law", board), "ntc_law.cir", sweep=True)
    assert tr.t_s.size == 191  # -40 .. 150 °C in 1 K steps
    return tr


def _check_ntc(board: BoardParams, div_tol: float) -> None:
    tr = _ntc_grid(board)
    vs, ib, p = board.supply.logic_v, board.comparator.bias_current_a, board.thermistor
    np.testing.assert_allclose(tr["tbead"], tr.t_s, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr["div"], ntc.divider_voltage_v(tr.t_s, vs, ib, p),
                               rtol=div_tol, atol=0)
    v_div = tr["div"]
    p_py = ntc.ntc_power_w(tr.t_s, vs, ib, p)
    bound = SPICE_RELTOL * (1.0 + 2.0 * v_div / (vs - v_div)) * p_py + SPICE_VNTOL
    assert np.all(np.abs(tr["pntc"] - p_py) <= POWER_MARGIN * bound)


def test_ntc_subcircuit_is_the_python_law_on_a_grid():
    _check_ntc(BoardParams(), DIV_REL_TOL)
    _check_ntc(with_value(BoardParams(), "thermistor.model", "steinhart-hart"), SH_REL_TOL)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(r25=st.floats(1e3, 1e6), beta=st.floats(2000.0, 6000.0), rf=st.floats(1e3, 1e6),
       vs=st.floats(4.5, 5.5))
def test_ntc_subcircuit_follows_the_part_anywhere(r25, beta, rf, vs):
    b = BoardParams()
    for name, v in (("thermistor.r25_ohm", r25), ("thermistor.beta_k", beta),
                    ("thermistor.r_fixed_ohm", rf), ("supply.logic_v", vs)):
        b = with_value(b, name, v)
    _check_ntc(b, DIV_REL_TOL)


def _abstol_a(board: BoardParams) -> float:
    """The testbench's current tolerance (A): 1e-15, or the rounding of a current through
    the series resistance (eps·V_supply/rs) where that is larger. Below it ngspice's Newton
    iteration cannot settle (at rs = 0.5 mΩ it ran for minutes); the bound adds it."""
    rs = board.fet.r_series_ohm
    floor = sys.float_info.epsilon * board.supply.logic_v / rs if rs > 0 else 0.0
    return max(1e-15, floor)


def _check_fet(board: BoardParams) -> None:
    abstol = _abstol_a(board)
    tr = run_cli(render("fet_law", board, {"tb_abstol": abstol}), "fet_law.cir", sweep=True,
                 timeout_s=FET_RUN_TIMEOUT_S)
    assert tr.t_s.size == 41 * 41
    i_py = fet.drain_current_a(tr["g"], tr["d"], board.fet)
    on = i_py > 0
    assert on.sum() > 400 and (~on).sum() > 100  # both regions really on the grid
    p = board.fet
    g_node = fet.beta_a_per_v2(p) * np.maximum(tr["g"] - p.vgs_th_v, 0.0) + (
        1.0 / p.r_series_ohm if p.r_series_ohm > 0 else 0.0)
    bound = FET_MARGIN * (SPICE_RELTOL * np.abs(i_py) + g_node * SPICE_VNTOL + abstol) \
        + FET_LEAK_A
    assert np.all(np.abs(tr["i(vm)"] - i_py) <= bound)


def test_fet_subcircuit_is_the_python_law_on_a_grid():
    _check_fet(BoardParams())


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vth=st.floats(0.8, 3.0), r_ref=st.floats(0.5, 20.0),
       rs_frac=st.just(0.0) | st.floats(1e-3, 0.95), vref=st.floats(4.5, 20.0))
@example(vth=2.00001, r_ref=0.5, rs_frac=1e-3, vref=18.902815400290518)  # ran for minutes
def test_fet_subcircuit_follows_the_part_anywhere(vth, r_ref, rs_frac, vref):
    p = FetInverterParams(vgs_th_v=vth, rds_on_ref_ohm=r_ref, rds_on_ref_vgs_v=vref,
                          r_series_ohm=rs_frac * r_ref)
    _check_fet(replace(BoardParams(), fet=p))


def test_shipped_netlists_hold_the_part_modules_text():
    """Every marked ``params:`` list and ``.func`` body in the shipped files is what the part
    modules give for the default board (regenerate with ``stale_shipped(write=True)``)."""
    assert stale_shipped() == []
    text = render("reflex_board", BoardParams())
    assert "KP={kp}" in text and f"kp={fet.beta_a_per_v2(BoardParams().fet)!r}" in text
    assert "{" + ntc.spice_beta_expression("t") + "}" in text
    # The kelvin offset only where the part module wrote it (the laws' text).
    assert text.count("273.15") == 2
    # A board value reaches every instance and the subcircuit's defaults.
    b = with_value(BoardParams(), "thermistor.r25_ohm", 47e3)
    assert render("reflex_board", b).count("r25=47000.0") == 2


def test_unknown_markers_are_refused():
    with pytest.raises(ParameterError, match="netlist part"):
        fill_parts("* @part nosuch\nX1 a b SUB params: x=1\n", BoardParams())
    with pytest.raises(ParameterError, match="netlist law"):
        fill_parts("* @law nosuch.law\n.func f(t) {1}\n")
    assert set(PART_PARAMS) == {"thermistor", "fet"} and len(LAWS) == 3
    assert math.isfinite(sum(PART_PARAMS["fet"](BoardParams().fet).values()))
