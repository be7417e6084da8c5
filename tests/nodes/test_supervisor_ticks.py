"""The supervisor counts the plant's ticks, and only ticks a plant of its run can have sent."""
from __future__ import annotations

import time

import pytest
import rclpy
from aero_rig_msgs.msg import ChassisState

from aero_rig_nodes.apps.graph import make_executor
from aero_rig_nodes.nodes.supervisor import RunSupervisor

pytestmark = [pytest.mark.ros, pytest.mark.timeout(60)]


def _spin_until(executor, cond, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
    return cond()


def test_a_stray_tick_beyond_the_plan_is_rejected_and_real_ticks_still_count(ros_context):
    sup = RunSupervisor(run_id=7, rate_hz=1000.0, context=ros_context)
    feeder = rclpy.create_node("test_plant_ticks", context=ros_context)
    pub = feeder.create_publisher(ChassisState, "plant_progress", 100)
    executor = make_executor(ros_context)
    for node in (sup, feeder):
        executor.add_node(node)
    try:
        sup.ticks_planned = 100  # as the posts' test_plan says
        sup.start()
        assert _spin_until(executor, lambda: pub.get_subscription_count() > 0, 20)
        pub.publish(ChassisState(seq=10, run_id=7))
        pub.publish(ChassisState(seq=10**12, run_id=7))  # no plant of a 100-tick run is there
        pub.publish(ChassisState(seq=50, run_id=8))       # another run's tick: not ours
        pub.publish(ChassisState(seq=20, run_id=7))
        assert _spin_until(executor, lambda: sup.last_tick == 20, 10), sup.last_tick
        me = sup.get_fully_qualified_name()
        assert sup.rejected == {me: 1}
        pub.publish(ChassisState(seq=100, run_id=7))
        assert _spin_until(executor, lambda: sup.last_tick == 100, 10), sup.last_tick
        summary = sup.summary()
        assert not summary.passed and f"1 at {me}" in summary.headline(), summary.headline()
    finally:
        executor.shutdown()
        sup.destroy_node()
        feeder.destroy_node()
