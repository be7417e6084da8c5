"""Continuous state spaces of the vehicle (python-control, named inputs/outputs/states).

* ``plant_lti(config)``: the plant's matrices (``physics.lti.Lti``), what the plant node steps
  without importing python-control; ``plant_ss`` is the same as a ``control.StateSpace``.

* ``plant_ss(config)``: the plant node's model. Mechanics plus the wings' apparent mass;
  every other aero force comes from outside on ``loader_force_change_N[...]``.
* ``car_ss(config, aero)`` (``car_lti``, its matrices): the car with its aerodynamics closed inside (no loader lag,
  no sample delay): ``aero="transient"`` (Theodorsen with the config's C(s)),
  ``"quasi_steady"`` (C = 1) or ``"none"`` (no aero at all: no apparent mass, no map).
  Extra input ``longitudinal_acc_mps2``/``lateral_acc_mps2`` (active CG, full car only).

States: q = [body (heave_m, pitch_rad, roll_rad | heave_m), unsprung_disp_m[corner]...],
then their rates, then the wake lags ``wake_lag_<i>[strip]``. Inputs: ``road_m[corner]``,
``loader_force_change_N[loader]`` (positive down, change from the trim load),
``road_vel_mps[corner]`` (tyre damping; zero effect without it).
Outputs (``CORNER_FIELDS`` per corner, field-major, then ``BODY_DOF``, ``BODY_VEL``,
``BODY_ACC``, ``ride_height_change_m[axle]``; ``car_ss`` adds the aero forces).
Accelerations and tyre load follow from the inputs directly (feedthrough), so a
sampled output y = C x + D u with inputs held is the left limit at a sample.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..lti import Lti
from .aero_terms import AeroTerms, aero_terms
from .config import VehicleConfig
from .geometry import BODY_ACC, BODY_DOF, BODY_VEL
if TYPE_CHECKING:
    import control

from .mechanics import (body_force_matrix, damping_matrix, loader_force_matrix, mass_matrix, road_force_matrix,
                        road_vel_force_matrix, stiffness_matrix, suspension_matrix, unsprung_matrix)

__all__ = ["CORNER_FIELDS", "AeroMode", "input_labels", "output_labels", "state_labels", "plant_lti", "plant_ss",
           "car_ss", "car_lti"]

CORNER_FIELDS = ("sprung_disp_m", "unsprung_disp_m", "sprung_vel_mps", "unsprung_vel_mps", "sprung_acc_mps2",
                 "unsprung_acc_mps2", "suspension_compression_m", "tire_compression_m", "tire_load_change_N")
AeroMode = Literal["transient", "quasi_steady", "none"]
INERTIAL_INPUTS = ("longitudinal_acc_mps2", "lateral_acc_mps2")


def _named(base: str, names: tuple[str, ...]) -> list[str]:
    return [f"{base}[{n}]" for n in names]


def input_labels(config: VehicleConfig) -> list[str]:
    return (_named("road_m", config.corner_names) + _named("loader_force_change_N", config.loader_names)
            + _named("road_vel_mps", config.corner_names))


def state_labels(config: VehicleConfig) -> list[str]:
    twist = config.n_twist
    q = list(BODY_DOF[:config.n_body]) + _named("unsprung_disp_m", config.corner_names) + ["chassis_twist_rad"] * twist
    v = (list(BODY_VEL[:config.n_body]) + _named("unsprung_vel_mps", config.corner_names)
         + ["chassis_twist_rate_radps"] * twist)
    return q + v


def output_labels(config: VehicleConfig) -> list[str]:
    out = [label for f in CORNER_FIELDS for label in _named(f, config.corner_names)]
    out += list(BODY_DOF[:config.n_body]) + list(BODY_VEL[:config.n_body]) + list(BODY_ACC[:config.n_body])
    return out + _named("ride_height_change_m", config.axle_names)


class _Rows:
    """Outputs as y = Oq q + Ov q' + Oa q'' + Ou u + Ow w (assembled, then q'' substituted)."""

    def __init__(self, n: int, n_u: int, n_w: int) -> None:
        self.n, self.n_u, self.n_w = n, n_u, n_w
        self.blocks: list[tuple[NDArray, ...]] = []

    def add(self, rows: int, q=None, v=None, a=None, u=None, w=None) -> None:
        z = lambda k: np.zeros((rows, k))  # noqa: E731
        self.blocks.append(tuple(z(k) if m is None else np.asarray(m, float)
                                 for m, k in ((q, self.n), (v, self.n), (a, self.n), (u, self.n_u), (w, self.n_w))))

    def stacked(self) -> tuple[NDArray, ...]:
        return tuple(np.vstack([b[i] for b in self.blocks]) for i in range(5))


