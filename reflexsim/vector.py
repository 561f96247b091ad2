"""Vectorised reflex path: release time and motor stress of many board variants at once.

The reflex path of :mod:`reflexsim.board` (bead heating → comparator trip → 555 fire →
override → bridge forward → motor at the full supply until the finger gap clears the object
width plus the release clearance) is a chain of crossings of affine flows, the same ones
:class:`~reflexsim.engine.Simulator` integrates one board at a time. Here every link is
evaluated with numpy over an array of variants (no Python loop over variants):

- scalar first-order flows (bead, comparator output, 555 output, inverter drain): closed-form
  crossing times ``τ ln((y₀ − y∞)/(y − y∞))``;
- the comparator's response delay: safeguarded vectorised Newton iterations on the overdrive
  charge of :func:`reflexsim.blocks.comparator.response_delay_s`;
- the motor: while held (direction 0) the current is first order, so break-away is closed
  form; running, ``[i, ω]`` is a 2×2 affine system solved per variant in closed form
  (:mod:`reflexsim.vector_motor`): for the usual real, well separated modes the release and
  open-stop crossings of ``θ`` are Newton iterations from the asymptote on the unconverged
  variants only, the current's peak and ``∫i² dt`` closed forms; otherwise one shared
  geometric grid brackets the crossings, refined by Newton steps with a bisection
  safeguard.

Every law comes from its part module, evaluated on per-variant arrays: the divider and the
trip point from :mod:`reflexsim.blocks.thermistor`, the inverter's level-1 drain from
:mod:`reflexsim.blocks.fet_inverter`, the pulse from :mod:`reflexsim.blocks.timer555`. A link
no variant changes (a parameter not overridden) is computed once and broadcast: the drain's
numeric turn-on of a Monte Carlo that does not vary the inverter runs once per board.

The brain's own opening is not modelled: the MCU pins hold the grip (brake), as in
``simulate(board, brain=False)``, which this module is tested against. Its RESET of the 555 is
(``brain=True``, the default): the comparator holds TRIG low while the hot object is held, so
the 555 output stays set past its designed width ``ln 3 · R C`` until the firmware, interrupted
by Q's rising edge, waits ``brain.reset_delay_s`` and pulls RESET low (or until the
bead has cooled below the comparator's release point, whichever comes later than the designed
width). That real override length is what the design rules and the stress figures use.
A variant without a release time gets NaN and a reason code in ``nan_reason``
(:data:`NAN_REASONS`): it never trips, the override is disabled, the motor cannot break away,
the override ends before the fingers clear, or the release comes after
``scenario.duration_s``.

The reflex drives the bridge forward from rest, so no brake (nor its free-wheel diode, see
:func:`reflexsim.blocks.hbridge.drive_segments`) comes before the release. The L298's forward
source is two affine pieces, its low-current floor below the knee and its affine drop above:
where a variant's current can pass the knee, the motion is followed arc by arc and a knee
crossing is a mode change (:class:`reflexsim.vector_motor.PiecewiseMotion`); a source of one
piece (the MOSFET bridge) keeps the closed forms above.
"""

from __future__ import annotations

import functools
import math
from dataclasses import fields
from types import SimpleNamespace
from typing import Any

import numpy as np

from . import firmware_model as fwm
from .blocks import fet_inverter as fet
from .blocks import hbridge as hbb
from .blocks import thermistor as ntc
from .blocks import timer555 as t555
from .blocks.fet_inverter import FetInverterParams
from .blocks.hbridge import HBridgeParams
from .blocks.thermistor import ThermistorParams
from .blocks.timer555 import Timer555Params
from .params import BoardParams, ParameterError, field_spec
from .vector_motor import (
    GRID_POINTS_PER_DECADE,
    GRID_T_MIN_S,
    MAX_ITER,
    PiecewiseMotion,
    Running,
    first_order_cross,
    first_order_sq_integral,
    sq_integral_gl,
)

__all__ = ["reflex_batch", "OUTPUTS", "NAN_REASONS", "GRID_POINTS_PER_DECADE",
           "GRID_T_MIN_S"]

