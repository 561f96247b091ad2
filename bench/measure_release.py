#!/usr/bin/env python3
"""Measure reflex and brain release times, trial after trial, over the serial link.

Per trial: wait until the gripper is ready (not hot, reflex handed back) and the bead has
cooled back near ambient (``--ready-temp``, by default the temperature read when the script
started plus ``--ready-margin``), so that trials start alike; record that starting
temperature; ``GRIP``; wait for the heat and record the firmware's events — ``reflex``
(Q-sense edge: the analog reflex has taken the bridge), ``detect`` and ``open`` (the brain's
decision and command), ``release`` (the finger gap passed the release gap: the release
sensor) and ``rearm`` (555 handed back) — all on the device's ``micros()`` clock and counted
from the ``grip`` event. ``drive_s`` is the first opening drive (the earlier of reflex and
open, named in ``drive_path``), ``release_s`` the release itself. Each row is written and
flushed as it arrives; Ctrl-C or a vanished port keep every finished row. A summary (median,
spread) and a plot follow.

    python bench/measure_release.py --port /dev/ttyUSB0 --trials 20 --out release.csv
    reflexsim serve --pty            # prints /dev/pts/N: use that as --port
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from benchlib import (  # noqa: E402
    SECONDS,
    TEMP_C,
    TRIALS,
    base_parser,
    number,
    plot_columns,
    run_main,
    wait_ready,
)
from tqdm import tqdm  # noqa: E402

from reflexsim.device import Device, DeviceError  # noqa: E402

COLUMNS = ["trial", "grip_t_s", "start_temp_c", "reflex_s", "detect_s", "open_s", "drive_s",
           "drive_path", "release_s", "brain_lag_s", "detect_temp_c", "rearm_s", "n_events",
           "host_time_s"]
SUMMARY = ["reflex_s", "detect_s", "open_s", "drive_s", "release_s", "brain_lag_s",
           "start_temp_c"]
#: Firmware events of a trial, by their reflexsim kinds.
KEYS = {"brain.reflex_sensed": "reflex", "brain.detect": "detect",
        "brain.release_cmd": "open", "release.clear": "release",
        "monostable.reset_release": "rearm"}


def one_trial(dev: Device, trial: int, timeout_s: float, ready_temp_c: float,
              ready_timeout_s: float) -> dict:
    st = wait_ready(dev, ready_timeout_s, max_temp_c=ready_temp_c)
    start_temp = st.get("temp_cx100", 0) / 100.0
    t_host = time.monotonic()
    dev.command("GRIP")
    grip, _ = dev.wait_event(fw_kind="grip", timeout_s=timeout_s)
    if grip is None:
        raise DeviceError(f"no grip event within {timeout_s:g} s after GRIP")
    t0 = grip.t_s
    seen: dict[str, float] = {}
    detect_temp = None
    deadline = time.monotonic() + timeout_s
    n = 0
    # Done when the brain has opened and, if the reflex fired, the 555 is handed back (the
    # release, when the gripper has a release sensor, comes long before either).
    while time.monotonic() < deadline:
        if "open" in seen and ("reflex" not in seen or "rearm" in seen):
            break
        e = dev.next_event(max(deadline - time.monotonic(), 0.0))
        if e is None:
            break
        n += 1
        key = KEYS.get(e.kind)
        if key and key not in seen:
            seen[key] = e.t_s - t0
            if key == "detect":
                detect_temp = e.data.get("temp_fw_c")
    cand = [(seen[k], k) for k in ("reflex", "open") if k in seen]
    drive, path = min(cand) if cand else (None, "none")
    lag = seen["open"] - seen["reflex"] if {"open", "reflex"} <= seen.keys() else None
    return {"trial": trial, "grip_t_s": t0, "start_temp_c": start_temp,
            "reflex_s": seen.get("reflex"), "detect_s": seen.get("detect"),
            "open_s": seen.get("open"), "drive_s": drive,
            "drive_path": "brain" if path == "open" else path,
            "release_s": seen.get("release"), "brain_lag_s": lag,
            "detect_temp_c": detect_temp, "rearm_s": seen.get("rearm"), "n_events": n,
            "host_time_s": time.monotonic() - t_host}


def main(argv: list[str] | None = None) -> int:
    p = base_parser(__doc__.splitlines()[0], "release.csv")
    p.add_argument("--trials", type=TRIALS, default=10, help="number of trials")
    p.add_argument("--ready-temp", type=TEMP_C, metavar="C",
                   help="start a trial only once the firmware reads below this (°C; default: "
                        "the temperature read at the start plus --ready-margin)")
    p.add_argument("--ready-margin", type=number("K", 0.0, 100.0, lo_open=True), default=1.0,
                   metavar="K",
                   help="default --ready-temp above the starting temperature (K; default 1)")
    p.add_argument("--ready-timeout", type=SECONDS, default=600.0, metavar="S",
                   help="longest wait for the bead to cool before a trial (s; default 600)")
    args = p.parse_args(argv)

    def body(dev: Device, log) -> None:
        ready = args.ready_temp
        if ready is None:
            ready = dev.status().get("temp_cx100", 0) / 100.0 + args.ready_margin
        tqdm.write(f"trials start below {ready:.2f} degC", file=sys.stderr)
        with tqdm(total=args.trials, desc="trials", unit="trial", disable=args.no_progress,
                  file=sys.stderr) as bar:
            for i in range(1, args.trials + 1):
                row = one_trial(dev, i, args.timeout, ready, args.ready_timeout)
                log.write(row)
                bar.update(1)
                d, r = row["drive_s"], row["release_s"]
                tqdm.write(f"trial {i}: from {row['start_temp_c']:.2f} degC, drive "
                           f"{'-' if d is None else f'{d * 1e3:.2f} ms'} via "
                           f"{row['drive_path']}, release "
                           f"{'-' if r is None else f'{r * 1e3:.2f} ms'}", file=sys.stdout)
                sys.stdout.flush()

    def plot(path: Path, rows: list[dict]) -> None:
        plot_columns(path, rows, ["reflex_s", "open_s", "release_s", "brain_lag_s"],
                     f"release times from GRIP ({args.port})")

    return run_main(args, COLUMNS, SUMMARY, body, plot)


if __name__ == "__main__":
    sys.exit(main())
