#!/usr/bin/env python3
"""Measure reflex and brain release times, trial after trial, over the serial link.

Per trial: wait until the gripper is ready (not hot, reflex handed back), ``GRIP``, wait for
the heat, record the firmware's events — ``reflex`` (Q-sense edge: the analog reflex has taken
the bridge), ``detect`` and ``open`` (the brain's decision and command), ``rearm`` (555 handed
back) — and the release time (the first of reflex or brain open), all on the device's
``micros()`` clock and counted from the ``grip`` event. Each row is written and flushed as
it arrives; Ctrl-C or a vanished port keep every finished row. A summary (median, spread)
and a plot follow.

    python bench/measure_release.py --port /dev/ttyUSB0 --trials 20 --out release.csv
    reflexsim serve --pty            # prints /dev/pts/N: use that as --port
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from benchlib import base_parser, plot_columns, run_main, wait_ready  # noqa: E402
from tqdm import tqdm  # noqa: E402

from reflexsim.device import Device, DeviceError  # noqa: E402

COLUMNS = ["trial", "grip_t_s", "reflex_s", "detect_s", "open_s", "release_s",
           "release_path", "brain_lag_s", "detect_temp_c", "rearm_s", "n_events",
           "host_time_s"]
SUMMARY = ["reflex_s", "detect_s", "open_s", "release_s", "brain_lag_s"]


def one_trial(dev: Device, trial: int, timeout_s: float) -> dict:
    wait_ready(dev, timeout_s)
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
    # Done when the brain has opened and, if the reflex fired, the 555 is handed back.
    while time.monotonic() < deadline:
        if "open" in seen and ("reflex" not in seen or "rearm" in seen):
            break
        e = dev.next_event(max(deadline - time.monotonic(), 0.0))
        if e is None:
            break
        n += 1
        key = {"brain.reflex_sensed": "reflex", "brain.detect": "detect",
               "brain.release_cmd": "open", "monostable.reset_release": "rearm"}.get(e.kind)
        if key and key not in seen:
            seen[key] = e.t_s - t0
            if key == "detect":
                detect_temp = e.data.get("temp_fw_c")
    cand = [(seen[k], k) for k in ("reflex", "open") if k in seen]
    release, path = min(cand) if cand else (None, "none")
    lag = seen["open"] - seen["reflex"] if {"open", "reflex"} <= seen.keys() else None
    return {"trial": trial, "grip_t_s": t0, "reflex_s": seen.get("reflex"),
            "detect_s": seen.get("detect"), "open_s": seen.get("open"), "release_s": release,
            "release_path": path, "brain_lag_s": lag, "detect_temp_c": detect_temp,
            "rearm_s": seen.get("rearm"), "n_events": n,
            "host_time_s": time.monotonic() - t_host}


def main(argv: list[str] | None = None) -> int:
    p = base_parser(__doc__.splitlines()[0], "release.csv")
    p.add_argument("--trials", type=int, default=10, help="number of trials")
    args = p.parse_args(argv)
    if args.trials < 1:
        p.error("--trials must be >= 1")

    def body(dev: Device, log) -> None:
        with tqdm(total=args.trials, desc="trials", unit="trial", disable=args.no_progress,
                  file=sys.stderr) as bar:
            for i in range(1, args.trials + 1):
                row = one_trial(dev, i, args.timeout)
                log.write(row)
                bar.update(1)
                r = row["release_s"]
                tqdm.write(f"trial {i}: release {'-' if r is None else f'{r * 1e3:.2f} ms'}"
                           f" via {row['release_path']}", file=sys.stdout)
                sys.stdout.flush()

    def plot(path: Path, rows: list[dict]) -> None:
        plot_columns(path, rows, ["reflex_s", "open_s", "brain_lag_s"],
                     f"release times from GRIP ({args.port})")

    return run_main(args, COLUMNS, SUMMARY, body, plot)


if __name__ == "__main__":
    sys.exit(main())