LN3 = math.log(3.0)
#: The bridge delay's field per style (:func:`reflexsim.blocks.hbridge.propagation_delay_s`).
_T_PROP = {"mosfet": "hbridge.t_prop_s", "l298": "hbridge.l298_t_prop_s"}
LN9 = math.log(9.0)
#: Window of the drain's numeric turn-on, in gate time constants (the engine's choice).
DRAIN_WINDOW_TAUS = 10.0
#: Largest drain-voltage change per RK4 step (V) and the cap on the number of steps.
DRAIN_DV_STEP = 0.1
MAX_DRAIN_STEPS = 20_000

#: Output columns of :func:`reflex_batch` and their units.
OUTPUTS: dict[str, str] = {
    "trip_temp_c": "degC",          # closed-form trip temperature of the bead
    "t_trip_s": "s",                # comparator output starts to fall (comparator.trip)
    "t_fire_s": "s",                # 555 latch set (monostable.fire)
    "t_forward_s": "s",             # bridge forward (reflex.fired)
    "t_release_s": "s",             # gap clears width + clearance (release.clear)
    "release_latency_s": "s",       # release after the contact starts
    "t_stop_open_s": "s",           # fingers reach the open stop (motor.stall)
    "pulse_width_s": "s",           # 555 monostable's designed width ln3·R·C
    "pulse_end_s": "s",             # fire + designed width
    "t_reset_s": "s",               # the firmware pulls the 555 RESET low (inf without brain)
    "override_end_s": "s",          # the bridge leaves the forced forward state (real end)
    "i_peak_run_a": "A",            # peak winding current while the fingers run
    "i_peak_overdrive_a": "A",      # peak current over the overdrive (forward .. real end)
    "overdrive_s": "s",             # real override length: forward .. override end
    "winding_energy_j": "J",        # i²R heat in the winding over the overdrive
    "winding_rise_k": "K",          # adiabatic winding temperature rise over the overdrive
    "rule_pulse_short": "bool",     # the override ends before the fingers clear the object
    "rule_current": "bool",         # overdrive peak current above motor.current_limit_a
    "rule_heating": "bool",         # winding rise above motor.winding_rise_limit_k
    "nan_reason": "code",           # why t_release_s is NaN (NAN_REASONS; 0: it is not)
}

#: ``nan_reason`` codes: why a variant has no release time.
NAN_REASONS: dict[int, str] = {
    0: "",
    1: "no_trip: the bead never reaches the trip temperature",
    2: "override_disabled: hbridge.override_enabled is false",
    3: "no_breakaway: the overdrive cannot overcome the static friction",
    4: "override_short: the override ends before the fingers clear the object",
    5: "after_duration: the release comes after scenario.duration_s",
}


def _getter(board: BoardParams, overrides: dict[str, Any], n: int):
    """``get(name)``: the validated ``(n,)`` override array of a field, else its board value
    as a float (so links no variant changes are computed once and broadcast)."""
    arrays: dict[str, np.ndarray] = {}
    for name, value in overrides.items():
        spec = field_spec(name)  # unknown field: ParameterError
        if spec is None or spec.kind not in ("float", "int"):
            raise ParameterError(name, value, "only numeric fields can vary per variant")
        a = np.broadcast_to(np.asarray(value, dtype=float), (n,))
        lo_bad = a <= spec.lo if spec.lo_open else a < spec.lo
        hi_bad = a >= spec.hi if spec.hi_open else a > spec.hi
        bad = ~np.isfinite(a) | lo_bad | hi_bad
        if np.any(bad):
            v = float(a[np.argmax(bad)])
            raise ParameterError(name, v, f"outside the allowed range [{spec.lo:g}, {spec.hi:g}] "
                                          f"{spec.unit}")
        arrays[name] = a

    def get(name: str):
        if name in arrays:
            return arrays[name]
        sec, _, fld = name.partition(".")
        return float(getattr(getattr(board, sec), fld))

    return get


