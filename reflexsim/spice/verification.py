"""Solver verification: the behavioural engine against ngspice on the *same equations*.

The netlists under ``netlists/lib/`` are the behavioural models transcribed into B-sources
(state machines for the comparator and the bridge); running them in ngspice checks the exact
engine's closed forms, root finding and event handling against an independent integrator. It
does not validate a model against a real part: that is :mod:`reflexsim.spice.validate`.

Every check is a named metric with a tolerance justified next to its constant. Times are
compared as *delays after their cause* (a crossing, a trigger edge, the contact), so a 1 %
tolerance means 1 % of the quantity the model predicts, not of an arbitrary clock origin.
Waveforms are compared by their RMS difference over the peak-to-peak range of the behavioural
waveform (:func:`~reflexsim.spice.metrics.nrms_error`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..blocks import comparator as cmpb
from ..blocks import fet_inverter as fetb
from ..blocks import gripper as gripb
from ..blocks import hbridge as hbb
from ..blocks import motor as motb
from ..blocks import thermal as thb
from ..blocks import thermistor as ntcb
from ..blocks import timer555 as t555
from ..params import BoardParams, with_value
from . import run_netlist
from .board_check import board_checks
from .checks import Check, Overlay, Report
from .metrics import crossing_time, nrms_error, rel_error

__all__ = ["Check", "Overlay", "run_verification", "PART_CHECKS", "TOL",
           "KIND", "DESCRIPTION"]

#: What this comparison is (the JSON's ``kind``), and what it proves.
KIND = "solver-verification"
DESCRIPTION = ("the behavioural engine against ngspice on the same equations (B-source "
               "transcriptions of the models): verifies the solver, does not validate a model")

#: Tolerances (relative, dimensionless) and why they are as tight as they are.
TOL = {
    # Delay after a crossing: both sides integrate the same overdrive charge; the netlist's
    # smoothing (1 uV gate, 0.2 % timer threshold, 0.1 ns latch) costs < 0.02 %; measured
    # errors are <= 0.02 % at reltol 1e-4.
    "comparator.delay": 0.002,
    # 10-90 % output edges: the same RC in both; the netlist's 0.1 ns latch is ~0.5 % of the
    # 13.6 ns fall; the 2.2 us rise is exact to the solver.
    "comparator.fall_edge": 0.01,
    "comparator.rise_edge": 0.001,
    # 555 pulse widths: same RC and thresholds; the THRESH gate is 10 uV wide (~1e-5 s of
    # 0.24 s) -> far below the 1 % target; 0.1 % leaves room for the solver's step.
    "timer555.pulse": 0.001,
    # Trigger/reset to output 50 %: 100 ns edges in both; latch (0.1 ns) and the 10 ns PWL
    # input edge of the testbench shift the ~35 ns delay by ~1 ns.
    "timer555.edge_delay": 0.05,
    # Turn-off: the pull-up charges the drain C in both (same RC once the FET is off);
    # measured ~2e-6 with the testbench's 0.25 ns max step.
    "fet.turn_off": 1e-4,
    # Turn-on: both are a level-1 channel behind the same series resistance under the same
    # gate edge (behavioural: reflexsim.blocks.fet_inverter.drain_current_a); the netlist's
    # 0.25 ns max step on the ~54 ns delay leaves ~6e-5 (measured).
    "fet.turn_on": 1e-4,
    # Divider: identical closed forms (Beta or Steinhart-Hart) and an RC analog of the lag;
    # the solver's reltol (1e-3 on a 1 s exponential) is what remains (measured ~1e-5).
    "divider.waveform": 1e-4,
    "divider.crossing": 1e-4,
    # Bridge levels: same Thevenin source into the same R-L load.
    "hbridge.level": 0.002,
    # PWM averages/waveforms: identical sources and delays; the smoothed diodes (a few mV of
    # 31.6 V) and the solver remain (measured 2e-5 on averages, 1e-4 NRMS).
    "hbridge.pwm": 0.001,
    "hbridge.waveform": 0.002,
    # Motor: Coulomb friction smoothed over 0.1 rad/s (of ~8000 rad/s) and the brake-to-stop
    # stick; same ODE otherwise (measured 3e-4 on the current).
    "motor.waveform": 0.002,
    # Whole board times after the contact: the target 1 %.
    "board.time": 0.01,
}


def _rel(block: str, metric: str, b: float, s: float, tol_key: str, unit: str) -> Check:
    return Check(block, metric, float(b), float(s), rel_error(b, s), TOL[tol_key], unit)


def _exp_time(v0: float, v_inf: float, level: float, tau: float) -> float:
    """Time for a first-order approach from v0 to v_inf to reach ``level``."""
    return tau * math.log((v0 - v_inf) / (level - v_inf))


# --------------------------------------------------------------------------- comparator

def _comparator(board: BoardParams):
    p, vs = board.comparator, board.supply.logic_v
    a_on, b_on = cmpb.output_flow(True, vs, p)
    a_off, _ = cmpb.output_flow(False, vs, p)
    v_lo, tau_f, tau_r = -b_on / a_on, -1.0 / a_on, -1.0 / a_off
    fall50 = _exp_time(vs, v_lo, vs / 2, tau_f)
    rise50 = _exp_time(v_lo, vs, vs / 2, tau_r)
    checks: list[Check] = []
    overlays: list[Overlay] = []
    # slow ramp (the testbench default: 1 V/s) through trip and release
    ramp = dict(tb_d0=-0.05, tb_t1=1e-3, tb_rise=0.1, tb_d1=0.05, tb_t2=0.15, tb_fall=0.1,
                tb_d2=-0.05, tb_stop=0.3, tb_max_step=1e-3)
    tr = run_netlist("comparator", board, ramp)
    rate = 0.1 / 0.1
    big_tau = 1e3  # a ramp is the small-t limit of V_f (1 - exp(-t/tau)) with V_f/tau = rate
    x_trip = 1e-3 + 0.05 / rate
    x_rel = 0.15 + (0.05 + p.hysteresis_v) / rate
    d_trip = cmpb.response_delay_s(rate * big_tau, big_tau, p) + fall50
    d_rel = cmpb.response_delay_s(rate * big_tau, big_tau, p) + rise50
    s_trip = crossing_time(tr.t_s, tr["out"], vs / 2, rising=False) - x_trip
    s_rel = crossing_time(tr.t_s, tr["out"], vs / 2, rising=True) - x_rel
    checks.append(_rel("comparator", "slow-ramp trip delay (1 V/s)", d_trip, s_trip,
                       "comparator.delay", "s"))
    checks.append(_rel("comparator", "slow-ramp release delay (1 V/s)", d_rel, s_rel,
                       "comparator.delay", "s"))
    # steps: 5 mV trip with 100 mV release, and the reverse
    for od_trip, od_rel in ((5e-3, 0.1), (0.1, 5e-3)):
        stim = dict(tb_d0=-0.01, tb_t1=1e-6, tb_rise=1e-9, tb_d1=od_trip, tb_t2=20e-6,
                    tb_fall=1e-9, tb_d2=-(p.hysteresis_v + od_rel), tb_stop=40e-6,
                    tb_max_step=10e-9)
        tr = run_netlist("comparator", board, stim)
        x1 = 1e-6 + 1e-9 * 0.01 / (0.01 + od_trip)
        x2 = 20e-6 + 1e-9 * (od_trip + p.hysteresis_v) / (od_trip + p.hysteresis_v + od_rel)
        b1 = cmpb.response_delay_s(od_trip, 0.0, p) + fall50
        b2 = cmpb.response_delay_s(od_rel, 0.0, p) + rise50
        s1 = crossing_time(tr.t_s, tr["out"], vs / 2, rising=False) - x1
        s2 = crossing_time(tr.t_s, tr["out"], vs / 2, rising=True) - x2
        checks.append(_rel("comparator", f"step trip delay ({od_trip * 1e3:g} mV)", b1, s1,
                           "comparator.delay", "s"))
        checks.append(_rel("comparator", f"step release delay ({od_rel * 1e3:g} mV)", b2, s2,
                           "comparator.delay", "s"))
        if od_trip == 0.1:
            y = tr["out"]
            sw = vs - v_lo
            t90 = crossing_time(tr.t_s, y, v_lo + 0.9 * sw, rising=False)
            t10 = crossing_time(tr.t_s, y, v_lo + 0.1 * sw, rising=False)
            checks.append(_rel("comparator", "output fall 90-10 %", tau_f * math.log(9),
                               t10 - t90, "comparator.fall_edge", "s"))
            r10 = crossing_time(tr.t_s, y, v_lo + 0.1 * sw, rising=True)
            r90 = crossing_time(tr.t_s, y, v_lo + 0.9 * sw, rising=True)
            checks.append(_rel("comparator", "output rise 10-90 %", tau_r * math.log(9),
                               r90 - r10, "comparator.rise_edge", "s"))
    return checks, overlays


# --------------------------------------------------------------------------- 555

def _timer555(board: BoardParams):
    p = board.timer555
    vcc = p.supply_v
    v_hi, v_lo = t555.output_level_v(True, p), t555.output_level_v(False, p)
    rise50 = _exp_time(v_lo, v_hi, vcc / 2, t555.output_tau_s(True, p))
    fall50 = _exp_time(v_hi, v_lo, vcc / 2, t555.output_tau_s(False, p))
    edge = 10e-9
    stim = dict(tb_trig_on=0.01, tb_trig_off=0.011, tb_trig2_on=0.4, tb_trig2_off=0.6,
                tb_rst_on=0.5, tb_rst_off=0.51, tb_edge=edge, tb_stop=1.0, tb_max_step=1e-3)
    tr = run_netlist("ne555", board, stim)
    t, out = tr.t_s, tr["out"]
    s_fire = crossing_time(t, out, vcc / 2, True)
    s_end = crossing_time(t, out, vcc / 2, False)
    s_fire2 = crossing_time(t, out, vcc / 2, True, after_s=0.3)
    s_reset = crossing_time(t, out, vcc / 2, False, after_s=0.45)
    s_refire = crossing_time(t, out, vcc / 2, True, after_s=0.45)
    s_end3 = crossing_time(t, out, vcc / 2, False, after_s=0.52)
    v_start = vcc * p.r_discharge_ohm / (p.r_timing_ohm + p.r_discharge_ohm)
    trig_x = edge * (1 - 1 / 3)  # PWL from VCC to 0: crosses VCC/3 after 2/3 of the edge
    rst_fall_x = edge * (1 - p.v_reset_th_v / vcc)
    rst_rise_x = edge * p.v_reset_th_v / vcc
    width = t555.pulse_width_s(p, v_start)
    checks = [
        _rel("timer555", "trigger to Q rise (50 %)", trig_x + rise50, s_fire - 0.01,
             "timer555.edge_delay", "s"),
        _rel("timer555", "monostable pulse (50 % to 50 %)", width + fall50 - rise50,
             s_end - s_fire, "timer555.pulse", "s"),
        _rel("timer555", "RESET low to Q fall (50 %)", rst_fall_x + fall50, s_reset - 0.5,
             "timer555.edge_delay", "s"),
        _rel("timer555", "re-fire on RESET release, TRIG low (50 %)", rst_rise_x + rise50,
             s_refire - 0.51, "timer555.edge_delay", "s"),
        _rel("timer555", "re-fired pulse (50 % to 50 %)", width + fall50 - rise50,
             s_end3 - s_refire, "timer555.pulse", "s"),
        _rel("timer555", "second trigger (held low) to Q rise", trig_x + rise50,
             s_fire2 - 0.4, "timer555.edge_delay", "s"),
    ]
    # behavioural capacitor waveform of the first pulse, for the overlay
    a_c, b_c = t555.capacitor_flow(False, p)
    tb = np.linspace(0.01, 0.01 + width, 400)
    vb = -b_c / a_c + (v_start + b_c / a_c) * np.exp(a_c * (tb - 0.01))
    overlays = [Overlay("timer555", "v_cap", "V", tb, vb, t, tr["cap"])]
    return checks, overlays


# --------------------------------------------------------------------------- FET inverter

def _fet(board: BoardParams):
    from scipy.integrate import solve_ivp

    p, tp = board.fet, board.timer555
    vdd = board.supply.logic_v
    v_hi, v_lo = t555.output_level_v(True, tp), t555.output_level_v(False, tp)
    t_on, t_off = 1e-6, 6e-6
    tr = run_netlist("fet_inverter", board, dict(tb_t_on=t_on, tb_t_off=t_off, tb_stop=12e-6,
                                                  tb_max_step=0.25e-9))
    tau_r, tau_f = t555.output_tau_s(True, tp), t555.output_tau_s(False, tp)

    def vgs(t: float) -> float:
        if t < t_on:
            return v_lo
        if t < t_off:
            return v_hi + (v_lo - v_hi) * math.exp(-(t - t_on) / tau_r)
        v_at = v_hi + (v_lo - v_hi) * math.exp(-(t_off - t_on) / tau_r)
        return v_lo + (v_at - v_lo) * math.exp(-(t - t_off) / tau_f)

    def rhs(t, y):
        return [float(fetb.drain_dvdt(y[0], vgs(t), vdd, p))]

    def half(t, y):
        return y[0] - vdd / 2

    # the 50 % crossings are root-found on the integrator's interpolant (events), not read
    # off the 1 ns output grid: the turn-on edge is a few ns steep
    sol = solve_ivp(rhs, (0.0, 12e-6), [vdd], method="LSODA", rtol=1e-10, atol=1e-10,
                    max_step=1e-9, events=half)
    tb, yb = sol.t, sol.y[0]
    tg_on, tg_off = t_on, t_off  # delays from the gate drive's step (both start there)
    b_fall = float(sol.t_events[0][0]) - tg_on
    b_rise = float(sol.t_events[0][1]) - tg_off
    s_fall = crossing_time(tr.t_s, tr["qbar"], vdd / 2, False) - tg_on
    s_rise = crossing_time(tr.t_s, tr["qbar"], vdd / 2, True) - tg_off
    checks = [
        _rel("fet_inverter", "gate step to drain fall 50 %", b_fall, s_fall, "fet.turn_on", "s"),
        _rel("fet_inverter", "gate step to drain rise 50 %", b_rise, s_rise, "fet.turn_off", "s"),
    ]
    return checks, [Overlay("fet_inverter", "v_qbar", "V", tb, yb, tr.t_s, tr["qbar"])]


# --------------------------------------------------------------------------- divider

def _divider(board: BoardParams):
    s, th = board.scenario, board.thermal
    vs, ib = board.supply.logic_v, board.comparator.bias_current_a
    checks, overlays = [], []
    for model in ("beta", "steinhart-hart"):
        b = replace(board, thermistor=replace(board.thermistor, model=model),
                    thermal=replace(th, self_heating=False))
        tr = run_netlist("ntc_divider", b, dict(tb_max_step=5e-3, tb_stop_s=s.duration_s))
        t = tr.t_s
        temp = np.where(t <= s.contact_s, s.ambient_c,
                        s.object_temp_c + (s.ambient_c - s.object_temp_c)
                        * np.exp(-np.clip(t - s.contact_s, 0, None) / th.tau_contact_s))
        vb = ntcb.divider_voltage_v(temp, vs, ib, b.thermistor)
        err = nrms_error(t, vb, t, tr["div"], 0.0, s.duration_s)
        checks.append(Check("divider", f"v_div waveform NRMS ({model})", 0.0, err, err,
                            TOL["divider.waveform"], "1"))
        v_trip = cmpb.trip_threshold_v(vs, board.comparator)
        t_lvl = float(ntcb.divider_temperature_c(v_trip, vs, ib, b.thermistor))
        b_x = thb.crossing_delay_s(s.ambient_c, s.object_temp_c, th.tau_contact_s, t_lvl)
        s_x = crossing_time(t, tr["div"], v_trip, True) - s.contact_s
        checks.append(_rel("divider", f"contact to trip level ({model})", b_x, s_x,
                           "divider.crossing", "s"))
        if model == "beta":
            overlays.append(Overlay("divider", "v_div", "V", t, vb, t, tr["div"]))
    return checks, overlays


# --------------------------------------------------------------------------- H-bridge

def _bridge_reference(board: BoardParams, t: np.ndarray, stim: dict) -> np.ndarray:
    """Behavioural R-L load current on the testbench's command sequence (exact per step)."""
    hp, mp, lp = board.hbridge, board.motor, board.supply
    vm, r_l, l_h = lp.motor_v, mp.r_ohm, mp.l_h
    duty, period = board.brain.drive_duty, 1.0 / board.brain.pwm_hz
    tpd = hp.t_prop_s

    def state_at(tt: float) -> hbb.BridgeState:
        tt -= tpd
        q = stim["tb_q_on"] < tt < stim["tb_q_off"]
        cmd1 = tt < stim["tb_coast_on"]
        cmd2 = cmd1
        if tt >= stim["tb_pwm_on"]:
            ph = ((tt - stim["tb_pwm_on"]) % period) / period
            cmd2 = cmd1 and ph < 1.0 - duty
        in1, in2 = hbb.override_mux(cmd1, cmd2, q, not q, hp)
        return hbb.bridge_state(in1, in2)

    i = np.zeros_like(t)
    for k in range(1, t.size):
        dt = t[k] - t[k - 1]
        st = state_at(0.5 * (t[k] + t[k - 1]))
        if st == "coast":
            if i[k - 1] == 0.0:
                continue
            v = -math.copysign(vm + 2 * hp.v_diode_v, i[k - 1])
            r = r_l
        else:
            v, r = hbb.drive_source(st, vm, hp)
            r = r + r_l
        i_inf = v / r
        nxt = i_inf + (i[k - 1] - i_inf) * math.exp(-dt * r / l_h)
        if st == "coast" and nxt * i[k - 1] <= 0.0:
            nxt = 0.0
        i[k] = nxt
    return i


