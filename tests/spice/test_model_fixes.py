"""The model fixes of issue 12, as properties over the valid parameter space: the FET's series
resistance, the 555's supply dependence, the motor's published figures and design rules."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.blocks import fet_inverter as fetb
from reflexsim.blocks import motor as motb
from reflexsim.blocks import timer555 as t555
from reflexsim.race import run_race


@st.composite
def fets(draw):
    vth = draw(st.floats(0.8, 3.0))
    vref = draw(st.floats(max(3.0, vth + 0.5), 20.0))
    rref = draw(st.floats(0.05, 100.0))
    rs = draw(st.floats(0.0, 0.95)) * rref
    return fetb.FetInverterParams(vgs_th_v=vth, rds_on_ref_ohm=rref, rds_on_ref_vgs_v=vref,
                                  r_series_ohm=rs)


@settings(max_examples=200, deadline=None)
@given(p=fets(), vgs=st.floats(0.0, 20.0), vds=st.floats(0.0, 30.0))
def test_fet_current_is_continuous_monotonic_and_matches_its_resistance(p, vgs, vds):
    i = fetb.drain_current_a(vgs, vds, p)
    assert i >= 0.0
    # monotonic in V_DS, and no jump at the linear/saturation boundary
    assert fetb.drain_current_a(vgs, vds * 1.001 + 1e-9, p) >= i * (1 - 1e-12)
    arr = fetb.drain_current_a(np.array([vgs]), np.array([vds]), p)[0]
    assert arr == pytest.approx(i, rel=1e-12, abs=1e-300)
    if vgs > p.vgs_th_v + 0.1:
        small = 1e-6 * (vgs - p.vgs_th_v)
        r = small / fetb.drain_current_a(vgs, small, p)
        assert r == pytest.approx(fetb.rds_on_ohm(vgs, p), rel=1e-4)


def test_fet_defaults_reproduce_both_datasheet_points():
    p = fetb.FetInverterParams()
    assert fetb.rds_on_ohm(10.0, p) == pytest.approx(1.2, rel=1e-9)
    assert fetb.rds_on_ohm(4.5, p) == pytest.approx(1.8, rel=0.01)  # 1.8 ohm typ at 4.5 V


@settings(max_examples=200, deadline=None)
@given(vcc=st.floats(4.5, 16.0), s=st.floats(-0.01, 0.01), vref=st.floats(4.5, 16.0))
def test_555_pulse_follows_the_supply_coefficient(vcc, s, vref):
    p = t555.Timer555Params(supply_v=vcc, pulse_supply_coeff_per_v=s, pulse_ref_supply_v=vref)
    assert vcc / 3 < t555.threshold_level_v(p) < vcc
    rc = p.r_timing_ohm * p.c_timing_f
    assert t555.pulse_width_s(p) == pytest.approx(math.log(3) * rc * (1 + s * (vcc - vref)),
                                                  rel=1e-12)


def test_motor_defaults_reproduce_the_published_12v_figures():
    p = motb.MotorParams()
    w, i = motb.steady_state(12.0, 0.0, p.tau_coulomb_n_m, p)
    assert w / p.gear_ratio * 60 / (2 * math.pi) == pytest.approx(450.0, rel=0.01)
    assert i == pytest.approx(0.08, rel=0.01)
    stall = (p.k_v_s_per_rad * 12.0 / p.r_ohm - p.tau_coulomb_n_m) * p.gear_ratio \
        * p.gear_efficiency
    assert stall == pytest.approx(0.0980665, rel=0.01)  # 1.0 kg*cm


@settings(max_examples=100, deadline=None)
@given(i0=st.floats(0.0, 5.0), dur=st.floats(1e-4, 1.0))
def test_design_rules_on_a_stalled_constant_current(i0, dur):
    p = motb.MotorParams()
    t = np.linspace(0.0, dur, 101)
    rules = {r.rule: r for r in motb.design_rules(t, np.full_like(t, i0), np.zeros_like(t), p)}
    assert rules["peak current"].value == pytest.approx(i0)
    assert rules["winding I2t heating"].value == pytest.approx(
        i0 * i0 * p.r_ohm * dur / p.winding_heat_capacity_j_per_k, rel=1e-9)
    torque = max(p.k_v_s_per_rad * i0 - p.tau_coulomb_n_m, 0.0) * p.gear_ratio \
        * p.gear_efficiency
    assert rules["gearbox torque"].value == pytest.approx(torque, rel=1e-12, abs=1e-15)
    assert rules["gearbox torque"].exceeded == (torque > p.gearbox_torque_limit_n_m)


def test_the_race_reports_the_30v_overdrive_against_the_motor_limits():
    d = run_race().to_dict()
    rules = {r["rule"]: r for r in d["design_rules"]}
    # 30 V over 16.6 ohm: about 2.4x the 12 V stall current, outside every published figure
    assert rules["peak current vs published 12 V stall"]["value"] / 0.75 == pytest.approx(
        2.4, abs=0.05)
    assert rules["peak current vs published 12 V stall"]["exceeded"]
    # stalled against the open end stop during the pulse: above the 2 kg*cm gearbox limit
    assert rules["gearbox torque"]["exceeded"]
    assert not rules["winding I2t heating"]["exceeded"]
