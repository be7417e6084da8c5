"""Plant node model, offline simulator and the plant <-> aero loop with its sample delay."""

from __future__ import annotations

import control
import numpy as np
import pytest

from aero_rig_nodes.physics import (
    CORNER_FIELDS, DiscreteAeroFilter, DiscreteQuarterCar, OfflineSimulator, RigParams, mechanical_ss,
    node_loop_ss, quarter_car_ss, run_node_loop, simulate_node_loop, static_tire_load_N,
)

RIG = RigParams.paper()


def test_streaming_plant_equals_vectorised_twin() -> None:
    rng = np.random.default_rng(7)  # this test's own inputs, whatever ran before it
    plant = DiscreteQuarterCar.from_params(RIG, 1e-3)
    road, force = 0.01 * rng.standard_normal(3000), 100 * rng.standard_normal(3000)
    twin = plant.simulate(road, force)
    stepped = np.array([plant.step(r, f) for r, f in zip(road, force)])
    assert np.max(np.abs(twin[:, :4] - stepped[:, :4])) < 1e-12   # m and m/s: identical to rounding
    scale = np.max(np.abs(stepped), axis=0)
    assert np.all(np.abs(twin - stepped) <= 1e-11 * scale)     # every field, relative
    assert stepped.shape[1] == len(CORNER_FIELDS)


def test_plant_matches_controls_zoh_sampling_at_the_end_of_each_tick() -> None:
    rng = np.random.default_rng(7)  # this test's own inputs, whatever ran before it
    dt = 2e-3
    plant = DiscreteQuarterCar.from_params(RIG, dt)
    road, force = 0.01 * rng.standard_normal(500), 50 * rng.standard_normal(500)
    ours = np.array([plant.step(r, f) for r, f in zip(road, force)])
    sysd = mechanical_ss(RIG.quarter_car, RIG.wing).sample(dt, "zoh")
    t = np.arange(501) * dt
    ref = control.forced_response(sysd, t, np.vstack([np.append(road, 0), np.append(force, 0)]),
                                  return_states=True)
    assert np.max(np.abs(ours[:, 0] - ref.states[0, 1:])) < 1e-15
    assert np.max(np.abs(ours[:, 2] - ref.states[2, 1:])) < 1e-13
    # accelerations are the left limits: state at t_k+1 with the inputs held over the tick
    c, d = np.asarray(sysd.C)[4], np.asarray(sysd.D)[4]
    left = c @ ref.states[:, 1:] + d @ np.vstack([road, force])
    assert np.max(np.abs(ours[:, 4] - left)) < 1e-10
    assert np.allclose(ours[:, 9], ours[:, 8] + static_tire_load_N(RIG))


def test_offline_simulator_equals_control_on_random_input() -> None:
    rng = np.random.default_rng(7)  # this test's own inputs, whatever ran before it
    dt = 1e-3
    road = 0.01 * rng.standard_normal(1500)
    sim = OfflineSimulator(RIG, dt)
    ours = sim.run(road)
    sysd = quarter_car_ss(RIG.quarter_car, RIG.wing).sample(dt, "zoh")
    ref = control.forced_response(sysd, np.arange(road.size) * dt, np.vstack([road, 0 * road]))
    scale = np.max(np.abs(ref.outputs), axis=1)
    assert np.all(np.max(np.abs(ours.T - ref.outputs), axis=1) <= 1e-10 * scale)
    subset = OfflineSimulator(RIG, dt, outputs=("tire_load_change_N",)).run(road, 0.0)
    assert np.allclose(subset[:, 0], ours[:, sim.outputs.index("tire_load_change_N")], rtol=0, atol=1e-9)


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_node_loop_closed_form_equals_streaming_objects(delay: int) -> None:
    rng = np.random.default_rng(7)  # this test's own inputs, whatever ran before it
    dt = 1e-3
    road = np.concatenate([np.zeros(10), np.full(1000, 0.01), 0.005 * rng.standard_normal(1000)])
    plant = DiscreteQuarterCar.from_params(RIG, dt)
    aero = DiscreteAeroFilter.from_params(RIG.wing, dt, "tustin")
    streamed = run_node_loop(plant, aero, road, delay)
    closed = simulate_node_loop(RIG, road, dt, "tustin", delay_samples=delay)
    assert np.max(np.abs(streamed[:, 0] - closed[:, 0])) < 1e-12          # metres
    scale = np.max(np.abs(streamed), axis=0)
    assert np.all(np.abs(streamed - closed) <= 1e-10 * scale)


