"""Board parameters: one frozen dataclass per part, composed into :class:`BoardParams`.

Every figure reflexsim uses comes from here: the behavioural models, the netlists (whose
``.param`` lines are overridden from these objects) and the firmware constants. Each field
declares its unit, allowed range and datasheet source (see :mod:`reflexsim.validation`);
construction validates every field and the cross-part constraints.

TOML layout: one table per part, named like the :class:`BoardParams` fields::

    [comparator]
    pot_ratio = 0.65

    [scenario]
    object_temp_c = 70.0

Unknown tables or keys are errors, never ignored.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from .blocks.comparator import ComparatorParams, trip_threshold_v
from .blocks.fet_inverter import FetInverterParams
from .blocks.gripper import GripperParams
from .blocks.hbridge import SUPPLY_RANGE_V, HBridgeParams
from .blocks.motor import MotorParams
from .blocks.thermal import ThermalParams
from .blocks.thermistor import ThermistorParams, divider_voltage_v
from .blocks.timer555 import Timer555Params, output_level_v
from .errors import UnreadableFileError
from .files import read_regular_file
from .validation import ParameterError, check_fields, choice, param, spec_of

__all__ = [
    "SupplyParams",
    "ScenarioParams",
    "BrainParams",
    "McuParams",
    "BoardParams",
    "ThermalParams",
    "ThermistorParams",
    "ComparatorParams",
    "Timer555Params",
    "FetInverterParams",
    "HBridgeParams",
    "MotorParams",
    "GripperParams",
    "ParameterError",
    "load_toml",
    "dump_toml",
    "from_dict",
    "section_from_dict",
    "read_toml",
    "to_flat_dict",
    "with_value",
    "field_spec",
    "FIRMWARE_LIMITS",
    "TOML_MAX_BYTES",
    "check_runnable",
    "parse_quantity",
    "parse_field_value",
    "parse_assignment",
    "apply_sets",
    "iter_fields",
    "NANO_DIGITAL_PINS",
]

ABS_ZERO_C = -273.15


#: Ranges of the sketch's settings, from its own types and checks (``reflex_gripper.h``:
#: ``RG_*_MIN``/``RG_*_MAX``, enforced there by ``static_assert`` and by ``SET``). A test
#: reads the header and checks these numbers against it.
FIRMWARE_LIMITS: dict[str, tuple[int, int]] = {
    "threshold_cx100": (-4000, 15000),   # int16_t, 0.01 degC
    "hysteresis_cx100": (0, 5000),       # int16_t, 0.01 K
    "open_ms": (1, 60000),               # uint16_t, ms
    "averaging": (1, 64),                # uint16_t sum of 10-bit codes: 64 * 1023 <= 65535
}
_FW = FIRMWARE_LIMITS


@dataclass(frozen=True, slots=True)
class SupplyParams:
    """Supply rails."""

    logic_v: float = param(5.0, "V", 4.5, 5.5,
                           doc="logic rail from the Nano (ATmega328P at 16 MHz needs 4.5–5.5 V)")
    motor_v: float = param(30.0, "V", 0.0, 46.0, lo_open=True,
                           doc="motor supply, also the reflex overdrive voltage (paper: 30 V)")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class ScenarioParams:
    """The race scenario of the paper's Fig. 4: a held object that is (or becomes) hot."""

    ambient_c: float = param(25.0, "degC", ABS_ZERO_C, 500.0, lo_open=True,
                             doc="ambient air temperature")
    object_temp_c: float = param(60.0, "degC", ABS_ZERO_C, 500.0, lo_open=True,
                                 doc="temperature of the held object")
    # 1e7 s (116 days): the emulated Nano (``reflexsim serve``) places objects at absolute
    # device times for as long as it runs.
    contact_s: float = param(0.2, "s", 0.0, 1e7, doc="when the finger starts touching the object")
    duration_s: float = param(3600.0, "s", 0.0, 1e7, lo_open=True,
                              doc="longest simulated time: runs stop earlier, once their "
                                  "outcome is decided (the race) or the board is at rest")
    object_width_m: float = param(0.04, "m", 0.0, 1.0, lo_open=True,
                                  doc="width of the held object (gap when gripped)")
    release_clearance_m: float = param(0.012, "m", 0.0, 1.0, lo_open=True,
                                       doc="gap beyond the object width at which it falls free "
                                           "(pad recovery plus clearance)")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class BrainParams:
    """Timing model of the firmware brain (calibrated against the real sketch in simavr)."""

    sample_period_s: float = param(1e-3, "s", 10e-6, 1.0,
                                   doc="thermistor sample period (micros()-scheduled loop)")
    sh_delay_s: float = param(14e-6, "s", 0.0, 1e-3,
                              doc="loop tick to ADC sample-and-hold (code, ADC clock alignment, "
                                  "1.5 ADC clocks = 12 µs at 125 kHz)")
    conversion_s: float = param(104e-6, "s", 0.0, 1e-2,
                                doc="analogRead duration (13 ADC clocks at 125 kHz)")
    processing_s: float = param(40e-6, "s", 0.0, 1e-1,
                                doc="fixed-point conversion and decision after the conversion")
    averaging: int = param(4, "samples", *_FW["averaging"], integer=True,
                           doc="moving average length over ADC samples")
    threshold_c: float = param(40.0, "degC", _FW["threshold_cx100"][0] / 100,
                               _FW["threshold_cx100"][1] / 100, doc="firmware 'hot' threshold")
    hysteresis_c: float = param(2.0, "K", _FW["hysteresis_cx100"][0] / 100,
                                _FW["hysteresis_cx100"][1] / 100,
                                doc="firmware threshold hysteresis")
    drive_duty: float = param(0.4, "1", 0.0, 1.0, lo_open=True,
                              doc="forward fraction of each PWM period (0.4 of 30 V ≈ 12 V)")
    pwm_hz: float = param(976.5625, "Hz", 1.0, 100e3,
                          doc="PWM frequency (Timer0 fast PWM on D5/D6: 16 MHz/64/256)")
    open_time_s: float = param(0.4, "s", _FW["open_ms"][0] / 1e3, _FW["open_ms"][1] / 1e3,
                               doc="how long the brain drives the gripper open (the sketch "
                                   "keeps it as open_ms, 1..60000 ms in a uint16_t)")
    reset_delay_s: float = param(0.1, "s", 0.0, 100.0,
                                 doc="after sensing Q, wait this long before resetting the 555")
    input_rise_v: float = param(2.6, "V", 1.5, 3.0,
                                doc="Q-sense input switching level, rising (ATmega328P: between "
                                    "V_IL 0.3 Vcc and V_IH 0.6 Vcc)")
    input_fall_v: float = param(2.2, "V", 1.5, 3.0,
                                doc="Q-sense input switching level, falling (Schmitt hysteresis)")
    reset_margin_c: float = param(1.0, "K", 0.0, 50.0,
                                  doc="release the 555 RESET only this far below the comparator's "
                                      "release temperature")
    reflex_log_s: float = param(0.76e-3, "s", 0.0, 1.0,
                                doc="the sketch logs a reflex (its EV reflex line, formatted "
                                    "by the CPU) before it checks the RESET deadline: RESET "
                                    "comes no sooner after Q's edge (0.76 ms in simavr)")
    boot_s: float = param(11.748e-3, "s", 0.0, 10.0,
                          doc="reset to the loop's first tick, which sets the phase of every "
                              "later one: the sketch's setup(), mostly its start-up lines "
                              "over the UART (11.75 ms in simavr at 115200 Bd)")
    pwm_origin_s: float = param(2751 / 16e6, "s", 0.0, 1.0,
                                doc="a start of a Timer0 period (BOTTOM), which sets the PWM's "
                                    "phase: the Arduino core's init() starts the free-running "
                                    "count 2751 cycles after reset")

    def __post_init__(self) -> None:
        check_fields(self)
        work = self.sh_delay_s + self.conversion_s + self.processing_s
        if work >= self.sample_period_s:
            raise ParameterError("sample_period_s", self.sample_period_s,
                                 f"must be longer than one sample's work, sh_delay_s + "
                                 f"conversion_s + processing_s = {work:g} s (the loop would "
                                 "fall behind)")
        if self.input_fall_v > self.input_rise_v:
            raise ParameterError("input_fall_v", self.input_fall_v,
                                 f"V must not exceed input_rise_v = {self.input_rise_v:g} V "
                                 "(a Schmitt input falls at the lower level)")


