"""Bad input never reaches the model: rejected, counted, reported; missing input times out."""
from __future__ import annotations

import math

import numpy as np
import pytest
import rclpy
from aero_rig_msgs.msg import AeroLoad, ChassisState, PostState, RigEvent
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter

from aero_rig_nodes.nodes.aero_load import AeroLoader
from aero_rig_nodes.apps.graph import make_executor, overrides
from aero_rig_nodes.nodes.car_plant import CarPlant
from aero_rig_nodes.physics import DiscreteAeroFilter, DiscreteQuarterCar, RigParams

from support.rig import IDEAL_POST

pytestmark = [pytest.mark.ros, pytest.mark.timeout(90)]
DT = 1e-3


def _events(graph, code):
    return [e for e in graph.events if e.code == code]


def test_nan_and_out_of_range_posts_are_rejected_and_the_last_valid_road_held(rig_graph, ros_context):
    graph = rig_graph(aero=False, with_post=False, plant={"max_road_disp_m": 0.05})
    feeder = rclpy.create_node("test_post_feeder", context=ros_context)
    pub = feeder.create_publisher(PostState, "post_state", 100)
    graph.executor.add_node(feeder)
    road = 0.01 * np.sin(np.arange(40) * 0.3)
    sent = road.copy()
    sent[5], sent[8], sent[9] = math.nan, 0.2, math.inf  # NaN, beyond 0.05 m, Inf
    assert graph.spin_until(lambda: graph.plant.k >= 1 and pub.get_subscription_count() > 0, 20)
    for k, r in enumerate(sent):
        pub.publish(PostState(seq=k, displacement_m=float(r)))
    assert graph.spin_until(lambda: len(graph.corners) >= 41, 30), len(graph.corners)
    held = road.copy()
    held[5], held[8], held[9] = road[4], road[7], road[7]
    ref = DiscreteQuarterCar.from_params(RigParams.paper(), DT, with_wing_mass=False).simulate(held)
    y = np.array([c.sprung_disp_m for c in sorted(graph.corners, key=lambda c: c.seq)])
    assert np.all(np.isfinite(y))
    assert np.max(np.abs(y[1:41] - ref[:, 0])) < 1e-12
    assert graph.plant.post_guard.rejected == 3
    # Reports are rate-limited on the wall clock: the first at once, those within a second of
    # it in one event after, whose value is the node's total. How the three fall into events
    # depends on the machine (a stall between them gives three events, none gives two); what
    # must hold either way: every rejection reported once, the first at once, the total last.
    assert graph.spin_until(lambda: any(e.value == 3 for e in _events(graph, "rejected_input")), 10)
    rejected = _events(graph, "rejected_input")
    similar = [int(e.text.split("(+")[1].split(" similar")[0]) if "(+" in e.text else 0 for e in rejected]
    assert sum(1 + n for n in similar) == 3 and len(rejected) <= 3, [e.text for e in rejected]
    assert "post_state.displacement_m = nan" in rejected[0].text and rejected[0].value == 1
    assert "post_state.displacement_m = inf" in rejected[-1].text and rejected[-1].value == 3
    graph.executor.remove_node(feeder)
    feeder.destroy_node()


def test_loader_rejects_non_finite_heave_and_holds_its_last_state(ros_context):
    loader = AeroLoader(context=ros_context, parameter_overrides=overrides({"wait_for_nodes": ["test_probe"]}))
    probe = rclpy.create_node("test_probe", context=ros_context)
    got, events = [], []
    probe.create_subscription(AeroLoad, "aero_load", got.append, 100)
    probe.create_subscription(RigEvent, "rig_events", events.append, 100)
    pub = probe.create_publisher(ChassisState, "chassis_state", 100)
    ex = make_executor(ros_context)
    for n in (loader, probe):
        ex.add_node(n)
    try:
        end = 200
        while pub.get_subscription_count() == 0 and end:
            ex.spin_once(timeout_sec=0.05)
            end -= 1
        for k, vel in enumerate([0.1, 0.2, math.nan, 0.3]):
            pub.publish(ChassisState(seq=k, heave_vel_mps=vel))
        for _ in range(400):
            if len(got) >= 4 and events:
                break
            ex.spin_once(timeout_sec=0.05)
        assert [m.seq for m in got] == [0, 1, 2, 3]
        # The NaN tick holds the last valid heave velocity: the filter sees 0.1, 0.2, 0.2, 0.3.
        ref = DiscreteAeroFilter.from_params(RigParams.paper().wing, DT).filter([0.1, 0.2, 0.2, 0.3])
        assert np.max(np.abs([m.circulatory_force_n for m in got] - ref)) < 1e-12
        assert any(e.code == "rejected_input" and "heave_vel_mps = nan" in e.text for e in events)
        assert loader.guard.rejected == 1
    finally:
        for n in (loader, probe):
            ex.remove_node(n)
            n.destroy_node()


