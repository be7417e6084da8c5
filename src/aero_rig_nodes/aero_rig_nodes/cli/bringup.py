"""Bring up the rig as separate processes, run its test, end it with a verdict.

    ros2 run aero_rig_nodes bringup [--rig quarter_car|seven_post] [--params FILE] [--bag DIR]
        [--no-aero | --aero-model none|steady|quasi_steady|transient]
        [--post name:=value ...] [--plant name:=value ...] [--aero name:=value ...]
        [--timing lockstep|realtime] [--rate-hz HZ] [--timeout S] [--live [PORT]] [--quiet | --verbose]

``--rig quarter_car`` (default): road_post, quarter_car_plant, aero_load, the paper's
corner. ``--rig seven_post``: four road_post (road_post_fl/_fr/_rl/_rr), car_plant and
three aero_load (aero_load_fl/_fr/_rear), the car of the params file (default: the
packaged F4 single-seater). ``--post`` overrides go to every post, ``--aero`` to every
loader (``nodes.rig_layout`` names the nodes and their start gates).

The rig supervisor (``nodes.supervisor.RunSupervisor``) in this process owns the run:

1. checks everything it was given before anything starts (params file, overrides,
   bag folder, timeout: one line and exit 2), refuses to start if another rig is
   up on this ROS domain, and clears shared memory a crashed run left behind;
2. starts bag_logger (with --bag), the loaders (unless --no-aero), the plant and the
   posts with `ros2 run`, each its own process with the run's id, and holds them
   ARMED until every node is up and heard;
3. says RUN, and watches: the run ends when the test ran to its end, or on a trip,
   a fault, a node that exits early, a plant gone silent, the timeout, or a signal
   (SIGINT/SIGTERM/SIGHUP: the operator stops the run; it ends cleanly);
4. says STOP, stops the nodes by PID (all at once, the recorder last), hands
   the run summary to the recorder, which completes it with what it lost and stores
   it in the bag, and prints the verdict in one line.

Exit code: 0 only for a run that passed (every planned tick, no trip, no fault,
nothing rejected or lost, every node stopped cleanly); 1 for a failed run; 128 +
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
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from aero_rig_nodes.cli.progress import Progress, add_progress_arguments

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

PACKAGE = "aero_rig_nodes"
RIG_NODE_PREFIXES = ("road_post", "quarter_car_plant", "car_plant", "aero_load", "bag_logger", "rig_supervisor")
SUPERVISOR_TIMEOUT_S = 3.0   # nodes stop when the supervisor's heartbeat is gone this long
STARTUP_TIMEOUT_S = 60.0     # every node up and heard within this
STOP_TIMEOUT_S = 15.0        # per node, after SIGINT, before SIGKILL
OVERRIDE_GROUPS = ("post", "plant", "aero")   # --post NAME:=VALUE ... for those nodes
LEASE_S = 6.0                # the DDS participant lease of the rig's Fast DDS profile (ros2_ws/dds)


class UsageError(ValueError):
    """A bad argument or file: one line, exit 2, nothing started."""


@dataclass
class NodeProcess:
    executable: str
    params: list[str] = field(default_factory=list)
    name: str = ""                  # the node name, when it is not the executable's
    proc: subprocess.Popen | None = None
    stopped_by_us: bool = False
    last_error: str | None = None   # the node's last 'error: ...' line on stderr

    def start(self, params_file: str, env: dict[str, str]) -> None:
        """Start the process; its stderr is passed through and its error lines remembered."""
        self.proc = subprocess.Popen(self.argv(params_file), start_new_session=True, env=env,
                                     stderr=subprocess.PIPE, text=True, errors="replace")
        threading.Thread(target=self._relay, daemon=True).start()

    def _relay(self) -> None:
        for line in self.proc.stderr:
            if line.startswith("error:"):
                self.last_error = line.strip()
            # The nodes' INFO log is progress: shown where bringup's phase lines are.
            if _progress.lines or not line.startswith(("[INFO]", "[DEBUG]")):
                sys.stderr.write(line)
        sys.stderr.flush()

    @property
    def node_name(self) -> str:
        return self.name or self.executable

    def argv(self, params_file: str | None) -> list[str]:
        args = ["ros2", "run", PACKAGE, self.executable, "--ros-args"]
        if self.name and self.name != self.executable:
            args += ["-r", f"__node:={self.name}"]
        if params_file:
            args += ["--params-file", params_file]
        for p in self.params:
            args += ["-p", p]
        return args


def default_params_file(rig: str) -> str:
    from aero_rig_nodes.nodes.vehicle_params import DEFAULT_CAR
    from aero_rig_nodes.physics.params import default_params_path
    from aero_rig_nodes.physics.vehicle.params import config_path

    return str(default_params_path() if rig == "quarter_car" else config_path(f"{DEFAULT_CAR}.yaml"))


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
             "logger": [f"output_dir:={args.bag}", f"params_file:={Path(params_file).resolve()}"]}
    nodes = []
    for spec in rig_layout(args.rig, aero=not args.no_aero, logger=bool(args.bag)):
        fixed = [f"{k}:={_value(v)}" for k, v in spec.params.items()]
        head = supervised if spec.role == "logger" else common
        nodes.append(NodeProcess(spec.executable, head + fixed + extra[spec.role], spec.name))
    if args.live is not None:   # the viewer's bridge: first, to see the run from tick 0 (best effort)
        nodes.insert(0, NodeProcess("live_bridge", supervised + [f"port:={args.live}"]))
    return nodes


# -- before anything starts ------------------------------------------------------------
def preflight(args: argparse.Namespace) -> str:
    """Check the arguments and files; the params file to use. ``UsageError`` otherwise."""
    from aero_rig_nodes.physics.errors import ParameterError
    from aero_rig_nodes.physics.params import RigParams
    from aero_rig_nodes.physics.vehicle import CarParams

    if not args.timeout > 0:
        raise UsageError(f"--timeout {args.timeout:g}: must be > 0 s")
    if not args.rate_hz > 0:
        raise UsageError(f"--rate-hz {args.rate_hz:g}: must be > 0 Hz")
    if args.bag and Path(args.bag).exists():
        raise UsageError(f"bag folder {args.bag} exists already (a bag is never overwritten)")
    for group in OVERRIDE_GROUPS:
        for item in getattr(args, group):
            if ":=" not in item:
                raise UsageError(f"--{group} {item!r}: expected NAME:=VALUE")
    params_file = args.params or default_params_file(args.rig)
    if not Path(params_file).is_file():
        raise UsageError(f"--params {params_file}: no such file")
    try:
        if args.rig == "quarter_car":
            RigParams.from_yaml(params_file)
        else:
            CarParams.from_yaml(params_file)
    except ParameterError as err:
        raise UsageError(f"--params {params_file}: {err}") from err
    _check_test(args)
    if args.no_aero:
        args.aero_model = "none"
    return params_file


def _check_test(args: argparse.Namespace) -> None:
    """The test's description (``--test`` and ``--post test.*``) parses, before any node starts;
    its segments go into the run's record (``args.segments``)."""
    import yaml

    from aero_rig_nodes.physics.rigtest import TestSpecError, parse_sequence, specs_from_params

    try:
        given = {}
        for item in args.post:
            name, _, text = item.partition(":=")
            if name.startswith("test."):
                given[name] = yaml.safe_load(text)
        specs = specs_from_params(given)
        if args.test:
            specs = parse_sequence(args.test, specs[0])
    except (TestSpecError, yaml.YAMLError) as err:
        raise UsageError(f"the test: {err}") from err
    args.segments = [spec.to_dict() for spec in specs]


