"""Co-simulation: the behavioural board (:mod:`reflexsim.engine`) with the real firmware on an
emulated ATmega328P as its brain.

:class:`FirmwareBrain` is an engine *controller*. It runs the MCU ahead only up to the board's
next own event (the engine's ``t_limit``), handing back to the engine only at output-pin
edges (D5 ``cmd1``, D6 ``cmd2`` with each PWM edge, D7 ``reset_n``). The ADC value at each
sample-and-hold instant (1.5 ADC clocks after ``ADC_IRQ_OUT_TRIGGER``, a cycle timer in the
shim) comes from the board's known trajectory up to ``t_limit``
(:meth:`~reflexsim.engine.Simulator.predict_temp_c`; the same number the engine would
reach there): the shim serves it from a schedule of that trajectory
(:mod:`reflexsim.mcu.schedule`, rebuilt whenever the bead's trajectory changes) without
stopping; an instant it cannot decide (within cycles of a code change, after an output edge
the board has not applied, past ``t_limit``) stops the MCU and is served here, on the spot
or, if an output edge comes first, after the engine applied it. Pin edges, sample instants
and UART bytes are buffered in C with cycle stamps and drained in batches. So:

- the H-bridge inputs follow the MCU pins edge by edge, at their cycle stamps;
- A0 gets the divider voltage of the board at the sampling instant (datasheet code);
- the Q-sense input D2 follows the 555 output at the board's event time;
- firmware UART lines (``EV <micros> <kind> ...*HH``, see PROTOCOL.md) become events with
  ``source="firmware"`` on the time base of ``micros()``, merged into the board's event
  stream. ``micros()`` counts from the Timer0 start in ``init()``, after the C start-up
  code, so it lags the reset by that start-up (about 0.1 ms with the Arduino core in simavr:
  a toggle the simulator timed at 102.75 µs printed 12 µs) and has 4 µs resolution; an
  ``EV`` time is early by that lag, a decision taken from the pins (no ``EV`` line) is not.

Times: the MCU may overshoot a stop by one instruction (≤ 5 cycles, 0.31 µs); its pin edges
are applied at their own cycle times, except during the pin set-up (:data:`SETUP_WINDOW_S`
from the first change of a mapped output), whose final levels reach the board at once.

A sketch that does something else is told, not mis-timed: a crash raises
:class:`~reflexsim.mcu.simavr.FirmwareCrashed` (one line); a sleep with interrupts disabled
freezes the MCU (:attr:`FirmwareBrain.frozen`) and the board runs on; a race run stops the
MCU after :data:`MAX_EDGES` output edges; :meth:`FirmwareBrain.run_warnings` lists what makes
a run only partly meaningful (unwired outputs, Timer1/2 PWM, another baud rate, a saturated
or unconnected ADC input, EEPROM accesses simavr does not make wait for a write).

A mapped output the firmware turns back into an input (``pinMode(INPUT)`` or
``INPUT_PULLUP`` mid-run: its DDR bit cleared) no longer drives the board: from that cycle
the board's input takes its undriven level, as after a reset (:attr:`FirmwareBrain.inputs`
records when); ``pinMode(OUTPUT)`` drives it again with its PORT bit.

:func:`~reflexsim.mcu.replay.replay_free_running` feeds the recorded stimulus back into a
free-running MCU from C: the fair reference of ``benchmarks/bench_cosim.py``.
"""

from __future__ import annotations

import bisect
import math
from operator import attrgetter
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from ..board import paper_board
from ..engine import SimResult, Simulator, run
from ..params import BoardParams, McuParams
from .build import build_firmware
from .diagnose import UART_BAUD_TOLERANCE, RunDiagnostics
from .replay import recorded_stimulus, replay_free_running
from .schedule import adc_schedule
from .shim import STOP_PIN, STOP_SAMPLE
from .simavr import ADMUX_ADDR, FirmwareHalted, Mcu, PinChange, simavr_millivolts

if TYPE_CHECKING:
    from ..board import ReflexBoard