def test_missing_post_publisher_gives_a_timeout_event_not_a_hang(rig_graph):
    graph = rig_graph(aero=False, with_post=False, plant={"input_timeout_s": 0.3})
    assert graph.spin_until(lambda: _events(graph, "input_timeout"), 20)
    event = _events(graph, "input_timeout")[0]
    assert event.severity == RigEvent.SEVERITY_FAULT and "post_state seq 0" in event.text
    assert graph.plant.k == 1  # published the rest state, integrated nothing


def test_invalid_physics_parameter_is_refused_naming_key_and_value(ros_context):
    # The declared range (the core's physical bound) refuses it first, naming key, range and value.
    with pytest.raises(InvalidParameterValueException, match=r"quarter_car\.sprung_mass_kg out of range.*-40"):
        CarPlant("quarter_car_plant", context=ros_context,
                        parameter_overrides=[Parameter("quarter_car.sprung_mass_kg", value=-40.0)])


def test_aero_rate_too_low_for_the_requested_accuracy_is_refused(ros_context):
    with pytest.raises(ValueError, match="aero filter rate 20 Hz"):
        AeroLoader(context=ros_context, parameter_overrides=overrides({"rate_hz": 20.0, "accuracy_f_max_hz": 5.0}))


def test_post_stroke_interlock_trips_and_holds_the_post(rig_graph):
    post = {**IDEAL_POST, "test.signal": "sine", "test.amplitude_m": 0.01, "test.frequency_hz": 2.0, "test.duration_s": 0.5,
            "test.taper_s": 0.0,
            "interlock_stroke_m": 0.005}
    graph = rig_graph(aero=True, post=post)
    assert graph.run_ticks(501, 60)
    trips = _events(graph, "post_stroke")
    assert len(trips) == 1 and trips[0].severity == RigEvent.SEVERITY_TRIP
    assert graph.post.hold and trips[0].value == pytest.approx(0.005, abs=1e-3)
    held = sorted(graph.corners, key=lambda c: c.seq)[-50:]
    assert len({c.road_disp_m for c in held}) == 1  # the post stands still in HOLD


def test_suspension_travel_interlock_trips_from_the_plant(rig_graph):
    post = {**IDEAL_POST, "test.signal": "step", "test.amplitude_m": 0.01, "test.duration_s": 0.3}
    graph = rig_graph(aero=True, post=post, plant={"suspension_travel_limit_m": 0.002})
    assert graph.run_ticks(301, 60)
    trips = _events(graph, "suspension_travel")
    assert len(trips) == 1 and abs(trips[0].value) > 0.002
    assert graph.spin_until(lambda: graph.post.hold, 5)


def test_air_speed_change_at_run_time_rescales_the_steady_load(rig_graph):
    graph = rig_graph(aero=True, post={"test.signal": "step", "test.amplitude_m": 0.0, "test.duration_s": 5.0})
    assert graph.run_ticks(50, 30)
    d0 = graph.loader.steady_n
    result = graph.loader.set_parameters([Parameter("wing.air_speed_mps", value=30.0)])[0]
    assert result.successful
    assert graph.loader.steady_n == pytest.approx(d0 * (30.0 / 50.0) ** 2)
    bad = graph.loader.set_parameters([Parameter("wing.air_speed_mps", value=-3.0)])[0]
    assert not bad.successful and "wing.air_speed_mps out of range" in bad.reason and "-3.0" in bad.reason
    assert graph.loader.steady_n == pytest.approx(d0 * (30.0 / 50.0) ** 2)  # the refused value changed nothing


def test_a_start_up_parameter_changed_at_run_time_is_refused_not_ignored(rig_graph):
    graph = rig_graph(aero=True, post={"test.signal": "step", "test.amplitude_m": 0.0, "test.duration_s": 5.0})
    assert graph.run_ticks(20, 30)
    for node, name, value in ((graph.plant, "quarter_car.sprung_mass_kg", 45.0),
                              (graph.post, "test.amplitude_m", 0.02), (graph.loader, "rate_hz", 500.0)):
        before = node.get_parameter(name).value
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful, name
        assert f"{name} is read when the node starts" in result.reason and "restart" in result.reason
        assert node.get_parameter(name).value == before          # nothing changed
    ok = graph.loader.set_parameters([Parameter("wing.air_speed_mps", value=40.0)])[0]
    assert ok.successful                                          # the one the loader applies while running
