"""Thermal contact of the thermistor bead.

The bead is a first-order thermal lag towards the object while the finger touches it and
towards ambient air otherwise:

.. math:: \\tau \\, dT/dt = T_{env} - T + P_{self} / \\delta

Defaults: Vishay NTCLE100E3 datasheet (thermal time constant 15 s in still air, 1.2 s in oil;
dissipation factor about 7 mW/K). A bead glued to a gripper finger that presses on a hot
object is close to the oil figure: ``tau_contact_s = 1.0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..validation import check_fields, flag, param

__all__ = ["ThermalParams", "bead_tau_s", "bead_target_c", "bead_temperature_c", "crossing_delay_s"]


@dataclass(frozen=True, slots=True)
class ThermalParams:
    """Thermal coupling of the thermistor bead."""

    tau_contact_s: float = param(1.0, "s", 0.0, 1e3, lo_open=True,
                                 doc="bead time constant in good contact "
                                     "(NTCLE100E3: 1.2 s in oil)")
    tau_air_s: float = param(15.0, "s", 0.0, 1e4, lo_open=True,
                             doc="bead time constant in still air (NTCLE100E3: 15 s)")
    dissipation_w_per_k: float = param(7e-3, "W/K", 0.0, 1.0, lo_open=True,
                                       doc="dissipation factor (NTCLE100E3: about 7 mW/K)")
    self_heating: bool = flag(False,
                              doc="add the divider's self-heating rise P/delta to the target")

    def __post_init__(self) -> None:
        check_fields(self)


def bead_tau_s(contact: bool, p: ThermalParams) -> float:
    """Time constant of the bead (s) in contact or in air."""
    return p.tau_contact_s if contact else p.tau_air_s


def bead_target_c(env_c: float, p_self_w: float, p: ThermalParams) -> float:
    """Temperature (°C) the bead settles at: environment plus self-heating rise if enabled.

    Parameters
    ----------
    env_c : float
        Object temperature in contact, ambient otherwise (°C).
    p_self_w : float
        Power dissipated in the thermistor (W).
    """
    return env_c + (p_self_w / p.dissipation_w_per_k if p.self_heating else 0.0)


def bead_temperature_c(t_s: float, t0_c: float, target_c: float, tau_s: float) -> float:
    """Closed-form bead temperature (°C) a time ``t_s`` after starting at ``t0_c``."""
    return target_c + (t0_c - target_c) * math.exp(-t_s / tau_s)


def crossing_delay_s(t0_c: float, target_c: float, tau_s: float, level_c: float) -> float:
    """Time (s) until the bead reaches ``level_c``, or ``inf`` if it never does.

    The trajectory is monotone, so the level is reached iff it lies between the start and the
    target (exclusive of the target, which is only approached).
    """
    lo, hi = sorted((t0_c, target_c))
    if not lo <= level_c <= hi or level_c == target_c:
        return math.inf
    return tau_s * math.log((t0_c - target_c) / (level_c - target_c))
