"""Static equilibrium of the car on the rig: corner loads at trim, aero balance, and the
platform (ride heights) at other speeds with the nonlinear aero map.

At trim the car carries gravity and the trim downforce (map at the trim ride heights and
speed) through springs, bars and tyres: K x = load (``static_load_vector``),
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
from .geometry import body_row
from .mechanics import body_force_matrix, stiffness_matrix
from .statespace import AeroMode, car_lti, plant_lti

__all__ = ["StaticState", "static_load_vector", "static_tire_load_N", "static_state", "platform_at_speed",
           "trim_outputs", "trim_displacement", "aero_car_trim_input_N"]


class StaticState(NamedTuple):
    """Loads at an equilibrium [N]; ride heights [m] (absolute when the config has a map)."""

    tire_load_N: NDArray[np.float64]
    axle_downforce_N: NDArray[np.float64]
    aero_balance_front: float
    ride_height_m: NDArray[np.float64]
    chassis_disp_from_trim: NDArray[np.float64]


def static_load_vector(config: VehicleConfig) -> NDArray[np.float64]:
    """Generalised static load: gravity on body and wheels, trim downforce at the axle lines [N, N m]."""
    nb, nc = config.n_body, config.n_corners
    q = np.zeros(config.n_dof)
    q[:nb] = -config.gravity_mps2 * config.sprung_mass_kg * body_row(0.0, 0.0, nb)
    q[nb:nb + nc] = -config.gravity_mps2 * config.unsprung_mass_kg
    q[:nb] -= config.axle_rows.T @ config.trim_downforce_N
    return q


def static_tire_load_N(config: VehicleConfig) -> NDArray[np.float64]:
    """Tyre loads at trim [N] per corner: K x = static load (springs, bars and tyres, no
    aero stiffness), load = k_tyre (0 - z_unsprung)."""
    x = np.linalg.solve(stiffness_matrix(config), static_load_vector(config))
    return -config.tire_stiffness_Npm * x[config.n_body:config.n_body + config.n_corners]


def trim_outputs(config: VehicleConfig, trim_load_N: NDArray[np.float64]) -> dict[str, float]:
    """The plant's outputs at trim measured from the rig's zero (the car under gravity alone,
    posts at zero, no loader force): the linear car's static response to the loaders' trim
    loads ``trim_load_N`` (one per loader). Deviations from trim plus these are deviations
    from the zero: the 7-post measured-data contract's."""
    lti = plant_lti(config, added_mass=False)
    inputs = list(lti.input_labels)
    u = np.zeros(len(inputs))
    for j, name in enumerate(config.loader_names):
        u[inputs.index(f"loader_force_change_N[{name}]")] = trim_load_N[j]
    x = lti.equilibrium(u)
    return dict(zip(lti.output_labels, lti.C @ x + lti.D @ u))


def trim_displacement(config: VehicleConfig) -> NDArray[np.float64]:
    """The plant's trim state measured from the zero: the linear car's static displacement
    under the trim downforce at the axle lines (velocities zero), x = [q, q']."""
    gravity_only = config.with_(trim_downforce_N=np.zeros_like(config.trim_downforce_N))
    q = np.linalg.solve(stiffness_matrix(config), static_load_vector(config) - static_load_vector(gravity_only))
    return np.concatenate([q, np.zeros_like(q)])


def aero_car_trim_input_N(config: VehicleConfig, aero: AeroMode = "transient") -> NDArray[np.float64]:
    """The constant ``loader_force_change_N`` inputs (one per loader) that hold the car with its
    aero closed inside (``car_lti``) at its trim, measured from the zero.

    ``car_lti``'s aero is about trim: the map's force is k_map (ride height change) on the
    whole displacement. Measured from the zero (gravity alone), the steady aero at the car's
    speed is the trim downforce at the trim sag and k_map about it: F = F_trim + k_map (h -
    h_trim). These inputs are that F_trim - k_map h_trim (and whatever else the closed-in aero
    makes of the static sag, e.g. a wing's circulatory force from a static pitch), solved
    from the equilibrium: the car under them sits at ``trim_displacement``, as the rig's plant
    sits at its trim under the loaders' trim loads."""
    lti = car_lti(config, aero, loader_lag=True)
    inputs = list(lti.input_labels)
    cols = [inputs.index(f"loader_force_change_N[{name}]") for name in config.loader_names]
    # Equilibrium body displacement per unit loader input: q_b = S L (0 = A x + B_L L).
    s = np.linalg.solve(np.asarray(lti.A), -np.asarray(lti.B)[:, cols])[:config.n_body]
    return np.linalg.solve(s, trim_displacement(config)[:config.n_body])


def static_state(config: VehicleConfig) -> StaticState:
    """The trim equilibrium (the plant's zero state)."""
    down = config.trim_downforce_N
    return StaticState(static_tire_load_N(config), down.copy(), _front_share(down), config.trim_ride_height_m.copy(),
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
    tire = static_tire_load_N(config) + config.tire_stiffness_Npm * (0.0 - x[nb:nb + config.n_corners])
    rh = config.trim_ride_height_m + config.axle_rows @ x[:nb]
    return StaticState(tire, down, _front_share(down), rh, x[:nb])


def _front_share(axle_downforce_N: NDArray[np.float64]) -> float:
    """Aero balance (front share of the downforce); NaN, without a warning, when there is no
    downforce to share (at rest, or a car without aero): no balance exists then."""
    total = float(np.sum(axle_downforce_N))
    return float(axle_downforce_N[0] / total) if total != 0.0 and axle_downforce_N.size > 1 else float("nan")
