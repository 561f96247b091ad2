"""Testbenches that measure a reference device model in ngspice, whatever its origin.

A :class:`ReferenceModel` is model text plus the name to instantiate: the project's own
device-level netlists (``netlists/device/``) or a user's vendor model
(:mod:`reflexsim.spice.vendor`). Every testbench here builds its netlist from numbers
(:func:`~reflexsim.spice.template.format_number`) and that model text only, and runs it in a
private temporary folder (:func:`~reflexsim.spice.runner.run_cli`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..trace import Trace
from .metrics import crossing_time
from .runner import SpiceError, run_cli
from .template import NETLIST_DIR, format_number

__all__ = ["ReferenceModel", "shipped_reference", "ne555_pulse", "lm393_delay", "fet_rds_on",
           "fet_vgs_sweep", "SHIPPED", "hbridge_run", "HBRIDGE_SUBCKT",
           "hbridge_output_switch_s"]

Part = Literal["ne555", "lm393", "2n7000"]


@dataclass(frozen=True, slots=True)
class ReferenceModel:
    """Model text and how to instantiate it.

    Attributes
    ----------
    part : {"ne555", "lm393", "2n7000"}
    name : str
        Subcircuit or ``.model`` name.
    kind : {"subckt", "model", "vdmos"}
        ``model``/``vdmos`` only for the 2N7000 (a MOSFET card, four or three terminals).
    text : str
        Netlist text defining ``name`` (checked: no control blocks, no includes).
    label : str
        How the reference is named in reports.
    compat : str or None
        ngspice compatibility mode (``ngbehavior``), e.g. ``"psa"`` for PSpice files.
    vendor : bool
        A user's vendor model (vendor tolerances apply), not a project reference.
    """

    part: Part
    name: str
    kind: Literal["subckt", "model", "vdmos"]
    text: str
    label: str
    compat: str | None = None
    vendor: bool = False
    source: str = ""


#: The project's device-level references: file below netlists/device, name, kind.
SHIPPED: dict[str, tuple[str, str, str]] = {
    "ne555": ("ne555_bjt.sub", "NE555BJT", "subckt"),
    "lm393": ("lm393_bjt.sub", "LM393BJT", "subckt"),
    "2n7000": ("2n7000_l3.lib", "M2N7000", "model"),
}


def shipped_reference(part: Part) -> ReferenceModel:
    """The project's device-level reference for ``part``."""
    fname, name, kind = SHIPPED[part]
    text = (NETLIST_DIR / "device" / fname).read_text(encoding="utf-8")
    return ReferenceModel(part, name, kind, text, f"netlists/device/{fname}")  # type: ignore


def _n(name: str, v: float) -> str:
    return format_number(name, v)


def _run(model: ReferenceModel, body: str, what: str, sweep: bool = False) -> Trace:
    text = f"reflexsim validate: {what}\n{model.text}\n{body}\n.end\n"
    try:
        return run_cli(text, f"{model.label} ({what})", sweep=sweep, compat=model.compat)
    except SpiceError as exc:
        if model.vendor:
            raise SpiceError(model.label, _locate(model, str(exc))) from None
        raise
    except ValueError as exc:  # a raw file ngspice left unreadable
        raise SpiceError(model.label, str(exc)) from None


#: Words of ngspice's messages and of reflexsim's testbenches that name no vendor line.
_STOP = frozenset("error unknown subckt such function model parameter line the for not found "
                  "out inp inn vcc gnd trig reset ctrl thresh dis cannot can undefined "
                  "netlist fatal exit too few many nodes warning".split())


def _norm(line: str) -> str:
    return " ".join(line.lower().split())


def _locate(model: ReferenceModel, message: str) -> str:
    """ngspice's complaint with the vendor file's line it is about, where it can be found."""
    tail = message.split(": ", 1)[-1]
    lines = model.text.splitlines()
    words = {w for w in re.findall(r"[a-z_][a-z0-9_]*", tail.lower())
             if len(w) > 2 and w not in _STOP}
    for n, line in enumerate(lines, start=1):
        norm = _norm(line)
        if norm and not norm.startswith("*") and (
                norm in _norm(tail) or words & set(re.findall(r"[a-z_][a-z0-9_]*", norm))):
            return (f"{model.source}:{n}: ngspice cannot run {line.strip()[:60]!r} ({tail}); "
                    "rewrite it in SPICE3/PSpice syntax ngspice accepts")
    return f"{model.source}: {tail}; check the model for syntax ngspice lacks"