#: Nano pins a sketch may use for the bridge commands, the 555 RESET and the Q sense (D0/D1
#: are the UART).
NANO_DIGITAL_PINS = tuple(f"D{k}" for k in range(2, 14)) + tuple(f"A{k}" for k in range(6))


@dataclass(frozen=True, slots=True)
class McuParams:
    """Pin map of the brain's sketch on the Arduino Nano (ATmega328P); defaults are the
    project's sketch (``firmware/reflex_gripper``). The emulated board wires these pins."""

    cmd1_pin: str = choice("D5", NANO_DIGITAL_PINS,
                           doc="H-bridge IN1 command output (project sketch: D5, OC0B)")
    cmd2_pin: str = choice("D6", NANO_DIGITAL_PINS,
                           doc="H-bridge IN2 command output (project sketch: D6, OC0A PWM)")
    reset_n_pin: str = choice("D7", NANO_DIGITAL_PINS,
                              doc="555 RESET output, active low (project sketch: D7)")
    q_sense_pin: str = choice("D2", NANO_DIGITAL_PINS,
                              doc="input sensing the 555 output Q (project sketch: D2, INT0)")
    release_sense_pin: str = choice("D4", NANO_DIGITAL_PINS,
                                    doc="input from the gripper's release sensor (a switch or "
                                        "light gate at the release gap: high once the fingers "
                                        "clear the object; project sketch: D4, reported as "
                                        "EV release)")
    thermistor_adc: int = param(0, "channel", 0, 7, integer=True,
                                doc="ADC channel of the thermistor divider (A0..A7; "
                                    "project sketch: A0)")
    uart_baud: int = param(115200, "Bd", 300, 2_000_000, integer=True,
                           doc="USART0 (D0 RX, D1 TX) rate of Serial.begin; the emulator moves "
                               "bytes at simavr's UART timing whatever the rate")

    def __post_init__(self) -> None:
        check_fields(self)
        pins = {"cmd1_pin": self.cmd1_pin, "cmd2_pin": self.cmd2_pin,
                "reset_n_pin": self.reset_n_pin, "q_sense_pin": self.q_sense_pin,
                "release_sense_pin": self.release_sense_pin}
        seen: dict[str, str] = {}
        for name, pin in pins.items():
            if pin in seen:
                raise ParameterError(name, pin, f"is already used by {seen[pin]}; the "
                                                f"{len(pins)} pins must differ")
            seen[pin] = name
        adc_pin = f"A{self.thermistor_adc}"
        if adc_pin in seen:
            raise ParameterError("thermistor_adc", self.thermistor_adc,
                                 f"{adc_pin} is already used by {seen[adc_pin]}")

    def output_pins(self) -> dict[str, str]:
        """``{MCU pin: board input}`` of the three outputs (``cmd1``, ``cmd2``, ``reset_n``)."""
        return {self.cmd1_pin: "cmd1", self.cmd2_pin: "cmd2", self.reset_n_pin: "reset_n"}


