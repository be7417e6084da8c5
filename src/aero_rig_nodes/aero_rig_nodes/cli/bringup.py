"""Bring up the rig as separate processes, run its test, end it with a verdict.

    ros2 run aero_rig_nodes bringup [--rig quarter_car|seven_post] [--params FILE] [--bag DIR]
        [--no-aero | --aero-model none|steady|quasi_steady|transient]
        [--post name:=value ...] [--plant name:=value ...] [--aero name:=value ...]
        [--timing lockstep|realtime] [--rate-hz HZ] [--max-deadline-misses F] [--max-stale-inputs F]
        [--timeout S] [--live [PORT]] [--quiet | --verbose]

``--rig quarter_car`` (default): road_post, quarter_car_plant, aero_load, the paper's
corner. ``--rig seven_post``: four road_post (road_post_fl/_fr/_rl/_rr), car_plant and
three aero_load (aero_load_fl/_fr/_rear), the car of the params file (default: the
packaged F4 single-seater). ``--post`` overrides go to every post, ``--aero`` to every
loader (``nodes.rig_layout`` names the nodes and their start gates).

The rig supervisor (``nodes.supervisor.RunSupervisor``) in this process owns the run:

1. checks everything it was given before anything starts (``cli.preflight``: params file,
   overrides, the test and its drive files against the posts, the bag folder, timeout: one
   line and exit 2), refuses to start if another rig is
   up on this ROS domain, and clears shared memory a crashed run left behind;
2. starts bag_logger (with --bag), the loaders (unless --no-aero), the plant and the
   posts (what `ros2 run` starts), each its own process with the run's id, and holds them
   ARMED until every node is up and heard;
3. says RUN, and watches: the run ends when the test ran to its end, or on a trip,
   a fault, a node that exits early, a plant gone silent, the timeout, or a signal
   (SIGINT/SIGTERM/SIGHUP: the operator stops the run; it ends cleanly);
4. says STOP, stops the nodes by PID (all at once, the recorder last), hands
   the run summary to the recorder, which completes it with what it lost and stores
   it in the bag, and prints the verdict in one line.

Exit code: 0 only for a run that passed (every planned tick, no trip, no fault,
nothing rejected or lost, every node stopped cleanly; in real time, every node within
``--max-deadline-misses`` and ``--max-stale-inputs``, its loop statistics in the run's
record either way); 1 for a failed run; 128 +
the signal for a run the operator stopped; 2 for bad arguments. Nodes die with the
supervisor (the kernel signals them when it goes) and stop by themselves when its
heartbeat stops. This replaces `ros2 launch` here (launch is not installable);
launch/rig.launch.py does the same on a desktop ROS install.

Feedback (``cli.progress``): on a terminal, a line per phase (each node's command line,
RUN, the end) and a bar of the plant's ticks, with the nodes' INFO log; ``--quiet`` none of
it; not on a terminal only warnings, errors and the verdict (``--verbose``: the phase lines
and the INFO log too, for a log file).
"""
from __future__ import annotations

import argparse
import os
import secrets
import sys
from pathlib import Path

