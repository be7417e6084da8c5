"""The 7-post rig as a track replay runs it: one drive file per run, one bag per run.

Every run is a real rig run in lockstep, the posts replaying the drive file (``road``
mode, each post its own column) and the loaders following its speed, ax and ay:

* ``GraphRig``: the rig's nodes in this process (``graph.RigGraph``: the same node
  classes `ros2 run` starts, one executor), a bag_logger and the run supervisor; a fresh
  rclpy context per run, so no run sees another's messages;
* ``ProcessRig``: ``bringup``, every node its own process, as an operator would run it.

Either way the run's verdict is the supervisor's: a run that did not pass (a trip, a
fault, a lost message), or one in which a post was held at an actuator limit (the
limits check before the run should make that impossible; the post clipping the drive
would make the response another drive's), is not a response, and the replay stops on it. The bag's corner,
chassis and aero-load messages become the replay's channels
(``analysis.replay.channels_from_bag_arrays``).
"""
from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import numpy as np

from aero_rig_nodes.analysis.replay import RigRun, TrackRecord, TrackRecordError, channels_from_bag_arrays
from aero_rig_nodes.analysis.replay.track import CONTROL_KINDS, REFERENCE_CHANNELS, kind_channels
from aero_rig_nodes.bagio import BagError
from aero_rig_nodes.bagio.reader import BagReader
from aero_rig_nodes.bagio.summary import read_run_summary
from aero_rig_nodes.physics.rigtest.drive_file import DriveFile
from aero_rig_nodes.physics.vehicle import CarParams

__all__ = ["GraphRig", "ProcessRig", "replay_test", "track_record_from_bag"]

TOPICS = ("/corner_state", "/chassis_state", "/aero_load")
SPIN_WINDOW_S = 0.5   # the executor spins in C++ this long between looks at Python's signals


def replay_test(drive: DriveFile) -> dict[str, object]:
    """The rig test that replays ``drive``: ``test.*`` values for posts and loaders."""
    dt = float(np.median(np.diff(drive.time_s)))
    return {"test.mode": "road", "test.signal": "replay", "test.drive_file": str(drive.path),
            "test.speed_source": "file", "test.speed_mps": float(np.mean(drive.speed_mps)),
            "test.duration_s": drive.time_s.size * dt}


def _judged(summary, bag: Path, n: int, params: CarParams) -> RigRun:
    """The run's channels if it passed and no post was clipped; else its verdict, failed."""
    if summary is None or not summary.passed:
        return RigRun({}, str(bag), summary.headline() if summary else "no run summary in the bag", passed=False)
    if summary.saturated_ticks:
        return RigRun({}, str(bag), f"{summary.saturated_ticks:,} post ticks at an actuator limit: the posts did "
                      "not follow the drive", passed=False)
    return RigRun(_read(bag, n, params), str(bag), summary.headline())


def _read(bag: Path, n: int, params: CarParams) -> dict:
    with BagReader(bag) as reader:
        arrays = reader.arrays([t for t in TOPICS if t in reader.topics])
    return channels_from_bag_arrays(arrays, n, params, str(bag))


class GraphRig:
    """Runs in this process (module docstring); ``plant``/``post``/``loader``: node parameter overrides."""

    def __init__(self, params: CarParams, *, car_overrides: dict, plant: dict | None = None,
                 post: dict | None = None, loader: dict | None = None, timeout_s: float = 600.0) -> None:
        self.params, self.car = params, dict(car_overrides)
        self.plant, self.post, self.loader = dict(plant or {}), dict(post or {}), dict(loader or {})
        self.timeout_s = timeout_s
        nonlinear = bool(self.plant.get("nonlinear", False))
        self.description = f"node graph in one process, lockstep ({'nonlinear' if nonlinear else 'linear'} plant)"

    def run(self, drive: DriveFile, folder: Path, label: str) -> RigRun:
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        from aero_rig_nodes.apps.graph import RigGraph

        n, bag = drive.time_s.size, folder / "bag"
        test = replay_test(drive)
        context = rclpy.Context()
        # No rclpy signal handler: the operator's Ctrl-C (or SIGTERM) stops the replay through
        # the command's own handler (resumable), not a context shutdown that would look like a
        # failed run.
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        graph = None
        try:
            graph = RigGraph(context, rig="seven_post", record=False, bag=str(bag), shared=self.car,
                             post={**test, **self.post}, plant=self.plant, loader={**test, **self.loader})
            reached, end = False, time.monotonic() + self.timeout_s
            while not reached and time.monotonic() < end:   # short windows: a stop signal is seen
                reached = graph.run_ticks(n + 1, timeout_s=SPIN_WINDOW_S)
            graph.spin_until(lambda: graph.supervisor.complete(), 20.0)
            summary = graph.end_run()
        finally:
            if graph is not None:
                graph.close()
            context.try_shutdown()
        if not reached:
            return RigRun({}, str(bag), f"plant stopped at tick {graph.plant.k}", passed=False)
        return _judged(summary, bag, n, self.params)


