"""7-post bag arrays -> CarRecord: the tick pairing, streaming in bounded memory, and every way it goes wrong."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aero_rig_nodes.analysis import BagDataError
from aero_rig_nodes.analysis.car import BYTES_PER_TICK, CarRecordBuilder, car_record_from_bag_arrays, corners_in_bag
from aero_rig_nodes.physics.vehicle import CarParams, DiscreteCar, LoaderModel, VehicleConfig, loop_labels, run_car_loop
from aero_rig_nodes.physics.vehicle.statics import static_tire_load_N

from analysis.car.car_lockstep import config_of, lockstep_run

DT = 1e-3
N = 600


@pytest.fixture(scope="module")
def run():
    _, config = config_of("f4_single_seater")
    t = np.arange(N) * DT
    road = 0.002 * np.sin(2 * np.pi * np.array([3.0, 5.0, 7.0, 11.0]) * t[:, None])
    velocity = 0.002 * 2 * np.pi * np.array([3.0, 5.0, 7.0, 11.0]) * np.cos(2 * np.pi * np.array([3.0, 5.0, 7.0, 11.0])
                                                                            * t[:, None])
    return lockstep_run(config, road, DT, road_vel_mps=velocity)


def _copy(arrays):
    return {t: a.copy() for t, a in arrays.items()}


def test_the_lockstep_mapping_is_the_reference_loop(run):
    """The "bag" holds what ``run_car_loop`` computes: CornerState / ChassisState k = its row k-1."""
    cfg = run.config
    out = run_car_loop(DiscreteCar(cfg, DT), [LoaderModel(j, cfg, DT) for j in range(3)], run.road_m,
                       road_vel_mps=run.road_vel_mps)
    labels = loop_labels(cfg)
    chassis, corner = run.arrays["/chassis_state"], run.arrays["/corner_state"].reshape(N + 1, 4)
    np.testing.assert_array_equal(chassis["pitch_rad"][1:], out[:, labels.index("pitch_rad")])
    np.testing.assert_allclose(chassis["front_ride_height_m"][1:] - cfg.trim_ride_height_m[0],
                               out[:, labels.index("ride_height_change_m[front]")], rtol=0, atol=1e-17)
    np.testing.assert_array_equal(corner["tire_load_change_n"][1:, 2], out[:, labels.index("tire_load_change_N[RL]")])
    np.testing.assert_array_equal(corner["road_disp_m"][1:], run.road_m)
    aero = run.arrays["/aero_load"].reshape(N + 1, 3)
    trim = np.array([LoaderModel(j, cfg, DT).trim_N for j in range(3)])
    np.testing.assert_allclose(aero["delivered_force_n"][:N] - trim, out[:, -3:], rtol=0, atol=1e-9)


def test_record_rows_are_tick_k_and_the_road_held_after_it(run):
    rec = car_record_from_bag_arrays(run.arrays, run.config, "bag")
    chassis, corner = run.arrays["/chassis_state"], run.arrays["/corner_state"].reshape(N + 1, 4)
    assert len(rec) == N and rec.dt_s == DT and rec.time_s[1] == pytest.approx(DT)
    np.testing.assert_array_equal(rec.road_m, run.road_m)                         # PostState k = CornerState k+1
    np.testing.assert_array_equal(rec.chassis["heave_m"], chassis["heave_m"][:N])
    np.testing.assert_array_equal(rec.corners["tire_load_N"], corner["tire_load_n"][:N])
    np.testing.assert_array_equal(rec.post_velocity_mps, run.road_vel_mps)
    assert rec.aero["delivered_N"].shape == (N, 3)
    assert rec.meta["road_differs_from_post_ticks"] == 0 and rec.meta["aero_model"] == "transient"
    assert rec.meta["messages"] == {t: len(a) for t, a in run.arrays.items()}
    np.testing.assert_allclose(rec.meta["recorded_static_tire_load_N"], static_tire_load_N(run.config), rtol=1e-12)
    signs = np.array([1.0, 1.0, -1.0, -1.0])
    np.testing.assert_allclose(rec.mode_input_m("pitch"), run.road_m @ signs / 4, rtol=0, atol=1e-18)


def test_streamed_in_shuffled_batches_is_the_same_record_in_bounded_memory(run):
    """Chunks interleave topics and arrive in any order; the builder keeps only its columns."""
    counts = {t: len(a) for t, a in run.arrays.items()}
    builder = CarRecordBuilder(counts, "bag", types={"/chassis_state": "aero_rig_msgs/msg/ChassisState"})
    kept = sum(col.nbytes for cols in builder._columns.values() for col in cols.data.values())
    assert kept == BYTES_PER_TICK * (N + 1) - 4 * 26    # PostState has n ticks, the others n + 1
    rng = np.random.default_rng(1)
    for topic, arr in run.arrays.items():
        for part in np.array_split(arr[rng.permutation(len(arr))], 7):
            builder.add(topic, part)
    streamed = builder.build(run.config)
    whole = car_record_from_bag_arrays(run.arrays, run.config, "bag")
    for name in whole.chassis:
        np.testing.assert_array_equal(streamed.chassis[name], whole.chassis[name])
    for name in whole.corners:
        np.testing.assert_array_equal(streamed.corners[name], whole.corners[name])


def test_four_corners_per_tick_is_the_seven_post_rig():
    assert corners_in_bag({"/chassis_state": 101, "/corner_state": 404}) == 4
    assert corners_in_bag({"/chassis_state": 101, "/corner_state": 101}) == 1
    assert corners_in_bag({"/corner_state": 101}) == 1          # an older quarter-car bag
    with pytest.raises(BagDataError, match="neither one corner"):
        corners_in_bag({"/chassis_state": 100, "/corner_state": 250}, "b")


def _refused(arrays, config, match):
    with pytest.raises(BagDataError, match=match) as err:
        car_record_from_bag_arrays(arrays, config, "the_bag")
    assert str(err.value).startswith("the_bag: ") and "\n" not in str(err.value)


def test_a_dropped_corner_message(run):
    arrays = _copy(run.arrays)
    arrays["/corner_state"] = np.delete(arrays["/corner_state"], 4 * 300 + 2)
    _refused(arrays, run.config, r"unequal message counts per corner \(0: 601, 1: 601, 2: 600, 3: 601\)")


def test_a_dropped_tick_of_every_corner(run):
    arrays = _copy(run.arrays)
    arrays["/corner_state"] = np.delete(arrays["/corner_state"], np.arange(4 * 300, 4 * 301))
    _refused(arrays, run.config, r"corner_state \(corner 0\) has 1 message\(s\) missing between 7.299000000 s and 7.301")


def test_duplicate_stamps_and_unknown_ids(run):
    arrays = _copy(run.arrays)
    arrays["/chassis_state"]["stamp_ns"][10] = arrays["/chassis_state"]["stamp_ns"][9]
    _refused(arrays, run.config, "chassis_state has 1 duplicate header stamp")
    arrays = _copy(run.arrays)
    arrays["/aero_load"]["loader"][5] = 7
    _refused(arrays, run.config, r"aero_load holds loader id\(s\) \[7\]")


def test_missing_topics(run):
    arrays = _copy(run.arrays)
    del arrays["/chassis_state"]
    _refused(arrays, run.config, "has no /chassis_state topic, which the 7-post analysis needs")
    arrays = _copy(run.arrays)
    arrays["/chassis_state"] = arrays["/chassis_state"][:0]
    _refused(arrays, run.config, "holds no /chassis_state messages")
    arrays = _copy(run.arrays)
    del arrays["/aero_load"]
    with pytest.raises(BagDataError, match="aero model is transient, but the bag holds no /aero_load"):
        car_record_from_bag_arrays(arrays, run.config, "the_bag", aero_model="transient")


def test_parameters_of_another_car_are_caught(run):
    params = CarParams.named("f4_single_seater")
    heavier = dataclasses.replace(params, chassis=dataclasses.replace(params.chassis, sprung_mass_kg=530.0))
    _refused(run.arrays, VehicleConfig.from_car_params(heavier), "static tyre loads .* do not match the recording")
    _, paper = config_of("paper_corners")
    _refused(run.arrays, paper, "give the run's parameter file")


def test_a_post_in_hold_ends_the_record(run):
    held = lockstep_run(run.config, run.road_m, DT, road_vel_mps=run.road_vel_mps, hold_from=400)
    rec = car_record_from_bag_arrays(held.arrays, run.config, "bag")
    assert len(rec) == 400 and rec.meta["hold_from_s"] == pytest.approx(0.4)
    early = lockstep_run(run.config, run.road_m, DT, road_vel_mps=run.road_vel_mps, hold_from=2)
    _refused(early.arrays, run.config, "share 2 tick.* before the posts went to HOLD")


def test_a_run_without_loaders(run):
    bare = lockstep_run(run.config, run.road_m, DT, road_vel_mps=run.road_vel_mps, aero_model="none")
    assert "/aero_load" not in bare.arrays
    rec = car_record_from_bag_arrays(bare.arrays, run.config, "bag")
    assert rec.aero is None and rec.meta["aero_model"] == "none"
    np.testing.assert_allclose(rec.meta["recorded_static_tire_load_N"],
                               static_tire_load_N(run.config.with_aero("none")), rtol=1e-12)
    # The same bag read as a run with loaders is refused: its static loads carry no downforce.
    with pytest.raises(BagDataError, match="aero transient"):
        arrays = dict(bare.arrays, **{"/aero_load": run.arrays["/aero_load"]})
        car_record_from_bag_arrays(arrays, run.config, "bag")