def _part_view(get, section: str, params_cls, **fixed) -> Any:
    """The numeric fields of one part as the getter gives them (floats or per-variant
    arrays), for the part module's array-safe physics functions."""
    vals = {f.name: get(f"{section}.{f.name}") for f in fields(params_cls)
            if f.name not in fixed and f.type in ("float", float)}
    return SimpleNamespace(**vals, **fixed)  # duck-types the params dataclass


_first_order_cross = first_order_cross  # the first-order crossing of reflexsim.vector_motor


def _response_delay(vf, tau, q, t_prop):
    """Vectorised :func:`reflexsim.blocks.comparator.response_delay_s` (input approaching
    ``vf`` with time constant ``tau``): root of ``vf (t + τ expm1(−t/τ)) = q``; Newton steps
    run on the variants not yet converged only."""
    vf, tau, q = (np.array(x, dtype=float, ndmin=1) for x in np.broadcast_arrays(vf, tau, q))
    hi = q / vf + tau  # the engine's upper bracket: the charge there is ≥ q
    lo = np.zeros_like(hi)
    # The charge is below vf t²/(2τ), so sqrt(2qτ/vf) is below the root; Newton on the convex
    # charge steps over the root once and then descends monotonically onto it.
    t = np.minimum(np.sqrt(2.0 * q * tau / vf), hi)
    idx = np.flatnonzero(np.isfinite(t))
    for _ in range(MAX_ITER):
        if idx.size == 0:
            break
        ti, vi, ci = t[idx], vf[idx], tau[idx]
        em = np.expm1(-ti / ci)
        f = vi * (ti + ci * em) - q[idx]
        fp = -vi * em
        lo_i = np.where(f < 0, ti, lo[idx])
        hi_i = np.where(f >= 0, ti, hi[idx])
        with np.errstate(divide="ignore", invalid="ignore"):
            tn = ti - f / fp
        tn = np.where((tn > lo_i) & (tn < hi_i), tn, 0.5 * (lo_i + hi_i))
        # Converged: a step of a few ulp, or a residual at the rounding level of the charge
        # (its two terms of size vf·t cancel to vf·t²/2τ).
        done = ((np.abs(tn - ti) <= 4.0 * np.finfo(float).eps * ti)
                | (np.abs(f) <= 8.0 * np.finfo(float).eps * vi * ti))
        t[idx], lo[idx], hi[idx] = tn, lo_i, hi_i
        idx = idx[~done & np.isfinite(tn)]
    return t_prop + t


def _drain_fall(vdd, v_oh, vth, tau_g, p_fet, level, window):
    """The drain's turn-on of :func:`_drain_fall_rows`; one board's (every input a single
    number, as in a Monte Carlo that does not vary the inverter) is remembered by value."""
    inputs = (vdd, v_oh, vth, tau_g, level, window, *vars(p_fet).values())
    if all(np.size(x) == 1 for x in inputs):
        key = tuple(float(np.ravel(x)[0]) for x in inputs)
        fall, v_end = _drain_fall_one(key, tuple(vars(p_fet)))
        return np.array([fall]), np.array([v_end])
    return _drain_fall_rows(vdd, v_oh, vth, tau_g, p_fet, level, window)


@functools.lru_cache(maxsize=64)
def _drain_fall_one(values: tuple[float, ...], names: tuple[str, ...]) -> tuple[float, float]:
    vdd, v_oh, vth, tau_g, level, window, *fet_values = values
    p_fet: Any = SimpleNamespace(**dict(zip(names, fet_values, strict=True)))
    fall, v_end = _drain_fall_rows(vdd, v_oh, vth, tau_g, p_fet, level, window)
    return float(fall[0]), float(v_end[0])