def _standard_rows(config: VehicleConfig, n_u: int, n_w: int, tire_force_col: int | None = None) -> _Rows:
    nb, nc, n = config.n_body, config.n_corners, config.n_dof
    body = np.eye(nb, n)
    g = config.corner_point_rows
    un, s = unsprung_matrix(config), suspension_matrix(config)
    kt, ct = np.diag(config.tire_stiffness_Npm), np.diag(config.tire_damping_Nspm)
    road, road_vel = np.zeros((nc, n_u)), np.zeros((nc, n_u))
    road[:, :nc] = np.eye(nc)
    road_vel[:, nc + nb:2 * nc + nb] = np.eye(nc)
    r = _Rows(n, n_u, n_w)
    r.add(nc, q=g)
    r.add(nc, q=un)
    r.add(nc, v=g)
    r.add(nc, v=un)
    r.add(nc, a=g)
    r.add(nc, a=un)
    r.add(nc, q=s)
    r.add(nc, q=-un, u=road)
    tire_u = kt @ road + ct @ road_vel
    if tire_force_col is not None:   # a contact-force correction is part of the tyre load
        tire_u[:, tire_force_col:tire_force_col + nc] += np.eye(nc)
    r.add(nc, q=-kt @ un, v=-ct @ un, u=tire_u)
    r.add(nb, q=body)
    r.add(nb, v=body)
    r.add(nb, a=body)
    r.add(config.axle_x_m.size, q=config.axle_rows @ body, u=-config.axle_road_matrix @ road)
    return r


def _assemble(m: NDArray, k: NDArray, c: NDArray, f: NDArray, rows: _Rows, e: NDArray, a_w: NDArray,
              b_wx: NDArray, b_wu: NDArray) -> tuple[NDArray, ...]:
    """First-order A, B, C, D from M q'' + C q' + K q = F u + E w, w' = A_w w + B_wx [q; q'] + B_wu u."""
    n, n_w = m.shape[0], a_w.shape[0]
    minv = np.linalg.inv(m)
    acc_x = np.hstack([-minv @ k, -minv @ c, minv @ e])
    acc_u = minv @ f
    a = np.vstack([np.hstack([np.zeros((n, n)), np.eye(n), np.zeros((n, n_w))]), acc_x,
                   np.hstack([b_wx, a_w])])
    b = np.vstack([np.zeros((n, f.shape[1])), acc_u, b_wu])
    oq, ov, oa, ou, ow = rows.stacked()
    cmat = np.hstack([oq, ov, ow]) + oa @ acc_x
    dmat = ou + oa @ acc_u
    return a, b, cmat, dmat


def _mechanical(config: VehicleConfig, added_mass: bool) -> tuple[NDArray, ...]:
    f = np.hstack([road_force_matrix(config), loader_force_matrix(config), road_vel_force_matrix(config)])
    return mass_matrix(config, added_mass=added_mass), stiffness_matrix(config), damping_matrix(config), f


def plant_ss(config: VehicleConfig, *, added_mass: bool = True, corner_forces: bool = False
             ) -> "control.StateSpace":
    """``plant_lti`` as a python-control state space."""
    return plant_lti(config, added_mass=added_mass, corner_forces=corner_forces).to_control()


def plant_lti(config: VehicleConfig, *, added_mass: bool = True, corner_forces: bool = False) -> Lti:
    """The plant node's car: mechanics (+ the wings' apparent mass); aero forces come in from the loaders.

    ``corner_forces`` adds inputs ``suspension_force_N[corner]`` (pushing body and wheel
    apart, like the spring) and ``tire_force_N[corner]`` (up on the wheel, part of the tyre
    load): the nonlinear simulator's held forces.
    """
    m, k, c, f = _mechanical(config, added_mass)
    inputs = input_labels(config)
    tire_col = None
    if corner_forces:
        s, u = suspension_matrix(config), unsprung_matrix(config)
        tire_col = f.shape[1] + config.n_corners
        f = np.hstack([f, -s.T, u.T])
        inputs += _named("suspension_force_N", config.corner_names) + _named("tire_force_N", config.corner_names)
    n_u = f.shape[1]
    rows = _standard_rows(config, n_u, 0, tire_col)
    mats = _assemble(m, k, c, f, rows, np.zeros((config.n_dof, 0)), np.zeros((0, 0)),
                     np.zeros((0, 2 * config.n_dof)), np.zeros((0, n_u)))
    return Lti(*mats, inputs, output_labels(config), state_labels(config))


