"""Validation: every part model against references it was not written from.

References (none of them is derived from the behavioural blocks):

- device-level netlists (``netlists/device/``): a transistor-level NE555 and LM393, and a
  level-3 2N7000 card fitted to the datasheet's curves; or the user's own vendor models
  (:mod:`.vendor`) for the same parts;
- the H-bridge of each style in discrete transistors (``netlists/device/hbridge_discrete.sub``)
  with the datasheets' on-resistances and saturation drops;
- published data tables (``netlists/data/``): the NTCLE100E3103's R–T curve and the Pololu
  #5215 motor's 12 V figures.

Each check reports the error in its own unit (``%`` for relative errors, ``K`` for
temperatures) against a tolerance justified in one line (:data:`TOL`).
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from ..blocks import comparator as cmpb
from ..blocks import fet_inverter as fetb
from ..blocks import hbridge as hbb
from ..blocks import motor as motb
from ..blocks import thermistor as ntcb
from ..blocks import timer555 as t555
from ..params import BoardParams
from . import devices
from .checks import Overlay, Report, status_of
from .devices import ReferenceModel, shipped_reference
from .template import NETLIST_DIR

__all__ = ["ValidationCheck", "run_validation", "TOL",
           "VENDOR_TOL", "read_ntc_table", "read_motor_table", "KG_CM_N_M",
           "REFERENCE_PARTS", "reference_part"]

KG_CM_N_M = 0.0980665  # one kg·cm in N·m

#: Tolerance per check: (value in the error's unit, unit, one-line physical justification).
TOL: dict[str, tuple[float, str, str]] = {
    "ne555.pulse": (3.0, "%", "NE555 timing error: 1 % typ, 3 % max initial accuracy "
                              "(datasheet), so a model within 3 % is inside the part's spread"),
    "lm393.delay": (30.0, "%", "the datasheet gives typical response times only, no limits; "
                               "30 % separates a wrong law from curve-reading spread"),
    "fet.rds_on": (25.0, "%", "R_DS(on) spreads from 1.2 typ to 5 ohm max at 10 V; 25 % keeps "
                              "the inverter's drain edges within their timing budget"),
    "ntc.table": (0.3, "K", "below the 0.5 K that the NTCLE100E3's tightest R25 class "
                            "(+-2 %) already allows at 40 C"),
    "ntc.beta_wide": (1.0, "K", "the Beta form is exact only at its 25/85 C anchors; 1 K bounds "
                                "its curvature error over 0-100 C (Steinhart-Hart: 0.3 K)"),
    "hbridge.current": (5.0, "%", "a 0.7 V drop error (half the L298's 1.8-3.2 V spread at "
                                  "1 A) is 2.5 % of the 28 V across the winding"),
    "hbridge.drop_l298": (0.7, "V", "L298 total drop at 1 A spans 1.8-3.2 V (min-max): 0.7 V "
                                    "is half that spread"),
    "hbridge.drop_mosfet": (25.0, "%", "DRV8871 R_DS(on) rises ~40 % from 25 to 125 C; 25 % "
                                       "is the 25 C figure's headroom"),
    "hbridge.coast": (5.0, "%", "the free-wheel diodes' V_F (0.7-1.2 V) moves the 31.6 V clamp "
                                "by 2 %; 5 % bounds it"),
    "motor.figure": (10.0, "%", "Pololu publishes typical figures without spread; 10 % is "
                                "within the unit-to-unit spread of small brushed motors"),
}

#: Vendor models: the same quantities, but the vendor's model has its own fit and corner.
VENDOR_TOL: dict[str, tuple[float, str, str]] = {
    "ne555.pulse": (3.0, "%", "NE555 initial accuracy 3 % max: a vendor model must agree "
                              "within the part's own spread"),
    "lm393.delay": (30.0, "%", "vendor macro-models fit the typical response curves only; "
                               "their delay law differs by tens of percent between vendors"),
    "fet.rds_on": (25.0, "%", "vendor 2N7000 cards differ in R_DS(on) at low drive; 25 % is "
                              "inside the datasheet's typ-to-max spread"),
}


@dataclass(frozen=True, slots=True)
class ValidationCheck:
    """One validated metric: the behavioural value against an independent reference.

    ``error`` and ``tolerance`` are in ``unit`` (``%`` for relative errors).
    """

    part: str
    metric: str
    reference: str
    behavioural: float
    value_ref: float
    error: float
    tolerance: float
    unit: str
    why: str
    #: Why the check cannot apply at these parameters, or ``None``.
    na_reason: str | None = None
    #: The parameters the check ran with where they are not the user's (a reference part's
    #: own, :func:`reference_part`), or ``None`` when it ran with the user's.
    validated_with: str | None = None

    @property
    def passed(self) -> bool:
        """Within the tolerance (``False`` for a check that does not apply)."""
        return (self.na_reason is None and math.isfinite(self.error)
                and abs(self.error) <= self.tolerance)

    @property
    def status(self) -> str:
        """``"pass"``, ``"fail"`` or ``"n/a"``."""
        return status_of(self)

    def to_dict(self) -> dict:
        d = {"part": self.part, "metric": self.metric, "reference": self.reference,
             "behavioural": self.behavioural, "value_ref": self.value_ref,
             "error": self.error, "tolerance": self.tolerance, "unit": self.unit,
             "pass": self.passed, "status": self.status,
             "validated_with": self.validated_with or "your parameters"}
        if self.na_reason is not None:
            d["reason"] = self.na_reason
        return d


def _rel(part: str, metric: str, ref: str, b: float, r: float, key: str,
         tol: dict) -> ValidationCheck:
    value, unit, why = tol[key]
    err = 100.0 * (b - r) / abs(r) if r != 0 and math.isfinite(r) else math.inf
    return ValidationCheck(part, metric, ref, float(b), float(r), float(err), value, unit, why)


# --------------------------------------------------------------------------- reference parts

#: The references that are one specific part's published data: (parameter section, the
#: fields that say *which* part it is (catalogue figures: a thermistor's R25 and B25/85, a
#: gearmotor's ratio and winding), the fields taken from that part when those differ, its
#: name). The project's defaults are that part's. Fit parameters of the same part (the
#: Steinhart-Hart coefficients of a 10 kOhm B 3977 bead, a gear efficiency) stay the user's:
#: a wrong fit of the right part must fail. The device-level references (NE555, LM393,
#: 2N7000, the bridges) are the board's own parts: checked with the user's values always
#: (another part of the kind: bring its vendor model, ``--model``).
REFERENCE_PARTS: dict[str, tuple[str, tuple[str, ...], tuple[str, ...], str]] = {
    "ntc": ("thermistor", ("r25_ohm", "beta_k"), ("r25_ohm", "beta_k", "sh_a", "sh_b", "sh_c"),
            "Vishay NTCLE100E3103"),
    "motor": ("motor", ("r_ohm", "gear_ratio"),
              ("r_ohm", "k_v_s_per_rad", "tau_coulomb_n_m", "gear_ratio", "gear_efficiency"),
              "Pololu #5215"),
}


def reference_part(board: BoardParams, part: str) -> tuple[BoardParams, str | None]:
    """``board`` with ``part``'s fields set to the reference part's own values when the
    user's part is another one (its catalogue figures differ), and a note saying so
    (``None`` when the user's part is the reference part).

    A check against one part's published data can only validate the model *form* with that
    part's parameters; comparing another part's parameters with it would measure the
    difference between two parts, not the model's error.
    """
    section, identity, taken, label = REFERENCE_PARTS[part]
    mine = getattr(board, section)
    ref = type(mine)()
    if all(getattr(mine, n) == getattr(ref, n) for n in identity):
        return board, None
    differ = [n for n in taken if getattr(mine, n) != getattr(ref, n)]
    swapped = replace(board, **{section: replace(mine, **{n: getattr(ref, n) for n in differ})})
    yours = ", ".join(f"{section}.{n}={getattr(mine, n):.6g} (part: {getattr(ref, n):.6g})"
                      for n in differ)
    return swapped, (f"the {label}'s own parameters, not yours: {yours}; the model form is "
                     "validated, your values are not")


def _noted(checks: list[ValidationCheck], note: str | None) -> list[ValidationCheck]:
    return checks if note is None else [replace(c, validated_with=note) for c in checks]


# --------------------------------------------------------------------------- data tables

def _rows(name: str) -> list[dict[str, str]]:
    path = NETLIST_DIR / "data" / name
    lines = [ln for ln in path.read_text(encoding="utf-8").splitlines()
             if ln.strip() and not ln.startswith("#")]
    return list(csv.DictReader(lines))


def read_ntc_table() -> tuple[np.ndarray, np.ndarray]:
    """The NTCLE100E3103's published R–T table: temperatures (°C) and resistances (Ω)."""
    rows = _rows("ntcle100e3103_rt.csv")
    return (np.array([float(r["temp_c"]) for r in rows]),
            np.array([float(r["r_ohm"]) for r in rows]))


def read_motor_table() -> dict[str, tuple[float, str, str]]:
    """The Pololu #5215's published figures: quantity → (value, unit, source)."""
    return {r["quantity"]: (float(r["value"]), r["unit"], r["source"])
            for r in _rows("pololu_5215.csv")}


def _ntc(board: BoardParams, table=None):
    """The R–T law against the NTCLE100E3103's table (with that part's parameters when the
    user's differ), or against the user's own ``table`` (:class:`~.userdata.NtcTable`) with
    the user's parameters: then only the board's own R–T form is checked."""
    if table is None:
        board, note = reference_part(board, "ntc")
        t_tab, r_tab = read_ntc_table()
        ref = "Vishay NTCLE100E3103 R-T table (netlists/data)"
        forms: tuple[ntcb.NtcModel, ...] = ("beta", "steinhart-hart")
    else:
        note, t_tab, r_tab, ref = None, table.temp_c, table.r_ohm, table.source
        forms = (board.thermistor.model,)
    span = f"{t_tab.min():g}-{t_tab.max():g} C"
    # table temperature at any resistance: cubic spline of 1/T on ln R (monotonic table)
    spline = CubicSpline(np.log(r_tab[::-1]), 1.0 / (t_tab[::-1] + ntcb.KELVIN))

    def t_table(r):
        return 1.0 / spline(np.log(r)) - ntcb.KELVIN

    checks, overlays = [], []
    vs, ib = board.supply.logic_v, board.comparator.bias_current_a
    v_trip = cmpb.trip_threshold_v(vs, board.comparator)
    for model in forms:
        p = replace(board.thermistor, model=model)
        t_model = ntcb.ntc_temperature_c(r_tab, p)
        err = t_model - t_tab
        default = " (default)" if model == board.thermistor.model else ""
        i = int(np.argmax(np.abs(err)))
        if model == "beta":
            checks.append(_abs("ntc", f"Beta{default}: worst temperature error {span} "
                                      f"(at {t_tab[i]:g} C)", ref, t_model[i], t_tab[i],
                               "ntc.beta_wide"))
        else:
            checks.append(_abs("ntc", f"Steinhart-Hart{default}: worst temperature error "
                                      f"{span} (at {t_tab[i]:g} C)", ref, t_model[i],
                               t_tab[i], "ntc.table"))
        # the board's trip temperature: the divider is exact; only the R-T law differs
        t_trip = float(ntcb.divider_temperature_c(v_trip, vs, ib, p))
        g_ntc = (v_trip * (1 / p.r_fixed_ohm + 1 / p.adc_input_ohm) - ib) / (vs - v_trip)
        r_trip = 1.0 / g_ntc if g_ntc > 0 else math.inf
        label = f"{model}{default}: board trip temperature"
        if not r_tab.min() <= r_trip <= r_tab.max():
            value, unit, why = TOL["ntc.table"]
            checks.append(ValidationCheck(
                "ntc", label, ref, t_trip, math.nan, math.nan, value, unit, why,
                na_reason=f"the trip needs R_ntc = {r_trip:.5g} ohm ({t_trip:.2f} degC by "
                          f"the model), outside the table's {r_tab.min():.5g}-"
                          f"{r_tab.max():.5g} ohm"))
        else:
            # the Beta form's own error bound holds at any trip level (it is exact only at
            # its 25/85 C anchors: 0.3 K holds near the default's 40 C trip, not at 60 C)
            checks.append(_abs("ntc", label, ref, t_trip, float(t_table(r_trip)),
                               "ntc.beta_wide" if model == "beta" else "ntc.table"))
        if model == board.thermistor.model:
            tt = np.linspace(float(t_tab.min()), float(t_tab.max()), 201)
            overlays.append(Overlay("ntc", f"R_ntc ({model})", "ohm", tt,
                                    ntcb.ntc_resistance_ohm(tt, p), t_tab, r_tab,
                                    "T [degC]"))
    return _noted(checks, note), overlays


def _abs(part: str, metric: str, ref: str, b: float, r: float, key: str) -> ValidationCheck:
    value, unit, why = TOL[key]
    return ValidationCheck(part, metric, ref, float(b), float(r), float(b - r), value, unit, why)


#: Motor figures: (quantity, metric label), in report order.
_MOTOR_METRICS = (("no_load_speed", "no-load speed at {v:g} V (rpm)"),
                  ("no_load_current", "no-load current at {v:g} V (A)"),
                  ("stall_current", "stall current at {v:g} V (A)"),
                  ("stall_torque", "stall torque at {v:g} V (kg*cm)"))


def _motor(board: BoardParams, figures=None):
    """The motor model against the Pololu #5215's figures (with that part's parameters when
    the user's differ), or against the user's own ``figures``
    (:class:`~.userdata.MotorFigures`) with the user's parameters."""
    if figures is None:
        board, note = reference_part(board, "motor")
        fig = read_motor_table()
        ref = "Pololu #5215 published 12 V figures (netlists/data)"
    else:
        note, fig, ref = None, figures.figures, figures.source
    p = board.motor
    v = fig["supply"][0]
    omega, i_nl = motb.steady_state(v, 0.0, p.tau_coulomb_n_m, p)
    rpm = omega / p.gear_ratio * 60.0 / (2.0 * math.pi)
    i_stall = v / p.r_ohm
    torque = (p.k_v_s_per_rad * i_stall - p.tau_coulomb_n_m) * p.gear_ratio * p.gear_efficiency
    model = {"no_load_speed": rpm, "no_load_current": i_nl, "stall_current": i_stall,
             "stall_torque": torque / KG_CM_N_M}
    checks = [_rel("motor", label.format(v=v), ref, model[q], fig[q][0], "motor.figure", TOL)
              for q, label in _MOTOR_METRICS if q in fig]
    # speed-torque line of the model against the published end points
    tq = np.linspace(0.0, torque, 50)
    spd = rpm * (1.0 - tq / torque)
    overlays = []
    if "stall_torque" in fig and "no_load_speed" in fig:
        overlays.append(Overlay("motor", f"output speed at {v:g} V", "rpm", tq / KG_CM_N_M,
                                spd, np.array([0.0, fig["stall_torque"][0]]),
                                np.array([fig["no_load_speed"][0], 0.0]), "torque [kg*cm]"))
    return _noted(checks, note), overlays


# --------------------------------------------------------------------------- devices

def _ne555(board: BoardParams, model: ReferenceModel, tol: dict):
    p = board.timer555
    checks, overlays = [], []
    for vcc in sorted({5.0, 9.0, p.supply_v}):  # the datasheet's two supplies and the board's
        pv = replace(p, supply_v=vcc)
        width_ref, tr = devices.ne555_pulse(model, vcc, p.r_timing_ohm, p.c_timing_f)
        v_start = vcc * p.r_discharge_ohm / (p.r_timing_ohm + p.r_discharge_ohm)
        width_b = t555.pulse_width_s(pv, v_start)
        checks.append(_rel("ne555", f"monostable pulse at VCC {vcc:g} V (s)", model.label,
                           width_b, width_ref, "ne555.pulse", tol))
        if vcc == 5.0:
            a, b = t555.capacitor_flow(False, pv)
            tb = np.linspace(0.0, width_b, 300)
            vb = -b / a + (v_start + b / a) * np.exp(a * tb)
            t_on = 10.01e-3  # the testbench's trigger edge
            overlays.append(Overlay("ne555", "v_cap (5 V)", "V", tb + t_on, vb,
                                              tr.t_s, tr["cap"]))
    return checks, overlays


def _lm393(board: BoardParams, model: ReferenceModel, tol: dict):
    # the datasheet's response-time conditions: 5.1 kOhm pull-up to 5 V, 15 pF
    p = replace(board.comparator, pullup_ohm=5.1e3, load_c_f=15e-12)
    vs = 5.0
    a_on, b_on = cmpb.output_flow(True, vs, p)
    v_lo, tau_f = -b_on / a_on, -1.0 / a_on
    fall50 = tau_f * math.log((vs - v_lo) / (vs / 2 - v_lo))
    checks, overlays = [], []
    for od in (5e-3, 20e-3, 100e-3):
        d_ref, tr = devices.lm393_delay(model, od)
        d_b = cmpb.response_delay_s(od, 0.0, p) + fall50
        fit = " [datasheet point both fit]" if od == 5e-3 and not model.vendor else ""
        checks.append(_rel("lm393", f"response time, 100 mV step, {od * 1e3:g} mV overdrive "
                                    f"(s){fit}", model.label, d_b, d_ref, "lm393.delay", tol))
        if od == 20e-3:
            tb = np.linspace(0.0, 3e-6, 400)
            t_move = cmpb.response_delay_s(od, 0.0, p)
            vb = np.where(tb < t_move, vs, v_lo + (vs - v_lo) * np.exp(-(tb - t_move) / tau_f))
            win = (tr.t_s >= 1.5e-6) & (tr.t_s <= 5e-6)  # around the input step at 2 us
            overlays.append(Overlay("lm393", "output (20 mV overdrive)", "V",
                                              tb + 2e-6, vb, tr.t_s[win], tr["out"][win]))
    return checks, overlays


#: Datasheet R_DS(on) test points (onsemi 2N7000): (V_GS, I_D); 5 V at the 4.5 V current.
FET_POINTS = ((4.5, 0.075), (5.0, 0.075), (10.0, 0.5))


def _fet_rds_behavioural(vgs: float, i_d: float, p: fetb.FetInverterParams) -> float:
    """V_DS / I_D of the behavioural FET at a forced drain current (inf if it saturates)."""
    hi = 50.0
    if fetb.drain_current_a(vgs, hi, p) < i_d:
        return math.inf
    vds = brentq(lambda v: fetb.drain_current_a(vgs, v, p) - i_d, 0.0, hi, xtol=1e-12)
    return vds / i_d


def _fet(board: BoardParams, model: ReferenceModel, tol: dict):
    p = board.fet
    checks = []
    for vgs, i_d in FET_POINTS:
        r_ref = devices.fet_rds_on(model, vgs, i_d)
        fit = " [datasheet point both fit]" if vgs != 5.0 and not model.vendor else ""
        checks.append(_rel("2n7000", f"R_DS(on) at V_GS {vgs:g} V, I_D {i_d * 1e3:g} mA "
                                     f"(ohm){fit}",
                           model.label, _fet_rds_behavioural(vgs, i_d, p), r_ref, "fet.rds_on",
                           tol))
    vg = np.linspace(3.5, 10.0, 66)
    r_sweep = devices.fet_vgs_sweep(model, 0.075, vg)
    r_b = np.array([_fet_rds_behavioural(float(v), 0.075, p) for v in vg])
    overlays = [Overlay("2n7000", "R_DS(on) at 75 mA", "ohm", vg, r_b, vg, r_sweep,
                                  "V_GS [V]")]
    return checks, overlays


def _hbridge(board: BoardParams):
    checks, overlays = [], []
    mp, vs = board.motor, board.supply.motor_v
    ref = "netlists/device/hbridge_discrete.sub"
    for style in ("mosfet", "l298"):
        hp = replace(board.hbridge, style=style)
        lo, hi = hbb.SUPPLY_RANGE_V[style]
        if not lo <= vs <= hi:
            # the other style's driver cannot run on this supply: its rows do not apply
            why_na = (f"the motor supply {vs:g} V is outside the {style} bridge's "
                      f"{lo:g}-{hi:g} V")
            coast = ("l298: coast command to zero current (s)" if style == "l298" else
                     "mosfet: coast, outputs switched to zero current (s)")
            for metric, key in ((f"{style}: override current into the winding (A)",
                                 "hbridge.current"), (coast, "hbridge.coast"),
                                (f"{style}: total drop at 1 A (V)",
                                 f"hbridge.drop_{style}")):
                value, unit, why = TOL[key]
                checks.append(ValidationCheck("hbridge", metric, ref, math.nan, math.nan,
                                              math.nan, value, unit, why, na_reason=why_na))
            continue
        # the settled current on the bridge's pieces (the L298's floor below its knee)
        i_b = hbb.load_current_a(hbb.drive_segments("forward", vs, hp), mp.r_ohm)
        i_ref, _, t_coast_ref, tr = devices.hbridge_run(style, vs, mp.r_ohm, mp.l_h)
        checks.append(_rel("hbridge", f"{style}: override current into the winding (A)", ref,
                           i_b, i_ref, "hbridge.current", TOL))
        # coast: after the bridge's propagation delay the current returns through two diodes
        # against the supply until it is zero. From the reference's own settled current: the
        # drive current's error is the row above's, and a coast from the model's current
        # would count it twice (an L298 into 9 ohm: the drop law's 3.9 % lower current alone
        # shortens the coast by 2.9 %, the coast law itself is 2.5 % short).
        v_cl = vs + 2.0 * hp.v_diode_v
        law = mp.l_h / mp.r_ohm * math.log(1.0 + mp.r_ohm * i_ref / v_cl)
        if style == "l298":
            # the discrete L298's Darlingtons have their own switching times (storage): the
            # model's delay (ST's T1) is validated with the coast law, from the command
            checks.append(_rel("hbridge", "l298: coast command to zero current (s)", ref,
                               hbb.propagation_delay_s(hp) + law, t_coast_ref,
                               "hbridge.coast", TOL))
        else:
            # the discrete MOSFET bridge's gate drivers are ideal logic (they switch where
            # the input crosses 1 V, no DRV8871 propagation delay): its coast is timed from
            # its outputs' switching, the model's from the end of its delay
            t_sw = devices.hbridge_output_switch_s(tr, vs, mp.r_ohm, mp.l_h)
            checks.append(_rel("hbridge", "mosfet: coast, outputs switched to zero current "
                                          "(s)", ref, law, t_coast_ref - t_sw,
                               "hbridge.coast", TOL))
        # the bridge's drop at about 1 A (the datasheets' test current): 30 V into 27.5 ohm
        i1, drop1, _, _ = devices.hbridge_run(style, vs, 27.5, mp.l_h)
        if style == "l298":
            value, unit, why = TOL["hbridge.drop_l298"]
            drop_b = float(hbb.l298_drop_v(i1, hp))
            checks.append(ValidationCheck("hbridge", f"l298: total drop at {i1:.3g} A (V)", ref,
                                          drop_b, drop1, drop_b - drop1, value, unit, why))
        else:
            checks.append(_rel("hbridge", f"mosfet: total drop at {i1:.3g} A (V)", ref,
                               hp.r_on_ohm * i1, drop1, "hbridge.drop_mosfet", TOL))
        if style == "l298":
            overlays.append(Overlay("hbridge", "load current (l298)", "A", tr.t_s,
                                              _rl_current(tr.t_s, i_b, mp, v_cl), tr.t_s,
                                              tr["i(vsense)"]))
    return checks, overlays


def _rl_current(t: np.ndarray, i_on: float, mp, v_clamp: float) -> np.ndarray:
    """Behavioural load current of :func:`devices.hbridge_run`'s drive-then-coast sequence."""
    tau = mp.l_h / mp.r_ohm
    t_on, t_off = 1e-3, 1e-3 + 50 * tau
    i = np.where(t < t_on, 0.0, i_on * -np.expm1(-(t - t_on) / tau))
    after = t >= t_off
    i_c = -v_clamp / mp.r_ohm + (i_on + v_clamp / mp.r_ohm) * np.exp(-(t - t_off) / tau)
    return np.where(after, np.maximum(i_c, 0.0), i)


#: Largest on-resistance (ohm) a vendor 2N7000 model may show before reflexsim calls it
#: not conducting: 200 times the datasheet's 5.3 ohm maximum at V_GS 4.5 V.
VENDOR_FET_OFF_OHM = 1e3


def _file_word(name: str) -> str:
    """A vendor model's name as a plot file's word: without reflexsim's pin-map wrapper
    prefix, and nothing but letters, digits, ``_`` and ``-`` (a subcircuit may be called
    ``LM111/UK`` or ``../x``, and plot files are named after it)."""
    from .vendor_pins import wrapper_name

    return re.sub(r"[^a-z0-9_-]", "_", name.lower().removeprefix(wrapper_name("")))


def _vendor_checks(board: BoardParams, model: ReferenceModel):
    """A vendor model's device checks; a testbench that measured nothing is one line naming
    the pin order reflexsim wired (a model wired in another order does that), not a failed
    check: an output that never crossed half the supply, a FET that does not conduct, or a
    node without a DC path (ngspice's singular matrix)."""
    from ..errors import SpiceError, VendorModelError
    from .vendor_pins import PIN_ORDER

    fix = (f"check that the subcircuit's pins are {' '.join(PIN_ORDER[model.part])} in this "
           "order, or give a pin map (FILE:NAME:PINS)")
    try:
        checks, overlays = _DEVICE_CHECKS[model.part](board, model, VENDOR_TOL)
    except SpiceError as exc:
        if "singular matrix" not in str(exc):
            raise
        node = re.search(r"check node (\S+?)[;,)]?(\s|$)", str(exc))
        at = f" ({node.group(1)})" if node else ""
        raise VendorModelError(f"{model.source}: {model.label}: ngspice finds a node without "
                               f"a DC path{at} in reflexsim's testbench; {fix}") from None
    for c in checks:
        if not math.isfinite(c.value_ref):
            raise VendorModelError(f"{model.source}: {model.label}: {c.metric}: no value, "
                                   f"the output never crossed half the supply; {fix}")
        if model.part == "2n7000" and c.value_ref > VENDOR_FET_OFF_OHM:
            raise VendorModelError(
                f"{model.source}: {model.label}: {c.metric}: {c.value_ref:.4g} ohm, the FET "
                f"does not conduct (over {VENDOR_FET_OFF_OHM:g} ohm); {fix}")
    return checks, overlays


_DEVICE_CHECKS: dict[devices.Part, Callable[..., tuple[list, list]]] = {
    "ne555": _ne555, "lm393": _lm393, "2n7000": _fet}


def run_validation(board: BoardParams | None = None, *,
                   vendor_models: Sequence[ReferenceModel] = (),
                   parts: Sequence[str] | None = None,
                   shipped: bool = True,
                   on_part: Callable[[str], None] | None = None,
                   ntc_table=None, motor_figures=None) -> Report:
    """Validate the behavioural part models of ``board`` (defaults).

    Parameters
    ----------
    vendor_models : sequence of ReferenceModel
        The user's vendor models (:func:`reflexsim.spice.vendor.load_vendor_model`); each is
        checked with :data:`VENDOR_TOL`, in addition to the project's references.
    parts : sequence of str, optional
        Restrict to these parts (``ntc``, ``motor``, ``hbridge``, ``ne555``, ``lm393``,
        ``2n7000``).
    shipped : bool
        Include the project's own device-level references.
    on_part : callable, optional
        Called with each part's name as its checks complete (progress bars).
    ntc_table : NtcTable, optional
        The user's own R–T table (:func:`reflexsim.spice.userdata.read_user_ntc_table`):
        the NTC is then validated with the user's parameters against it, not against the
        NTCLE100E3103.
    motor_figures : MotorFigures, optional
        The user's motor's published figures
        (:func:`reflexsim.spice.userdata.read_user_motor_figures`), likewise.

    A check against a specific part's published data runs with that part's own parameters
    when the user's part is another one (:func:`reference_part`; its row says so); the
    circuit's values (R, C, supplies, loads) are always the user's.
    """
    board = board or BoardParams()
    checks: list[ValidationCheck] = []
    overlays: list[Overlay] = []

    def want(part: str) -> bool:
        return parts is None or part in parts

    def done(part: str) -> None:
        if on_part is not None:
            on_part(part)

    for name, run in (("ntc", lambda: _ntc(board, ntc_table)),
                      ("motor", lambda: _motor(board, motor_figures)),
                      ("hbridge", lambda: _hbridge(board))):
        if want(name):
            c, o = run()
            checks += c
            overlays += o
            done(name)
    for part, fn in _DEVICE_CHECKS.items():
        if shipped and want(part):
            c, o = fn(board, shipped_reference(part), TOL)
            checks += c
            overlays += o
            done(part)
    for model in vendor_models:
        c, o = _vendor_checks(board, model)
        checks += c
        overlays += [replace(ov, block=f"{ov.block}_vendor_{_file_word(model.name)}")
                     for ov in o]
        done(f"{model.part} ({model.name})")
    return Report(tuple(checks), tuple(overlays))
