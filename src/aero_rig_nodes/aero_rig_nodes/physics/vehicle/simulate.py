"""Offline simulation of the car: exact and modal where linear, held nonlinear forces where not.

* ``CarSimulator``: the linear car (``statespace.car_ss``, aero closed inside, no loop
  delay) at exact ZOH, run mode by mode (``physics.modal.ModalSimulator``): an hour of
  1 kHz input in about a second. Outputs at t_k are y = C x_k + D u_k (inputs of t_k).
* ``NonlinearCar``: ``DiscreteCar``'s interface (``step``, ``current``, ``output_vector``,
  ``config``) for a plant with the nonlinear corner forces of ``corner_forces`` (damper
  curves beyond their linearisation, bump stops, tyre lift-off, as switched on in
  ``config.nonlinear``). Integrator: the linear plant is exact, the nonlinear forces ramp
  over each sub-step from their value at its start to their value at the end predicted
  with them held (first-order hold, one predictor-corrector pass: second order in the
  sub-step where a force is smooth; exponential Euler, ``physics.effects.simulate``'s
  scheme, was first order and left 0.2-0.9 of a DAQ's noise on every channel of the F4
  riding on its packers at its sub-steps). Sub-steps per tick from the stiffest element:
  omega h <= 0.03 for the bump stop (and the tyre, for lift-off) on the wheel mass,
  c h / m_u <= 0.03 for the damper's slope change (error under 1 % on a 30 mm, 40 ms bump
  at 1 kHz; tested). The whole-car loop's car holds the same hinges the same way
  (``physics.effects.own_parts``).
  ``loop.run_car_loop`` closes it with the loaders like the node graph; ``simulate_nonlinear``
  runs it alone (a Python loop: ~10^4-10^5 ticks/s, for minutes of data, not hours).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, PhysicsError
from ..modal import ModalSimulator, discretise_exact
from .config import VehicleConfig
from .corner_forces import Hinges, bump_stop_hinges, lift_off_hinges
from .discrete import CarState, DiscreteCar, run_discrete
from .mechanics import suspension_matrix, unsprung_matrix
from .statespace import AeroMode, car_ss, plant_lti
from .statics import static_tire_load_N

__all__ = ["CarSimulator", "NonlinearCar", "simulate_nonlinear", "substeps_for"]

# Samples per modal chunk: 8 k keeps a chunk's modal and output rows (20 + 9 rows) in cache;
# measured here 1.3 s per hour of 1 kHz input against 1.8 s at the simulator's default 32 k.
_CHUNK = 1 << 13


class CarSimulator:
    """The linear car with its aero closed inside, exact ZOH at ``dt_s``, run modally."""

    def __init__(self, config: VehicleConfig, dt_s: float, aero: AeroMode = "transient", *,
                 outputs: tuple[str, ...] | None = None) -> None:
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ParameterError(f"dt_s = {dt_s!r}: must be > 0")
        self.config, self.dt_s = config, float(dt_s)
        self.sysc = car_ss(config, aero)
        labels = list(self.sysc.output_labels)
        self.outputs = tuple(labels if outputs is None else outputs)
        unknown = [o for o in self.outputs if o not in labels]
        if unknown:
            raise ParameterError(f"outputs {unknown}: not outputs of the car (see statespace.car_ss)")
        rows = [labels.index(o) for o in self.outputs]
        self._ad, self._bd, _ = discretise_exact(self.sysc.A, self.sysc.B, self.dt_s, "zoh")
        self._c, self._d = np.asarray(self.sysc.C)[rows], np.asarray(self.sysc.D)[rows]
        self.inputs = tuple(self.sysc.input_labels)
        self._sims: dict[tuple[int, ...], ModalSimulator | None] = {}

    @property
    def feedthrough(self) -> NDArray[np.float64]:
        """D of the chosen outputs (rows) for every input (columns, ``self.inputs`` order)."""
        return self._d.copy()

    def _sim(self, cols: tuple[int, ...]) -> ModalSimulator | None:
        if cols not in self._sims:
            try:
                self._sims[cols] = ModalSimulator(self._ad, self._bd[:, cols], self._c, self._d[:, cols])
            except PhysicsError:   # repeated modes: ill-conditioned eigenvectors; use the recursion
                self._sims[cols] = None
        return self._sims[cols]

    def run(self, inputs: dict[str, ArrayLike], n_samples: int | None = None) -> NDArray[np.float64]:
        """Outputs (N, len(outputs)) from rest for named input sequences (missing inputs are zero)."""
        unknown = set(inputs) - set(self.inputs)
        if unknown:
            raise ParameterError(f"inputs {sorted(unknown)}: the car's inputs are {list(self.inputs)}")
        n = n_samples if n_samples is not None else max(np.size(v) for v in inputs.values())
        cols = tuple(sorted(self.inputs.index(name) for name in inputs))
        u = np.empty((len(cols), n)).T          # column-major: each input contiguous, chunks need no copy
        for j, col in enumerate(cols):
            u[:, j] = np.broadcast_to(np.asarray(inputs[self.inputs[col]], float), (n,))
        return self._run(cols, u)

    def _run(self, cols: tuple[int, ...], u: NDArray[np.float64]) -> NDArray[np.float64]:
        sim = self._sim(cols)
        if sim is not None:
            return sim.run(u, chunk=_CHUNK)
        return run_discrete(self._ad, self._bd[:, cols], self._c, self._d[:, cols], np.ascontiguousarray(u))

    def run_road(self, road_m: ArrayLike) -> NDArray[np.float64]:
        """Outputs for post displacements (N, n_corners) alone."""
        road = np.asarray(road_m, float).reshape(-1, self.config.n_corners)
        return self._run(tuple(range(self.config.n_corners)), road)


def substeps_for(config: VehicleConfig, dt_s: float) -> int:
    """Sub-steps per tick for held nonlinear forces (see the module docstring)."""
    nl, m_u = config.nonlinear, config.unsprung_mass_kg
    limits = [1.0]
    if "bump_stops" in nl:
        limits.append(float(np.max(dt_s * np.sqrt(config.bump_stop_rate_Npm / m_u))) / 0.03)
    if "damper_curves" in nl:
        d = config.dampers
        slope = np.max(np.abs(np.stack([d.bump_low_Nspm, d.bump_high_Nspm, d.rebound_low_Nspm,
                                        d.rebound_high_Nspm]) - d.linear_Nspm), axis=0)
        limits.append(float(np.max(dt_s * slope / m_u)) / 0.03)
    if "tire_lift_off" in nl:
        limits.append(float(np.max(dt_s * np.sqrt(config.tire_stiffness_Npm / m_u))) / 0.03)
    return int(math.ceil(max(limits)))


class HeldForces(NamedTuple):
    """The nonlinear corner forces folded onto z = [x, u] (state, the tick's inputs).

    hinges = max(rows @ z - offset, 0) (every ``corner_forces.Hinges`` of every corner),
    forces = weight @ hinges = [suspension (n_c), tyre (n_c)] [N], the plant's held inputs.
    """

    rows: NDArray[np.float64]      # (n_hinges, n_x + n_u)
    offset: NDArray[np.float64]    # (n_hinges,)
    weight: NDArray[np.float64]    # (2 n_c, n_hinges)


def _hinged_inputs(config: VehicleConfig) -> list[tuple[Hinges, NDArray[np.float64], NDArray[np.float64] | float, int]]:
    """Per force that ``config.nonlinear`` switches on: (its hinges, its corner input's rows on
    z = [x, u] (n_c, n_z), the input's constant (n_c,), the force's place: 0 suspension, 1 tyre).

    The inputs: the compression rate s' = S q' (damper), the compression s = S q (bump stop),
    the total tyre load static + k_t (road - z_u) + c_t (road' - z_u') (lift-off)."""
    nc, nl, on = config.n_corners, len(config.loader_names), config.nonlinear
    s, un = suspension_matrix(config), unsprung_matrix(config)
    zero_q, zero_u = np.zeros_like(s), np.zeros((nc, 2 * nc + nl))
    parts = []
    if "damper_curves" in on:
        parts.append((config.dampers.deviation_hinges, np.hstack([zero_q, s, zero_u]), 0.0, 0))
    if "bump_stops" in on:
        parts.append((bump_stop_hinges(config.bump_stop_gap_m, config.bump_stop_rate_Npm),
                      np.hstack([s, zero_q, zero_u]), 0.0, 0))
    if "tire_lift_off" in on:
        k_t, c_t = np.diag(config.tire_stiffness_Npm), np.diag(config.tire_damping_Nspm)
        on_u = np.hstack([k_t, np.zeros((nc, nl)), c_t])
        parts.append((lift_off_hinges(), np.hstack([-k_t @ un, -c_t @ un, on_u]), static_tire_load_N(config), 1))
    return parts


def held_forces(config: VehicleConfig) -> HeldForces:
    """``HeldForces`` of the forces ``config.nonlinear`` switches on, for the plant state
    x = [q, q'] and the tick's inputs u = [road (n_c), loader forces, road velocity (n_c)]."""
    nc, nl = config.n_corners, len(config.loader_names)
    rows, offset, weight = [np.zeros((0, 2 * config.n_dof + 2 * nc + nl))], [np.zeros(0)], [np.zeros((2 * nc, 0))]
    for hinges, on_z, const, force in _hinged_inputs(config):
        n_h = hinges.sign.size
        off, w = (np.broadcast_to(a, (nc, n_h)) for a in (hinges.offset, hinges.weight))
        # hinge (c, r) = max(sign_r (on_z[c] z + const_c) - offset_cr, 0), flattened corner-major
        rows.append((hinges.sign[None, :, None] * on_z[:, None, :]).reshape(nc * n_h, -1))
        offset.append((off - hinges.sign * np.reshape(const, (-1, 1))).reshape(-1))
        w_full = np.zeros((2, nc, nc, n_h))
        w_full[force, np.arange(nc), np.arange(nc)] = w
        weight.append(w_full.reshape(2 * nc, nc * n_h))
    return HeldForces(np.vstack(rows), np.concatenate(offset), np.hstack(weight))


class NonlinearCar:
    """Streaming car with held nonlinear corner forces; ``DiscreteCar``'s interface and tick semantics.

    Folded sub-step: the held forces are ``HeldForces`` (hinges linear in the state and the
    tick's inputs), so with z = [x, u (road, loader, road velocity), hinges] a sub-step is
    hinges = max(rows [x, u] - offset, 0), x <- [Ad | Bd_u | Bd_held W] z (the forces held),
    then the ramp to the end's hinges: x <- x + B1 W (max(rows_x x + rows_u u - offset, 0) -
    hinges) (``discretise_exact``'s FOH B1): four products and no per-corner array work.
    """

    def __init__(self, config: VehicleConfig, dt_s: float, *, substeps: int | None = None) -> None:
        self.config = config
        self.dt_s = float(dt_s)
        self.substeps = substeps_for(config, self.dt_s) if substeps is None else int(substeps)
        if self.substeps < 1:
            raise ParameterError(f"substeps = {substeps!r}: must be >= 1")
        sysc = plant_lti(config, corner_forces=True)
        self._lin = DiscreteCar(config, self.dt_s)          # the linear twin (for its CarState layout)
        ad, bd, _ = discretise_exact(sysc.A, sysc.B, self.dt_s / self.substeps, "zoh")
        _, _, b_ramp = discretise_exact(sysc.A, np.asarray(sysc.B)[:, 2 * config.n_corners + len(config.loader_names):],
                                        self.dt_s / self.substeps, "foh")
        c, d = np.asarray(sysc.C, float), np.asarray(sysc.D, float)
        nc, nl = config.n_corners, len(config.loader_names)
        self._nc, self._nl = nc, nl
        nx, nu = ad.shape[0], 2 * nc + nl                   # the held forces are the last 2 nc inputs
        self._held = held_forces(config)
        w = self._held.weight
        self._advance = np.ascontiguousarray(np.hstack([ad, bd[:, :nu], bd[:, nu:] @ w]))
        self._ramp = np.ascontiguousarray(b_ramp @ w)
        rows = self._held.rows
        self._rows_x, self._rows_u = np.ascontiguousarray(rows[:, :nx]), np.ascontiguousarray(rows[:, nx:])
        self._end = np.zeros(w.shape[1])
        self._output_rows = np.ascontiguousarray(np.hstack([c, d[:, :nu], d[:, nu:] @ w]))
        self._z = np.zeros(nx + nu + w.shape[1])            # [x, u, hinges]
        self._xu, self._x, self._u = self._z[:nx + nu], self._z[:nx], self._z[nx:nx + nu]
        self._hinges, self._x_next = self._z[nx + nu:], np.zeros(nx)
        self.static_tire_load_N = self._lin.static_tire_load_N
        self.last_corner_forces_N = np.zeros(2 * nc)
        self.reset()

    @property
    def current(self) -> CarState:
        return self._lin.current

    @property
    def output_vector(self) -> NDArray[np.float64]:
        return self._lin.output_vector

    @property
    def state(self) -> NDArray[np.float64]:
        return self._x.copy()

    def reset(self, state: ArrayLike | None = None) -> None:
        self._z[:] = 0.0
        if state is not None:
            self._x[:] = np.asarray(state, float)
        self._write_outputs()

    def step(self, road_m: ArrayLike, loader_force_change_N: ArrayLike,
             road_vel_mps: ArrayLike | None = None) -> CarState:
        nc, nl = self._nc, self._nl
        u, x, x_next, hinges = self._u, self._x, self._x_next, self._hinges
        u[:nc], u[nc:nc + nl] = road_m, loader_force_change_N
        u[nc + nl:] = 0.0 if road_vel_mps is None else road_vel_mps
        rows, offset, weight = self._held
        rows_x, end, ramp = self._rows_x, self._end, self._ramp
        drive = self._rows_u @ u - offset                   # the hinges' part from the tick's inputs
        for _ in range(self.substeps):
            # The forces at the sub-step's start, held over it to predict its end, then ramped
            # to the end's (first-order hold, one predictor-corrector pass).
            np.dot(rows_x, x, out=hinges)
            hinges += drive
            np.maximum(hinges, 0.0, out=hinges)
            np.dot(self._advance, self._z, out=x_next)
            np.dot(rows_x, x_next, out=end)
            end += drive
            np.maximum(end, 0.0, out=end)
            end -= hinges
            x_next += ramp @ end
            x[:] = x_next
        self.last_corner_forces_N = weight @ hinges
        self._write_outputs()
        return self._lin.current

    def _write_outputs(self) -> None:
        """y = C x + D u with the last sub-step's held forces (the tick's left limit, as ``DiscreteCar``)."""
        np.dot(self._output_rows, self._z, out=self._lin.output_vector)
        state = self._lin.current
        np.add(state.tire_load_change_N, self.static_tire_load_N, out=state.tire_load_N)


def simulate_nonlinear(config: VehicleConfig, road_m: ArrayLike, dt_s: float, *,
                       loader_force_change_N: ArrayLike | None = None, road_vel_mps: ArrayLike | None = None,
                       substeps: int | None = None) -> NDArray[np.float64]:
    """The nonlinear plant alone from rest: (N, outputs) rows as ``DiscreteCar.simulate``."""
    car = NonlinearCar(config, dt_s, substeps=substeps)
    road = np.asarray(road_m, float).reshape(-1, config.n_corners)
    n, nl = road.shape[0], len(config.loader_names)
    force = np.zeros((n, nl)) if loader_force_change_N is None else np.broadcast_to(
        np.asarray(loader_force_change_N, float), (n, nl))
    rvel = None if road_vel_mps is None else np.broadcast_to(np.asarray(road_vel_mps, float), road.shape)
    out = np.empty((n, car.output_vector.size + config.n_corners))
    for k in range(n):
        state = car.step(road[k], force[k], None if rvel is None else rvel[k])
        out[k, :-config.n_corners] = car.output_vector
        out[k, -config.n_corners:] = state.tire_load_N
    return out

