"""DiscreteCar: exact ZOH, the vectorised twin, tick semantics, no per-tick allocation."""

from __future__ import annotations

import tracemalloc

import control
import numpy as np

from aero_rig_nodes.physics.vehicle import CarState, DiscreteCar, VehicleConfig, plant_ss, static_tire_load_N


def test_step_is_controls_zoh_sample_at_the_end_of_each_tick(race: VehicleConfig) -> None:
    dt, n = 1e-3, 400
    car = DiscreteCar(race, dt)
    rng = np.random.default_rng(4)
    road, force = 0.003 * rng.standard_normal((n, 4)), 200 * rng.standard_normal((n, 3))
    rows = np.array([np.array(car.step(r, f).sprung_disp_m) for r, f in zip(road, force)])
    sysd = plant_ss(race).sample(dt, "zoh")
    u = np.hstack([road, force, np.zeros((n, 4))])
    ref = control.forced_response(sysd, np.arange(n + 1) * dt, np.vstack([u, u[-1:]]).T, return_states=True)
    heights = (np.asarray(sysd.C)[:4] @ ref.states)[:, 1:].T
    assert np.max(np.abs(rows - heights)) < 1e-14


def test_vectorised_twin_equals_streaming(race: VehicleConfig) -> None:
    dt, n = 1e-3, 3000
    rng = np.random.default_rng(8)
    road, force, vel = (0.002 * rng.standard_normal((n, 4)), 100 * rng.standard_normal((n, 3)),
                        0.05 * rng.standard_normal((n, 4)))
    car = DiscreteCar(race, dt)
    twin = car.simulate(road, force, vel)
    stepped = []
    for r, f, v in zip(road, force, vel):
        car.step(r, f, v)
        stepped.append(np.concatenate([car.output_vector, car.current.tire_load_N]))
    stepped = np.array(stepped)
    assert np.max(np.abs(twin[:, :28] - stepped[:, :28])) < 1e-12
    assert np.all(np.abs(twin - stepped) <= 1e-10 * np.maximum(np.max(np.abs(stepped), axis=0), 1e-12))


def test_current_state_views_and_reset(race: VehicleConfig) -> None:
    car = DiscreteCar(race, 1e-3)
    state = car.current
    assert isinstance(state, CarState) and np.allclose(state.tire_load_N, static_tire_load_N(race))
    car.step(np.full(4, 0.01), np.zeros(3))
    assert state.sprung_disp_m is car.current.sprung_disp_m          # the same views, updated in place
    kept = car.current.copy()
    car.step(np.full(4, 0.01), np.zeros(3))
    assert not np.allclose(kept.chassis_disp, car.current.chassis_disp)
    car.reset()
    assert np.all(car.current.chassis_disp == 0) and np.all(car.current.ride_height_change_m == 0)
    # ride height = body at the axle line - road under the axle (held road: left limit)
    car.step(np.full(4, 0.01), np.zeros(3))
    rh = car.current.ride_height_change_m
    assert np.allclose(rh[0], car.current.chassis_disp[0] - race.axle_x_m[0] * car.current.chassis_disp[1] - 0.01)


def test_step_allocates_nothing(race: VehicleConfig) -> None:
    """Three measurements, the least of each kept: tracemalloc traces every thread, and a test
    worker's messaging thread once put a 1.4 kB peak into one (a clean clone's run); what
    ``step`` allocates would be in all three."""
    car = DiscreteCar(race, 1e-3)
    road, force = np.full(4, 0.001), np.zeros(3)
    for _ in range(10):
        car.step(road, force)
    kept, peaks = [], []
    for _ in range(3):
        tracemalloc.start()
        tracemalloc.reset_peak()
        before = tracemalloc.get_traced_memory()[0]
        for _ in range(1000):
            car.step(road, force)
        current, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        kept.append(current - before)
        peaks.append(peak - before)
    # nothing kept (a byte per tick would be 1000 B), and no transient array: a copy of the 47
    # outputs (488 B) or of the 14 x 14 transition matrix (1.7 kB) would show in the peak.
    assert min(peaks) < 480 and min(kept) < 500, (peaks, kept)
