"""Behavioural model of the firmware brain (the timing of ``firmware/reflex_gripper``).

The sketch runs a ``micros()``-scheduled loop: from ``boot_s`` after reset (its setup() done),
every ``sample_period_s`` it converts the divider on A0 (sample-and-hold ``sh_delay_s`` after
the tick, result ``conversion_s`` after it), averages the last ``averaging`` codes, and
decides within ``processing_s``:

- not hot and the average reaches the hot code: log, then open at normal drive (``cmd1`` high,
  PWM on ``cmd2`` so the bridge drives forward for ``drive_duty`` of each Timer0 period, whose
  free-running count starts a period at ``pwm_origin_s`` + k/``pwm_hz``; slow decay) for
  ``open_time_s``, then stop (coast);
- hot and the average falls below the code of ``threshold_c − hysteresis_c``: not hot;
- at a tick, the reading below the comparator's release temperature minus ``reset_margin_c``
  while it holds the 555 RESET low: release it, and the reflex is the board's again (a 555
  re-fires while its trigger is held low, so not before).

The Q-sense input is not sampled: a rising edge of Q interrupts the sketch (INT0,
``attachInterrupt(..., RISING)``), which stamps it; the loop logs the reflex at once (its
``EV reflex`` time is the edge's) and pulls the 555 RESET low ``reset_delay_s`` after the
edge (the loop polls that deadline on every pass, a fraction of a millisecond apart), but not
before it has logged the reflex (``reflex_log_s``). An edge
while the reflex is still the brain's (from one edge until RESET is released) is ignored.

Codes are those of a 10-bit ADC referenced to the logic rail, ``floor(1024 V / V_ref)``; the
hot/clear/re-arm decisions use the sketch's own table arithmetic (see
:func:`firmware_constants`), so they fall on the same ticks as the real firmware's.
Between events the loop's samples are not stepped one by one: the first tick that changes
the brain's state is found by bisection on the board's closed-form trajectory, so a long quiet
hold costs no more than a short one.
"""

from __future__ import annotations

import math
from collections import deque
from functools import lru_cache
from typing import Protocol

import numpy as np

from . import firmware_model as fwm
from .blocks import comparator as cmp
from .blocks import thermistor as ntc
from .errors import SimulationError
from .params import BoardParams

__all__ = ["BehaviouralBrain", "BoardView", "firmware_constants", "firmware_trip_temp_c",
           "adc_code", "adc_code1", "ADC_COUNTS"]

ADC_COUNTS = 1024
#: Longest stretch of ticks (up to the next board event) scanned tick by tick from one
#: prediction call; longer ones are bisected.
DIRECT_TICKS = 64


class BoardView(Protocol):
    """What the brain reads and drives on the simulated board (the simulator's
    controller-facing API; the brain does not import the engine)."""

    t_s: float

    def set_pin(self, name: str, level: bool) -> None: ...

    def set_pin_pwm(self, name: str, period_s: float, high_fraction: float,
                    origin_s: float = 0.0) -> None: ...

    def predict_divider_v(self, times_s) -> np.ndarray: ...

    def divider_v_at(self, t_s: float) -> float: ...

    def predict_temp_c(self, times_s) -> np.ndarray: ...

    def q_level(self) -> bool: ...

    def emit(self, kind: str, source: str = "board", **data) -> object: ...


def adc_code(v, ref_v: float):
    """10-bit ADC code for input ``v`` (V) with reference ``ref_v`` (V) (ATmega328P
    datasheet: ``ADC = V_in · 1024 / V_ref``, truncated, saturating at 1023)."""
    # minimum/maximum, not np.clip: the same values (NaN included) without clip's
    # per-call Python overhead, which dominates on the few samples of a loop stretch.
    return np.minimum(np.maximum(np.floor(np.asarray(v, dtype=float) * ADC_COUNTS / ref_v),
                                 0.0), ADC_COUNTS - 1.0)