__all__ = ["FirmwareBrain", "simulate_cosim", "cosim_path", "PIN_MAP", "FIRMWARE_KINDS",
           "recorded_stimulus", "replay_free_running", "MAX_EDGES", "UART_BAUD_TOLERANCE",
           "SETUP_WINDOW_S"]

#: MCU pin → board pin (outputs) of the project's sketch (the ``[mcu]`` defaults); a
#: :class:`FirmwareBrain` uses its board's ``[mcu]`` table (:attr:`FirmwareBrain.pin_map`).
PIN_MAP = McuParams().output_pins()
Q_SENSE_PIN = McuParams().q_sense_pin
ADC_CHANNEL = McuParams().thermistor_adc

#: Longest stretch (s) one ADC schedule covers (:mod:`.schedule`); a run's end caps it.
SCHEDULE_SPAN_S = 2.0

#: Output edges (bridge and RESET pins) one co-simulated race run hands to the board at
#: most. Each costs a hand-over to the engine (about 0.3 ms of wall time here), so the cap
#: bounds a run of a sketch that toggles its outputs for ever without opening (a 20 kHz
#: RESET toggle, a PWM that never ends) to about ten seconds; Timer0's 976 Hz PWM (two edges
#: a period) runs ten simulated seconds under it, far past any race's decision.
MAX_EDGES = 20_000

#: The firmware's pin set-up (s): changes of the ``[mcu]`` outputs within this time of the
#: first one are applied to the board together at its end. setup()'s pinMode/digitalWrite
#: calls (about 5 µs each) pass the bridge inputs through 00, 01 or 10 for microseconds
#: (pinMode(OUTPUT) before digitalWrite(HIGH) drives the pin low first), which a real motor
#: does not notice; applied one by one they would count as an opening at boot. A handful of
#: calls fit well inside; an opening decided on the first conversion (200 µs) falls after.
SETUP_WINDOW_S = 150e-6

#: Firmware line kinds → event kinds.
FIRMWARE_KINDS = {
    "detect": "brain.detect",
    "clear": "brain.clear",
    "open": "brain.release_cmd",
    "stop": "brain.stop_cmd",
    "reflex": "brain.reflex_sensed",
    # The board's own release.clear is exact; the firmware's report of its sensor is a
    # separate kind so the two do not mix in the merged stream.
    "release": "brain.release_sensed",
}


