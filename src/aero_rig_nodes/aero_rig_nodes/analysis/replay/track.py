"""The track record: what the car's logger recorded on track, the targets of a replay.

CSV contract (docs/track_replay.md, "Track-record CSV contract"): a header row, comma separated, SI
units, one row per sample at a constant rate (every step within 0.1 % of the median).

    required: time_s, speed_mps, and the four corners (fl, fr, rl, rr) of at least one of
              damper_<c>_m        damper travel, bump positive, from the trim position
              hub_acc_<c>_mps2    wheel (hub) vertical acceleration, up positive
              body_acc_<c>_mps2   body vertical acceleration above the wheel, up positive
    optional: ax_mps2, ay_mps2    the car's accelerations (default: the slope of the
                                  speed, and 0), what the loaders' load transfer follows
              tire_load_<c>_N     contact-patch load (total), ride_height_front_m,
              ride_height_rear_m  (absolute): references for the channels a replay does
                                  not control (a generated record has them)

Anything else is an error (a misspelt channel must not be dropped silently), as is a
missing corner, a NaN or empty cell, a time that is not strictly increasing or not at a
constant rate, or a value beyond its physical bound. Each error is one
``TrackRecordError`` line naming the file. A track record is a time history sampled at
the rig's rate; another rate is refused (resampling is the logger's export's job).
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from aero_rig_nodes.physics.rigtest.drive_file import check_values, read_table
from aero_rig_nodes.physics.rigtest.errors import DriveFileError
from aero_rig_nodes.physics.vehicle import CORNER_NAMES
from aero_rig_nodes.physics.vehicle.track import CHANNEL_KINDS, TrackRun, corner_channel

from ..errors import AnalysisError

__all__ = ["TrackRecord", "TrackRecordError", "read_track_record", "write_track_record", "CONTROL_KINDS",
           "REFERENCE_CHANNELS", "kind_channels"]

CONTROL_KINDS = tuple(CHANNEL_KINDS)   # damper, hub_acc, body_acc
REFERENCE_CHANNELS = tuple(corner_channel("tire_load", c) for c in CORNER_NAMES) + ("ride_height_front_m",
                                                                                    "ride_height_rear_m")
TRACES = ("speed_mps", "ax_mps2", "ay_mps2")
RATE_TOLERANCE = 1e-3
BOUND = {"damper": 0.5, "hub_acc": 1e4, "body_acc": 1e4, "tire_load": 1e6, "ride_height": 1.0,
         "speed": 150.0, "ax": 100.0, "ay": 100.0}


def kind_channels(kind: str) -> tuple[str, ...]:
    """The four corner channels of a kind: ``damper`` -> damper_fl_m, damper_fr_m, ..."""
    return tuple(corner_channel(kind, c) for c in CORNER_NAMES)


class TrackRecordError(AnalysisError):
    """A track record that cannot be replayed; the message names the file and the problem."""


@dataclass(frozen=True)
class TrackRecord:
    """A validated track record: targets (per channel) and the loaders' traces on one time grid."""

    time_s: NDArray[np.float64]
    targets: dict[str, NDArray[np.float64]]
    speed_mps: NDArray[np.float64]
    ax_mps2: NDArray[np.float64]
    ay_mps2: NDArray[np.float64]
    references: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    source: str = ""

    @property
    def dt_s(self) -> float:
        return float(np.median(np.diff(self.time_s)))

    @property
    def rate_hz(self) -> float:
        return 1.0 / self.dt_s

    @property
    def duration_s(self) -> float:
        return float(self.time_s.size * self.dt_s)

    def __len__(self) -> int:
        return int(self.time_s.size)

    def kinds(self) -> tuple[str, ...]:
        return tuple(k for k in CONTROL_KINDS if kind_channels(k)[0] in self.targets)

    def control_channels(self, kinds: tuple[str, ...] | None = None) -> tuple[str, ...]:
        """The targets a replay controls: every channel of ``kinds`` (default: the first kind recorded)."""
        kinds = self.kinds()[:1] if not kinds else kinds
        missing = [k for k in kinds if k not in self.kinds()]
        if missing:
            raise TrackRecordError(f"{self.source}: no {', '.join(missing)} channels to control (the record has "
                                   f"{', '.join(self.kinds())})")
        return tuple(c for k in kinds for c in kind_channels(k))


def _kind_of(name: str) -> str:
    for kind in BOUND:
        if name.startswith(kind + "_"):
            return kind
    return ""


