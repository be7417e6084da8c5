"""The ros2 stand-in's verbs against running nodes, each process started here and stopped by PID:
``param list|get|set|dump`` (parameter services), ``topic hz|info|pub``, ``node info``.

The answers are held to what the nodes declare and do: a start-up parameter's ``set`` is
refused with the node's reason and changes nothing; the aero loader's air speed, which it
applies while running, is set and read back; a message published with ``topic pub`` is the
one ``topic echo`` in another process receives.
"""
from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from support.procs import ProcessGroup, wait_for

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]
HERE = Path(__file__).resolve().parent


def ros2(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def running():
    group = ProcessGroup()
    topic = "/verbs_test_post"
    try:
        group.start(["ros2", "run", "aero_rig_nodes", "road_post", "--ros-args", "-p", "use_sim_time:=false"])
        group.start(["ros2", "run", "aero_rig_nodes", "aero_load", "--ros-args", "-p", "use_sim_time:=false"])
        group.start([sys.executable, str(HERE / "publisher_process.py"), topic])
        assert wait_for(lambda: {"/road_post", "/aero_load"} <= set(ros2("node", "list").stdout.split()), 60)
        yield topic
    finally:
        group.close()


def test_param_list_and_get(running):
    listed = ros2("param", "list", "/road_post")
    assert listed.returncode == 0, listed.stderr
    names = [line.strip() for line in listed.stdout.splitlines()[1:]]
    assert "test.signal" in names and "rate_hz" in names and names == sorted(names)
    got = ros2("param", "get", "/road_post", "rate_hz")
    assert got.returncode == 0 and got.stdout.strip() == "Double value is: 1000.0"
    assert ros2("param", "get", "/road_post", "test.signal").stdout.strip() == "String value is: rest"


def test_param_set_of_a_start_up_parameter_is_refused_and_changes_nothing(running):
    done = ros2("param", "set", "/road_post", "test.amplitude_m", "0.02")
    assert done.returncode == 1
    assert done.stdout.startswith("Setting parameter failed: test.amplitude_m is read when the node starts")
    assert ros2("param", "get", "/road_post", "test.amplitude_m").stdout.strip() == "Double value is: 0.005"


def _aero_load_of_a_still_chassis(executor, pub, loads, seq: int, timeout_s: float = 20.0):
    """Send ChassisState ``seq`` (the body at rest) to the loader; its AeroLoad for it. The default
    loader is the paper's quarter car: no aero map, so its steady load is the wing's D0 (U / U0)^2."""
    from aero_rig_msgs.msg import ChassisState

    pub.publish(ChassisState(seq=seq))
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
        got = [m for m in loads if m.seq == seq]
        if got:
            return got[0]
    raise AssertionError(f"no AeroLoad for chassis tick {seq} within {timeout_s:g} s")


def test_param_set_of_the_air_speed_takes_effect(running, ros_context):
    """The next load after ``param set`` is computed at the new speed: the wing's steady downforce
    scales with U^2 (its trim load at 50 m/s times (40/50)^2), and the load says 40 m/s."""
    import rclpy
    from aero_rig_msgs.msg import AeroLoad, ChassisState
    from rclpy.executors import SingleThreadedExecutor

    # The loader answers when its plant listens: this node is that plant, by name.
    node = rclpy.create_node("quarter_car_plant", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        loads: list = []
        node.create_subscription(AeroLoad, "aero_load", loads.append, 100)
        pub = node.create_publisher(ChassisState, "chassis_state", 100)
        assert wait_for(lambda: pub.get_subscription_count() >= 1, 30)
        before = _aero_load_of_a_still_chassis(executor, pub, loads, 0)
        done = ros2("param", "set", "/aero_load", "wing.air_speed_mps", "40")
        assert done.returncode == 0 and done.stdout.strip() == "Set parameter successful", done.stdout + done.stderr
        after = _aero_load_of_a_still_chassis(executor, pub, loads, 1)
    finally:
        executor.shutdown()
        node.destroy_node()
    assert before.air_speed_mps == 50.0 and after.air_speed_mps == 40.0
    assert after.steady_force_n == pytest.approx(before.steady_force_n * (40.0 / 50.0) ** 2, rel=1e-12)
    assert ros2("param", "get", "/aero_load", "wing.air_speed_mps").stdout.strip() == "Double value is: 40.0"
    bad = ros2("param", "set", "/aero_load", "wing.air_speed_mps", "-3")
    assert bad.returncode == 1 and "Setting parameter failed" in bad.stdout
    # YAML 1.1 reads 1.0e30 as a string: it is a number for a double, refused for its range, not its type.
    huge = ros2("param", "set", "/aero_load", "wing.air_speed_mps", "1.0e30")
    assert huge.returncode == 1 and "Setting parameter failed" in huge.stdout, huge.stdout + huge.stderr
    assert "str" not in huge.stdout and "type" not in huge.stdout, huge.stdout


def test_param_dump_is_a_params_file(running):
    done = ros2("param", "dump", "/road_post")
    assert done.returncode == 0, done.stderr
    doc = yaml.safe_load(done.stdout)
    params = doc["/road_post"]["ros__parameters"]
    assert params["test"]["signal"] == "rest" and params["rate_hz"] == 1000.0


def test_param_of_a_missing_node(running):
    done = ros2("param", "list", "/no_such_node", "--timeout", "1")
    assert done.returncode == 1 and "Node not found: /no_such_node" in done.stderr


def test_topic_info_and_hz(running):
    info = ros2("topic", "info", running)
    assert info.returncode == 0, info.stderr
    assert info.stdout.splitlines()[:2] == ["Type: aero_rig_msgs/msg/PostState", "Publisher count: 1"]
    hz = ros2("topic", "hz", running, "--count", "3")
    assert hz.returncode == 0, hz.stderr
    rates = [float(r) for r in re.findall(r"average rate: ([\d.]+)", hz.stdout)]
    # The publisher's timer ticks at 50 Hz; a busy machine delays ticks, it does not add any:
    # 20 % below is a stalled publisher, 10 % above a wrong count (transit jitter is ~1 ms).
    assert len(rates) == 3 and all(40.0 <= r <= 55.0 for r in rates), hz.stdout


def test_node_info_lists_the_posts_topics(running):
    done = ros2("node", "info", "/road_post")
    assert done.returncode == 0, done.stderr
    text = done.stdout
    assert "  Publishers:\n" in text and "    /post_state: aero_rig_msgs/msg/PostState" in text
    assert "    /plant_progress: aero_rig_msgs/msg/" in text.split("  Publishers:")[0]   # a subscription
    assert "/road_post/set_parameters: rcl_interfaces/srv/SetParameters" in text


def test_topic_pub_once_reaches_an_echo_in_another_process(running):
    echo = subprocess.Popen(["ros2", "topic", "echo", "/verbs_pub", "--once", "--timeout", "30"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        pub = None
        for _ in range(10):      # until the echo has found the topic and taken the message
            pub = ros2("topic", "pub", "--once", "/verbs_pub", "aero_rig_msgs/msg/PostState",
                       "{corner: 2, displacement_m: 0.0125, header: {frame_id: rig}}")
            assert pub.returncode == 0, pub.stderr
            try:
                out, _err = echo.communicate(timeout=3)
                break
            except subprocess.TimeoutExpired:
                continue
        else:
            pytest.fail("echo received nothing")
    finally:
        if echo.poll() is None:
            echo.kill()
            echo.wait()
    assert "corner: 2" in out and "displacement_m: 0.0125" in out and "frame_id: 'rig'" in out
    bad = ros2("topic", "pub", "--once", "/verbs_pub", "aero_rig_msgs/msg/PostState", "{no_field: 1}")
    assert bad.returncode == 1 and "no_field" in bad.stderr
