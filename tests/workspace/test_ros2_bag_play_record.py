"""`ros2 bag play` and `ros2 bag record` (the stand-in's), process to process on loopback DDS.

A supervised lockstep run recorded by the rig graph is played as fast as possible into
`bag record` (the rig's bag_logger) in another process: every message of the original is in
the copy, byte for byte and in order per topic. Played at a rate, it cannot finish sooner
than its duration over the rate allows; with ``--clock`` the player's /clock is the bag's
time. A broken bag is one line and exit 2.
"""
from __future__ import annotations

import re
import signal
import subprocess
import time

import pytest

from support.procs import ProcessGroup, wait_for
from support.rig import IDEAL_POST, private_domain_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]
N = 400


def _ros2(*args: str, env: dict, timeout: float = 90) -> subprocess.CompletedProcess:
    return subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=timeout, env=env)


@pytest.fixture
def rig_bag(ros_context, tmp_path):
    from aero_rig_nodes.apps.graph import RigGraph

    bag = tmp_path / "run"
    graph = RigGraph(ros_context, record=False, bag=str(bag),
                     post={"test.signal": "sine", "test.amplitude_m": 0.003, "test.frequency_hz": 5.0,
                           "test.duration_s": N * 1e-3, "test.taper_s": 0.0, **IDEAL_POST})
    try:
        assert graph.run_ticks(N + 1, timeout_s=60)
        assert graph.spin_until(lambda: graph.supervisor.complete(), 20)
        assert graph.end_run().passed
    finally:
        graph.close()
    return bag


def _raw(bag) -> dict[str, list[bytes]]:
    from rosbags.highlevel import AnyReader

    out: dict[str, list[bytes]] = {}
    with AnyReader([bag]) as reader:
        for conn, _t, raw in reader.messages():
            out.setdefault(conn.topic, []).append(bytes(raw))
    return out


def test_bag_played_as_fast_as_possible_into_bag_record_is_the_same_bag(rig_bag, tmp_path):
    env = private_domain_env()
    copy = tmp_path / "copy"
    group = ProcessGroup()
    try:
        recorder = group.start(["ros2", "bag", "record", "-o", str(copy)], env=env)
        assert wait_for(lambda: "/bag_logger" in _ros2("node", "list", env=env).stdout.split(), 60)
        played = _ros2("bag", "play", str(rig_bag), "--rate", "0", "--wait-for-subscribers", env=env)
        assert played.returncode == 0, played.stderr
        assert played.stdout.startswith("played ") and "as fast as possible" in played.stdout
        time.sleep(1.0)    # the recorder's last chunk (flush period 0.5 s)
        assert group.stop(recorder, signal.SIGINT) == 0
    finally:
        group.close()
    original, recorded = _raw(rig_bag), _raw(copy)
    for topic in ("/post_state", "/chassis_state", "/corner_state", "/aero_load", "/clock"):
        assert recorded[topic] == original[topic], topic
    assert len(original["/corner_state"]) == N + 1
    # The copy's events: the original's, in order, among the new recorder's own.
    theirs = [m for m in recorded["/rig_events"] if m in set(original["/rig_events"])]
    assert theirs == original["/rig_events"]


def test_bag_play_at_a_rate_with_clock(rig_bag):
    from rosbags.highlevel import AnyReader

    env = private_domain_env()
    with AnyReader([rig_bag]) as reader:
        start_ns, end_ns = reader.start_time, reader.end_time
    group = ProcessGroup()
    try:
        echo = group.start(["ros2", "topic", "echo", "/clock", "--once", "--timeout", "60"], env=env)
        group.start(["ros2", "topic", "echo", "/corner_state", "--once", "--timeout", "60"], env=env)
        t0 = time.monotonic()
        played = _ros2("bag", "play", str(rig_bag), "--rate", "2", "--clock", "200", "--topics", "/corner_state",
                       "--wait-for-subscribers", env=env)
        wall = time.monotonic() - t0   # the wait for readers included: a lower bound holds
        assert played.returncode == 0, played.stderr
        assert f"played {N + 1} messages on 1 topics" in played.stdout
        out, _ = echo.communicate(timeout=60)
    finally:
        group.close()
    assert wall >= 0.9 * (end_ns - start_ns) * 1e-9 / 2    # paced: never faster than the bag over the rate
    found = re.search(r"\bsec: (\d+)", out)
    assert found, out
    sec = int(found.group(1))
    assert start_ns // 1_000_000_000 <= sec <= end_ns // 1_000_000_000   # the bag's time, not the wall's


def test_bag_play_of_a_broken_bag(tmp_path):
    (tmp_path / "metadata.yaml").write_text("not: a bag\n")
    done = _ros2("bag", "play", str(tmp_path), env=private_domain_env())
    assert done.returncode == 2 and done.stderr.startswith("error: ") and len(done.stderr.splitlines()) == 1
