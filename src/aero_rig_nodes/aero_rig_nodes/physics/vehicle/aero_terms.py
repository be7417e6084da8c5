"""The car's aerodynamics as linear terms on the body coordinates: one source for the
continuous model (``statespace.car_ss``) and the streaming loaders (``loader``).

Per wing strip s (``wings``): downwash Q_s = g_34 . q_b' + inc U theta (3/4-chord heave
velocity plus incidence), circulatory downforce D_c = kappa c_a C(s) Q_s at the quarter
chord, D_v = inc m_a U theta' at the 3/4 chord; the apparent mass is in the plant's mass
matrix. Steady map about trim: dF_axle = k_map (g_axle . q_b - road under the axle).
Active CG: a longitudinal/lateral acceleration trace ax, ay (m/s^2, ISO: +x forward,
+y left) loads the sprung mass at its CG height h as the track did:
Q_theta = -m_s h ax (braking pitches nose down), Q_phi = m_s h ay (a left turn rolls
left side up). Only the sprung mass's load is applied (the unsprung masses' transfer
goes straight to the tyres, not through the chassis), about the ground (no roll-centre
or anti-geometry load path).

C(s) realisations (``aero`` module, Jones): C = d0 + sum_i w_i a_i / (k_r s + a_i), with
k_r = b / U; each lag state low-passes its strip's downwash at a_i U / b rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..aero import JONES_FEEDTHROUGH, JONES_WEIGHTS, time_domain_coefficients
from .config import VehicleConfig
from .geometry import body_rows

__all__ = ["WakeLags", "wake_lags", "AeroTerms", "aero_terms"]

@dataclass(frozen=True)
class WakeLags:
    """C(s) = feedthrough + sum_i weights_i * a_i / (k_r s + a_i) (no lags: quasi-steady, C = 1)."""

    feedthrough: float
    weights: NDArray[np.float64]
    a: NDArray[np.float64]


def wake_lags(model: str) -> WakeLags:
    coeffs = time_domain_coefficients(model)
    if coeffs is None:
        return WakeLags(1.0, np.zeros(0), np.zeros(0))
    return WakeLags(JONES_FEEDTHROUGH, np.array(JONES_WEIGHTS), np.array(coeffs, float))


@dataclass(frozen=True)
class AeroTerms:
    """Linear aero of the car at one air speed and density (arrays over strips / axles)."""

    speed_mps: float
    density_kgpm3: float
    downwash_disp: NDArray[np.float64]     # (n_strips, n_body): Q from q_b  (U theta for incidence)
    downwash_vel: NDArray[np.float64]      # (n_strips, n_body): Q from q_b' (3/4-chord heave rate)
    circ_gain_Nspm: NDArray[np.float64]    # (n_strips,): kappa c_a
    circ_rows: NDArray[np.float64]         # (n_strips, n_body): where D_c acts (quarter chord)
    vel_gain_Nsprad: NDArray[np.float64]   # (n_strips,): inc m_a U, on the pitch rate
    vel_rows: NDArray[np.float64]          # (n_strips, n_body): where D_v acts (3/4 chord)
    mid_rows: NDArray[np.float64]          # (n_strips, n_body): apparent-mass force point (mid-chord)
    added_mass_kg: NDArray[np.float64]     # (n_strips,)
    pure_moment_kgm2: NDArray[np.float64]  # (n_strips,): inc m_a b^2 / 8 (pitch-acceleration moment)
    semichord_m: NDArray[np.float64]       # (n_strips,)
    map_stiffness_Npm: NDArray[np.float64]  # (n_axles, n_axles): dF_axle / d rh
    inertial: NDArray[np.float64]          # (n_body, 2): generalised load per [ax, ay]
    lags: WakeLags

    @property
    def n_strips(self) -> int:
        return self.circ_gain_Nspm.size

    def lag_poles_radps(self) -> NDArray[np.float64]:
        """(n_strips, n_lags): a_i U / b of each strip's wake lags."""
        return np.outer(np.asarray(self.speed_mps / self.semichord_m, float).reshape(-1), self.lags.a)  # (0, n) wingless


def aero_terms(config: VehicleConfig, speed_mps: float | None = None,
               density_kgpm3: float | None = None, *, map_stiffness: bool = True) -> AeroTerms:
    """Linear aero terms at ``speed_mps`` / ``density_kgpm3`` (default: the config's trim)."""
    u = config.air_speed_mps if speed_mps is None else float(speed_mps)
    rho = config.air_density_kgpm3 if density_kgpm3 is None else float(density_kgpm3)
    nb, strips = config.n_body, config.strips
    inc = np.array([float(s.incidence_from_pitch) for s in strips])
    y = np.array([s.y_m for s in strips])

    def rows(attr: str) -> NDArray[np.float64]:
        return body_rows([getattr(s, attr) for s in strips], y, nb) if strips else np.zeros((0, nb))

    pitch = np.zeros((len(strips), nb))
    if nb == 3:
        pitch[:, 1] = 1.0
    m_a = np.array([s.added_mass_kg(rho) for s in strips])
    b = np.array([s.semichord_m for s in strips])
    n_axles = config.axle_x_m.size
    stiff = np.zeros((n_axles, n_axles))
    if map_stiffness and config.aero_map is not None:
        stiff = config.aero_map.linearise(*config.trim_ride_height_m, u, rho).stiffness_Npm
    inertial = np.zeros((nb, 2))
    if nb == 3:
        h_m = config.sprung_mass_kg * config.cg_height_m
        inertial[1, 0], inertial[2, 1] = -h_m, h_m
    return AeroTerms(
        speed_mps=u, density_kgpm3=rho, downwash_disp=(inc * u)[:, None] * pitch, downwash_vel=rows(
            "x_three_quarter_chord_m"), circ_gain_Nspm=np.array([s.circulatory_gain_Nspm(rho, u) for s in strips]),
        circ_rows=rows("x_quarter_chord_m"), vel_gain_Nsprad=inc * m_a * u, vel_rows=rows("x_three_quarter_chord_m"),
        mid_rows=rows("x_mid_chord_m"), added_mass_kg=m_a, pure_moment_kgm2=inc * m_a * b**2 / 8.0, semichord_m=b,
        map_stiffness_Npm=stiff, inertial=inertial, lags=wake_lags(config.theodorsen_model))
