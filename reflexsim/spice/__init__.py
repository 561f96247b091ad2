"""ngspice side of reflexsim: netlist templates, the runner and the crosscheck.

The netlists in ``netlists/`` are the reference the behavioural blocks are judged by; they
are filled from the same :class:`~reflexsim.params.BoardParams` (see :mod:`.template`).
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
