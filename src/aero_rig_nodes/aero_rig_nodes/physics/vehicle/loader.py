"""The aero loaders' per-tick model: what each aero_load node runs once per tick.

From the chassis kinematics of tick k (``CarState`` k: body displacement and rates from
the plant's state at t_k, ride heights with the road held over the tick that ended
there) and the speed and ax, ay of tick k, each loader computes its share of:

* ``steady_N``: the aero map at the present ride heights and speed (clipped to the map;
  without a map, the trim downforce scaled by (V / V_trim)^2);
* ``circulatory_N``: the wings' Theodorsen circulatory force (discrete C(z), every strip);
* ``unsteady_velocity_N``: the apparent-mass force m_a U theta' (incidence wings only);
* ``added_mass_N``: the apparent-mass force from the accelerations, for the record only
  (the plant carries it as mass);
* ``inertial_N``: the active-CG load of ax, ay (``aero_terms``);
* ``demand_N`` (their sum, absolute), ``delivered_N`` (after the force limit and the
  force loop), ``force_error_N`` = demand - delivered, and ``applied_change_N`` =
  delivered - trim load: what the plant holds over [t_k, t_k+1) (its states are
  deviations from trim).

Split: every load is mapped onto the loaders by ``geometry.LoaderSplit`` (total force,
pitch and roll moment matched), so each loader needs every strip's force: every loader
node runs the same small filter bank (2 states per strip, 6 for the full car) and keeps
its own row. No message between loaders.

Discrete C(z): the same choice as ``discretise.DiscreteAeroFilter`` (Tustin, optionally
pre-warped, or ZOH), written per first-order wake lag in closed form so the filter can
be rescheduled with the air speed every tick (poles a_i U / b, gain proportional to U)
without a python-control call; at a fixed speed it equals ``sample_circulatory`` to
rounding (tested). On a speed change the discrete states carry over (exact for slow
speed changes, as the quarter-car node). Output convention y[k] = C z[k] + D v[k], then
z[k+1] = A z[k] + B v[k]. ``require_rate`` (optional ``accuracy``) checks each wing's
filter at the trim speed with ``discretise.require_rate``.

Force loop: first-order lag of bandwidth f_bw, exact for the demand held over the tick:
delivered_k = e^(-2 pi f_bw dt) delivered_(k-1) + (1 - e^(-2 pi f_bw dt)) sat(demand_k);
f_bw = 0 is an ideal actuator. The demand is saturated at +-force_limit_N first.

Loader gain: ``variation_gain`` g scales the demand's variation about the trim load,
demand = trim + g (model - trim): 1 is the model's aero, 0 the trim load alone (the static
downforce with no aero feedback), in between an aero-sensitivity test. The trim load is kept
whatever g, so a gain change does not step the car off its platform.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..discretise import Method, require_rate, wake_discretisation
from ..errors import ParameterError
from ..params import WingParams
from .aero_terms import aero_terms
from .config import VehicleConfig
from .geometry import LoaderSplit

__all__ = ["LoaderLoad", "CarAeroLoads", "LoaderModel", "actuator_pole"]


class LoaderLoad(NamedTuple):
    """One loader at one tick [N, positive down]."""

    loader: int
    steady_N: float
    circulatory_N: float
    unsteady_velocity_N: float
    added_mass_N: float
    inertial_N: float
    demand_N: float
    delivered_N: float
    force_error_N: float
    applied_change_N: float


def actuator_pole(bandwidth_hz: float, dt_s: float) -> float:
    """e^(-2 pi f_bw dt): the force loop's discrete pole (0 for an ideal loader)."""
    return float(np.exp(-2.0 * np.pi * bandwidth_hz * dt_s)) if bandwidth_hz > 0 else 0.0


