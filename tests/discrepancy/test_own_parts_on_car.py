"""The car file's own nonlinear parts on the whole-car loop's car, against the F4 written out.

``CarEffectSimulator`` of a car whose file switches on its damper curves, bump stops and tyre
lift-off (``physics.effects.own_parts``: the plant's hinges moved from trim to the 7-post
contract's zero, ramped over each sub-step) against ``tests/support/f4_truth.py`` with
``own_nonlinear`` (its own curves, stops with the gap from trim by closed form, a tyre that
cannot pull; Runge-Kutta): on a drive that closes the stops or lifts a tyre, every damper
travel and tyre load within 0.5 % of its RMS (measured: at most 0.007 %, the damper curves;
the bump stops 0.0002 %), and each part matters (the car without it is off by 9-54 %).
"""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics.effects.on_car import CarEffectSimulator
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig

from support.f4_truth import CORNERS, F4Equations

PARAMS = CarParams.named("f4_single_seater")
CONFIG = VehicleConfig.from_car_params(PARAMS)
PARTS = ("damper_curves", "bump_stops", "tire_lift_off")
DT = 2e-3
TOLERANCE = 5e-3


def drive(amplitude_m: float, swing_N: float):
    """Three seconds of a sine on each post (2, 5, 8, 11 Hz) and the loaders swinging at 1.5 Hz."""
    t = np.arange(int(3.0 / DT)) * DT
    fade = np.clip(t / 0.3, 0.0, 1.0)[:, None]
    road = amplitude_m * np.column_stack([np.sin(2 * np.pi * (2 + 3 * i) * t + i) for i in range(4)]) * fade
    loads = np.array([900.0, 900.0, 1300.0]) + swing_N * np.sin(2 * np.pi * 1.5 * t)[:, None] * fade
    return road, loads


def truth_with(parts: tuple[str, ...], road, loads):
    """The written-out F4's travel and tyre loads with those of its own parts (the others off)."""
    car = F4Equations(PARAMS, DT, own_nonlinear=True)
    curve, gap, rate, static = car.own
    if "damper_curves" not in parts:     # every slope the linearisation's
        curve = np.column_stack([car.c, car.c, np.ones(4), car.c, car.c, np.ones(4)])
    car.own = (curve, gap, rate if "bump_stops" in parts else 0.0 * rate,
               static if "tire_lift_off" in parts else static + 1e9)
    ch = car.channels(car.run(road, loads, x0=car.static_state(road[0], loads[0]), per_sample=10), road, loads)
    return car, ch


def model_of(config: VehicleConfig, road, loads):
    res = CarEffectSimulator(config, [], DT).run(road, loads, start="static")
    return {**{f"damper_{c}_m": res[f"suspension_compression_m[{c.upper()}]"] for c in CORNERS},
            **{f"tire_load_{c}_N": res[f"tire_load_change_N[{c.upper()}]"] for c in CORNERS}}


@pytest.mark.parametrize("parts, amplitude_m, swing_N", [
    (("damper_curves",), 0.003, 300.0),
    (("bump_stops",), 0.004, 400.0),
    (("tire_lift_off",), 0.008, 300.0),
    (PARTS, 0.006, 300.0),
])
def test_the_cars_own_parts_against_its_equations_of_motion(parts, amplitude_m, swing_N):
    road, loads = drive(amplitude_m, swing_N)
    car, truth = truth_with(parts, road, loads)
    _, gap, _, static = car.own
    if "bump_stops" in parts:          # the drive closes a stop (its gap from the zero: trim's + the file's)
        assert max(np.max(truth[f"damper_{c}_m"] - gap[i]) for i, c in enumerate(CORNERS)) > 1e-3
    if "tire_lift_off" in parts and len(parts) == 1:   # and lifts a tyre
        assert min(np.min(truth[f"tire_load_{c}_N"] + static[i]) for i, c in enumerate(CORNERS)) == 0.0
    model = model_of(CONFIG.with_(nonlinear=parts), road, loads)
    without = model_of(CONFIG.with_(nonlinear=()), road, loads)
    worst = max(np.sqrt(np.mean((model[k] - truth[k]) ** 2)) / np.std(truth[k]) for k in model)
    missing = max(np.sqrt(np.mean((without[k] - truth[k]) ** 2)) / np.std(truth[k]) for k in model)
    assert worst < TOLERANCE, worst
    assert missing > 10 * TOLERANCE, f"{parts} changed nothing on this drive ({missing:.2g})"


