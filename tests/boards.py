"""Helpers the property tests share to make boards."""

from __future__ import annotations

from collections.abc import Mapping

from hypothesis import assume

from reflexsim.params import BoardParams, ParameterError, with_value


def board_or_reject(values: Mapping[str, object], base: BoardParams | None = None
                    ) -> BoardParams:
    """``base`` (default: the defaults) with ``values`` (flat ``section.field`` names) set;
    a combination the parameters refuse rejects the hypothesis example."""
    p = base or BoardParams()
    try:
        for k, v in values.items():
            p = with_value(p, k, v)
    except ParameterError:
        assume(False)
    return p


def drive_train(board: BoardParams) -> tuple[float, float, float, float, float]:
    """The finger drive seen from the motor shaft, for the independent ODE references: the
    two fingers' slide friction torque (N·m), the inertia (kg·m²), the static and Coulomb
    torques with it (N·m), and the shaft angle from grip to the open stop (rad)."""
    m, g = board.motor, board.gripper
    slides = 2 * g.slide_friction_n * g.pinion_radius_m / (m.gear_ratio * m.gear_efficiency)
    j = m.j_kg_m2 + 2 * g.finger_mass_kg * (g.pinion_radius_m / m.gear_ratio) ** 2
    ts, tc = m.tau_static_n_m + slides, m.tau_coulomb_n_m + slides
    theta_open = (g.gap_max_m - board.scenario.object_width_m) / (2 * g.pinion_radius_m
                                                                 / m.gear_ratio)
    return slides, j, ts, tc, theta_open


def drive_events(motor, tau_static_n_m: float, theta_open_rad: float):
    """The terminal events of those ODE references: the motor's break-away (its torque
    reaches the static friction) and the fingers at the open stop."""
    def breakaway(t, x):
        return motor.k_v_s_per_rad * x[0] - tau_static_n_m
    breakaway.terminal = True  # type: ignore[attr-defined]

    def stop(t, x):
        return x[2] - theta_open_rad
    stop.terminal = True  # type: ignore[attr-defined]
    return breakaway, stop
