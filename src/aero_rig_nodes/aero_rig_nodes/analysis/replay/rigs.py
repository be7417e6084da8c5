"""Rigs a replay can run on without ROS: the core's tick loop, and the channels of a rig bag.

``OfflineRig`` runs a drive through ``vehicle.track.run_rig_loop``, the plant and loaders
stepped exactly as the node graph steps them (ideal posts): for tests of the iteration
itself and quick studies; the report says the runs were offline. ``channels_from_bag_arrays``
turns a rig bag's corner, chassis and aero-load messages into the same channels, row k
the car at tick k, so a replay through the node graph (``apps.replay_rig``) reads its
bags with it.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from aero_rig_nodes.physics.rigtest.drive_file import DriveFile
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig
from aero_rig_nodes.physics.vehicle.track import (CHANNEL_KINDS, corner_channel, loader_channel, motion_ratios,
                                                   run_rig_loop)

from ..errors import BagDataError
from .iterate import RigRun

__all__ = ["OfflineRig", "channels_from_bag_arrays", "motion_ratios"]

class OfflineRig:
    """The car ``params`` on the core's loop (linear, or ``nonlinear`` with its curves and bump stops)."""

    def __init__(self, params: CarParams, *, nonlinear: bool = False) -> None:
        self.params, self.nonlinear = params, nonlinear
        self.config = VehicleConfig.from_car_params(params)
        self.description = f"offline core loop ({'nonlinear' if nonlinear else 'linear'} car, ideal posts)"
        self.runs = 0

    def run(self, drive: DriveFile, folder: Path, label: str) -> RigRun:
        self.runs += 1
        dt = float(np.median(np.diff(drive.time_s)))
        channels = run_rig_loop(self.config, drive.posts_m, drive.speed_mps, drive.ax_mps2, drive.ay_mps2,
                                motion_ratios(self.params), nonlinear=self.nonlinear, dt_s=dt)
        return RigRun(channels)


def _by_seq(array: np.ndarray, n: int, source: str, topic: str, key: str | None = None, value=None) -> np.ndarray:
    rows = array if key is None else array[array[key] == value]
    rows = rows[np.argsort(rows["seq"], kind="stable")]
    if rows.size < n or not np.array_equal(rows["seq"][:n], np.arange(n)):
        raise BagDataError(f"{source}: {topic}{'' if key is None else f' {key} {value}'} holds ticks "
                           f"{rows['seq'][:1].tolist()}..{rows['seq'][-1:].tolist()} ({rows.size}); the replay "
                           f"needs 0..{n - 1} without gaps")
    return rows[:n]


def channels_from_bag_arrays(arrays: Mapping[str, np.ndarray], n: int, params: CarParams, source: str
                             ) -> dict[str, NDArray[np.float64]]:
    """The replay channels of ticks 0..n-1 from {topic: structured array} of a 7-post rig bag."""
    arrays = {t if t.startswith("/") else f"/{t}": a for t, a in arrays.items()}
    for topic in ("/corner_state", "/chassis_state"):
        if topic not in arrays:
            raise BagDataError(f"{source}: no {topic} messages")
    config = VehicleConfig.from_car_params(params)
    mr = motion_ratios(params)
    out: dict[str, NDArray[np.float64]] = {}
    for c, name in enumerate(config.corner_names):
        rows = _by_seq(arrays["/corner_state"], n, source, "/corner_state", "corner", c)
        for kind in CHANNEL_KINDS:
            values = np.asarray(rows[CHANNEL_KINDS[kind][0]], float)   # CornerState has the loop's field names
            out[corner_channel(kind, name)] = values * mr[c] if kind == "damper" else values
        out[corner_channel("tire_load", name)] = np.asarray(rows["tire_load_n"], float)
    chassis = _by_seq(arrays["/chassis_state"], n, source, "/chassis_state")
    for axle in config.axle_names:
        out[f"ride_height_{axle}_m"] = np.asarray(chassis[f"{axle}_ride_height_m"], float)
    if "/aero_load" in arrays:
        for j, name in enumerate(config.loader_names):
            rows = _by_seq(arrays["/aero_load"], n, source, "/aero_load", "loader", j)
            out[loader_channel(name)] = np.asarray(rows["demand_force_n"], float)
    return out
