"""A 7-post rig bag's record in the 7-post measured-data contract (``analysis.measured_car``).

What the bag holds (``record.CarRecord``) and what the contract asks differ in three ways,
each converted here:

* the zero: the plant's states are deviations from its trim equilibrium (the car under the
  loaders' trim loads); the contract's zero is the car under gravity alone. Every position
  and load channel gets the static response of the linear car to the trim loads (damper
  compression, tyre load change, ride-height change), computed from the run's car;
* the loaders: the contract's loader forces are all the aero on a car in still air; the
  rig's plant carries the wings' apparent mass as mass, so the loader columns are the
  loaders' ``total_N`` (delivered + the apparent-mass part, positive down, mean included):
  driven by them, the still-air car is the rig's car (the apparent-mass part then acts
  held over each tick, not at every instant: 0.04 % of the F4's body mass, 0.16 % of its
  pitch inertia);
* the sampling: the plant's tyre loads, accelerations and ride heights at t_k are its left
  limits, taken with the posts held over the tick before; the record says so
  (``meta["outputs_at"] = "previous"``), and the model then takes them the same way. The
  posts' velocities (the tyres' damping) come from PostState, as the plant held them.

Channels the bag does not hold (the hubs' accelerations) are left out.
"""
from __future__ import annotations

import numpy as np

from aero_rig_nodes.physics.vehicle.config import VehicleConfig
from aero_rig_nodes.physics.vehicle.loader import loader_trim_N
from aero_rig_nodes.physics.vehicle.statics import trim_outputs

from ..measured import MeasuredRecord
from ..measured_car import CORNERS, LOADERS, validate_car
from .record import CarRecord

__all__ = ["contract_from_car_record", "plant_car"]


def plant_car(config: VehicleConfig, meta: dict) -> VehicleConfig:
    """The car a rig bag's plant ran, from its file's ``config`` and the bag's ``meta``: the run's
    aero model, and the linear car when the plant ran it (its ``nonlinear`` parameter false:
    the file's ``nonlinear`` switches say which parts a nonlinear plant has, not that it ran
    them); a bag that does not say keeps the file's."""
    config = config.with_aero(str(meta.get("aero_model") or "transient"))
    return config.with_(nonlinear=()) if meta.get("plant_nonlinear") is False else config


def contract_from_car_record(rec: CarRecord, config: VehicleConfig) -> MeasuredRecord:
    """The bag's record as a 7-post contract record (module docstring). ``config``: the car the
    nodes ran (``VehicleConfig.with_aero`` of the run's aero model)."""
    offsets = trim_outputs(config, loader_trim_N(config, rec.dt_s))
    names = config.corner_names
    channels: dict[str, np.ndarray] = {}
    for i, c in enumerate(CORNERS):
        name = names[i]
        channels[f"post_{c}_m"] = rec.road_m[:, i]
        if rec.post_velocity_mps is not None:
            channels[f"post_vel_{c}_mps"] = rec.post_velocity_mps[:, i]
        channels[f"damper_{c}_m"] = (rec.corners["suspension_compression_m"][:, i]
                                     + offsets[f"suspension_compression_m[{name}]"])
        channels[f"tire_load_{c}_N"] = rec.corners["tire_load_change_N"][:, i] + offsets[f"tire_load_change_N[{name}]"]
        # The plant's body point above the wheel (a chassis that twists moves it apart from the
        # rigid body's heave, pitch and roll).
        channels[f"body_acc_{c}_mps2"] = rec.corners["sprung_acc_mps2"][:, i]
    for a, axle in enumerate(config.axle_names):
        channels[f"{axle}_ride_height_m"] = (rec.chassis[f"{axle}_ride_height_m"] - config.trim_ride_height_m[a]
                                             + offsets[f"ride_height_change_m[{axle}]"])
    if rec.aero is not None:
        for j, name in enumerate(LOADERS):
            channels[name] = rec.aero["total_N"][:, j]
    meta = {**rec.meta, "outputs_at": "previous", "from": "rig bag (analysis.car.contract)"}
    return validate_car(rec.time_s - rec.time_s[0], channels, rec.source, meta=meta)