from aero_rig_nodes.cli.preflight import OVERRIDE_GROUPS, UsageError, preflight
from aero_rig_nodes.cli.progress import Progress, add_progress_arguments
from aero_rig_nodes.cli.rig_processes import NodeProcess, start_nodes, stop_nodes
from aero_rig_nodes.cli.run_station import SUPERVISOR_TIMEOUT_S, Station, finish, other_rig, wait_armed, watch

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def _value(value) -> str:
    """A parameter value as `-p NAME:=VALUE` text (YAML: lists quoted, booleans lower case)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ",".join(f"'{v}'" if isinstance(v, str) else str(v) for v in value) + "]"
    return str(value)


def plan(args: argparse.Namespace, run_id: int, params_file: str) -> list[NodeProcess]:
    """The processes in start order (``rig_layout``); stop order is the reverse but the logger last."""
    from aero_rig_nodes.nodes.rig_layout import rig_layout

    supervised = [f"run_id:={run_id}", f"supervisor_timeout_s:={SUPERVISOR_TIMEOUT_S}"]
    common = [f"rate_hz:={args.rate_hz}"] + supervised
    # The test is one description for the rig: posts and loaders get the same test.* values.
    segments = ([f"test.segments:={_value([line.strip() for line in args.test.split(';') if line.strip()])}"]
                if args.test else [])
    test = [p for p in args.post if p.startswith("test.")] + segments
    extra = {"post": [f"timing:={args.timing}", "wait_for_start:=true"] + args.post + segments,
             "plant": [f"timing:={args.timing}", "wait_for_start:=true", f"aero_model:={args.aero_model}"]
             + args.plant, "loader": [f"aero_model:={args.aero_model}"] + test + args.aero,
             "logger": [f"output_dir:={args.bag}", f"params_file:={Path(params_file).resolve()}",
                        f"timing:={args.timing}"]}
    nodes = []
    for spec in rig_layout(args.rig, aero=not args.no_aero, logger=bool(args.bag)):
        fixed = [f"{k}:={_value(v)}" for k, v in spec.params.items()]
        head = supervised if spec.role == "logger" else common
        nodes.append(NodeProcess(spec.executable, head + fixed + extra[spec.role], spec.name))
    if args.live is not None:   # the viewer's bridge: first, to see the run from tick 0 (best effort)
        nodes.insert(0, NodeProcess("live_bridge", supervised + [f"port:={args.live}"], best_effort=True))
    return nodes


# -- the run ----------------------------------------------------------------------------
_progress = Progress("bringup")   # main() sets it from --quiet / --verbose


def _say(text: str) -> None:
    _progress.phase(text)


def describe_test(args: argparse.Namespace) -> str:
    car = "quarter car" if args.rig == "quarter_car" else "7-post rig"
    post = args.test or (" ".join(args.post) if args.post else "the posts' default test (rest)")
    return f"{car}, aero {args.aero_model}, {args.timing}, {args.rate_hz:g} Hz: {post}"


def run(args: argparse.Namespace, params_file: str) -> int:
    from aero_rig_nodes.nodes.dds import clean_stale_shm
    from aero_rig_nodes.run import exit_code

    run_id = 1 + secrets.randbelow(2**31 - 2)
    removed = clean_stale_shm()
    if removed:
        _say(f"removed {len(removed)} stale Fast DDS shared-memory file(s) of crashed processes")
    station = Station(run_id, args, describe_test(args))
    station.node.segments = getattr(args, "segments", [])
    nodes = plan(args, run_id, params_file)
    try:
        busy = other_rig(station)
        if busy:
            print(f"[bringup] error: another rig is on ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}: "
                  f"{busy}; stop it or use another ROS_DOMAIN_ID", file=sys.stderr)
            return 2
        _say(f"run {run_id}: {describe_test(args)}")
        start_nodes(nodes, params_file, _say, _progress.lines)
        station.node.trusted_pids = {os.getpid(), *(n.proc.pid for n in nodes if n.proc is not None)}
        why = wait_armed(station, nodes, args)
        if why is None:
            station.node.start()
            why = watch(station, nodes, args, _progress)
        summary = finish(station, nodes, args)
    finally:
        stop_nodes(nodes, timeout_s=5.0)  # whatever happened above, nothing is left running
        station.close()
    _say(f"run {run_id} ended ({why}); {summary.wall_s:.1f} s wall" if summary.wall_s == summary.wall_s
         else f"run {run_id} ended ({why})")
    line = f"[bringup] {summary.headline()}"
    print(line, file=sys.stdout if summary.passed else sys.stderr, flush=True)
    if why == "config":  # a node refused its parameters: a usage error, as for our own arguments
        return 2
    return exit_code(summary, station.signal)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from err
    return value


def _fraction(text: str) -> float:
    value = _positive_float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a fraction from 0 to 1")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bringup", description=__doc__.split("\n\n")[0])
    parser.add_argument("--rig", default="quarter_car", choices=["quarter_car", "seven_post"],
                        help="the rig: one corner, or the full car on four posts and three loaders")
    parser.add_argument("--params", help="ROS 2 params file (default: the paper's quarter car, or the packaged "
                                         "F4 single-seater for --rig seven_post)")
    parser.add_argument("--bag", help="record a bag into this folder (must not exist)")
    parser.add_argument("--no-aero", action="store_true", help="run without aero (no loaders): --aero-model none")
    parser.add_argument("--aero-model", default="transient", choices=["none", "steady", "quasi_steady", "transient"],
                        help="how much aero the run has (default transient: Theodorsen)")
    parser.add_argument("--test", help="the test, one line per segment separated by ';' (physics.rigtest): e.g. "
                                       "'pitch sweep_log velocity_mps=0.1 f0_hz=1 f1_hz=20 duration_s=30'; "
                                       "posts and loaders all run it")
    parser.add_argument("--timing", default="lockstep", choices=["lockstep", "realtime"])
    parser.add_argument("--rate-hz", type=_positive_float, default=1000.0)
    parser.add_argument("--max-deadline-misses", type=_fraction, default=0.01, metavar="FRACTION",
                        help="real time: a node missing more of its deadlines than this fails the run (default 0.01)")
    parser.add_argument("--max-stale-inputs", type=_fraction, default=0.02, metavar="FRACTION",
                        help="real time: a node stepping more of its ticks on stale inputs than this fails the run "
                             "(default 0.02)")
    for name in OVERRIDE_GROUPS:
        parser.add_argument(f"--{name}", nargs="*", default=[], metavar="NAME:=VALUE",
                            help=f"parameter overrides for the {name} node{'s' if name != 'plant' else ''}")
    parser.add_argument("--timeout", type=_positive_float, default=300.0, help="wall-clock limit, s")
    parser.add_argument("--live", type=int, nargs="?", const=8765, metavar="PORT",
                        help="with the live bridge: Foxglove at ws://127.0.0.1:PORT (default 8765)")
    add_progress_arguments(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    global _progress
    args = build_parser().parse_args(argv)
    _progress = Progress.from_args("bringup", args)
    try:
        params_file = preflight(args)
    except UsageError as err:
        print(f"[bringup] error: {err}", file=sys.stderr)
        return 2
    return run(args, params_file)


if __name__ == "__main__":
    sys.exit(main())
