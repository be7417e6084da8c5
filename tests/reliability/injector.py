"""A stray on a running rig's topics: what a wrong node, a test tool or a second rig might send.

    python injector.py chassis_seq|post_corner|post_seq|air_speed|corner_repeat|corner_future|forged_completion|ticks:N

Learns the run's id from ``run_control`` (latched), waits for RUN, sends one kind of bad
message a few times, exits 0 (1 if no run was found within 30 s). For the fault-injection
tests: the rig must reject each one, report it, and end its run with a failed verdict.
``ticks:N`` sends nothing: it exits once the plant's progress has reached tick N (a fault
row that must last N ticks of the rig, however fast the machine runs it).
"""
from __future__ import annotations

import math
import sys
import time

import rclpy
from aero_rig_msgs.msg import ChassisState, CornerState, PostState, RigEvent, RunControl
from std_msgs.msg import Float64

from aero_rig_nodes.nodes.supervision import RUN_CONTROL_QOS


def main(kind: str) -> int:
    rclpy.init()
    node = rclpy.create_node("fault_injector")
    seen: list[RunControl] = []
    node.create_subscription(RunControl, "run_control", seen.append, RUN_CONTROL_QOS)
    if kind.startswith("ticks:"):
        return _wait_for_tick(node, seen, int(kind.split(":", 1)[1]))
    # Only the writer this kind needs: a stranger's writer on a topic is itself evidence.
    topic, msgtype = TOPIC_OF[kind]
    target = node.create_publisher(msgtype, topic, 10)
    end = time.monotonic() + 30
    while not (seen and seen[-1].state == RunControl.STATE_RUN) and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    if not seen:
        return 1
    run_id = seen[-1].run_id
    _wait_matched(node, target, CONSUMER[kind], end)
    time.sleep(0.3)  # the readers' side of the match settles a little after the writer's
    for _ in range(5):
        if kind == "chassis_seq":     # a plant tick no plant can have reached
            target.publish(ChassisState(seq=10**12, run_id=run_id))
        elif kind == "post_corner":   # a post of a corner this rig does not have
            target.publish(PostState(seq=1, run_id=run_id, corner=3, displacement_m=0.0))
        elif kind == "post_seq":      # a flood of future ticks
            for k in range(10**6, 10**6 + 200):
                target.publish(PostState(seq=k, run_id=run_id, corner=0, displacement_m=0.0))
        elif kind == "air_speed":     # a speed no car on this rig can have
            target.publish(Float64(data=1e300 if _ % 2 else math.inf))
        elif kind == "corner_repeat":  # the plant's first tick again, absurd values: only the recorder reads it
            target.publish(CornerState(seq=0, run_id=run_id, corner=0, sprung_disp_m=1.0, tire_load_change_n=99999.0))
        elif kind == "corner_future":  # a tick far beyond any plan
            target.publish(CornerState(seq=10**15, run_id=run_id, corner=0, sprung_disp_m=1.0))
        elif kind == "forged_completion":  # the post's profile_complete, then the plant at the plan's end
            planned = seen[-1].ticks_planned
            target.publish(RigEvent(seq=10**6 + _, run_id=run_id, source="/road_post", code="profile_complete",
                                    severity=RigEvent.SEVERITY_INFO, text="forged", value=0.0, limit=float(planned)))
        rclpy.spin_once(node, timeout_sec=0.1)
    if kind == "forged_completion":
        progress_pub = node.create_publisher(ChassisState, "plant_progress", 10)
        _wait_matched(node, progress_pub, "rig_supervisor", end)
        time.sleep(0.3)
        progress_pub.publish(ChassisState(seq=seen[-1].ticks_planned, run_id=run_id))
        rclpy.spin_once(node, timeout_sec=0.1)
    time.sleep(0.5)
    node.destroy_node()
    rclpy.shutdown()
    return 0


# The rig node that must take each stray (the part of its name every rig's node of that kind has).
CONSUMER = {"chassis_seq": "road_post", "post_corner": "plant", "post_seq": "plant", "air_speed": "aero_load",
            "corner_repeat": "bag_logger", "corner_future": "bag_logger", "forged_completion": "rig_supervisor"}
TOPIC_OF = {"chassis_seq": ("plant_progress", ChassisState), "post_corner": ("post_state", PostState),
            "post_seq": ("post_state", PostState), "air_speed": ("air_speed", Float64),
            "corner_repeat": ("corner_state", CornerState), "corner_future": ("corner_state", CornerState),
            "forged_completion": ("rig_events", RigEvent)}


def _wait_matched(node, publisher, consumer: str, end: float) -> None:
    """Spin until the graph shows a reader of the rig node ``consumer`` on the publisher's topic
    and the publisher is matched with every reader the graph shows.

    On a loaded machine discovery can lag the rig's start by seconds: a stray sent before
    the plant has matched this writer never reaches it, and the row would test nothing (once:
    only the recorder had matched, and the run failed on the recorder's count, not the plant's
    rejection). Every reader counts, not just any: the recorder's too.
    """
    topic = publisher.topic_name
    while time.monotonic() < end:
        readers = node.get_subscriptions_info_by_topic(topic)
        if (any(consumer in info.node_name for info in readers)
                and publisher.get_subscription_count() >= len(readers)):
            return
        rclpy.spin_once(node, timeout_sec=0.05)


def _wait_for_tick(node, seen: list, tick: int, timeout_s: float = 120.0) -> int:
    """Spin until the plant's progress (ChassisState every few ticks) reaches ``tick``."""
    reached = []
    node.create_subscription(ChassisState, "plant_progress", lambda m: reached.append(m.seq), 100)
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
        if seen and reached and reached[-1] >= tick and seen[-1].run_id == seen[0].run_id:
            node.destroy_node()
            rclpy.shutdown()
            return 0
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
