"""Run-time parameter changes: a damper, a spring, the air speed, a loader gain set while the rig
runs take effect at the next tick, and the run's record (events, the bag) says which.

Reference: the physics core's streaming objects stepped tick by tick as the graph runs them
(``DiscreteCar``, ``LoaderModel``), with the car swapped for the changed one (state carried
over) and the loader's speed or gain changed at the tick the event names. The graph must
match it to 1e-12 m; the same loop without the change must not (the change mattered).
"""
from __future__ import annotations

import re

import numpy as np
import pytest
from rclpy.parameter import Parameter

from aero_rig_nodes.bagio.reader import read_arrays
from aero_rig_nodes.physics.vehicle import DiscreteCar, LoaderModel

from support.rig import IDEAL_POST

pytestmark = [pytest.mark.ros, pytest.mark.timeout(180)]
DT = 1e-3
N = 900
SET_AT = 300


def sine_post(n_corners: int) -> tuple[dict, np.ndarray, np.ndarray]:
    """A 4 Hz, 5 mm heave sine: (post overrides, road (N, corners), post velocity)."""
    post = {**IDEAL_POST, "test.signal": "sine", "test.amplitude_m": 0.005, "test.frequency_hz": 4.0,
            "test.duration_s": N * DT, "test.taper_s": 0.0}
    road = np.outer(0.005 * np.sin(2 * np.pi * 4.0 * np.arange(N) * DT), np.ones(n_corners))
    return post, road, np.diff(road, axis=0, prepend=np.zeros((1, n_corners))) / DT


def changed_events(graph) -> list:
    return [e for e in graph.events if e.code == "parameter_changed"]


def event_tick(event) -> int:
    return int(re.search(r"from tick (\d+)", event.text).group(1))


def reference(vehicle, road, vel, *, car_after=None, car_from=None, loader_change=None):
    """Rows k = the car at tick k+1 (sprung displacement per corner). ``car_after`` (a Vehicle)
    replaces the car from step ``car_from``; ``loader_change`` = (tick, speed or None, gain or None)."""
    config = vehicle.config
    plant = DiscreteCar(config, DT)
    loaders = [LoaderModel(j, config, DT) for j in range(len(config.loader_names))]
    speed = config.air_speed_mps
    car, out = plant.current, np.empty(road.shape)
    for k in range(road.shape[0]):
        if loader_change and k == loader_change[0]:
            speed = loader_change[1] or speed
            for ld in loaders:
                ld.variation_gain = loader_change[2] if loader_change[2] is not None else ld.variation_gain
        forces = [ld.step_state(car, speed).applied_change_N for ld in loaders]
        if car_after is not None and k == car_from:
            swapped = DiscreteCar(car_after.config, DT)
            swapped.reset(plant.state)
            plant = swapped
        car = plant.step(road[k], forces, vel[k])
        out[k] = car.sprung_disp_m
    return out


def graph_sprung(graph, n_corners: int) -> np.ndarray:
    corners = sorted(graph.corners, key=lambda c: (c.seq, c.corner))
    return np.array([c.sprung_disp_m for c in corners]).reshape(-1, n_corners)[1:N + 1]


def run_to(graph, ticks: int) -> None:
    assert graph.run_ticks(ticks, 120), graph.plant.k


def test_a_damper_change_takes_effect_at_the_next_tick_and_is_in_the_bag(rig_graph, tmp_path):
    post, road, vel = sine_post(1)
    graph = rig_graph(aero=True, post=post, bag=tmp_path / "bag")
    vehicle = graph.plant.vehicle
    run_to(graph, SET_AT)
    k_at_set = graph.plant.k
    name = "quarter_car.suspension_damping_Nspm"
    result = graph.plant.set_parameters([Parameter(name, value=2400.0)])[0]
    assert result.successful, result.reason
    assert graph.plant.get_parameter(name).value == 2400.0
    run_to(graph, N + 1)
    assert graph.spin_until(lambda: len(graph.corners) >= N + 1 and changed_events(graph), 20)
    (event,) = changed_events(graph)
    start = event_tick(event)
    assert start == k_at_set - 1        # the very next step the plant computes is the new car's
    assert event.value == 2400.0 and "was 1200" in event.text
    got = graph_sprung(graph, 1)
    ref = reference(vehicle, road, vel, car_after=vehicle.changed(name, 2400.0), car_from=start)
    assert np.max(np.abs(got - ref)) < 1e-12
    unchanged = reference(vehicle, road, vel)
    assert np.max(np.abs(unchanged[start:] - ref[start:])) > 1e-5   # the change mattered
    assert np.max(np.abs(unchanged[:start] - ref[:start])) == 0.0    # and not before its tick

    assert graph.spin_until(lambda: graph.supervisor.complete(), 20)
    summary = graph.end_run()
    assert summary.passed and "1 parameter change(s) while running" in summary.reason, summary.reason
    assert [c.text for c in summary.parameter_changes] == [event.text]
    events = read_arrays(tmp_path / "bag", ["/rig_events"])["/rig_events"]
    recorded = [t for c, t in zip(events["code"].tolist(), events["text"].tolist()) if c == "parameter_changed"]
    assert recorded == [event.text]


