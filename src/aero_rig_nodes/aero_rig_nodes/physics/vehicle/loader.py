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

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..discretise import Method, require_rate, wake_discretisation
from ..errors import ParameterError
from ..params import WingParams
from .aero_terms import aero_terms
from .config import VehicleConfig
from .geometry import LoaderSplit

__all__ = ["LoaderLoad", "WakeBank", "CarAeroLoads", "LoaderModel", "actuator_pole", "loader_trim_N"]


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


class WakeBank(NamedTuple):
    """Every strip's wake filter at the scheduled speed (``CarAeroLoads.bank``; n_s strips, n_lag lags).

    Per strip: downwash = pitch_u q + downwash_vel v; circulatory = sum(cd * w) + dd * downwash;
    then w <- ad * w + bd * downwash.
    """

    gain: NDArray[np.float64]       # (n_s,): kappa c_a at this speed
    vel_gain: NDArray[np.float64]   # (n_s,): inc m_a U
    pitch_u: NDArray[np.float64]    # (n_s, n_body): U theta term of the downwash
    ad: NDArray[np.float64]         # (n_s, n_lag)
    bd: NDArray[np.float64]         # (n_s, n_lag)
    cd: NDArray[np.float64]         # (n_s, n_lag): output row, lag weights and gain folded in
    dd: NDArray[np.float64]         # (n_s,): feedthrough, gain folded in


