"""The reflex race as it ran before the scipy-free turn-on, for side-by-side measurements.

Two things changed in ``reflexsim race --json`` (issue 11, round 3): the FET turn-on window
was integrated by scipy's ``solve_ivp`` (LSODA, dense output, the same tolerances, scipy
imported on the first turn-on), and the brain run was recorded and continued to the common
end although the JSON needs only the reflex run's trace. :func:`install` puts both back into
this process, so a benchmark can time the code before and after in one run::

    python benchmarks/_before_race.py race --json   # `reflexsim race --json`, as before
"""

from __future__ import annotations

import sys

import numpy as np

__all__ = ["install", "lsoda_integrate"]


class _Dense:
    """scipy's ``OdeSolution`` behind the interface of :class:`reflexsim.rosenbrock.Solution`
    (a float at one time, an array at many)."""

    def __init__(self, sol) -> None:
        self._sol = sol

    def __call__(self, t: float) -> float:
        return float(self._sol(t)[0])

    def values(self, t) -> np.ndarray:
        return self._sol(np.asarray(t, dtype=float))[0]


def lsoda_integrate(rhs, x0: float, window_s: float):
    """The window's integration as before: LSODA at the windowed flow's tolerances (the
    signature and result of :func:`reflexsim.nonlinear.rodas_integrate`)."""
    from scipy.integrate import solve_ivp  # the first turn-on pays the import, as before

    from reflexsim.nonlinear import ATOL_V, RTOL

    sol = solve_ivp(lambda t, y: [rhs(t, y[0])], (0.0, window_s), [x0], method="LSODA",
                    rtol=RTOL, atol=ATOL_V, dense_output=True)
    if not sol.success:
        raise FloatingPointError(f"turn-on integration failed: {sol.message}")
    return _Dense(sol.sol), float(sol.y[0, -1]), np.asarray(sol.t, dtype=float), \
        np.asarray(sol.y[0], dtype=float)


def install(*, integrator: bool = True, brain_trace: bool = True) -> None:
    """Put the code before back: the LSODA turn-on (``integrator``) and both runs traced in
    ``run_race`` whatever the caller asks (``brain_trace``)."""
    from reflexsim import nonlinear, race

    if integrator:
        nonlinear.set_integrator(lsoda_integrate)
    if brain_trace:
        run_race = race.run_race

        def traced_both(p=None, **kw):
            kw.pop("traced", None)
            return run_race(p, **kw)

        race.run_race = traced_both


if __name__ == "__main__":
    install()
    from reflexsim.cli import main

    sys.exit(main(sys.argv[1:]))
