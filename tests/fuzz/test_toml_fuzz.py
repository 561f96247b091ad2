"""Hypothesis over the TOML loader: any document, any bytes, gives parameters or one
:class:`~reflexsim.params.ParameterError`, never another exception; a value outside its
declared range is never accepted."""

from __future__ import annotations

import math
from dataclasses import fields

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reflexsim.montecarlo import load_spec
from reflexsim.params import BoardParams, ParameterError, dump_toml, load_toml, read_toml
from reflexsim.validation import spec_of

from .tally import record

FIELDS = {(s.name, f.name): spec_of(f) for s in fields(BoardParams)
          for f in fields(s.default_factory())}
SECTIONS = sorted({s for s, _ in FIELDS})

_scalar = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.booleans(),
    st.text(max_size=10),
    st.sampled_from(["beta", "steinhart_hart", "drv8871", "l298", "mosfet"]),
)
_value = st.one_of(_scalar, st.lists(_scalar, max_size=3), st.dictionaries(
    st.text(max_size=5), _scalar, max_size=2))


def _toml_scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_scalar(x) for x in v) + "]"
    return "{" + ", ".join(f'"{k}" = {_toml_scalar(x)}' for k, x in v.items()) + "}"


@st.composite
def documents(draw):
    """A TOML document over real and made-up sections and keys; also returns whether every
    value is valid for a real field (by its declaration)."""
    n = draw(st.integers(1, 4))
    lines, known_ok = [], True
    for _ in range(n):
        if draw(st.booleans()):
            section, key = draw(st.sampled_from(sorted(FIELDS)))
        else:
            section = draw(st.sampled_from([*SECTIONS, "nonsense", "scenario.x"]))
            key = draw(st.sampled_from(["r25_ohm", "x", "pot_ratio", "duration_s"]))
            known_ok = known_ok and (section, key) in FIELDS
        spec = FIELDS.get((section, key))
        if spec is not None and spec.kind in ("float", "int") and draw(st.booleans()):
            lo = spec.lo if math.isfinite(spec.lo) else -1e9
            hi = spec.hi if math.isfinite(spec.hi) else 1e9
            value = draw(st.integers(math.ceil(lo), math.floor(hi)) if spec.kind == "int"
                         else st.floats(lo, hi))  # mostly valid: cross-part rules still apply
        else:
            value = draw(_value)
        if spec is not None:
            try:
                spec.check(key, float(value) if spec.kind == "float" and isinstance(value, int)
                           and not isinstance(value, bool) else value)
            except (ParameterError, OverflowError):
                known_ok = False
        lines.append(f"[{section}]\n{key} = {_toml_scalar(value)}\n")
    return "".join(lines), known_ok


@settings(max_examples=300, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(doc=documents())
def test_any_document_loads_or_is_one_clear_error(tmp_path_factory, doc):
    text, all_valid = doc
    path = tmp_path_factory.mktemp("toml") / "board.toml"
    path.write_text(text, encoding="utf-8")
    try:
        board = load_toml(path)
    except ParameterError as exc:
        assert "\n" not in str(exc).strip()
        record("clear_error", text[:60])
        return
    except Exception:  # noqa: BLE001 - counted, then the test fails
        record("traceback", text[:60])
        raise
    if not all_valid:
        record("silent_accept", text[:60])
        raise AssertionError(f"accepted a value outside its declaration: {text!r}")
    record("accepted_valid")
    assert load_toml_roundtrip(board, tmp_path_factory) == board


def load_toml_roundtrip(board, tmp_path_factory):
    p = tmp_path_factory.mktemp("rt") / "b.toml"
    p.write_text(dump_toml(board), encoding="utf-8")
    return load_toml(p)


@settings(max_examples=200, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=300))
def test_any_bytes_are_parameters_or_one_clear_error(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("bytes") / "x.toml"
    path.write_bytes(data)
    for load in (read_toml, load_toml, load_spec):
        try:
            load(path)
        except ParameterError:
            record("clear_error")
            continue
        except Exception:  # noqa: BLE001
            record("traceback", repr(data[:40]))
            raise
        record("accepted_valid")
