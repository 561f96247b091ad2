"""The user's vendor models: files written in vendor style (PSpice dialect, several models per
file, TC=, TEMP expressions, a .model NMOS card, a three-pin subcircuit), never the project's
own netlists, an LTspice-style VDMOS card too); and the one-line errors for what ngspice
cannot run."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reflexsim.cli import main
from reflexsim.spice.runner import SpiceError
from reflexsim.spice.validate import run_validation
from reflexsim.spice.vendor import VendorModelError, parse_model_option

DATA = Path(__file__).parent / "data"

VENDOR = [
    ("ne555", "acme_timers.lib:ACME555", True),
    ("lm393", "acme_lm393.lib", True),
    ("2n7000", "acme_2n7000.mod", False),
    ("2n7000", "acme_2n7000_sub.lib:ACME2N7000S", True),
    ("2n7000", "acme_2n7000_vdmos.lib", False),  # LTspice-style VDMOS, three terminals
]


@pytest.mark.parametrize(("part", "spec", "pspice"), VENDOR, ids=[v[1] for v in VENDOR])
def test_vendor_models_validate(part, spec, pspice):
    model = parse_model_option(f"{part}={DATA / spec}")
    assert model.vendor and (model.compat == "psa") == pspice
    res = run_validation(vendor_models=[model], parts=(), shipped=False)
    assert res.checks and all(c.part == part for c in res.checks)
    assert all(c.reference == model.label for c in res.checks)
    failed = [c.to_dict() for c in res.checks if not c.passed]
    assert failed == []


def test_several_models_need_a_name():
    with pytest.raises(VendorModelError, match="several ne555 candidates.*acme555, acme555lp"):
        parse_model_option(f"ne555={DATA / 'acme_timers.lib'}")
    m = parse_model_option(f"ne555={DATA / 'acme_timers.lib'}:ACME555LP")
    assert m.name == "acme555lp"


def test_a_name_that_is_not_there():
    with pytest.raises(VendorModelError, match="no subcircuit or model named NOPE.*acme555"):
        parse_model_option(f"ne555={DATA / 'acme_timers.lib'}:NOPE")


def test_wrong_pin_count_names_the_line_and_the_order():
    with pytest.raises(VendorModelError, match=r"acme_lm393\.lib:5: subcircuit ACME393 has 5 "
                                               r"pins.*gnd trig out reset ctrl thresh dis vcc"):
        parse_model_option(f"ne555={DATA / 'acme_lm393.lib'}:ACME393")


def _file(tmp_path, text: str) -> Path:
    p = tmp_path / "vendor.lib"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(("line", "hint"), [
    (".control", "control block"),
    (".include other.lib", "paste the included"),
    (".lib models.lib NE555", "paste the referenced"),
    ("E1 5 4 LAPLACE {V(1)} = {1/(1+s)}", "LAPLACE"),
    (".tran 1u 1m", "analysis"),
    ("U1 inv $G_DPWR $G_DGND 1 2 D0_GATE", "digital"),
], ids=["control", "include", "lib-file", "laplace", "analysis", "digital"])
def test_refused_constructs_name_file_line_and_fix(tmp_path, line, hint):
    p = _file(tmp_path, f"* vendor\n.SUBCKT X393 1 2 3 4 5\nR1 1 4 1k\n{line}\n.ENDS\n")
    with pytest.raises(VendorModelError, match=rf"vendor\.lib:4: .*{hint}"):
        parse_model_option(f"lm393={p}")


def test_ngspice_failure_is_mapped_to_the_vendor_line(tmp_path):
    p = _file(tmp_path, "* vendor\n.SUBCKT X393 1 2 3 4 5\nR1 1 4 1k\n"
                        "E1 5 4 VALUE={ FOO(V(1)) }\n.ENDS\n")
    model = parse_model_option(f"lm393={p}")
    with pytest.raises(SpiceError, match=r"vendor\.lib:4: ngspice cannot run 'E1 5 4"):
        run_validation(vendor_models=[model], parts=(), shipped=False)


def test_library_markers_and_end_keep_line_numbers(tmp_path):
    p = _file(tmp_path, ".LIB ACME\n.SUBCKT X393 1 2 3 4 5\n+ \nR1 1 4 1k\n"
                        "XQ 5 4 NOSUCH\n.ENDS\n.ENDL\n.END\n")
    model = parse_model_option(f"lm393={p}")
    assert model.text.splitlines()[0] == "*" and len(model.text.splitlines()) == 8
    with pytest.raises(SpiceError, match=r"vendor\.lib:5: "):
        run_validation(vendor_models=[model], parts=(), shipped=False)


def test_cli_errors_are_one_line_exit_2(capsys, tmp_path):
    assert main(["validate", "--model", f"ne555={tmp_path / 'missing.lib'}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.lib" in err[0] and "cannot read" in err[0]
    assert main(["validate", "--model", "opamp=x.lib"]) == 2
    assert "ne555, lm393, 2n7000" in capsys.readouterr().err


@settings(max_examples=200, deadline=None)
@given(text=st.text(max_size=40))
def test_any_option_text_is_a_clear_error_or_a_model(text):
    try:
        parse_model_option(text)
    except VendorModelError as exc:
        assert "\n" not in str(exc).strip() or "--model" in str(exc)
