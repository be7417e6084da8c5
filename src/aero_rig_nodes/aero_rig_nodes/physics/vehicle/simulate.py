"""Offline simulation of the car: exact and modal where linear, held nonlinear forces where not.

* ``CarSimulator``: the linear car (``statespace.car_ss``, aero closed inside, no loop
  delay) at exact ZOH, run mode by mode (``physics.modal.ModalSimulator``): an hour of
  1 kHz input in about a second. Outputs at t_k are y = C x_k + D u_k (inputs of t_k).
* ``NonlinearCar``: ``DiscreteCar``'s interface (``step``, ``current``, ``output_vector``,
  ``config``) for a plant with the nonlinear corner forces of ``corner_forces`` (damper
  curves beyond their linearisation, bump stops, tyre lift-off, as switched on in
  ``config.nonlinear``). Integrator as ``physics.effects.simulate``: the linear plant is
  exact (ZOH) and the nonlinear forces, evaluated at the state at the start of each
  sub-step, are held over it (exponential Euler; first order in the sub-step for the
  nonlinear part only). Sub-steps per tick from the stiffest element: omega h <= 0.03
  for the bump stop (and the tyre, for lift-off) on the wheel mass, c h / m_u <= 0.03 for
  the damper's slope change (error under 1 % on a 30 mm, 40 ms bump at 1 kHz; tested).
  ``loop.run_car_loop`` closes it with the loaders like the node graph; ``simulate_nonlinear``
  runs it alone (a Python loop: ~10^4-10^5 ticks/s, for minutes of data, not hours).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, PhysicsError
from ..modal import ModalSimulator, discretise_exact
from .config import VehicleConfig
from .corner_forces import bump_stop_force_N, lift_off_correction_N
from .discrete import CarState, DiscreteCar, run_discrete
from .mechanics import suspension_matrix, unsprung_matrix
from .statespace import AeroMode, car_ss, plant_lti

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


class NonlinearCar:
    """Streaming car with held nonlinear corner forces; ``DiscreteCar``'s interface and tick semantics."""

    def __init__(self, config: VehicleConfig, dt_s: float, *, substeps: int | None = None) -> None:
        self.config = config
        self.dt_s = float(dt_s)
        self.substeps = substeps_for(config, self.dt_s) if substeps is None else int(substeps)
        if self.substeps < 1:
            raise ParameterError(f"substeps = {substeps!r}: must be >= 1")
        sysc = plant_lti(config, corner_forces=True)
        self._lin = DiscreteCar(config, self.dt_s)          # the linear twin (for its CarState layout)
        self._ad, self._bd, _ = discretise_exact(sysc.A, sysc.B, self.dt_s / self.substeps, "zoh")
        self._c, self._d = np.asarray(sysc.C, float), np.asarray(sysc.D, float)
        nc, nl = config.n_corners, len(config.loader_names)
        self._nc, self._nl = nc, nl
        # One product gives what the corner forces need: compression, its rate, wheel heave and rate.
        s, un = suspension_matrix(config), unsprung_matrix(config)
        self._rows = np.block([[s, 0 * s], [0 * s, s], [un, 0 * un], [0 * un, un]])   # on x = [q, q']
        self._damper = config.dampers if "damper_curves" in config.nonlinear else None
        self._stops = "bump_stops" in config.nonlinear
        self._lift_off = "tire_lift_off" in config.nonlinear
        self._x = np.zeros(self._ad.shape[0])
        self._u = np.zeros(self._bd.shape[1])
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
        self._x[:] = 0.0 if state is None else np.asarray(state, float)
        self._u[:] = 0.0
        self._write_outputs()

    def _corner_forces(self, x: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        """The held forces at state ``x`` into ``out`` = [suspension (n_c), tyre (n_c)] [N]."""
        cfg, nc = self.config, self._nc
        s, sd, zu, zud = (self._rows @ x).reshape(4, nc)
        susp, tyre = out[:nc], out[nc:]
        susp[:] = 0.0 if self._damper is None else self._damper.deviation_N(sd)
        if self._stops:
            susp += bump_stop_force_N(s, cfg.bump_stop_gap_m, cfg.bump_stop_rate_Npm)
        if self._lift_off:
            road, road_vel = self._u[:nc], self._u[nc + self._nl:2 * nc + self._nl]
            total = (self.static_tire_load_N + cfg.tire_stiffness_Npm * (road - zu)
                     + cfg.tire_damping_Nspm * (road_vel - zud))
            tyre[:] = lift_off_correction_N(total)
        else:
            tyre[:] = 0.0

    def step(self, road_m: ArrayLike, loader_force_change_N: ArrayLike,
             road_vel_mps: ArrayLike | None = None) -> CarState:
        nc, nl = self._nc, self._nl
        u = self._u
        u[:nc], u[nc:nc + nl] = road_m, loader_force_change_N
        u[nc + nl:2 * nc + nl] = 0.0 if road_vel_mps is None else road_vel_mps
        x, held = self._x, u[2 * nc + nl:]
        for _ in range(self.substeps):
            self._corner_forces(x, held)
            x = self._ad @ x + self._bd @ u
        self._x = x
        self.last_corner_forces_N = u[2 * nc + nl:].copy()
        self._write_outputs()
        return self._lin.current

    def _write_outputs(self) -> None:
        y = self._lin.output_vector
        y[:] = self._c @ self._x + self._d @ self._u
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