@dataclass(frozen=True, slots=True)
class BoardParams:
    """Every parameter of the reflex board, its firmware brain and the race scenario."""

    supply: SupplyParams = field(default_factory=SupplyParams)
    scenario: ScenarioParams = field(default_factory=ScenarioParams)
    brain: BrainParams = field(default_factory=BrainParams)
    thermal: ThermalParams = field(default_factory=ThermalParams)
    thermistor: ThermistorParams = field(default_factory=ThermistorParams)
    comparator: ComparatorParams = field(default_factory=ComparatorParams)
    timer555: Timer555Params = field(default_factory=Timer555Params)
    fet: FetInverterParams = field(default_factory=FetInverterParams)
    hbridge: HBridgeParams = field(default_factory=HBridgeParams)
    motor: MotorParams = field(default_factory=MotorParams)
    gripper: GripperParams = field(default_factory=GripperParams)
    mcu: McuParams = field(default_factory=McuParams)

    def __post_init__(self) -> None:
        for f in fields(self):
            part = getattr(self, f.name)
            if not isinstance(part, _SECTIONS[f.name]):
                raise ParameterError(f.name, part, f"must be a {_SECTIONS[f.name].__name__}")
        self._check_cross_part()

    def _check_cross_part(self) -> None:
        lo, hi = SUPPLY_RANGE_V[self.hbridge.style]
        if not lo <= self.supply.motor_v <= hi:
            raise ParameterError("supply.motor_v", self.supply.motor_v,
                                 f"outside the {self.hbridge.style} bridge's supply range "
                                 f"[{lo:g}, {hi:g}] V")
        v_trip = trip_threshold_v(self.supply.logic_v, self.comparator)
        if not 0.0 < v_trip < self.supply.logic_v:
            raise ParameterError("comparator.offset_v", self.comparator.offset_v,
                                 f"puts the comparator threshold at {v_trip:g} V, outside the "
                                 f"supply (0, {self.supply.logic_v:g}) V")
        if self.comparator.hysteresis_v >= v_trip:
            raise ParameterError("comparator.hysteresis_v", self.comparator.hysteresis_v,
                                 f"must be below the trip threshold {v_trip:g} V")
        q_high = output_level_v(True, self.timer555)
        need = max(self.hbridge.v_in_rise_v, self.fet.vgs_th_v)
        if q_high <= need:
            raise ParameterError("timer555.v_oh_drop_v", self.timer555.v_oh_drop_v,
                                 f"leaves Q high at {q_high:g} V, not above the {need:g} V the "
                                 "bridge input and the FET gate need")
        g, s = self.gripper, self.scenario
        if g.gap_max_m - s.release_clearance_m < g.gap_min_m:
            raise ParameterError("scenario.release_clearance_m", s.release_clearance_m,
                                 f"m leaves no room: the gripper opens from {g.gap_min_m:g} to "
                                 f"{g.gap_max_m:g} m, less than the clearance past any held "
                                 "object")
        if not g.gap_min_m <= s.object_width_m <= g.gap_max_m - s.release_clearance_m:
            raise ParameterError("scenario.object_width_m", s.object_width_m,
                                 f"must lie in [{g.gap_min_m:g}, "
                                 f"{g.gap_max_m - s.release_clearance_m:g}] m so the gripper "
                                 "can hold it and open past the release clearance")


