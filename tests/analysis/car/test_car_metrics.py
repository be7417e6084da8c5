"""Grip, platform, aero and damper metrics against direct computations from the model's time response.

The "bag" comes from the lockstep mapping (``car_lockstep``); the numbers it must give are
computed here from the physics core's reference loop run afresh: ``run_car_loop`` (the
streaming plant and loaders; row k is the car at t_k+1 and the loaders' tick k) for
f4_single_seater, and ``simulate_car_loop`` (the vectorised closed form) for paper_corners,
whose flat aero map makes the loop linear. The drive is violent on purpose: heave near the
f4's wheel hop at 8 mm lifts the tyres off the road, so lift-off time and events, time
below the threshold, floor strikes and both damper speed ranges are all exercised.
"""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.analysis.car import (CarReportOptions, aero_metrics, analyse_car_run, body_metrics,
                                         damper_metrics, grip_metrics, ride_height_metrics)
from aero_rig_nodes.physics.vehicle import (DiscreteCar, LoaderModel, loop_labels, run_car_loop,
                                            simulate_car_loop, static_tire_load_N)

from analysis.car.car_lockstep import config_of, lockstep_run
from analysis.car.car_runs import DT_S, model_of, record_of

CORNERS = ("FL", "FR", "RL", "RR")
PLANK_M = 0.012


def _drive(n_s: float = 6.0):
    """Heave 8 mm at 18 Hz plus pitch 3 mm at 3 Hz, faded in and out over 0.5 s, rest either side."""
    t = np.arange(int(round(n_s / DT_S))) * DT_S
    env = np.clip(np.minimum(t - 1.0, n_s - 1.0 - t) / 0.5, 0.0, 1.0)
    env = 0.5 - 0.5 * np.cos(np.pi * env)
    heave, pitch = 0.008 * np.sin(2 * np.pi * 18 * t), 0.003 * np.sin(2 * np.pi * 3 * t)
    road = env[:, None] * (heave[:, None] + pitch[:, None] * np.array([1.0, 1.0, -1.0, -1.0]))
    return road, np.gradient(road, DT_S, axis=0)


def _events(mask) -> int:
    m = np.asarray(mask, bool)
    return int(m[0]) + int(np.sum(m[1:] & ~m[:-1]))


class Direct:
    """The reference loop's response as record rows: row k is the car at t_k (the loop's row k-1)."""

    def __init__(self, car: str):
        params, config = config_of(car)
        self.params, self.config = params, config
        road, vel = _drive()
        self.run = lockstep_run(config, road, DT_S, road_vel_mps=vel)
        if car == "paper_corners":
            out = simulate_car_loop(config, road, DT_S, road_vel_mps=vel)
        else:
            out = run_car_loop(DiscreteCar(config, DT_S), [LoaderModel(j, config, DT_S) for j in range(3)], road,
                               road_vel_mps=vel)
        self.labels = loop_labels(config)
        self.rows = np.vstack([np.zeros((1, out.shape[1])), out[:-1]])
        self.applied = out[:, -3:]                             # the loaders' tick k: row k as it is
        self.static = static_tire_load_N(config)
        self.trim_loader = np.array([LoaderModel(j, config, DT_S).trim_N for j in range(3)])

    def col(self, name: str) -> np.ndarray:
        return self.rows[:, self.labels.index(name)]


@pytest.fixture(scope="module", params=["f4_single_seater", "paper_corners"])
def direct(request):
    return Direct(request.param)


def test_grip_per_corner(direct):
    record = record_of(direct.run)
    grip = grip_metrics(record, model_of(direct.run).static_tire_load_N, threshold_fraction=0.5)
    lifted_somewhere = False
    for c, name in enumerate(CORNERS):
        cpl = direct.col(f"tire_load_change_N[{name}]") + direct.static[c]
        g = grip[name]
        assert g.static_load_N == pytest.approx(direct.static[c], rel=1e-12)
        assert g.load_variation_rms_N == pytest.approx(np.std(cpl), rel=1e-9)
        assert g.dynamic_load_coefficient == pytest.approx(np.std(cpl) / direct.static[c], rel=1e-9)
        assert (g.min_load_N, g.max_load_N) == pytest.approx((cpl.min(), cpl.max()), rel=1e-9, abs=1e-6)
        assert g.time_below_threshold_s == pytest.approx(np.sum(cpl < 0.5 * direct.static[c]) * DT_S, abs=1e-12)
        assert g.lift_off_time_s == pytest.approx(np.sum(cpl < 0) * DT_S, abs=1e-12)
        assert g.lift_off_events == _events(cpl < 0)
        lifted_somewhere |= g.lift_off_events > 0
    assert lifted_somewhere == (direct.config.name == "f4_single_seater")