def test_a_car_with_its_own_parts_holds_them_as_the_plant_does():
    """The sub-steps are the plant node's rule for the parts, and a batch of variants (the
    one-corner kernel, blind to the other corners' parts) is refused."""
    from aero_rig_nodes.physics.errors import PhysicsError
    from aero_rig_nodes.physics.effects.on_car import CarEffect
    from aero_rig_nodes.physics.vehicle.simulate import substeps_for

    sim = CarEffectSimulator(CONFIG, [], DT)
    assert sim.holds and sim.substeps == substeps_for(CONFIG, DT) > 1
    assert not CarEffectSimulator(CONFIG.with_(nonlinear=()), [], DT).holds
    stop = CarEffectSimulator(CONFIG, [CarEffect.make("bump_stop", "RL", {"gap_m": 0.003, "stiffness_Npm": 1e5})], DT)
    road, loads = drive(0.002, 0.0)
    with pytest.raises(PhysicsError, match="without its own nonlinear parts"):
        stop.run_variants(road, loads, [[{"gap_m": 0.003, "stiffness_Npm": 1e5}]])


def test_an_effect_beside_the_cars_own_parts_at_the_same_corner():
    """A library bump stop at RL (6 mm from the zero: open at the static start, which is the
    linear car's, closing to 8.7 mm; 100 kN/m) on the car with its own parts: both forces act
    at RL's suspension, the stop held, the parts ramped. Every damper travel, tyre load and hub
    acceleration against the written-out car with both, within 0.5 % of its RMS (measured: at
    most 0.05 %; the hubs' accelerations take the forces' feedthrough: each force must be in it)."""
    from aero_rig_nodes.physics.effects.on_car import CarEffect

    road, loads = drive(0.003, 300.0)
    car = F4Equations(PARAMS, DT, own_nonlinear=True, bump=(2, 0.006, 1e5))
    truth = car.channels(car.run(road, loads, x0=car.static_state(road[0], loads[0]), per_sample=10), road, loads)
    stop = CarEffect.make("bump_stop", "RL", {"gap_m": 0.006, "stiffness_Npm": 1e5})
    res = CarEffectSimulator(CONFIG, [stop], DT).run(road, loads, start="static")
    assert truth["damper_rl_m"][0] < 0.006 < np.max(truth["damper_rl_m"])     # open at the start, then closing
    for c in CORNERS:
        for channel, label in ((f"damper_{c}_m", "suspension_compression_m"), (f"tire_load_{c}_N", "tire_load_change_N"),
                               (f"hub_acc_{c}_mps2", "unsprung_acc_mps2")):
            err = np.sqrt(np.mean((res[f"{label}[{c.upper()}]"] - truth[channel]) ** 2)) / np.std(truth[channel])
            assert err < TOLERANCE, (channel, err)


def test_cars_stepped_together_are_each_what_a_run_alone_gives():
    """``run_together`` (a Jacobian's variants, a screen's car terms, the load-noise runs: one
    fused loop for all) against each car run alone, on a drive that closes the stops and
    engages the rear packers the cars add: other packer parameters, another spring at one
    corner (other matrices), a stiffer rear bar (another car), other loader forces; equal to
    1e-12 of what each car's parts and packers change, and the cars differ by far more."""
    from aero_rig_nodes.physics.effects.car_terms import apply_car_term
    from aero_rig_nodes.physics.effects.on_car import CarEffect, place_effect, run_together
    from aero_rig_nodes.physics.effects.across_axle import car_effect

    road, loads = drive(0.004, 400.0)
    packers = lambda cfg, gap, rate, *more: CarEffectSimulator(cfg, [*place_effect(  # noqa: E731
        cfg, car_effect("bump_stop"), "rear", {"gap_m": gap, "stiffness_Npm": rate}), *more], DT)
    spring = CarEffect.make("spring_error", "FL", {"delta_Npm": 4000.0})
    stiffer_bar = apply_car_term(CONFIG, "anti_roll_bar_error", "rear", 5000.0)
    runs = [(packers(CONFIG, 0.003, 1e5), loads), (packers(CONFIG, 0.0035, 1e5), loads),
            (packers(CONFIG, 0.003, 1.2e5, spring), loads), (packers(stiffer_bar, 0.003, 1e5), loads),
            (packers(CONFIG, 0.003, 1e5), loads * 1.1)]
    assert len({sim.substeps for sim, _ in runs}) == 1
    together = run_together(runs, road, start="static")
    plain = CarEffectSimulator(CONFIG.with_(nonlinear=()), [], DT).run(road, loads, start="static").outputs
    alone = [sim.run(road, f, start="static") for sim, f in runs]
    for (sim, _), batch, single in zip(runs, together, alone):
        size = np.max(np.abs(single.outputs - plain), axis=0)
        assert np.all(np.abs(batch.outputs - single.outputs) <= 1e-12 * size + 1e-15)
        assert np.allclose(batch.forces, single.forces, rtol=0, atol=1e-9)
        assert np.array_equal(batch.states.shape, single.states.shape)
    i = alone[0].labels.index("suspension_compression_m[RL]")
    assert np.max(np.abs(alone[0].outputs[:, i] - plain[:, i])) > 1e-3, "the packers never mattered"
    assert min(np.max(np.abs(a.outputs - alone[0].outputs)) for a in alone[1:]) > 1e-4