def check_runnable(board: BoardParams) -> BoardParams:
    """``board`` if its scenario can be simulated, else a :class:`ParameterError`.

    The ambient air must leave the divider below the comparator's trip level: a board that
    trips at rest has no "before" to race from (the engine starts every run from rest). Not a
    construction rule, because tuning and tolerance analysis look at such settings on purpose.
    """
    v_trip = trip_threshold_v(board.supply.logic_v, board.comparator)
    amb = board.scenario.ambient_c
    v_amb = float(divider_voltage_v(amb, board.supply.logic_v, board.comparator.bias_current_a,
                                    board.thermistor))
    if not v_amb < v_trip:
        raise ParameterError("scenario.ambient_c", amb,
                             f"degC puts the divider at {v_amb:.4g} V, at or above the "
                             f"comparator's {v_trip:.4g} V trip level: the reflex would fire "
                             "at rest; lower the ambient or raise comparator.pot_ratio")
    return board


_SECTIONS: dict[str, type] = {
    "supply": SupplyParams,
    "scenario": ScenarioParams,
    "brain": BrainParams,
    "thermal": ThermalParams,
    "thermistor": ThermistorParams,
    "comparator": ComparatorParams,
    "timer555": Timer555Params,
    "fet": FetInverterParams,
    "hbridge": HBridgeParams,
    "motor": MotorParams,
    "gripper": GripperParams,
    "mcu": McuParams,
}


