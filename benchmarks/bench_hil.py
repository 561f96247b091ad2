"""The bench scripts against the emulated Nano: the figures the README quotes for them.

``reflexsim serve --pty --fast`` runs the real firmware with the board; ``measure_release``
and ``host_brain`` run ``TRIALS`` trials each against it, exactly as against a Nano, and their
JSON summaries give the medians (device clock). The bead's air time constant is shortened
to ``TAU_AIR_S`` so that the trials, which wait for the bead to cool back near ambient, do
not each wait a minute of simulated time.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TRIALS = 5
TAU_AIR_S = 0.3
TIMEOUT_S = 600.0


def _script(name: str, url: str, out: Path, trials: int) -> dict:
    summary = out.with_suffix(".json")
    proc = subprocess.run([sys.executable, str(REPO / "bench" / name), "--port", url,
                           "--trials", str(trials), "--out", str(out), "--summary",
                           str(summary), "--no-plot", "--quiet"],
                          capture_output=True, text=True, timeout=TIMEOUT_S, cwd=REPO)
    if proc.returncode != 0:
        raise RuntimeError(f"{name} failed: {proc.stderr.strip()}")
    return json.loads(summary.read_text(encoding="utf-8"))


def run(quick: bool = False) -> dict:
    trials = 2 if quick else TRIALS
    serve = subprocess.Popen([sys.executable, "-m", "reflexsim.cli", "serve", "--pty",
                              "--fast", "--set", f"thermal.tau_air_s={TAU_AIR_S}"],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL, text=True, cwd=REPO)
    try:
        url = serve.stdout.readline().strip()
        with tempfile.TemporaryDirectory() as d:
            rel = _script("measure_release.py", url, Path(d) / "release.csv", trials)
            host = _script("host_brain.py", url, Path(d) / "host.csv", trials)
    finally:
        serve.terminate()
        serve.wait(timeout=60)
    return {
        "trials": trials,
        "brain_lag_ms_median": rel["brain_lag_s"]["median"] * 1e3,
        "reflex_drive_ms_median": rel["drive_s"]["median"] * 1e3,
        "release_after_drive_ms_median": (rel["release_s"]["median"]
                                          - rel["drive_s"]["median"]) * 1e3,
        "host_latency_ms_median": host["host_latency_s"]["median"] * 1e3,
        "host_round_trip_ms_median": host["host_round_trip_s"]["median"] * 1e3,
    }
