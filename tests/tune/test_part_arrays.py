"""The part modules' physics functions on array-valued parameters (how the vectorised engine
and the Monte Carlo call them) give each variant what its own validated parameters give."""

from __future__ import annotations

from dataclasses import fields
from types import SimpleNamespace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.blocks import fet_inverter as fet
from reflexsim.blocks import thermistor as ntc

N = 8


def _arrays(parts) -> SimpleNamespace:
    """One namespace whose fields are the per-variant arrays of ``parts``."""
    names = [f.name for f in fields(parts[0])]
    return SimpleNamespace(**{k: (np.array([getattr(p, k) for p in parts])
                                  if isinstance(getattr(parts[0], k), float)
                                  else getattr(parts[0], k)) for k in names})


_fet = st.builds(
    lambda vth, r_ref, frac, vref, rpu, c: fet.FetInverterParams(
        vgs_th_v=vth, rds_on_ref_ohm=r_ref, rds_on_ref_vgs_v=vref,
        r_series_ohm=frac * r_ref, pullup_ohm=rpu, load_c_f=c),
    st.floats(0.8, 3.0), st.floats(0.05, 100.0), st.floats(0.0, 0.99), st.floats(3.1, 20.0),
    st.floats(10.0, 1e6), st.floats(1e-12, 1e-6))


@settings(max_examples=60, deadline=None)
@given(st.lists(_fet, min_size=N, max_size=N),
       st.lists(st.floats(-1.0, 15.0), min_size=N, max_size=N),
       st.lists(st.floats(-1.0, 6.0), min_size=N, max_size=N))
def test_fet_laws_on_array_parameters(parts, vgs, vds):
    arr = _arrays(parts)
    vgs, vds = np.array(vgs), np.array(vds)
    i_arr = fet.drain_current_a(vgs, vds, arr)
    dv_arr = fet.drain_dvdt(vds, vgs, 5.0, arr)
    r_arr = fet.rds_on_ohm(vgs, arr)
    a_arr, b_arr = fet.drain_flow(vgs, 5.0, arr)
    for j, p in enumerate(parts):
        assert i_arr[j] == fet.drain_current_a(float(vgs[j]), float(vds[j]), p)
        assert dv_arr[j] == fet.drain_dvdt(float(vds[j]), float(vgs[j]), 5.0, p)
        assert r_arr[j] == fet.rds_on_ohm(float(vgs[j]), p)
        assert (a_arr[j], b_arr[j]) == fet.drain_flow(float(vgs[j]), 5.0, p)


_sh = st.builds(lambda c: ntc.ThermistorParams(model="steinhart-hart", sh_c=c),
                st.sampled_from([0.0, 9.764908e-08, 5e-8, 1.2e-7]))


@settings(max_examples=40, deadline=None)
@given(st.lists(_sh, min_size=N, max_size=N),
       st.lists(st.floats(-40.0, 150.0), min_size=N, max_size=N))
def test_steinhart_hart_on_array_parameters(parts, temps):
    """Mixed C = 0 (the two-term fit) and C > 0 variants in one call."""
    arr = _arrays(parts)
    temps = np.array(temps)
    r_arr = ntc.ntc_resistance_ohm(temps, arr)
    t_back = ntc.ntc_temperature_c(r_arr, arr)
    for j, p in enumerate(parts):
        assert r_arr[j] == float(ntc.ntc_resistance_ohm(temps[j], p))
    # The inverse maps back: dT/d(ln R) = T²(B + 3C ln²R) ≈ 40 K, and the cubic's two cube
    # roots cancel to ~1e-13 in ln R: a few 1e-12 K; 1e-10 K leaves the margin.
    np.testing.assert_allclose(t_back, temps, rtol=0, atol=1e-10)
