"""Bad input and faults on the 7-post rig, per node: a NaN post, a post or loader of an id the
car has not, a missing post, a dead loader. Each is rejected or timed out with the culprit
named; nothing non-finite reaches the car."""
from __future__ import annotations

import math

import numpy as np
import pytest
import rclpy
from aero_rig_msgs.msg import AeroLoad, PostState, RigEvent

from support.rig import IDEAL_POST

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]
N = 400
SINE = {**IDEAL_POST, "test.signal": "sine", "test.amplitude_m": 0.004, "test.frequency_hz": 2.0, "test.duration_s": N / 1000,
        "test.taper_s": 0.0,
        "test.mode": "warp"}


def _events(graph, code):
    return [e for e in graph.events if e.code == code]


def _feeder(graph, ctx, *topics):
    """One node publishing (type, topic) pairs into the graph; the publishers, once matched."""
    node = rclpy.create_node("test_feeder", context=ctx)
    pubs = [node.create_publisher(msg_type, topic, 100) for msg_type, topic in topics]
    graph.executor.add_node(node)
    assert graph.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs), 20)
    return pubs


def _drop(graph, node):
    """Take a node out of the graph (as if it never ran, or died)."""
    graph.drop(node)


def test_a_nan_post_value_is_rejected_and_the_corner_holds_its_last_road(rig_graph, ros_context):
    graph = rig_graph(rig="seven_post", post=SINE)
    _drop(graph, graph.posts[2])  # corner RL is fed by hand, within the plant's input window
    (pub,) = _feeder(graph, ros_context, (PostState, "post_state"))
    road = 0.004 * np.sin(np.arange(N) * 0.05)
    sent = road.copy()
    sent[100] = math.nan
    for k, r in enumerate(sent):
        assert graph.spin_until(lambda: graph.plant.k > k - 16, 20), (k, graph.plant.k)
        pub.publish(PostState(seq=k, corner=2, displacement_m=float(r)))
    assert graph.run_ticks(N + 1, 60), graph.plant.k
    assert graph.spin_until(lambda: len(graph.corners) >= 4 * (N + 1), 10)
    rl = [c.road_disp_m for c in sorted(graph.corners, key=lambda c: c.seq) if c.corner == 2]
    assert rl[101] == road[99] and rl[100] == road[99]  # tick 100's NaN: the last valid road held
    assert np.all(np.isfinite([c.sprung_disp_m for c in graph.corners]))
    assert graph.plant.post_guard.rejected == 1


def test_a_post_or_loader_id_the_car_has_not_is_rejected_naming_it(rig_graph, ros_context):
    graph = rig_graph(rig="seven_post", post=SINE)
    post, aero = _feeder(graph, ros_context, (PostState, "post_state"), (AeroLoad, "aero_load"))
    post.publish(PostState(seq=1, corner=7))
    aero.publish(AeroLoad(seq=1, loader=5))
    assert graph.run_ticks(N + 1, 60)
    assert graph.spin_until(lambda: len(_events(graph, "rejected_input")) >= 2, 10)
    texts = " | ".join(e.text for e in _events(graph, "rejected_input"))
    assert "post_state of corner 7 (this car has 4)" in texts and "aero_load of loader 5 (this car has 3)" in texts


def test_a_missing_post_times_out_naming_its_corner(rig_graph):
    graph = rig_graph(rig="seven_post", post=SINE, plant={"input_timeout_s": 0.5})
    _drop(graph, graph.posts[3])  # RR never comes
    assert graph.spin_until(lambda: _events(graph, "input_timeout"), 30)
    event = _events(graph, "input_timeout")[0]
    assert event.severity == RigEvent.SEVERITY_FAULT and "post_state seq 0 of corner RR from /road_post_rr" in event.text
    assert graph.plant.k == 1  # the rest state went out; nothing was integrated without RR


def test_a_dead_loader_times_out_naming_it(rig_graph):
    graph = rig_graph(rig="seven_post", post=SINE, plant={"input_timeout_s": 0.5})
    assert graph.run_ticks(50, 30)
    _drop(graph, graph.loaders[2])  # the rear loader stops answering
    assert graph.spin_until(lambda: _events(graph, "input_timeout"), 30)
    text = _events(graph, "input_timeout")[0].text
    assert "aero_load seq" in text and text.endswith("of loader rear from /aero_load_rear"), text  # not all three
