"""The ros2 stand-in's ``bag`` verbs: ``info`` (with the run's verdict), ``play`` and ``record``.

``play`` publishes a recorded bag's messages back onto their topics as they were recorded
(the CDR bytes, nothing re-encoded), paced by their record times divided by ``--rate``, or
as fast as the middleware takes them (``--rate 0``); ``--clock HZ`` publishes /clock with
the playback's bag time (the bag's own /clock is then left out), as rosbag2's player does.
Publishers are reliable, keep-last ``--queue-depth``; ``--wait-for-subscribers`` holds the
start until every played topic (and /clock) has a reader (a recorder that must not miss the first
messages), and the end waits until readers acknowledged everything. ``record`` is the rig's
recorder (``bag_logger``) under ros2bag's options.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

__all__ = ["add_parsers", "cmd_bag_info", "cmd_bag_play", "cmd_bag_record"]

RIG_TOPICS = ["/post_state", "/chassis_state", "/corner_state", "/aero_load", "/rig_events", "/clock"]


def cmd_bag_info(args: argparse.Namespace) -> int:
    from aero_rig_nodes.bagio import BagError
    from aero_rig_nodes.bagio.info import bag_info, format_bag_info

    try:
        info = bag_info(args.bag)
    except BagError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    print(format_bag_info(info))
    return 1 if info.damage is not None else 0    # a damaged bag is never a plain success


def _open(path: str):
    from rosbags.highlevel import AnyReader

    reader = AnyReader([Path(path)])
    reader.open()
    return reader


class _Player:
    """Publishers for the played topics and the optional /clock, on one short-lived node."""

    def __init__(self, connections, args: argparse.Namespace) -> None:
        import rclpy
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        from aero_rig_nodes.ros2cli.graph import _import_type

        self.rclpy = rclpy
        rclpy.init(args=None)
        self.node = rclpy.create_node(f"rosbag2_player_{os.getpid()}", start_parameter_services=False)
        qos = QoSProfile(depth=args.queue_depth, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE)
        self.pubs = {}
        for conn in connections:
            if conn.topic not in self.pubs:
                self.pubs[conn.topic] = self.node.create_publisher(_import_type(conn.msgtype), conn.topic, qos)
        self.clock = self.node.create_publisher(Clock, "/clock", 10) if args.clock else None
        self._clock_msg = Clock()

    def wait_for_subscribers(self, timeout_s: float) -> list[str]:
        """Topics still without a reader after ``timeout_s``."""
        end = time.monotonic() + timeout_s
        pubs = {**self.pubs, **({"/clock": self.clock} if self.clock is not None else {})}
        while True:
            missing = [t for t, p in pubs.items() if p.get_subscription_count() == 0]
            if not missing or time.monotonic() > end:
                return missing
            time.sleep(0.05)

    def publish_clock(self, t_ns: int) -> None:
        msg = self._clock_msg
        msg.clock.sec, msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
        self.clock.publish(msg)

    def finish(self, timeout_s: float) -> None:
        from rclpy.duration import Duration

        end = time.monotonic() + timeout_s
        for pub in self.pubs.values():
            left = end - time.monotonic()
            if left > 0:
                pub.wait_for_all_acked(Duration(seconds=left))
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def cmd_bag_play(args: argparse.Namespace) -> int:
    if args.rate < 0:
        print(f"error: --rate {args.rate}: must be >= 0 (0: as fast as possible)", file=sys.stderr)
        return 2
    try:
        reader = _open(args.bag)
    except Exception as err:  # rosbags raises several kinds for a missing or broken bag
        print(f"error: {args.bag}: not a readable bag ({err})", file=sys.stderr)
        return 2
    try:
        wanted = set(args.topics or [c.topic for c in reader.connections])
        if args.clock:
            wanted.discard("/clock")
        connections = [c for c in reader.connections if c.topic in wanted]
        player = _Player(connections, args)
        missing = player.wait_for_subscribers(args.wait_timeout) if args.wait_for_subscribers else []
        if missing:
            print(f"error: no reader of {', '.join(missing)} after {args.wait_timeout:g} s", file=sys.stderr)
            player.finish(0.0)
            return 1
        counts = _play(reader, connections, player, args)
        player.finish(args.ack_timeout)
    finally:
        reader.close()
    total = sum(counts.values())
    print(f"played {total} messages on {len(counts)} topics from {args.bag}"
          + (f" at rate {args.rate:g}" if args.rate else " as fast as possible"))
    return 0


def _play(reader, connections, player: _Player, args: argparse.Namespace) -> dict[str, int]:
    counts: dict[str, int] = {}
    wall0 = t0 = None
    clock_period_ns = int(1e9 / args.clock) if args.clock else 0
    next_clock = None
    for conn, t_ns, raw in reader.messages(connections=connections):
        if wall0 is None:
            wall0, t0, next_clock = time.monotonic(), t_ns, t_ns
        if args.rate:
            delay = wall0 + (t_ns - t0) * 1e-9 / args.rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        while player.clock is not None and next_clock <= t_ns:
            player.publish_clock(next_clock)
            next_clock += clock_period_ns
        player.pubs[conn.topic].publish(bytes(raw))
        counts[conn.topic] = counts.get(conn.topic, 0) + 1
    return counts


def cmd_bag_record(args: argparse.Namespace) -> int:
    """exec the rig's recorder with ros2bag's options as its parameters."""
    from ament_index_python.packages import get_package_prefix

    exe = os.path.join(get_package_prefix("aero_rig_nodes"), "lib", "aero_rig_nodes", "bag_logger")
    ros_args = ["--ros-args", "-p", f"topics:=[{','.join(args.topics or RIG_TOPICS)}]",
                "-p", f"run_id:={args.run_id}", "-p", f"compression:={args.compression}"]
    if args.output:
        ros_args += ["-p", f"output_dir:={args.output}"]
    sys.stdout.flush()
    os.execv(exe, [exe, *ros_args])
    return 0  # not reached


def add_parsers(verbs) -> None:
    bag = verbs.add_parser("bag", help="rig bags").add_subparsers(dest="verb", required=True)
    info = bag.add_parser("info")
    info.add_argument("bag", help="bag folder (metadata.yaml + .mcap)")
    info.set_defaults(func=cmd_bag_info)
    play = bag.add_parser("play", help="a recorded bag back onto its topics")
    play.add_argument("bag", help="bag folder")
    play.add_argument("-r", "--rate", type=float, default=1.0, help="playback rate (0: as fast as possible)")
    play.add_argument("--topics", nargs="+", help="only these topics")
    play.add_argument("--clock", type=float, nargs="?", const=40.0, default=0.0,
                      help="publish /clock at this rate, Hz (default 40 when given)")
    play.add_argument("--queue-depth", type=int, default=10000, help="publisher history per topic")
    play.add_argument("--wait-for-subscribers", action="store_true", help="start once every topic has a reader")
    play.add_argument("--wait-timeout", type=float, default=30.0, help="how long to wait for readers, s")
    play.add_argument("--ack-timeout", type=float, default=10.0, help="at the end: wait for readers to ack, s")
    play.set_defaults(func=cmd_bag_play)
    record = bag.add_parser("record", help="record rig topics (the bag_logger)")
    record.add_argument("topics", nargs="*", help=f"topics (default: {' '.join(RIG_TOPICS)})")
    record.add_argument("-o", "--output", help="bag folder to create (default bags/rig_<stamp>)")
    record.add_argument("--run-id", type=int, default=0, help="record this run's messages (0: unsupervised runs)")
    record.add_argument("--compression", default="zstd", choices=["zstd", "none"])
    record.set_defaults(func=cmd_bag_record)