def _drain_fall_rows(vdd, v_oh, vth, tau_g, p_fet, level, window):
    """Time after the FET's turn-on (gate at ``vth``, rising to ``v_oh`` with ``tau_g``) for
    the drain to fall to ``level`` under :func:`reflexsim.blocks.fet_inverter.drain_dvdt`
    (``p_fet``: the inverter's fields, floats or arrays), integrated over ``window`` (s) like
    the engine's windowed flow; also the drain voltage at the window's end (NaN if crossed).
    Computed once for the shape the inputs broadcast to (one row when no variant changes
    the inverter).

    Per-variant RK4 steps, at most ``tau_g / 20``, ``0.2`` of the local time constant and a
    ``DRAIN_DV_STEP`` change of the drain; the crossing is refined on the step's cubic
    Hermite interpolant (fourth order, like the step).
    """
    shape = np.broadcast_shapes(*(np.shape(x) for x in (
        vdd, v_oh, vth, tau_g, level, window, *vars(p_fet).values())), (1,))
    vdd, v_oh, tau_g, level, window = (np.broadcast_to(x, shape) for x in (
        vdd, v_oh, tau_g, level, window))
    beta, r_pu, c = fet.beta_a_per_v2(p_fet), p_fet.pullup_ohm, p_fet.load_c_f

    def rhs(t, v):
        vgs = v_oh + (vth - v_oh) * np.exp(-t / tau_g)
        dv = fet.drain_dvdt(v, vgs, vdd, p_fet)
        # Step control only: the channel's conductance (the series resistance lowers it).
        gd = beta * np.maximum(vgs - vth - np.maximum(v, 0.0), 0.0)
        return dv, c / (1.0 / r_pu + gd)

    t = np.zeros(shape)
    v = np.array(vdd, dtype=float)
    t_cross = np.full(shape, np.nan)
    active = v > level
    for _ in range(MAX_DRAIN_STEPS):
        if not active.any():
            break
        k1, tau_loc = rhs(t, v)
        h = np.minimum(np.minimum(tau_g / 20.0, 0.2 * tau_loc),
                       DRAIN_DV_STEP / np.maximum(np.abs(k1), 1e-300))
        h = np.minimum(h, np.maximum(window - t, 0.0))
        k2 = rhs(t + 0.5 * h, v + 0.5 * h * k1)[0]
        k3 = rhs(t + 0.5 * h, v + 0.5 * h * k2)[0]
        k4 = rhs(t + h, v + h * k3)[0]
        vn = v + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        cross = active & (vn <= level)
        if cross.any():
            f1 = rhs(t + h, vn)[0]
            lo, hi = np.zeros(shape), np.ones(shape)
            for _ in range(60):
                u = 0.5 * (lo + hi)
                h00, h10 = (1 + 2 * u) * (1 - u) ** 2, u * (1 - u) ** 2
                h01, h11 = u * u * (3 - 2 * u), u * u * (u - 1)
                pv = h00 * v + h10 * h * k1 + h01 * vn + h11 * h * f1
                above = pv > level
                lo = np.where(above, u, lo)
                hi = np.where(above, hi, u)
            t_cross = np.where(cross, t + hi * h, t_cross)
        t = np.where(active, t + h, t)
        v = np.where(active, vn, v)
        active &= ~cross & (t < window)
    return t_cross, np.where(np.isnan(t_cross), v, np.nan)


_first_order_sq_integral = first_order_sq_integral


