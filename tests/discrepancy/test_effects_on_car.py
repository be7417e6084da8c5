"""The effect library on the one car: effects as corner-force terms of ``physics.vehicle``.

Held against two independent computations:

* the quarter car as a configuration of the car, an effect at its one corner, against the
  one-corner simulator (``EffectSimulator``, its own LTI assembly of the same effects): the
  same outputs to rounding;
* the F4 with a bump stop at one corner and loader forces, against its equations of motion
  written out from its parameter file (``tests/support/f4_truth.py``: Newton's law per body
  and wheel, forces at the corners, none of the project's matrices) integrated by classical
  Runge-Kutta at 1/5 of a sample (omega h about 0.03 for the stiffest mode, the stop
  engaged): the bump stop's effect within 1 %, and at that corner, not the others.
"""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics import RigParams
from aero_rig_nodes.physics.effects import EffectSet, EffectSimulator
from aero_rig_nodes.physics.effects.on_car import CarEffect, CarEffectSimulator
from aero_rig_nodes.physics.errors import ParameterError, PhysicsError
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig

from support.f4_truth import F4Equations

DT = 1e-3
RIG = RigParams.paper()
CORNER_OUTPUTS = ("sprung_disp_m", "unsprung_disp_m", "sprung_vel_mps", "unsprung_vel_mps", "sprung_acc_mps2",
                  "unsprung_acc_mps2", "suspension_compression_m", "tire_compression_m", "tire_load_change_N")


def _road(n: int) -> np.ndarray:
    t = np.arange(n) * DT
    return 0.012 * (t > 0.1) + 0.004 * np.sin(2 * np.pi * 6.0 * t) * (t > 0.3)


@pytest.mark.parametrize("name, params", [
    ("bump_stop", {"gap_m": 0.004, "stiffness_Npm": 60000.0}),
    ("coulomb_friction", {"friction_force_N": 30.0, "smoothing_velocity_mps": 0.005}),
    ("damper_asymmetry", {"half_difference_Nspm": 400.0}),
    ("guide_friction", {"sprung_friction_N": 25.0, "unsprung_friction_N": 15.0, "smoothing_velocity_mps": 0.01}),
    ("spring_error", {"delta_Npm": 3000.0}),
    ("tire_damping", {"damping_Nspm": 300.0}),
    ("unsprung_mass_error", {"delta_kg": 4.0}),
    ("sprung_mass_error", {"delta_kg": -30.0}),
])
def test_the_quarter_car_configuration_is_the_one_corner_simulator(name, params):
    effects = EffectSet.from_dict({name: params})
    ((_, values),) = effects.items
    road = _road(2500)
    one = EffectSimulator(RIG, effects, DT, aero="none").run(road)
    cfg = VehicleConfig.quarter_car(RIG.quarter_car, None)
    car = CarEffectSimulator(cfg, [CarEffect.make(name, "corner", dict(values))], DT,
                             substeps=one.substeps).run(road[:, None])
    nominal = CarEffectSimulator(cfg, [], DT).run(road[:, None])
    for out in CORNER_OUTPUTS:
        a, b = one[out], car[f"{out}[corner]"]
        scale = np.max(np.abs(a))
        assert np.max(np.abs(a - b)) <= 1e-9 * scale, (name, out)
    moved = np.max(np.abs(car["sprung_disp_m[corner]"] - nominal["sprung_disp_m[corner]"]))
    assert moved > 1e-3 * np.max(np.abs(nominal["sprung_disp_m[corner]"])), f"{name} changed nothing"


def test_a_bump_stop_at_one_corner_of_the_f4_against_its_equations_of_motion():
    params = CarParams.named("f4_single_seater")
    cfg = VehicleConfig.from_car_params(params).with_(nonlinear=())   # the linear car, as the truth
    assert cfg.corner_names[0] == "FL"
    n = 1000
    t = np.arange(n) * DT
    road = np.zeros((n, 4))
    road[:, 0] = 0.015 * (t > 0.05)                       # the front-left post steps up 15 mm
    road[:, 2] = 0.004 * np.sin(2 * np.pi * 3.0 * t)      # the rear left post shakes
    loads = np.zeros((n, 3))
    loads[:, 0] = 400.0 * (t > 0.5)                       # the front-left loader pushes 400 N down
    gap, rate = 0.006, 150000.0
    truth = F4Equations(params, DT, (0, gap, rate)).run(road, loads)
    free = F4Equations(params, DT).run(road, loads)
    stop = [CarEffect.make("bump_stop", "FL", {"gap_m": gap, "stiffness_Npm": rate})]
    sim = CarEffectSimulator(cfg, stop, DT, substeps=16).run(road, loads)
    nominal = CarEffectSimulator(cfg, [], DT).run(road, loads)
    states = ["heave_m", "pitch_rad", "roll_rad"] + [f"unsprung_disp_m[{c}]" for c in cfg.corner_names]
    for j, label in enumerate(states):
        effect = truth[:, j] - free[:, j]
        assert np.max(np.abs(nominal[label] - free[:, j])) <= 1e-6 * np.max(np.abs(free[:, j])), label
        assert np.max(np.abs(sim[label] - truth[:, j])) <= 0.01 * np.max(np.abs(effect)), label
    # The stop sits at the front left: it engages (its compression passes the gap) and its corner
    # moves most.
    comp = sim["suspension_compression_m[FL]"]
    assert comp.max() > gap + 1e-3
    change = {c: np.max(np.abs(sim[f"suspension_compression_m[{c}]"] - nominal[f"suspension_compression_m[{c}]"]))
              for c in cfg.corner_names}
    assert max(change, key=change.get) == "FL", change


