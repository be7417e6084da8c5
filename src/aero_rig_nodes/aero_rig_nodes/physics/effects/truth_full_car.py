"""The full car with effects the nominal model lacks, streaming: ``TruthFullCar``, behind ``DiscreteCar``'s face.

The plant node's truth mode on the 7-post rig: the car it steps is the car of its car file
with ``PlacedEffects`` (library effects at named corners, car terms on an axle or the
body), built as ``on_car`` builds it for the discrepancy loop (linear effects folded into
the matrices, nonlinear ones held per sub-step from the state at its start), with the
wings' apparent mass in the mass matrix as in the nominal plant.

Its zero and its trim: effects are written from the rig's zero (gravity alone, no loader
force), so the car runs internally from there, under the loaders' trim loads plus the
change the loaders send; it starts at its own equilibrium under trim (effects included:
a stop engaged at trim carries its load), and reports what the nominal plant reports,
deviations from the *nominal* car's trim. A stiffer spring's smaller static sag thus shows
in the bag as an offset, as it would on a real rig: evidence for the loop. Tick semantics are
``DiscreteCar``'s: inputs held over the tick, the outputs at its end as left limits
(feedthrough with what was held, the effects' forces of the last sub-step).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize

from ..errors import ParameterError, PhysicsError
from ..modal import discretise_exact
from ..vehicle.config import VehicleConfig
from ..vehicle.discrete import CarState
from ..vehicle.statespace import CORNER_FIELDS
from ..vehicle.statics import static_tire_load_N, trim_outputs
from .base import FORCE_FIELDS, Signals
from .on_car import car_substeps, car_with_effects, signal_rows_of
from .placed import PlacedEffects

__all__ = ["TruthFullCar"]


class TruthFullCar:
    """``step(road_m[n], loader_force_change_N[n_l], road_vel_mps) -> CarState`` of the car with ``placed``."""

    def __init__(self, config: VehicleConfig, placed: PlacedEffects, dt_s: float, trim_load_N: ArrayLike) -> None:
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ParameterError(f"dt_s = {dt_s!r}: must be > 0")
        self.config, self.placed, self.dt_s = config, placed, float(dt_s)
        truth, effects = placed.on(config)
        self.sysc, self.nonlinear = car_with_effects(truth, effects, added_mass=True)
        nc, nl = config.n_corners, len(config.loader_names)
        self._nd = 2 * nc + nl
        self.substeps = car_substeps(truth, self.nonlinear, self.dt_s)
        ad, bd, _ = discretise_exact(self.sysc.A, self.sysc.B, self.dt_s / self.substeps, "zoh")
        self._ad, self._bu, self._bf = ad, bd[:, :self._nd], bd[:, self._nd:]
        self._c, self._du, self._df = (np.asarray(self.sysc.C), np.asarray(self.sysc.D)[:, :self._nd],
                                       np.asarray(self.sysc.D)[:, self._nd:])
        labels, inputs = list(self.sysc.output_labels), list(self.sysc.input_labels)
        self._rows = [signal_rows_of(np.asarray(self.sysc.C), labels, ce) for ce in self.nonlinear]
        self._post = [(inputs.index(f"road_m[{ce.corner}]"), inputs.index(f"road_vel_mps[{ce.corner}]"))
                      for ce in self.nonlinear]
        # Each effect's force blocks: its corner's, and opposite at its partner's (across an axle).
        self._base = [[(config.corner_names.index(c) * len(FORCE_FIELDS), sign) for c, sign in ce.signed_corners]
                      for ce in self.nonlinear]
        self._trim_u = np.zeros(self._nd)
        self._trim_u[nc:nc + nl] = np.asarray(trim_load_N, float).reshape(nl)
        nominal = trim_outputs(config, self._trim_u[nc:nc + nl])
        self._offset = np.array([nominal.get(label, 0.0) for label in labels])
        self.static_tire_load_N = static_tire_load_N(config)
        self._x0 = self._equilibrium()
        self._u = self._trim_u.copy()
        self.reset()

    # -- DiscreteCar's face ------------------------------------------------------------------
    @property
    def state(self) -> NDArray[np.float64]:
        return self._x.copy()

    @property
    def current(self) -> CarState:
        return self._state

    @property
    def output_vector(self) -> NDArray[np.float64]:
        """The present outputs in ``statespace.output_labels`` order (deviations from the nominal trim)."""
        return self._y

    def reset(self, state: ArrayLike | None = None) -> None:
        """Back to the truth car's trim at rest (or to ``state``, this car's own state vector)."""
        self._x = self._x0.copy() if state is None else np.asarray(state, float).copy()
        self._u = self._trim_u.copy()
        self._f = self._forces(self._x, self._u)
        self._state = self._car_state()

    def step(self, road_m: ArrayLike, loader_force_change_N: ArrayLike, road_vel_mps: ArrayLike | None = None
             ) -> CarState:
        nc, nl = self.config.n_corners, len(self.config.loader_names)
        u = self._trim_u.copy()
        u[:nc] = road_m
        u[nc:nc + nl] += np.asarray(loader_force_change_N, float).reshape(nl)
        u[nc + nl:] = 0.0 if road_vel_mps is None else road_vel_mps
        drive, x, f = self._bu @ u, self._x, self._f
        for _ in range(self.substeps):
            f = self._forces(x, u)
            x = self._ad @ x + drive + self._bf @ f
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(f))):
            raise PhysicsError("the truth car's effects diverged (a NaN or inf): the car with these effects is unstable")
        self._x, self._u, self._f = x, u, f
        self._state = self._car_state()
        return self._state

    # -- inside ------------------------------------------------------------------------------
    def _forces(self, x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
        """The five forces of every corner the nonlinear effects add at state ``x``, inputs ``u``."""
        f = np.zeros(self._bf.shape[1])
        for ce, rows, (ri, vi), base in zip(self.nonlinear, self._rows, self._post, self._base):
            sd, ud, sv, uv = (rows @ x).tolist()
            out = ce.effect.force(Signals(np.float64(sd), np.float64(ud), np.float64(sv), np.float64(uv),
                                          u[ri], u[vi]), ce.params)
            for block, sign in base:
                f[block:block + len(FORCE_FIELDS)] += sign * np.asarray(out, float)
        return f

    def _equilibrium(self) -> NDArray[np.float64]:
        """At rest under the trim loads, the effects' static forces included (linear start, then a root)."""
        a, x_lin = np.asarray(self.sysc.A), self.sysc.equilibrium(self._trim_u)
        if not self.nonlinear or not np.any(self._forces(x_lin, self._trim_u)):
            return x_lin
        b_u, b_f = np.asarray(self.sysc.B)[:, :self._nd], np.asarray(self.sysc.B)[:, self._nd:]
        sol = optimize.root(lambda x: a @ x + b_u @ self._trim_u + b_f @ self._forces(x, self._trim_u), x_lin,
                            method="hybr")
        if not sol.success:
            raise PhysicsError(f"the truth car with {', '.join(self.placed.labels)} has no static trim: {sol.message}")
        return sol.x

    def _car_state(self) -> CarState:
        y = self._y = self._c @ self._x + self._du @ self._u + self._df @ self._f - self._offset
        cfg = self.config
        nc, nb = cfg.n_corners, cfg.n_body
        corner = [y[i * nc:(i + 1) * nc] for i in range(len(CORNER_FIELDS))]
        o = len(CORNER_FIELDS) * nc
        chassis = [y[o + i * nb:o + (i + 1) * nb] for i in range(3)]
        rh = y[o + 3 * nb:o + 3 * nb + cfg.axle_x_m.size]
        tire_load = corner[CORNER_FIELDS.index("tire_load_change_N")] + self.static_tire_load_N
        return CarState(*corner, tire_load, *chassis, rh)
