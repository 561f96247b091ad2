"""Threshold tuning: the potentiometer and firmware settings for a wanted reflex trip temperature.

The comparator trips when the divider node reaches ``V_ref + V_os`` with ``V_ref = ratio · V_logic``
(:mod:`reflexsim.blocks.comparator`). The divider voltage at the wanted temperature, including
the ADC load and the comparator's bias current (:func:`~reflexsim.blocks.thermistor.
divider_voltage_v`), therefore gives the wiper ratio in closed form:

.. math:: r = (V_{div}(T_{trip}) - V_{os}) / V_{logic}

and :func:`pot_to_trip_c` is the inverse. :func:`simulate_trip_c` confirms a setting with the
behavioural engine: the bead is heated on a slow exponential ramp (a long contact time
constant) through the trip point, and the temperature logged with the ``comparator.trip``
event is read back, so the comparator's response delay is included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, cast

import numpy as np

from .blocks import comparator as cmp
from .blocks import thermistor as ntc
from .brain import ADC_COUNTS, firmware_constants
from .errors import UserError
from .params import BoardParams, ParameterError, field_spec, with_value
from .simulation import simulate

__all__ = [
    "TuneResult",
    "check_tune_target",
    "reachable_trip_range_c",
    "trip_to_pot",
    "pot_to_trip_c",
    "simulate_trip_c",
    "tune",
    "RAMP_TAU_S",
    "RAMP_SPAN_K",
]

#: Bead time constant of the confirming heating ramp (s). Near the trip point the bead warms
#: at about ``RAMP_SPAN_K / RAMP_TAU_S`` = 0.05 K/s, so the comparator's response delay
#: (microseconds to milliseconds) adds far less than 0.01 K of overshoot.
RAMP_TAU_S = 200.0
#: The ramp starts this far below the trip temperature and heads this far above it (K).
RAMP_SPAN_K = 10.0

# A wiper can not sit on its end stops (``pot_ratio`` is an open interval) and the trip
# threshold must stay above the hysteresis (cross-part rule of BoardParams).
_RATIO_EPS = 1e-9


@dataclass(frozen=True, slots=True)
class TuneResult:
    """Settings for one reflex trip temperature.

    Attributes
    ----------
    trip_temp_c : float
        Closed-form trip temperature of the setting (°C).
    pot_ratio : float
        Potentiometer wiper ratio (1).
    v_ref_v : float
        Wiper (reference) voltage (V).
    v_trip_v : float
        Divider voltage at which the comparator trips, ``V_ref + V_os`` (V).
    offset_v : float
        Comparator input offset used (V).
    release_temp_c : float
        Temperature at which the comparator releases again (hysteresis) (°C).
    adc_threshold : int or None
        Firmware ``code_hot_on`` for a brain threshold at ``trip_temp_c`` (ADC counts), ``None``
        if that temperature is outside the firmware threshold's range.
    adc_threshold_temp_c : float or None
        Temperature at which the divider reaches that ADC code (°C).
    simulated_trip_temp_c : float or None
        Bead temperature at the simulated ``comparator.trip`` event (°C), if simulated.
    """

    trip_temp_c: float
    pot_ratio: float
    v_ref_v: float
    v_trip_v: float
    offset_v: float
    release_temp_c: float
    adc_threshold: int | None
    adc_threshold_temp_c: float | None
    simulated_trip_temp_c: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {k: getattr(self, k) for k in self.__slots__}


def _trip_v_limits(board: BoardParams) -> tuple[float, float]:
    """Open interval of divider trip voltages (V) the potentiometer can set on this board."""
    v = board.supply.logic_v
    c, tp = board.comparator, board.thermistor
    g_load = 1.0 / tp.r_fixed_ohm + 1.0 / tp.adc_input_ohm
    lo = max(c.offset_v + _RATIO_EPS * v, c.hysteresis_v, c.bias_current_a / g_load)
    hi = min(v * (1.0 - _RATIO_EPS) + c.offset_v, v)
    return lo, hi


def _temp_at_v(v: float, board: BoardParams) -> float:
    t = float(ntc.divider_temperature_c(v, board.supply.logic_v, board.comparator.bias_current_a,
                                        board.thermistor))
    return t


def reachable_trip_range_c(board: BoardParams) -> tuple[float, float]:
    """Trip temperatures (°C) the potentiometer can reach: ``(lowest, highest)``.

    The wiper spans ``(0, V_logic)``; the divider spans ``(I_b / G_load, V_logic)``. A bound
    the NTC model cannot map (beyond absolute zero or infinity) is given as ``-273.15`` or
    ``inf``.
    """
    lo_v, hi_v = _trip_v_limits(board)
    lo, hi = _temp_at_v(lo_v, board), _temp_at_v(hi_v, board)
    lo = -273.15 if not math.isfinite(lo) or lo < -273.15 else lo
    hi = math.inf if not math.isfinite(hi) or hi < lo else hi
    return lo, hi


def trip_to_pot(trip_temp_c: float, board: BoardParams) -> float:
    """Wiper ratio (1) that makes the comparator trip at ``trip_temp_c`` (°C).

    Raises
    ------
    ParameterError
        The temperature is not finite or the board cannot reach it (the reference would lie
        outside the supply); the message gives the reachable range.
    """
    if not math.isfinite(trip_temp_c):
        raise ParameterError("trip_temp_c", trip_temp_c, "must be a finite temperature in °C")
    v = board.supply.logic_v
    v_trip = float(ntc.divider_voltage_v(trip_temp_c, v, board.comparator.bias_current_a,
                                         board.thermistor))
    lo_v, hi_v = _trip_v_limits(board)
    if not (lo_v < v_trip < hi_v) or trip_temp_c <= -273.15:
        lo, hi = reachable_trip_range_c(board)
        raise ParameterError(
            "trip_temp_c", trip_temp_c,
            f"unreachable: needs V_ref = {v_trip - board.comparator.offset_v:.4g} V, outside the "
            f"{v:g} V supply; this board trips between {lo:.2f} and {hi:.2f} °C")
    return (v_trip - board.comparator.offset_v) / v


def pot_to_trip_c(pot_ratio: float, board: BoardParams) -> float:
    """Trip temperature (°C) of wiper ratio ``pot_ratio`` (validated like the parameter)."""
    b = with_value(board, "comparator.pot_ratio", float(pot_ratio))
    return _temp_at_v(cmp.trip_threshold_v(b.supply.logic_v, b.comparator), b)


def ramp_board(board: BoardParams, trip_temp_c: float) -> BoardParams:
    """``board`` set up for a slow heating ramp through ``trip_temp_c`` (°C).

    The bead starts in air at ``trip - RAMP_SPAN_K`` and touches an object at
    ``trip + RAMP_SPAN_K`` at t = 0 with a contact time constant ``RAMP_TAU_S``; it crosses the
    trip point after ``RAMP_TAU_S · ln 2``, and the run lasts ``1.5 ×`` that.
    """
    sc = replace(board.scenario, ambient_c=trip_temp_c - RAMP_SPAN_K,
                 object_temp_c=trip_temp_c + RAMP_SPAN_K, contact_s=0.0,
                 duration_s=1.5 * RAMP_TAU_S * math.log(2.0))
    th = replace(board.thermal, tau_contact_s=RAMP_TAU_S)
    return replace(board, scenario=sc, thermal=th)


def simulate_trip_c(board: BoardParams, trip_temp_c: float | None = None) -> float | None:
    """Bead temperature (°C) at the simulated comparator trip on a slow heating ramp.

    Parameters
    ----------
    board : BoardParams
        Board with the potentiometer set.
    trip_temp_c : float, optional
        Centre of the ramp (°C); the closed-form trip temperature of ``board`` if omitted.

    Returns
    -------
    float or None
        ``None`` if the comparator never tripped.
    """
    if trip_temp_c is None:
        trip_temp_c = pot_to_trip_c(board.comparator.pot_ratio, board)
    res = simulate(ramp_board(board, trip_temp_c), brain=False, record=False)
    ev = res.events.first("comparator.trip")
    return None if ev is None else float(ev.data["temp_bead_c"])


def _adc_threshold(board: BoardParams, trip_temp_c: float) -> tuple[int | None, float | None]:
    try:
        b = with_value(board, "brain.threshold_c", float(trip_temp_c))
    except ParameterError:
        return None, None
    code = int(firmware_constants(b)["code_hot_on"])
    v = board.supply.logic_v
    t_code = _temp_at_v(code * v / ADC_COUNTS, board)
    return code, (t_code if np.isfinite(t_code) else None)


def tune(board: BoardParams | None = None, *, trip_temp_c: float | None = None,
         pot_ratio: float | None = None, simulate_ramp: bool = True) -> TuneResult:
    """Settings for a trip temperature, or the trip temperature of a wiper ratio.

    Give exactly one of ``trip_temp_c`` (°C) and ``pot_ratio`` (1).

    Parameters
    ----------
    board : BoardParams, optional
        The board (defaults if omitted); its potentiometer setting is replaced.
    simulate_ramp : bool
        Confirm the setting with the behavioural engine on a slow heating ramp.
    """
    board = board or BoardParams()
    if (trip_temp_c is None) == (pot_ratio is None):
        raise ParameterError("tune", None, "give exactly one of trip_temp_c and pot_ratio")
    if trip_temp_c is not None:
        ratio = trip_to_pot(float(trip_temp_c), board)
    else:
        ratio = float(cast(float, pot_ratio))
    tuned = with_value(board, "comparator.pot_ratio", ratio)
    v = tuned.supply.logic_v
    v_trip = cmp.trip_threshold_v(v, tuned.comparator)
    t_trip = _temp_at_v(v_trip, tuned)
    if not math.isfinite(t_trip):
        lo, hi = reachable_trip_range_c(board)
        raise ParameterError("comparator.pot_ratio", ratio,
                             f"gives a trip threshold of {v_trip:.4g} V that the divider never "
                             f"reaches; this board trips between {lo:.2f} and {hi:.2f} °C")
    t_rel = _temp_at_v(cmp.release_threshold_v(v, tuned.comparator), tuned)
    code, t_code = _adc_threshold(tuned, t_trip)
    sim_t = simulate_trip_c(tuned, t_trip) if simulate_ramp else None
    return TuneResult(
        trip_temp_c=float(t_trip), pot_ratio=ratio,
        v_ref_v=float(cmp.reference_v(v, tuned.comparator)), v_trip_v=float(v_trip),
        offset_v=tuned.comparator.offset_v, release_temp_c=float(t_rel),
        adc_threshold=code, adc_threshold_temp_c=t_code, simulated_trip_temp_c=sim_t)


def check_tune_target(board: BoardParams, trip_c: float, what: str) -> None:
    """Refuse a trip temperature the board or the firmware cannot use, saying why.

    The firmware's threshold (``brain.threshold_c``) must hold it, and it must lie above the
    scenario's ambient air: a comparator set below ambient trips as soon as it is powered
    and the 555 could never be handed back.

    Parameters
    ----------
    board : BoardParams
        The board (its scenario's ambient, °C).
    trip_c : float
        Wanted trip temperature (°C).
    what : str
        What the user gave (an option, e.g. ``"--trip-temp"``), for the message.

    Raises
    ------
    UserError
        Naming ``what``, the value (°C) and the allowed range.
    """
    spec = field_spec("brain.threshold_c")
    lo, hi = spec.lo, spec.hi
    amb = board.scenario.ambient_c
    if not lo <= trip_c <= hi:
        raise UserError(f"{what}: {trip_c:g} °C is outside the firmware threshold's range "
                        f"[{lo:g}, {hi:g}] °C (brain.threshold_c, an int16 in 0.01 °C)")
    if trip_c <= amb:
        raise UserError(f"{what}: {trip_c:g} °C is not above the ambient "
                        f"{amb:g} °C (scenario.ambient_c): the reflex would fire at rest; "
                        f"allowed ({amb:g}, {hi:g}] °C")
