"""Custom messages cross process boundaries over DDS (loopback only)."""
from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.timeout(90)]
HERE = Path(__file__).resolve().parent


def _topic(name: str) -> str:
    return f"/test_{name}_{int(time.monotonic() * 1e6) % 10**9}"


def test_post_state_published_by_another_process_arrives_intact(procs, ros_context):
    import rclpy
    from aero_rig_msgs.msg import PostState
    from rclpy.executors import SingleThreadedExecutor

    topic = _topic("post_state")
    pub = procs.start([sys.executable, str(HERE / "publisher_process.py"), topic])
    node = rclpy.create_node("test_subscriber", context=ros_context)
    got: list[PostState] = []
    node.create_subscription(PostState, topic, got.append, 10)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    end = time.monotonic() + 30.0
    while len(got) < 5 and time.monotonic() < end and pub.poll() is None:
        executor.spin_once(timeout_sec=0.1)
    node.destroy_node()

    assert len(got) >= 5, f"received {len(got)} messages; publisher stderr: {pub.stderr.read() if pub.poll() is not None else ''}"
    seqs = [m.seq for m in got]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    last = got[-1]
    assert last.corner == PostState.CORNER_REAR_RIGHT == 3
    assert last.displacement_m == pytest.approx(0.001 * last.seq)
    assert last.velocity_mps == -1.5
    assert procs.stop(pub) == 0


def test_ros2_run_node_seen_and_echoed_by_other_processes(procs):
    """What a user does: `ros2 run` in one shell, `ros2 topic list/echo` in another."""
    post = procs.start(["ros2", "run", "aero_rig_nodes", "road_post",
                        "--ros-args", "-p", "use_sim_time:=false"])
    topic = _topic("echo")
    pub = procs.start([sys.executable, str(HERE / "publisher_process.py"), topic])

    listing = procs.start(["ros2", "topic", "list", "-t", "--spin-time", "4"])
    out, err = listing.communicate(timeout=60)
    assert listing.returncode == 0, err
    assert "/post_state [aero_rig_msgs/msg/PostState]" in out.splitlines()

    echo = procs.start(["ros2", "topic", "echo", topic, "--once", "--timeout", "20"])
    out, err = echo.communicate(timeout=60)
    assert echo.returncode == 0, err
    assert "corner: 3" in out and "velocity_mps: -1.5" in out and "header:" in out

    assert procs.stop(pub) == 0
    assert procs.stop(post) == 0
