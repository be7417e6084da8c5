"""Linear mechanics of the vehicle: mass, damping and stiffness matrices and input forces.

Coordinates q = [q_b (n_body: heave, pitch, roll or heave only), z_u (one unsprung heave
per corner), tau (the chassis twist, only when it twists: ``config.n_twist``)], all
deviations from the static equilibrium at trim, SI units. Per corner i at (x_i, y_i) with
point row g_i over q (``VehicleConfig.point_rows``: the body's rigid row, and the twist's):

    suspension compression  s_i = z_u,i - g_i . q        (positive in bump)
    tyre compression        t_i = r_i - z_u,i            (r: post under the tyre)

    M q'' + C q' + K q = B_road r + B_road_vel r' + B_loader F_loader

with K = S^T diag(k_wheel) S + U^T diag(k_tyre) U + sum_bars k_bar (s_L - s_R)^2 terms
(+ 1 / compliance on the twist),
C the same with the linearised damper (mean low-speed slope, ``corner_forces``) and tyre
damping, M = blockdiag(M_body (+ apparent mass of the wings), diag(m_u)). Loader forces
are positive DOWN at the loader points (generalised force -G_L^T F). Gravity does not
appear: it is balanced by the static preload (linear springs and tyres).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .config import VehicleConfig

__all__ = ["suspension_matrix", "unsprung_matrix", "mass_matrix", "stiffness_matrix", "damping_matrix",
           "road_force_matrix", "road_vel_force_matrix", "loader_force_matrix", "body_force_matrix",
           "apparent_mass_matrix"]


def suspension_matrix(config: VehicleConfig) -> NDArray[np.float64]:
    """S (n_corners, n_dof): suspension compression per coordinate."""
    return unsprung_matrix(config) - config.corner_point_rows


def unsprung_matrix(config: VehicleConfig) -> NDArray[np.float64]:
    """U (n_corners, n_dof): unsprung heave per coordinate."""
    nb, nc = config.n_body, config.n_corners
    out = np.zeros((nc, config.n_dof))
    out[:, nb:nb + nc] = np.eye(nc)
    return out


def apparent_mass_matrix(config: VehicleConfig, density_kgpm3: float | None = None) -> NDArray[np.float64]:
    """Wings' apparent (added) mass on the body coordinates (n_body, n_body), symmetric."""
    rho = config.air_density_kgpm3 if density_kgpm3 is None else density_kgpm3
    out = np.zeros((config.n_body, config.n_body))
    for strip in config.strips:
        out += strip.added_mass_matrix(rho, config.n_body)
    return out


def mass_matrix(config: VehicleConfig, *, added_mass: bool = True) -> NDArray[np.float64]:
    """M (n_dof, n_dof): body (plus the wings' apparent mass) and unsprung masses."""
    nb, nc = config.n_body, config.n_corners
    m = np.zeros((config.n_dof, config.n_dof))
    m[:nb, :nb] = config.body_mass_matrix + (apparent_mass_matrix(config) if added_mass else 0.0)
    m[nb:nb + nc, nb:nb + nc] = np.diag(config.unsprung_mass_kg)
    if config.n_twist:
        m[-1, -1] = config.twist_inertia_kgm2
    return m


def _bar_matrix(config: VehicleConfig) -> NDArray[np.float64]:
    s = suspension_matrix(config)
    out = np.zeros((config.n_dof, config.n_dof))
    for left, right, rate in config.anti_roll_bars:
        d = s[left] - s[right]
        out += rate * np.outer(d, d)
    return out


def stiffness_matrix(config: VehicleConfig) -> NDArray[np.float64]:
    """K (n_dof, n_dof): wheel rates, anti-roll bars, tyres."""
    s, u = suspension_matrix(config), unsprung_matrix(config)
    k = s.T @ np.diag(config.wheel_rate_Npm) @ s + u.T @ np.diag(config.tire_stiffness_Npm) @ u + _bar_matrix(config)
    if config.n_twist:
        k[-1, -1] += 1.0 / config.chassis_twist_compliance_radpNm
    return k


def damping_matrix(config: VehicleConfig) -> NDArray[np.float64]:
    """C (n_dof, n_dof): linearised dampers at the wheel and tyre damping."""
    s, u = suspension_matrix(config), unsprung_matrix(config)
    return (s.T @ np.diag(config.dampers.linear_Nspm) @ s
            + u.T @ np.diag(config.tire_damping_Nspm) @ u)


def road_force_matrix(config: VehicleConfig) -> NDArray[np.float64]:
    """(n_dof, n_corners): generalised force per metre of post displacement (k_tyre on the wheel)."""
    return unsprung_matrix(config).T @ np.diag(config.tire_stiffness_Npm)


def road_vel_force_matrix(config: VehicleConfig) -> NDArray[np.float64]:
    """(n_dof, n_corners): generalised force per m/s of post velocity (tyre damping)."""
    return unsprung_matrix(config).T @ np.diag(config.tire_damping_Nspm)


def body_force_matrix(config: VehicleConfig, rows: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n_dof, n_points): generalised force per newton of downforce at points with body ``rows``
    (on the rigid body coordinates: the wings' forces, ``VehicleConfig``'s assumption)."""
    out = np.zeros((config.n_dof, rows.shape[0]))
    out[:config.n_body] = -rows.T
    return out


def loader_force_matrix(config: VehicleConfig) -> NDArray[np.float64]:
    """(n_dof, n_loaders): generalised force per newton of loader force (down) at each loader
    (a front loader twists a chassis that twists)."""
    return -config.point_rows(config.loader_x_m, config.loader_y_m).T
