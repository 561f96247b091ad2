#!/usr/bin/env python3
"""The third path: the host decides from telemetry and commands the release over serial.

The firmware's own release is switched off (``SET auto 0``) and telemetry streamed
(``STREAM <hz>``). Per trial: ``GRIP``; read ``T`` lines until the firmware's temperature
reaches the threshold; send ``OPEN``; the firmware's ``EV <micros> open src=host`` line
stamps when the command took effect. The host-brain latency is that stamp minus the stamp
of the telemetry sample that crossed, both on the device clock: serial out, USB, the host's
decision, serial back and the firmware's command handling, all included. Telemetry lines lost
on the way (sequence gaps) are counted. Settings are restored at the end, also on Ctrl-C.

    python bench/host_brain.py --port socket://127.0.0.1:5555 --trials 10 --out host.csv
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from benchlib import (  # noqa: E402
    HZ,
    TEMP_C,
    TRIALS,
    base_parser,
    plot_columns,
    run_main,
    wait_ready,
)
from tqdm import tqdm  # noqa: E402

from reflexsim.device import Device, DeviceError  # noqa: E402

COLUMNS = ["trial", "grip_t_s", "cross_s", "cross_temp_c", "open_s", "host_latency_s",
           "host_round_trip_s", "reflex_s", "reflex_minus_host_s", "telemetry_dropped",
           "threshold_c"]
SUMMARY = ["host_latency_s", "host_round_trip_s", "cross_s", "open_s", "reflex_s"]


#: Start a trial only this far below the host threshold (K), so every trial heats across it.
START_BELOW_K = 1.0


def one_trial(dev: Device, trial: int, threshold_c: float, timeout_s: float) -> dict:
    wait_ready(dev, timeout_s, max_temp_c=threshold_c - START_BELOW_K)
    dev.clear_telemetry()
    drops0 = dev.stats.telemetry_dropped_device
    dev.command("GRIP")
    grip, pre = dev.wait_event(fw_kind="grip", timeout_s=timeout_s)
    if grip is None:
        raise DeviceError(f"no grip event within {timeout_s:g} s after GRIP")
    deadline = time.monotonic() + timeout_s
    while True:
        t = dev.telemetry(max(deadline - time.monotonic(), 0.0))
        if t is None:
            raise DeviceError(f"temperature did not reach {threshold_c:g} degC within "
                              f"{timeout_s:g} s (telemetry stopped, object too cold, or the "
                              "reflex released it first: try a lower --threshold-c)")
        if t.t_s >= grip.t_s and t.temp_c >= threshold_c:
            break
    dev.command("OPEN")
    t_reply = time.monotonic()
    opened, seen = dev.wait_event("brain.release_cmd", timeout_s=timeout_s)
    if opened is None:
        raise DeviceError("no open event after OPEN")
    # The reflex may have fired on its own before or after; wait briefly for its 555 to be
    # handed back so the next trial starts clean (wait_ready does the rest).
    reflex = next((e for e in seen if e.kind == "brain.reflex_sensed"), None)
    r = reflex.t_s - grip.t_s if reflex else None
    return {"trial": trial, "grip_t_s": grip.t_s, "cross_s": t.t_s - grip.t_s,
            "cross_temp_c": t.temp_c, "open_s": opened.t_s - grip.t_s,
            "host_latency_s": opened.t_s - t.t_s, "host_round_trip_s": t_reply - t.t_host_s,
            "reflex_s": r, "reflex_minus_host_s": None if r is None else
            r - (opened.t_s - grip.t_s),
            "telemetry_dropped": dev.stats.telemetry_dropped_device - drops0,
            "threshold_c": threshold_c}


def main(argv: list[str] | None = None) -> int:
    p = base_parser(__doc__.splitlines()[0], "host_brain.csv")
    p.add_argument("--trials", type=TRIALS, default=10, help="number of trials")
    p.add_argument("--hz", type=HZ, default=200, help="telemetry rate (1..1000 Hz)")
    p.add_argument("--threshold-c", type=TEMP_C,
                   help="host threshold (default: the device's rearm temperature, which lies "
                        "below the reflex's trip, so the host acts before the reflex "
                        "releases the object)")
    args = p.parse_args(argv)
    saved: dict[str, int] = {}

    def body(dev: Device, log) -> None:
        saved["auto"] = dev.get("auto")
        thr = args.threshold_c
        if thr is None:
            thr = dev.get("rearm_cx100") / 100.0
        dev.set("auto", 0)
        dev.command(f"STREAM {args.hz}")
        with tqdm(total=args.trials, desc="trials", unit="trial", disable=args.no_progress,
                  file=sys.stderr) as bar:
            for i in range(1, args.trials + 1):
                row = one_trial(dev, i, thr, args.timeout)
                log.write(row)
                bar.update(1)
                tqdm.write(f"trial {i}: host latency {row['host_latency_s'] * 1e3:.2f} ms",
                           file=sys.stdout)
                sys.stdout.flush()

    def plot(path: Path, rows: list[dict]) -> None:
        plot_columns(path, rows, ["host_latency_s", "host_round_trip_s"],
                     f"host-brain latency ({args.port})")

    return run_main(args, COLUMNS, SUMMARY, body, plot, saved)


if __name__ == "__main__":
    sys.exit(main())
