"""The 7-post measured-data contract: a whole-car record from a rig's DAQ (or a rig bag) as arrays.

One row per sample at a constant rate, a header row, comma separated, SI units (README,
"Measured data"):

    inputs, required:  time_s, post_fl_m, post_fr_m, post_rl_m, post_rr_m
                       (post displacements, up positive)
    inputs, optional:  loader_fl_N, loader_fr_N, loader_rear_N (the loaders' measured forces
                       on the body, positive down, mean included; all three or none),
                       speed_mps, post_vel_<c>_mps (the posts' measured velocity, all four or
                       none: a rig's posts report it; without, the model takes the samples'
                       backward difference for the tyres' damping)
    outputs, any subset with at least one per corner:
                       damper_<c>_m       wheel-travel compression (unsprung minus sprung at
                                          the wheel, compression positive)
                       tire_load_<c>_N    contact-patch load change from the zero, more load positive
                       hub_acc_<c>_mps2   vertical wheel (hub) acceleration
                       body_acc_<c>_mps2  vertical body acceleration above the wheel
                       front_ride_height_m, rear_ride_height_m
                                          change of body height above the mean of that
                                          axle's posts, at the axle centre, up positive

The zero: the car's static equilibrium under gravity with no loader force and the posts at
zero (so a static sag under the loaders' mean force is evidence, as in the one-corner
contract). On the rig the car sits in still air: the loaders' measured forces are all the
aero there is. A record with ``speed_mps`` and no loader forces is driven by the car's nominal
aero model instead (the wings and the map, closed inside the car, at the car's trim speed: a
speed other than the car file's is refused by name, ``SPEED_TOLERANCE``); with neither, a
4-post test in still air (no aero at all).

Each channel maps to an output of the car's state space (``model_outputs``) and the inputs
to the car's post and loader columns (``car_inputs``), in the car's own corner and loader
order; everything wrong with a file is a ``MeasuredDataError`` naming the file and the
problem, and nothing is repaired.
"""
from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..physics.vehicle.config import VehicleConfig
from .measured import MeasuredDataError, MeasuredRecord, check_samples, read_table

__all__ = ["CORNERS", "POSTS", "POST_VELOCITIES", "LOADERS", "CarInputs", "OUTPUT_CHANNELS", "load_car_csv", "validate_car", "car_inputs",
           "model_outputs", "write_car_csv", "DAQ_NOISE", "with_daq_noise"]

CORNERS = ("fl", "fr", "rl", "rr")
AXLES = ("front", "rear")
POSTS = tuple(f"post_{c}_m" for c in CORNERS)
POST_VELOCITIES = tuple(f"post_vel_{c}_mps" for c in CORNERS)
LOADERS = ("loader_fl_N", "loader_fr_N", "loader_rear_N")
# Per-corner output channel -> the car's output field (``vehicle.statespace.CORNER_FIELDS``).
_CORNER_OUTPUTS = {"damper_{c}_m": "suspension_compression_m", "tire_load_{c}_N": "tire_load_change_N",
                   "hub_acc_{c}_mps2": "unsprung_acc_mps2", "body_acc_{c}_mps2": "sprung_acc_mps2"}
OUTPUT_CHANNELS = tuple(p.format(c=c) for p in _CORNER_OUTPUTS for c in CORNERS) + tuple(
    f"{a}_ride_height_m" for a in AXLES)
ALLOWED = ("time_s",) + POSTS + LOADERS + ("speed_mps",) + POST_VELOCITIES + OUTPUT_CHANNELS
# Physical bounds (|value| <=): beyond them a cell is a unit slip or garbage, not a measurement.
_BOUND_BY_UNIT = {"m": 1.0, "N": 1e6, "mps2": 1e4, "mps": 150.0}


def _unit(name: str) -> str:
    return name.rsplit("_", 1)[1]


BOUNDS = {name: _BOUND_BY_UNIT[_unit(name)] for name in ALLOWED[1:]}
UNITS = {name: {"mps2": "m/s^2", "mps": "m/s"}.get(_unit(name), _unit(name)) for name in ALLOWED[1:]}


