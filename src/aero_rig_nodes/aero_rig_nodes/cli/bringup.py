"""Bring up the quarter-car rig as separate processes, run its test sequence, stop it.

    ros2 run aero_rig_nodes bringup [--params FILE] [--bag DIR] [--no-aero]
        [--post name:=value ...] [--plant name:=value ...] [--aero name:=value ...]
        [--timing lockstep|realtime] [--timeout S]

Starts bag_logger (with --bag), aero_load (unless --no-aero), quarter_car_plant and
road_post with `ros2 run`, each its own process with the params file; waits for the
post's ``profile_complete`` event and the plant's last tick; then stops the nodes by
PID with SIGINT (post, plant, loader, logger last, so the bag holds everything) and
exits 0 only if every node exited 0 and no FAULT event was seen. This replaces
`ros2 launch` here (launch is not installable); launch/rig.launch.py does the same
on a desktop ROS install.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

PACKAGE = "aero_rig_nodes"


@dataclass
class NodeProcess:
    executable: str
    params: list[str] = field(default_factory=list)
    proc: subprocess.Popen | None = None

    def argv(self, params_file: str | None) -> list[str]:
        args = ["ros2", "run", PACKAGE, self.executable, "--ros-args"]
        if params_file:
            args += ["--params-file", params_file]
        for p in self.params:
            args += ["-p", p]
        return args


def default_params_file() -> str:
    from aero_rig_nodes.physics.params import default_params_path

    return str(default_params_path())


def plan(args: argparse.Namespace) -> list[NodeProcess]:
    """The processes in start order; stop order is the reverse but the logger last."""
    logger = ["bag_logger"] if args.bag else []
    common = [f"rate_hz:={args.rate_hz}"]
    nodes = []
    if args.bag:
        nodes.append(NodeProcess("bag_logger", [f"output_dir:={args.bag}"]))
    if not args.no_aero:
        nodes.append(NodeProcess("aero_load", common + [f"wait_for_nodes:={_list(['quarter_car_plant'] + logger)}"]
                                 + args.aero))
    plant_waits = (["aero_load"] if not args.no_aero else []) + logger
    nodes.append(NodeProcess("quarter_car_plant", common + [
        f"aero_enabled:={'false' if args.no_aero else 'true'}", f"timing:={args.timing}",
        f"wait_for_nodes:={_list(plant_waits or [''])}"] + args.plant))
    nodes.append(NodeProcess("road_post", common + [
        f"timing:={args.timing}", f"wait_for_nodes:={_list(['quarter_car_plant'] + logger)}"] + args.post))
    return nodes


def _list(names: list[str]) -> str:
    return "[" + ",".join(f"'{n}'" for n in names) + "]"


class Monitor:
    """Watches rig_events and the plant's progress from the bring-up process."""

    def __init__(self) -> None:
        import rclpy
        from aero_rig_msgs.msg import CornerState, RigEvent

        self.rclpy = rclpy
        rclpy.init(args=["rig_bringup"])  # not sys.argv: our NAME:=VALUE args are not ROS remaps
        self.node = rclpy.create_node("rig_bringup")
        self.events: list = []
        self.last_seq = -1
        self.last_tick_wall = time.monotonic()
        self.node.create_subscription(RigEvent, "rig_events", self._on_event, 100)
        self.node.create_subscription(CornerState, "corner_state", self._on_corner, 100, raw=True)

    def _on_event(self, msg) -> None:
        self.events.append(msg)
        print(f"[event] {msg.source} {msg.code}: {msg.text}", flush=True)

    def _on_corner(self, raw: bytes) -> None:
        from aero_rig_nodes.nodes.conversions import CORNER

        self.last_seq = max(self.last_seq, CORNER.decode(raw).seq)
        self.last_tick_wall = time.monotonic()

    def spin(self, seconds: float) -> None:
        self.rclpy.spin_once(self.node, timeout_sec=seconds)

    def complete(self) -> bool:
        return any(e.code == "profile_complete" for e in self.events)

    def faults(self) -> list:
        return [e for e in self.events if e.severity >= 3]

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def stop(nodes: list[NodeProcess], timeout_s: float = 15.0) -> dict[str, int]:
    order = [n for n in reversed(nodes) if n.executable != "bag_logger"]
    order += [n for n in nodes if n.executable == "bag_logger"]
    codes = {}
    for node in order:
        proc = node.proc
        if proc is None:
            continue
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGINT)
            try:
                proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                os.kill(proc.pid, signal.SIGKILL)
                proc.wait()
        codes[node.executable] = proc.returncode
    return codes


def run(args: argparse.Namespace) -> int:
    params_file = args.params or default_params_file()
    nodes = plan(args)
    monitor = Monitor()
    started = time.monotonic()
    try:
        for node in nodes:
            argv = node.argv(params_file)
            print("[bringup] " + " ".join(argv), flush=True)
            node.proc = subprocess.Popen(argv, start_new_session=True)
        while not monitor.complete():
            monitor.spin(0.1)
            dead = [n.executable for n in nodes if n.proc.poll() is not None]
            if dead:
                print(f"[bringup] error: {', '.join(dead)} exited early", file=sys.stderr)
                return 1
            if time.monotonic() - started > args.timeout:
                print(f"[bringup] error: test sequence not complete after {args.timeout:g} s "
                      f"(plant at tick {monitor.last_seq})", file=sys.stderr)
                return 1
        # Lockstep: let the plant finish its last ticks. Real time: the plant ticks on
        # (holding the last road) until stopped, so just stop it.
        while args.timing == "lockstep" and time.monotonic() - monitor.last_tick_wall < 0.5:
            monitor.spin(0.05)
        print(f"[bringup] test sequence complete: plant reached tick {monitor.last_seq} "
              f"in {time.monotonic() - started:.1f} s", flush=True)
    finally:
        codes = stop(nodes)
        monitor.spin(0.2)
        faults = monitor.faults()
        monitor.close()
    print("[bringup] exit codes: " + ", ".join(f"{k}={v}" for k, v in codes.items()), flush=True)
    if faults:
        print(f"[bringup] {len(faults)} FAULT event(s); first: {faults[0].code}: {faults[0].text}", file=sys.stderr)
    return 0 if all(c == 0 for c in codes.values()) and not faults else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bringup", description=__doc__.split("\n\n")[0])
    parser.add_argument("--params", help="ROS 2 params file (default: the paper's quarter car)")
    parser.add_argument("--bag", help="record a bag into this folder (must not exist)")
    parser.add_argument("--no-aero", action="store_true", help="run without the wing (no aero loader)")
    parser.add_argument("--timing", default="lockstep", choices=["lockstep", "realtime"])
    parser.add_argument("--rate-hz", type=float, default=1000.0)
    for name in ("post", "plant", "aero"):
        parser.add_argument(f"--{name}", nargs="*", default=[], metavar="NAME:=VALUE",
                            help=f"parameter overrides for the {name} node")
    parser.add_argument("--timeout", type=float, default=300.0, help="wall-clock limit, s")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.bag and Path(args.bag).exists():
        print(f"[bringup] error: bag folder {args.bag} exists already", file=sys.stderr)
        return 2
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