def other_rig(station, discovery_s: float = 1.0, lease_s: float = LEASE_S + 1.0) -> str | None:
    """Why this run must not start on this ROS domain (another rig is live), or None.

    A supervisor heard (its heartbeat) is a live rig. Rig nodes on the graph may be a
    crashed run's, lingering until their DDS lease ends: wait for them to go; if they
    stay, they are alive (started by hand?) and their names would fool this run's start.
    """
    start = time.monotonic()
    ours = station.node.get_name()
    while True:
        station.spin(0.1)
        if station.node.other_runs:
            return f"the supervisor of run {next(iter(station.node.other_runs))} is running"
        names = sorted({n for n, _ in station.node.get_node_names_and_namespaces()
                        if n.startswith(RIG_NODE_PREFIXES) and n != ours})
        waited = time.monotonic() - start
        if not names and waited >= discovery_s:
            return None
        if names and waited >= lease_s:
            return f"rig nodes are up without this supervisor ({', '.join(names)})"


# -- the run ----------------------------------------------------------------------------
class Station:
    """The supervisor node in this process, spun by hand, with its signal handling."""

    def __init__(self, run_id: int, args: argparse.Namespace, test: str) -> None:
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        from aero_rig_nodes.nodes.supervisor import RunSupervisor

        self.rclpy = rclpy
        self.signal: int | None = None
        # Not sys.argv: our NAME:=VALUE arguments are not ROS remaps. Our own signal handlers:
        # a signal ends the run cleanly instead of shutting the context under our feet.
        rclpy.init(args=["rig_bringup"], signal_handler_options=SignalHandlerOptions.NO)
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, self._on_signal)
        self.node = RunSupervisor(run_id=run_id, rate_hz=args.rate_hz, test=test, rig=args.rig,
                                  n_posts=4 if args.rig == "seven_post" else 1, node_timeout_s=SUPERVISOR_TIMEOUT_S,
                                  timing=args.timing)

    def _on_signal(self, signum, _frame) -> None:
        self.signal = self.signal or signum

    def spin(self, seconds: float) -> None:
        self.rclpy.spin_once(self.node, timeout_sec=seconds)

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


