"""reflexsim: a robot gripper's bio-inspired reflex arc as a mixed-signal simulation.

The public API. Names are loaded on first use, so ``import reflexsim`` (and the command line,
which lives in :mod:`reflexsim.cli`) does not pay for numpy, scipy or matplotlib until a name
that needs them is touched.

Parameters
    :class:`BoardParams` and its sections, :func:`load_toml`, :func:`dump_toml`,
    :func:`apply_sets` (``part.field=value`` strings, engineering notation), :func:`with_value`.
The board and its parts
    :func:`paper_board` (the paper's board as a composition of parts, a
    :class:`ReflexBoard`), :class:`Board`,
    :class:`Part`, :class:`Port`, :class:`Threshold`.
Simulation
    :func:`simulate`, :class:`Simulator`, :class:`SimResult`, :class:`Trace`,
    :class:`Event`, :class:`EventLog`.
Experiments
    :func:`run_race` (:class:`RaceResult`, :class:`PathTimes`), :func:`tune`
    (:class:`TuneResult`), :func:`run_montecarlo` (:class:`MonteCarloSpec`,
    :class:`MonteCarloResult`), :func:`reflex_batch` (many variants at once).
Errors
    :class:`ReflexsimError` and its subclasses (:mod:`reflexsim.errors`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: Public name → the module that defines it.
_API: dict[str, str] = {
    **dict.fromkeys(["BoardParams", "SupplyParams", "ScenarioParams", "BrainParams", "McuParams",
                     "load_toml", "dump_toml", "apply_sets", "with_value"], "reflexsim.params"),
    **dict.fromkeys(["ReflexsimError", "ParameterError", "SimulationError", "SpiceError",
                     "FirmwareError", "DeviceError", "UserError"], "reflexsim.errors"),
    **dict.fromkeys(["Board", "Part", "Port", "Threshold"], "reflexsim.hybrid"),
    **dict.fromkeys(["paper_board", "ReflexBoard"], "reflexsim.board"),
    **dict.fromkeys(["Simulator", "SimResult"], "reflexsim.engine"),
    "simulate": "reflexsim.simulation",
    "Trace": "reflexsim.trace",
    **dict.fromkeys(["Event", "EventLog"], "reflexsim.events"),
    **dict.fromkeys(["run_race", "RaceResult", "PathTimes"], "reflexsim.race"),
    **dict.fromkeys(["tune", "TuneResult"], "reflexsim.tuning"),
    **dict.fromkeys(["run_montecarlo", "MonteCarloSpec", "MonteCarloResult"],
                    "reflexsim.montecarlo"),
    "reflex_batch": "reflexsim.vector",
}

__all__ = [
    "Board", "BoardParams", "BrainParams", "DeviceError", "Event", "EventLog", "FirmwareError",
    "McuParams", "MonteCarloResult", "MonteCarloSpec", "ParameterError", "Part", "PathTimes",
    "Port", "RaceResult", "ReflexBoard", "ReflexsimError", "ScenarioParams", "SimResult",
    "SimulationError", "Simulator", "SpiceError", "SupplyParams", "Threshold", "Trace",
    "TuneResult", "UserError", "apply_sets", "dump_toml", "load_toml", "paper_board",
    "reflex_batch", "run_montecarlo", "run_race", "simulate", "tune", "with_value", "__version__",
]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:  # pyproject.toml is the only place the version is written
        return version("reflexsim")
    except PackageNotFoundError:  # pragma: no cover - a source tree that was never installed
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":  # read from the installed metadata on first use (23 ms)
        globals()[name] = value = _version()
        return value
    try:
        module = _API[name]
    except KeyError:
        raise AttributeError(f"module 'reflexsim' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))


if TYPE_CHECKING:  # what the names are, for type checkers and readers
    __version__: str
    from .board import ReflexBoard, paper_board
    from .engine import SimResult, Simulator
    from .errors import (
        DeviceError,
        FirmwareError,
        ParameterError,
        ReflexsimError,
        SimulationError,
        SpiceError,
        UserError,
    )
    from .events import Event, EventLog
    from .hybrid import Board, Part, Port, Threshold
    from .montecarlo import MonteCarloResult, MonteCarloSpec, run_montecarlo
    from .params import (
        BoardParams,
        BrainParams,
        McuParams,
        ScenarioParams,
        SupplyParams,
        apply_sets,
        dump_toml,
        load_toml,
        with_value,
    )
    from .race import PathTimes, RaceResult, run_race
    from .simulation import simulate
    from .trace import Trace
    from .tuning import TuneResult, tune
    from .vector import reflex_batch