def car_ss(config: VehicleConfig, aero: AeroMode = "transient", *, map_stiffness: bool = True
           ) -> "control.StateSpace":
    """The car with its aerodynamics closed inside (what a car on a road would do; no loop delay)."""
    return car_lti(config, aero, map_stiffness=map_stiffness).to_control()


def car_lti(config: VehicleConfig, aero: AeroMode = "transient", *, map_stiffness: bool = True,
            corner_forces: bool = False, loader_lag: bool = False) -> Lti:
    """``car_ss``'s matrices (``physics.lti.Lti``); ``corner_forces`` adds the held-force inputs
    ``suspension_force_N[corner]``, ``tire_force_N[corner]`` after the others, as ``plant_lti``.

    ``loader_lag``: the aero reaches the car through the rig's loaders (a car in still air on
    the 7-post rig): every aero force but the wings' apparent mass (the plant carries it as
    mass) passes the loaders' force loop, a first-order lag of ``loader_bandwidth_hz`` (0: an
    ideal actuator, no lag), states ``loader_lag_N[dof]`` after the wake lags. One lag per
    body DOF is the loaders' own for a rigid chassis: the same lag on every loader and a split
    that maps three loaders onto three body DOF one to one commute. The force limit is not
    in it (a linear model: a loader at its limit is the rig's fault to report, not the car's)."""
    if aero not in ("transient", "quasi_steady", "none"):
        raise ParameterError(f"aero = {aero!r}: must be 'transient', 'quasi_steady' or 'none'")
    cfg = config if aero != "quasi_steady" else config.with_(theodorsen_model="quasi_steady")
    if aero == "none":
        cfg = cfg.with_(strips=(), aero_map=None)
    m, k, c, f = _mechanical(cfg, added_mass=True)
    t = aero_terms(cfg, map_stiffness=map_stiffness and aero != "none")
    n, nb, n_s, n_lag = cfg.n_dof, cfg.n_body, t.n_strips, t.lags.a.size
    n_w = n_s * n_lag
    inertial = cfg.n_body == 3
    n_mech = f.shape[1]
    # Inputs: the mechanical ones, ax and ay (the active-CG load: an aero force), the held forces.
    n_acc = len(INERTIAL_INPUTS) if inertial else 0
    f = np.hstack([f, np.zeros((n, n_acc))])
    tire_col = None
    if corner_forces:
        tire_col = f.shape[1] + cfg.n_corners
        f = np.hstack([f, -suspension_matrix(cfg).T, unsprung_matrix(cfg).T])
    n_u = f.shape[1]
    # The aero's generalised force: F_a = K_a q + C_a q' + F_a,u u + E w (w the wake lags).
    fa = np.zeros((n, n_u))
    if inertial:
        fa[:, n_mech:n_mech + n_acc] = body_force_matrix_rows(cfg, t.inertial)
    # Downwash Q = Wq q + Wv q' (body part only), circulatory force D_c = G (d0 Q + sum w_i lag_i).
    wq = np.hstack([t.downwash_disp, np.zeros((n_s, n - nb))])
    wv = np.hstack([t.downwash_vel, np.zeros((n_s, n - nb))])
    circ_force = body_force_matrix(cfg, t.circ_rows) * t.circ_gain_Nspm     # (n, n_s) per unit C Q
    ka = circ_force @ (t.lags.feedthrough * wq)
    ca = circ_force @ (t.lags.feedthrough * wv)
    # m_a U theta' at the 3/4 chord.
    if nb == 3:
        ca = ca + body_force_matrix(cfg, t.vel_rows) @ np.outer(t.vel_gain_Nsprad, np.eye(n)[1])
    # Steady map about trim: dF = k_map (axle_rows q_b - road under the axle).
    map_force = body_force_matrix(cfg, cfg.axle_rows)                       # (n, n_axles)
    axle_q = np.hstack([cfg.axle_rows, np.zeros((cfg.axle_x_m.size, n - nb))])
    ka = ka + map_force @ t.map_stiffness_Npm @ axle_q
    road_cols = np.zeros((cfg.axle_x_m.size, n_u))
    road_cols[:, :cfg.n_corners] = cfg.axle_road_matrix
    fa = fa - map_force @ t.map_stiffness_Npm @ road_cols
    # Wake lags: lag_ij' = p_ij (Q_i - lag_ij), force weight w_j p_ij... (C = d0 + sum w a/(k_r s + a)).
    poles = t.lag_poles_radps().reshape(-1)
    strip_of = np.repeat(np.arange(n_s), n_lag)
    a_w = np.diag(-poles)
    b_wx = poles[:, None] * np.hstack([wq, wv])[strip_of]
    e = circ_force[:, strip_of] * np.tile(t.lags.weights, n_s)
    lag_hz = cfg.loader_bandwidth_hz if loader_lag else 0.0
    if lag_hz > 0:      # g' = w_bw (P^T F_a - g), the car driven by P g
        a_w, b_wx, b_wu, e, dofs = _loader_lagged(2 * np.pi * lag_hz, ka, ca, fa, e, a_w, b_wx, nb)
        rows = _standard_rows(cfg, n_u, a_w.shape[0], tire_col)
        _aero_rows(cfg, t, rows, wq, wv, strip_of, axle_q, road_cols)
        mats = _assemble(m, k, c, f, rows, e, a_w, b_wx, b_wu)
    else:
        rows = _standard_rows(cfg, n_u, n_w, tire_col)
        _aero_rows(cfg, t, rows, wq, wv, strip_of, axle_q, road_cols)
        mats = _assemble(m, k - ka, c - ca, f + fa, rows, e, a_w, b_wx, np.zeros((n_w, n_u)))
        dofs = []
    inputs = input_labels(cfg) + (list(INERTIAL_INPUTS) if inertial else [])
    if corner_forces:
        inputs += _named("suspension_force_N", cfg.corner_names) + _named("tire_force_N", cfg.corner_names)
    outputs = (output_labels(cfg) + _named("circulatory_downforce_N", tuple(s.name for s in cfg.strips))
               + _named("map_downforce_change_N", cfg.axle_names))
    states = state_labels(cfg) + [f"wake_lag_{j + 1}[{cfg.strips[i].name}]" for i, j in
                                  zip(strip_of, np.tile(np.arange(n_lag), n_s))]
    states += [f"loader_lag_N[{state_labels(cfg)[i]}]" for i in dofs]
    return Lti(*mats, inputs, outputs, states)


