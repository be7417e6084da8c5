"""Which car a node runs, from its parameters: one rig, two shapes.

``rig``: ``quarter_car`` (the paper's corner: ``quarter_car.*``, ``wing.*``, RigParams) or
``seven_post`` (the full car: ``car.*``, CarParams; defaults: the packaged F4 car).
``aero_model``: how much aero the run has (``physics.vehicle.AERO_MODELS``: none, steady,
quasi_steady, transient). The plant, the loaders and the analysis build the same
``VehicleConfig`` from the same parameters, so every fix lands once.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from rclpy.node import Node

from aero_rig_nodes.nodes.common import NodeConfigError, ParamSpec, declare, declare_effects, declare_rig_params
from aero_rig_nodes.nodes.declarations import RIG_PARAMS, RIGS
from aero_rig_nodes.physics.errors import ParameterError
from aero_rig_nodes.physics.vehicle.config import AERO_MODELS, VehicleConfig
from aero_rig_nodes.physics.vehicle.params import CarParams

__all__ = ["RIGS", "RIG_PARAMS", "DEFAULT_CAR", "RUNTIME_CAR_KEYS", "Vehicle", "declare_vehicle",
           "car_param_specs"]

DEFAULT_CAR = "f4_single_seater"

_DAMPER = ("bump_low_speed_Nspm", "bump_high_speed_Nspm", "bump_knee_mps",
           "rebound_low_speed_Nspm", "rebound_high_speed_Nspm", "rebound_knee_mps")
# What the plant changes while it runs (``ros2 param set``): springs, bars, dampers. Masses,
# geometry and tyres are start-up only (they move the car's static equilibrium).
RUNTIME_CAR_KEYS = {
    "quarter_car": ("quarter_car.suspension_stiffness_Npm", "quarter_car.suspension_damping_Nspm"),
    "seven_post": tuple(f"car.{axle}_axle.{key}" for axle in ("front", "rear")
                        for key in ("spring_rate_Npm", "anti_roll_bar_Nmprad", *(f"damper.{d}" for d in _DAMPER))),
}


@dataclass(frozen=True)
class Vehicle:
    """The car a node runs: its config, and the models the plant and loaders step."""

    rig: str
    config: VehicleConfig
    params: Any                 # RigParams (quarter car) or CarParams (seven post)
    effects: Any = None         # truth mode: the quarter car's EffectSet, the full car's PlacedEffects (non-empty)
    aero_model: str = "transient"   # AERO_MODELS: what ``config`` was built with

    @property
    def trim_ride_height_m(self) -> np.ndarray:
        rh = self.config.trim_ride_height_m
        return rh if rh.size else np.zeros(self.config.axle_x_m.size)

    def plant(self, dt_s: float, *, nonlinear: bool = False):
        """The plant node's model: truth car, nonlinear car or the exact linear car."""
        if self.effects and self.rig == "seven_post":
            from aero_rig_nodes.physics.effects.truth_full_car import TruthFullCar

            if nonlinear:
                raise NodeConfigError("parameter nonlinear = true with car_effects_file: the truth car is the linear "
                                      "car with its effects (put the nonlinear parts in the effects file)")
            return TruthFullCar(self.config, self.effects, dt_s, self.loader_trim_N(dt_s))
        if self.effects:
            from aero_rig_nodes.physics.effects.truth_car import TruthCar

            return TruthCar(self.params, dt_s, self.effects, wing=bool(self.config.strips))
        from aero_rig_nodes.physics.vehicle import DiscreteCar, NonlinearCar  # the plant's, not every node's

        return NonlinearCar(self.config, dt_s) if nonlinear else DiscreteCar(self.config, dt_s)

    def loader(self, loader_id: int, dt_s: float, method: str = "tustin", prewarp_hz: float | None = None,
               accuracy: tuple[float, float, float] | None = None) -> LoaderModel:
        from aero_rig_nodes.physics.vehicle import LoaderModel

        return LoaderModel(loader_id, self.config, dt_s, method, prewarp_hz, accuracy=accuracy)

    def loader_trim_N(self, dt_s: float) -> np.ndarray:
        """Each loader's trim load [N]: what the static equilibrium already carries."""
        from aero_rig_nodes.physics.vehicle.loader import loader_trim_N

        return loader_trim_N(self.config, dt_s)

    def value(self, name: str) -> float:
        """The present value of one of the car's parameters (its node parameter name)."""
        if self.rig == "quarter_car":
            section, key = name.split(".", 1)
            return float(self.params.to_dict()[section][key])
        return float(next(v for n, v, _ in self.params.flat_items() if n == name))

    def changed(self, name: str, value: float) -> "Vehicle":
        """This car with one parameter changed (the core validates it: ``ParameterError`` naming
        key and value). Trim ride heights and loads are the car's, not re-solved: a spring or
        damper change on the rig keeps the platform where it was (the perch is re-set)."""
        if self.rig == "quarter_car":
            data = self.params.to_dict()
            section, key = name.split(".", 1)
            data[section][key] = value
            return _built(self.rig, type(self.params).from_dict(data), self.aero_model, self.effects)
        flat = {n: v for n, v, _ in self.params.flat_items()}
        if name not in flat:
            raise NodeConfigError(f"parameter {name}: not a parameter of the car")
        flat[name] = value
        return _built(self.rig, CarParams.from_flat(flat), self.aero_model, self.effects)


