"""The command-line package: lazy imports (what ``--help`` loads, not how long it takes:
timing lives in benchmarks/bench_cli.py), shared options on every command, old option
spellings refused with what to use, one error hierarchy mapped in one place, and figures that
leave the caller's matplotlib backend alone."""

from __future__ import annotations

import argparse
import ast
import json
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from reflexsim import errors
from reflexsim.cli import build_parser, main
from reflexsim.cli.options import one_line

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "reflexsim"
#: Libraries a ``--help`` must not import (each costs 0.06-0.9 s of start-up here).
HEAVY = ("numpy", "scipy", "matplotlib", "PySpice", "tqdm", "cffi", "serial", "vcd")


def _leaf_commands(parser: argparse.ArgumentParser, path=()) -> list[tuple[str, ...]]:
    """Every runnable command line (``("firmware", "build")``, ...), aliases included."""
    out = []
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sub in a.choices.items():
                out += _leaf_commands(sub, (*path, name))
    return out or [path]


LEAVES = _leaf_commands(build_parser())


def test_every_command_is_reached():
    names = {" ".join(c) for c in LEAVES}
    assert names >= {"race", "verify", "crosscheck", "validate", "firmware build",
                     "firmware config", "tune", "montecarlo", "sweep", "learn", "heatmap",
                     "serve", "params"}


def test_help_imports_no_numerical_library():
    """``reflexsim --help`` and every subcommand's ``--help``, in one fresh interpreter:
    the union of what they import holds none of :data:`HEAVY` (so none of them does)."""
    script = f"""
import contextlib, io, json, sys
from reflexsim.cli import main
for argv in {[[]] + [list(c) for c in LEAVES]!r}:
    with contextlib.redirect_stdout(io.StringIO()) as out:
        try:
            main([*argv, "--help"])
        except SystemExit as exc:
            assert exc.code == 0, (argv, exc.code)
    assert "usage:" in out.getvalue(), argv
print(json.dumps(sorted(sys.modules)))
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=ROOT, timeout=120, check=True)
    loaded = json.loads(proc.stdout)
    heavy = sorted(m for m in loaded if m.split(".")[0] in HEAVY)
    assert heavy == [], heavy
    # Building the parser imports the command modules and nothing of the library's physics.
    library = sorted(m for m in loaded if m.startswith("reflexsim.")
                     and not m.startswith("reflexsim.cli"))
    assert library == ["reflexsim.errors", "reflexsim.mcu", "reflexsim.mcu.control",
                       "reflexsim.plot"], library


def test_library_never_imports_the_cli():
    """No module outside ``reflexsim/cli/`` imports the command line (absolute or relative)."""
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] == "cli":
            continue
        pkg = ["reflexsim", *rel.parts[:-1]]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.ImportFrom):
                base = pkg[:len(pkg) - node.level + 1] if node.level else []
                target = ".".join([*base, *(node.module.split(".") if node.module else [])])
                names = [target] + [f"{target}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            if any(n == "reflexsim.cli" or n.startswith("reflexsim.cli.") for n in names):
                offenders.append(f"{rel}:{node.lineno}")
    assert offenders == []


@pytest.mark.parametrize("module,name", [
    ("reflexsim.validation", "ParameterError"), ("reflexsim.params", "ParameterError"),
    ("reflexsim.engine", "SimulationError"), ("reflexsim.spice.runner", "SpiceError"),
    ("reflexsim.spice", "SpiceError"), ("reflexsim.mcu.build", "ToolchainError"),
    ("reflexsim.mcu.build", "BuildError"), ("reflexsim.mcu.shim", "ShimError"),
    ("reflexsim.device", "DeviceError"), ("reflexsim.cli", "UserError"),
    ("reflexsim.protocol", "ProtocolError"), ("reflexsim.device", "ProtocolError"),
    ("reflexsim.trace", "TraceError"), ("reflexsim.spice.rawfile", "RawFileError"),
    ("reflexsim.spice.vendor", "VendorModelError"),
])
def test_errors_are_defined_once(module, name):
    """The old import locations keep working and give the one class of reflexsim.errors."""
    import importlib

    assert getattr(importlib.import_module(module), name) is getattr(errors, name)


def test_one_hierarchy():
    """Every error derives from ReflexsimError; library errors no longer derive from the
    CLI's UserError; the ValueErrors stay ValueErrors."""
    for name in errors.__all__:
        obj = getattr(errors, name)
        if isinstance(obj, type):
            assert issubclass(obj, errors.ReflexsimError), name
            if obj is not errors.UserError and obj is not errors.ReflexsimError:
                assert not issubclass(obj, errors.UserError), name
    for name in ("ParameterError", "ProtocolError", "TraceError", "RawFileError",
                 "VendorModelError"):
        assert issubclass(getattr(errors, name), ValueError), name
    from reflexsim.device import CommandError, MalformedLineError
    from reflexsim.spice.runner import SpiceConvergenceError, SpiceNotFoundError

    for sub, base in ((MalformedLineError, errors.DeviceError),
                      (CommandError, errors.DeviceError),
                      (SpiceNotFoundError, errors.SpiceError),
                      (SpiceConvergenceError, errors.SpiceError)):
        assert issubclass(sub, base)


