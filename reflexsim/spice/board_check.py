"""Whole-board solver verification: :func:`reflexsim.simulation.simulate` against
``reflex_board.cir``."""

from __future__ import annotations

import math

from ..params import BoardParams
from . import run_netlist
from .checks import Check, Overlay
from .metrics import crossing_time, nrms_error, rel_error

__all__ = ["board_checks", "board_event_times", "spice_board_times", "BOARD_TOL"]

#: Board times after the contact (target 1 %, set to 0.1 %): both sides run the same
#: thresholds and delays; measured ~3e-6 relative (the netlist's 50 % crossings vs the
#: engine's event instants differ by ~2 us on a 0.54 s trip).
BOARD_TOL = 1e-3
#: Waveforms over the whole run (target 2 %, set to 0.5 %; measured 0.11 % divider, 0.06 %
#: gap): the open end stop is rigid in the engine and a stiff damper in the netlist.
BOARD_WAVE_TOL = 0.005


def board_event_times(events) -> dict[str, float]:
    """First instants (s) of the compared events in a behavioural :class:`EventLog`."""
    out = {"trip": math.nan, "fire": math.nan, "drive": math.nan, "release": math.nan}
    for e in events:
        if e.kind == "comparator.trip" and math.isnan(out["trip"]):
            out["trip"] = e.t_s
        elif e.kind == "monostable.fire" and math.isnan(out["fire"]):
            out["fire"] = e.t_s
        elif (e.kind == "bridge.state" and e.data.get("state") == "forward"
              and math.isnan(out["drive"])):
            out["drive"] = e.t_s
        elif e.kind == "release.clear" and math.isnan(out["release"]):
            out["release"] = e.t_s
    return out


def spice_board_times(board: BoardParams, tr) -> dict[str, float]:
    """The same instants measured on a ``reflex_board.cir`` trace (50 % crossings)."""
    s = board.scenario
    return {
        "trip": crossing_time(tr.t_s, tr["cmp"], board.supply.logic_v / 2, rising=False),
        "fire": crossing_time(tr.t_s, tr["q"], board.timer555.supply_v / 2, rising=True),
        "drive": crossing_time(tr.t_s, tr["vmot"], board.supply.motor_v / 2, rising=True),
        "release": crossing_time(tr.t_s, tr["gap"], s.object_width_m + s.release_clearance_m,
                                 rising=True),
    }


def board_checks(board: BoardParams):
    """Reflex-only race (the brain holds the grip): event times and waveforms."""
    from ..simulation import simulate

    res = simulate(board, brain=False, until="duration")
    beh = board_event_times(res.events)
    tr = run_netlist("reflex_board", board, dict(tb_stop_s=board.scenario.duration_s))
    spi = spice_board_times(board, tr)
    t0 = board.scenario.contact_s
    checks = []
    for key, label in (("trip", "contact to comparator trip"), ("fire", "contact to 555 fire"),
                       ("drive", "contact to bridge forward (override)"),
                       ("release", "contact to object release")):
        b, s = beh[key] - t0, spi[key] - t0
        checks.append(Check("board", label, b, s, rel_error(b, s), BOARD_TOL, "s"))
    bt = res.trace
    dur = board.scenario.duration_s
    for sig_b, sig_s, label, unit in (("v_div", "div", "divider waveform NRMS", "1"),
                                      ("gap_m", "gap", "finger gap waveform NRMS", "1")):
        e = nrms_error(bt.t_s, bt[sig_b], tr.t_s, tr[sig_s], 0.0, dur)
        checks.append(Check("board", label, 0.0, e, e, BOARD_WAVE_TOL, unit))
    overlays = [Overlay("board", "gap_m", "m", bt.t_s, bt["gap_m"], tr.t_s, tr["gap"]),
                Overlay("board", "v_div", "V", bt.t_s, bt["v_div"], tr.t_s, tr["div"])]
    return checks, overlays
