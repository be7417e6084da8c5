"""The quarter car with undeclared effects (``effects.TruthQuarterCar``) behind ``DiscreteCar``'s face.

The plant node steps one kind of model: ``step(road_m[n], loader_force_change_N[n_l],
road_vel_mps) -> CarState`` and reads ``current``. The truth car (a real car on the rig:
bump stops, friction... that the nominal model lacks) is a quarter car with its own
integrator; this adapter gives it that interface, with one-element arrays. Its
``aero_extra_N`` is the aero force its effects added in the last step (ground effect),
which the plant reports as applied.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..params import RigParams
from ..vehicle.config import VehicleConfig
from ..vehicle.discrete import CarState
from .effect_set import EffectSet
from .simulate import TruthQuarterCar

__all__ = ["TruthCar"]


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
