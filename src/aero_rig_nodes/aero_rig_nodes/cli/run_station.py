"""The run as bringup watches it: the supervisor node in this process (``Station``, spun by
hand, with its own signal handling), the check for another rig on the domain, the wait
until every node is ARMED and heard, the watch until the run should end, and the end:
STOP, the nodes stopped, the summary handed to the recorder and read back from the bag."""
from __future__ import annotations

import argparse
import signal
import sys
import time

from aero_rig_nodes.cli.rig_processes import NodeProcess, early_exits, exit_text, stop_node, stop_nodes

__all__ = ["Station", "other_rig", "wait_armed", "watch", "finish", "SUPERVISOR_TIMEOUT_S", "STARTUP_TIMEOUT_S"]

RIG_NODE_PREFIXES = ("road_post", "quarter_car_plant", "car_plant", "aero_load", "bag_logger", "rig_supervisor")
SUPERVISOR_TIMEOUT_S = 3.0   # nodes stop when the supervisor's heartbeat is gone this long
STARTUP_TIMEOUT_S = 60.0     # every node up and heard within this
LEASE_S = 6.0                # the DDS participant lease of the rig's Fast DDS profile (ros2_ws/dds)
# How long a new run listens for a live rig before it starts: its supervisor's latched
# run_control reaches us once DDS discovery has matched it, and a rig's processes starved of
# CPU answer late. At 1.0 s a second rig on a saturated 2-core machine (the test suite at its
# busiest) heard nothing, started, and was stopped only at its end by its supervisor's check
# of foreign writers; 2.0 s costs every run a second more before its nodes start.
DISCOVERY_S = 2.0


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
        if args.timing == "realtime":   # a real-time run is judged on its timing too
            self.node.realtime_limits = {"deadline_miss_fraction": args.max_deadline_misses,
                                         "stale_input_fraction": args.max_stale_inputs}

    def _on_signal(self, signum, _frame) -> None:
        self.signal = self.signal or signum

    def spin(self, seconds: float) -> None:
        self.rclpy.spin_once(self.node, timeout_sec=seconds)

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def other_rig(station, discovery_s: float = DISCOVERY_S, lease_s: float = LEASE_S + 1.0) -> str | None:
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


def wait_armed(station: Station, nodes: list[NodeProcess], args: argparse.Namespace) -> str | None:
    """Spin until every node is up and heard; the reason if the run cannot start."""
    limit_s = min(STARTUP_TIMEOUT_S, args.timeout)
    end = time.monotonic() + limit_s
    while not station.node.ready(names := [n.node_name for n in nodes if not n.warned]):
        station.spin(0.05)
        _warn_best_effort_exits(nodes, station.node)
        if station.signal:
            return "signal"
        dead = early_exits(nodes)
        if dead:
            station.node.add_fault("early_exit", exit_text(nodes, dead, "while starting"))
            return "config" if 2 in dead.values() else "early_exit"
        if time.monotonic() > end:
            missing = ", ".join(station.node.missing(names)) or "their events not heard"
            station.node.add_fault("startup_timeout", f"nodes not up after {limit_s:.0f} s: {missing}")
            return "startup_timeout"
    return None


def watch(station: Station, nodes: list[NodeProcess], args: argparse.Namespace, progress) -> str:
    """Spin until the run should end; why (``progress`` shows the plant's ticks)."""
    started = time.monotonic()
    sup = station.node
    with progress.bar("all nodes up: RUN", unit="tick") as bar:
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
            sup.add_fault("early_exit", exit_text(nodes, dead, "early"))
            return "early_exit"
        _warn_best_effort_exits(nodes, sup)
        if time.monotonic() - started > args.timeout:
            sup.add_fault("timeout", f"the test did not end within --timeout {args.timeout:g} s "
                                     f"(plant at tick {sup.last_tick} of {sup.ticks_planned})")
            return "timeout"


def _warn_best_effort_exits(nodes: list[NodeProcess], sup) -> None:
    """A viewer's bridge that exited: a warning, once; the run goes on (nothing of it depends on
    a viewer, and the recorder has every message)."""
    for name, code in early_exits(nodes, best_effort=True).items():
        node = next(n for n in nodes if n.node_name == name)
        if not node.warned:
            node.warned = True
            sup.warnings["best_effort_exit"] = sup.warnings.get("best_effort_exit", 0) + 1
            print(f"[bringup] warning: {name} exited (code {code}); it is best effort (a viewer's bridge): "
                  "the run goes on without it", file=sys.stderr, flush=True)


def finish(station: Station, nodes: list[NodeProcess], args: argparse.Namespace):
    """STOP, stop the nodes, hand the summary to the recorder; the summary as stored."""
    from aero_rig_nodes.run import decide

    sup = station.node
    ended_early = early_exits(nodes)
    sup.stop(exited=list(ended_early))
    for _ in range(4):  # let the last ticks and events arrive
        station.spin(0.05)
    codes = stop_nodes([n for n in nodes if n.executable != "bag_logger"], spin=station.spin)
    _warn_best_effort_exits(nodes, sup)
    codes = {name: code for name, code in codes.items()
             if not any(n.node_name == name and n.best_effort for n in nodes)}   # warned of, never a failure
    aborted = signal.Signals(station.signal).name if station.signal else None
    sup.realtime = _realtime_stats(nodes) if args.timing == "realtime" else {}
    summary = sup.summary(exit_codes=codes, aborted_by=aborted, early_exits=ended_early)
    logger = next((n for n in nodes if n.executable == "bag_logger"), None)
    if logger is None or logger.proc is None:
        return summary
    if logger.proc.poll() is not None:
        # The recorder stopped before the run ended: the bag's own summary says 'incomplete';
        # ours says why (it is the run's story; the bag is not a passed run either way), and
        # what the bag stores, so that the line printed never contradicts it.
        stored = _stored_summary(args.bag)
        if stored is not None and stored.headline() != summary.headline():
            summary.reason += f" (the bag stores {stored.headline()}: its recorder stopped first)"
        return summary
    sup.publish_summary(summary)
    # A node that exited early still reads rig_events until its DDS lease ends (6 s) and never
    # acknowledges; the recorder, the reader that matters, acks in milliseconds, and what is
    # still in flight it takes while it drains at its stop.
    sup.summary_pub.wait_for_all_acked(_duration(0.5 if ended_early else 2.0))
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


def _realtime_stats(nodes: list[NodeProcess]) -> dict[str, dict]:
    """Each real-time node's loop statistics with its stale inputs, by node name ('/car_plant')."""
    out = {}
    for node in nodes:
        if node.proc is not None and node.proc.poll() is not None:
            node.relayed()
        if node.realtime is not None:
            out[f"/{node.node_name}"] = node.realtime
    return out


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