def test_loop_delay_effect_vanishes_as_the_rate_rises() -> None:
    """Sample-and-hold in the loop is a first-order error in dt against the continuous loop."""
    errors = []
    for rate in (250, 500, 1000):
        dt = 1 / rate
        n = int(1.5 * rate)
        road = np.full(n, 0.01)
        loop = simulate_node_loop(RIG, road, dt, "tustin")
        cont = OfflineSimulator(RIG, dt, outputs=("sprung_disp_m",)).run(np.full(n + 1, 0.01))[1:, 0]
        errors.append(np.max(np.abs(loop[:, 0] - cont)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.15)
    assert errors[2] < 5e-5


def test_zero_gain_filter_leaves_the_plant_alone_and_the_real_one_does_not() -> None:
    """With the filter's output zeroed the loop is the plant (m_s + m_a) with no downforce, as
    python-control's ZOH of the 4-state car gives it; the real filter changes the 10 mm step peak
    by ~0.8 mm (15.04 -> 14.24 mm)."""
    rng = np.random.default_rng(7)  # this test's own inputs, whatever ran before it
    dt = 1e-3
    road = np.concatenate([np.zeros(10), np.full(1500, 0.01), 0.005 * rng.standard_normal(1000)])
    real = DiscreteAeroFilter.from_params(RIG.wing, dt)
    a, b, c, d = (np.asarray(m, float) for m in (real.sysd.A, real.sysd.B, real.sysd.C, real.sysd.D))
    zero = DiscreteAeroFilter(control.ss(a, b, 0 * c, 0 * d, dt))
    looped = run_node_loop(DiscreteQuarterCar.from_params(RIG, dt), zero, road)
    sysd = mechanical_ss(RIG.quarter_car, RIG.wing).sample(dt, "zoh")
    t = np.arange(road.size + 1) * dt
    alone = control.forced_response(sysd, t, np.vstack([np.append(road, 0), np.zeros(road.size + 1)]),
                                    return_states=True).states[:, 1:]   # corner k is the state at t_k+1
    assert np.all(looped[:, -1] == 0.0)                                 # no force applied
    assert np.max(np.abs(looped[:, :2] - alone[:2].T)) < 1e-14          # metres
    assert np.max(np.abs(looped[:, 2:4] - alone[2:4].T)) < 1e-12        # m/s
    with_aero = simulate_node_loop(RIG, road, dt)
    assert np.max(np.abs(with_aero[:, 0] - alone[0])) > 5e-4
    assert node_loop_ss(RIG, dt).nstates == 6                           # 4 car + 2 wake-lag states


def test_static_tire_load_has_the_steady_downforce_only_with_the_wing():
    rig = RigParams.paper()
    weight = 9.80665 * (40.0 + 8.0)                             # g (m_s + m_u)
    assert DiscreteQuarterCar.from_params(rig, 1e-3, with_wing_mass=False).static_tire_load_N == pytest.approx(weight)
    downforce = 0.5 * 1.204 * 50.0**2 * 0.241 * 1.0 * 0.6762   # Eq. 14: 1/2 rho U^2 c span CL
    assert DiscreteQuarterCar.from_params(rig, 1e-3).static_tire_load_N == pytest.approx(weight + downforce)