def _built(rig: str, params, model: str, effects=None) -> Vehicle:
    if rig == "quarter_car":
        config = VehicleConfig.from_rig_params(params, wing=model != "none").with_aero(model)
        return Vehicle(rig, config, params, effects, model)
    config = VehicleConfig.from_car_params(params).with_aero(model)
    if effects:
        try:
            effects.on(config)            # every corner and axle named is the car's
        except ParameterError as err:
            raise NodeConfigError(f"parameter car_effects_file: {err}") from err
    return Vehicle(rig, config, params, effects, model)


def car_param_specs(default: CarParams | None = None) -> list[ParamSpec]:
    """``car.*`` as node parameters (name, default, doc, unit, physical range)."""
    from aero_rig_nodes.nodes.common import unit_of

    car = default or CarParams.named(DEFAULT_CAR)
    specs = []
    for item in car.flat_items():
        name, value, meta = item
        rng = meta.get("range")
        low, high = (rng[0], rng[1]) if rng and all(math.isfinite(v) for v in rng[:2]) else (None, None)
        if isinstance(value, list):
            value, low, high = [float(v) for v in value], None, None
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            value = float(value)
        specs.append(ParamSpec(name, value, meta.get("doc", name), unit_of(name.rsplit(".", 1)[-1]), low, high))
    return specs


def declare_car_params(node: Node) -> CarParams:
    values = declare(node, car_param_specs())
    return CarParams.from_flat(values)


def declare_vehicle(node: Node, *, aero: bool = True, effects: bool = False) -> Vehicle:
    """Declare the rig's physics parameters on ``node`` and build its car (validated by the core)."""
    rig, model = node.settings["rig"], node.settings["aero_model"] if aero else "none"
    if rig not in RIGS:
        raise NodeConfigError(f"parameter rig = {rig!r}: must be one of {', '.join(RIGS)}")
    if model not in AERO_MODELS:
        raise NodeConfigError(f"parameter aero_model = {model!r}: must be one of {', '.join(AERO_MODELS)}")
    if rig == "quarter_car":
        if node.settings.get("car_effects_file"):
            raise NodeConfigError("parameter car_effects_file: the full car's truth mode (rig seven_post); the "
                                  "quarter car's is effects.*")
        rp = declare_rig_params(node)
        found = declare_effects(node) if effects else None
        return _built(rig, rp, model, found if found else None)
    return _built(rig, declare_car_params(node), model, _placed_effects(node.settings.get("car_effects_file", "")))


def _placed_effects(path: str):
    """The full car's truth mode: its effects file, read and validated (None without one)."""
    if not path:
        return None
    from aero_rig_nodes.physics.effects.placed import PlacedEffects

    try:
        placed = PlacedEffects.from_yaml(path)
    except ParameterError as err:
        raise NodeConfigError(f"parameter car_effects_file = {path!r}: {err}") from err
    return placed or None