def adc_code1(v: float, ref_v: float) -> int:
    """:func:`adc_code` of one input ``v`` (V), in plain floats.

    Raises
    ------
    ValueError
        If ``v`` is NaN (no code).
    """
    x = v * ADC_COUNTS / ref_v
    if x >= ADC_COUNTS - 1.0:
        return ADC_COUNTS - 1
    if x >= 0.0:
        return int(x)  # truncation is the floor here
    if x != x:
        raise ValueError(f"the ADC input is not a number ({v!r} V)")
    return 0


def _min_sum(m: int, temp_c: float, table: list[int]) -> int:
    """Smallest sum of ``m`` codes the firmware reads as at least ``temp_c`` (°C).

    The sketch averages in 1/64 LSB (``(sum << 6) / m``) and interpolates its table; that
    temperature is monotone in the sum, so bisect on it.
    """
    from .firmware_model import table_temperature_c  # the sketch's own integer arithmetic

    def temp(total: int) -> float:
        return table_temperature_c(((total << 6) // m) / 64.0, table)

    lo, hi = 0, m * (ADC_COUNTS - 1)
    if temp(hi) < temp_c:
        return hi + 1  # never reached
    if temp(lo) >= temp_c:
        return lo
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if temp(mid) >= temp_c:
            hi = mid
        else:
            lo = mid
    return hi


def firmware_constants(p: BoardParams) -> dict[str, int | float]:
    """Constants the firmware is built with, all derived from ``p`` (one source of truth).

    Computed once per parameter set (parameters are frozen; every run of a race builds a
    brain from the same ones); each call returns a fresh dict.

    The sketch converts the average of the last ``averaging`` codes to °C through a table
    generated from the same parameters (:mod:`reflexsim.mcu.fwconfig`) and compares
    temperatures; the equivalent thresholds on the sum of codes are given here.

    Returns
    -------
    dict
        ``sum_hot_on`` (hot once the sum reaches it), ``sum_hot_off`` (not hot below it),
        ``sum_rearm`` (RESET released below it); ``code_hot_on`` etc., the same thresholds as
        a steady single code; ``pwm_value`` (``analogWrite`` value on IN2 while opening),
        ``forward_fraction``, ``sample_period_us``, ``open_time_ms``, ``reset_delay_ms``,
        ``averaging``, ``comparator_release_c``.
    """
    return dict(_firmware_constants(p))


@lru_cache(maxsize=256)
def _firmware_constants(p: BoardParams) -> dict[str, int | float]:
    from .firmware_model import rearm_temperature_c, temperature_table_cx100

    b = p.brain
    m = b.averaging
    table = temperature_table_cx100(p)
    # The sketch holds thresholds in 0.01 °C.
    on = _min_sum(m, round(b.threshold_c * 100) / 100.0, table)
    off = _min_sum(m, round((b.threshold_c - b.hysteresis_c) * 100) / 100.0, table)
    rearm = _min_sum(m, round(rearm_temperature_c(p) * 100) / 100.0, table)
    v, ib = p.supply.logic_v, p.comparator.bias_current_a
    t_rel = float(ntc.divider_temperature_c(cmp.release_threshold_v(v, p.comparator), v, ib,
                                            p.thermistor))
    pwm = fwm.pwm_value(b.drive_duty)
    return {
        "sum_hot_on": on,
        "sum_hot_off": off,
        "sum_rearm": rearm,
        "code_hot_on": -(-on // m),
        "code_hot_off": -(-off // m),
        "code_reset_release": -(-rearm // m),
        "pwm_value": pwm,
        "forward_fraction": fwm.forward_fraction(pwm),
        "sample_period_us": int(round(b.sample_period_s * 1e6)),
        "open_time_ms": int(round(b.open_time_s * 1e3)),
        "reset_delay_ms": int(round(b.reset_delay_s * 1e3)),
        "averaging": m,
        "comparator_release_c": t_rel,
    }


def firmware_trip_temp_c(p: BoardParams) -> float | None:
    """Lowest steady bead temperature (°C) at which the firmware decides "hot": where the
    divider reaches the code ``code_hot_on`` (all samples of the average equal); ``None``
    if no code reaches it."""
    code = int(firmware_constants(p)["code_hot_on"])
    if code > ADC_COUNTS - 1:
        return None
    v, ib = p.supply.logic_v, p.comparator.bias_current_a
    t = float(ntc.divider_temperature_c(code * v / ADC_COUNTS, v, ib, p.thermistor))
    return t if math.isfinite(t) else None


class BehaviouralBrain:
    """The firmware's timing as a :class:`~reflexsim.engine.Controller` (of any simulator
    offering :class:`BoardView`).

    Parameters
    ----------
    p : BoardParams
        Parameters (``p.brain`` for the firmware's settings).
    """

    def __init__(self, p: BoardParams) -> None:
        self.p = p
        self.b = p.brain
        self.k = firmware_constants(p)
        self.window: deque[int] = deque(maxlen=self.b.averaging)
        self.hot = False
        #: The Q level last seen (an edge is a change of it), and whether the reflex is the
        #: brain's (from a sensed edge until RESET is released again).
        self.q_level = False
        self.reflex_active = False
        self.reset_asserted = False
        self.next_tick = 0  # tick k at boot_s + k sample_period_s
        self.pending: list[tuple[float, str, object]] = []  # (time, what, payload)

    # ---------------------------------------------------------------- Controller
    def start(self, sim: BoardView) -> None:
        """Boot: hold the grip (brake), RESET released."""
        sim.set_pin("cmd1", True)
        sim.set_pin("cmd2", True)
        sim.set_pin("reset_n", True)
        self.q_level = bool(sim.q_level())

    def _watch_q(self, sim: BoardView) -> None:
        """Q's rising edge (INT0): the brain is consulted after every board event, so a
        change of Q found now happened now; the sketch acts on it at once."""
        q = bool(sim.q_level())
        if q != self.q_level:
            self.q_level = q
            if q and not self.reflex_active:
                self.reflex_active = True
                self.pending.append((sim.t_s, "reflex", sim.t_s))

    def _tick_time(self, k: int) -> float:
        return self.b.boot_s + k * self.b.sample_period_s

    def next_action_s(self, sim: BoardView, t_limit_s: float) -> float:
        """Find the first loop tick up to ``t_limit_s`` that changes the brain's state.

        Until the next internal event the bead temperature is one exponential, so the ADC
        codes of successive ticks are monotone, and so is each moving-average condition once
        the window holds only codes of this stretch. Up to :data:`DIRECT_TICKS` ticks (the
        usual case: the board's PWM edges come every millisecond) the codes are predicted in
        one call and scanned with a running sum; a longer quiet stretch is scanned over its
        first ``averaging - 1`` ticks and bisected over the rest, with O(log n) closed-form
        evaluations however long it is.
        """
        b = self.b
        self._watch_q(sim)
        t_pend = min((t for t, _, _ in self.pending), default=math.inf)
        horizon = min(t_limit_s, t_pend)
        k0 = self.next_tick
        if self._tick_time(k0) + b.sh_delay_s > horizon:
            return t_pend
        k1 = int(math.floor((horizon - b.sh_delay_s - b.boot_s) / b.sample_period_s))
        while self._tick_time(k1) + b.sh_delay_s > horizon:  # floor rounding
            k1 -= 1
        if k1 < k0:
            return t_pend
        m = b.averaging
        if not self.window:
            self._push(self._codes(sim, range(k0, k0 + 1))[0])
        # Ticks scanned one by one from a single prediction: a short stretch entirely, a long
        # one over its first m - 1 ticks, whose windows still hold codes from before k0 (a
        # trajectory that may have turned, e.g. at the end of contact): only past them is
        # every window's sum monotone and bisection valid.
        scan_end = k1 if k1 - k0 < DIRECT_TICKS else min(k1, k0 + m - 2)
        code = None
        i: int | None
        if scan_end >= k0:
            codes = self._codes(sim, range(k0, scan_end + 1))
            j = self._scan(codes)
            if j is not None:
                for c in codes[max(0, j - m):j]:
                    self._push(c)
                i, code = k0 + j, codes[j]
            else:
                for c in codes[-m:]:
                    self._push(c)
                self.next_tick = scan_end + 1
                if scan_end == k1:
                    return t_pend
                i = self._first_tick(sim, scan_end + 1, k1)
        else:
            i = self._first_tick(sim, k0, k1)
        if code is None:
            if i is None:
                self._consume(sim, k1)
                return t_pend
            self._consume(sim, i - 1)
            code = self._codes(sim, range(i, i + 1))[0]
        assert i is not None  # a code was found at tick i, by the scan or the search
        self.next_tick = i + 1
        t_act = self._tick_time(i) + b.conversion_s + b.processing_s
        self.pending.append((t_act, "tick", code))
        return min(t_act, t_pend)

    def _scan(self, codes: list[int]) -> int | None:
        """Index of the first of ``codes`` (the ticks from ``next_tick`` on) after which the
        window meets a state-changing condition; ``None`` if none does."""
        old = list(self.window)
        seq = old + codes
        total = sum(old)
        for j, c in enumerate(codes):
            total += c - seq[j]
            if self._conditions(total):
                return j
        return None

    def _codes(self, sim: BoardView, ks: range) -> list[int]:
        """ADC codes of ticks ``ks``, one closed-form evaluation each: the ticks of a
        stretch are few (one or two between PWM edges), where arrays cost more than they
        save."""
        period, sh = self.b.sample_period_s, self.b.sh_delay_s + self.b.boot_s
        ref = self.p.supply.logic_v
        at = sim.divider_v_at
        try:
            return [adc_code1(at(k * period + sh), ref) for k in ks]
        except ValueError as exc:
            raise SimulationError("brain", ks[0] * period + sh,
                                  f"{exc} at a sample of ticks {ks[0]}..{ks[-1]}") from None

    def _sums(self, sim: BoardView, k: int, k0: int) -> int:
        """Sum of the window as it would stand after tick ``k`` (ticks from ``k0`` new)."""
        m = self.b.averaging
        lo = max(k0, k - m + 1)
        new = self._codes(sim, range(lo, k + 1))
        old = list(self.window)[len(self.window) - (m - len(new)):] if len(new) < m else []
        return sum(new) + sum(old)

    def _conditions(self, total: int) -> bool:
        k = self.k
        hit = total < k["sum_hot_off"] if self.hot else total >= k["sum_hot_on"]
        if self.reset_asserted:
            hit = hit or total < k["sum_rearm"]
        return hit

    def _first_tick(self, sim: BoardView, k0: int, k1: int) -> int | None:
        """First tick in ``[k0, k1]`` whose window meets a state-changing condition.

        Called once every window from ``k0`` on holds only codes of the current stretch (see
        :meth:`next_action_s`): each condition is then monotone in the tick index, and, the
        first tick failing them all, so is their disjunction (a suffix of the range).
        """
        first, last = self._conditions(self._sums(sim, k0, k0)), self._conditions(
            self._sums(sim, k1, k0))
        if first:
            return k0
        if not last:
            return None
        lo, hi = k0, k1  # cond(lo) false, cond(hi) true
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if self._conditions(self._sums(sim, mid, k0)):
                hi = mid
            else:
                lo = mid
        return hi

    def _consume(self, sim: BoardView, k_last: int) -> None:
        """Ticks up to ``k_last`` changed nothing: keep only the window they leave."""
        k0 = self.next_tick
        if k_last >= k0:
            m = self.b.averaging
            for c in self._codes(sim, range(max(k0, k_last - m + 1), k_last + 1)):
                self._push(c)
            self.next_tick = k_last + 1

    def _push(self, code: int) -> None:
        if not self.window:
            self.window.extend([code] * self.b.averaging)  # the sketch pre-fills at boot
        else:
            self.window.append(code)

    def act(self, sim: BoardView) -> None:
        """Run every pending action due now."""
        due = [x for x in self.pending if x[0] <= sim.t_s]
        self.pending = [x for x in self.pending if x[0] > sim.t_s]
        for _, what, payload in sorted(due, key=lambda x: x[0]):
            getattr(self, f"_do_{what}")(sim, payload)

    # ---------------------------------------------------------------- actions
    def _do_reflex(self, sim: BoardView, t_edge_s: float) -> None:
        sim.emit("brain.reflex_sensed", source="brain")
        b = self.b
        self.pending.append((t_edge_s + float(fwm.reset_after_edge_s(b.reset_delay_s,
                                                                     b.reflex_log_s)),
                             "assert_reset", None))

    def _do_tick(self, sim: BoardView, code: int) -> None:
        b, k = self.b, self.k
        self._push(code)
        total = sum(self.window)
        m = b.averaging
        if not self.hot and total >= k["sum_hot_on"]:
            self.hot = True
            temp = float(sim.predict_temp_c([sim.t_s])[0])
            sim.emit("brain.detect", source="brain", adc_avg=total / m, temp_bead_c=temp)
            sim.emit("brain.release_cmd", source="brain", duty=k["forward_fraction"])
            sim.set_pin("cmd1", True)
            self._start_pwm(sim)
            self.pending.append((sim.t_s + b.open_time_s, "stop", None))
        elif self.hot and total < k["sum_hot_off"]:
            self.hot = False
            sim.emit("brain.clear", source="brain", adc_avg=total / m)
        if self.reset_asserted and total < k["sum_rearm"]:
            self.reset_asserted = False
            self.reflex_active = False
            sim.set_pin("reset_n", True)

    def _start_pwm(self, sim: BoardView) -> None:
        """``analogWrite`` on ``cmd2``: Timer0 fast PWM, non-inverting, high from each BOTTOM
        (``pwm_origin_s`` + k/``pwm_hz``) for ``1 − forward_fraction`` of the period. The pin
        keeps its level until the waveform's next edge (the compare match, or BOTTOM when the
        count is past it), as simavr 1.6 connects the output (the ATmega328P datasheet has
        the pin take the OC0A register at once: low after reset, up to a period earlier)."""
        b = self.b
        period = 1.0 / b.pwm_hz
        high = 1.0 - float(self.k["forward_fraction"])
        if not 0.0 < high < 1.0:  # analogWrite(pin, 0 or 255) writes the pin: no waveform
            self._do_pwm(sim, high)
            return
        k = math.floor((sim.t_s - b.pwm_origin_s) / period)
        phase = sim.t_s - b.pwm_origin_s - k * period
        edge = b.pwm_origin_s + (k + (high if phase < high * period else 1.0)) * period
        self.pending.append((max(edge, sim.t_s), "pwm", high))

    def _do_pwm(self, sim: BoardView, high: float) -> None:
        sim.set_pin_pwm("cmd2", 1.0 / self.b.pwm_hz, high, origin_s=self.b.pwm_origin_s)

    def _do_assert_reset(self, sim: BoardView, _payload) -> None:
        self.reset_asserted = True
        sim.set_pin("reset_n", False)

    def _do_stop(self, sim: BoardView, _payload) -> None:
        self.pending = [x for x in self.pending if x[1] != "pwm"]  # not yet connected
        sim.emit("brain.stop_cmd", source="brain")
        sim.set_pin("cmd1", False)
        sim.set_pin("cmd2", False)