def _motion(board: BoardParams, g, n: int) -> SimpleNamespace:
    """The motor from the reflex's forward drive: break-away time ``t_break`` (s after the
    drive), release and open-stop times ``t_release``, ``t_open`` (s after break-away),
    ``runs`` (breaks away and runs forward) and ``stress(t_od)`` → ``(peak current while
    running (A), peak over the overdrive (A), ∫i² dt over it (A²·s))``.

    The bridge's source is one affine piece (MOSFET; an L298 whose knee no variant's current
    can pass from zero, :func:`reflexsim.blocks.hbridge.l298_forward_pieces`): held, running
    and stopped phases in closed form; else its two pieces, by
    :class:`reflexsim.vector_motor.PiecewiseMotion`.
    """
    vs = g("supply.motor_v")
    knee: Any = None
    lower: Any = None
    if board.hbridge.style == "mosfet":
        v_src, r_s = vs, g("hbridge.r_on_ohm")
    else:
        knee, lower, (v_src, r_s) = hbb.l298_forward_pieces(vs, _part_view(
            g, "hbridge", HBridgeParams))
        if np.all(np.asarray(knee) == np.inf):  # the floor at every current
            v_src, r_s, knee = lower[0], lower[1], None
        elif np.all(np.asarray(knee) <= 0.0):  # the drive starts above the knee: one piece
            knee = None
    r_w, l_h, k = g("motor.r_ohm"), g("motor.l_h"), g("motor.k_v_s_per_rad")
    ratio, rp = g("motor.gear_ratio"), g("gripper.pinion_radius_m")
    slides = 2.0 * g("gripper.slide_friction_n") * rp / (ratio * g("motor.gear_efficiency"))
    inertia = g("motor.j_kg_m2") + 2.0 * g("gripper.finger_mass_kg") * (rp / ratio) ** 2
    coulomb = g("motor.tau_coulomb_n_m") + slides
    static = g("motor.tau_static_n_m") + slides
    gpr = 2.0 * rp / ratio
    theta_rel = g("scenario.release_clearance_m") / gpr
    theta_open = (g("gripper.gap_max_m") - g("scenario.object_width_m")) / gpr
    i_b = static / k
    b_visc = g("motor.b_n_m_s")
    horizon = float(np.max(g("scenario.duration_s")))
    if knee is not None:
        pm = PiecewiseMotion(n, knee, lower, (v_src, r_s), r_w, l_h, k, inertia, b_visc,
                             coulomb, i_b, theta_rel, theta_open, horizon)
        return SimpleNamespace(t_break=pm.t_break, t_release=pm.t_release - pm.t_break,
                               t_open=pm.t_open - pm.t_break, runs=pm.runs, stress=pm.stress)
    r_tot = r_w + r_s
    i_stall = v_src / r_tot
    tau_e = l_h / r_tot
    with np.errstate(divide="ignore", invalid="ignore"):
        dt1 = np.where(i_stall > i_b, -tau_e * np.log1p(-i_b / i_stall), np.nan)
    # One row when no variant changes the motor (broadcast below), else one per variant.
    nm = max(np.size(x) for x in (r_tot, l_h, k, inertia, b_visc, v_src, coulomb, i_b,
                                    theta_rel, theta_open))
    a = np.zeros((nm, 2, 2))
    a[:, 0, 0] = -r_tot / l_h
    a[:, 0, 1] = -k / l_h
    a[:, 1, 0] = k / inertia
    a[:, 1, 1] = -b_visc / inertia
    b2 = np.stack(np.broadcast_arrays(v_src / l_h, -coulomb / inertia, np.zeros(nm)),
                  axis=1)[:, :2]
    run = Running(a, b2, np.stack(np.broadcast_arrays(i_b, np.zeros(nm)), axis=1))
    runs = np.isfinite(dt1) & (run.x_inf[:, 1] > 0)
    theta_rel, theta_open = (np.broadcast_to(x, (nm,)) for x in (theta_rel, theta_open))
    grid = didt_grid = None
    if run.fast:  # real, well separated modes: no grid, closed forms
        t2_rel = np.where(runs, run.cross_theta_fast(theta_rel, horizon), np.nan)
        t2_open = np.where(runs, run.cross_theta_fast(theta_open, horizon), np.nan)
    else:
        n_pts = int(GRID_POINTS_PER_DECADE * math.log10(horizon / GRID_T_MIN_S)) + 2
        grid = np.geomspace(GRID_T_MIN_S, horizon, n_pts)
        th_grid, didt_grid = run.on_grid(grid)
        t2_rel = np.where(runs, run.cross_theta(theta_rel, grid, th_grid), np.nan)
        t2_open = np.where(runs, run.cross_theta(theta_open, grid, th_grid), np.nan)

    def stress(t_od):
        """Held until break-away, running, then stalled at the open stop: closed forms
        (phase 2 composite Gauss–Legendre where the modes are complex or nearly equal)."""
        t_pk = run.peak_time_fast(horizon) if run.fast else run.peak_time(grid, didt_grid)
        t_pk = np.where(np.isfinite(t_pk), t_pk, np.inf)
        t_run_end = np.where(np.isfinite(t2_open), t2_open, np.inf)
        i_pk_run = run.state(np.where(np.isfinite(np.minimum(t_pk, t_run_end)),
                                      np.minimum(t_pk, t_run_end), 0.0))[0]
        i_stop = run.state(np.where(np.isfinite(t2_open), t2_open, 0.0))[0]
        t1 = np.clip(t_od, 0.0, dt1)
        t2 = np.clip(t_od - dt1, 0.0, np.where(np.isfinite(t2_open), t2_open, np.inf))
        t3 = np.maximum(t_od - dt1 - np.where(np.isfinite(t2_open), t2_open, np.inf), 0.0)
        i_t2 = run.state(np.where(np.isfinite(t2), t2, 0.0))[0]
        i3_end = i_stall + (i_stop - i_stall) * np.exp(-t3 / tau_e)
        peak_od = np.where(t_od <= dt1, i_stall * -np.expm1(-t1 / tau_e),
                           np.where(t2 <= t_pk, i_t2, i_pk_run))
        peak_od = np.where(t3 > 0, np.maximum(peak_od, i3_end), peak_od)
        # ∫i² dt: phase 1 and 3 closed form, phase 2 too for real, separated modes (else
        # composite Gauss–Legendre).
        e1 = _first_order_sq_integral(i_stall, 0.0, tau_e, t1)
        t2f = np.broadcast_to(np.where(np.isfinite(t2), t2, 0.0), (n,))
        e2 = run.sq_integral_fast(t2f) if run.fast else sq_integral_gl(run, t2f)
        e3 = _first_order_sq_integral(i_stall, i_stop, tau_e, t3)
        return i_pk_run, peak_od, e1 + e2 + e3

    return SimpleNamespace(t_break=dt1, t_release=t2_rel, t_open=t2_open, runs=runs,
                           stress=stress)


