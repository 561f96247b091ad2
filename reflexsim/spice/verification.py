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
from ..errors import SimulationError
from ..params import BoardParams
from . import run_netlist
from .board_check import (
    BOARD_HORIZON_S,
    MIN_WINDOW_S,
    SETTLE_TAUS,
    board_checks,
    divider_scale_v,
)
from .checks import Check, Overlay, Report, not_applicable
from .metrics import crossing_time, nrms_error, rel_error
from .stimuli import comparator_steps, fet_schedule, motor_schedule, timer555_schedule

__all__ = ["Check", "Overlay", "run_verification", "PART_CHECKS", "TOL",
           "KIND", "DESCRIPTION", "timer555_schedule", "fet_schedule",
           "motor_schedule", "comparator_steps"]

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
    # (the falling ramp ends 50 mV past the release level, whatever the hysteresis)
    d2 = -(p.hysteresis_v + 0.05)
    ramp = dict(tb_d0=-0.05, tb_t1=1e-3, tb_rise=0.1, tb_d1=0.05, tb_t2=0.15,
                tb_fall=0.05 - d2, tb_d2=d2, tb_stop=0.15 + (0.05 - d2) + 0.03,
                tb_max_step=1e-3)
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
        stim = comparator_steps(board, od_trip, od_rel)
        t_1, t_2 = stim["tb_t1"], stim["tb_t2"]
        tr = run_netlist("comparator", board, stim)
        x1 = t_1 + 1e-9 * 0.01 / (0.01 + od_trip)
        x2 = t_2 + 1e-9 * (od_trip + p.hysteresis_v) / (od_trip + p.hysteresis_v + od_rel)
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
    v_start = vcc * p.r_discharge_ohm / (p.r_timing_ohm + p.r_discharge_ohm)
    stim = timer555_schedule(p, v_start)
    edge = stim["tb_edge"]
    tr = run_netlist("ne555", board, stim)
    t, out = tr.t_s, tr["out"]
    on, on2 = stim["tb_trig_on"], stim["tb_trig2_on"]
    r_on, r_off = stim["tb_rst_on"], stim["tb_rst_off"]
    width = t555.pulse_width_s(p, v_start)
    s_fire = crossing_time(t, out, vcc / 2, True)
    s_end = crossing_time(t, out, vcc / 2, False)
    s_fire2 = crossing_time(t, out, vcc / 2, True, after_s=0.5 * (on + width + on2))
    s_reset = crossing_time(t, out, vcc / 2, False, after_s=0.5 * (on2 + r_on))
    s_refire = crossing_time(t, out, vcc / 2, True, after_s=r_on)
    s_end3 = crossing_time(t, out, vcc / 2, False, after_s=r_off + 0.05 * width)
    trig_x = edge * (1 - 1 / 3)  # PWL from VCC to 0: crosses VCC/3 after 2/3 of the edge
    rst_fall_x = edge * (1 - p.v_reset_th_v / vcc)
    rst_rise_x = edge * p.v_reset_th_v / vcc
    checks = [
        _rel("timer555", "trigger to Q rise (50 %)", trig_x + rise50, s_fire - on,
             "timer555.edge_delay", "s"),
        _rel("timer555", "monostable pulse (50 % to 50 %)", width + fall50 - rise50,
             s_end - s_fire, "timer555.pulse", "s"),
        _rel("timer555", "RESET low to Q fall (50 %)", rst_fall_x + fall50, s_reset - r_on,
             "timer555.edge_delay", "s"),
        _rel("timer555", "re-fire on RESET release, TRIG low (50 %)", rst_rise_x + rise50,
             s_refire - r_off, "timer555.edge_delay", "s"),
        _rel("timer555", "re-fired pulse (50 % to 50 %)", width + fall50 - rise50,
             s_end3 - s_refire, "timer555.pulse", "s"),
        _rel("timer555", "second trigger (held low) to Q rise", trig_x + rise50,
             s_fire2 - on2, "timer555.edge_delay", "s"),
    ]
    # behavioural capacitor waveform of the first pulse, for the overlay
    a_c, b_c = t555.capacitor_flow(False, p)
    tb = np.linspace(on, on + width, 400)
    vb = -b_c / a_c + (v_start + b_c / a_c) * np.exp(a_c * (tb - on))
    overlays = [Overlay("timer555", "v_cap", "V", tb, vb, t, tr["cap"])]
    return checks, overlays


