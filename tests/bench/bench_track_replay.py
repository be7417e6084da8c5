"""Benchmark (not a test): the time of one track-replay iteration, a 60 s record at 1 kHz.

Prints figures only; timing is never asserted (shared, noisy machine).

    ./rig python tests/bench/bench_track_replay.py [--seconds 60] [--rigs offline graph processes]

One iteration is a rig run of the drive (the record's length) plus the inverse applied to
its error (the FFT and the per-bin SVD); the runs are timed on each rig: the core's tick
loop (offline), the node graph in one process with its bag (``GraphRig``), and bringup's
processes with their bag (``ProcessRig``). The car steps its damper curves and bump stops
(``nonlinear``), the loaders follow the record's speed trace (a rescheduled wake filter
every tick). Each rig's run is timed once (a 60 s run is long enough to average).
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from aero_rig_nodes.analysis.replay import OfflineRig, estimate_frf, motion_ratios, RegularisedInverse  # noqa: E402
from aero_rig_nodes.analysis.replay.drives import identification_drive, track_drive  # noqa: E402
from aero_rig_nodes.analysis.replay.track import TrackRecord, kind_channels  # noqa: E402
from aero_rig_nodes.physics.rigtest.drive_file import write_drive_file  # noqa: E402
from aero_rig_nodes.physics.vehicle import CarParams  # noqa: E402
from aero_rig_nodes.physics.vehicle.track import TrackLap, simulate_track  # noqa: E402


def _rig(name: str, params: CarParams):
    if name == "offline":
        return OfflineRig(params, nonlinear=True)
    from aero_rig_nodes.apps.replay_rig import GraphRig, ProcessRig
    from aero_rig_nodes.nodes.vehicle_params import car_param_specs
    if name == "graph":
        return GraphRig(params, car_overrides={s.name: s.default for s in car_param_specs(params)},
                        plant={"nonlinear": True})
    return ProcessRig(params, None, extra=["--plant", "nonlinear:=true"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--rigs", nargs="+", default=["offline", "graph", "processes"],
                        choices=["offline", "graph", "processes"])
    args = parser.parse_args()
    params = CarParams.named("f4_single_seater")
    config_rig = OfflineRig(params, nonlinear=True)
    lap = TrackLap(duration_s=args.seconds)
    t0 = time.perf_counter()
    run = simulate_track(config_rig.config, lap, motion_ratios(params))
    print(f"track record ({args.seconds:g} s, the car on its lap): {time.perf_counter() - t0:.1f} s")
    channels = kind_channels("damper")
    record = TrackRecord(run.time_s, {c: run.channels[c] for c in channels}, run.speed_mps, run.ax_mps2,
                         run.ay_mps2)
    n = len(record)
    ident = identification_drive(n, record.dt_s, band_hz=(0.3, 40.0), rms_mps=0.08, seed=0, speed_mps=50.0)
    ident_out = config_rig.run(ident, Path("."), "identification").channels
    frf = estimate_frf(ident.posts_m, np.column_stack([ident_out[c] for c in channels]), 1000.0)
    inverse = RegularisedInverse(frf)
    target = np.column_stack([record.targets[c] for c in channels])
    t0 = time.perf_counter()
    posts = 0.8 * inverse.apply(target, record.dt_s)
    print(f"inverse applied to a {args.seconds:g} s error: {time.perf_counter() - t0:.2f} s")
    work = Path(tempfile.mkdtemp(prefix="bench_replay_"))
    try:
        drive = track_drive(record, posts, str(work / "drive.csv"))
        write_drive_file(drive.path, drive)
        for name in args.rigs:
            folder = work / name
            folder.mkdir()
            t0 = time.perf_counter()
            result = _rig(name, params).run(drive, folder, name)
            wall = time.perf_counter() - t0
            print(f"{name:>9}: {wall:6.1f} s per run ({n / wall:,.0f} ticks/s), {result.verdict}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