class CarAeroLoads:
    """All loaders' load parts per tick (arrays over loaders), with the wake states."""

    def __init__(self, config: VehicleConfig, dt_s: float, method: Method = "tustin",
                 prewarp_hz: float | None = None, *, accuracy: tuple[float, float, float] | None = None) -> None:
        """``accuracy = (max_err_db, max_err_deg, f_max_hz)`` runs ``require_rate`` for every wing."""
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ParameterError(f"dt_s = {dt_s!r}: must be > 0")
        if prewarp_hz is not None and (method != "tustin" or not 0 < prewarp_hz < 0.5 / dt_s):
            raise ParameterError(f"prewarp_hz = {prewarp_hz!r}: only with 'tustin', inside (0, Nyquist)")
        self.config, self.dt_s, self.method, self.prewarp_hz = config, float(dt_s), method, prewarp_hz
        if accuracy is not None:
            self._check_rate(accuracy)
        t = aero_terms(config, map_stiffness=False)
        self._terms = t
        split = LoaderSplit(config.loader_x_m, config.loader_y_m, config.n_body)
        self.split = split
        y = np.array([s.y_m for s in config.strips])
        self.share_qc = split.shares([s.x_quarter_chord_m for s in config.strips], y)
        self.share_34 = split.shares([s.x_three_quarter_chord_m for s in config.strips], y)
        self.share_mid = split.shares([s.x_mid_chord_m for s in config.strips], y)
        self.share_axle = split.shares(config.axle_x_m, np.zeros_like(config.axle_x_m))
        self.share_inertial = split.of_body_load(t.inertial)          # (n_loaders, 2) per [ax, ay]
        self.share_pitch_moment = (split.matrix[:, 1] if config.n_body == 3   # per N m of pure pitch moment
                                   else np.zeros(split.matrix.shape[0]))
        self.trim_N = self.share_axle @ config.trim_downforce_N
        n_s, n_lag = t.n_strips, t.lags.a.size
        self._n_lag = n_lag
        self._w = np.zeros((n_s, n_lag))
        self._speed = np.nan
        self.reschedule(config.air_speed_mps)
        self.reset()

    def _check_rate(self, accuracy: tuple[float, float, float]) -> None:
        cfg = self.config
        for s in cfg.strips:
            wing = WingParams(chord_m=s.chord_m, span_m=s.span_m, air_speed_mps=cfg.air_speed_mps,
                              air_density_kgpm3=cfg.air_density_kgpm3, lift_coefficient=s.lift_coefficient)
            require_rate(wing, self.dt_s, *accuracy, method=self.method, prewarp_hz=self.prewarp_hz,
                         model=cfg.theodorsen_model)

    def reschedule(self, speed_mps: float) -> None:
        """Gains and discrete wake lags for the air speed ``speed_mps`` (no-op if unchanged)."""
        if speed_mps == self._speed:
            return
        if not (np.isfinite(speed_mps) and speed_mps > 0):
            raise ParameterError(f"air speed = {speed_mps!r}: must be > 0")
        t, cfg = self._terms, self.config
        ratio = speed_mps / cfg.air_speed_mps
        self._speed, self._ratio = float(speed_mps), ratio
        self._gain = t.circ_gain_Nspm * ratio                   # kappa c_a at this speed
        self._vel_gain = t.vel_gain_Nsprad * ratio              # inc m_a U
        self._pitch_u = t.downwash_disp * ratio                 # U theta term of the downwash
        poles = t.lag_poles_radps() * ratio
        ad, bd, cd, dd = wake_discretisation(poles, self.dt_s, self.method, self.prewarp_hz)
        weights = t.lags.weights[None, :] * self._gain[:, None]
        self._ad, self._bd = ad, bd
        self._cd = cd * weights
        self._dd = self._gain * t.lags.feedthrough + (dd * weights).sum(axis=1)
        if cfg.aero_map is None:
            self._map_scale = ratio**2
        else:
            self._map_scale = cfg.aero_map.scale(self._speed, cfg.air_density_kgpm3)
        self._rows = {}  # one loader's rows, rebuilt for this speed when asked (``step_one``)

    def reset(self) -> None:
        self._w[:] = 0.0

    def _one_loader_rows(self, j: int) -> tuple:
        """Loader j's parts as rows on [q, v] (and acc, ax/ay): ``step`` folded for one loader.

        circulatory_j = cw . w + lc . [q, v];  w' = ad * w + Bw [q, v] (the wake lags, flat);
        unsteady_j = u v_pitch;  added_j = am . acc;  inertial_j = ia . [ax, ay].
        """
        t, nb = self._terms, self.config.n_body
        a_dw = np.hstack([self._pitch_u, t.downwash_vel])                  # downwash = a_dw [q, v]
        cw = (self.share_qc[j][:, None] * self._cd).ravel()
        lc = (self.share_qc[j] * self._dd) @ a_dw
        bw = np.repeat(a_dw, self._n_lag, axis=0) * self._bd.ravel()[:, None]
        am = self.share_mid[j] @ (t.added_mass_kg[:, None] * t.mid_rows)
        if nb == 3:
            am = am.copy()
            am[1] -= self.share_pitch_moment[j] * t.pure_moment_kgm2.sum()
            u = float(self.share_34[j] @ self._vel_gain)
            ia = self.share_inertial[j].copy()
        else:
            u, ia = 0.0, np.zeros(2)
        return cw, lc, self._ad.ravel().copy(), bw, am, u, ia, self.share_axle[j]

    def step_one(self, j: int, q: NDArray, v: NDArray, acc: NDArray, ride_height_change_m: NDArray,
                 speed_mps: float | None = None, ax: float = 0.0, ay: float = 0.0) -> tuple[float, ...]:
        """``step`` for loader j alone (the node's per-tick path: no work for the other loaders).

        Returns (steady, circulatory, unsteady_velocity, added_mass, inertial, demand) [N];
        the wake states advance exactly as in ``step`` (same maths, folded into rows).
        """
        self.reschedule(self.config.air_speed_mps if speed_mps is None else speed_mps)
        rows = self._rows.get(j)
        if rows is None:
            rows = self._rows[j] = self._one_loader_rows(j)
        cw, lc, ad, bw, am, u, ia, share_axle = rows
        qv = np.concatenate((q, v))
        w = self._w.reshape(-1)
        circ = float(cw @ w + lc @ qv)
        self._w = (ad * w + bw @ qv).reshape(self._w.shape)
        steady = float(share_axle @ self.axle_downforce_N(ride_height_change_m))
        unsteady = u * float(v[1]) if v.size == 3 else 0.0
        inertial = float(ia[0] * ax + ia[1] * ay)
        added = float(am @ acc)
        return steady, circ, unsteady, added, inertial, steady + circ + unsteady + inertial

    @property
    def wake_state(self) -> NDArray[np.float64]:
        return self._w.copy()

    def axle_downforce_N(self, ride_height_change_m: ArrayLike) -> NDArray[np.float64]:
        """Steady axle downforce [N] at trim ride height + change, at the scheduled speed."""
        cfg = self.config
        if cfg.aero_map is None:
            return cfg.trim_downforce_N * self._map_scale
        rh = cfg.trim_ride_height_m
        change = ride_height_change_m
        return np.array(cfg.aero_map.downforce_at(rh[0] + change[0], rh[1] + change[1], self._speed,
                                                  cfg.air_density_kgpm3))

    def step(self, chassis_disp: ArrayLike, chassis_vel: ArrayLike, chassis_acc: ArrayLike,
             ride_height_change_m: ArrayLike, speed_mps: float | None = None,
             longitudinal_acc_mps2: float = 0.0, lateral_acc_mps2: float = 0.0) -> dict[str, NDArray[np.float64]]:
        """One tick: the load parts per loader [N]; the wake states advance."""
        self.reschedule(self.config.air_speed_mps if speed_mps is None else speed_mps)
        t = self._terms
        q, v, acc = (np.asarray(a, float) for a in (chassis_disp, chassis_vel, chassis_acc))
        downwash = self._pitch_u @ q + t.downwash_vel @ v                     # (n_strips,) m/s
        circ = (self._cd * self._w).sum(axis=1) + self._dd * downwash          # per strip, N
        self._w = self._ad * self._w + self._bd * downwash[:, None]
        parts = {"steady_N": self.share_axle @ self.axle_downforce_N(ride_height_change_m),
                 "circulatory_N": self.share_qc @ circ}
        if self.config.n_body == 3:
            parts["unsteady_velocity_N"] = self.share_34 @ (self._vel_gain * v[1])
            parts["inertial_N"] = self.share_inertial @ np.array([longitudinal_acc_mps2, lateral_acc_mps2])
            moment = -(t.pure_moment_kgm2 * acc[1]).sum()
        else:
            zero = np.zeros_like(parts["steady_N"])
            parts["unsteady_velocity_N"], parts["inertial_N"], moment = zero, zero.copy(), 0.0
        parts["added_mass_N"] = (self.share_mid @ (t.added_mass_kg * (t.mid_rows @ acc))
                                 + self.share_pitch_moment * moment)
        parts["demand_N"] = (parts["steady_N"] + parts["circulatory_N"] + parts["unsteady_velocity_N"]
                             + parts["inertial_N"])
        return parts