# --------------------------------------------------------------------------- FET inverter

def _fet(board: BoardParams):
    from scipy.integrate import solve_ivp

    p, tp = board.fet, board.timer555
    vdd = board.supply.logic_v
    v_hi, v_lo = t555.output_level_v(True, tp), t555.output_level_v(False, tp)
    sched = fet_schedule(board)
    t_on, t_off, t_stop = sched["tb_t_on"], sched["tb_t_off"], sched["tb_stop"]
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
    # off the output grid: the turn-on edge is a few ns steep (1 ns steps at the default)
    sol = solve_ivp(rhs, (0.0, t_stop), [vdd], method="LSODA", rtol=1e-10, atol=1e-10,
                    max_step=t_stop / 12000.0, events=half)
    tb, yb = sol.t, sol.y[0]
    ev = list(sol.t_events[0])
    b_fall = float(ev[0]) - t_on if ev else math.nan
    b_rise = float(ev[1]) - t_off if len(ev) > 1 else math.nan
    # ngspice's step: 1/216 of the faster edge's delay (0.25 ns of the default's 54 ns)
    delays = [d for d in (b_fall, b_rise) if math.isfinite(d) and d > 0]
    step = min(delays) / 216.0 if delays else t_stop / 48000.0
    tr = run_netlist("fet_inverter", board, dict(sched, tb_max_step=step))
    s_fall = crossing_time(tr.t_s, tr["qbar"], vdd / 2, False) - t_on
    s_rise = crossing_time(tr.t_s, tr["qbar"], vdd / 2, True) - t_off
    checks = []
    for label, b, s_, key in (("gate step to drain fall 50 %", b_fall, s_fall, "fet.turn_on"),
                              ("gate step to drain rise 50 %", b_rise, s_rise, "fet.turn_off")):
        if math.isnan(b) and math.isnan(s_):
            lo_b, lo_s = float(np.min(yb)), float(np.min(tr["qbar"]))
            checks.append(not_applicable(
                "fet_inverter", label, lo_b, lo_s, TOL[key], "V",
                f"neither drain crosses VDD/2: it pulls down only to {lo_b:.3g} V "
                f"(ngspice: {lo_s:.3g} V), above {vdd / 2:.3g} V"))
        else:
            checks.append(_rel("fet_inverter", label, b, s_, key, "s"))
    return checks, [Overlay("fet_inverter", "v_qbar", "V", tb, yb, tr.t_s, tr["qbar"])]


# --------------------------------------------------------------------------- divider

def _divider_window_s(board: BoardParams, t_lvl: float) -> float:
    """The divider testbench's window (s): past the trip-level crossing by 20 % (and 0.1 s),
    or ``SETTLE_TAUS`` contact time constants when the bead never reaches it."""
    s, th = board.scenario, board.thermal
    b_x = thb.crossing_delay_s(s.ambient_c, s.object_temp_c, th.tau_contact_s, t_lvl)
    rest = 1.2 * b_x + 0.1 if math.isfinite(b_x) else SETTLE_TAUS * th.tau_contact_s
    return float(min(BOARD_HORIZON_S, max(MIN_WINDOW_S, s.contact_s + rest)))