def _coerce(section: str, name: str, value: Any, cls: type) -> Any:
    """TOML gives ints for whole floats (``r = 10000``): accept them where a float is due;
    strings of numeric fields are read in engineering notation (``"100k"``)."""
    f = next((f for f in fields(cls) if f.name == name), None)
    if f is None:
        allowed = ", ".join(x.name for x in fields(cls))
        raise ParameterError(f"{section}.{name}", value, f"unknown parameter; {section} has: "
                                                         f"{allowed}")
    spec = spec_of(f)
    if spec is not None and spec.kind in ("float", "int", "bool") and isinstance(value, str):
        return parse_field_value(f"{section}.{name}", value, spec)
    if spec is not None and spec.kind == "float" and isinstance(value, int) \
            and not isinstance(value, bool):
        try:
            return float(value)
        except OverflowError:
            raise ParameterError(f"{section}.{name}", f"<{len(str(abs(value)))}-digit integer>",
                                 f"outside the allowed range {spec.range_text()}") from None
    return value


def section_from_dict(section: str, values: Any, base: Any) -> Any:
    """A copy of the parameter dataclass ``base`` with ``values`` (a TOML table) applied.

    Raises
    ------
    ParameterError
        Not a table, an unknown key, or a bad value (named ``section.field``).
    """
    if not isinstance(values, dict):
        raise ParameterError(section, values, "must be a table of parameters")
    cls = type(base)
    kwargs = {k: _coerce(section, k, v, cls) for k, v in values.items()}
    try:
        return replace(base, **kwargs)
    except ParameterError as exc:
        raise exc.with_prefix(section) from None


def from_dict(data: dict[str, Any], base: BoardParams | None = None) -> BoardParams:
    """Board parameters from nested ``{section: {field: value}}``, over ``base`` (defaults).

    Raises
    ------
    ParameterError
        Unknown section or key, wrong type, non-finite or out-of-range value.
    """
    base = base or BoardParams()
    parts: dict[str, Any] = {}
    for section, values in data.items():
        if section not in _SECTIONS:
            raise ParameterError(section, values, "unknown table; allowed: " + ", ".join(_SECTIONS))
        parts[section] = section_from_dict(section, values, getattr(base, section))
    return replace(base, **parts)


def read_toml(path: str | Path, what: str = "params") -> dict[str, Any]:
    """The tables of a TOML file; a missing or malformed file is a :class:`ParameterError`
    naming ``what``."""
    path = Path(path)
    text = _read_text_file(path, what)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(what, str(path), f"not valid TOML: {exc}") from None
    except RecursionError:  # thousands of nested arrays
        raise ParameterError(what, str(path), "not valid TOML: nested too deeply") from None


#: Largest parameter file read (bytes): every board parameter fits in a few KiB.
TOML_MAX_BYTES = 1 << 20


def _read_text_file(path: Path, what: str) -> str:
    """The UTF-8 text of a regular file of at most :data:`TOML_MAX_BYTES`
    (:func:`reflexsim.files.read_regular_file`: folders, FIFOs and devices are refused)."""
    try:
        data = read_regular_file(path, TOML_MAX_BYTES, "a TOML file")
    except UnreadableFileError as exc:
        reason = (f"{exc.size} bytes; a parameter file is at most {TOML_MAX_BYTES} bytes"
                  if exc.kind == "too_big" else exc.reason)
        raise ParameterError(what, str(path), reason) from None
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise ParameterError(what, str(path), "UTF-16 text (it starts with a UTF-16 byte-order "
                                              "mark); TOML files are UTF-8: save it as UTF-8")
    try:
        # An editor's UTF-8 signature (byte-order mark EF BB BF) is not part of the text.
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ParameterError(what, str(path), f"not UTF-8 text (byte {exc.start}); TOML files "
                                              "are UTF-8") from None