class LoaderModel:
    """One loader, streaming: ``step(...) -> LoaderLoad`` once per tick (the aero_load node's core)."""

    def __init__(self, loader_id: int, config: VehicleConfig, dt_s: float, method: Method = "tustin",
                 prewarp_hz: float | None = None, *, accuracy: tuple[float, float, float] | None = None) -> None:
        if not 0 <= loader_id < len(config.loader_names):
            raise ParameterError(f"loader = {loader_id!r}: must be 0..{len(config.loader_names) - 1} "
                                 f"({', '.join(config.loader_names)})")
        self.loader_id = int(loader_id)
        self.loads = CarAeroLoads(config, dt_s, method, prewarp_hz, accuracy=accuracy)
        self.trim_N = float(self.loads.trim_N[loader_id])
        self.force_limit_N = config.loader_force_limit_N
        self.pole = actuator_pole(config.loader_bandwidth_hz, dt_s)
        self.variation_gain = 1.0
        self.reset()

    def reset(self) -> None:
        """Wake states to rest, actuator at the trim load."""
        self.loads.reset()
        self.delivered_N = self.trim_N

    def step(self, chassis_disp: ArrayLike, chassis_vel: ArrayLike, chassis_acc: ArrayLike,
             ride_height_change_m: ArrayLike, speed_mps: float | None = None,
             longitudinal_acc_mps2: float = 0.0, lateral_acc_mps2: float = 0.0) -> LoaderLoad:
        j = self.loader_id
        q, v, a, rh = (np.asarray(x, float) for x in (chassis_disp, chassis_vel, chassis_acc, ride_height_change_m))
        steady, circ, unsteady, added, inertial, demand = self.loads.step_one(
            j, q, v, a, rh, speed_mps, longitudinal_acc_mps2, lateral_acc_mps2)
        if self.variation_gain != 1.0:
            demand = self.trim_N + self.variation_gain * (demand - self.trim_N)
        target = min(max(demand, -self.force_limit_N), self.force_limit_N)
        self.delivered_N = self.pole * self.delivered_N + (1.0 - self.pole) * target
        return LoaderLoad(j, steady, circ, unsteady, added, inertial, demand, self.delivered_N,
                          demand - self.delivered_N, self.delivered_N - self.trim_N)

    def step_state(self, state, speed_mps: float | None = None, longitudinal_acc_mps2: float = 0.0,
                   lateral_acc_mps2: float = 0.0) -> LoaderLoad:
        """``step`` from a ``CarState`` (the plant's ``current``)."""
        return self.step(state.chassis_disp, state.chassis_vel, state.chassis_acc, state.ride_height_change_m,
                         speed_mps, longitudinal_acc_mps2, lateral_acc_mps2)
