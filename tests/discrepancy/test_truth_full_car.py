"""The plant's truth car on the 7-post rig: the car file's car with effects at named corners, streaming.

Held against two independent computations:

* with no effects, the nominal plant (``DiscreteCar``, its own ZOH stepper): every field of
  every tick the same to rounding, the wings' apparent mass and the loaders' trim included;
* with a bump stop at one corner that carries load at trim, the F4's equations of motion
  written out from its parameter file (``tests/support/f4_truth.py``, RK4 at 1/5 of a
  sample): the static trim (the stop's share of the load) and the run, within 1 % of what the
  stop changes, at its corner.
"""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics.effects.placed import PlacedEffects
from aero_rig_nodes.physics.effects.truth_full_car import TruthFullCar
from aero_rig_nodes.physics.errors import ParameterError
from aero_rig_nodes.physics.vehicle import CarParams, DiscreteCar, VehicleConfig
from aero_rig_nodes.physics.vehicle.discrete import CAR_STATE_FIELDS
from aero_rig_nodes.physics.vehicle.loader import CarAeroLoads
from aero_rig_nodes.physics.vehicle.statics import trim_outputs

from support.f4_truth import F4Equations

DT = 1e-3
PARAMS = CarParams.named("f4_single_seater")


def _drive(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.arange(n) * DT
    road = np.zeros((n, 4))
    road[:, 0] = 0.01 * (t > 0.05)
    road[:, 2] = 0.006 * np.sin(2 * np.pi * 3.0 * t)
    road[:, 3] = -0.004 * np.sin(2 * np.pi * 5.0 * t)
    loads = np.zeros((n, 3))
    loads[:, 2] = 300.0 * np.sin(2 * np.pi * 2.0 * t)
    road_vel = np.diff(road, axis=0, prepend=road[:1]) / DT
    return road, loads, road_vel


def test_with_no_effects_it_is_the_nominal_plant_tick_for_tick():
    cfg = VehicleConfig.from_car_params(PARAMS)
    trim = CarAeroLoads(cfg, DT).trim_N
    assert np.all(trim > 100.0)
    truth, nominal = TruthFullCar(cfg, PlacedEffects(), DT, trim), DiscreteCar(cfg, DT)
    road, loads, road_vel = _drive(600)
    for field in CAR_STATE_FIELDS:      # at rest at trim: the same tick 0
        np.testing.assert_allclose(getattr(truth.current, field), getattr(nominal.current, field), atol=1e-9)
    for k in range(len(road)):
        a, b = truth.step(road[k], loads[k], road_vel[k]), nominal.step(road[k], loads[k], road_vel[k])
        for field in CAR_STATE_FIELDS:
            scale = max(1e-9, float(np.max(np.abs(getattr(b, field)))))
            assert np.max(np.abs(getattr(a, field) - getattr(b, field))) <= 1e-9 * max(scale, 1.0), (k, field)


def test_a_bump_stop_loaded_at_trim_against_the_equations_of_motion():
    cfg = VehicleConfig.from_car_params(PARAMS).with_aero("none")   # no wings: the written-out car has none
    trim = np.array([900.0, 900.0, 1300.0])                          # the loaders' trim loads, down
    from_zero = trim_outputs(cfg, trim)
    gap = 0.5 * from_zero["suspension_compression_m[RL]"]           # the stop carries load at trim
    rate = 80000.0
    placed = PlacedEffects.from_list([{"name": "bump_stop", "at": "RL", "gap_m": gap, "stiffness_Npm": rate}])
    truth = TruthFullCar(cfg, placed, DT, trim)
    eq = F4Equations(PARAMS, DT, (2, gap, rate))
    road, change, road_vel = _drive(1500)
    x0 = eq.static_state(road[0], trim)
    ref = eq.run(road, trim + change, x0=x0)
    free = F4Equations(PARAMS, DT).run(road, trim + change, x0=F4Equations(PARAMS, DT).static_state(road[0], trim))
    # The static trim: the truth car's outputs plus the nominal's trim offsets are from the zero.
    comp0 = truth.current.suspension_compression_m + [from_zero[f"suspension_compression_m[{c}]"]
                                                      for c in cfg.corner_names]
    body = lambda s, i: s[..., 0] - eq.x[i] * s[..., 1] + eq.y[i] * s[..., 2]  # noqa: E731
    want0 = np.array([x0[3 + i] - body(x0, i) for i in range(4)])
    assert want0[2] > gap + 1e-3, "the stop is not loaded at trim"
    np.testing.assert_allclose(comp0, want0, rtol=1e-6, atol=1e-9)
    got = np.array([truth.step(road[k], change[k], road_vel[k]).suspension_compression_m.copy()
                    for k in range(len(road) - 1)])
    got += [from_zero[f"suspension_compression_m[{c}]"] for c in cfg.corner_names]
    want = np.column_stack([ref[1:, 3 + i] - body(ref[1:], i) for i in range(4)])
    without = np.column_stack([free[1:, 3 + i] - body(free[1:], i) for i in range(4)])
    effect = np.max(np.abs(want - without), axis=0)
    assert np.argmax(effect) == 2, effect                          # the stop's corner moves most
    assert np.all(np.max(np.abs(got - want), axis=0) <= 0.01 * effect[2]), np.max(np.abs(got - want), axis=0)


def test_a_placed_effects_file_round_trips_and_bad_entries_are_named(tmp_path):
    placed = PlacedEffects.from_list([{"name": "spring_error", "at": "FR", "delta_Npm": 4000.0},
                                      {"name": "anti_roll_bar_error", "at": "rear", "delta_Npm": -3000.0}])
    path = tmp_path / "effects.yaml"
    placed.to_yaml(path, "the car on the rig")
    assert PlacedEffects.from_yaml(path) == placed
    assert placed.labels == ("spring_error[FR]", "anti_roll_bar_error[rear]")
    cfg = VehicleConfig.from_car_params(PARAMS)
    with pytest.raises(ParameterError, match=r"\[0\].*delta_Npm"):
        PlacedEffects.from_list([{"name": "anti_roll_bar_error", "at": "front", "delta_Npm": float("nan")}])
    with pytest.raises(ParameterError, match=r"spring_error\[XX\].*corners"):
        PlacedEffects.from_list([{"name": "spring_error", "at": "XX", "delta_Npm": 1.0}]).on(cfg)
    with pytest.raises(ParameterError, match="not an effect"):
        PlacedEffects.from_list([{"name": "wobble", "at": "FL"}])
    with pytest.raises(ParameterError, match="bump_stop.gap_m"):
        PlacedEffects.from_list([{"name": "bump_stop", "at": "FL", "gap_m": -1.0}])
    (tmp_path / "bad.yaml").write_text("car_effects: [1, 2]\nother: 3\n")
    with pytest.raises(ParameterError, match="one key"):
        PlacedEffects.from_yaml(tmp_path / "bad.yaml")


def test_an_axles_packers_place_at_both_its_corners_and_write_back_once(tmp_path):
    cfg = VehicleConfig.from_car_params(PARAMS)
    placed = PlacedEffects.from_list([{"name": "bump_stop", "at": "rear", "gap_m": 0.003, "stiffness_Npm": 1e5}])
    _, effects = placed.on(cfg)
    assert [(ce.corner, ce.label, dict(ce.params)) for ce in effects] == [
        ("RL", "bump_stop[rear]", {"gap_m": 0.003, "stiffness_Npm": 1e5}),
        ("RR", "bump_stop[rear]", {"gap_m": 0.003, "stiffness_Npm": 1e5})]
    assert PlacedEffects(tuple(effects)).to_list() == [{"name": "bump_stop", "at": "rear", "gap_m": 0.003,
                                                        "stiffness_Npm": 1e5}]
    with pytest.raises(ParameterError, match=r"spring_error\[rear\].*corners"):   # not a per-axle effect
        PlacedEffects.from_list([{"name": "spring_error", "at": "rear", "delta_Npm": 1.0}]).on(cfg)


def _against_the_equations(entry: dict, **truth) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The wheel travels of the plant's truth car with one placed ``entry``, of the test's own
    car with ``truth`` (``F4Equations`` keywords) and of the test's car without it, on the same
    drive from the same trim (no wings: the written-out car has none)."""
    cfg = VehicleConfig.from_car_params(PARAMS).with_aero("none")
    trim = np.array([900.0, 900.0, 1300.0])
    truth_car = TruthFullCar(cfg, PlacedEffects.from_list([entry]), DT, trim)
    road, change, road_vel = _drive(1500)
    from_zero = trim_outputs(cfg, trim)
    got = np.array([truth_car.step(road[k], change[k], road_vel[k]).suspension_compression_m.copy()
                    for k in range(len(road) - 1)])
    got += [from_zero[f"suspension_compression_m[{c}]"] for c in cfg.corner_names]

    def travel(car: F4Equations) -> np.ndarray:
        s = car.run(road, trim + change, x0=car.static_state(road[0], trim))
        return s[1:, 3:7] - np.array([car.corner_heights(q) for q in s[1:, :car.nq]])
    return got, travel(F4Equations(PARAMS, DT, **truth)), travel(F4Equations(PARAMS, DT))


@pytest.mark.parametrize("stiffness_Nm_per_deg", [3000.0, 30000.0])
def test_a_chassis_that_twists_against_the_equations_of_motion(stiffness_Nm_per_deg):
    """The plant's truth car with ``chassis_torsion`` against the test's own two-half car."""
    stiffness = stiffness_Nm_per_deg * 180.0 / np.pi
    got, want, without = _against_the_equations(
        {"name": "chassis_torsion", "at": "chassis", "compliance_radpNm": 1 / stiffness}, torsion_Nmprad=stiffness)
    effect = np.max(np.abs(want - without))
    assert effect > 2e-5                                           # the twist does move the wheels
    assert np.max(np.abs(got - want)) <= 0.01 * effect, (np.max(np.abs(got - want)), effect)


def test_lash_in_the_rear_bar_against_the_equations_of_motion():
    """The plant's truth car with ``anti_roll_bar_lash`` at the rear axle (one held force across
    RL and RR) against the test's own car, whose bar carries nothing within the lash."""
    cfg = VehicleConfig.from_car_params(PARAMS)
    bar = next(k for left, right, k in cfg.anti_roll_bars if (left, right) == (2, 3))
    entry = {"name": "anti_roll_bar_lash", "at": "rear", "lash_m": 0.001, "bar_rate_Npm": bar}
    assert [ce.corners for ce in PlacedEffects.from_list([entry]).on(cfg)[1]] == [("RL", "RR")]
    got, want, without = _against_the_equations(entry, bar_lash=(1, 0.001))
    effect = np.max(np.abs(want - without), axis=0)
    assert effect[2] > 2e-5 and effect[3] > 2e-5                  # the lash moves both rear wheels (60 um here)
    # The held force over a sub-step misplaces the bar's kinks: at the stiffness rule's sub-step
    # (0.5 ms here) 1.3 %; at the lash's own (``LASH_STEP_S``, 0.25 ms) within 1 %, as the bump stop's.
    assert np.max(np.abs(got - want)) <= 0.01 * effect[2:].max(), (np.max(np.abs(got - want)), effect)


def test_the_packaged_hidden_effects_file_places_on_the_f4():
    from aero_rig_nodes.physics.vehicle.params import config_path

    placed = PlacedEffects.from_yaml(config_path("f4_hidden_effects.yaml"))
    assert placed.labels == ("bump_stop[RL]", "spring_error[FR]")
    cfg = VehicleConfig.from_car_params(PARAMS)
    trim = trim_outputs(cfg, CarAeroLoads(cfg, 2e-3).trim_N)
    gap = placed.effects[0].params["gap_m"]
    assert 0.0 < gap - trim["suspension_compression_m[RL]"] < 0.003    # free at trim, engaged by the road
