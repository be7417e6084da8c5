"""Stick-slip friction: the stepping kernel's implicit stick against an event-driven truth."""
from __future__ import annotations

import numpy as np
import pytest


from aero_rig_nodes.physics import ParameterError, RigParams
from aero_rig_nodes.physics.effects import EffectSet, EffectSimulator, TruthQuarterCar, run_batch
from aero_rig_nodes.physics.effects.stiction import STICK_STEP_S

from .continuous_truth import ContinuousQuarterCar, simulate, sine_road

DT = 1e-3


def _sine(duration_s: float = 6.0):
    t = np.arange(0.0, duration_s, DT)
    road = sine_road(0.01, 1.0, ramp_s=1.0)
    return t, road, np.array([road(x)[0] for x in t])


def test_the_implicit_stick_follows_the_event_driven_truth():
    """The body on a guide (static 30 N, sliding 20 N) over a 1 Hz, 10 mm road: the truth integrates
    stick and slide segment by segment (solve_ivp events); the kernel within 0.2 % of the travel,
    stuck on the same share of samples to 1 %."""
    t, road, r = _sine()
    car = ContinuousQuarterCar({"frame_stiction": {"kinetic_force_N": 20.0, "static_force_N": 30.0}}, wing=False)
    truth = simulate(car, road, t)
    y1_truth = truth.states[:, 0] - car.y1_static
    sim = EffectSimulator(RigParams.paper(), EffectSet.from_dict(
        {"guide_stiction": {"sprung_friction_N": 20.0, "breakaway_ratio": 1.5}}), DT, aero="none", input_hold="cubic")
    out = sim.run(r)
    peak = np.abs(y1_truth).max()
    assert np.abs(out["sprung_disp_m"] - y1_truth).max() < 2e-3 * peak
    stuck_truth = np.mean(np.abs(truth.states[:, 2]) < 1e-12)
    stuck_model = np.mean(np.abs(out["sprung_vel_mps"]) < 1e-9)
    assert 0.2 < stuck_truth and abs(stuck_model - stuck_truth) < 0.01
    nominal = EffectSimulator(RigParams.paper(), EffectSet(), DT, aero="none", input_hold="cubic").run(r)
    assert np.abs(nominal["sprung_disp_m"] - y1_truth).max() > 0.3 * peak  # the friction matters here


def test_a_guide_stronger_than_any_force_holds_the_body_still():
    _, _, r = _sine(3.0)
    out = EffectSimulator(RigParams.paper(), EffectSet.from_dict(
        {"guide_stiction": {"sprung_friction_N": 500.0, "breakaway_ratio": 5.0}}), DT, aero="none").run(r)
    assert np.abs(out["sprung_disp_m"]).max() < 1e-6 < np.abs(out["unsprung_disp_m"]).max()
    assert np.abs(out["sprung_vel_mps"]).max() < 1e-12  # zero at every step's end, to rounding


def test_variants_in_a_batch_are_each_the_same_as_alone():
    _, _, r = _sine(2.0)
    sets = [EffectSet.from_dict({"damper_stiction": {"friction_force_N": f, "breakaway_ratio": q},
                                 "bump_stop": {"gap_m": 0.004, "stiffness_Npm": 2e4}})
            for f, q in ((20.0, 1.0), (40.0, 1.5), (60.0, 2.0))]
    sims = [EffectSimulator(RigParams.paper(), e, DT) for e in sets]
    together = run_batch(sims, r)
    for sim, batch in zip(sims, together):
        assert np.array_equal(sim.run(r).outputs, batch.outputs)


def test_transitions_are_resolved_to_sub_steps_and_the_whole_car_refuses_it():
    from aero_rig_nodes.physics.effects import CarEffect, CarEffectSimulator, get_effect
    from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig

    effects = EffectSet.from_dict({"guide_stiction": {"sprung_friction_N": 20.0}})
    assert EffectSimulator(RigParams.paper(), effects, DT).substeps == round(DT / STICK_STEP_S)
    config = VehicleConfig.from_car_params(CarParams.named("f4_single_seater")).with_(nonlinear=())
    sticky = CarEffect(get_effect("damper_stiction"), "RL", {"friction_force_N": 30.0, "breakaway_ratio": 1.0})
    with pytest.raises(ParameterError, match="damper_stiction: stick-slip friction runs in the .*not in the whole car"):
        CarEffectSimulator(config, [sticky], DT)


@pytest.mark.parametrize("effects", [
    {"guide_stiction": {"sprung_friction_N": 20.0, "breakaway_ratio": 1.5}},
    {"damper_stiction": {"friction_force_N": 40.0, "breakaway_ratio": 1.2},
     "wheel_guide_stiction": {"unsprung_friction_N": 5.0, "breakaway_ratio": 2.0}}])
def test_the_streaming_car_is_the_offline_one(effects):
    """The plant node's truth car steps the same contacts as the offline kernel: its rows equal
    ``EffectSimulator(aero="external")`` shifted by one sample (as for every other effect)."""
    _, _, r = _sine(2.0)
    rig, eff = RigParams.paper(), EffectSet.from_dict(effects)
    offline = EffectSimulator(rig, eff, DT, aero="external").run(r)
    car = TruthQuarterCar(rig, eff, DT)
    streamed = np.array([car.step(float(x)).sprung_disp_m for x in r])
    assert np.allclose(streamed[:-1], offline["sprung_disp_m"][1:], rtol=0, atol=1e-12)
    car.reset()
    again = np.array([car.step(float(x)).sprung_disp_m for x in r])
    assert np.array_equal(again, streamed)