def _hbridge(board: BoardParams):
    checks, overlays = [], []
    period = 1.0 / board.brain.pwm_hz
    stim = dict(tb_q_on=1e-3, tb_q_off=3e-3, tb_pwm_on=4e-3, tb_coast_on=4e-3 + 10 * period,
                tb_stop=4e-3 + 12 * period, tb_max_step=2e-6)
    for style in ("mosfet", "l298"):
        b = replace(board, hbridge=replace(board.hbridge, style=style))
        tr = run_netlist("hbridge", b, stim)
        t = np.linspace(0.0, stim["tb_stop"], 200001)
        ib = _bridge_reference(b, t, stim)
        mp = b.motor
        v_src, r_src = hbb.drive_source("forward", b.supply.motor_v, b.hbridge)
        v_ovr = v_src * mp.r_ohm / (mp.r_ohm + r_src)
        m = (tr.t_s > stim["tb_q_off"] - 0.5e-3) & (tr.t_s < stim["tb_q_off"])
        s_ovr = float(np.mean(tr["vmot"][m]))
        checks.append(_rel("hbridge", f"override output voltage ({style})", v_ovr, s_ovr,
                           "hbridge.level", "V"))
        t0, t1 = stim["tb_pwm_on"] + 4 * period, stim["tb_pwm_on"] + 9 * period
        mb = (t >= t0) & (t < t1)
        b_iavg = float(np.mean(ib[mb]))
        grid = np.linspace(t0, t1, 50001)
        s_iavg = float(np.mean(np.interp(grid, tr.t_s, tr["i(vsense)"])))
        s_vavg = float(np.mean(np.interp(grid, tr.t_s, tr["vmot"])))
        # behavioural average terminal voltage = R i_avg (the inductor averages to 0)
        checks.append(_rel("hbridge", f"PWM mean current ({style})", b_iavg, s_iavg,
                           "hbridge.pwm", "A"))
        checks.append(_rel("hbridge", f"PWM mean output voltage ({style})",
                           mp.r_ohm * b_iavg, s_vavg, "hbridge.pwm", "V"))
        err = nrms_error(t, ib, tr.t_s, tr["i(vsense)"], 0.0, stim["tb_stop"])
        checks.append(Check("hbridge", f"load current NRMS: override, PWM, coast ({style})",
                            0.0, err, err, TOL["hbridge.waveform"], "1"))
        if style == "mosfet":
            overlays.append(Overlay("hbridge", "i_load", "A", t, ib, tr.t_s, tr["i(vsense)"]))
    return checks, overlays