_progress = Progress("bringup")   # main() sets it from --quiet / --verbose


def _say(text: str) -> None:
    _progress.phase(text)


def start_nodes(nodes: list[NodeProcess], params_file: str) -> None:
    from aero_rig_nodes.nodes.lifecycle import SUPERVISOR_PID_ENV

    env = dict(os.environ, **{SUPERVISOR_PID_ENV: str(os.getpid())})
    # A node's maths is small matrices on one thread; OpenBLAS's own worker threads would only
    # spin beside it (measured: 10 % of a 7-post run's CPU). The user's setting wins.
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    for node in nodes:
        _say(" ".join(node.argv(params_file)))
        node.start(params_file, env)


def early_exits(nodes: list[NodeProcess]) -> dict[str, int | None]:
    return {n.node_name: n.proc.returncode for n in nodes
            if n.proc is not None and not n.stopped_by_us and n.proc.poll() is not None}


def _exit_text(nodes: list[NodeProcess], dead: dict[str, int | None], when: str) -> str:
    """'quarter_car_plant exited while starting (code 2: error: parameter ...)'."""
    by_name = {n.node_name: n for n in nodes}
    parts = []
    for name, code in dead.items():
        time.sleep(0.05)  # let the relay thread catch the last line
        err = by_name[name].last_error
        parts.append(f"{name} exited {when} (code {code}{': ' + err if err else ''})")
    return "; ".join(parts)


def stop_node(node: NodeProcess, timeout_s: float = STOP_TIMEOUT_S, spin=None) -> int | None:
    """SIGINT, wait (spinning ``spin`` meanwhile: the heartbeat goes on), SIGKILL after ``timeout_s``."""
    return stop_nodes([node], timeout_s, spin)[node.node_name]


def stop_nodes(nodes: list[NodeProcess], timeout_s: float = STOP_TIMEOUT_S, spin=None) -> dict[str, int | None]:
    """``stop_node`` for all at once: SIGINT to each, then one wait (each node's shutdown, its
    last messages acknowledged and its DDS participant gone, takes ~0.5 s: nine in a row were
    4-5 s of every run). Exit codes by node name (None: never started)."""
    running = [n for n in nodes if n.proc is not None and n.proc.poll() is None]
    for node in running:
        node.stopped_by_us = True
        os.kill(node.proc.pid, signal.SIGINT)
    end = time.monotonic() + timeout_s
    while any(n.proc.poll() is None for n in running) and time.monotonic() < end:
        if spin is not None:
            spin(0.05)
        else:
            time.sleep(0.05)
    for node in running:
        if node.proc.poll() is None:
            os.kill(node.proc.pid, signal.SIGKILL)
        node.proc.wait()
    return {n.node_name: (None if n.proc is None else n.proc.returncode) for n in nodes}