def test_air_speed_and_loader_gain_take_effect_at_the_tick_they_name(rig_graph):
    post, road, vel = sine_post(1)
    graph = rig_graph(aero=True, post=post)
    vehicle = graph.plant.vehicle
    run_to(graph, SET_AT)
    k_at_set = graph.plant.k
    ok = graph.loader.set_parameters([Parameter("wing.air_speed_mps", value=35.0),
                                      Parameter("load_gain", value=0.5)])
    assert all(r.successful for r in ok), [r.reason for r in ok]
    run_to(graph, N + 1)
    assert graph.spin_until(lambda: len(graph.corners) >= N + 1, 20)
    speed_event, gain_event = changed_events(graph)
    tick = event_tick(speed_event)
    assert event_tick(gain_event) == tick and k_at_set - 1 <= tick <= k_at_set
    ref = reference(vehicle, road, vel, loader_change=(tick, 35.0, 0.5))
    assert np.max(np.abs(graph_sprung(graph, 1) - ref)) < 1e-12
    assert np.max(np.abs(reference(vehicle, road, vel)[tick:] - ref[tick:])) > 1e-6


def test_seven_post_spring_and_loader_gains_at_run_time(rig_graph):
    post, road, vel = sine_post(4)
    graph = rig_graph(rig="seven_post", post={**post, "test.mode": "heave"})
    vehicle = graph.plant.vehicle
    run_to(graph, SET_AT)
    k_at_set = graph.plant.k
    spring = "car.front_axle.spring_rate_Npm"
    assert graph.plant.set_parameters([Parameter(spring, value=90000.0)])[0].successful
    for loader in graph.loaders:
        assert loader.set_parameters([Parameter("load_gain", value=0.0)])[0].successful
    run_to(graph, N + 1)
    assert graph.spin_until(lambda: len(graph.corners) >= 4 * (N + 1) and len(changed_events(graph)) == 4, 20)
    by_source = {e.source: event_tick(e) for e in changed_events(graph)}
    assert by_source["/car_plant"] == k_at_set - 1
    gain_ticks = {t for s, t in by_source.items() if s != "/car_plant"}
    assert len(gain_ticks) == 1    # the three loaders answer the same chassis tick
    (gain_tick,) = gain_ticks
    ref = reference(vehicle, road, vel, car_after=vehicle.changed(spring, 90000.0), car_from=k_at_set - 1,
                    loader_change=(gain_tick, None, 0.0))
    assert np.max(np.abs(graph_sprung(graph, 4) - ref)) < 1e-12


def test_invalid_run_time_values_are_refused_with_the_reason_and_change_nothing(rig_graph):
    graph = rig_graph(rig="seven_post", post={**IDEAL_POST, "test.signal": "step", "test.amplitude_m": 0.0,
                                               "test.duration_s": 5.0})
    run_to(graph, 20)
    plant = graph.plant
    cases = ((plant, "car.front_axle.spring_rate_Npm", -5.0, "out of range"),
             (plant, "car.rear_axle.damper.bump_knee_mps", 0.0, "bump_knee_mps"),
             (plant, "car.front_axle.damper.bump_high_speed_Nspm", 900.0, "no effect on the linear car"),
             (graph.loaders[0], "load_gain", 3.0, "out of range"),
             (graph.loaders[2], "car.aero.air_speed_mps", "fast", "type"))
    for node, name, value, why in cases:
        before = node.get_parameter(name).value
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful and why in result.reason, (name, result.reason)
        assert node.get_parameter(name).value == before
    run_to(graph, 60)
    assert plant.vehicle.value("car.front_axle.spring_rate_Npm") == 65000.0
    assert not changed_events(graph)