class ProcessRig:
    """Runs ``bringup`` (every node its own process); ``extra``: its further arguments."""

    def __init__(self, params: CarParams, params_file: str | None, *, extra: list[str] | None = None,
                 timeout_s: float = 1800.0) -> None:
        self.params, self.params_file = params, params_file
        self.extra, self.timeout_s = list(extra or []), timeout_s
        self.description = "node graph as processes (bringup, lockstep)"

    def run(self, drive: DriveFile, folder: Path, label: str) -> RigRun:
        test = replay_test(drive)
        line = "road replay " + " ".join(f"{k.split('.', 1)[1]}={v}" for k, v in test.items()
                                         if k not in ("test.mode", "test.signal"))
        bag = folder / "bag"
        argv = ["ros2", "run", "aero_rig_nodes", "bringup", "--rig", "seven_post", "--bag", str(bag), "--test", line,
                "--timeout", f"{self.timeout_s:g}", *(["--params", self.params_file] if self.params_file else []),
                *self.extra]
        env = dict(os.environ)
        env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        done = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        (folder / "bringup.log").write_text(done.stdout)
        lines = [ln for ln in done.stdout.splitlines() if ln.strip()]
        verdict = lines[-1].strip() if lines else f"bringup exited {done.returncode}"
        if done.returncode != 0:
            return RigRun({}, str(bag), verdict, passed=False)
        return _judged(read_run_summary(bag), bag, drive.time_s.size, self.params)


def track_record_from_bag(path: str | Path, params: CarParams) -> TrackRecord:
    """A recorded 7-post run as a track record: its damper travels and accelerations as the
    targets, its tyre loads and ride heights as references, the speed, ax and ay its loaders
    followed (loader 0's AeroLoad of each tick). To reproduce a rig run from its bag."""
    path = Path(path)
    try:
        with BagReader(path) as reader:
            present = [t for t in TOPICS if t in reader.topics]
            arrays = reader.arrays(present)
    except BagError as err:
        raise TrackRecordError(f"{path}: {err}") from err
    if "/aero_load" not in arrays or "/corner_state" not in arrays:
        raise TrackRecordError(f"{path}: a track record from a bag needs /corner_state and /aero_load (the "
                               "loaders' speed, ax and ay)")
    n = int(arrays["/corner_state"].size // 4) - 1     # ticks 0..n-1 with a tick after each (the last is cut)
    channels = channels_from_bag_arrays(arrays, n, params, str(path))
    loads = arrays["/aero_load"]
    loads = np.sort(loads[loads["loader"] == 0], order="seq")[:n]
    stamps = np.sort(arrays["/chassis_state"], order="seq")["stamp_ns"][:n]
    dt = float(np.median(np.diff(stamps))) * 1e-9
    targets = {c: channels[c] for k in CONTROL_KINDS for c in kind_channels(k)}
    references = {c: channels[c] for c in REFERENCE_CHANNELS if c in channels}
    return TrackRecord(np.arange(n) * dt, targets, np.asarray(loads["air_speed_mps"], float),
                       np.asarray(loads["longitudinal_acc_mps2"], float),
                       np.asarray(loads["lateral_acc_mps2"], float), references, str(path))