#: Steps tried (fractions of the RC's pulse) until a 555 run is self-consistent.
NE555_STEP_DIVISORS = (5000.0, 20000.0, 50000.0)


def _ne555_consistent(tr, supply_v: float, t_on: float, t_off: float) -> bool:
    """A transistor-level run is consistent when the output falls when the capacitor
    discharges (within 1 % of the pulse and 10 us: the discharge through the pin's
    resistance and the stages' delays) and the capacitor charges monotonically before
    (1 mV): the solver's step control sometimes rings at the flip-flop's switching."""
    if not (math.isfinite(t_on) and math.isfinite(t_off)):
        return False
    t, cap = tr.t_s, tr["cap"]
    t_dis = crossing_time(t, cap, supply_v / 3, False, after_s=t_on)
    slack = 0.01 * (t_off - t_on) + 10e-6
    if not math.isfinite(t_dis) or abs(t_dis - t_off) > slack:
        return False
    inside = (t > t_on) & (t < t_dis - slack)
    return bool(np.all(np.diff(cap[inside]) > -1e-3))


def ne555_pulse(model: ReferenceModel, supply_v: float, r_ohm: float, c_f: float,
                max_step_s: float | None = None) -> tuple[float, Trace]:
    """Monostable pulse (s, output 50 % to 50 %) of an NE555 model after a 1 ms trigger.

    Returns the width and the trace (``out``, ``cap``). Without ``max_step_s`` the step is
    refined (:data:`NE555_STEP_DIVISORS`) until the run is self-consistent
    (:func:`_ne555_consistent`): the trapezoidal rule rang at the threshold switch for
    some R, C (R 127358.54 ohm, C 120.017 nF at 9 V measured an 11.6 % longer pulse).
    """
    width = 1.0986 * r_ohm * c_f
    stop = 10e-3 + 1.5 * width
    steps = (max_step_s,) if max_step_s else tuple(width / d for d in NE555_STEP_DIVISORS)
    v = _n("supply_v", supply_v)
    for step in steps:  # 50 us at the board's 0.24 s pulse first
        body = f"""VCC vcc 0 {v}
Vtrig trig 0 PWL(0 {v} 10m {v} 10.01m 0 11m 0 11.01m {v})
Vrst reset 0 {v}
XU 0 trig out reset ctrl cap cap vcc {model.name}
Rt vcc cap {_n("r_ohm", r_ohm)}
Ct cap 0 {_n("c_f", c_f)}
Rl out 0 10k
.tran 1u {_n("stop", stop)} 0 {_n("step", step)}
.save v(out) v(cap)"""
        tr = _run(model, body, f"555 pulse at {supply_v:g} V")
        half = supply_v / 2
        t_on = crossing_time(tr.t_s, tr["out"], half, True, after_s=9e-3)
        t_off = crossing_time(tr.t_s, tr["out"], half, False, after_s=t_on)
        if _ne555_consistent(tr, supply_v, t_on, t_off):
            break
    return t_off - t_on, tr


def lm393_delay(model: ReferenceModel, overdrive_v: float, *, pullup_ohm: float = 5.1e3,
                load_c_f: float = 15e-12, supply_v: float = 5.0,
                predrive_v: float = 0.1) -> tuple[float, Trace]:
    """Response time (s) of an LM393 model: inn steps from ``predrive_v`` below the reference
    (2.5 V on inp) to ``overdrive_v`` above it; to the output's falling 50 % point."""
    t_step, ref = 2e-6, 2.5
    v0, v1 = ref - predrive_v, ref + overdrive_v
    body = f"""VCC vcc 0 {_n("supply_v", supply_v)}
VREF inp 0 {ref}
VIN inn 0 PWL(0 {_n("v0", v0)} {t_step} {_n("v0", v0)} {t_step + 1e-9} {_n("v1", v1)})
XC inp inn vcc 0 out {model.name}
RL vcc out {_n("pullup_ohm", pullup_ohm)}
CL out 0 {_n("load_c_f", load_c_f)}
.tran 1n 12u 0 2n
.save v(out)"""
    tr = _run(model, body, f"LM393 delay at {overdrive_v * 1e3:g} mV overdrive")
    t = crossing_time(tr.t_s, tr["out"], supply_v / 2, False, after_s=t_step)
    return t - t_step - 0.5e-9, tr


