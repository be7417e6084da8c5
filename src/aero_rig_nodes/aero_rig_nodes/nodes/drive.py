"""Drive files for the road post's replay profile: a CSV or a recorded bag.

CSV: header row with at least ``time_s`` and ``road_m`` (the measured-data CSV
contract of the README), strictly increasing time. A bag folder: the displacement of
``drive_topic`` (PostState.displacement_m or CornerState.road_disp_m) against its
header stamps.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np


def load_drive_file(path: str, topic: str = "post_state") -> tuple[np.ndarray, np.ndarray]:
    """(time_s, road_m) arrays; ValueError naming the file and the problem otherwise."""
    if not path:
        raise ValueError("parameter drive_file is empty: the replay profile needs a CSV or a bag folder")
    p = Path(path)
    if p.is_dir():
        return _from_bag(p, topic)
    if not p.is_file():
        raise ValueError(f"parameter drive_file = {path!r}: no such file or bag folder")
    return _from_csv(p)


def _from_csv(path: Path) -> tuple[np.ndarray, np.ndarray]:
    try:
        data = np.genfromtxt(path, delimiter=",", names=True, dtype=float, encoding="utf-8")
    except ValueError as err:
        raise ValueError(f"{path}: malformed CSV: {err}") from err
    names = data.dtype.names or ()
    missing = [c for c in ("time_s", "road_m") if c not in names]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)} (have {', '.join(names)})")
    time_s, road_m = np.atleast_1d(data["time_s"]), np.atleast_1d(data["road_m"])
    if not (np.all(np.isfinite(time_s)) and np.all(np.isfinite(road_m))):
        raise ValueError(f"{path}: NaN or empty cells in time_s/road_m")
    if time_s.size < 2 or np.any(np.diff(time_s) <= 0):
        raise ValueError(f"{path}: time_s must be strictly increasing with at least 2 rows")
    return time_s, road_m


def _from_bag(path: Path, topic: str) -> tuple[np.ndarray, np.ndarray]:
    from aero_rig_nodes.bagio import BagError, read_arrays

    field = {"post_state": "displacement_m", "corner_state": "road_disp_m"}.get(topic.strip("/"))
    if field is None:
        raise ValueError(f"parameter drive_topic = {topic!r}: must be post_state or corner_state")
    name = "/" + topic.strip("/")
    try:
        rows = read_arrays(path, [name])[name]
    except BagError as err:
        raise ValueError(f"parameter drive_file: {err}") from err
    if rows.size < 2:
        raise ValueError(f"parameter drive_file = {str(path)!r}: {name} has {rows.size} messages, need >= 2")
    time_s = (rows["stamp_ns"] - rows["stamp_ns"][0]) * 1e-9
    if field == "road_disp_m":  # CornerState k holds the road of tick k-1
        time_s = time_s - (time_s[1] - time_s[0])
    return time_s, rows[field]
