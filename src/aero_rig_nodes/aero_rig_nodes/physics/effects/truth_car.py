"""The quarter car with undeclared effects, streaming: ``TruthQuarterCar`` (the offline
simulator's twin, tick by tick), and ``TruthCar``, the same behind ``DiscreteCar``'s face.

The plant node steps one kind of model: ``step(road_m[n], loader_force_change_N[n_l],
road_vel_mps) -> CarState`` and reads ``current``. The truth car (a real car on the rig:
bump stops, friction... that the nominal model lacks) is a quarter car with its own
integrator; this adapter gives it that interface, with one-element arrays. Its
``aero_extra_N`` is the aero force its effects added in the last step (ground effect),
which the plant reports as applied.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..aero import TimeDomainModel, added_mass_kg
from ..errors import ParameterError
from ..params import RigParams
from ..quarter_car import OUTPUTS, SPRUNG_VEL, CornerState
from ..response import static_tire_load_N
from .stiction import Contacts
from ..vehicle.config import VehicleConfig
from ..vehicle.discrete import CarState
from .base import FORCE_FIELDS, Signals
from .effect_set import EffectSet
from .lti import MODEL_OUTPUTS, AeroMode
from .simulate import EffectSimulator

__all__ = ["TruthQuarterCar", "TruthCar"]


class TruthQuarterCar:
    """Streaming quarter car with effects: ``DiscreteQuarterCar``'s interface and tick semantics.

    ``step(road_m, downforce_N)`` holds road and downforce over [t_k, t_k+1) (the
    nonlinear forces held per sub-step from the state at its start) and returns the
    ``CornerState`` at t_k+1 (accelerations and tyre load are left limits). Default
    ``aero="external"``: added mass in the sprung mass, ``downforce_N`` from the aero
    node (through ``aero_lag`` when that effect is on; ``ground_effect`` adds its force
    here). ``last_forces`` holds the effect forces of the last step (FORCE_FIELDS order),
    ``last_aero_extra_N`` the aero force the effects added (for ``aero_force_applied_n``).
    Rows equal ``EffectSimulator(..., aero="external").run`` shifted by one sample.
    """

    def __init__(self, rig: RigParams, effects: EffectSet | None, dt_s: float, *, aero: AeroMode = "external",
                 model: TimeDomainModel = "jones_low_k", substeps: int | None = None) -> None:
        if aero == "sampled":
            raise ParameterError("TruthQuarterCar: aero = 'sampled' is the offline twin of the node loop; "
                                 "the streaming car takes the loader's force with aero = 'external'")
        self._sim = EffectSimulator(rig, effects, dt_s, aero=aero, model=model, substeps=substeps)
        # Stick-slip contacts: solved over each sub-step from the full state (``stiction.Contacts``).
        n = self._sim._ad.shape[0]
        self._contacts = Contacts(self._sim._nonlinear, {f: n + 2 + i for i, f in enumerate(FORCE_FIELDS)})
        if self._contacts:
            self._contact_rows, self._contact_gains = self._contacts.velocity_map(
                np.hstack([self._sim._ad, self._sim._bd]))
        self.rig, self.effects, self.dt_s = rig, self._sim.effects, self._sim.dt_s
        self.static_tire_load_N = static_tire_load_N(rig, with_downforce=aero != "none")
        self._ad, self._bd = self._sim._ad, self._sim._bd
        self._c, self._d = self._sim._c, self._sim._d
        self._ns = self._sim.substeps if self._sim._nonlinear else 1
        n = self._ad.shape[0]
        self._x = np.zeros(n)
        self._u = np.zeros(self._bd.shape[1])
        self._last_road = 0.0
        self._aero_row = MODEL_OUTPUTS.index("aero_force_N")
        self.last_forces = np.zeros(len(FORCE_FIELDS))
        self.last_aero_extra_N = 0.0

    @classmethod
    def from_params(cls, rig: RigParams, dt_s: float, effects: EffectSet | None = None, *,
                    with_wing_mass: bool = True) -> "TruthQuarterCar":
        """The plant node's truth car (aero from outside; ``with_wing_mass=False``: no wing at all)."""
        return cls(rig, effects, dt_s, aero="external" if with_wing_mass else "none")

    @property
    def state(self) -> NDArray[np.float64]:
        return self._x.copy()

    @property
    def sprung_velocity_mps(self) -> float:
        return float(self._x[SPRUNG_VEL])

    def reset(self, state: ArrayLike | None = None) -> None:
        self._x[:] = 0.0 if state is None else np.asarray(state, float)
        self._last_road = 0.0
        self._contacts.reset()

    def step(self, road_m: float, downforce_N: float = 0.0) -> CornerState:
        u = self._u
        u[:] = 0.0
        u[0], u[1] = road_m, (road_m - self._last_road) / self.dt_s
        if u.size > 7:
            u[7] = downforce_N
        self._last_road = road_m
        x = self._x
        for _ in range(self._ns):
            u[2:7] = self._effect_forces(x, road_m, u[1])
            if self._contacts:
                v_free = (self._contact_rows @ np.concatenate([x, u])).tolist()
                for col, f in zip(self._contacts.columns, self._contacts.solve(v_free, self._contact_gains)):
                    u[col - x.size] += f  # the contacts' columns index [x; u]
            x = self._ad @ x + self._bd @ u
        self._x = x
        self.last_forces = u[2:7].copy()
        y = self._c @ x + self._d @ u
        if self._sim.aero == "external":  # aero force the effects add to the loader's (ground effect, lag)
            m_a = added_mass_kg(self.rig.wing)
            self.last_aero_extra_N = float(y[self._aero_row] - u[7] - m_a * y[OUTPUTS.index("sprung_acc_mps2")])
        vals = y[:len(OUTPUTS)].tolist()
        return CornerState(*vals, vals[-1] + self.static_tire_load_N)

    def _effect_forces(self, x: NDArray[np.float64], road: float, road_vel: float) -> NDArray[np.float64]:
        f = np.zeros(len(FORCE_FIELDS))
        if not self._sim._nonlinear:
            return f
        sig = Signals(x[0], x[1], x[2], x[3], road, road_vel)
        for effect, p in self._sim._nonlinear:
            if not effect.stick_slip:  # the contacts are solved in ``step``
                f += np.asarray(effect.force(sig, p), float)
        return f