# --------------------------------------------------------------------------- motor

def _affine_path(a: np.ndarray, b: np.ndarray, x0: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """Exact solution of ``x' = A x + b`` from ``x0`` at the offsets ``dt`` (shape (n, 3))."""
    from scipy.linalg import expm

    m = np.zeros((4, 4))
    m[:3, :3], m[:3, 3] = a, b
    return np.array([(expm(m * d) @ np.append(x0, 1.0))[:3] for d in dt])


def _motor_reference(board: BoardParams, t_on: float, t_off: float, t_stop: float):
    """Behavioural motor: drive, then brake until the shaft stops (then it sticks), exactly."""
    from scipy.optimize import brentq

    mp, gp = board.motor, board.gripper
    r_s, v_on = board.hbridge.r_on_ohm, board.supply.motor_v
    jt, tc = gripb.shaft_inertia_kg_m2(gp, mp), gripb.shaft_coulomb_n_m(gp, mp)
    ts = [np.linspace(0.0, t_on, 50)]
    xs = [np.zeros((50, 3))]
    a, b = motb.motor_flow("source", v_on, r_s, 1, jt, tc, mp)
    dt = np.linspace(0.0, t_off - t_on, 2000)
    path = _affine_path(a, b, np.zeros(3), dt)
    ts.append(t_on + dt)
    xs.append(path)
    a, b = motb.motor_flow("source", 0.0, r_s, 1, jt, tc, mp)
    x_off = path[-1]
    horizon = t_stop - t_off

    def omega(d: float) -> float:
        return float(_affine_path(a, b, x_off, np.array([d]))[0, 1])

    t_stick = horizon
    if omega(horizon) < 0.0:
        t_stick = brentq(omega, 0.0, horizon, xtol=1e-12)
    dt = np.linspace(0.0, t_stick, 2000)
    path = _affine_path(a, b, x_off, dt)
    ts.append(t_off + dt)
    xs.append(path)
    if t_stick < horizon:
        a0, b0 = motb.motor_flow("source", 0.0, r_s, 0, jt, tc, mp)
        x0 = path[-1].copy()
        x0[1] = 0.0
        dt = np.linspace(0.0, horizon - t_stick, 500)
        ts.append(t_off + t_stick + dt)
        xs.append(_affine_path(a0, b0, x0, dt))
    return np.concatenate(ts), np.concatenate(xs).T


def _motor(board: BoardParams):
    mp, gp = board.motor, board.gripper
    t_on, t_off, t_stop = 1e-3, 21e-3, 50e-3
    tr = run_netlist("motor", board, dict(tb_v=board.supply.motor_v, tb_t_on=t_on,
                                          tb_t_off=t_off, tb_stop=t_stop, tb_max_step=20e-6))
    tb, xb = _motor_reference(board, t_on, t_off, t_stop)
    checks = []
    e_i = nrms_error(tb, xb[0], tr.t_s, tr["i(vi)"], 0.0, t_stop)
    e_w = nrms_error(tb, xb[1], tr.t_s, tr["w"], 0.0, t_stop)
    checks.append(Check("motor", "current waveform NRMS (30 V step, brake)", 0.0, e_i, e_i,
                        TOL["motor.waveform"], "1"))
    checks.append(Check("motor", "speed waveform NRMS (30 V step, brake)", 0.0, e_w, e_w,
                        TOL["motor.waveform"], "1"))
    gap_b = board.scenario.object_width_m + gripb.gap_per_rad_m(gp, mp) * xb[2]
    e_g = nrms_error(tb, gap_b, tr.t_s, tr["gap"], 0.0, t_stop)
    checks.append(Check("motor", "finger gap waveform NRMS", 0.0, e_g, e_g,
                        TOL["motor.waveform"], "1"))
    return checks, [Overlay("motor", "i_motor", "A", tb, xb[0], tr.t_s, tr["i(vi)"]),
                    Overlay("motor", "omega_shaft", "rad/s", tb, xb[1], tr.t_s, tr["w"])]


#: Part checks by block name, in report order.
PART_CHECKS: dict[str, Callable[[BoardParams], tuple[list, list]]] = {
    "comparator": _comparator,
    "timer555": _timer555,
    "fet_inverter": _fet,
    "divider": _divider,
    "hbridge": _hbridge,
    "motor": _motor,
}


#: Simulated window (s) of the waveform and board checks: holds the default race with margin.
VERIFY_WINDOW_S = 1.5


def run_verification(board: BoardParams | None = None, *, board_level: bool = True,
                     blocks: tuple[str, ...] | None = None) -> Report:
    """Solver verification of every part (and the whole board) on ``board`` (defaults)."""

    board = board or BoardParams()
    # Both sides simulate one fixed window (a cap far past the outcome would only make
    # ngspice integrate a quiet board).
    board = with_value(board, "scenario.duration_s",
                       min(board.scenario.duration_s, VERIFY_WINDOW_S))
    checks: list[Check] = []
    overlays: list[Overlay] = []
    for name, fn in PART_CHECKS.items():
        if blocks is not None and name not in blocks:
            continue
        c, o = fn(board)
        checks += c
        overlays += o
    if board_level and (blocks is None or "board" in blocks):
        c, o = board_checks(board)
        checks += c
        overlays += o
    return Report(tuple(checks), tuple(overlays), KIND, DESCRIPTION)
