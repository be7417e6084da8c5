"""Who writes a topic: a writer in another process is told from this process's own by the
process id its DDS endpoint GID carries (``nodes.writers``, the supervisor's check on its inputs)."""
from __future__ import annotations

import os
import sys
import time

import pytest

from support.procs import ProcessGroup

pytestmark = [pytest.mark.ros, pytest.mark.timeout(60)]

STRANGER = ("import rclpy, time\nfrom aero_rig_msgs.msg import RigEvent\nrclpy.init()\n"
            "node = rclpy.create_node('road_post')\n"            # a stranger may take a rig node's name
            "node.create_publisher(RigEvent, 'writers_probe', 10)\nprint('up', flush=True)\n"
            "end = time.monotonic() + 30\nwhile rclpy.ok() and time.monotonic() < end:\n    time.sleep(0.05)\n")


def test_a_writer_in_another_process_is_named_with_its_pid_and_this_processes_own_is_not():
    import rclpy
    from aero_rig_msgs.msg import RigEvent

    from aero_rig_nodes.nodes import writers

    env = dict(os.environ)     # this worker's domain; a topic of this test alone
    context = rclpy.Context()
    rclpy.init(context=context)
    group = ProcessGroup()
    try:
        node = rclpy.create_node("probe", context=context)
        node.create_publisher(RigEvent, "writers_probe", 10)
        stranger = group.start([sys.executable, "-c", STRANGER], env=env)
        assert stranger.stdout.readline().strip() == "up"
        end = time.monotonic() + 20
        while time.monotonic() < end:   # both writers, with their nodes' names (those come a little later)
            infos = node.get_publishers_info_by_topic("/writers_probe")
            if len(infos) == 2 and all(i.node_name != "_NODE_NAME_UNKNOWN_" for i in infos):
                break
            time.sleep(0.05)
        assert writers.supported()
        found = writers.foreign_writers(node, ["/writers_probe"], [os.getpid()])
        assert list(found.values()) == [f"/road_post (pid {stranger.pid & 0xFFFF}) on /writers_probe"], found
        assert writers.foreign_writers(node, ["/writers_probe"], [os.getpid(), stranger.pid]) == {}
        node.destroy_node()
    finally:
        group.close()
        context.try_shutdown()