def reflex_batch(board: BoardParams | None = None, overrides: dict[str, Any] | None = None,
                 *, n: int | None = None, brain: bool = True) -> dict[str, np.ndarray]:
    """Reflex-path timing and motor stress of ``n`` variants of ``board``.

    Parameters
    ----------
    board : BoardParams, optional
        Nominal board (defaults if omitted); must use the Beta NTC model.
    overrides : dict of str to array_like, optional
        ``"section.field"`` → per-variant values (shape ``(n,)`` or scalar), validated against
        the field's declared range. Only numeric fields.
    n : int, optional
        Number of variants (default: the length of the override arrays, or 1).
    brain : bool
        The firmware resets the 555 after sensing Q (as in the race); ``False`` for the
        board alone (``simulate(board, brain=False)``), whose override lasts while TRIG is low.

    Returns
    -------
    dict of numpy.ndarray
        One array of length ``n`` per key of :data:`OUTPUTS` (units there).
    """
    board = board or BoardParams()
    overrides = dict(overrides or {})
    if board.thermistor.model != "beta":
        raise ParameterError("thermistor.model", board.thermistor.model,
                             "the vectorised engine uses the beta model")
    if n is None:
        sizes = {np.size(v) for v in overrides.values() if np.ndim(v) > 0}
        n = max(sizes) if sizes else 1
    g = _getter(board, overrides, int(n))
    v = g("supply.logic_v")
    # ---------------------------------------------------------------- divider and trip point
    # The NTC's law is the part module's (reflexsim.blocks.thermistor), on array fields.
    p_ntc = _part_view(g, "thermistor", ThermistorParams, model="beta")
    ib = g("comparator.bias_current_a")

    def v_div(temp_c):
        return ntc.divider_voltage_v(temp_c, v, ib, p_ntc)

    v_trip = g("comparator.pot_ratio") * v + g("comparator.offset_v")
    t_trip_c = ntc.divider_temperature_c(v_trip, v, ib, p_ntc)
    # ---------------------------------------------------------------- bead heating
    amb, obj = g("scenario.ambient_c"), g("scenario.object_temp_c")
    t_contact = g("scenario.contact_s")
    tau_air, tau_c = g("thermal.tau_air_s"), g("thermal.tau_contact_s")
    if board.thermal.self_heating:
        delta = g("thermal.dissipation_w_per_k")

        def target(env):
            return env + ntc.ntc_power_w(env, v, ib, p_ntc) / delta
    else:
        def target(env):
            return env
    tgt_air, tgt_obj = target(amb), target(obj)
    contact0 = t_contact <= 0.0
    tgt1 = np.where(contact0, tgt_obj, tgt_air)
    tau1 = np.where(contact0, tau_c, tau_air)
    tx1 = _first_order_cross(amb, tgt1, tau1, t_trip_c)
    in_first = np.isfinite(tx1) & (contact0 | (tx1 < t_contact))
    temp_at_contact = tgt_air + (amb - tgt_air) * np.exp(-np.maximum(t_contact, 0) / tau_air)
    tx2 = t_contact + _first_order_cross(temp_at_contact, tgt_obj, tau_c, t_trip_c)
    tx = np.where(in_first, tx1, tx2)
    tgt = np.where(in_first, tgt1, tgt_obj)
    tau_x = np.where(in_first, tau1, tau_c)
    slope = ntc.divider_slope_v_per_k(t_trip_c, v, ib, p_ntc)  # the engine's dV/dT
    q_od, tp_cmp = g("comparator.overdrive_charge_v_s"), g("comparator.t_prop_s")
    vf = slope * (tgt - t_trip_c)
    vf = np.where(vf > 0, vf, np.nan)
    delay = _response_delay(vf, tau_x, q_od, tp_cmp)
    hot_start = amb >= t_trip_c
    step = tp_cmp + q_od / np.maximum(v_div(amb) - v_trip, 1e-9)
    t_trip_s = np.where(hot_start, step, tx + delay)
    # ---------------------------------------------------------------- comparator → 555 → FET
    g_cmp = 1.0 / g("comparator.pullup_ohm") + 1.0 / g("comparator.r_sat_ohm")
    v_cmp_low = v / g("comparator.pullup_ohm") / g_cmp
    v555 = g("timer555.supply_v")
    t_fire = t_trip_s + _first_order_cross(v, v_cmp_low, g("comparator.load_c_f") / g_cmp,
                                           v555 / 3.0)
    v_oh = v555 - g("timer555.v_oh_drop_v")
    v_ol = g("timer555.v_ol_v")
    tau_r = g("timer555.t_rise_s") / LN9
    p_fet = _part_view(g, "fet", FetInverterParams)  # the law: reflexsim.blocks.fet_inverter
    vth = p_fet.vgs_th_v
    t_fet = t_fire + _first_order_cross(v_ol, v_oh, tau_r, vth)
    # Drain: level-1 turn-on for ten gate time constants (the engine's window), then the
    # affine small-V_DS limit at the settled gate.
    v_fall = g("hbridge.v_in_fall_v")
    window = DRAIN_WINDOW_TAUS * tau_r
    fall, v_end = _drain_fall(v, v_oh, vth, tau_r, p_fet, v_fall, window)
    a_on, b_on = fet.drain_flow(np.asarray(v_oh, dtype=float), v, p_fet)
    tail = window + _first_order_cross(v_end, -b_on / a_on, -1.0 / a_on, v_fall)
    t_qbar = t_fet + np.where(np.isfinite(fall), fall, tail)
    t_fwd = t_qbar + g(_T_PROP[board.hbridge.style])
    if not board.hbridge.override_enabled:
        t_fwd = np.full(n, np.nan)
    # ---------------------------------------------------------------- motor
    motion = _motion(board, g, n)
    t_release_drive = t_fwd + motion.t_break + motion.t_release  # if the override lasts
    t_stop = t_fwd + motion.t_break + motion.t_open
    runs = motion.runs
    # ---------------------------------------------------------------- real override length
    p555 = _part_view(g, "timer555", Timer555Params)  # the 555's law: blocks.timer555
    pulse = p555.r_timing_ohm * p555.c_timing_f * LN3 * t555.pulse_supply_factor(v555, p555)
    pulse_end = t_fire + pulse
    if brain:
        # Q-sense's rising edge interrupts the sketch (INT0), which pulls RESET low
        # reset_delay_s after it, once it has logged the reflex (reflexsim.brain).
        t_qs = t_fire + _first_order_cross(v_ol, v_oh, tau_r, g("brain.input_rise_v"))
        t_reset = t_qs + fwm.reset_after_edge_s(g("brain.reset_delay_s"),
                                                 g("brain.reflex_log_s"))
    else:
        t_reset = np.full(n, np.inf)
    # TRIG stays low until the bead, in air after the release, cools below the comparator's
    # release point; the latch holds Q until then or the designed width, whichever is later.
    t_rel_c = ntc.divider_temperature_c(v_trip - g("comparator.hysteresis_v"), v, ib, p_ntc)
    bead_at_release = tgt + (t_trip_c - tgt) * np.exp(-np.maximum(t_release_drive - tx, 0.0)
                                                      / tau_x)
    t_cool = _first_order_cross(bead_at_release, tgt_air, tau_air, t_rel_c)
    t_trig_high = np.where(np.isfinite(t_cool), t_release_drive + t_cool, np.inf)
    q_end = np.minimum(t_reset, np.maximum(pulse_end, t_trig_high))
    # Q falls; the FET turns off below V_th and the drain's pull-up lifts Q-bar back to the
    # bridge input's rising level: the MCU commands take over after the bridge's delay.
    tau_f = g("timer555.t_fall_s") / LN9
    a_off, b_off = fet.drain_flow(0.0, v, p_fet)  # the FET off: the pull-up alone
    t_off = _first_order_cross(v_oh, v_ol, tau_f, vth)
    t_up = _first_order_cross(0.0, -b_off / a_off, -1.0 / a_off, g("hbridge.v_in_rise_v"))
    override_end = (q_end + np.nan_to_num(t_off) + np.nan_to_num(t_up)
                    + g(_T_PROP[board.hbridge.style]))
    short = np.isfinite(t_fwd) & (override_end < t_release_drive)
    t_release = np.where(short, np.nan, t_release_drive)
    late = ~(t_release <= g("scenario.duration_s"))
    t_release = np.where(late, np.nan, t_release)
    # ---------------------------------------------------------------- stress over the overdrive
    t_od = override_end - t_fwd
    i_pk_run, peak_od, sq = motion.stress(t_od)
    energy = g("motor.r_ohm") * sq
    rise = energy / g("motor.winding_heat_capacity_j_per_k")
    fired = np.isfinite(t_fwd) & runs
    nan = np.full(n, np.nan)
    out = {
        "trip_temp_c": t_trip_c, "t_trip_s": t_trip_s, "t_fire_s": t_fire,
        "t_forward_s": t_fwd, "t_release_s": t_release,
        "release_latency_s": t_release - np.maximum(t_contact, 0.0),
        "t_stop_open_s": t_stop, "pulse_width_s": pulse, "pulse_end_s": pulse_end,
        "i_peak_run_a": np.where(fired, i_pk_run, nan),
        "i_peak_overdrive_a": np.where(fired, peak_od, nan),
        "overdrive_s": np.where(fired, t_od, nan),
        "winding_energy_j": np.where(fired, energy, nan),
        "winding_rise_k": np.where(fired, rise, nan),
    }
    out["t_reset_s"] = t_reset
    out["override_end_s"] = np.where(np.isfinite(t_fwd), override_end, np.nan)
    out["rule_pulse_short"] = short
    out["rule_current"] = fired & (peak_od > g("motor.current_limit_a"))
    out["rule_heating"] = fired & (rise > g("motor.winding_rise_limit_k"))
    reason = np.zeros(n, dtype=int)
    reason = np.where(late, 5, reason)
    reason = np.where(short, 4, reason)
    reason = np.where(np.isfinite(t_fwd) & ~runs, 3, reason)
    if not board.hbridge.override_enabled:
        reason = np.where(np.isfinite(t_trip_s), 2, reason)
    reason = np.where(~np.isfinite(t_trip_s), 1, reason)
    out["nan_reason"] = np.where(np.isfinite(t_release), 0, reason)
    # Links no variant changed were computed once: every column gets its n rows.
    return {k: np.array(np.broadcast_to(x, (n,))) for k, x in out.items()}
