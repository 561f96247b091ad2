"""The user's own vendor models: ``reflexsim validate --model PART=FILE[:NAME]``.

Supported parts and how their model must be wired:

- ``ne555``: a subcircuit in the datasheet's pin order 1–8,
  ``gnd trig out reset ctrl thresh dis vcc``;
- ``lm393``: one comparator as a subcircuit ``inp inn vcc gnd out`` (TI macro-model order);
- ``2n7000``: a ``.model NAME NMOS(...)`` (or ``VDMOS``) card, or a three-pin subcircuit
  ``NAME d g s``.

Vendor files have quirks. PSpice syntax (``VALUE=``/``TABLE``/``IF()`` sources, ``TC=`` on
resistors, ``TEMP`` in expressions, ``VSWITCH`` models) is run in ngspice's PSpice
compatibility mode (``ngbehavior=psa``), chosen automatically when such constructs appear.
Several models in one library file are fine: ``NAME`` picks one (required when more than one
fits the part). What ngspice cannot run is reported as ``FILE:LINE: what to change`` before
anything runs: control blocks, shell commands, includes of other files, analysis statements,
PSpice ``LAPLACE``/``FREQ``/``CHEBYSHEV`` sources and digital ``U`` primitives; a subcircuit
with the wrong number of pins names the order reflexsim needs.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import UnreadableFileError, VendorModelError
from ..files import read_regular_file
from .devices import ReferenceModel

__all__ = ["VendorModelError", "VendorSpec", "parse_model_option", "load_vendor_model",
           "PARTS", "PIN_ORDER", "MAX_MODEL_BYTES"]

#: Largest model file read (bytes). Vendor libraries of hundreds of parts are a few MiB; the
#: whole file is read, checked and handed to ngspice, so a bigger one is refused up front.
MAX_MODEL_BYTES = 64 * 2**20

#: Pin order reflexsim instantiates each part's subcircuit with.
PIN_ORDER: dict[str, tuple[str, ...]] = {
    "ne555": ("gnd", "trig", "out", "reset", "ctrl", "thresh", "dis", "vcc"),
    "lm393": ("inp", "inn", "vcc", "gnd", "out"),
    "2n7000": ("d", "g", "s"),
}
PARTS = tuple(PIN_ORDER)

_PSPICE = re.compile(r"\bVALUE\s*=|\bTABLE\b|\bIF\s*\(|\bTC\s*=|\bTEMP\b|\bVSWITCH\b|"
                     r"\bISWITCH\b|\bPOLY\s*\(|^\*\$", re.IGNORECASE | re.MULTILINE)
#: Lines refused before anything runs: pattern, what to change.
_REFUSED: tuple[tuple[re.Pattern[str], str], ...] = (
    (re.compile(r"^\s*\.(control|endc)\b", re.I),
     "remove the control block: a model file may not run ngspice commands"),
    (re.compile(r"^\s*\.?shell\b", re.I), "remove the shell command"),
    (re.compile(r"^\s*\.(include|inc)\b", re.I),
     "paste the included file's models into this file (reflexsim never follows file paths)"),
    (re.compile(r"^\s*\.lib\s+\S+\s+\S+", re.I),
     "paste the referenced library section here (reflexsim never follows file paths)"),
    (re.compile(r"^\s*\.(tran|ac|dc|op|noise|tf|four|print|plot|probe|meas|measure|save|"
                r"step|options?|temp)\b", re.I),
     "remove analysis and output statements: reflexsim writes its own testbench"),
    (re.compile(r"\b(LAPLACE|FREQ|CHEBYSHEV)\b", re.I),
     "ngspice has no PSpice LAPLACE/FREQ/CHEBYSHEV sources: replace the source with an "
     "equivalent R-C network or a B-source"),
    (re.compile(r"^\s*U\w*\s", re.I),
     "PSpice digital primitives (U devices) do not run in ngspice: model the stage with "
     "analog elements or B-sources"),
)
_SUBCKT = re.compile(r"^\s*\.subckt\s+(\S+)(.*)$", re.I)
_ENDS = re.compile(r"^\s*\.ends\b", re.I)
_MODEL = re.compile(r"^\s*\.model\s+(\S+)\s+([A-Za-z]+)", re.I)
_NAME = re.compile(r"[A-Za-z0-9_.$\-+#]+\Z")


@dataclass(frozen=True, slots=True)
class VendorSpec:
    """A parsed ``--model PART=FILE[:NAME]`` option."""

    part: str
    path: Path
    name: str | None


def parse_model_option(text: str) -> ReferenceModel:
    """Parse ``PART=FILE[:NAME]`` and load that model (see :func:`load_vendor_model`)."""
    part, sep, rest = str(text).partition("=")
    part = part.strip().lower()
    if not sep or part not in PIN_ORDER or not rest:
        raise VendorModelError(f"--model {text!r}: expected PART=FILE[:NAME] with PART one of "
                               f"{', '.join(PARTS)}")
    path, name = rest, None
    head, colon, tail = rest.rpartition(":")
    if colon and head and tail and "/" not in tail and not Path(rest).exists():
        path, name = head, tail
    return load_vendor_model(VendorSpec(part, Path(path), name))


def _logical_lines(text: str) -> list[tuple[int, int, str]]:
    """(first and last physical line number, joined text) per logical line; ``+``
    continues the previous line."""
    out: list[tuple[int, int, str]] = []
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.rstrip()
        if line.lstrip().startswith("+") and out:
            n, _, prev = out[-1]
            out[-1] = (n, i, prev + " " + line.lstrip()[1:])
        else:
            out.append((i, i, line))
    return out


def _pins(rest: str) -> list[str]:
    pins = []
    for tok in rest.split():
        low = tok.lower()
        if low.startswith(("params:", "param:")) or "=" in tok:
            break
        pins.append(tok)
    return pins


def load_vendor_model(spec: VendorSpec) -> ReferenceModel:
    """Read, check and wrap a vendor model file for :func:`reflexsim.spice.validate`.

    Raises
    ------
    VendorModelError
        Missing/unreadable file, a refused construct (``FILE:LINE: what to change``), no or
        several fitting models, a name that is not there, or a wrong pin count.
    """
    path, part = spec.path, spec.part
    try:
        raw = read_regular_file(path, MAX_MODEL_BYTES, "a model file").decode(
            "utf-8", errors="replace")
    except UnreadableFileError as exc:
        if exc.kind == "too_big":
            raise VendorModelError(
                f"{path}: {(exc.size or 0) / 2**20:.0f} MiB, more than the "
                f"{MAX_MODEL_BYTES // 2**20} MiB a model file may have; copy the one model "
                "you need into a file of its own") from None
        if exc.kind in ("missing", "unreadable"):
            raise VendorModelError(f"{path}: cannot read the model file ({exc.strerror})"
                                   ) from None
        raise VendorModelError(f"{path}: {exc.reason}") from None
    if "\x00" in raw:
        raise VendorModelError(f"{path}: not a SPICE text file (it holds NUL bytes)")
    lines = _logical_lines(raw)
    kept = raw.splitlines()  # physical lines, so ngspice's complaints map to file lines
    subckts: dict[str, tuple[int, list[str]]] = {}
    models: dict[str, tuple[int, str]] = {}
    open_subckts: list[tuple[int, str]] = []  # (line, name) of each .subckt not yet ended
    for n, last, line in lines:
        body = line.split(";", 1)[0] if not line.lstrip().startswith("*") else ""
        drop = bool(re.match(r"^\s*\.end\s*$", body, re.I))  # the testbench ends the deck
        if re.match(r"^\s*\.(lib|endl)\b", body, re.I) and not re.match(
                r"^\s*\.lib\s+\S+\s+\S+", body, re.I):
            drop = True  # a named library section marker: the models inside stay
        if drop:
            for k in range(n - 1, last):
                kept[k] = "*"
            continue
        for pat, hint in _REFUSED:
            if body and pat.search(body):
                raise VendorModelError(f"{path}:{n}: {line.strip()[:60]!r}: {hint}")
        m = _SUBCKT.match(body)
        if m:
            open_subckts.append((n, m.group(1)))  # ngspice allows nested definitions
            subckts[m.group(1).lower()] = (n, _pins(m.group(2)))
        elif _ENDS.match(body):
            if not open_subckts:
                raise VendorModelError(f"{path}:{n}: .ends without a .subckt before it; "
                                       "remove it or add the subcircuit's .subckt line")
            open_subckts.pop()
        m = _MODEL.match(body)
        if m:
            models[m.group(1).lower()] = (n, m.group(2).lower())
    if open_subckts:
        n, name = open_subckts[-1]
        raise VendorModelError(f"{path}:{n}: .subckt {name} has no .ends; end it with .ends")
    if not subckts and not models:
        raise VendorModelError(f"{path}: defines no .subckt and no .model; give the vendor's "
                               "SPICE model file (.lib, .mod, .sub, .cir)")
    want = len(PIN_ORDER[part])
    order = " ".join(PIN_ORDER[part])
    fitting = [k for k, (_, pins) in subckts.items() if len(pins) == want]
    if part == "2n7000":
        fitting += [k for k, (_, kind) in models.items() if kind in ("nmos", "vdmos")]
    if spec.name is None:
        if len(fitting) != 1:
            found = ", ".join(sorted([f"{k} (.subckt, {len(p)} pins)" for k, (_, p)
                                      in subckts.items()]
                                     + [f"{k} (.model {t.upper()})" for k, (_, t)
                                        in models.items()])) or "none"
            raise VendorModelError(
                f"{path}: {'several' if fitting else 'no'} {part} candidates "
                f"({', '.join(sorted(fitting)) or 'none with the right pins'}); models in the "
                f"file: {found}; name one with --model {part}={path}:NAME")
        name = fitting[0]
    else:
        name = spec.name.lower()
        if not _NAME.match(name):
            raise VendorModelError(f"{path}: model name {spec.name!r} is not a SPICE name")
    if name in subckts:
        n, pins = subckts[name]
        if len(pins) != want:
            raise VendorModelError(
                f"{path}:{n}: subcircuit {spec.name or name} has {len(pins)} pins "
                f"({' '.join(pins)}); reflexsim connects {part} as {order}: write a wrapper "
                f".subckt with these {want} pins in this order that calls yours")
        kind = "subckt"
    elif name in models and part == "2n7000":
        n, mtype = models[name]
        if mtype not in ("nmos", "vdmos"):
            raise VendorModelError(f"{path}:{n}: model {name} is {mtype.upper()}; the 2N7000 "
                                   "needs an NMOS (or VDMOS) card")
        kind = "model" if mtype == "nmos" else "vdmos"
    else:
        known = ", ".join(sorted(set(subckts) | set(models))) or "none"
        raise VendorModelError(f"{path}: no subcircuit or model named {spec.name or name}; "
                               f"the file defines: {known}")
    text = "\n".join(kept)
    compat = "psa" if _PSPICE.search(text) else None
    label = f"vendor {path.name}:{name}" + (" (PSpice mode)" if compat else "")
    model = ReferenceModel(part, name, "model", text, label, compat, True, str(path))  # type: ignore
    return replace(model, kind=kind)  # type: ignore[arg-type]
