"""Nothing bad gets in, in one process: strays are rejected and counted, never waited for;
inputs beyond physical ranges are refused with a clear message, repeated ones rate-limited."""
from __future__ import annotations

import numpy as np
import pytest
import rclpy
from aero_rig_msgs.msg import ChassisState, PostState
from std_msgs.msg import Float64

from aero_rig_nodes.cli import discrepancy, rig_report

from support.rig import IDEAL_POST

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]
N = 2000


def _feeder(graph, ros_context, msg_type, topic):
    node = rclpy.create_node("test_stray_feeder", context=ros_context)
    pub = node.create_publisher(msg_type, topic, 1000)
    graph.executor.add_node(node)
    assert graph.spin_until(lambda: pub.get_subscription_count() > 0, 20)
    return pub


def _codes(graph, code):
    return [e for e in graph.events if e.code == code]


def test_a_plant_tick_from_the_far_future_is_rejected_and_the_run_fails_but_completes(rig_graph, ros_context):
    graph = rig_graph(aero=True, supervise=True, post={**IDEAL_POST, "test.signal": "step", "test.duration_s": N / 1000})
    progress = _feeder(graph, ros_context, ChassisState, "plant_progress")
    chassis = _feeder(graph, ros_context, ChassisState, "chassis_state")
    assert graph.run_ticks(100, 30)
    # One stray plant tick on each: a naive post would run to the end, a naive loader skip ahead.
    progress.publish(ChassisState(seq=10**12))
    chassis.publish(ChassisState(seq=10**12))
    assert graph.run_ticks(N + 1, 60), graph.plant.k  # the run goes on to its end
    # the post, the loader and the supervisor (which counts the plant's ticks) each refuse it
    assert graph.spin_until(lambda: graph.supervisor.complete() and len(graph.supervisor.rejected) == 3, 10)
    assert graph.post.chassis_guard.rejected == 1 and graph.post.plant_seq < N + 1
    assert graph.loader.guard.rejected == 1
    assert graph.supervisor.last_tick <= N + 1
    summary = graph.summary()
    assert not summary.passed and "1 at /road_post" in summary.reason and "1 at /aero_load" in summary.reason
    assert f"1 at {graph.supervisor.get_fully_qualified_name()}" in summary.reason


def test_a_flood_of_future_post_states_does_not_wedge_the_plant(rig_graph, ros_context):
    graph = rig_graph(aero=True, post={**IDEAL_POST, "test.signal": "step", "test.duration_s": N / 1000})
    pub = _feeder(graph, ros_context, PostState, "post_state")
    assert graph.run_ticks(100, 30)
    for k in range(10**6, 10**6 + 500):  # more than the plant's input window
        pub.publish(PostState(seq=k, corner=0, displacement_m=0.3))
    assert graph.run_ticks(N + 1, 60), graph.plant.k  # not deadlocked: the real posts still fit
    # (as many as reached the plant's input queue; the rest the middleware dropped there)
    assert graph.plant.post_guard.rejected > 0
    assert max(abs(c.road_disp_m) for c in graph.corners) <= 0.0100001  # none of the strays' 0.3 m got in


def test_messages_of_another_run_are_ignored_and_counted(rig_graph, ros_context):
    graph = rig_graph(aero=False, post={**IDEAL_POST, "test.signal": "step", "test.duration_s": 0.5})
    pub = _feeder(graph, ros_context, PostState, "post_state")
    assert graph.run_ticks(10, 30)
    for k in range(10, 30):
        pub.publish(PostState(seq=k, run_id=77, corner=0, displacement_m=0.2))
    assert graph.run_ticks(501, 30)
    assert graph.plant.run.foreign == 20 and graph.plant.post_guard.rejected == 0
    assert graph.spin_until(lambda: _codes(graph, "foreign_run"), 5)
    assert max(abs(c.road_disp_m) for c in graph.corners) <= 0.0100001


def test_air_speeds_beyond_the_physical_range_are_refused_and_their_flood_rate_limited(rig_graph, ros_context):
    graph = rig_graph(aero=True, post={**IDEAL_POST, "test.signal": "step", "test.amplitude_m": 0.0, "test.duration_s": 4.0})
    pub = _feeder(graph, ros_context, Float64, "air_speed")
    assert graph.run_ticks(50, 30)
    d0 = graph.loader.steady_n
    for value in [1e300, float("inf"), -3.0]:  # today: OverflowError kills the loader
        pub.publish(Float64(data=value))
        assert graph.spin_until(lambda: graph.loader.speed_guard.rejected >= 1, 10)
    assert graph.spin_until(lambda: graph.loader.speed_guard.rejected == 3, 10)
    for _ in range(500):  # a flood of 1e6 m/s (today: 3000 WARN events in 4 s)
        pub.publish(Float64(data=1e6))
        graph.executor.spin_once(timeout_sec=0.002)
    assert graph.spin_until(lambda: graph.loader.speed_guard.rejected >= 200, 20), graph.loader.speed_guard
    assert graph.run_ticks(1500, 30)  # the loader is alive and ticking
    assert graph.loader.steady_n == d0 and graph.loader.air_speed_mps == 50.0
    rejected = _codes(graph, "rejected_input")
    assert 1 <= len(rejected) <= 6, [e.text for e in rejected]  # about one a second, with the count
    assert "air_speed = 1e+300: wing.air_speed_mps = 1e+300: must be > 0 and <= 150" in rejected[0].text


def test_a_heave_acceleration_of_1e300_is_rejected_by_the_loader(rig_graph, ros_context):
    graph = rig_graph(aero=True, with_post=False, plant={"input_timeout_s": 30.0})
    pub = _feeder(graph, ros_context, ChassisState, "chassis_state")
    k = graph.loader.last_seq + 1
    pub.publish(ChassisState(seq=k, heave_vel_mps=0.1, heave_acc_mps2=1e300))
    assert graph.spin_until(lambda: graph.loader.guard.rejected == 1 and _codes(graph, "rejected_input"), 10)
    assert "heave_acc_mps2 = 1e+300 beyond" in _codes(graph, "rejected_input")[0].text


def _csv(path, n, **override):
    t = np.arange(n) * 1e-3
    channels = {"road_m": np.zeros(n), "sprung_m": np.zeros(n), "unsprung_m": np.zeros(n), **override}
    np.savetxt(path, np.column_stack([t, *channels.values()]), delimiter=",",
               header=",".join(["time_s", *channels]), comments="", fmt="%.17g")
    return path


@pytest.mark.parametrize("tool", [rig_report.main, discrepancy.main], ids=["rig_report", "discrepancy"])
def test_csv_cells_beyond_physical_bounds_are_one_line(tool, tmp_path, capsys):
    road = np.zeros(3000)
    road[1200] = 1e300
    path = _csv(tmp_path / "huge.csv", 3000, road_m=road)
    args = [str(path), "--out", str(tmp_path / "r"), "--quiet"] if tool is rig_report.main else [str(path), "--quiet"]
    assert tool(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "column road_m has 1 value(s) beyond +/-1 m, first 1e+300 at data row 1201" in err[0]


def test_a_three_row_csv_is_too_short_for_the_discrepancy_loop(tmp_path, capsys):
    path = _csv(tmp_path / "tiny.csv", 3)
    assert discrepancy.main([str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert str(path) in err and "too short for the discrepancy loop" in err and "Traceback" not in err