def _loader_lagged(w_bw: float, ka: NDArray, ca: NDArray, fa: NDArray, e: NDArray, a_w: NDArray, b_wx: NDArray,
                   n_body: int) -> tuple[NDArray, ...]:
    """The extra states of ``car_lti(loader_lag=True)``: w = [wake lags, g], g the lagged aero
    force on each DOF it acts on (the body's; a twisting chassis' twist too), the car driven by g."""
    n, n_wake = ka.shape[0], a_w.shape[0]
    dofs = [i for i in range(n) if i < n_body or np.any(np.hstack([ka[i], ca[i], fa[i], e[i]]))]
    p = np.eye(n)[:, dofs]
    m = len(dofs)
    a = np.block([[a_w, np.zeros((n_wake, m))], [w_bw * p.T @ e, -w_bw * np.eye(m)]])
    bx = np.vstack([b_wx, w_bw * p.T @ np.hstack([ka, ca])])
    bu = np.vstack([np.zeros((n_wake, fa.shape[1])), w_bw * p.T @ fa])
    drive = np.hstack([np.zeros((n, n_wake)), p])
    return a, bx, bu, drive, dofs


def body_force_matrix_rows(config: VehicleConfig, body_load: NDArray) -> NDArray:
    """(n_dof, k): a generalised body load (n_body, k) padded with zeros for the wheels."""
    out = np.zeros((config.n_dof, body_load.shape[1]))
    out[:config.n_body] = body_load
    return out


def _aero_rows(cfg: VehicleConfig, t: AeroTerms, rows: _Rows, wq: NDArray, wv: NDArray,
               strip_of: NDArray, axle_q: NDArray, road_cols: NDArray) -> None:
    """Outputs: circulatory downforce per strip, map downforce change per axle."""
    n_s = t.n_strips
    ow = np.zeros((n_s, rows.n_w))
    for j, i in enumerate(strip_of):
        ow[i, j] = t.circ_gain_Nspm[i] * t.lags.weights[j % t.lags.a.size]
    gain = (t.circ_gain_Nspm * t.lags.feedthrough)[:, None]
    rows.add(n_s, q=gain * wq, v=gain * wv, w=ow)
    rows.add(cfg.axle_x_m.size, q=t.map_stiffness_Npm @ axle_q, u=-t.map_stiffness_Npm @ road_cols)