class TruthCar:
    """``TruthQuarterCar`` stepped like a one-corner ``DiscreteCar``."""

    def __init__(self, rig: RigParams, dt_s: float, effects: EffectSet, *, wing: bool = True) -> None:
        self._car = TruthQuarterCar.from_params(rig, dt_s, effects, with_wing_mass=wing)
        self.config = VehicleConfig.from_rig_params(rig, wing=wing)
        self.dt_s = dt_s
        self.static_tire_load_N = np.array([self._car.static_tire_load_N])
        self._state = _one_corner_state()
        np.copyto(self._state.tire_load_N, self.static_tire_load_N)

    @property
    def current(self) -> CarState:
        return self._state

    @property
    def aero_extra_N(self) -> float:
        return float(self._car.last_aero_extra_N)

    def step(self, road_m: ArrayLike, loader_force_change_N: ArrayLike, road_vel_mps: ArrayLike | None = None
             ) -> CarState:
        c = self._car.step(float(np.asarray(road_m)[0]), float(np.asarray(loader_force_change_N)[0]))
        s = self._state
        for name in ("sprung_disp_m", "unsprung_disp_m", "sprung_vel_mps", "unsprung_vel_mps", "sprung_acc_mps2",
                     "unsprung_acc_mps2", "suspension_compression_m", "tire_compression_m", "tire_load_change_N",
                     "tire_load_N"):
            getattr(s, name)[0] = getattr(c, name)
        s.chassis_disp[0], s.chassis_vel[0], s.chassis_acc[0] = c.sprung_disp_m, c.sprung_vel_mps, c.sprung_acc_mps2
        s.ride_height_change_m[0] = c.sprung_disp_m - float(np.asarray(road_m)[0])
        return s


def _one_corner_state() -> CarState:
    return CarState(*(np.zeros(1) for _ in CarState._fields))
