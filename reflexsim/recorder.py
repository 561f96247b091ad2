"""Evaluation of a recorded run: the segments between events, sampled on closed forms.

While a run is recorded, the solver notes for each stretch between two events the anchors in
force (each state's flow and start) and the discrete levels the parts report; nothing is
evaluated then. At the end every anchor is evaluated once over all the sample times of the
stretches it covered, and each part turns its sampled states and levels into its signals.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["SEGMENT_PATTERN", "evaluate_segments"]

#: Where each recorded segment is sampled, as fractions of its length: geometric near the
#: start (fast edges right after an event) and uniform over the rest.
SEGMENT_PATTERN = np.unique(np.concatenate(([0.0], np.geomspace(1e-4, 1.0, 8),
                                            np.linspace(0.0, 1.0, 6))))


def evaluate_segments(segs: Sequence[tuple], owner: Mapping, level_parts: Sequence,
                      names: Mapping[str, Mapping[str, str]],
                      trace_signals: Sequence[tuple[str, str]], error: type
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Sample times and signal rows of a recorded run.

    Parameters
    ----------
    segs : sequence of (t0, t1, anchors, levels)
        The stretches (s), the anchors in force (state name → anchor with ``t0``, ``x0``,
        ``flow``) and the levels of each part in ``level_parts``.
    owner : mapping
        State name → (owning part, its local name).
    level_parts : sequence of Part
        Parts that record signals, in the order of each segment's levels.
    names : mapping
        Per part, its local names (states, continuous inputs) → state names.
    trace_signals : sequence of (str, str)
        The signals in trace order.
    error : type
        Raised as ``error(part, t_s, message)`` for a non-finite state.

    Returns
    -------
    t_s : ndarray, shape (m,)
    data : ndarray, shape (len(trace_signals), m)
    """
    n_seg = len(segs)
    t0s = np.array([sg[0] for sg in segs])
    t1s = np.array([sg[1] for sg in segs])
    lens = np.where(t1s > t0s, SEGMENT_PATTERN.size, 1)
    seg = np.repeat(np.arange(n_seg), lens)
    # Sample j of a segment sits at pattern position j (a point segment at 0).
    pos = np.arange(seg.size) - np.repeat(np.cumsum(lens) - lens, lens)
    ts = t0s[seg] + (t1s - t0s)[seg] * SEGMENT_PATTERN[pos]
    vals: dict[str, np.ndarray] = {}
    for name, (part, local) in owner.items():
        out = np.empty((ts.size, len(part.states[local])))
        # Label each segment with its anchor, then each sample with its segment's label;
        # one closed-form evaluation per anchor over all its samples.
        label: dict[int, int] = {}
        anchors: list = []
        seg_label = np.empty(n_seg, dtype=np.intp)
        for j, sg in enumerate(segs):
            a = sg[2][name]
            k = label.get(id(a))
            if k is None:
                k = label[id(a)] = len(anchors)
                anchors.append(a)
            seg_label[j] = k
        sample_label = seg_label[seg]
        order = np.argsort(sample_label, kind="stable")
        bounds = np.searchsorted(sample_label[order], np.arange(len(anchors) + 1))
        for k, a in enumerate(anchors):
            idx = order[bounds[k]:bounds[k + 1]]
            x = a.flow.at(a.x0, ts[idx] - a.t0)
            if not np.all(np.isfinite(x)):
                j = int(np.argwhere(~np.isfinite(x))[0][0])
                raise error(part.name, float(ts[idx][j]),
                            f"state {part.states[local]} is not finite")
            out[idx] = x
        vals[name] = out
    rows: dict[str, np.ndarray] = {}
    for i, part in enumerate(level_parts):
        local_names = names[part.name]
        n_lv = len(segs[0][3][i])
        lv = [np.array([sg[3][i][k] for sg in segs])[seg] for k in range(n_lv)]
        rows.update(part.record(lambda n, m=local_names: vals[m[n]], lv))
    return ts, np.vstack([rows[name] for name, _ in trace_signals])
