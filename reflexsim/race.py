"""The race of the paper's Fig. 4: reflex against brain, releasing a hot object.

The same board is simulated twice: with the reflex connected to the override gates, and with
it disconnected so that only the firmware brain can open the gripper. Each path's figures come
from its own event stream.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from .blocks.motor import design_rules
from .engine import SimResult, simulate
from .events import EventLog
from .params import BoardParams, to_flat_dict

__all__ = ["PathTimes", "RaceResult", "run_race", "path_times", "race_summary"]


@dataclass(frozen=True, slots=True)
class PathTimes:
    """Milestones of one release path (s; ``None`` where the path never got there)."""

    contact_s: float | None
    trip_s: float | None
    drive_s: float | None
    release_s: float | None
    trip_temp_c: float | None

    def to_dict(self) -> dict[str, float | None]:
        """JSON-ready mapping."""
        return {k: getattr(self, k) for k in self.__slots__}


def _time(ev) -> float | None:
    return None if ev is None else float(ev.t_s)


def path_times(events: EventLog, path: str) -> PathTimes:
    """Milestones of ``path`` (``"reflex"`` or ``"brain"``) from its run's event stream.

    ``trip_s`` is the comparator trip (reflex) or the firmware's decision (brain);
    ``drive_s`` the first switch of the bridge to forward (opening) at or after it;
    ``release_s`` when the finger gap cleared the object, if that path drove it.
    """
    if path not in ("reflex", "brain"):
        raise ValueError(f"path must be 'reflex' or 'brain', not {path!r}")
    contact = events.first("contact.start")
    trip = events.first("comparator.trip" if path == "reflex" else "brain.detect")
    if path == "reflex" and trip is not None and not events.has("reflex.fired"):
        trip_temp = float(trip.data["temp_bead_c"])
        return PathTimes(_time(contact), float(trip.t_s), None, None, trip_temp)
    if trip is None:
        return PathTimes(_time(contact), None, None, None, None)
    drive = next((e for e in events.of_kind("bridge.state")
                  if e.t_s >= trip.t_s and e.data.get("state") == "forward"), None)
    release = events.first("release.clear", after_s=trip.t_s)
    return PathTimes(_time(contact), float(trip.t_s), _time(drive),
                     _time(release) if drive is not None else None,
                     float(trip.data["temp_bead_c"]))


def _ratio(num: float | None, den: float | None) -> float | None:
    if num is None or den is None or den <= 0:
        return None
    return num / den


@dataclass(frozen=True)
class RaceResult:
    """Both runs of a race and their figures."""

    reflex_run: SimResult
    brain_run: SimResult
    reflex: PathTimes
    brain: PathTimes
    params: BoardParams
    engine: str = "behavioural"

    @property
    def speedup_motion(self) -> float | None:
        """Brain's drive-to-release time over the reflex's."""
        return self.to_dict()["speedup_motion"]

    @property
    def speedup_total(self) -> float | None:
        """Brain's contact-to-release time over the reflex's."""
        return self.to_dict()["speedup_total"]

    def to_dict(self) -> dict[str, Any]:
        """The race JSON: both paths, the speed-ups, the reflex run's motor design rules
        (:func:`reflexsim.blocks.motor.design_rules`; ``None`` without a recorded trace) and
        every parameter used."""
        d = race_summary(self.reflex, self.brain, self.params, self.engine)
        tr, mp = self.reflex_run.trace, self.params.motor
        d["design_rules"] = None if tr.t_s.size == 0 else [r.to_dict() for r in design_rules(
            tr.t_s, tr["i_motor"], tr["omega_out"] * mp.gear_ratio, mp)]
        return d


def race_summary(reflex: PathTimes, brain: PathTimes, params: BoardParams,
                 engine: str) -> dict[str, Any]:
    """The race JSON from two paths' milestones (shared with the co-simulated race)."""
    motion = total = None
    if None not in (reflex.release_s, reflex.drive_s, brain.release_s, brain.drive_s):
        motion = _ratio(brain.release_s - brain.drive_s, reflex.release_s - reflex.drive_s)
    if None not in (reflex.release_s, reflex.contact_s, brain.release_s, brain.contact_s):
        total = _ratio(brain.release_s - brain.contact_s, reflex.release_s - reflex.contact_s)
    return {
        "engine": engine,
        "reflex": reflex.to_dict(),
        "brain": brain.to_dict(),
        "speedup_motion": motion,
        "speedup_total": total,
        "params": to_flat_dict(params),
    }


def run_race(p: BoardParams | None = None, *, record: bool = True) -> RaceResult:
    """Run the race on the behavioural engine.

    Parameters
    ----------
    p : BoardParams, optional
        Parameters (defaults if omitted); ``hbridge.override_enabled`` is set per run.
    record : bool
        Record traces (needed for plots).
    """
    p = p or BoardParams()
    with_reflex = replace(p, hbridge=replace(p.hbridge, override_enabled=True))
    brain_only = replace(p, hbridge=replace(p.hbridge, override_enabled=False))
    r1 = simulate(with_reflex, record=record)
    r2 = simulate(brain_only, record=record)
    return RaceResult(r1, r2, path_times(r1.events, "reflex"), path_times(r2.events, "brain"), p)