def validate_car(time_s: np.ndarray, channels: dict[str, np.ndarray], source: str, *,
                 meta: dict[str, object] | None = None) -> MeasuredRecord:
    """Check a whole-car record against the contract; return it or raise MeasuredDataError."""
    missing = [c for c in POSTS if c not in channels]
    if missing:
        raise MeasuredDataError(f"{source}: missing required column(s): {', '.join(missing)}")
    unknown = [c for c in channels if c not in ALLOWED]
    if unknown:
        raise MeasuredDataError(f"{source}: unknown channel(s) {', '.join(unknown)}; allowed: {', '.join(ALLOWED[1:])}")
    for group, what in ((LOADERS, "loader forces"), (POST_VELOCITIES, "post velocities")):
        given = [c for c in group if c in channels]
        if given and len(given) != len(group):
            raise MeasuredDataError(f"{source}: {what} {', '.join(given)} without "
                                    f"{', '.join(c for c in group if c not in channels)}: all {len(group)} or none")
    blind = [c for c in CORNERS if not any(p.format(c=c) in channels for p in _CORNER_OUTPUTS)]
    if blind:
        raise MeasuredDataError(f"{source}: no output channel at corner(s) {', '.join(blind)} (need at least one "
                                f"of {', '.join(p.format(c=blind[0]) for p in _CORNER_OUTPUTS)} per corner)")
    check_samples(time_s, channels, source, BOUNDS, UNITS)
    return MeasuredRecord(time_s, channels, source, dict(meta or {}))


def load_car_csv(path: str | Path) -> MeasuredRecord:
    """Read a 7-post CSV that follows the contract."""
    time_s, columns = read_table(path, ALLOWED)
    return validate_car(time_s, columns, str(path))


def write_car_csv(record: MeasuredRecord, path: str | Path) -> None:
    """Write a whole-car record in the contract's format (full float precision)."""
    names = [n for n in ALLOWED[1:] if record.has(n)]
    table = np.column_stack([record.time_s] + [record.channels[n] for n in names])
    np.savetxt(path, table, delimiter=",", header=",".join(["time_s"] + names), comments="", fmt="%.17g")


# A 7-post rig DAQ's white noise by channel unit (assumed, typical of the transducers: wheel
# travel and ride heights 20 um from potentiometers and lasers, tyre and loader loads 3 N from
# load cells, accelerations 0.05 m/s^2). An emulated rig's bag is exact: read through these,
# its record is held to a real rig's standard of evidence.
DAQ_NOISE = {"m": 20e-6, "N": 3.0, "mps2": 0.05}


def with_daq_noise(record: MeasuredRecord, seed: int, levels: dict[str, float] = DAQ_NOISE) -> MeasuredRecord:
    """The record as a DAQ reads it: seeded white noise on every output and loader channel at
    ``levels`` (by unit); the posts' displacements and velocities are left exact (the rig's
    own servo feedback, as the model is driven by them)."""
    rng = np.random.default_rng(seed)
    noisy = {}
    for name, values in record.channels.items():
        unit = _unit(name)
        noisy[name] = values + levels[unit] * rng.standard_normal(values.size) if (
            name in OUTPUT_CHANNELS or name in LOADERS) else values
    meta = {**record.meta, "daq_noise": {**levels, "seed": seed}}
    return MeasuredRecord(record.time_s, noisy, record.source, meta)


def _car_corner(config: VehicleConfig, corner: str) -> str:
    """The car's name of a contract corner (the car's names are matched case-blind: FL = fl)."""
    for name in config.corner_names:
        if name.lower() == corner:
            return name
    raise MeasuredDataError(f"the car {config.name!r} has no corner {corner!r} (its corners: "
                            f"{', '.join(config.corner_names)}); a 7-post record needs fl, fr, rl, rr")


def model_outputs(record: MeasuredRecord, config: VehicleConfig) -> dict[str, str]:
    """Each output channel of the record -> the car's output label (``plant_lti`` outputs)."""
    out = {}
    for pattern, field in _CORNER_OUTPUTS.items():
        for c in CORNERS:
            if record.has(pattern.format(c=c)):
                out[pattern.format(c=c)] = f"{field}[{_car_corner(config, c)}]"
    for axle in AXLES:
        if record.has(f"{axle}_ride_height_m"):
            if axle not in config.axle_names:
                raise MeasuredDataError(f"the car {config.name!r} has no axle {axle!r} (its axles: "
                                        f"{', '.join(config.axle_names)})")
            out[f"{axle}_ride_height_m"] = f"ride_height_change_m[{axle}]"
    return out