def test_exit_codes():
    """Input the user can fix exits 2; a simulation that failed once started exits 1."""
    assert errors.exit_code(errors.SimulationError("motor", 0.1, "not finite")) == 1
    for exc in (errors.ParameterError("a.b", 1, "no"), errors.UserError("x"),
                errors.BuildError("x"), errors.DeviceError("x"), errors.SpiceError("n", "x"),
                errors.ToolchainError("x")):
        assert errors.exit_code(exc) == 2, exc


def test_parameter_error_is_one_line_exit_2(capsys):
    assert main(["race", "--set", "thermistor.r25_ohm=-1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "thermistor.r25_ohm" in err and "ohm" in err
    assert "Traceback" not in err


@pytest.mark.parametrize("argv,says", [
    (["verify", "--plot", "out"], "--plot-dir DIR"),
    (["crosscheck", "--plot", "out"], "--plot-dir DIR"),
    (["montecarlo", "--n", "8", "--plot", "out"], "--plot-dir DIR"),
], ids=["verify", "crosscheck", "montecarlo"])
def test_old_plot_folder_spelling_says_what_to_use(argv, says, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_sweep_plot_takes_a_file_and_refuses_a_folder(tmp_path, capsys):
    assert main(["sweep", "comparator.pot_ratio=0.6:0.7:2", "--plot", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "is a directory" in err and str(tmp_path / "sweep.png") in err


def test_shared_options_on_every_command():
    """``--version`` on every command; ``--params`` with ``--set`` wherever a board is taken;
    ``--plot`` names one file where it exists, several figures go to ``--plot-dir``."""
    parser = build_parser()

    def options(argv: tuple[str, ...]) -> dict[str, argparse.Action]:
        p = parser
        for name in argv:
            sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
            p = sub.choices[name]
        return {o: a for a in p._actions for o in a.option_strings}

    for leaf in LEAVES:
        opts = options(leaf)
        assert "--version" in opts, leaf
        if "--params" in opts:
            assert "--set" in opts, leaf
        if "--plot" in opts and opts["--plot"].help != argparse.SUPPRESS:
            assert opts["--plot"].metavar == "FILE.png", leaf
        if "--plot-dir" in opts:
            assert opts["--plot-dir"].metavar == "DIR", leaf
    for leaf in (("race",), ("tune",), ("montecarlo",), ("verify",), ("validate",),
                 ("learn",), ("heatmap",), ("params",), ("firmware", "build")):
        assert "--json" in options(leaf), leaf
    for leaf in (("montecarlo",), ("sweep",), ("verify",), ("validate",), ("learn",),
                 ("heatmap",)):
        assert "--quiet" in options(leaf), leaf


@pytest.mark.parametrize("argv", [["--version"], ["race", "--version"],
                                  ["firmware", "build", "--version"]])
def test_version_everywhere(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    assert capsys.readouterr().out == f"reflexsim {version('reflexsim')}\n"


def test_executor_names_match_the_library():
    """``learn --executor`` lists its choices without importing the learning package."""
    from reflexsim.cli.learn import EXECUTORS
    from reflexsim.learn.seeds import EXECUTORS as LIBRARY

    assert EXECUTORS == LIBRARY


def test_serve_help_shows_the_control_lines(capsys):
    with pytest.raises(SystemExit):
        main(["serve", "--help"])
    from reflexsim.mcu.serve import CONTROL_HELP

    assert CONTROL_HELP.splitlines()[1] in capsys.readouterr().out


@given(st.text(max_size=40))
def test_one_line_is_one_printable_line(text):
    out = one_line(text)
    assert out.isprintable() and "\n" not in out
    if text.isprintable():
        assert out == text


def test_figures_leave_the_backend_alone(tmp_path):
    """Drawing every kind of figure in a process whose backend is set to ``svg``: the backend
    stays, pyplot is never imported, and the PNGs are written."""
    script = f"""
import matplotlib, sys
matplotlib.use("svg")
import reflexsim.plot, reflexsim.learn.plots, reflexsim.montecarlo, reflexsim.sweep
from pathlib import Path
from reflexsim.params import BoardParams
from reflexsim.race import run_race
from reflexsim.montecarlo import run_montecarlo, plot_histograms
from reflexsim.learn.plots import plot_seeds
out = Path({str(tmp_path)!r})
race = run_race(BoardParams(), record=True)
paths = [reflexsim.plot.plot_race(race, out / "race.png")]
paths += plot_histograms(run_montecarlo(BoardParams(), 64, seed=3), out / "mc")
summary = {{"per_seed": [{{"seed": 0, "latter_half_perfect": 15, "of": 15}},
                        {{"seed": 1, "latter_half_perfect": 14, "of": 15}}],
           "seeds": 2, "perfect_latter_half": 1, "share_perfect_latter_half": 0.5}}
paths.append(plot_seeds(summary, out / "seeds.png"))
assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
assert "matplotlib.pyplot" not in sys.modules
for p in paths:
    assert Path(p).read_bytes()[:4] == b"\\x89PNG", p
print(len(paths))
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout) == 8  # Fig. 4, six histograms, the per-seed figure
