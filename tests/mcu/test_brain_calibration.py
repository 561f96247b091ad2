"""The behavioural brain against the real sketch in simavr, away from the defaults.

Each example tunes the firmware's figures (threshold, hysteresis, averaging, sample period,
drive duty, reset delay) and the scenario, builds the sketch for them (avr-gcc), and races
both brains on the same board: the behavioural brain (:mod:`reflexsim.brain`) and the
firmware (:func:`reflexsim.race.run_race_cosim`).
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reflexsim.mcu.build import build_firmware
from reflexsim.mcu.cosim import simulate_cosim
from reflexsim.params import BoardParams, with_value
from reflexsim.race import run_race, run_race_cosim
from reflexsim.simulation import simulate

from ..boards import board_or_reject

#: simavr's 16 MHz clock (s per cycle).
CYCLE_S = 1 / 16e6
#: The model places the loop's ticks at ``brain.boot_s`` + k periods; the sketch's first tick
#: follows its start-up lines, whose length moves with the digits of the figures it prints
#: (one byte at 115200 Bd is 94 µs in simavr): the two tick grids may then sample one
#: reading apart near the threshold. A decision is then a sample period apart, and the drive
#: it starts (on Timer0's PWM grid) up to a PWM period: the bound on the figures below.
def tick_and_pwm_s(p: BoardParams) -> float:
    return p.brain.sample_period_s + 1.0 / p.brain.pwm_hz


#: The sketch stamps its events with micros(), which counts from Timer0's start in init()
#: (``brain.pwm_origin_s`` after reset) in 4 µs steps: its event times trail the board's.
MICROS_LAG_S = BoardParams().brain.pwm_origin_s
MICROS_RESOLUTION_S = 4e-6
#: The sketch polls the reset deadline once per pass of loop(), which an analogRead (104 µs)
#: and a UART line can hold up: 0.3 ms. Before its first poll it logs the reflex, which
#: ``brain.reflex_log_s`` times at 0.76 ms; the line's digits move it by ±10 µs.
LOOP_POLL_MAX_S = 3e-4
LOG_SPREAD_S = 2e-5
#: The runs that time the RESET end here (s): past the latest trip and reset the draws allow.
RESET_RUN_S = 2.0
#: On the defaults the two tick grids sample the same readings and the drive starts on the
#: same Timer0 edge: the model's ``pwm_origin_s`` is Timer0's start in the project's sketch,
#: which moves by a cycle or two with the length of the C start-up code of a build. simavr
#: stamps the later PWM edges within a few cycles of Timer0's grid (at instruction
#: boundaries, up to 5 cycles late), and the release integrates the drive over some fifty of
#: them: under 1 µs measured, bound by 32 cycles (2 µs).
DEFAULT_DRIVE_ATOL_S = 4 * CYCLE_S
DEFAULT_RELEASE_ATOL_S = 32 * CYCLE_S


def _figures(race: dict) -> dict[str, float | None]:
    return {f"{path}.{k}": race[path][k] for path in ("reflex", "brain")
            for k in ("trip_s", "drive_s", "release_s")}


def test_default_race_figures_agree_to_the_cycle(fw_cache, monkeypatch):
    """On defaults the behavioural brain drives on the firmware's Timer0 edge and releases
    within cycles of it; its detection is the firmware's EV detect plus micros()' lag."""
    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    p = BoardParams()
    model, fw = run_race(p, record=False).to_dict(), run_race_cosim(p)
    assert model["reflex"] == fw["reflex"]
    assert model["brain"]["drive_s"] == pytest.approx(fw["brain"]["drive_s"],
                                                      abs=DEFAULT_DRIVE_ATOL_S)
    assert model["brain"]["release_s"] == pytest.approx(fw["brain"]["release_s"],
                                                        abs=DEFAULT_RELEASE_ATOL_S)
    # the model's decision instant (conversion and processing after its tick) against the
    # sketch's stamp taken right after its conversion and average
    lag = model["brain"]["trip_s"] - fw["brain"]["trip_s"] - MICROS_LAG_S
    assert abs(lag) <= p.brain.processing_s + MICROS_RESOLUTION_S, lag


@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(threshold_c=st.floats(33.0, 60.0), hysteresis_c=st.floats(0.5, 5.0),
       averaging=st.sampled_from([1, 2, 4, 8, 16]),
       sample_period_s=st.sampled_from([0.5e-3, 1e-3, 2e-3, 5e-3]),
       drive_duty=st.floats(0.2, 0.95), reset_delay_s=st.floats(0.0, 0.3),
       object_c=st.floats(65.0, 120.0), ambient_c=st.floats(15.0, 30.0))
def test_tuned_brains_agree(fw_cache, monkeypatch, threshold_c, hysteresis_c, averaging,
                            sample_period_s, drive_duty, reset_delay_s, object_c, ambient_c):
    """Every race figure of both paths within a sample period plus a PWM period of the
    firmware's, and the reflex's RESET (the Q edge's interrupt, then ``reset_delay_s``)
    within the sketch's loop poll of the firmware's.

    Where the sketch hands the 555 back while the bead is still past the comparator's trip
    (a short reset delay and a long average: the sketch re-arms on its lagging average), the
    555 re-fires every few samples until the release. Both brains must show that; the
    reflex's release then depends on the sketch's UART lines, which block its loop and which
    the model does not time (:data:`REFIRE_NOTE`), and is not compared."""
    monkeypatch.setenv("REFLEXSIM_CACHE", str(fw_cache))
    values = {"brain.threshold_c": round(threshold_c, 2), "brain.hysteresis_c": round(
        hysteresis_c, 2), "brain.averaging": averaging, "brain.sample_period_s": sample_period_s,
        "brain.drive_duty": drive_duty, "brain.reset_delay_s": reset_delay_s,
        "scenario.object_temp_c": object_c, "scenario.ambient_c": ambient_c}
    p = board_or_reject(values)
    elf = build_firmware(p, cache=fw_cache).elf
    # the RESET of the reflex run: edge + reset_delay_s in both (the object is hot enough to
    # trip the comparator within a second of contact; the delay is at most 0.3 s)
    short = with_value(p, "scenario.duration_s", RESET_RUN_S)
    res_m = simulate(short, record=False)
    res_f, _ = simulate_cosim(short, elf=elf, record=False, stop_kinds=("monostable.reset",))
    reset_m, reset_f = (r.events.first("monostable.reset") for r in (res_m, res_f))
    assert (reset_m is None) == (reset_f is None)
    if reset_m is not None and reset_f is not None:
        assert -LOG_SPREAD_S <= reset_f.t_s - reset_m.t_s <= LOOP_POLL_MAX_S, (
            reset_m, reset_f)
    refires = _refires(res_m)
    if refires:
        full_f, _ = simulate_cosim(short, elf=elf, record=False,
                                   stop_kinds=("release.clear",))
        assert _refires(full_f), (refires, "the firmware's 555 did not re-fire")
    model, fw = _figures(run_race(p, record=False).to_dict()), _figures(
        run_race_cosim(p, elf=elf))
    bound = tick_and_pwm_s(p)
    for key, m in model.items():
        f = fw[key]
        assert (m is None) == (f is None), (key, m, f)
        if m is None or f is None or (refires and key == "reflex.release_s"):
            continue
        lag = MICROS_LAG_S if key == "brain.trip_s" else 0.0  # an EV stamp
        assert abs(m - f - lag) <= bound, (key, m, f, bound)


#: The sketch re-arms the 555 once its *average* reading is below the comparator's release
#: temperature minus a margin. Holding a heating object after a RESET that cut the reflex
#: short, that average lags the bead (16 samples of 5 ms: 40 ms at some 70 K/s) and the 555
#: is handed back while its trigger is still held: it re-fires, each time logged and reset
#: over the UART (blocking lines the model does not time). Left as the sketch's design.
REFIRE_NOTE = "re-arm on a lagging average"


def _refires(res) -> list[float]:
    """Times (s) the 555 fired again when its RESET was released, before the release."""
    end = res.events.first("release.clear")
    t_end = end.t_s if end is not None else float("inf")
    return [e.t_s for e in res.events if e.kind == "monostable.fire"
            and e.data.get("cause") == "reset_release" and e.t_s < t_end]