def load_toml(path: str | Path) -> BoardParams:
    """Read board parameters from a TOML file (missing values keep their defaults)."""
    return from_dict(read_toml(path))


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v)  # shortest round-trip form; always finite (validated)
    return str(v)


def dump_toml(board: BoardParams, *, comments: bool = False) -> str:
    """TOML text of every parameter; :func:`load_toml` reads it back to an equal object.

    Parameters
    ----------
    comments : bool
        Annotate each table with its part and each field with its unit, allowed range and
        source (the text ``reflexsim params --toml`` writes).
    """
    lines: list[str] = ["# reflexsim board parameters (SI units unless the name says otherwise)"]
    if comments:
        lines += ["# Numbers may use engineering notation in strings: \"100k\", \"2.2uF\".",
                  "# Every field: value  # unit, allowed range; meaning and source"]
    for f in fields(board):
        part = getattr(board, f.name)
        lines.append(f"\n[{f.name}]")
        doc = type(part).__doc__
        if comments and doc:
            lines.append("# " + doc.strip().splitlines()[0])
        for pf in fields(part):
            spec = spec_of(pf)
            value = f"{pf.name} = {_toml_value(getattr(part, pf.name))}"
            if comments and spec is not None:
                value += f"  # {_unit_text(spec)}, {spec.range_text()}; {spec.doc}"
            elif spec is not None and spec.unit:
                value += f"  # {spec.unit}"
            lines.append(value)
    return "\n".join(lines) + "\n"


def _unit_text(spec) -> str:
    return spec.unit if spec.unit else spec.kind


def to_flat_dict(board: BoardParams) -> dict[str, Any]:
    """``{"section.field": value}`` for every parameter (as used in result JSON)."""
    return {f"{s}.{k}": v for s, d in asdict(board).items() for k, v in d.items()}


def with_value(board: BoardParams, dotted: str, value: Any) -> BoardParams:
    """A copy of ``board`` with ``"section.field"`` set to ``value`` (validated)."""
    section, _, name = dotted.partition(".")
    if not name:
        raise ParameterError(dotted, value, "expected section.field, e.g. comparator.pot_ratio")
    return from_dict({section: {name: value}}, base=board)


def field_spec(dotted: str):
    """The :class:`~reflexsim.validation.FieldSpec` of ``"section.field"``."""
    section, _, name = dotted.partition(".")
    cls = _SECTIONS.get(section)
    f = next((f for f in fields(cls) if f.name == name), None) if cls else None
    if cls is None:
        raise ParameterError(dotted or "(empty name)", None,
                             "unknown parameter; PART.FIELD with PART one of "
                             + ", ".join(_SECTIONS))
    if f is None:
        raise ParameterError(dotted, None, f"unknown parameter; {section} has: "
                             + ", ".join(g.name for g in fields(cls)))
    return spec_of(f)


#: SI prefixes accepted by :func:`parse_quantity` (``u`` and ``µ`` both mean micro).
_PREFIX = {"f": 1e-15, "p": 1e-12, "n": 1e-9, "u": 1e-6, "\u00b5": 1e-6, "\u03bc": 1e-6,
           "m": 1e-3, "k": 1e3, "K": 1e3, "M": 1e6, "G": 1e9, "T": 1e12}
#: Other spellings of a unit after a number.
_UNIT_ALIASES = {"ohm": ("ohm", "Ohm", "ohms", "\u03a9", "\u2126"), "degC": ("degC", "\u00b0C"),
                 "1": ()}
_NUMBER = re.compile(r"\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*(\S*)\s*\Z")