class CarInputs(NamedTuple):
    road_m: np.ndarray                          # (N, n_corners), the car's corner order
    loader_force_N: np.ndarray | None           # (N, 3), the car's loader order; None: no loaders
    road_vel_mps: np.ndarray | None             # (N, n_corners); None: not measured
    outputs_at: str                             # "sample" (a DAQ's) or "previous" (a rig plant's left limits)
    aero: str = "none"                          # AERO_FROM_SPEED: the nominal aero model closed inside (speed only)


AERO_FROM_SPEED = "transient"   # the car's aero model a record with the speed and no loader forces runs
# A record's speed within this share of the car's trim speed is that speed: the aero model's
# map and its trim downforce are the car file's at its air_speed_mps (a rig run at one speed).
SPEED_TOLERANCE = 0.005


def _aero_from_speed(record: MeasuredRecord, config: VehicleConfig) -> np.ndarray:
    """Loader inputs of a record with ``speed_mps`` and no loader forces: the constant inputs that
    hold the car with its nominal aero closed inside at its trim (``aero_car_trim_input_N``);
    the speed must be the car's trim speed throughout (``SPEED_TOLERANCE``)."""
    from ..physics.vehicle.statics import aero_car_trim_input_N

    if not np.any(config.trim_downforce_N):
        raise MeasuredDataError(f"{record.source}: speed_mps without loader forces, but the car {config.name!r} "
                                "has no aero model to run from it (no trim downforce)")
    speed, trim = record["speed_mps"], config.air_speed_mps
    if float(np.max(np.abs(speed - trim))) > SPEED_TOLERANCE * trim:
        raise MeasuredDataError(
            f"{record.source}: speed_mps from {speed.min():.3f} to {speed.max():.3f} m/s; the car {config.name!r} "
            f"is trimmed at {trim:g} m/s (its file's aero.air_speed_mps) and the aero model runs at that speed "
            f"only (within {100 * SPEED_TOLERANCE:g} %): give the car file at the record's speed, or the loaders' forces")
    return np.tile(aero_car_trim_input_N(config, AERO_FROM_SPEED), (len(record), 1))


def car_inputs(record: MeasuredRecord, config: VehicleConfig) -> CarInputs:
    """The posts, the loaders' forces and the posts' velocities in the car's order, and when
    the outputs were taken (``record.meta["outputs_at"]``: a rig bag's record says "previous").
    Without loader forces but with ``speed_mps``, the nominal aero model runs from the speed
    (``aero`` ``AERO_FROM_SPEED``: the car with its aero closed inside, held at trim by constant inputs).

    The contract's loaders are the 7-post rig's: front left, front right, rear (on the centre
    line); the car's loaders are matched by their places (left, right, centre)."""
    road = np.zeros((len(record), config.n_corners))
    vel = np.zeros((len(record), config.n_corners)) if record.has(POST_VELOCITIES[0]) else None
    for c in CORNERS:
        i = config.corner_names.index(_car_corner(config, c))
        road[:, i] = record[f"post_{c}_m"]
        if vel is not None:
            vel[:, i] = record[f"post_vel_{c}_mps"]
    outputs_at = str(record.meta.get("outputs_at", "sample"))
    if not record.has(LOADERS[0]):
        if record.has("speed_mps"):
            return CarInputs(road, _aero_from_speed(record, config), vel, outputs_at, AERO_FROM_SPEED)
        return CarInputs(road, None, vel, outputs_at)
    if len(config.loader_names) != 3:
        raise MeasuredDataError(f"the car {config.name!r} has {len(config.loader_names)} loader(s): a 7-post "
                                "record's three loader forces need a car with three")
    front = np.argsort(-config.loader_x_m, kind="stable")[:2]
    left, right = sorted(front, key=lambda i: -config.loader_y_m[i])
    rear = next(i for i in range(3) if i not in (left, right))
    loads = np.zeros((len(record), 3))
    loads[:, left], loads[:, right], loads[:, rear] = (record[name] for name in LOADERS)
    return CarInputs(road, loads, vel, outputs_at)