def _fet_instance(model: ReferenceModel) -> str:
    if model.kind == "model":
        return f"M1 d g 0 0 {model.name}"
    if model.kind == "vdmos":
        return f"M1 d g 0 {model.name}"
    return f"X1 d g 0 {model.name}"


def fet_rds_on(model: ReferenceModel, vgs_v: float, id_a: float) -> float:
    """On-resistance (Ω) ``V_DS / I_D`` of a 2N7000 model forced to ``id_a`` at ``vgs_v``."""
    body = f"""ID 0 d {_n("id_a", id_a)}
VG g 0 {_n("vgs_v", vgs_v)}
{_fet_instance(model)}
.dc VG {_n("vgs_v", vgs_v)} {_n("vgs_v", vgs_v)} 1
.save v(d)"""
    tr = _run(model, body, f"R_DS(on) at V_GS {vgs_v:g} V", sweep=True)
    return float(tr["d"][0]) / id_a


def fet_vgs_sweep(model: ReferenceModel, id_a: float, vgs_v: np.ndarray) -> np.ndarray:
    """On-resistance (Ω) over a gate sweep at a forced drain current (for overlays)."""
    body = f"""ID 0 d {_n("id_a", id_a)}
VG g 0 {_n("vgs_v", float(vgs_v[0]))}
{_fet_instance(model)}
.dc VG {_n("v", float(vgs_v[0]))} {_n("v", float(vgs_v[-1]))} {_n("v", float(vgs_v[1] - vgs_v[0]))}
.save v(d)"""
    tr = _run(model, body, "R_DS(on) sweep", sweep=True)
    return np.interp(vgs_v, tr.t_s, tr["d"]) / id_a


#: Subcircuit per bridge style in netlists/device/hbridge_discrete.sub.
HBRIDGE_SUBCKT = {"mosfet": "HBMOS", "l298": "HBL298"}


def hbridge_run(style: str, supply_v: float, r_load_ohm: float, l_load_h: float,
                ) -> tuple[float, float, float, Trace]:
    """Discrete-transistor bridge driving an R-L load forward, then coasting.

    Returns the settled load current (A), the bridge's total drop ``V_s − V_load`` (V), the
    time (s) from the coast command to the load current reaching zero, and the trace.
    """
    text = (NETLIST_DIR / "device" / "hbridge_discrete.sub").read_text(encoding="utf-8")
    model = ReferenceModel("2n7000", HBRIDGE_SUBCKT[style], "subckt", text,
                           "netlists/device/hbridge_discrete.sub")
    tau = l_load_h / r_load_ohm
    t_on, t_off = 1e-3, 1e-3 + 50 * tau
    stop = t_off + 10 * tau
    body = f"""VS vs 0 {_n("supply_v", supply_v)}
VIN1 in1 0 PWL(0 0 {t_on} 0 {t_on + 1e-6} 5 {t_off} 5 {t_off + 1e-6} 0)
VIN2 in2 0 0
XB in1 in2 vs out1 out2 0 {model.name}
RL out1 m {_n("r_load_ohm", r_load_ohm)}
LL m s {_n("l_load_h", l_load_h)}
VSENSE s out2 0
.tran {_n("step", tau / 100)} {_n("stop", stop)} 0 {_n("step", tau / 50)}
.save v(out1) v(out2) i(vsense)"""
    tr = _run(model, body, f"{style} bridge into {r_load_ohm:g} ohm")
    k = int(np.searchsorted(tr.t_s, t_off - tau))
    i_on = float(tr["i(vsense)"][k])
    drop = supply_v - float(tr["out1"][k] - tr["out2"][k])
    t_zero = crossing_time(tr.t_s, tr["i(vsense)"], 1e-3 * i_on, False, after_s=t_off)
    return i_on, drop, t_zero - (t_off + 0.5e-6), tr


def hbridge_output_switch_s(tr: Trace, supply_v: float, r_load_ohm: float,
                            l_load_h: float) -> float:
    """Time (s) from :func:`hbridge_run`'s coast command (its input's 50 % point) to the
    outputs' switching: the differential output voltage falling through ``-supply_v / 2``
    (both the source and the sink off, the winding current in the diodes)."""
    t_off = 1e-3 + 50 * l_load_h / r_load_ohm
    d = tr["out1"] - tr["out2"]
    return crossing_time(tr.t_s, d, -0.5 * supply_v, False, after_s=t_off) - (t_off + 0.5e-6)