def _divider_na(b: BoardParams, label: str, model: str, temp: np.ndarray, tr, v_trip: float,
                t_lvl: float, stop: float) -> Check | None:
    """The crossing check's n/a record when neither side crosses the trip level, each with
    its own figures (``None`` if they disagree: then the check fails)."""
    s = b.scenario
    tol = TOL["divider.crossing"]
    if t_lvl <= s.ambient_c and tr["div"][0] >= v_trip:
        # this R-T form puts the trip level at or below the ambient: no rising crossing
        return not_applicable(
            "divider", label, t_lvl, float(tr["tbead"][0]), tol, "degC",
            f"neither crosses: this {model} form puts the trip level at {t_lvl:.2f} degC, "
            f"at or below the {s.ambient_c:.2f} degC ambient (ngspice: the divider starts "
            f"at {float(tr['div'][0]):.4g} V, above the {v_trip:.4g} V trip)")
    b_max, s_max = float(np.max(temp)), float(np.max(tr["tbead"]))
    if max(b_max, s_max) < t_lvl:
        return not_applicable(
            "divider", label, b_max, s_max, tol, "degC",
            f"neither reaches the trip level: the bead settles at {s.object_temp_c:.2f} degC "
            f"(ngspice: {s_max:.2f} degC by {stop:g} s), below the {t_lvl:.2f} degC "
            f"({model}) the trip needs")
    return None


def _divider(board: BoardParams):
    s, th = board.scenario, board.thermal
    vs, ib = board.supply.logic_v, board.comparator.bias_current_a
    v_trip = cmpb.trip_threshold_v(vs, board.comparator)
    checks, overlays = [], []
    for model in ("beta", "steinhart-hart"):
        b = replace(board, thermistor=replace(board.thermistor, model=model),
                    thermal=replace(th, self_heating=False))
        t_lvl = float(ntcb.divider_temperature_c(v_trip, vs, ib, b.thermistor))
        stop = _divider_window_s(b, t_lvl)
        # the step bounds the solver's error on the contact exponential (~tau/200) and on
        # the crossing's interpolation (1/100 of the delay: a very hot object trips at once)
        b_x = thb.crossing_delay_s(s.ambient_c, s.object_temp_c, th.tau_contact_s, t_lvl)
        step = min(5e-3, th.tau_contact_s / 200.0,
                   b_x / 100.0 if math.isfinite(b_x) else math.inf)
        tr = run_netlist("ntc_divider", b, dict(tb_max_step=step, tb_stop_s=stop))
        t = tr.t_s
        temp = np.where(t <= s.contact_s, s.ambient_c,
                        s.object_temp_c + (s.ambient_c - s.object_temp_c)
                        * np.exp(-np.clip(t - s.contact_s, 0, None) / th.tau_contact_s))
        vb = ntcb.divider_voltage_v(temp, vs, ib, b.thermistor)
        err = nrms_error(t, vb, t, tr["div"], 0.0, stop, scale=divider_scale_v(b))
        checks.append(Check("divider", f"v_div waveform NRMS ({model})", 0.0, err, err,
                            TOL["divider.waveform"], "1"))
        s_x = crossing_time(t, tr["div"], v_trip, True) - s.contact_s
        label = f"contact to trip level ({model})"
        if not math.isfinite(b_x) and math.isnan(s_x):
            na = _divider_na(b, label, model, temp, tr, v_trip, t_lvl, stop)
            if na is not None:
                checks.append(na)
                continue
        checks.append(_rel("divider", label, b_x, s_x, "divider.crossing", "s"))
        if model == "beta":
            overlays.append(Overlay("divider", "v_div", "V", t, vb, t, tr["div"]))
    return checks, overlays


# --------------------------------------------------------------------------- H-bridge

