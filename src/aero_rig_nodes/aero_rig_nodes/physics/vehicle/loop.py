"""The plant <-> loaders loop exactly as the node graph runs it, in closed form and tick by tick.

Timing (lockstep): the plant publishes CarState k (the car at t_k); each loader answers
with its AeroLoad k computed from CarState k (and the speed, ax, ay of tick k); plant
tick k+1 holds PostState k (road r_k) and the loaders' ``applied_change_N`` of tick k
over [t_k, t_k+1) and publishes CarState k+1. CarState k's ride heights use the road held
over the tick that ended at t_k (r_(k-1); zero before the first). ``delay_samples = d``:
the plant applies the loads d ticks later (a plant that does not wait).

``car_loop_ss`` writes the loop as one discrete state space, state
[plant x_k, wake lags z_k, loader force changes of tick k-1, r_(k-1), delay line];
``simulate_car_loop`` runs it (modal); ``run_car_loop`` steps ``DiscreteCar`` and the
``LoaderModel`` objects as the nodes will. They agree to rounding when the loop is linear
(no force-limit saturation, a map that is linear over the motion: the spline of a planar
table is exactly planar), which is what node tests compare against. Row k of the
output is the plant's k-th step (the car at t_k+1) and the loaders' tick k.
"""

from __future__ import annotations

from collections import deque
from typing import Sequence

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..discretise import Method
from ..errors import ParameterError
from .config import VehicleConfig
from .discrete import DiscreteCar, run_discrete
from .loader import CarAeroLoads, LoaderModel, actuator_pole
from .statespace import output_labels

__all__ = ["car_loop_ss", "simulate_car_loop", "run_car_loop", "loop_labels"]


def loop_labels(config: VehicleConfig) -> list[str]:
    """Columns of both loop forms: the plant outputs, then each loader's demand and applied change."""
    return (output_labels(config) + [f"demand_N[{n}]" for n in config.loader_names]
            + [f"applied_change_N[{n}]" for n in config.loader_names])


def _demand_rows(config: VehicleConfig, loads: CarAeroLoads, nx: int) -> tuple[NDArray, ...]:
    """Loader demand - trim = Lx x_k + Lw z_k + Lr r_(k-1) + La [ax, ay] (the linearised loads)."""
    nb, t, bank = config.n_body, loads._terms, loads.bank
    n_l = loads.trim_N.size
    lx = np.zeros((n_l, nx))
    pos, vel = slice(0, nb), slice(config.n_dof, config.n_dof + nb)
    # Circulatory: shares_qc (dd * downwash); downwash = pitch_u q_b + downwash_vel q_b'.
    lx[:, pos] += loads.share_qc @ (bank.dd[:, None] * bank.pitch_u)
    lx[:, vel] += loads.share_qc @ (bank.dd[:, None] * t.downwash_vel)
    lw = np.hstack([loads.share_qc[:, [i]] * bank.cd[i] for i in range(t.n_strips)]) if t.n_strips else \
        np.zeros((n_l, 0))
    la = np.zeros((n_l, 2))
    if nb == 3:
        lx[:, config.n_dof + 1] += loads.share_34 @ bank.vel_gain
        la = loads.share_inertial
    lr = np.zeros((n_l, config.n_corners))
    if config.aero_map is not None:
        k_map = config.aero_map.linearise(*config.trim_ride_height_m, loads._speed,
                                          config.air_density_kgpm3).stiffness_Npm
        lx[:, pos] += loads.share_axle @ k_map @ config.axle_rows
        lr = -loads.share_axle @ k_map @ config.axle_road_matrix
    return lx, lw, lr, la


