"""track_replay: iterate the post drives until the 7-post rig reproduces a track record.

    ros2 run aero_rig_nodes track_replay TRACK.csv --out DIR [--iterations 6] [--gain 0.8]
        [--control damper|hub_acc|body_acc ...] [--params CAR.yaml] [--linear-plant]
        [--processes | --offline] [--update-frf] [--regularisation tikhonov|svd] [--quiet | --verbose]
    ros2 run aero_rig_nodes track_replay --make-track TRACK.csv [--seconds 60] [--seed 0]

TRACK.csv follows the track-record contract (``analysis.replay.track``: time, per-corner
damper travel and/or hub/body acceleration, speed, ax, ay); a rig bag folder instead is a
recorded 7-post run to reproduce (its damper travels the targets, its loaders' speed, ax
and ay the traces). The rig identifies its FRF
matrix with a low-level random drive, then iterates (``analysis.replay.iterate``): every
run is a real lockstep rig run through the node graph, in this process (default) or as
processes (``--processes``, bringup), recorded as a bag in DIR; ``--offline`` runs the
core's loop instead (no ROS; the report says so). The car on the rig is the params
file's (default: the packaged F4), stepped with its damper curves and bump stops
(``car_plant nonlinear:=true``): the rig holds the real car, which the linear model the
FRF stands for is not; ``--linear-plant`` puts the linear model on the rig instead.

DIR gets one folder per run (drive.csv, bag, response.npz), ``final_drive.csv`` (the best
run's drive, in the rig's drive-file format: replay it with ``--test "road replay
drive_file=DIR/final_drive.csv speed_source=file"``), ``report.md``/``.json`` and plots.
Started again with the same DIR, record and settings, a replay resumes after its last
completed run.

``--make-track`` writes a generated track record (``physics.vehicle.track``: the car with
its damper curves and bump stops over a class A road with kerbs, a speed trace, corners)
and exits.

Exit code: 0 converged; 1 not converged, diverging, a drive refused at the rig's limits
or a rig run that failed (one line says which; the best drive so far is kept); 2 a bad
argument or a malformed track record (one line); 130 / 143 stopped by SIGINT / SIGTERM (run
it again to resume).
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from aero_rig_nodes.cli.progress import Progress, add_progress_arguments

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="track_replay", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("track", nargs="?", help="track-record CSV, or a 7-post rig bag folder")
    p.add_argument("--out", help="folder for the runs, the drive file and the report")
    p.add_argument("--rig", default="seven_post", choices=["seven_post"], help="the rig (the 7-post rig)")
    p.add_argument("--iterations", type=int, default=6, help="at most this many iteration runs (default 6)")
    p.add_argument("--gain", type=float, default=0.8, help="iteration gain beta (default 0.8)")
    p.add_argument("--first-level", type=float, default=0.8, help="first drive: this fraction of the inverse's")
    p.add_argument("--tolerance", type=float, default=0.03, help="converged: every controlled channel's relative "
                   "RMS error within this (default 0.03)")
    p.add_argument("--control", nargs="+", choices=["damper", "hub_acc", "body_acc"],
                   help="channel kinds to control (default: the record's first of damper, hub_acc, body_acc)")
    p.add_argument("--params", help="the car on the rig, a car params YAML (default: the packaged F4)")
    p.add_argument("--linear-plant", action="store_true", help="step the rig's car with its linear model")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--processes", action="store_true", help="every run through bringup (one process per node)")
    mode.add_argument("--offline", action="store_true", help="runs on the core's loop (no ROS, no bags)")
    p.add_argument("--update-frf", action="store_true", help="re-estimate the FRF from the runs as they come")
    p.add_argument("--regularisation", choices=["tikhonov", "svd"], default="tikhonov")
    p.add_argument("--relative", type=float, default=0.03, help="regularisation: fraction of the largest "
                   "singular value (default 0.03)")
    p.add_argument("--band", nargs=2, type=float, metavar=("LO_HZ", "HI_HZ"), default=(0.5, 40.0),
                   help="the inverse's band (default 0.5 40)")
    p.add_argument("--id-rms-mps", type=float, default=0.08, help="identification drive velocity RMS per post")
    p.add_argument("--id-seconds", type=float, default=60.0, help="identification drive at least this long "
                   "(default 60: the FRF's averages)")
    add_progress_arguments(p)
    p.add_argument("--make-track", metavar="CSV", help="write a generated track record and exit")
    p.add_argument("--seconds", type=float, default=60.0, help="--make-track: record length (default 60)")
    p.add_argument("--seed", type=int, default=0, help="--make-track: road seed; replay: identification seed")
    return p


def _car(path: str | None):
    from aero_rig_nodes.nodes.vehicle_params import DEFAULT_CAR
    from aero_rig_nodes.physics.vehicle import CarParams

    return CarParams.from_yaml(path) if path else CarParams.named(DEFAULT_CAR)


def make_track(path: str, seconds: float, seed: int, params_path: str | None) -> Path:
    from aero_rig_nodes.analysis.replay import motion_ratios, write_track_record
    from aero_rig_nodes.physics.vehicle import VehicleConfig
    from aero_rig_nodes.physics.vehicle.track import TrackLap, simulate_track

    params = _car(params_path)
    run = simulate_track(VehicleConfig.from_car_params(params), TrackLap(duration_s=seconds, seed=seed),
                         motion_ratios(params))
    return write_track_record(path, run)


def _rig(args: argparse.Namespace, params):
    from aero_rig_nodes.analysis.replay import OfflineRig

    nonlinear = not args.linear_plant
    if args.offline:
        return OfflineRig(params, nonlinear=nonlinear)
    from aero_rig_nodes.apps.replay_rig import GraphRig, ProcessRig
    from aero_rig_nodes.nodes.vehicle_params import car_param_specs

    if args.processes:
        return ProcessRig(params, args.params, extra=["--plant", f"nonlinear:={str(nonlinear).lower()}"])
    return GraphRig(params, car_overrides={s.name: s.default for s in car_param_specs(params)},
                    plant={"nonlinear": nonlinear})


def _replay(args: argparse.Namespace, say) -> int:
    from aero_rig_nodes.analysis.replay import ReplaySettings, TrackReplay, read_track_record
    from aero_rig_nodes.analysis.replay.report import write_replay_report
    from aero_rig_nodes.physics.rigtest.limits import DriveLimits
    from aero_rig_nodes.physics.vehicle import VehicleConfig
    from aero_rig_nodes.physics.vehicle.track import quasi_static_loader_demand_N

    params = _car(args.params)
    if Path(args.track).is_dir():   # a recorded rig run: reproduce it from its bag
        from aero_rig_nodes.apps.replay_rig import track_record_from_bag
        record = track_record_from_bag(args.track, params)
    else:
        record = read_track_record(args.track)
    if abs(record.rate_hz - 1000.0) > 1e-6 * 1000.0:
        raise ValueError(f"{args.track}: sampled at {record.rate_hz:g} Hz; the rig ticks at 1000 Hz (resample "
                         "the record to the rig's rate)")
    settings = ReplaySettings(iterations=args.iterations, gain=args.gain, first_level=args.first_level,
                              tolerance=args.tolerance, band_hz=tuple(args.band), regularisation=args.regularisation,
                              relative=args.relative, id_rms_mps=args.id_rms_mps, id_seconds=args.id_seconds,
                              update_frf=args.update_frf,
                              control=tuple(args.control or ()), seed=args.seed)
    config = VehicleConfig.from_car_params(params)
    estimate = quasi_static_loader_demand_N(config, record.speed_mps, record.ax_mps2, record.ay_mps2, record.dt_s)
    rig = _rig(args, params)
    say(f"{record.source}: {record.duration_s:g} s, controlled {', '.join(record.control_channels(settings.control))};"
        f" rig: {rig.description}")
    replay = TrackReplay(record, rig, args.out, settings, limits=DriveLimits(), loader_estimate=estimate,
                         progress=say)
    result = replay.run()
    report = write_replay_report(result, record, args.out)
    say(f"report: {report}")
    print(f"track_replay: {result.stop}" + (f"; drive file {result.drive_file}" if result.drive_file else ""))
    return 0 if result.converged else 1


class Interrupted(Exception):
    """The operator stopped the replay (SIGINT or SIGTERM): resumable."""


def _interrupt(signum, _frame) -> None:
    raise Interrupted(signum)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    say = Progress.from_args("track_replay", args)
    # Our own handlers: a shell that starts this in the background leaves SIGINT ignored,
    # and Python then raises no KeyboardInterrupt; Ctrl-C and a stop by SIGTERM must still
    # end the replay cleanly, resumable, whoever started it.
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _interrupt)

    from aero_rig_nodes.analysis.errors import AnalysisError
    from aero_rig_nodes.physics.errors import PhysicsError

    try:
        if args.make_track:
            path = make_track(args.make_track, args.seconds, args.seed, args.params)
            print(f"track_replay: wrote {path} ({args.seconds:g} s)")
            return 0
        if not args.track or not args.out:
            raise ValueError("give a track record and --out DIR (or --make-track CSV)")
        return _replay(args, say)
    except (KeyboardInterrupt, Interrupted) as err:
        signum = err.args[0] if isinstance(err, Interrupted) else signal.SIGINT
        print("track_replay: interrupted; run the same command again to resume", file=sys.stderr)
        return 128 + int(signum)
    except (AnalysisError, PhysicsError, ValueError, OSError) as err:
        print(f"track_replay: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