def _bridge_reference(board: BoardParams, t: np.ndarray, stim: dict) -> np.ndarray:
    """Behavioural R-L load current on the testbench's command sequence (exact per step)."""
    hp, mp, lp = board.hbridge, board.motor, board.supply
    vm, r_l, l_h = lp.motor_v, mp.r_ohm, mp.l_h
    duty, period = board.brain.drive_duty, 1.0 / board.brain.pwm_hz
    tpd = hbb.propagation_delay_s(hp)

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
            # the brake is piecewise affine in the current (its diode), driven states one piece
            pieces = hbb.drive_segments(st, vm, hp)
            _, _, v, r = pieces[hbb.segment_at(pieces, i[k - 1])]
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
    # the override lasts ten load time constants (the level is read at its end) and at
    # least the default's 2 ms, on either bridge style (the L298's is the slower load)
    mp = board.motor
    r_min = min(seg.r_series for style in ("mosfet", "l298") for seg in hbb.drive_segments(
        "forward", board.supply.motor_v, replace(board.hbridge, style=style)))
    tau = mp.l_h / (mp.r_ohm + r_min)
    hold = max(2e-3, 10.0 * tau)
    q_off = 1e-3 + hold
    stim = dict(tb_q_on=1e-3, tb_q_off=q_off, tb_pwm_on=q_off + 1e-3,
                tb_coast_on=q_off + 1e-3 + 10 * period, tb_stop=q_off + 1e-3 + 12 * period,
                tb_max_step=min(2e-6, period / 500.0))
    for style in ("mosfet", "l298"):
        b = replace(board, hbridge=replace(board.hbridge, style=style))
        tr = run_netlist("hbridge", b, stim)
        t = np.linspace(0.0, stim["tb_stop"], 200001)
        ib = _bridge_reference(b, t, stim)
        mp = b.motor
        # the settled override current on the bridge's pieces (the L298's floor below its knee)
        v_ovr = mp.r_ohm * hbb.load_current_a(
            hbb.drive_segments("forward", b.supply.motor_v, b.hbridge), mp.r_ohm)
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


def _edge_grid(span: float, tau_e: float) -> np.ndarray:
    """Offsets (s) over ``[0, span]``: 2000 even ones, and 400 geometric ones from a
    thousandth of the electrical time constant, so the current's edge is sampled finely
    however fast the winding is."""
    even = np.linspace(0.0, span, 2000)
    if span <= 0.0:
        return even
    geo = np.geomspace(min(1e-3 * tau_e, span), span, 400)
    return np.unique(np.concatenate((even, geo)))


#: Phases of motion and rest the braked motor reference follows at most (an underdamped
#: winding turns the shaft back a few times before it sticks).
MOTOR_REFERENCE_PHASES = 200


def _motor_reference(board: BoardParams, t_on: float, t_off: float, t_stop: float):
    """Behavioural motor, exactly: driven (after it breaks away), then braked, its shaft
    coming to rest and, while the winding's torque passes the Coulomb friction, turning on
    or back."""
    from scipy.optimize import brentq

    mp, gp = board.motor, board.gripper
    r_s, v_on = board.hbridge.r_on_ohm, board.supply.motor_v
    jt, tc = gripb.shaft_inertia_kg_m2(gp, mp), gripb.shaft_coulomb_n_m(gp, mp)
    ts = [np.linspace(0.0, t_on, 50)]
    xs = [np.zeros((50, 3))]
    # the shaft sticks until the winding's torque k i passes the Coulomb friction (near a
    # stall that takes a noticeable part of the drive), then turns
    a_s, b_s = motb.motor_flow("source", v_on, r_s, 0, jt, tc, mp)
    drive = t_off - t_on

    def excess(d: float) -> float:
        return float(mp.k_v_s_per_rad * _affine_path(a_s, b_s, np.zeros(3),
                                                     np.array([d]))[0, 0] - tc)

    t_break = 0.0
    if excess(0.0) < 0.0:
        t_break = brentq(excess, 0.0, drive, xtol=1e-14) if excess(drive) > 0.0 else drive
    x_b = np.zeros(3)
    if t_break > 0.0:
        dt = _edge_grid(t_break, mp.l_h / (mp.r_ohm + r_s))
        path = _affine_path(a_s, b_s, np.zeros(3), dt)
        ts.append(t_on + dt)
        xs.append(path)
        x_b = path[-1].copy()
    a, b = motb.motor_flow("source", v_on, r_s, 1 if t_break < drive else 0, jt, tc, mp)
    dt = _edge_grid(drive - t_break, mp.l_h / (mp.r_ohm + r_s))
    path = _affine_path(a, b, x_b, dt)
    ts.append(t_on + t_break + dt)
    xs.append(path)
    # Braked: the speed reaches zero, where the winding's torque k i either passes the
    # friction (an underdamped winding: the shaft turns back) or not (it sticks); at rest it
    # breaks away again once k i passes the friction.
    k, tau_e = mp.k_v_s_per_rad, mp.l_h / (mp.r_ohm + r_s)
    x, d, t = path[-1].copy(), 1 if t_break < drive else 0, 0.0
    horizon = t_stop - t_off

    def margin(x0: np.ndarray, d: int, a, b, dt: np.ndarray) -> np.ndarray:
        p = _affine_path(a, b, x0, dt)
        return d * p[:, 1] if d else tc - np.abs(k * p[:, 0])

    for _ in range(MOTOR_REFERENCE_PHASES):
        a, b = motb.motor_flow("source", 0.0, r_s, d, jt, tc, mp)
        dt = _edge_grid(horizon - t, tau_e)
        g = margin(x, d, a, b, dt)
        hit = np.flatnonzero(g[1:] <= 0.0)
        if hit.size == 0:
            ts.append(t_off + t + dt)
            xs.append(_affine_path(a, b, x, dt))
            break
        j = int(hit[0]) + 1
        root = brentq(lambda u, x=x, d=d, a=a, b=b: float(margin(x, d, a, b,
                                                                np.array([u]))[0]),
                      dt[j - 1], dt[j], xtol=1e-12)
        seg = np.append(dt[dt < root], root)
        p = _affine_path(a, b, x, seg)
        ts.append(t_off + t + seg)
        xs.append(p)
        x, t = p[-1].copy(), t + root
        torque = k * x[0]
        if d:
            x[1] = 0.0
            d = int(np.sign(torque)) if abs(torque) > tc else 0
        else:
            d = int(np.sign(torque))
    else:
        raise SimulationError("motor", t_off + t, "the braked motor reference changed between "
                              f"motion and rest more than {MOTOR_REFERENCE_PHASES} times")
    return np.concatenate(ts), np.concatenate(xs).T


