"""Measured data in one shape, whether it came from a rig bag or a DAQ's CSV.

The CSV contract (README, "Measured data"; in full docs/operating.md): a header row, comma
separated, SI units, one row per sample at a constant rate.

    required: time_s, road_m, sprung_m, unsprung_m
    optional: tire_force_N, aero_force_N, sprung_acc_mps2, speed_mps,
              actuator_force_N, body_force_N

Positions are displacements from the rig's zero with no aero load, positive up;
``tire_force_N`` is the tyre load change from that zero, compression positive;
``aero_force_N`` is the force the wing puts on the chassis, positive down
(downforce), its mean included. Known force inputs, when the rig applies them:
``actuator_force_N`` between the masses (an active suspension or rig actuator), positive
extending the suspension (up on the sprung mass, down on the unsprung);
``body_force_N`` on the sprung mass (a loader), positive down. The model takes them as
inputs, not as something to explain. A YAML file of nominal parameters goes beside it.

Everything wrong with a file is a ``MeasuredDataError`` whose message names the
file and the problem; nothing is silently repaired.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import AnalysisError

REQUIRED = ("time_s", "road_m", "sprung_m", "unsprung_m")
OPTIONAL = ("tire_force_N", "aero_force_N", "sprung_acc_mps2", "speed_mps", "actuator_force_N", "body_force_N")
# Known force inputs: record column -> the simulators' force input (physics.effects.FORCE_FIELDS).
KNOWN_FORCES = {"actuator_force_N": "suspension_N", "body_force_N": "sprung_N"}
# A constant rate: every step within this fraction of the median step.
RATE_TOLERANCE = 1e-3
# Physical bounds (|value| <=), generous for any car on any rig: beyond them a cell is a
# unit slip or garbage, not a measurement (a 1e300 m displacement must not be analysed).
PHYSICAL_BOUND = {"road_m": 1.0, "sprung_m": 1.0, "unsprung_m": 1.0, "tire_force_N": 1e6, "aero_force_N": 1e6,
                  "sprung_acc_mps2": 1e4, "speed_mps": 150.0, "actuator_force_N": 1e6, "body_force_N": 1e6}
UNITS = {"road_m": "m", "sprung_m": "m", "unsprung_m": "m", "tire_force_N": "N", "aero_force_N": "N",
         "sprung_acc_mps2": "m/s^2", "speed_mps": "m/s", "actuator_force_N": "N", "body_force_N": "N"}


class MeasuredDataError(AnalysisError):
    """A measured-data file that cannot be used; the message names file and problem."""


@dataclass(frozen=True)
class MeasuredRecord:
    """Time-aligned channels of one run, SI units (see the module docstring)."""

    time_s: np.ndarray
    channels: dict[str, np.ndarray]
    source: str = ""
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def dt_s(self) -> float:
        return float(np.median(np.diff(self.time_s)))

    @property
    def rate_hz(self) -> float:
        return 1.0 / self.dt_s

    def __getitem__(self, name: str) -> np.ndarray:
        return self.time_s if name == "time_s" else self.channels[name]

    def has(self, name: str) -> bool:
        return name in self.channels

    def slice(self, start: int, stop: int) -> "MeasuredRecord":
        return MeasuredRecord(self.time_s[start:stop], {k: v[start:stop] for k, v in self.channels.items()},
                              self.source, dict(self.meta))

    def __len__(self) -> int:
        return int(self.time_s.size)


def validate(time_s: np.ndarray, channels: dict[str, np.ndarray], source: str, *,
             meta: dict[str, object] | None = None) -> MeasuredRecord:
    """Check a record against the contract; return it or raise MeasuredDataError.

    ``meta`` travels with the record (e.g. where a bag's zero and road hold came from).
    """
    missing = [c for c in REQUIRED[1:] if c not in channels]
    if missing:
        raise MeasuredDataError(f"{source}: missing required column(s): {', '.join(missing)}")
    check_samples(time_s, channels, source, PHYSICAL_BOUND, UNITS)
    unknown = [c for c in channels if c not in REQUIRED + OPTIONAL]
    if unknown:
        raise MeasuredDataError(f"{source}: unknown channel(s) {', '.join(unknown)}; "
                                f"allowed: {', '.join(REQUIRED[1:] + OPTIONAL)}")
    return MeasuredRecord(time_s, channels, source, dict(meta or {}))


def check_samples(time_s: np.ndarray, channels: dict[str, np.ndarray], source: str,
                  bounds: dict[str, float], units: dict[str, str]) -> None:
    """What every measured-data contract asks of its samples: at least 3 rows, every value
    finite and inside its physical bound, time strictly increasing at a constant rate."""
    if time_s.size < 3:
        raise MeasuredDataError(f"{source}: {time_s.size} rows; need at least 3")
    for name, values in (("time_s", time_s), *channels.items()):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise MeasuredDataError(f"{source}: column {name} has {bad.size} NaN/Inf/empty value(s), "
                                    f"first at data row {bad[0] + 1}")
    for name, values in channels.items():
        bound = bounds.get(name)
        beyond = np.flatnonzero(np.abs(values) > bound) if bound is not None else np.empty(0, int)
        if beyond.size:
            i = int(beyond[0])
            raise MeasuredDataError(f"{source}: column {name} has {beyond.size} value(s) beyond +/-{bound:g} "
                                    f"{units[name]}, first {values[i]:.6g} at data row {i + 1}: not a physical "
                                    "value (units?)")
    steps = np.diff(time_s)
    if np.any(steps <= 0):
        row = int(np.flatnonzero(steps <= 0)[0]) + 2
        raise MeasuredDataError(f"{source}: time_s is not strictly increasing (data row {row})")
    median = float(np.median(steps))
    if np.max(np.abs(steps - median)) > RATE_TOLERANCE * median:
        row = int(np.argmax(np.abs(steps - median))) + 2
        raise MeasuredDataError(f"{source}: time_s is not at a constant rate (step {steps[row - 2]:.6g} s "
                                f"at data row {row} vs median {median:.6g} s)")


def load_csv(path: str | Path) -> MeasuredRecord:
    """Read a CSV that follows the contract."""
    time_s, columns = read_table(path, REQUIRED + OPTIONAL)
    return validate(time_s, columns, str(path))


def read_table(path: str | Path, allowed: tuple[str, ...]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A measured-data CSV as (time_s, {column: values}): a header naming only ``allowed``
    columns, ``time_s`` among them, every cell a number (an empty cell is NaN, refused later)."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            header = [h.strip() for h in next(reader)]
            rows = [row for row in reader if row and any(cell.strip() for cell in row)]
    except FileNotFoundError as err:
        raise MeasuredDataError(f"{path}: no such file") from err
    except StopIteration as err:
        raise MeasuredDataError(f"{path}: empty file (no header row)") from err
    except (UnicodeDecodeError, csv.Error) as err:
        raise MeasuredDataError(f"{path}: not a readable CSV: {err}") from err
    except OSError as err:  # a folder, no permission, I/O error
        raise MeasuredDataError(f"{path}: cannot be read: {err.strerror or err}") from err
    if "time_s" not in header:
        raise MeasuredDataError(f"{path}: missing required column(s): time_s (header: {', '.join(header)})")
    unknown = [h for h in header if h not in allowed]
    if unknown:
        raise MeasuredDataError(f"{path}: unknown column(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
    data = np.full((len(rows), len(header)), np.nan)
    for i, row in enumerate(rows):
        if len(row) != len(header):
            raise MeasuredDataError(f"{path}: data row {i + 1} has {len(row)} fields, header has {len(header)}")
        for j, cell in enumerate(row):
            try:
                data[i, j] = float(cell) if cell.strip() else np.nan
            except ValueError as err:
                raise MeasuredDataError(f"{path}: data row {i + 1}, column {header[j]}: "
                                        f"{cell!r} is not a number") from err
    columns = {name: data[:, j] for j, name in enumerate(header)}
    return columns.pop("time_s"), columns


def write_csv(record: MeasuredRecord, path: str | Path) -> None:
    """Write a record in the contract's format (full float precision)."""
    names = [n for n in REQUIRED[1:] + OPTIONAL if record.has(n)]
    table = np.column_stack([record.time_s] + [record.channels[n] for n in names])
    np.savetxt(path, table, delimiter=",", header=",".join(["time_s"] + names), comments="", fmt="%.17g")
