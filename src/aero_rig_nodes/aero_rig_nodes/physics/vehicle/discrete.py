"""The plant node's model: exact ZOH of the vehicle plant, stepped once per tick.

Tick semantics (the quarter car's, ``physics.plant``): ``step(road_m, loader_force_change_N)``
holds both over [t_k, t_k+1), advances the state to t_k+1 and returns the car there;
accelerations, tyre compression/load and ride heights use the held inputs (left limits
at t_k+1). ``current`` is the car at the present tick (after construction/``reset``: the
state with zero inputs), which is what the loaders read.

No per-tick allocation: the matrices, the state and one output buffer are preallocated;
the returned ``CarState`` holds **views** into that buffer, overwritten by the next step
(call ``CarState.copy()`` to keep one). ``simulate`` is the vectorised twin (modal,
``physics.modal.ModalSimulator``; a Python loop for degenerate modes).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, PhysicsError
from ..lti import Lti
from ..modal import ModalSimulator, discretise_exact
from .config import VehicleConfig
from .statespace import CORNER_FIELDS, plant_lti
from .statics import static_tire_load_N

if TYPE_CHECKING:
    import control

__all__ = ["ZohStepper", "CarState", "CAR_STATE_FIELDS", "DiscreteCar", "run_discrete"]

CAR_STATE_FIELDS = CORNER_FIELDS + ("tire_load_N", "chassis_disp", "chassis_vel", "chassis_acc",
                                    "ride_height_change_m")


def _check_dt(dt_s: float) -> float:
    if not (np.isfinite(dt_s) and dt_s > 0):
        raise ParameterError(f"dt_s = {dt_s!r}: must be > 0")
    return float(dt_s)


class ZohStepper:
    """x[k+1] = Ad x[k] + Bd u[k]; y after the step = Cy x[k] + Dy u[k] (= C x[k+1] + D u[k])."""

    def __init__(self, a: ArrayLike, b: ArrayLike, c: ArrayLike, d: ArrayLike, dt_s: float) -> None:
        self.dt_s = _check_dt(dt_s)
        ad, bd, _ = discretise_exact(a, b, self.dt_s, "zoh")
        # C-contiguous copies: np.dot(..., out=) on a strided view copies it on every call.
        self.ad, self.bd = np.ascontiguousarray(ad), np.ascontiguousarray(bd)
        c, d = np.atleast_2d(np.asarray(c, float)), np.atleast_2d(np.asarray(d, float))
        self.c, self.d = np.ascontiguousarray(c), np.ascontiguousarray(d)
        self.cy, self.dy = np.ascontiguousarray(c @ self.ad), np.ascontiguousarray(c @ self.bd + d)
        n, p = self.ad.shape[0], c.shape[0]
        # One product per step: [y; x_next] = [[Cy, Dy], [Ad, Bd]] [x; u]. x, u and y are views
        # into fixed buffers (y first, so the outputs' buffer is the product's).
        self._step_matrix = np.ascontiguousarray(np.block([[self.cy, self.dy], [self.ad, self.bd]]))
        self._xu, self._yx = np.zeros(n + self.bd.shape[1]), np.zeros(p + n)
        self.x, self.u = self._xu[:n], self._xu[n:]
        self.y, self._x_next = self._yx[:p], self._yx[p:]

    def step(self) -> NDArray[np.float64]:
        """Advance with the inputs in ``self.u``; return ``self.y`` (the outputs after the step)."""
        np.dot(self._step_matrix, self._xu, out=self._yx)
        self.x[:] = self._x_next
        return self.y

    def output_now(self) -> NDArray[np.float64]:
        """Outputs at the present state with zero inputs (y = C x)."""
        np.dot(self.c, self.x, out=self.y)
        return self.y

    def reset(self, state: ArrayLike | None = None) -> None:
        self.x[:] = 0.0 if state is None else np.asarray(state, float)
        self.u[:] = 0.0

    def simulate(self, u: ArrayLike, x0: ArrayLike | None = None) -> NDArray[np.float64]:
        """Rows of repeated ``step`` from ``x0`` (default: the current state), state not changed."""
        u = np.asarray(u, float).reshape(-1, self.bd.shape[1])
        x0 = self.x if x0 is None else np.asarray(x0, float)
        return run_discrete(self.ad, self.bd, self.cy, self.dy, u, x0)


def run_discrete(ad: NDArray, bd: NDArray, cy: NDArray, dy: NDArray, u: NDArray,
                 x0: NDArray | None = None) -> NDArray[np.float64]:
    """y[k] = Cy x[k] + Dy u[k], x[k+1] = Ad x[k] + Bd u[k]: modal where it can, a loop where not.

    Repeated modes (e.g. four identical corners) can leave the eigenvector matrix
    ill-conditioned; then the plain recursion is used (slower, exact)."""
    try:
        return ModalSimulator(ad, bd, cy, dy).run(u, x0)
    except PhysicsError:
        x = np.zeros(ad.shape[0]) if x0 is None else np.array(x0, float)
        out = np.empty((u.shape[0], cy.shape[0]))
        for k, uk in enumerate(u):
            out[k] = cy @ x + dy @ uk
            x = ad @ x + bd @ uk
        return out


class CarState(NamedTuple):
    """The car at one tick. Per corner arrays (n_corners,), SI units, deviations from trim.

    ``chassis_disp`` = [heave_m, pitch_rad, roll_rad] (or [heave_m]), ``chassis_vel`` and
    ``chassis_acc`` their rates; ``ride_height_change_m`` per axle (front, rear).
    Compression and extra tyre load positive; ``tire_load_N`` is the total (static + change).
    """

    sprung_disp_m: NDArray[np.float64]
    unsprung_disp_m: NDArray[np.float64]
    sprung_vel_mps: NDArray[np.float64]
    unsprung_vel_mps: NDArray[np.float64]
    sprung_acc_mps2: NDArray[np.float64]
    unsprung_acc_mps2: NDArray[np.float64]
    suspension_compression_m: NDArray[np.float64]
    tire_compression_m: NDArray[np.float64]
    tire_load_change_N: NDArray[np.float64]
    tire_load_N: NDArray[np.float64]
    chassis_disp: NDArray[np.float64]
    chassis_vel: NDArray[np.float64]
    chassis_acc: NDArray[np.float64]
    ride_height_change_m: NDArray[np.float64]

    def copy(self) -> "CarState":
        return CarState(*(np.array(f) for f in self))

    @property
    def lift_off(self) -> NDArray[np.bool_]:
        """Per corner: total tyre load below zero (flagged only: the linear tyre never lets go)."""
        return self.tire_load_N < 0.0


class DiscreteCar:
    """Streaming exact-ZOH car: ``step(road_m[n_corners], loader_force_change_N[n_loaders]) -> CarState``."""

    def __init__(self, config: VehicleConfig, dt_s: float, *, sysc: Lti | control.StateSpace | None = None) -> None:
        """``sysc`` defaults to ``plant_lti(config)`` (its outputs must be ``statespace.output_labels``)."""
        self.config = config
        self.sysc = plant_lti(config) if sysc is None else sysc
        self._stepper = ZohStepper(self.sysc.A, self.sysc.B, self.sysc.C, self.sysc.D, dt_s)
        self.dt_s = self._stepper.dt_s
        self.static_tire_load_N = static_tire_load_N(config)
        nc, nb, nl = config.n_corners, config.n_body, len(config.loader_names)
        self._road, self._force = self._stepper.u[:nc], self._stepper.u[nc:nc + nl]
        self._road_vel = self._stepper.u[nc + nl:2 * nc + nl]
        self._tire_load = np.zeros(nc)
        y = self._stepper.y
        corner = [y[i * nc:(i + 1) * nc] for i in range(len(CORNER_FIELDS))]
        o = len(CORNER_FIELDS) * nc
        chassis = [y[o + i * nb:o + (i + 1) * nb] for i in range(3)]
        rh = y[o + 3 * nb:o + 3 * nb + config.axle_x_m.size]
        self._state = CarState(*corner, self._tire_load, *chassis, rh)
        self.reset()

    @property
    def matrices(self) -> tuple[NDArray[np.float64], ...]:
        """(Ad, Bd, Cy, Dy): x[k+1] = Ad x[k] + Bd u[k], outputs after the step = Cy x[k] + Dy u[k]."""
        s = self._stepper
        return s.ad, s.bd, s.cy, s.dy

    @property
    def state(self) -> NDArray[np.float64]:
        return self._stepper.x.copy()

    @property
    def output_vector(self) -> NDArray[np.float64]:
        """The present outputs in ``statespace.output_labels`` order (a view, like ``current``)."""
        return self._stepper.y

    @property
    def current(self) -> CarState:
        """The car at the present tick (views; see the module docstring)."""
        return self._state

    def reset(self, state: ArrayLike | None = None) -> None:
        """Back to trim at rest (or to ``state``); ``current`` is recomputed with zero inputs."""
        self._stepper.reset(state)
        self._stepper.output_now()
        np.add(self._state.tire_load_change_N, self.static_tire_load_N, out=self._tire_load)

    def step(self, road_m: ArrayLike, loader_force_change_N: ArrayLike,
             road_vel_mps: ArrayLike | None = None) -> CarState:
        """Hold post displacements [m], loader forces [N, down, change from trim] (and post
        velocities [m/s], for tyre damping) over the tick; return the car at its end.

        ``road_vel_mps`` is the posts' measured velocity (PostState.velocity_mps), held like the
        displacement (first order, as any held input); None is zero (no tyre-damping force from
        the road, exact only without tyre damping)."""
        self._road[:] = road_m
        self._force[:] = loader_force_change_N
        self._road_vel[:] = 0.0 if road_vel_mps is None else road_vel_mps
        self._stepper.step()
        np.add(self._state.tire_load_change_N, self.static_tire_load_N, out=self._tire_load)
        return self._state

    def simulate(self, road_m: ArrayLike, loader_force_change_N: ArrayLike | None = None,
                 road_vel_mps: ArrayLike | None = None) -> NDArray[np.float64]:
        """Vectorised twin of repeated ``step`` from the current state: (N, outputs) rows,
        the ``statespace.output_labels`` columns, then ``tire_load_N[corner]``."""
        cfg = self.config
        road = np.asarray(road_m, float).reshape(-1, cfg.n_corners)
        n, nl = road.shape[0], len(cfg.loader_names)
        force = np.zeros((n, nl)) if loader_force_change_N is None else np.broadcast_to(
            np.asarray(loader_force_change_N, float), (n, nl))
        rvel = np.zeros_like(road) if road_vel_mps is None else np.broadcast_to(np.asarray(road_vel_mps, float),
                                                                                road.shape)
        y = self._stepper.simulate(np.hstack([road, force, rvel]))
        tl = y[:, 8 * cfg.n_corners:9 * cfg.n_corners] + self.static_tire_load_N
        return np.hstack([y, tl])
