#!/usr/bin/env python3
"""Sweep the firmware's hot threshold over serial and record where each path trips.

For each threshold (``SET threshold_cx100``), run ``--trials`` grips with telemetry on and
record the firmware's detect temperature and time, and the temperature the firmware read when
the analog reflex fired (the comparator's trip as the ADC sees it; last telemetry sample at
or before the ``reflex`` event). The original threshold is restored at the end, also on
Ctrl-C. One CSV row per trial, flushed as it arrives; summary and plot at the end.

    python bench/threshold_sweep.py --port /dev/ttyUSB0 --thresholds 36 38 40 42 --trials 3
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from benchlib import HZ, TEMP_C, TRIALS, base_parser, run_main, wait_ready  # noqa: E402
from tqdm import tqdm  # noqa: E402

from reflexsim.device import Device, DeviceError  # noqa: E402

COLUMNS = ["trial", "threshold_c", "repeat", "detect_s", "detect_temp_c", "reflex_s",
           "reflex_temp_c", "first_path", "telemetry_dropped"]
SUMMARY = ["detect_temp_c", "reflex_temp_c", "detect_s", "reflex_s"]


def one_trial(dev: Device, timeout_s: float) -> dict:
    wait_ready(dev, timeout_s)
    dev.clear_telemetry()
    drops0 = dev.stats.telemetry_dropped_device
    dev.command("GRIP")
    grip, _ = dev.wait_event(fw_kind="grip", timeout_s=timeout_s)
    if grip is None:
        raise DeviceError(f"no grip event within {timeout_s:g} s after GRIP")
    detect = reflex = None
    deadline = time.monotonic() + timeout_s
    while (detect is None or reflex is None) and time.monotonic() < deadline:
        e = dev.next_event(max(deadline - time.monotonic(), 0.0))
        if e is None:
            break
        if e.kind == "brain.detect" and detect is None:
            detect = e
        elif e.kind == "brain.reflex_sensed" and reflex is None:
            reflex = e
        elif e.kind == "brain.stop_cmd" and detect is not None:
            break  # brain done; a reflex that has not fired by now will not
        elif e.kind == "monostable.reset_release" and reflex is not None:
            break  # reflex done: it released the object before the brain's threshold
    # The temperature the firmware had averaged when Q rose: carried by the reflex event
    # itself, else the last telemetry sample at or before it.
    reflex_temp = None if reflex is None else reflex.data.get("temp_fw_c")
    if reflex is not None and reflex_temp is None:
        before = None
        while True:
            t = dev.telemetry(0.0)
            if t is None or t.t_s > reflex.t_s:
                break
            before = t
        reflex_temp = before.temp_c if before is not None else None
    first = min(((e.t_s, n) for e, n in ((detect, "brain"), (reflex, "reflex")) if e),
                default=(None, "none"))[1]
    return {"detect_s": detect.t_s - grip.t_s if detect else None,
            "detect_temp_c": detect.data.get("temp_fw_c") if detect else None,
            "reflex_s": reflex.t_s - grip.t_s if reflex else None,
            "reflex_temp_c": reflex_temp, "first_path": first,
            "telemetry_dropped": dev.stats.telemetry_dropped_device - drops0}


def main(argv: list[str] | None = None) -> int:
    p = base_parser(__doc__.splitlines()[0], "threshold_sweep.csv")
    p.add_argument("--thresholds", type=TEMP_C, nargs="+", default=[36.0, 38.0, 40.0, 42.0],
                   metavar="DEGC", help="thresholds to try (degC)")
    p.add_argument("--trials", type=TRIALS, default=2, help="grips per threshold")
    p.add_argument("--hz", type=HZ, default=200, help="telemetry rate (1..1000 Hz)")
    args = p.parse_args(argv)
    saved: dict[str, int] = {}

    def body(dev: Device, log) -> None:
        saved["threshold_cx100"] = dev.get("threshold_cx100")
        dev.command(f"STREAM {args.hz}")
        total = len(args.thresholds) * args.trials
        n = 0
        with tqdm(total=total, desc="sweep", unit="trial", disable=args.no_progress,
                  file=sys.stderr) as bar:
            for thr in args.thresholds:
                dev.set("threshold_cx100", round(thr * 100))
                for k in range(1, args.trials + 1):
                    n += 1
                    row = {"trial": n, "threshold_c": thr, "repeat": k,
                           **one_trial(dev, args.timeout)}
                    log.write(row)
                    bar.update(1)
                    tqdm.write(f"trial {n}: threshold {thr:g} degC detect at "
                               f"{row['detect_temp_c']} degC, reflex read "
                               f"{row['reflex_temp_c']} degC", file=sys.stdout)
                    sys.stdout.flush()

    def plot(path: Path, rows: list[dict]) -> None:
        from matplotlib.figure import Figure  # no pyplot, no backend switch

        fig = Figure(figsize=(6, 4))
        ax = fig.subplots()
        for col, label in (("detect_temp_c", "brain detect"), ("reflex_temp_c", "reflex")):
            pts = [(r["threshold_c"], r[col]) for r in rows if r.get(col) is not None]
            if pts:
                ax.plot(*zip(*pts, strict=True), "o", label=label)
        ths = [r["threshold_c"] for r in rows]
        ax.plot([min(ths), max(ths)], [min(ths), max(ths)], "k:", label="threshold")
        ax.set_xlabel("firmware threshold (degC)")
        ax.set_ylabel("firmware temperature at trip (degC)")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(path, dpi=100)

    return run_main(args, COLUMNS, SUMMARY, body, plot, saved)


if __name__ == "__main__":
    sys.exit(main())