class FirmwareBrain(RunDiagnostics):
    """Engine controller running the real sketch in simavr (its warnings:
    :class:`~reflexsim.mcu.diagnose.RunDiagnostics`).

    Parameters
    ----------
    elf : path
        Firmware built for this board (:func:`reflexsim.mcu.build.build_firmware`).
    p : BoardParams
        Board parameters (logic rail = the MCU's VCC and AVCC; ``p.mcu`` the pin map).
    serve_in_c : bool
        Serve the ADC samples the board's known trajectory decides from C
        (:mod:`reflexsim.mcu.schedule`), without stopping the MCU; False stops at every
        sample and serves it here (the same values: a test compares both).
    """

    def __init__(self, elf: str | Path, p: BoardParams, *, serve_in_c: bool = True,
                 max_edges: int | None = None) -> None:
        self.mcu = Mcu(elf, vcc_v=p.supply.logic_v)
        #: Output edges handed to the board at most (None: no cap); past it the MCU is
        #: frozen (:attr:`frozen`) and the board runs on with the pins' last levels.
        self.max_edges = max_edges
        self.edges = 0
        #: Why and when (s) the MCU stopped running for good, or None: it slept with
        #: interrupts disabled, or it reached :attr:`max_edges`.
        self.frozen: tuple[float, str] | None = None
        self.uart_baud = p.mcu.uart_baud
        self._setup_end: int | None = None  # cycle the pin set-up window ends
        self._setup_levels: dict[str, int] = {}
        self._setup_done = False
        #: MCU output pin → board input (``cmd1``, ``cmd2``, ``reset_n``), from ``p.mcu``.
        self.pin_map = p.mcu.output_pins()
        self.q_pin = p.mcu.q_sense_pin
        self.release_pin = p.mcu.release_sense_pin
        self.adc_channel = p.mcu.thermistor_adc
        self.mcu.watch(self.pin_map, stop=True)
        self.mcu.watch([self.q_pin, self.release_pin], stop=False)
        self.f = self.mcu.freq_hz
        self._pending: list[tuple[int, int, str, int]] = []  # (cycle, seq, kind, value)
        self._seq = 0
        self._q = False
        self._released = False
        self._rx = ""
        self.lines: list[tuple[float, str]] = []
        #: Every MCU pin change seen (cycle stamps), for VCD export.
        self.pin_log: list[PinChange] = []
        self._temp_t: list[float] = []
        self._temp_c: list[float | None] = []
        self._temp_unknown: list[int] = []  # indices into _temp_c served from C, not valued
        #: Every ADC input raised, in sample order: ``(channel, mV on simavr's scale)``
        #: (replayed by :func:`replay_free_running`).
        self.adc_log: list[tuple[int, int]] = []
        #: Thermistor samples of the whole run and how many read full scale (1023), each
        #: against the ADC reference selected when it was taken.
        self.adc_counts = [0, 0]
        self._sched_vref = 0
        self.t_end_s = p.scenario.duration_s
        #: The object's contact (s): EEPROM waits from then on are told (run_warnings).
        self.contact_s = p.scenario.contact_s
        self._samples: list[tuple[int, int]] = []  # (sample cycle, channel) not yet raised
        self._cmd: dict[str, bool] = {}
        #: When the MCU first commanded the bridge open (``cmd1`` high, ``cmd2`` low), s,
        #: and the bead temperature then (°C).
        self.first_open_cmd_s: float | None = None
        self.first_open_temp_c: float | None = None
        #: Since when (s) the firmware has held the 555's RESET low, or None (high, or
        #: never driven: the board's armed default).
        self.reset_low_since_s: float | None = None
        #: When (s) the MCU reset after power-on (its watchdog, ...), in order.
        self.resets_s: list[float] = []
        self._undriven: dict[str, bool] = {}
        #: Each time the firmware made a mapped pin an input (DDR bit clear while it runs:
        #: ``pinMode(INPUT)``, or a PORT write on it while it is one), in order: ``(t_s,
        #: MCU pin, pulled up)``; the board's input then takes its undriven level.
        self.inputs: list[tuple[float, str, bool]] = []
        self.serve_in_c = serve_in_c
        #: Schedules built (:mod:`reflexsim.mcu.schedule`) and samples served from them.
        self.schedules_built = 0
        self.samples_served_in_c = 0
        self._sched_probe_s = math.nan
        self._sched_key: tuple[Any, float] | None = None
        self._sched_refs = -1
        self._sched_c1 = 0
        self._sched_token: object | None = None  # the bead's anchor the key was taken on
        self._end_t, self._end_c = math.nan, 0
        self._rescheduled = 0
        if serve_in_c:
            self.mcu.serve_samples(self.adc_channel)
            self.mcu.set_stops(pin=True)
        else:
            self.mcu.set_stops(pin=True, sample=True)

    def _flush_setup(self, sim: Simulator) -> None:
        """Hand the pin set-up's final levels to the board at the window's end
        (:data:`SETUP_WINDOW_S`), those that differ from what the board has."""
        if self._setup_done or self._setup_end is None:
            return
        self._setup_done = True
        for kind, level in self._setup_levels.items():
            if bool(level) != sim.pin_level(kind):
                self._push(self._setup_end, kind, level)
            elif kind not in self._cmd:
                self._cmd[kind] = bool(level)
        self._setup_levels.clear()

    def _freeze(self, sim: Simulator, t_s: float, why: str) -> None:
        """Stop running the MCU for good from ``t_s`` (s): its pins keep their levels."""
        self._flush_setup(sim)
        self.frozen = (t_s, why)
        self.t_end_s = min(self.t_end_s, t_s)

    def _mcu_reset(self, sim: Simulator) -> None:
        """The MCU reset (its watchdog, or any reset after power-on): every pin is an input
        (high-impedance) from the reset's cycle, so the board's inputs take their undriven
        levels there (:attr:`undriven`, what the board holds before the firmware drives
        them); a pin set-up window ended before is handed over first, one the reset cut
        short is dropped, and the re-run setup() gets its own window, as at power-on."""
        for cycle in self.mcu.resets:
            self.resets_s.append(cycle / self.f)
            if self._setup_end is not None and self._setup_end <= cycle:
                self._flush_setup(sim)
            for kind, level in self._undriven.items():
                self._push(cycle, kind, int(level))
            self._samples = [smp for smp in self._samples if smp[0] < cycle]  # aborted
            self._setup_levels.clear()
            self._setup_end, self._setup_done = None, False
        self.mcu.resets.clear()

    def _input_level(self, c: PinChange) -> int:
        """The board's level on a mapped pin the firmware made an input (``c.driven``
        False): nothing drives the board's input, so it takes its undriven level
        (:attr:`undriven`). With the pin's pull-up on (``INPUT_PULLUP``, ``c.level`` 1:
        20-50 kΩ to VCC, ATmega328P datasheet 29.2) the level is the same where the board
        pulls its input high (the paper's board: every input); where it pulls low, the two
        make a divider the board's parameters do not describe, and the board's level is
        kept (:meth:`input_warnings` tells). Recorded in :attr:`inputs`."""
        self.inputs.append((c.cycle / self.f, c.pin, bool(c.level)))
        return int(self._undriven[self.pin_map[c.pin]])

    @property
    def undriven(self) -> dict[str, bool]:
        """The board's input levels while no MCU pin drives them (at power-on and after a
        reset): ``{"cmd1": True, "cmd2": True, "reset_n": True}`` on the paper's board."""
        return dict(self._undriven)

    # ---------------------------------------------------------------- controller protocol
    def start(self, sim: Simulator) -> None:
        """Drive the Q-sense and release-sensor inputs with their initial levels."""
        self._undriven = {kind: sim.pin_level(kind) for kind in self.pin_map.values()}
        self._q = bool(sim.q_level())
        self.mcu.set_pin(self.q_pin, self._q)
        self._released = bool(sim.release_level())
        self.mcu.set_pin(self.release_pin, self._released)

    def next_action_s(self, sim: Simulator, t_limit_s: float) -> float:
        """Run the MCU up to ``t_limit_s`` or its next output edge.

        ADC samples before ``t_limit_s`` with no MCU output edge before them are served
        without handing back to the engine: the board's trajectory up to ``t_limit_s`` is
        known (:meth:`Simulator.predict_temp_c`), so the divider voltage at the sampling
        instant is the one the engine would reach there. With ``serve_in_c`` the shim
        serves them from a schedule of that trajectory (rebuilt when the trajectory
        changes); the few it cannot decide stop the MCU and are served here.
        """
        m = self.mcu
        q = bool(sim.q_level())
        if q != self._q:
            self._q = q
            m.set_pin(self.q_pin, q)
        released = bool(sim.release_level())
        if released != self._released:
            self._released = released
            m.set_pin(self.release_pin, released)
        t_lim = min(t_limit_s, self.t_end_s)
        limit = m.cycles(t_lim)
        if self.serve_in_c:
            self._prepare_schedule(sim, t_lim)
        pending = self._pending
        # Pending actions happened already (their cycles are past): hand them over first.
        if not pending and m.cycle < limit and self.frozen is None:
            while True:
                try:
                    stop = m.run_mask(limit)
                except FirmwareHalted as exc:
                    self._collect(sim, t_lim)
                    self._freeze(sim, exc.cycle / self.f, f"{exc}; its pins hold their levels "
                                 "from then on")
                    break
                self._collect(sim, t_lim)
                if pending or not stop & (STOP_PIN | STOP_SAMPLE):
                    break  # an action to hand over, or the limit reached
        if self._temp_unknown:
            self._value_temps(sim)
        return pending[0][0] / self.f if pending else math.inf

    def act(self, sim: Simulator) -> None:
        """Apply every MCU action due at ``sim.t_s``."""
        due_cycle = self.mcu.cycles(sim.t_s)
        while self._pending and self._pending[0][0] <= due_cycle:
            cycle, _, kind, value = self._pending.pop(0)
            if kind == "adc":
                self._raise_adc(sim.t_s, float(sim.value("temp")[0]), sim.divider_v())
                continue
            # every pin change of this cycle at once (one instruction may write a PORTx)
            levels = {kind: bool(value)}
            while self._pending and self._pending[0][0] == cycle \
                    and self._pending[0][2] != "adc":
                _, _, k, v = self._pending.pop(0)
                levels[k] = bool(v)
            sim.set_pins(levels)
            self._cmd.update(levels)
            if "reset_n" in levels:
                self.reset_low_since_s = None if levels["reset_n"] else (
                    sim.t_s if self.reset_low_since_s is None else self.reset_low_since_s)
            if (self.first_open_cmd_s is None and self._cmd.get("cmd1") is True
                    and self._cmd.get("cmd2") is False):
                self.first_open_cmd_s = sim.t_s
                self.first_open_temp_c = float(sim.value("temp")[0])

    def _raise_adc(self, t_s: float, temp_c: float, v: float) -> None:
        vref = self.mcu.vref_mv()
        mv = simavr_millivolts(v, vref)
        self.adc_counts[0] += 1
        self.adc_counts[1] += mv >= vref
        self.mcu.set_adc_raw_mv(self.adc_channel, mv)
        self.adc_log.append((self.adc_channel, mv))
        self._temp_t.append(t_s)
        self._temp_c.append(temp_c)

    # ---------------------------------------------------------------- served samples
    def _trajectory_key(self, sim: Simulator, t_s: float) -> tuple[Any, float]:
        """What identifies the bead's trajectory: its flow and its value at ``t_s``."""
        if hasattr(sim, "anchor_flow") and hasattr(sim, "value0"):
            return sim.anchor_flow("temp"), sim.value0("temp", t_s)
        return None, float(sim.predict_temp_c([t_s])[0])

    def _prepare_schedule(self, sim: Simulator, t_lim: float) -> None:
        """Rebuild the shim's schedule if the bead's trajectory changed; serve from it only
        before ``t_lim`` (s), the board's next own event."""
        token = sim.anchor_token("temp") if hasattr(sim, "anchor_token") else None
        if self.mcu.cycle >= self._sched_c1:
            self._build_schedule(sim)
        elif token is None or token is not self._sched_token:
            # The bead re-anchored (or no token to tell): rebuild if its trajectory changed.
            key = self._trajectory_key(sim, self._sched_probe_s)
            if self._sched_key is None or key[0] is not self._sched_key[0] \
                    or key[1] != self._sched_key[1]:
                self._build_schedule(sim)
        self._sched_token = token
        self.mcu.set_schedule_end(self._first_cycle_at(t_lim))

    def _build_schedule(self, sim: Simulator) -> None:
        """Load a schedule of the bead's trajectory from now to the end of the run, for the
        ADC reference the firmware has selected."""
        m = self.mcu
        c0 = m.cycle
        t1 = min(self.t_end_s, c0 / self.f + SCHEDULE_SPAN_S)
        c1 = max(c0 + 1, m.cycles(t1) + 1)
        self._sched_c1 = c1
        self._sched_refs = m.read_io(ADMUX_ADDR) >> 6
        self._sched_vref = m.vref_mv()
        sched = adc_schedule(sim, c0, c1, self.f, self._sched_vref)
        if sched is None:
            m.load_schedule([], [], [], self._sched_refs)
        else:
            m.load_schedule(*sched, self._sched_refs)
        self.schedules_built += 1
        self._sched_probe_s = c1 / self.f
        self._sched_key = self._trajectory_key(sim, self._sched_probe_s)

    def _first_cycle_at(self, t_s: float) -> int:
        """The first cycle ``c`` with ``c / f >= t_s``."""
        if t_s == self._end_t:
            return self._end_c
        self._end_t, self._end_c = t_s, self._first_cycle_at_uncached(t_s)
        return self._end_c

    def _first_cycle_at_uncached(self, t_s: float) -> int:
        if not math.isfinite(t_s):
            return 2**64 - 1
        c = max(0, math.ceil(t_s * self.f))
        while c > 0 and (c - 1) / self.f >= t_s:
            c -= 1
        while c / self.f < t_s:
            c += 1
        return c

    def _value_temps(self, sim: Simulator) -> None:
        """Bead temperatures at the samples served from C, for a simulator without the
        one-time :meth:`~reflexsim.engine.Simulator.value` (the trajectory is the one the
        schedule was built from until the engine moves on)."""
        idx = self._temp_unknown
        temps = sim.predict_temp_c([self._temp_t[i] for i in idx])
        for i, temp in zip(idx, temps.tolist(), strict=True):
            self._temp_c[i] = temp
        idx.clear()

    # ---------------------------------------------------------------- internals
    def _push(self, cycle: int, kind: str, value: int) -> None:
        self._seq += 1
        bisect.insort(self._pending, (cycle, self._seq, kind, value))

    def _sample(self, sim: Simulator, cycle: int, channel: int, t_lim: float) -> None:
        """Serve the sample at ``cycle`` on ``channel`` here, or defer it to :meth:`act`."""
        if channel != self.adc_channel:
            self.adc_log.append((channel, 0))  # unconnected: simavr reads 0 V
        elif cycle / self.f < t_lim and not (self._pending and self._pending[0][0] <= cycle):
            # Before the board's next own event and before any output edge not yet
            # applied: the board's trajectory there is known.
            t_s = cycle / self.f
            temp = float(sim.predict_temp_c([t_s])[0])
            self._raise_adc(t_s, temp, float(cast("ReflexBoard", sim.board).divider_v(temp)))
        else:  # an edge or a board event comes first: the engine must get there first
            self._push(cycle, "adc", 0)

    def _collect(self, sim: Simulator, t_lim: float) -> None:
        m = self.mcu
        if m.pin_changes:
            self.pin_log.extend(m.pin_changes)
            for c in m.pin_changes:
                if c.pin in self.pin_map and not c.external:
                    kind = self.pin_map[c.pin]
                    level = c.level if c.driven else self._input_level(c)
                    if self._setup_end is None:
                        self._setup_end = c.cycle + round(SETUP_WINDOW_S * self.f)
                    if not self._setup_done and c.cycle <= self._setup_end:
                        self._setup_levels[kind] = level
                    else:
                        self._flush_setup(sim)
                        self._push(c.cycle, kind, level)
                    self.edges += 1
            m.pin_changes.clear()
        if m.resets:
            self._mcu_reset(sim)
        if not self._setup_done and self._setup_end is not None \
                and m.cycle >= self._setup_end:
            self._flush_setup(sim)
        if self.max_edges is not None and self.edges >= self.max_edges \
                and self.frozen is None:
            self._freeze(sim, m.cycle / self.f, f"the firmware toggled its [mcu] outputs "
                         f"{self.edges} times by t = {m.cycle / self.f:.6f} s, the cap of "
                         f"a co-simulated run (MAX_EDGES = {self.max_edges}); the MCU "
                         "was stopped there and the board ran on with its pins' last "
                         "levels")
        if m.sample_log:
            scalar = hasattr(sim, "value0")
            for smp in m.sample_log:
                if smp.served and smp.channel == self.adc_channel:
                    self.adc_log.append((smp.channel, smp.mv))
                    self.adc_counts[0] += 1
                    self.adc_counts[1] += smp.mv >= self._sched_vref
                    t_s = smp.cycle / self.f
                    self._temp_t.append(t_s)
                    if scalar:  # the engine's one-time path: the same trajectory
                        self._temp_c.append(sim.value0("temp", t_s))
                    else:
                        self._temp_unknown.append(len(self._temp_c))
                        self._temp_c.append(None)
                    self.samples_served_in_c += 1
                else:
                    self._sample(sim, smp.cycle, smp.channel, t_lim)
                    if m.read_io(ADMUX_ADDR) >> 6 != self._sched_refs \
                            or smp.cycle >= self._sched_c1:
                        # The firmware selected another reference, or the schedule ran
                        # out: schedule again (up to the same end).
                        self._build_schedule(sim)
                        self._rescheduled += 1
            m.sample_log.clear()
        if m.adc_starts:
            self._samples.extend((a.cycle + a.delay, a.channel) for a in m.adc_starts)
            m.adc_starts.clear()
        while self._samples and self._samples[0][0] <= m.cycle:
            cycle, channel = self._samples.pop(0)
            self._sample(sim, cycle, channel, t_lim)
        if m.uart_out:
            # Each line is stamped with the time its newline was written (UDR0).
            out = m.uart_out
            text = bytes(b.value for b in out).decode("latin-1")
            ends = [out[i].cycle for i, ch in enumerate(text) if ch == "\n"]
            out.clear()
            *done, self._rx = (self._rx + text).split("\n")
            for line, cycle in zip(done, ends, strict=True):
                self._line(sim, line.rstrip("\r"), cycle / self.f)

    def pin_signals(self, t_end_s: float) -> dict[str, list[tuple[float, int]]]:
        """The MCU's pin changes up to ``t_end_s`` (s), where the board's run stopped (the
        MCU may have run a little past it): ``{"mcu_cmd1": [(t_s, level), ...], ...}``. A
        mapped pin the firmware made an input reads the level the board holds it at (its
        undriven level), as a probe on the pin would."""
        names = dict(self.pin_map) | {self.q_pin: "q_sense"}
        sig: dict[str, list[tuple[float, int]]] = {f"mcu_{n}": [] for n in names.values()}
        for c in self.pin_log:
            if c.pin in names and c.cycle / self.f <= t_end_s:
                level = c.level if c.driven else int(self._undriven.get(names[c.pin], c.level))
                sig[f"mcu_{names[c.pin]}"].append((c.cycle / self.f, level))
        return sig

    def forget_before(self, t_s: float) -> None:
        """Drop the pin changes and ADC samples from before ``t_s`` (s): an open-ended run
        (:mod:`.serve`) keeps a window, not hours of 1 kHz samples. What reads the whole run
        (:meth:`adc_warnings`, :func:`recorded_stimulus`, :meth:`pin_signals`) then reads the
        window; a detect line older than it gets no bead temperature from the samples."""
        if self._temp_unknown:  # indices into the samples: value them first
            return
        cycle = self.mcu.cycles(t_s)
        del self.pin_log[:bisect.bisect_left(self.pin_log, cycle, key=attrgetter("cycle"))]
        k = bisect.bisect_left(self._temp_t, t_s)
        del self._temp_t[:k], self._temp_c[:k]
        # the samples of every channel, in order: keep as many as the thermistor's window
        del self.adc_log[:max(0, len(self.adc_log) - 2 * len(self._temp_t))]

    def _bead_temp_at(self, t_s: float) -> float | None:
        if self._temp_unknown:
            raise RuntimeError("bead temperatures of served samples not valued yet")
        if not self._temp_t:
            return None
        i = bisect.bisect_right(self._temp_t, t_s) - 1
        return self._temp_c[max(i, 0)]

    def _line(self, sim: Simulator, line: str, t_uart_s: float) -> None:
        # Protocol lines (firmware/reflex_gripper/PROTOCOL.md): "EV <micros> <kind> k=v ...*HH";
        # lines with a bad checksum, replies and telemetry are kept in `lines` only.
        from ..device import ProtocolError, parse_event_body, unframe

        self.lines.append((t_uart_s, line))
        try:
            micros, fw_kind, fields = parse_event_body(unframe(line))
        except ProtocolError:
            return
        t_s = micros * 1e-6
        data: dict[str, Any] = {"uart_t_s": t_uart_s, **fields}
        if "temp_cx100" in data:
            data["temp_fw_c"] = data.pop("temp_cx100") / 100.0
        kind = FIRMWARE_KINDS.get(fw_kind)
        if kind is None:
            kind, data["event"] = "brain.log", fw_kind
        if kind == "brain.detect":
            if self._temp_unknown:
                self._value_temps(sim)
            temp = self._bead_temp_at(t_s)
            if temp is None:  # no ADC sample yet (a sketch that does not read the ADC)
                temp = data.get("temp_fw_c")
            if temp is None:  # the board's trajectory from now (the line is not older)
                temp = float(sim.predict_temp_c([max(t_s, sim.t_s)])[0])
            data["temp_bead_c"] = temp
        sim.events.emit(t_s, "firmware", kind, **data)


