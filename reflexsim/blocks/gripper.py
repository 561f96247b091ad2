"""Rack-and-pinion parallel gripper: one pinion between two racks, one rack per finger.

Each finger moves ``r_p · θ_out`` for an output-shaft angle ``θ_out = θ / N``, so the gap
between the fingers changes by ``2 r_p θ / N``. The fingers' mass and their slide friction are
reflected to the motor shaft (the friction through the gearbox efficiency). The gap is
limited by end stops; a held object is a stop at its width.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..validation import ParameterError, check_fields, param
from .motor import MotorParams

__all__ = ["GripperParams", "gap_per_rad_m", "shaft_inertia_kg_m2", "shaft_coulomb_n_m",
           "shaft_static_n_m"]


@dataclass(frozen=True, slots=True)
class GripperParams:
    """Finger mechanism."""

    pinion_radius_m: float = param(6e-3, "m", 0.0, 0.1, lo_open=True, doc="pinion pitch radius")
    finger_mass_kg: float = param(0.015, "kg", 0.0, 10.0, doc="mass of one finger with its rack")
    slide_friction_n: float = param(3.0, "N", 0.0, 1000.0,
                                    doc="Coulomb friction of one finger's slide and rack")
    gap_min_m: float = param(0.0, "m", 0.0, 1.0, doc="gap at the closed end stop")
    gap_max_m: float = param(0.08, "m", 0.0, 1.0, lo_open=True, doc="gap at the open end stop")

    def __post_init__(self) -> None:
        check_fields(self)
        if self.gap_max_m <= self.gap_min_m:
            raise ParameterError("gap_max_m", self.gap_max_m,
                                 f"must exceed gap_min_m = {self.gap_min_m:g} m")


def gap_per_rad_m(g: GripperParams, m: MotorParams) -> float:
    """Change of the finger gap (m) per radian of the motor shaft."""
    return 2.0 * g.pinion_radius_m / m.gear_ratio


def shaft_inertia_kg_m2(g: GripperParams, m: MotorParams) -> float:
    """Rotor inertia plus the two fingers reflected to the motor shaft (kg·m²)."""
    return m.j_kg_m2 + 2.0 * g.finger_mass_kg * (g.pinion_radius_m / m.gear_ratio) ** 2


def _slides_n_m(g: GripperParams, m: MotorParams) -> float:
    return 2.0 * g.slide_friction_n * g.pinion_radius_m / (m.gear_ratio * m.gear_efficiency)


def shaft_coulomb_n_m(g: GripperParams, m: MotorParams) -> float:
    """Motor Coulomb friction plus the slides' friction reflected to the shaft (N·m)."""
    return m.tau_coulomb_n_m + _slides_n_m(g, m)


def shaft_static_n_m(g: GripperParams, m: MotorParams) -> float:
    """Break-away torque at the shaft (N·m): motor static friction plus the slides' (whose
    static and sliding friction are taken equal)."""
    return m.tau_static_n_m + _slides_n_m(g, m)
