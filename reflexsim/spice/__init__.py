"""ngspice side of reflexsim: netlist templates, the runner, solver verification, validation.

- :mod:`.verification`: the behavioural engine against ngspice on the same equations
  (``netlists/*.cir`` with ``netlists/lib/``): proves the solver, not the models;
- :mod:`.validate`: every part model against references it was not written from (device-level
  netlists in ``netlists/device/``, published tables in ``netlists/data/``, and the user's own
  vendor models through :mod:`.vendor`).

Netlists are filled from :class:`~reflexsim.params.BoardParams` (see :mod:`.template`).
"""

from .runner import (
    SpiceConvergenceError,
    SpiceError,
    SpiceNotFoundError,
    run_batch,
    run_cli,
    run_shared,
)
from .template import board_values, netlist_path, render

__all__ = ["render", "board_values", "netlist_path", "run_shared", "run_cli", "run_batch",
           "SpiceError", "SpiceNotFoundError", "SpiceConvergenceError", "run_netlist"]


def run_netlist(netlist, board=None, overrides=None, *, backend: str = "shared"):
    """Render a shipped netlist from ``board`` (+ ``overrides``) and run it.

    Parameters
    ----------
    backend : {"shared", "cli"}
        PySpice's shared ngspice in this process, or ``ngspice -b`` in a subprocess.
    """
    text = render(netlist, board, overrides)
    name = netlist_path(netlist).name
    if backend == "cli":
        return run_cli(text, name)
    if backend != "shared":
        raise ValueError(f"backend must be 'shared' or 'cli', not {backend!r}")
    return run_shared(text, name)