def _motor(board: BoardParams):
    mp, gp = board.motor, board.gripper
    sched = motor_schedule(board)
    t_on, t_off, t_stop = sched["tb_t_on"], sched["tb_t_off"], sched["tb_stop"]
    tr = run_netlist("motor", board, dict(sched, tb_v=board.supply.motor_v))
    tb, xb = _motor_reference(board, t_on, t_off, t_stop)
    checks = []
    # natural sizes where a waveform may barely move (a motor that cannot break away):
    # the winding's current at the drive voltage, and the shaft's no-load speed
    i_scale = board.supply.motor_v / (mp.r_ohm + board.hbridge.r_on_ohm)
    w_scale = board.supply.motor_v / mp.k_v_s_per_rad
    e_i = nrms_error(tb, xb[0], tr.t_s, tr["i(vi)"], 0.0, t_stop, scale=0.01 * i_scale)
    step = f"{board.supply.motor_v:g} V step, brake"
    e_w = nrms_error(tb, xb[1], tr.t_s, tr["w"], 0.0, t_stop, scale=0.01 * w_scale)
    checks.append(Check("motor", f"current waveform NRMS ({step})", 0.0, e_i, e_i,
                        TOL["motor.waveform"], "1"))
    checks.append(Check("motor", f"speed waveform NRMS ({step})", 0.0, e_w, e_w,
                        TOL["motor.waveform"], "1"))
    gap_b = board.scenario.object_width_m + gripb.gap_per_rad_m(gp, mp) * xb[2]
    # the gap's natural size is the release clearance (the distance that decides the
    # outcome): a motor that cannot break away creeps in the netlist (its Coulomb friction is
    # smoothed over 0.1 rad/s) by about a micron, 1e-4 of it
    e_g = nrms_error(tb, gap_b, tr.t_s, tr["gap"], 0.0, t_stop,
                     scale=board.scenario.release_clearance_m)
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


#: Shortest simulated window (s) of the divider and board checks (they follow the
#: parameters beyond it: :func:`reflexsim.spice.board_check.board_window_s`).
VERIFY_WINDOW_S = MIN_WINDOW_S


def run_verification(board: BoardParams | None = None, *, board_level: bool = True,
                     blocks: tuple[str, ...] | None = None) -> Report:
    """Solver verification of every part (and the whole board) on ``board`` (defaults)."""

    board = board or BoardParams()
    # Each check sets its own window from the parameters (the scenario's duration_s only
    # caps it), so a slow contact or a long pulse is never cut off.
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