def test_platform_ride_heights_and_body(direct):
    record = record_of(direct.run)
    trim = direct.config.trim_ride_height_m
    grid = direct.params.aero.map
    floor = (min(grid.front_ride_height_m), min(grid.rear_ride_height_m))
    rh = ride_height_metrics(record, trim_m=tuple(trim), minimum_m=floor, plank_height_m=PLANK_M)
    for i, axle in enumerate(("front", "rear")):
        h = trim[i] + direct.col(f"ride_height_change_m[{axle}]")
        m = rh[axle]
        assert (m.mean_m, m.rms_m, m.min_m, m.max_m, m.range_m) == pytest.approx(
            (h.mean(), h.std(), h.min(), h.max(), np.ptp(h)), rel=1e-9, abs=1e-12)
        assert m.time_below_minimum_s == pytest.approx(np.sum(h < floor[i]) * DT_S, abs=1e-12)
        assert m.floor_strike_events == _events(h < PLANK_M)
        assert m.floor_strike_time_s == pytest.approx(np.sum(h < PLANK_M) * DT_S, abs=1e-12)
    assert rh["front"].floor_strike_events > 0 or direct.config.name == "paper_corners"
    body = body_metrics(record)
    for got, name in ((body.heave_rms_m, "heave_m"), (body.pitch_rms_rad, "pitch_rad"),
                      (body.heave_vel_rms_mps, "heave_vel_mps"), (body.pitch_rate_rms_radps, "pitch_rate_radps"),
                      (body.heave_acc_rms_mps2, "heave_acc_mps2")):
        assert got == pytest.approx(np.std(direct.col(name)), rel=1e-9)
    assert body.heave_vel_peak_mps == pytest.approx(np.max(np.abs(direct.col("heave_vel_mps"))), rel=1e-9)


def test_aero_load_and_balance(direct):
    record = record_of(direct.run)
    aero = aero_metrics(record, model_of(direct.run).config)
    delivered = direct.applied + direct.trim_loader
    total = delivered.sum(axis=1)
    car = direct.params
    x_front, x_rear = car.chassis.cg_to_front_axle_m, -car.chassis.cg_to_rear_axle_m
    loader_x = np.array([car.loaders.front_x_m, car.loaders.front_x_m, car.loaders.rear_x_m])
    front = delivered @ ((loader_x - x_rear) / (x_front - x_rear))     # lever rule to the axles
    balance = front / total
    assert aero.downforce_mean_N == pytest.approx(total.mean(), rel=1e-9)
    assert aero.downforce_rms_N == pytest.approx(total.std(), rel=1e-9)
    assert (aero.balance_mean, aero.balance_rms) == pytest.approx((balance.mean(), balance.std()), rel=1e-9)
    assert aero.loader_delivered_rms_N == pytest.approx(tuple(delivered.std(axis=0)), rel=1e-9)
    trim_balance = direct.config.trim_downforce_N[0] / direct.config.trim_downforce_N.sum()
    assert aero.balance_mean == pytest.approx(trim_balance, abs=0.02)


def test_dampers(direct):
    record = record_of(direct.run)
    dampers = damper_metrics(record, direct.params)
    car = direct.params
    for c, name in enumerate(CORNERS):
        axle = car.front_axle if c < 2 else car.rear_axle
        v = axle.motion_ratio * (direct.col(f"unsprung_vel_mps[{name}]") - direct.col(f"sprung_vel_mps[{name}]"))
        d, knee_b, knee_r = dampers[name], axle.damper.bump_knee_mps, axle.damper.rebound_knee_mps
        assert d.velocity_rms_mps == pytest.approx(np.sqrt(np.mean(v**2)), rel=1e-9)
        assert (d.bump_peak_mps, d.rebound_peak_mps) == pytest.approx((v.max(), -v.min()), rel=1e-9)
        assert d.bump_low_fraction == pytest.approx(np.mean((v > 0) & (v <= knee_b)), abs=1e-12)
        assert d.bump_high_fraction == pytest.approx(np.mean(v > knee_b), abs=1e-12)
        assert d.rebound_low_fraction == pytest.approx(np.mean((v < 0) & (v >= -knee_r)), abs=1e-12)
        assert d.rebound_high_fraction == pytest.approx(np.mean(v < -knee_r), abs=1e-12)
        assert sum(d.histogram_fraction) == pytest.approx(1.0)
        if direct.config.name == "f4_single_seater":   # 8 mm at 18 Hz: well past the 0.05 m/s knees
            assert d.bump_high_fraction > 0.05 and d.rebound_high_fraction > 0.05


def test_a_track_section_window(direct):
    """--window: the metrics of [2, 4) s are the direct numbers of those rows."""
    record = record_of(direct.run).window(2.0, 4.0)
    assert len(record) == 2000 and record.time_s[0] == pytest.approx(2.0)
    rows = slice(2000, 4000)
    grip = grip_metrics(record, direct.static)
    for c, name in enumerate(CORNERS):
        cpl = direct.col(f"tire_load_change_N[{name}]")[rows] + direct.static[c]
        assert grip[name].load_variation_rms_N == pytest.approx(np.std(cpl), rel=1e-9)
        assert grip[name].lift_off_events == _events(cpl < 0)
    analysis = analyse_car_run(record, "section", direct.params, options=CarReportOptions(plank_height_m=PLANK_M))
    h = direct.config.trim_ride_height_m[0] + direct.col("ride_height_change_m[front]")[rows]
    assert analysis.ride_height["front"].min_m == pytest.approx(h.min(), rel=1e-9)
