"""An open-ended emulated Nano (``reflexsim serve``) keeps a window of the firmware's pin
changes and ADC samples, not the whole session: its memory stays bounded however long it
runs, and what it reports does not change."""

from __future__ import annotations

from reflexsim.mcu import serve
from reflexsim.params import BoardParams

#: Simulated session (s), and the window kept (s) with the sample count that triggers a trim
#: (small here so that a short run trims many times).
SESSION_S, WINDOW_S, TRIM_AT = 4.0, 0.5, 1000


def _session(elf, monkeypatch=None) -> serve.EmulatedNano:
    if monkeypatch is not None:
        monkeypatch.setattr(serve, "HISTORY_S", WINDOW_S)
        monkeypatch.setattr(serve, "HISTORY_SAMPLES", TRIM_AT)
    n = serve.EmulatedNano(BoardParams(), elf, serve.Scenario(60.0, 25.0, 0.05))
    n.place()
    while n.t_s < SESSION_S:
        n.advance(min(n.t_s + serve.SLICE_S, SESSION_S))
    return n


def test_the_emulator_keeps_a_window_and_reports_the_same(firmware, monkeypatch):
    kept = _session(firmware.elf, monkeypatch)
    b = kept.brain
    # the firmware samples at 1 kHz: the whole session would be about 4,000 samples
    assert len(b._temp_t) <= TRIM_AT + serve.SLICE_S * 1e3 + 1
    assert b._temp_t[0] >= SESSION_S - WINDOW_S - serve.SLICE_S
    assert len(b.adc_log) <= 2 * len(b._temp_t) + serve.SLICE_S * 1e3 + 1
    assert all(c.cycle >= b.mcu.cycles(b._temp_t[0] - serve.SLICE_S) for c in b.pin_log)
    monkeypatch.undo()
    whole = _session(firmware.elf)
    assert len(whole.brain._temp_t) > 3 * TRIM_AT  # the default keeps it all at 4 s
    # the same events, with the same data (the detect's bead temperature included)
    ev = [(e.t_s, e.kind, e.data) for e in kept.all_events()]
    assert ev == [(e.t_s, e.kind, e.data) for e in whole.all_events()]
    assert any(k == "brain.detect" and "temp_bead_c" in d for _, k, d in ev)
