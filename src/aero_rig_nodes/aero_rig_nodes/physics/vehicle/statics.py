"""Static equilibrium of the car on the rig: corner loads at trim, aero balance, and the
platform (ride heights) at other speeds with the nonlinear aero map.

At trim the car carries gravity and the trim downforce (map at the trim ride heights and
speed) through springs, bars and tyres: K x = load (``VehicleConfig.static_load_vector``),
tyre load = k_tyre * tyre compression. At another speed the map's downforce changes and
with it the ride heights, which change the downforce again: ``platform_at_speed`` solves
that fixed point (scipy ``fsolve``) on the linear springs, with the map clipped to its grid
as everywhere else.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..errors import PhysicsError
from .config import VehicleConfig
from .mechanics import body_force_matrix, stiffness_matrix

__all__ = ["StaticState", "static_state", "platform_at_speed"]


class StaticState(NamedTuple):
    """Loads at an equilibrium [N]; ride heights [m] (absolute when the config has a map)."""

    tire_load_N: NDArray[np.float64]
    axle_downforce_N: NDArray[np.float64]
    aero_balance_front: float
    ride_height_m: NDArray[np.float64]
    chassis_disp_from_trim: NDArray[np.float64]


def static_state(config: VehicleConfig) -> StaticState:
    """The trim equilibrium (the plant's zero state)."""
    down = config.trim_downforce_N
    total = float(down.sum())
    balance = float(down[0] / total) if total and down.size > 1 else float("nan")
    return StaticState(config.static_tire_load_N, down.copy(), balance, config.trim_ride_height_m.copy(),
                       np.zeros(config.n_body))


def platform_at_speed(config: VehicleConfig, speed_mps: float) -> StaticState:
    """Equilibrium at ``speed_mps`` (same density), relative to trim: the aero platform."""
    from scipy.optimize import fsolve  # here: a node builds its car without the solver

    amap = config.aero_map
    if amap is None:
        raise PhysicsError(f"{config.name}: no aero map, the platform does not depend on ride height")
    k = stiffness_matrix(config)
    force_of = body_force_matrix(config, config.axle_rows)          # generalised force per axle newton
    nb = config.n_body

    def axle_forces(x: NDArray[np.float64]) -> NDArray[np.float64]:
        rh = config.trim_ride_height_m + config.axle_rows @ x[:nb]
        front, rear = amap.downforce_N(rh[0], rh[1], speed_mps, config.air_density_kgpm3)
        return np.array([float(front), float(rear)])

    def residual(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return k @ x - force_of @ (axle_forces(x) - config.trim_downforce_N)

    x, info, ok, msg = fsolve(residual, np.zeros(config.n_dof), full_output=True, xtol=1e-12)
    if ok != 1:
        raise PhysicsError(f"{config.name}: no static equilibrium at {speed_mps:g} m/s ({msg})")
    down = axle_forces(x)
    tire = config.static_tire_load_N + config.tire_stiffness_Npm * (0.0 - x[nb:])
    rh = config.trim_ride_height_m + config.axle_rows @ x[:nb]
    return StaticState(tire, down, float(down[0] / down.sum()), rh, x[:nb])