def _columns_of(path: Path, header: list[str]) -> None:
    known = {"time_s", *TRACES, *REFERENCE_CHANNELS, *(c for k in CONTROL_KINDS for c in kind_channels(k))}
    unknown = [h for h in header if h not in known]
    if unknown:
        raise TrackRecordError(f"{path}: unknown column(s) {', '.join(unknown)}; a track record has time_s, "
                               "speed_mps, [ax_mps2, ay_mps2], four corners of damper_<c>_m / hub_acc_<c>_mps2 / "
                               "body_acc_<c>_mps2 and optionally tire_load_<c>_N, ride_height_front_m/rear_m")
    for name in ("time_s", "speed_mps"):
        if name not in header:
            raise TrackRecordError(f"{path}: missing column {name} (have {', '.join(header)})")
    kinds = [k for k in CONTROL_KINDS if any(c in header for c in kind_channels(k))]
    if not kinds:
        raise TrackRecordError(f"{path}: no target channels: need the four corners of damper_<c>_m, "
                               "hub_acc_<c>_mps2 or body_acc_<c>_mps2")
    for kind in kinds:
        missing = [c for c in kind_channels(kind) if c not in header]
        if missing:
            raise TrackRecordError(f"{path}: missing column(s) {', '.join(missing)} (a {kind} target needs all "
                                   "four corners)")


def _check(path: Path, header: list[str], data: NDArray[np.float64]) -> None:
    try:   # the drive file's rules: finite cells, time strictly increasing (speed, ax, ay bounded)
        check_values(path, {name: data[:, i] for i, name in enumerate(header)})
    except DriveFileError as err:
        raise TrackRecordError(str(err)) from err
    time_s = data[:, header.index("time_s")]
    if time_s.size < 16:
        raise TrackRecordError(f"{path}: {time_s.size} data row(s); a replay needs at least 16")
    steps = np.diff(time_s)
    dt = float(np.median(steps))
    off = np.flatnonzero(np.abs(steps - dt) > RATE_TOLERANCE * dt)
    if off.size:
        i = int(off[0])
        raise TrackRecordError(f"{path}: time_s is not at a constant rate: step {steps[i]:.6g} s at data row "
                               f"{i + 2}, median {dt:.6g} s")
    for i, name in enumerate(header):
        bound = BOUND.get(_kind_of(name))
        if bound is None:
            continue
        beyond = np.flatnonzero(np.abs(data[:, i]) > bound)
        if beyond.size:
            j = int(beyond[0])
            raise TrackRecordError(f"{path}: column {name} has {beyond.size} value(s) beyond +/-{bound:g}, first "
                                   f"{data[j, i]:.6g} at data row {j + 1}: not a physical value (units?)")


def read_track_record(path: str | Path) -> TrackRecord:
    """Read and check a track-record CSV (module docstring)."""
    path = Path(path)
    try:
        header, data = read_table(path)
    except DriveFileError as err:
        raise TrackRecordError(str(err)) from err
    _columns_of(path, header)
    _check(path, header, data)
    col = {name: data[:, i].copy() for i, name in enumerate(header)}
    time_s, speed = col["time_s"], col["speed_mps"]
    if np.any(speed <= 0):
        i = int(np.flatnonzero(speed <= 0)[0])
        raise TrackRecordError(f"{path}: speed_mps = {speed[i]:g} at data row {i + 1}: the loaders need the car "
                               "moving (> 0 m/s)")
    ax = col.get("ax_mps2", np.gradient(speed, time_s))
    ay = col.get("ay_mps2", np.zeros_like(speed))
    targets = {c: col[c] for k in CONTROL_KINDS for c in kind_channels(k) if c in col}
    references = {c: col[c] for c in REFERENCE_CHANNELS if c in col}
    return TrackRecord(time_s, targets, speed, ax, ay, references, str(path))


def write_track_record(path: str | Path, run: TrackRun, *, kinds: tuple[str, ...] = CONTROL_KINDS,
                       references: bool = True) -> Path:
    """A simulated lap (``vehicle.track.simulate_track``) as a track-record CSV."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = ["time_s", *TRACES, *(c for k in kinds for c in kind_channels(k))]
    names += [c for c in REFERENCE_CHANNELS if references and c in run.channels]
    values = {"time_s": run.time_s, "speed_mps": run.speed_mps, "ax_mps2": run.ax_mps2, "ay_mps2": run.ay_mps2,
              **run.channels}
    table = np.column_stack([values[n] for n in names])
    with path.open("w", newline="", encoding="utf-8") as f:
        csv.writer(f).writerow(names)
        np.savetxt(f, table, delimiter=",", fmt="%.9g")
    return path
