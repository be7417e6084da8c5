"""The whole car against a 7-post record: the model's channels and the residual per channel.

The first step of the whole-car discrepancy loop: a record in the 7-post contract
(``analysis.measured_car``) drives the car (``physics.effects.on_car``: the nominal car
of a params file, with effects placed at its corners or none) with the record's posts
and, when it has them, its loaders' measured forces; every output channel of the record
is then set against the car's, as the residual the loop has to explain.

Stated choices:
* the car starts at its static equilibrium under the record's first inputs (``start=
  "static"``): a DAQ record begins on a car already sagged under its loaders;
* a record with ``speed_mps`` and no loader forces runs the car's nominal aero model from the
  speed (``measured_car.car_inputs``: the aero closed inside the car, at the car file's trim
  speed); a record with neither is a 4-post test in still air (no aero at all).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from aero_rig_nodes.physics.effects.on_car import CarEffect, CarEffectSimulator, run_together
from aero_rig_nodes.physics.vehicle.config import VehicleConfig

from ..measured import MeasuredRecord
from ..measured_car import CarInputs, car_inputs, model_outputs

__all__ = ["ChannelResidual", "predict_car", "run_on", "run_all_on", "channel_residuals"]


@dataclass(frozen=True)
class ChannelResidual:
    """One channel: the record's RMS about its mean, the residual's RMS and their ratio."""

    channel: str
    measured_rms: float
    residual_rms: float

    @property
    def relative(self) -> float:
        return self.residual_rms / self.measured_rms if self.measured_rms > 0 else float("inf")


def predict_car(record: MeasuredRecord, config: VehicleConfig, effects: Sequence[CarEffect] = (), *,
                substeps: int | None = None) -> dict[str, NDArray[np.float64]]:
    """The car's value of every output channel of ``record`` (the record's channel names)."""
    inputs = car_inputs(record, config)
    outputs = model_outputs(record, config)
    result = run_on(CarEffectSimulator(config, effects, record.dt_s, substeps=substeps, aero=inputs.aero), inputs)
    return {channel: result[label] for channel, label in outputs.items()}


def run_on(sim: CarEffectSimulator, inputs: CarInputs, upto: int | None = None, variants=None):
    """``sim`` driven as the record was (module docstring): its posts, post velocities and
    loader forces (the first ``upto`` samples), from the static start, outputs taken as the
    record took them; with ``variants``, the batch of ``CarEffectSimulator.run_variants``."""
    vel, loads = inputs.road_vel_mps, inputs.loader_force_N
    args = (inputs.road_m[:upto], None if loads is None else loads[:upto])
    kw = dict(start="static", road_vel_mps=None if vel is None else vel[:upto], outputs_at=inputs.outputs_at)
    return sim.run(*args, **kw) if variants is None else sim.run_variants(*args, variants, **kw)


def run_all_on(sims: Sequence[CarEffectSimulator], inputs: CarInputs, upto: int | None = None,
               loads: Sequence[NDArray[np.float64]] | None = None):
    """``run_on`` of every simulator (with ``loads``: each driven by its own loader forces instead
    of the record's), the cars that hold forces stepped together (``on_car.run_together``)."""
    vel, own = inputs.road_vel_mps, inputs.loader_force_N
    per_run = [own] * len(sims) if loads is None else list(loads)
    runs = [(sim, None if f is None else f[:upto]) for sim, f in zip(sims, per_run)]
    return run_together(runs, inputs.road_m[:upto], start="static", road_vel_mps=None if vel is None else vel[:upto],
                        outputs_at=inputs.outputs_at)


def channel_residuals(record: MeasuredRecord, predicted: dict[str, NDArray[np.float64]]) -> list[ChannelResidual]:
    """Per channel, the RMS of the record (about its mean) and of record minus model."""
    out = []
    for channel, model in predicted.items():
        measured = record[channel]
        out.append(ChannelResidual(channel, float(np.std(measured)), float(np.sqrt(np.mean((measured - model) ** 2)))))
    return out
