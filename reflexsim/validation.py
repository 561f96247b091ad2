"""Declared, checked parameter fields.

Every physical parameter in reflexsim is a dataclass field made with :func:`param`, which
records its unit, its allowed range and where its default comes from. :func:`check_fields`
validates an instance against those declarations, so a bad value fails on construction with a
message that names the field, the value, the unit and the allowed range.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, Field, dataclass, field, fields
from typing import Any

from .errors import ParameterError

__all__ = ["ParameterError", "FieldSpec", "param", "choice", "flag", "check_fields", "spec_of"]


@dataclass(frozen=True, slots=True)
class FieldSpec:
    """Declaration of one parameter field.

    Parameters
    ----------
    unit : str
        Unit of the value (SI, or ``"degC"``, ``"1"`` for dimensionless).
    lo, hi : float
        Allowed range.
    lo_open, hi_open : bool
        Whether the bound itself is excluded.
    kind : {"float", "int", "bool", "choice"}
        Expected type.
    choices : tuple of str
        Allowed values when ``kind == "choice"``.
    doc : str
        Meaning and source of the default (datasheet).
    """

    unit: str
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    kind: str = "float"
    choices: tuple[str, ...] = ()
    doc: str = ""

    def range_text(self) -> str:
        """Human-readable allowed range, e.g. ``"(0, 1e+09] ohm"``."""
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "bool":
            return "true or false"
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        return f"{left}{self.lo:g}, {self.hi:g}{right} {self.unit}"

    def check(self, name: str, value: Any) -> None:
        """Raise :class:`ParameterError` unless ``value`` satisfies this declaration."""
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise ParameterError(name, value, f"must be a boolean ({self.range_text()})")
            return
        if self.kind == "choice":
            if value not in self.choices:
                raise ParameterError(name, value, f"must be {self.range_text()}")
            return
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(name, value, f"must be a number in {self.range_text()}")
        if self.kind == "int" and not isinstance(value, int):
            raise ParameterError(name, value, f"must be a whole number in {self.range_text()}")
        try:
            finite = math.isfinite(value)
        except OverflowError:  # an int with hundreds of digits: beyond any float range
            raise ParameterError(name, f"<{len(str(abs(value)))}-digit integer>",
                                 f"outside the allowed range {self.range_text()}") from None
        if not finite:
            raise ParameterError(name, value, f"must be finite, in {self.range_text()}")
        below = value <= self.lo if self.lo_open else value < self.lo
        above = value >= self.hi if self.hi_open else value > self.hi
        if below or above:
            raise ParameterError(
                name, value,
                f"{value:g} {self.unit} is outside the allowed range {self.range_text()}"
            )


def param(
    default: float,
    unit: str,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    doc: str,
    lo_open: bool = False,
    hi_open: bool = False,
    integer: bool = False,
) -> Any:
    """A numeric dataclass field with unit, range and source.

    Parameters
    ----------
    default : float or int
        Default value (from a datasheet, cited in ``doc``).
    unit : str
        Unit of the value.
    lo, hi : float
        Allowed range (inclusive unless ``lo_open``/``hi_open``).
    doc : str
        Meaning and source.
    integer : bool
        The value must be an ``int``.
    """
    spec = FieldSpec(unit, lo, hi, lo_open, hi_open, "int" if integer else "float", (), doc)
    return field(default=default, metadata={"spec": spec})


def choice(default: str, choices: tuple[str, ...], *, doc: str) -> Any:
    """A string field restricted to ``choices``."""
    return field(default=default, metadata={"spec": FieldSpec("", kind="choice", choices=choices,
                                                              doc=doc)})


def flag(default: bool, *, doc: str) -> Any:
    """A boolean field."""
    return field(default=default, metadata={"spec": FieldSpec("", kind="bool", doc=doc)})


def spec_of(f: Field) -> FieldSpec | None:
    """The :class:`FieldSpec` of a dataclass field, or ``None`` for a composite field."""
    return f.metadata.get("spec")


def check_fields(obj: Any) -> None:
    """Validate every declared field of a parameter dataclass instance.

    Raises
    ------
    ParameterError
        For the first field that is of the wrong type, not finite or out of range.
    """
    for f in fields(obj):
        spec = spec_of(f)
        if spec is not None:
            spec.check(f.name, getattr(obj, f.name))
        elif f.default is MISSING and f.default_factory is MISSING:  # pragma: no cover
            raise TypeError(f"{type(obj).__name__}.{f.name} has no declaration")