def wait_armed(station: Station, nodes: list[NodeProcess], args: argparse.Namespace) -> str | None:
    """Spin until every node is up and heard; the reason if the run cannot start."""
    names = [n.node_name for n in nodes]
    limit_s = min(STARTUP_TIMEOUT_S, args.timeout)
    end = time.monotonic() + limit_s
    while not station.node.ready(names):
        station.spin(0.05)
        if station.signal:
            return "signal"
        dead = early_exits(nodes)
        if dead:
            station.node.add_fault("early_exit", _exit_text(nodes, dead, "while starting"))
            return "config" if 2 in dead.values() else "early_exit"
        if time.monotonic() > end:
            missing = ", ".join(station.node.missing(names)) or "their events not heard"
            station.node.add_fault("startup_timeout", f"nodes not up after {limit_s:.0f} s: {missing}")
            return "startup_timeout"
    return None


def watch(station: Station, nodes: list[NodeProcess], args: argparse.Namespace) -> str:
    """Spin until the run should end; why."""
    started = time.monotonic()
    sup = station.node
    with _progress.bar("all nodes up: RUN", unit="tick") as bar:
        return _watch(station, nodes, args, sup, started, bar)


def _watch(station, nodes, args, sup, started: float, bar) -> str:
    while True:
        station.spin(0.05)
        sup.check_own_stall()  # before anything else: a stall of ours explains what follows
        if sup.ticks_planned:
            bar.set_total(sup.ticks_planned)
        bar.to(max(0, min(sup.last_tick, sup.ticks_planned or sup.last_tick)))
        if station.signal:
            return "signal"
        outcome = sup.outcome()
        if outcome:
            return outcome
        dead = early_exits(nodes)
        if dead:
            sup.add_fault("early_exit", _exit_text(nodes, dead, "early"))
            return "early_exit"
        if time.monotonic() - started > args.timeout:
            sup.add_fault("timeout", f"the test did not end within --timeout {args.timeout:g} s "
                                     f"(plant at tick {sup.last_tick} of {sup.ticks_planned})")
            return "timeout"


def finish(station: Station, nodes: list[NodeProcess], args: argparse.Namespace):
    """STOP, stop the nodes, hand the summary to the recorder; the summary as stored."""
    from aero_rig_nodes.run import decide

    sup = station.node
    sup.stop()
    ended_early = early_exits(nodes)
    for _ in range(4):  # let the last ticks and events arrive
        station.spin(0.05)
    codes = stop_nodes([n for n in nodes if n.executable != "bag_logger"], spin=station.spin)
    aborted = signal.Signals(station.signal).name if station.signal else None
    summary = sup.summary(exit_codes=codes, aborted_by=aborted, early_exits=ended_early)
    logger = next((n for n in nodes if n.executable == "bag_logger"), None)
    if logger is None or logger.proc is None:
        return summary
    if logger.proc.poll() is not None:
        # The recorder stopped before the run ended: the bag's own summary says 'incomplete';
        # ours says why (it is the run's story; the bag is not a passed run either way).
        return summary
    sup.publish_summary(summary)
    sup.summary_pub.wait_for_all_acked(_duration(2.0))
    code = stop_node(logger, spin=station.spin)
    stored = _stored_summary(args.bag)
    if stored is None or stored.verdict == "incomplete":
        # No summary, or the recorder's own 'incomplete' (it gave up on the supervisor, e.g. one
        # stopped for longer than the nodes wait, before ours reached it): the bag is not a
        # passed run either way, and ours is the run's story.
        if stored is None or summary.passed:
            summary.faults.append(_recorder_fault(sup, code, stored))
        summary.exit_codes["bag_logger"] = code
        return decide(summary, aborted_by=aborted, early_exits=ended_early)
    stored.exit_codes["bag_logger"] = code
    if code not in (0, None) and stored.passed:
        decide(stored)
    return stored


def _duration(seconds: float):
    from rclpy.duration import Duration

    return Duration(seconds=seconds)


def _stored_summary(bag: str):
    from aero_rig_nodes.bagio import read_run_summary

    try:
        return read_run_summary(bag)
    except Exception:
        return None


def _recorder_fault(sup, code, stored=None):
    from aero_rig_msgs.msg import RigEvent

    from aero_rig_nodes.run import Incident

    what = "no run summary" if stored is None else f"the recorder's own verdict ({stored.reason})"
    return Incident(RigEvent.SEVERITY_FAULT, "recorder_failed", "/bag_logger",
                    f"the bag holds {what}, not the supervisor's (recorder exit code {code})")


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
        start_nodes(nodes, params_file)
        why = wait_armed(station, nodes, args)
        if why is None:
            station.node.start()
            why = watch(station, nodes, args)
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