def parse_quantity(text: str, unit: str = "", name: str = "value") -> float:
    """A number in plain or engineering notation: ``"100k"``, ``"2.2u"``, ``"4.7nF"``,
    ``"1e-6"``, ``"30 V"``.

    Parameters
    ----------
    text : str
        The number, optionally followed by one SI prefix (f p n u/µ m k M G T) and/or ``unit``.
        A suffix equal to the unit itself is the unit, not a prefix (``"0.04m"`` is 0.04 m
        for a length in m; write ``"40mm"`` for millimetres).
    unit : str
        The unit of the field the value is for (accepted after the number).
    name : str
        Parameter name for the error.

    Raises
    ------
    ParameterError
        Anything else, naming the parameter and what is accepted.
    """
    if not isinstance(text, str):
        raise ParameterError(name, text, "expected a number as text")
    m = _NUMBER.match(text)
    units = (unit, *_UNIT_ALIASES.get(unit, ())) if unit and unit != "1" else ()
    if m is not None:
        number, suffix = float(m[1]), m[2]
        if not math.isfinite(number):
            suffix = "\0"  # 1e400: not a number a part can have
        elif suffix == "" or suffix in units:
            return number
        head, rest = suffix[:1], suffix[1:]
        if head in _PREFIX and (rest == "" or rest in units):
            value = number * _PREFIX[head]
            if math.isfinite(value):
                return value
    unit_hint = f" optionally followed by {unit!r}" if units else ""
    raise ParameterError(name, text, "not a number; use plain or engineering notation such as "
                                     f"100k, 2.2u, 4.7n (prefixes f p n u m k M G T){unit_hint}")


def parse_field_value(name: str, text: str, spec) -> Any:
    """The typed value of a text ``text`` for the field declared by ``spec`` (a
    :class:`~reflexsim.validation.FieldSpec`): a float, a whole number for integer fields,
    ``true``/``false`` for flags, the text itself for choices. Range checks are left to the
    dataclass (which names the allowed range).

    Raises
    ------
    ParameterError
        Not readable as the field's type.
    """
    if spec is None or spec.kind == "choice":
        return text.strip()
    if spec.kind == "bool":
        low = text.strip().lower()
        if low in ("true", "1", "yes", "on"):
            return True
        if low in ("false", "0", "no", "off"):
            return False
        raise ParameterError(name, text, "must be true or false")
    try:
        value = parse_quantity(text, spec.unit, name)
    except ParameterError as exc:
        raise ParameterError(name, text, f"{exc.message}; allowed {spec.range_text()}") from None
    if spec.kind == "int":
        if not value.is_integer():
            raise ParameterError(name, text, f"must be a whole number in {spec.range_text()}")
        return int(value)
    return value


def parse_assignment(item: str) -> tuple[str, str]:
    """``("part.field", "value")`` of a ``--set`` item ``"part.field=value"``.

    Raises
    ------
    ParameterError
        No ``=`` or no ``part.field`` before it.
    """
    key, sep, value = item.partition("=")
    key = key.strip()
    section, _, name = key.partition(".")
    if not sep or not section or not name:
        raise ParameterError("--set", item, "expected PART.FIELD=VALUE, e.g. "
                                            "comparator.pot_ratio=0.66")
    return key, value.strip()


def apply_sets(board: BoardParams, items: Iterable[str] | None) -> BoardParams:
    """``board`` with every ``"part.field=value"`` of ``items`` applied, validated like a TOML
    table (engineering notation allowed). All items are applied together (a later item for the
    same field is refused), so rules across fields see the final values: swapping two pins
    works.

    Raises
    ------
    ParameterError
        A malformed item, an unknown name, a bad value, or one field given twice."""
    data: dict[str, dict[str, str]] = {}
    for item in items or ():
        dotted, text = parse_assignment(item)
        section, _, name = dotted.partition(".")
        if name in data.get(section, {}):
            raise ParameterError("--set", item, f"{dotted} is given twice (first "
                                 f"{data[section][name]!r}); give each field once")
        data.setdefault(section, {})[name] = text
    return from_dict(data, base=board) if data else board


def iter_fields(board: BoardParams):
    """``(dotted name, value, FieldSpec)`` of every parameter of ``board``, in table order."""
    for f in fields(board):
        part = getattr(board, f.name)
        for pf in fields(part):
            yield f"{f.name}.{pf.name}", getattr(part, pf.name), spec_of(pf)