def car_loop_ss(config: VehicleConfig, dt_s: float, method: Method = "tustin", prewarp_hz: float | None = None,
                delay_samples: int = 0) -> control.StateSpace:
    """Closed plant + loaders loop; inputs road [m], road velocity [m/s], ax, ay [m/s^2]; outputs ``loop_labels``."""
    if delay_samples < 0 or int(delay_samples) != delay_samples:
        raise ParameterError(f"delay_samples = {delay_samples!r}: must be an integer >= 0")
    plant = DiscreteCar(config, dt_s)
    loads = CarAeroLoads(config, dt_s, method, prewarp_hz)
    ad, bd, cy, dy = plant.matrices
    nc, n_l, nd = config.n_corners, loads.trim_N.size, int(delay_samples)
    nx, n_s, n_lag = ad.shape[0], loads._terms.n_strips, loads._n_lag
    nw = n_s * n_lag
    lx, lw, lr, la = _demand_rows(config, loads, nx)
    alpha = actuator_pole(config.loader_bandwidth_hz, dt_s)
    # State s = [x, z, f_prev (n_l), r_prev (nc), delay line (nd * n_l)]; exogenous e = [r, rv, ax, ay].
    ix, iz, i_f, ir = 0, nx, nx + nw, nx + nw + n_l
    idl, n = ir + nc, ir + nc + nd * n_l
    ne = 2 * nc + 2
    fk = np.zeros((n_l, n))          # loader force change of tick k: f_k = alpha f_(k-1) + (1-alpha) demand
    fk[:, ix:ix + nx], fk[:, iz:iz + nw], fk[:, ir:ir + nc] = (1 - alpha) * lx, (1 - alpha) * lw, (1 - alpha) * lr
    fk[:, i_f:i_f + n_l] = alpha * np.eye(n_l)
    fk_e = np.zeros((n_l, ne))
    fk_e[:, 2 * nc:] = (1 - alpha) * la
    applied, applied_e = (fk, fk_e) if nd == 0 else (np.eye(n)[idl + (nd - 1) * n_l:idl + nd * n_l],
                                                     np.zeros((n_l, ne)))
    b_r, b_f, b_v = bd[:, :nc], bd[:, nc:nc + n_l], bd[:, nc + n_l:]
    a, b = np.zeros((n, n)), np.zeros((n, ne))
    a[ix:ix + nx, ix:ix + nx] = ad
    a[ix:ix + nx] += b_f @ applied
    b[ix:ix + nx] = b_f @ applied_e
    b[ix:ix + nx, :nc] += b_r
    b[ix:ix + nx, nc:2 * nc] += b_v
    if nw:
        wq = np.zeros((n_s, nx))
        nb = config.n_body
        bank = loads.bank
        wq[:, :nb], wq[:, config.n_dof:config.n_dof + nb] = bank.pitch_u, loads._terms.downwash_vel
        rows = np.repeat(np.arange(n_s), n_lag)
        a[iz:iz + nw, iz:iz + nw] = np.diag(bank.ad.reshape(-1))
        a[iz:iz + nw, ix:ix + nx] = bank.bd.reshape(-1, 1) * wq[rows]
    a[i_f:i_f + n_l], b[i_f:i_f + n_l] = fk, fk_e
    b[ir:ir + nc, :nc] = np.eye(nc)
    for i in range(nd):
        src = (fk, fk_e) if i == 0 else (np.eye(n)[idl + (i - 1) * n_l:idl + i * n_l], np.zeros((n_l, ne)))
        a[idl + i * n_l:idl + (i + 1) * n_l], b[idl + i * n_l:idl + (i + 1) * n_l] = src
    c_plant = np.hstack([cy, np.zeros((cy.shape[0], n - nx))]) + dy[:, nc:nc + n_l] @ applied
    d_plant = dy[:, nc:nc + n_l] @ applied_e
    d_plant[:, :nc] += dy[:, :nc]
    d_plant[:, nc:2 * nc] += dy[:, nc + n_l:]
    demand = np.zeros((n_l, n))
    demand[:, ix:ix + nx], demand[:, iz:iz + nw], demand[:, ir:ir + nc] = lx, lw, lr
    d_demand = np.zeros((n_l, ne))
    d_demand[:, 2 * nc:] = la
    c = np.vstack([c_plant, demand, applied])
    d = np.vstack([d_plant, d_demand, applied_e])
    inputs = ([f"road_m[{c_}]" for c_ in config.corner_names] + [f"road_vel_mps[{c_}]" for c_ in config.corner_names]
              + ["longitudinal_acc_mps2", "lateral_acc_mps2"])
    # Loader demand is reported absolute (trim added in simulate_car_loop); here: change from trim.
    return control.ss(a, b, c, d, dt_s, inputs=inputs, outputs=loop_labels(config))


def _exogenous(config: VehicleConfig, road_m: ArrayLike, road_vel_mps: ArrayLike | None,
               accel_mps2: ArrayLike | None) -> NDArray[np.float64]:
    road = np.asarray(road_m, float).reshape(-1, config.n_corners)
    n = road.shape[0]
    rv = np.zeros_like(road) if road_vel_mps is None else np.broadcast_to(np.asarray(road_vel_mps, float), road.shape)
    acc = np.zeros((n, 2)) if accel_mps2 is None else np.broadcast_to(np.asarray(accel_mps2, float), (n, 2))
    return np.hstack([road, rv, acc])


def simulate_car_loop(config: VehicleConfig, road_m: ArrayLike, dt_s: float, method: Method = "tustin",
                      prewarp_hz: float | None = None, *, road_vel_mps: ArrayLike | None = None,
                      accel_mps2: ArrayLike | None = None, delay_samples: int = 0) -> NDArray[np.float64]:
    """Vectorised loop from rest: (N, len(loop_labels)); road (N, n_corners), accel (N, 2) = [ax, ay]."""
    sysd = car_loop_ss(config, dt_s, method, prewarp_hz, delay_samples)
    e = _exogenous(config, road_m, road_vel_mps, accel_mps2)
    y = np.array(run_discrete(np.asarray(sysd.A), np.asarray(sysd.B), np.asarray(sysd.C), np.asarray(sysd.D), e))
    n_l = len(config.loader_names)
    trim = CarAeroLoads(config, dt_s, method, prewarp_hz).trim_N
    y[:, -2 * n_l:-n_l] += trim
    return y


def run_car_loop(plant: DiscreteCar, loaders: Sequence[LoaderModel], road_m: ArrayLike, *,
                 road_vel_mps: ArrayLike | None = None, accel_mps2: ArrayLike | None = None,
                 speed_mps: ArrayLike | None = None, delay_samples: int = 0) -> NDArray[np.float64]:
    """Reference tick loop with the streaming objects, exactly as the node graph runs them."""
    cfg = plant.config
    e = _exogenous(cfg, road_m, road_vel_mps, accel_mps2)
    nc, n = cfg.n_corners, e.shape[0]
    speed = (np.full(n, cfg.air_speed_mps) if speed_mps is None
             else np.broadcast_to(np.asarray(speed_mps, float), (n,)))
    n_l = len(loaders)
    out = np.empty((n, len(loop_labels(cfg))))
    pending: deque[NDArray[np.float64]] = deque([np.zeros(n_l)] * int(delay_samples))
    force = np.zeros(n_l)
    for k in range(n):
        state = plant.current
        for j, ld in enumerate(loaders):
            load = ld.step_state(state, float(speed[k]), e[k, 2 * nc], e[k, 2 * nc + 1])
            force[j] = load.applied_change_N
            out[k, -2 * n_l + j] = load.demand_N
        applied = force
        if delay_samples:
            pending.append(force.copy())
            applied = pending.popleft()
        plant.step(e[k, :nc], applied, e[k, nc:2 * nc])
        out[k, :-2 * n_l] = plant.output_vector
        out[k, -n_l:] = applied
    return out
