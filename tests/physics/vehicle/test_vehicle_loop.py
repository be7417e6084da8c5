"""The plant <-> three loaders loop: closed form against the streaming objects, and against
the continuous car as the rate rises."""

from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics import RigParams, simulate_node_loop
from aero_rig_nodes.physics.vehicle import (CarParams, CarSimulator, DiscreteCar, LoaderModel,
                                            VehicleConfig, loop_labels, run_car_loop, simulate_car_loop)

SEED = 11  # each call its own generator: the inputs must not depend on which tests ran before


def planar(params: CarParams) -> VehicleConfig:
    """The race car with its map made planar (the spline of a planar table is exactly planar,
    so the streaming loaders' map equals its linearisation and both loop forms must agree)."""
    m = params.aero.map
    f, r = np.meshgrid(m.front_ride_height_m, m.rear_ride_height_m, indexing="ij")
    front = 980 - 8000 * (f - 0.02) + 3000 * (r - 0.04)
    rear = 1470 - 2000 * (f - 0.02) - 6000 * (r - 0.04)
    new = m.replace(front_downforce_N=tuple(front.ravel()), rear_downforce_N=tuple(rear.ravel()))
    return VehicleConfig.from_car_params(params.replace(aero=params.aero.replace(map=new)))


def inputs(n: int, nc: int = 4):
    road = np.zeros((n, nc))
    road[20:] = 0.004
    road[400:] += 0.002 * np.random.default_rng(SEED).standard_normal((n - 400, nc))
    road_vel = np.gradient(road, axis=0) / 1e-3
    acc = np.column_stack([-8.0 * np.sin(np.linspace(0, 6, n)), 6.0 * np.sin(np.linspace(0, 3, n))])
    return road, road_vel, acc


@pytest.mark.parametrize("delay", [0, 1, 3])
@pytest.mark.parametrize("method", ["tustin", "zoh"])
def test_closed_form_equals_streaming_objects(race_params: CarParams, delay: int, method: str) -> None:
    cfg = planar(race_params)
    dt, n = 1e-3, 2000
    road, road_vel, acc = inputs(n)
    closed = simulate_car_loop(cfg, road, dt, method, road_vel_mps=road_vel, accel_mps2=acc, delay_samples=delay)
    plant = DiscreteCar(cfg, dt)
    loaders = [LoaderModel(j, cfg, dt, method) for j in range(3)]
    streamed = run_car_loop(plant, loaders, road, road_vel_mps=road_vel, accel_mps2=acc, delay_samples=delay)
    labels = loop_labels(cfg)
    metres = [i for i, name in enumerate(labels) if "_m[" in name or name.endswith("_m")]
    assert np.max(np.abs(closed[:, metres] - streamed[:, metres])) < 1e-12
    # Every channel to 5e-10 of its own range: the modal closed form and the streaming step
    # round differently; over 12 road realizations the worst was 1.9e-10 (roll rate, ZOH,
    # one tick of delay), which a fixed 1e-10 failed on some of them.
    scale = np.maximum(np.max(np.abs(streamed), axis=0), 1e-9)
    assert np.all(np.abs(closed - streamed) <= 5e-10 * scale)
    assert np.max(np.abs(streamed[:, labels.index("pitch_rad")])) > 1e-4          # the test moves the car


def test_quarter_car_config_loop_is_physics_loop() -> None:
    rig = RigParams.paper()
    road = np.concatenate([np.zeros(5), np.full(1200, 0.01)])
    ours = simulate_car_loop(VehicleConfig.from_rig_params(rig), road[:, None], 1e-3)
    ref = simulate_node_loop(rig, road, 1e-3)
    assert np.max(np.abs(ours[:, :9] - ref[:, :9])) <= 1e-12 * np.max(np.abs(ref[:, :9]))
    assert np.allclose(ours[:, -1], ref[:, -1], rtol=0, atol=1e-9)


def test_sampled_loop_converges_to_the_continuous_car(race: VehicleConfig) -> None:
    """The node loop (sampled loaders, ideal actuators) against car_ss (aero closed inside):
    the sample-held feedback is a first-order error in dt, so halving dt halves it."""
    cfg = race.with_(loader_bandwidth_hz=0.0)
    errors = []
    for rate in (1000, 2000, 4000):
        dt, n = 1.0 / rate, int(0.6 * rate)
        road = np.full((n, 4), 0.005)
        road[:, 2:] = 0.0                                          # front posts only: heave + pitch
        loop = simulate_car_loop(cfg, road, dt)
        sim = CarSimulator(cfg, dt, outputs=("pitch_rad", "heave_m"))
        cont = sim.run_road(np.vstack([road, road[-1:]]))[1:]      # the continuous car at t_k+1
        labels = loop_labels(cfg)
        errors.append(np.max(np.abs(loop[:, labels.index("pitch_rad")] - cont[:, 0])))
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.2)
    assert errors[2] < 2e-3 * 0.005                                # tiny against ~5 mrad of pitch
