"""The ros2 stand-in's interface and bag verbs, against the sources they report on.

``interface show`` prints the package's .msg file as installed (compared with the source in
src/aero_rig_msgs); ``bag info`` on a bag the rig graph recorded (a supervised lockstep run)
lists every topic with the count rosbags' own reader finds, the duration of the messages'
log times, and the run's verdict.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from support.rig import IDEAL_POST

pytestmark = pytest.mark.timeout(180)
MSG_SRC = Path(__file__).resolve().parents[2] / "src" / "aero_rig_msgs" / "msg"


def _ros2(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("name", sorted(p.stem for p in MSG_SRC.glob("*.msg")))
def test_interface_show_prints_the_message_definition(name):
    done = _ros2("interface", "show", f"aero_rig_msgs/msg/{name}")
    assert done.returncode == 0, done.stderr
    assert done.stdout == (MSG_SRC / f"{name}.msg").read_text()


def test_interface_list_and_an_unknown_type():
    listed = _ros2("interface", "list").stdout.split()
    assert "aero_rig_msgs/msg/CornerState" in listed and "std_msgs/msg/Header" in listed
    bad = _ros2("interface", "show", "aero_rig_msgs/msg/NoSuchThing")
    assert bad.returncode == 1 and "Unknown interface" in bad.stderr


@pytest.mark.ros
def test_bag_info_of_a_recorded_run(ros_context, tmp_path):
    from rosbags.highlevel import AnyReader

    from aero_rig_nodes.apps.graph import RigGraph

    bag, n = tmp_path / "run", 400
    graph = RigGraph(ros_context, record=False, bag=str(bag),
                     post={"test.signal": "step", "test.amplitude_m": 0.01, "test.duration_s": n * 1e-3, **IDEAL_POST})
    try:
        assert graph.run_ticks(n + 1, timeout_s=60)
        assert graph.spin_until(lambda: graph.supervisor.complete(), 20)
        summary = graph.end_run()
    finally:
        graph.close()
    done = _ros2("bag", "info", str(bag))
    assert done.returncode == 0, done.stderr
    with AnyReader([bag]) as reader:
        counts = {c.topic: 0 for c in reader.connections}
        stamps = []
        for conn, t, _raw in reader.messages():
            counts[conn.topic] += 1
            stamps.append(t)
    shown = dict(re.findall(r"Topic: (\S+)\s*\| Type: \S+ \| Count: (\d+)", done.stdout))
    assert {k: int(v) for k, v in shown.items()} == counts
    assert f"Messages:          {sum(counts.values())}" in done.stdout
    duration = float(re.search(r"Duration:\s+([\d.]+)s", done.stdout).group(1))
    assert duration == pytest.approx((max(stamps) - min(stamps)) / 1e9, abs=1e-6)
    assert f"Run verdict:       {summary.headline()}" in done.stdout
    missing = _ros2("bag", "info", str(tmp_path / "nothing"))
    assert missing.returncode == 1 and "is not a bag folder" in missing.stderr