def simulate_cosim(p: BoardParams, *, elf: str | Path | None = None, record: bool = True,
                   until: str = "settled", stop_kinds: tuple[str, ...] = ()
                   ) -> tuple[SimResult, FirmwareBrain]:
    """Simulate ``p`` with the real firmware as the brain, up to ``p.scenario.duration_s``.

    ``until`` is as for :func:`reflexsim.simulation.simulate` (``"settled"`` stops once nothing
    can happen any more, ``"duration"`` runs the whole ``duration_s``); ``stop_kinds`` stops
    right after the first event of one of those kinds.

    Returns the result (board and firmware events merged) and the controller (its MCU holds
    the pin changes, its ``lines`` the UART text). A sketch that reports no ``EV detect`` line
    gets a ``brain.detect`` event (``from_pins=True``) at its first opening command on the
    bridge pins (``cmd1`` high, ``cmd2`` low), so the race measures any sketch.
    """
    _, brain, result = cosim_path(p, elf=elf, record=record, until=until,
                                  stop_kinds=stop_kinds)
    return result, brain


def cosim_path(p: BoardParams, *, elf: str | Path | None = None, record: bool = True,
               until: str = "settled", stop_kinds: tuple[str, ...] = (),
               max_edges: int | None = None
               ) -> tuple[Simulator, FirmwareBrain, SimResult]:
    """One co-simulated run as :func:`simulate_cosim`, returning also the simulator, so that
    a caller can continue the run (``engine.run(sim, brain, t, start=False)``): the
    simulator, the controller and the result. ``max_edges`` caps the MCU's output edges
    (None: :data:`MAX_EDGES`; 0: no cap); past it the run ends and the controller's
    :attr:`FirmwareBrain.frozen` says why."""
    if until not in ("settled", "duration"):
        raise ValueError(f"until must be 'settled' or 'duration', not {until!r}")
    elf = elf or build_firmware(p).elf
    sim = Simulator(paper_board(p), record=record)
    cap = MAX_EDGES if max_edges is None else max_edges
    brain = FirmwareBrain(elf, p, max_edges=cap or None)
    result = run(sim, brain, p.scenario.duration_s, stop_kinds=stop_kinds,
                 settle=until == "settled")
    if not result.events.has("brain.detect") and brain.first_open_cmd_s is not None:
        # A sketch that prints no "EV detect" line: its decision is its first opening command.
        t = brain.first_open_cmd_s
        # The bead temperature at the sketch's last reading before it (as for an EV line),
        # or at the command itself for a sketch that reads no ADC.
        temp = brain._bead_temp_at(t)
        result.events.emit(t, "firmware", "brain.detect", from_pins=True,
                           temp_bead_c=brain.first_open_temp_c if temp is None else temp)
    return sim, brain, result