def test_a_bad_placement_or_input_is_refused_with_its_name():
    cfg = VehicleConfig.from_car_params(CarParams.named("f4_single_seater")).with_(nonlinear=())
    with pytest.raises(ParameterError, match="'front'"):
        CarEffectSimulator(cfg, [CarEffect.make("bump_stop", "front", {"stiffness_Npm": 1e4})], DT)
    with pytest.raises(ParameterError, match="aero"):
        CarEffectSimulator(cfg, [CarEffect.make("downforce_error", "FL", {})], DT)
    with pytest.raises(ParameterError, match="effects.fr.bump_stop.gap_m"):
        CarEffect.make("bump_stop", "fr", {"gap_m": -1.0})
    sim = CarEffectSimulator(cfg, [], DT)
    with pytest.raises(PhysicsError, match="one column per corner"):
        sim.run(np.zeros((10, 3)))
    road = np.zeros((10, 4))
    road[3, 1] = np.nan
    with pytest.raises(PhysicsError, match="NaN"):
        sim.run(road)


def test_variants_stepped_together_are_each_what_a_run_alone_gives():
    """The batched finite differences of a fit: each variant equals its own run (the batch
    kernel rounds some functions differently on arrays: 1e-12 of the effect's size)."""
    cfg = VehicleConfig.from_car_params(CarParams.named("f4_single_seater")).with_(nonlinear=())
    road = np.zeros((800, 4))
    road[:, 3] = _road(800)
    variants = [{"gap_m": 0.004, "stiffness_Npm": 80000.0}, {"gap_m": 0.0045, "stiffness_Npm": 80000.0},
                {"gap_m": 0.004, "stiffness_Npm": 90000.0}]
    stop = lambda p: [CarEffect.make("bump_stop", "RR", p)]  # noqa: E731
    sim = CarEffectSimulator(cfg, stop(variants[0]), DT)
    together = sim.run_variants(road, None, [[p] for p in variants])
    nominal = CarEffectSimulator(cfg, [], DT).run(road)
    for p, batch in zip(variants, together):
        alone = CarEffectSimulator(cfg, stop(p), DT, substeps=sim.substeps).run(road)
        size = np.max(np.abs(alone.outputs - nominal.outputs), axis=0)
        assert np.all(np.abs(batch.outputs - alone.outputs) <= 1e-12 * size + 1e-15), p
        assert size[alone.labels.index("suspension_compression_m[RR]")] > 1e-4, "the stop never engaged"


def test_a_car_term_is_the_car_changed_and_a_bad_one_is_refused_by_name():
    from aero_rig_nodes.physics.effects.car_terms import apply_car_term
    from aero_rig_nodes.physics.vehicle.mechanics import mass_matrix, stiffness_matrix

    cfg = VehicleConfig.from_car_params(CarParams.named("f4_single_seater")).with_(nonlinear=())
    stiffer = apply_car_term(cfg, "anti_roll_bar_error", "rear", 5000.0)
    dk = stiffness_matrix(stiffer) - stiffness_matrix(cfg)
    d = np.zeros(cfg.n_dof)                       # wheel-travel difference RL - RR
    d[:cfg.n_body] = -(cfg.corner_rows[2] - cfg.corner_rows[3])
    d[cfg.n_body + 2], d[cfg.n_body + 3] = 1.0, -1.0
    assert np.allclose(dk, 5000.0 * np.outer(d, d), atol=1e-6)   # a bar: k (s_L - s_R)^2 / 2 of energy
    heavier = apply_car_term(cfg, "body_mass_error", "body", 12.0)
    assert mass_matrix(heavier)[0, 0] - mass_matrix(cfg)[0, 0] == pytest.approx(12.0)
    with pytest.raises(ParameterError, match=r"anti_roll_bar_error\[front\].delta_Npm = -10000000.0: outside"):
        apply_car_term(cfg, "anti_roll_bar_error", "front", -1e7)