class _LoaderTick:
    """Loader j's tick as one product: [circ / r, unsteady / r, added, inertial, w_next] = M z,
    z = [w, r q, v, acc, ax, ay], with w every strip's wake states (flat) and r = U / U_trim.

    ``CarAeroLoads.step`` folded for one loader (tested). The speed enters in three ways: the
    gains kappa c_a and m_a U are proportional to U (so the circulatory and unsteady forces
    are r times the products), the downwash's U theta term is linear in U (so z holds r q),
    and the lags' discretisation at the poles a_i U / b, which is all that M keeps of the
    speed (``at_speed``). Rows of M, at the trim speed's gains and downwash (a0 [q, v]):

        circ / r = K cd . w + (L0 + dd L1) . [r q, v];   w_next = ad w + bd a0 [r q, v]
        unsteady / r = u_trim v_pitch;   added = am . acc;   inertial = ia . [ax, ay]
    """

    def __init__(self, loads: "CarAeroLoads", j: int) -> None:
        t, nb, n_lag = loads._terms, loads.config.n_body, loads._n_lag
        share = loads.share_qc[j]
        n_w = share.size * n_lag
        a0 = np.hstack([t.downwash_disp, t.downwash_vel])                  # downwash at the trim speed
        a = np.repeat(a0, n_lag, axis=0)                                   # ... per wake state
        k = (share[:, None] * t.lags.weights[None, :] * t.circ_gain_Nspm[:, None]).ravel()
        self._k, self._l1, self._a_t = k, k[:, None] * a, np.ascontiguousarray(a.T)
        self._l0 = (share * t.circ_gain_Nspm * t.lags.feedthrough) @ a0
        m = self.matrix = np.zeros((4 + n_w, n_w + 3 * nb + 2))
        self._cw, self._lc = m[0, :n_w], m[0, n_w:n_w + 2 * nb]
        self._ad = np.einsum("ii->i", m[4:, :n_w])                         # M's diagonal block (a view)
        self._bw_t = m[4:, n_w:n_w + 2 * nb].T
        am = loads.share_mid[j] @ (t.added_mass_kg[:, None] * t.mid_rows)
        if nb == 3:
            am[1] -= loads.share_pitch_moment[j] * t.pure_moment_kgm2.sum()
            m[1, n_w + nb + 1] = loads.share_34[j] @ t.vel_gain_Nsprad
            m[3, -2:] = loads.share_inertial[j]
        m[2, n_w + 2 * nb:n_w + 3 * nb] = am
        self.out = np.zeros(4 + n_w)
        self.speed_mps = np.nan

    def at_speed(self, speed_mps: float, lag: tuple[NDArray, ...]) -> None:
        """M for U = ``speed_mps``; ``lag``: the flat (ad, bd, cd, dd) of ``wake_discretisation``
        at the scheduled poles."""
        ad, bd, cd, dd = lag
        np.multiply(self._k, cd, out=self._cw)
        np.dot(dd, self._l1, out=self._lc)
        self._lc += self._l0
        np.multiply(self._a_t, bd, out=self._bw_t)
        self._ad[:] = ad
        self.speed_mps = speed_mps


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
        self._trim_one, self._share_axle_one = self.trim_N.tolist(), self.share_axle.tolist()   # for ``step_one``
        if config.aero_map is not None:                # the map at trim, for its change from trim
            self._trim_rh = tuple(config.trim_ride_height_m.tolist())
            self._map_at_trim = config.aero_map.table_at(*self._trim_rh)
            self._map_scale_trim = config.aero_map.scale(config.air_speed_mps, config.air_density_kgpm3)
        n_s, n_lag, nb = t.n_strips, t.lags.a.size, config.n_body
        self._n_lag = n_lag
        # The wake lags' poles a_i U / b are linear in U: scheduled as the trim speed's times U / U_trim.
        self._poles_trim = t.lag_poles_radps().reshape(-1)
        # z = [wake states (flat), q, v, acc, ax, ay]: what one loader's tick multiplies (``_LoaderTick``).
        self._z = np.zeros(n_s * n_lag + 3 * nb + 2)
        n_w = n_s * n_lag
        self._z_w, self._z_body, self._z_q = self._z[:n_w], self._z[n_w:n_w + 3 * nb], self._z[n_w:n_w + nb]
        self._w = self._z_w.reshape(n_s, n_lag)                            # the same states per strip (a view)
        self._ticks: dict[int, _LoaderTick] = {}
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
        """Discrete wake lags and map scale for the air speed ``speed_mps`` (no-op if unchanged).

        Only what a speed change changes is computed here (the lags' discretisation at the
        scaled poles); the whole bank (``bank``) and each loader's rows are formed from it
        when first asked at this speed."""
        if speed_mps == self._speed:
            return
        if not (math.isfinite(speed_mps) and speed_mps > 0):
            raise ParameterError(f"air speed = {speed_mps!r}: must be > 0")
        cfg = self.config
        ratio = speed_mps / cfg.air_speed_mps
        self._speed, self._ratio = float(speed_mps), ratio
        self._lag = wake_discretisation(self._poles_trim * ratio, self.dt_s, self.method, self.prewarp_hz)
        if cfg.aero_map is None:
            self._map_scale = ratio**2
        else:
            self._map_scale = cfg.aero_map.scale(self._speed, cfg.air_density_kgpm3)
        self._bank: WakeBank | None = None

    @property
    def bank(self) -> WakeBank:
        """Every strip's filter and gains at the scheduled speed (``step``, ``loop.car_loop_ss``)."""
        if self._bank is None:
            t, ratio = self._terms, self._ratio
            shape = self._w.shape
            ad, bd, cd, dd = (a.reshape(shape) for a in self._lag)
            gain = t.circ_gain_Nspm * ratio                                # kappa c_a at this speed
            weights = t.lags.weights[None, :] * gain[:, None]
            self._bank = WakeBank(gain, t.vel_gain_Nsprad * ratio, t.downwash_disp * ratio, ad, bd, cd * weights,
                                  gain * t.lags.feedthrough + (dd * weights).sum(axis=1))
        return self._bank

    def reset(self) -> None:
        self._z_w[:] = 0.0

    def step_one(self, j: int, q: ArrayLike, v: ArrayLike, acc: ArrayLike, ride_height_change_m: ArrayLike,
                 speed_mps: float | None = None, ax: float = 0.0, ay: float = 0.0) -> tuple[float, ...]:
        """``step`` for loader j alone (the node's per-tick path: no work for the other loaders).

        Returns (steady, circulatory, unsteady_velocity, added_mass, inertial, demand) [N];
        the wake states advance exactly as in ``step`` (same maths, folded into one product).
        """
        self.reschedule(self.config.air_speed_mps if speed_mps is None else speed_mps)
        tick = self._ticks.get(j)
        if tick is None:
            tick = self._ticks[j] = _LoaderTick(self, j)
        if tick.speed_mps != self._speed:
            tick.at_speed(self._speed, self._lag)
        z, out, ratio = self._z, tick.out, self._ratio
        np.concatenate((q, v, acc), out=self._z_body)
        self._z_q *= ratio
        z[-2], z[-1] = ax, ay
        np.dot(tick.matrix, z, out=out)
        self._z_w[:] = out[4:]
        circ, unsteady, added, inertial = out[:4].tolist()
        circ, unsteady = ratio * circ, ratio * unsteady
        steady = self.steady_one_N(j, ride_height_change_m)
        return steady, circ, unsteady, added, inertial, steady + circ + unsteady + inertial

    @property
    def wake_state(self) -> NDArray[np.float64]:
        return self._w.copy()

    def steady_one_N(self, j: int, ride_height_change_m: ArrayLike) -> float:
        """Loader j's share of ``axle_downforce_N`` [N], in floats: its trim load plus its share
        of the map's change (at rest at the trim speed exactly its trim load, as ``step``'s)."""
        if self.config.aero_map is None:
            return self._trim_one[j] * self._map_scale
        front, rear = self._axle_change_N(ride_height_change_m)
        share = self._share_axle_one[j]
        return self._trim_one[j] + share[0] * front + share[1] * rear

    def axle_downforce_N(self, ride_height_change_m: ArrayLike) -> NDArray[np.float64]:
        """Steady axle downforce [N] at trim ride height + change, at the scheduled speed."""
        cfg = self.config
        if cfg.aero_map is None:
            return cfg.trim_downforce_N * self._map_scale
        return cfg.trim_downforce_N + np.array(self._axle_change_N(ride_height_change_m))

    def _axle_change_N(self, ride_height_change_m: ArrayLike) -> tuple[float, float]:
        """The map's (front, rear) [N] at trim ride height + change and the scheduled speed, less
        the map at trim ride height and speed: exactly zero there, so a car at rest at the trim
        speed feels exactly its trim load (the plant's inputs are changes from trim)."""
        (rh_f, rh_r), change = self._trim_rh, ride_height_change_m
        front, rear = self.config.aero_map.table_at(rh_f + change[0], rh_r + change[1])
        k, k_trim, (front_trim, rear_trim) = self._map_scale, self._map_scale_trim, self._map_at_trim
        return k * front - k_trim * front_trim, k * rear - k_trim * rear_trim

    def step(self, chassis_disp: ArrayLike, chassis_vel: ArrayLike, chassis_acc: ArrayLike,
             ride_height_change_m: ArrayLike, speed_mps: float | None = None,
             longitudinal_acc_mps2: float = 0.0, lateral_acc_mps2: float = 0.0) -> dict[str, NDArray[np.float64]]:
        """One tick: the load parts per loader [N]; the wake states advance."""
        self.reschedule(self.config.air_speed_mps if speed_mps is None else speed_mps)
        t, b = self._terms, self.bank
        q, v, acc = (np.asarray(a, float) for a in (chassis_disp, chassis_vel, chassis_acc))
        downwash = b.pitch_u @ q + t.downwash_vel @ v                         # (n_strips,) m/s
        circ = (b.cd * self._w).sum(axis=1) + b.dd * downwash                  # per strip, N
        self._w[:] = b.ad * self._w + b.bd * downwash[:, None]
        parts = {"steady_N": self.share_axle @ self.axle_downforce_N(ride_height_change_m),
                 "circulatory_N": self.share_qc @ circ}
        if self.config.n_body == 3:
            parts["unsteady_velocity_N"] = self.share_34 @ (b.vel_gain * v[1])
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
        steady, circ, unsteady, added, inertial, demand = self.loads.step_one(
            j, chassis_disp, chassis_vel, chassis_acc, ride_height_change_m, speed_mps,
            longitudinal_acc_mps2, lateral_acc_mps2)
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


def loader_trim_N(config: VehicleConfig, dt_s: float) -> NDArray[np.float64]:
    """Each loader's trim load [N, down]: what the plant's trim equilibrium carries (none for a
    car without trim downforce: the loaders off, ``aero_model none``)."""
    if not np.any(config.trim_downforce_N):
        return np.zeros(len(config.loader_names))
    return CarAeroLoads(config, dt_s).trim_N
