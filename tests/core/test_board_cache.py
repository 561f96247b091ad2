"""The per-parameter-set caches of the board's declarations (thresholds, settling
temperatures, mode flows): keyed by every parameter they derive from, never sharing mutable
state between boards, and invisible in the runs' results."""

from __future__ import annotations

import contextlib
from dataclasses import replace

from hypothesis import given, settings

from reflexsim.blocks import comparator as cmp
from reflexsim.blocks import thermal as th
from reflexsim.blocks import thermistor as ntc
from reflexsim.blocks import timer555 as t555
from reflexsim.board import paper_board
from reflexsim.hybrid import derived
from reflexsim.params import BoardParams
from reflexsim.race import run_path

from .test_race_properties import PROPERTY_SETTINGS, boards

#: The cached derivations, by module and name.
CACHED = ((t555, "_declared"), (cmp, "_thresholds"), (th, "_modes"))


@contextlib.contextmanager
def uncached():
    """Boards built afresh: each cached derivation replaced by the function it wraps."""
    saved = [(mod, name, getattr(mod, name)) for mod, name in CACHED]
    try:
        for mod, name, fn in saved:
            setattr(mod, name, fn.__wrapped__)
        yield
    finally:
        for mod, name, fn in saved:
            setattr(mod, name, fn)


def _declared(board) -> dict:
    """What each cached part derived: thresholds, targets and flows (by identity of the
    shared, immutable flow objects' matrices)."""
    t, c, b = board.part("timer555"), board.part("comparator"), board.part("thermal")
    return {
        "555": (t._trig_guard[False][0].threshold.level,
                t._thresh_guard[False][0].threshold.level,
                {k: (f.a.tolist(), f.b.tolist()) for k, f in t._flows.items()}),
        "comparator": (c.v_trip, c.v_release, c.t_trip_c, c.t_release_c),
        "thermal": (dict(b._targets),
                    {k: (f.a.tolist(), f.b.tolist()) for k, f in b._flows.items()}),
    }


def _events(res) -> list[tuple]:
    return [(e.t_s, e.source, e.kind, tuple(sorted(e.data.items()))) for e in res.events]


def test_different_parameter_sets_never_share_an_entry():
    """A change of any parameter a cached derivation reads makes that derivation a new
    entry (a miss), whose values equal the uncached derivation's; the others are hits."""
    p = BoardParams()
    variants = {
        "555": replace(p, timer555=replace(p.timer555, r_timing_ohm=2 * p.timer555.r_timing_ohm)),
        "comparator": replace(p, comparator=replace(p.comparator, pot_ratio=0.7)),
        "thermal": replace(p, thermal=replace(p.thermal,
                                              tau_contact_s=2 * p.thermal.tau_contact_s)),
        "supply": replace(p, supply=replace(p.supply, logic_v=4.5)),
        "thermistor": replace(p, thermistor=replace(p.thermistor,
                                                    beta_k=1.1 * p.thermistor.beta_k)),
        "object": replace(p, scenario=replace(p.scenario, object_temp_c=80.0)),
        "ambient": replace(p, scenario=replace(p.scenario, ambient_c=20.0)),
        "bias": replace(p, comparator=replace(p.comparator, bias_current_a=5e-8)),
    }
    changed = {"555": {"_declared"}, "comparator": {"_thresholds"},
               "thermal": {"_modes"}, "supply": {"_thresholds", "_modes"},
               "thermistor": {"_thresholds", "_modes"}, "object": {"_modes"},
               "ambient": {"_modes"}, "bias": {"_thresholds", "_modes"}}
    for mod, name in CACHED:
        getattr(mod, name).cache_clear()
    base = _declared(paper_board(p))
    for what, q in variants.items():
        before = {name: getattr(mod, name).cache_info() for mod, name in CACHED}
        got = _declared(paper_board(q))
        after = {name: getattr(mod, name).cache_info() for mod, name in CACHED}
        for name in before:
            new = name in changed[what]
            assert after[name].misses - before[name].misses == int(new), (what, name)
            assert after[name].hits - before[name].hits == int(not new), (what, name)
        with uncached():
            fresh = paper_board(q)
        assert [getattr(mod, name).cache_info() for mod, name in CACHED] == list(after.values())
        assert got == _declared(fresh), what
    assert _declared(paper_board(p)) == base


def test_boards_share_no_mutable_state():
    """Two boards from one parameter set hold their own mode dicts: changing one's leaves
    the other's (and the next board's) as derived."""
    p = BoardParams()
    a, b = paper_board(p), paper_board(p)
    for name in ("timer555", "thermal"):
        assert a.part(name)._flows is not b.part(name)._flows
        a.part(name)._flows.clear()
        assert b.part(name)._flows and paper_board(p).part(name)._flows
    assert a.part("thermal")._targets is not b.part("thermal")._targets


def test_runs_hit_the_caches():
    """A second run of a parameter set derives nothing again (the caches are in use)."""
    p = replace(BoardParams(), scenario=replace(BoardParams().scenario, object_temp_c=91.5))
    run_path(p, "reflex")
    before = [getattr(mod, name).cache_info() for mod, name in CACHED]
    run_path(p, "reflex")
    after = [getattr(mod, name).cache_info() for mod, name in CACHED]
    for b, a in zip(before, after, strict=True):
        assert a.hits > b.hits and a.misses == b.misses


@settings(PROPERTY_SETTINGS, max_examples=20)
@given(boards())
def test_cached_and_uncached_runs_give_identical_events(p):
    """Over random boards, both paths' events (times, data) are the same bit for bit
    whether the declarations come from the caches (a second run: a hit) or afresh."""
    for path in ("reflex", "brain"):
        run_path(p, path)
        cached = _events(run_path(p, path)[2])
        with uncached():
            fresh = _events(run_path(p, path)[2])
        assert cached == fresh


def test_dividers_are_keys_by_value_and_unhashable_inputs_are_derived_afresh():
    """Two dividers of the same parameters are one cache key (a board's own divider object
    need not be the cached one); an argument that cannot be hashed is derived by the
    wrapped function, with the same values."""
    p = BoardParams()
    a = ntc.NtcDivider(p.thermistor, p.supply.logic_v, p.comparator.bias_current_a)
    b = ntc.NtcDivider(p.thermistor, p.supply.logic_v, p.comparator.bias_current_a)
    c = ntc.NtcDivider(p.thermistor, 4.5, p.comparator.bias_current_a)
    assert a == b and hash(a) == hash(b) and a != c

    class Unhashable(ntc.NtcDivider):
        __slots__ = ()
        __hash__ = None  # type: ignore[assignment]

    u = Unhashable(p.thermistor, p.supply.logic_v, p.comparator.bias_current_a)
    before = cmp._thresholds.cache_info()
    got = derived(cmp._thresholds, p.comparator, p.supply.logic_v, u)
    assert cmp._thresholds.cache_info() == before
    assert got == derived(cmp._thresholds, p.comparator, p.supply.logic_v, a)
