"""`pip install` of the built wheel into a fresh virtualenv outside the checkout gives a
working `reflexsim`: netlists, firmware and the simavr shim source ship as package data.

The wheel is built offline from a copy of the checkout (no stale build/ of the tree) and
installed with ``--no-deps`` into a new venv; that venv borrows the third-party dependencies
of the running environment through a ``.pth`` line (appended to ``sys.path`` only, so the
editable install living there is not activated), which keeps the test to seconds and
offline. Every command then runs from a directory with no checkout in reach.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from ..childproc import spawn, stop

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
_IGNORE = shutil.ignore_patterns(".venv", ".git", ".cache-rs", "build", "dist", "*.egg-info",
                                 "__pycache__", ".hypothesis", ".pytest_cache", ".ruff_cache",
                                 "out", "*.png")
#: Longest one command may take (s): the co-simulated race is ~5 s, a first firmware build
#: and shim compile on a clean cache ~15 s on 2 shared cores.
CMD_TIMEOUT_S = 180


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=CMD_TIMEOUT_S, **kw)
    assert proc.returncode == 0, f"{cmd}: {proc.stderr[-2000:]}"
    return proc


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(REPO, src, ignore=_IGNORE)
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
          "-w", str(tmp / "dist"), str(src)])
    (wheel,) = (tmp / "dist").glob("reflexsim-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps",
          str(wheel)])
    purelib = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()"
                                        "['purelib'])"]).stdout.strip())
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (purelib / "_reflexsim_test_deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    work = tmp / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("REFLEXSIM_CACHE", str(tmp / "cache"))
    return {"venv": venv, "work": work, "env": env, "wheel": wheel}


def _cli(installed, *args: str) -> subprocess.CompletedProcess:
    exe = installed["venv"] / "bin" / "reflexsim"
    return _run([str(exe), *args], cwd=installed["work"], env=installed["env"])


def test_package_and_data_come_from_the_venv(installed):
    venv = installed["venv"].resolve()
    out = _run([str(venv / "bin" / "python"), "-c",
                "import reflexsim, reflexsim.resources as r, reflexsim.mcu.fwconfig as f; "
                "print(reflexsim.__file__); print(r.data_dir('netlists')); "
                "print(f.FIRMWARE_DIR)"], cwd=installed["work"], env=installed["env"])
    paths = [Path(x).resolve() for x in out.stdout.split()]
    assert all(venv in p.parents for p in paths), paths
    assert (paths[1] / "reflex_board.cir").is_file()
    assert (paths[2] / "reflex_gripper.ino").is_file()
    assert REPO not in paths[0].parents


def test_version(installed):
    assert _cli(installed, "--version").stdout.strip() == "reflexsim 0.1.0"


def test_race_and_cosim(installed):
    race = json.loads(_cli(installed, "race", "--json").stdout)
    cosim = json.loads(_cli(installed, "race", "--engine", "cosim", "--json").stdout)
    assert cosim["engine"] == "cosim"
    for d in (race, cosim):
        assert d["reflex"]["release_s"] < d["brain"]["release_s"]


def test_firmware_build_from_the_shipped_sketch(installed):
    out = json.loads(_cli(installed, "firmware", "build", "--json").stdout)
    assert out["sketch"] == "reflex_gripper" and Path(out["hex"]).is_file()


def test_serve_briefly(installed):
    # Spawned to die with this process (a serve outlives a killed pytest otherwise).
    proc = spawn([str(installed["venv"] / "bin" / "reflexsim"), "serve", "--tcp", "0", "--fast",
                  "--duration", "0.2", "--no-control"], cwd=installed["work"],
                 env=installed["env"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                 text=True)
    try:
        out, err = proc.communicate(timeout=CMD_TIMEOUT_S)
    finally:
        stop(proc, signal.SIGKILL)
    assert proc.returncode == 0, err[-2000:]
    assert out.splitlines()[0].startswith("socket://127.0.0.1:")


def test_crosscheck(installed):
    # Two part netlists (and their shared subcircuits) from the wheel; the whole set is the
    # spice tests' job.
    out = json.loads(_cli(installed, "crosscheck", "--block", "comparator", "--block",
                          "timer555", "--json", "--quiet").stdout)
    assert out["all_pass"] and {c["block"] for c in out["checks"]} == {"comparator",
                                                                       "timer555"}


def test_validate(installed):
    # The NE555 against its transistor-level reference netlist, shipped in the wheel.
    out = json.loads(_cli(installed, "validate", "--part", "ne555", "--json", "--quiet").stdout)
    assert out["all_pass"] and {c["part"] for c in out["checks"]} == {"ne555"}
