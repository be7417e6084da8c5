"""The plant node's model: exact ZOH discretisation of the linear quarter car.

``DiscreteQuarterCar`` is what the plant node steps once per tick; its
``simulate`` is the vectorised twin (same matrices, modal filtering), equal
to the streaming result to rounding (~1e-12 relative).

Tick semantics: ``step(road_m, downforce_N)`` holds both inputs over
[t_k, t_k+1), advances the state to t_k+1 and returns the corner there.
Accelerations, tire compression and tire load use the held inputs, i.e. they
are the left limits at t_k+1 (an input change at t_k+1 makes them jump).
States are deviations from static equilibrium (gravity and the steady
downforce D0 are in ``static_tire_load_N`` only).

The stepping is the vehicle core's (``vehicle.discrete.ZohStepper``, the same exact-ZOH
stepper as the full car's ``DiscreteCar``), on the quarter car that ``quarter_car``
takes from the vehicle core; the static tyre load is the vehicle's static equilibrium.
"""

from __future__ import annotations


import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .aero import TimeDomainModel
from .errors import ParameterError
from .modal import ModalSimulator, discretise_exact
from .params import RigParams
from .quarter_car import CORNER_FIELDS, OUTPUTS, SPRUNG_VEL, CornerState, mechanical_ss, quarter_car_ss
from .vehicle.config import VehicleConfig
from .vehicle.statics import static_tire_load_N as car_static_tire_load_N
from .vehicle.discrete import ZohStepper

__all__ = ["CornerState", "CORNER_FIELDS", "DiscreteQuarterCar", "OfflineSimulator"]

def _check_dt(dt_s: float) -> float:
    if not (np.isfinite(dt_s) and dt_s > 0):
        raise ParameterError(f"dt_s = {dt_s!r}: must be > 0")
    return float(dt_s)


class DiscreteQuarterCar:
    """Streaming exact-ZOH quarter car: inputs road [m] and downforce [N, down]."""

    def __init__(self, sysc: control.StateSpace, dt_s: float, static_tire_load_N: float = 0.0) -> None:
        """From a continuous plant whose first outputs are ``OUTPUTS`` (e.g. ``mechanical_ss``)."""
        self.dt_s, self.static_tire_load_N = _check_dt(dt_s), float(static_tire_load_N)
        self.sysc = sysc
        c, d = np.asarray(sysc.C, float)[:len(OUTPUTS)], np.asarray(sysc.D, float)[:len(OUTPUTS)]
        self._stepper = ZohStepper(sysc.A, sysc.B, c, d, self.dt_s)
        self._u = self._stepper.u

    @classmethod
    def from_params(cls, rig: RigParams, dt_s: float, *, with_wing_mass: bool = True,
                    internal_aero: TimeDomainModel | None = None) -> "DiscreteQuarterCar":
        """The node's plant. Default: added mass m_a in the sprung mass, circulatory
        force from outside on ``downforce_N``. ``internal_aero`` closes the aero loop
        inside the continuous model instead (no loop delay; for offline use)."""
        qc, wing = rig.quarter_car, rig.wing
        if internal_aero is not None:
            sysc = quarter_car_ss(qc, wing, internal_aero)
        else:
            sysc = mechanical_ss(qc, wing if with_wing_mass else None)
        # Without the wing there is no steady downforce in the static tyre load either.
        wing_on = internal_aero is not None or with_wing_mass
        static = car_static_tire_load_N(VehicleConfig.from_rig_params(rig, wing=wing_on))[0]
        return cls(sysc, dt_s, float(static))

    @property
    def matrices(self) -> tuple[NDArray[np.float64], ...]:
        """(Ad, Bd, Cy, Dy): x[k+1] = Ad x[k] + Bd u[k], corner after step = Cy x[k] + Dy u[k]."""
        s = self._stepper
        return s.ad, s.bd, s.cy, s.dy

    @property
    def state(self) -> NDArray[np.float64]:
        return self._stepper.x.copy()

    @property
    def sprung_velocity_mps(self) -> float:
        """Heave velocity at the current instant (what the plant sends to the aero node)."""
        return float(self._stepper.x[SPRUNG_VEL])

    def reset(self, state: ArrayLike | None = None) -> None:
        self._stepper.reset(state)

    def step(self, road_m: float, downforce_N: float = 0.0) -> CornerState:
        """Advance one tick with inputs held; return the corner at the end of the tick."""
        u = self._u
        u[0], u[1] = road_m, downforce_N
        y = self._stepper.step().tolist()
        return CornerState(*y, y[-1] + self.static_tire_load_N)

    def simulate(self, road_m: ArrayLike, downforce_N: ArrayLike | None = None) -> NDArray[np.float64]:
        """Vectorised twin of repeated ``step`` from the current state (which is not changed).

        Returns (N, len(CORNER_FIELDS)); row k equals the k-th ``step`` result.
        """
        road = np.asarray(road_m, float)
        force = (np.zeros_like(road) if downforce_N is None
                 else np.broadcast_to(np.asarray(downforce_N, float), road.shape))
        y = self._stepper.simulate(np.column_stack([road, force]))
        return np.column_stack([y, y[:, -1] + self.static_tire_load_N])


class OfflineSimulator:
    """Quarter car with aero closed inside, exact ZOH at ``dt_s``, run modally (no Python loop).

    For long offline runs (an hour at 1 kHz in well under a second) and as the
    no-loop-delay reference. ``model=None`` simulates the car without aero;
    ``outputs`` picks a subset of the model outputs.
    """

    def __init__(self, rig: RigParams, dt_s: float, *, model: TimeDomainModel | None = "jones_low_k",
                 outputs: tuple[str, ...] | None = None) -> None:
        self.dt_s = _check_dt(dt_s)
        self.sysc = quarter_car_ss(rig.quarter_car, rig.wing if model else None, model or "jones_low_k")
        labels = list(self.sysc.output_labels)
        self.outputs = tuple(labels if outputs is None else outputs)
        rows = [labels.index(name) for name in self.outputs]
        ad, bd, _ = discretise_exact(self.sysc.A, self.sysc.B, self.dt_s, "zoh")
        c, d = np.asarray(self.sysc.C)[rows], np.asarray(self.sysc.D)[rows]
        self._sim = ModalSimulator(ad, bd, c, d)
        self._sim_road = ModalSimulator(ad, bd[:, :1], c, d[:, :1])  # no force input: half the work

    def run(self, road_m: ArrayLike, downforce_N: ArrayLike | None = None) -> NDArray[np.float64]:
        """Outputs (N, len(outputs)) at t_k = k dt (y = C x[k] + D u[k]), from rest."""
        road = np.asarray(road_m, float)
        if downforce_N is None:
            return self._sim_road.run(road)
        return self._sim.run(np.column_stack([road, np.broadcast_to(np.asarray(downforce_N, float), road.shape)]))
