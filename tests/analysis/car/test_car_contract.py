"""A 7-post rig bag's record in the 7-post contract: the car it converts to is the rig's car.

Bags from the physics core's lockstep loop as the nodes record them (``car_lockstep``: the
plant and the three loaders, tick by tick), converted (``analysis.car.contract``) and set
against the whole car driven by the converted posts and loader forces (``predict_car``, the
whole-car loop's model, its outputs taken as the plant's left limits):

* without aero (no loaders, no wings): every channel to rounding (1e-9 of its RMS): the zero,
  the sampling and the posts' velocities converted exactly; on a plant stepping the car's own
  damper curves, bump stops and lift-off too (``nonlinear:=true``: the loop's car holds the
  same hinges from the zero the same way);
* with transient aero: every channel within 3e-4 of its RMS (the wings' apparent mass acts
  in the loaders' total force, held over each tick, instead of at every instant);
* with DAQ noise added, the whole-car pass calls the nominal rig bag no significant effect.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy import signal

from aero_rig_nodes.analysis.car.contract import contract_from_car_record
from aero_rig_nodes.analysis.discrepancy.car import channel_residuals, predict_car
from aero_rig_nodes.analysis.discrepancy.car_refine import find_car_effect
from aero_rig_nodes.analysis.measured_car import validate_car

from analysis.car.car_lockstep import config_of, lockstep_run
from analysis.car.car_runs import record_of
from support.f4_truth import channel_noise

DT = 2e-3


@functools.lru_cache(maxsize=None)
def converted(aero: str, nonlinear: bool = False):
    """The lockstep bag in the contract and the car the loop models it with: the linear plant,
    or (``nonlinear``) the plant stepping the file's own damper curves, bump stops and lift-off."""
    _, config = config_of("f4_single_seater")
    rng = np.random.default_rng(3)
    n = 3000
    sos = signal.butter(4, [0.5, 20.0], btype="bandpass", fs=1 / DT, output="sos")
    road = signal.sosfiltfilt(sos, rng.normal(size=(n, 4)), axis=0)
    road *= 0.002 / road.std(axis=0) * np.clip(np.arange(n) * DT / 0.5, 0, 1)[:, None]
    run = lockstep_run(config, road, DT, road_vel_mps=np.gradient(road, DT, axis=0), aero_model=aero,
                       nonlinear=nonlinear)
    car = config.with_aero(aero) if nonlinear else config.with_aero(aero).with_(nonlinear=())
    return contract_from_car_record(record_of(run), car), car


@pytest.mark.parametrize("aero, tolerance, nonlinear", [("none", 1e-9, False), ("transient", 3e-4, False),
                                                        ("none", 1e-9, True), ("transient", 3e-4, True)])
def test_the_converted_bag_is_the_rigs_car_on_every_channel(aero, tolerance, nonlinear):
    rec, car = converted(aero, nonlinear)
    assert rec.meta["outputs_at"] == "previous"
    assert rec.has("loader_fl_N") == (aero != "none") and rec.has("post_vel_fl_mps")
    rows = channel_residuals(rec, predict_car(rec, car))
    assert len(rows) == 14                                  # 4 dampers, 4 tyres, 4 body points, 2 ride heights
    for r in rows:
        assert r.residual_rms <= tolerance * r.measured_rms, (r.channel, r.residual_rms, r.measured_rms)


def test_a_nominal_rig_bag_with_daq_noise_is_no_significant_effect():
    rec, car = converted("transient")
    rng = np.random.default_rng(11)
    channels = {k: (v + channel_noise(k) * rng.standard_normal(v.size) if not k.startswith(("post_", "loader_"))
                    else v) for k, v in rec.channels.items()}
    noisy = validate_car(rec.time_s, channels, rec.source, meta=rec.meta)
    finding = find_car_effect(noisy, car)
    assert finding.status == "no significant effect", [c.label for c in finding.screened[:3]]


def test_discrepancy_takes_a_seven_post_bag_with_the_car_file(tmp_path, capsys):
    """The command on a bag (lockstep, transient aero, a damper 800 N s/m harder at the rear
    right than the car file says, DAQ noise on what the plant reports): the damper at that
    corner. (A spring or mass error would move the static tyre loads, which the bag loader
    checks against the car file: a bag of another car is refused, as it should be.)"""
    from aero_rig_nodes.cli.discrepancy import main
    from aero_rig_nodes.physics.vehicle import CarParams
    from aero_rig_nodes.physics.vehicle.params import config_path

    from analysis.car.car_lockstep import write_car_bag

    params, config = config_of("f4_single_seater")
    from dataclasses import replace
    harder = np.array([0.0, 0.0, 0.0, 800.0])
    d = config.dampers
    truth = config.with_(dampers=replace(d, bump_low_Nspm=d.bump_low_Nspm + harder,
                                         rebound_low_Nspm=d.rebound_low_Nspm + harder))
    rng = np.random.default_rng(5)
    n = 2000
    road = signal.sosfiltfilt(signal.butter(4, [0.5, 20.0], btype="bandpass", fs=1 / DT, output="sos"),
                              rng.normal(size=(n, 4)), axis=0)
    road *= 0.002 / road.std(axis=0) * np.clip(np.arange(n) * DT / 0.5, 0, 1)[:, None]
    run = lockstep_run(truth, road, DT, road_vel_mps=np.gradient(road, DT, axis=0))
    corner = run.arrays["/corner_state"]
    corner["suspension_compression_m"] += 20e-6 * rng.standard_normal(corner.size)
    load_cell = 3.0 * rng.standard_normal(corner.size)      # one load cell: the total and its change alike
    corner["tire_load_change_n"] += load_cell
    corner["tire_load_n"] += load_cell
    for field, sigma in (("heave_acc_mps2", 0.05), ("pitch_acc_radps2", 0.05), ("roll_acc_radps2", 0.05),
                         ("front_ride_height_m", 20e-6), ("rear_ride_height_m", 20e-6)):
        run.arrays["/chassis_state"][field] += sigma * rng.standard_normal(run.arrays["/chassis_state"].size)
    bag = tmp_path / "bag"
    write_car_bag(bag, run, params=CarParams.named("f4_single_seater"))
    assert main([str(bag), "--car", str(config_path("f4_single_seater.yaml")), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("**effect found**: damper_error at RR (delta_Nspm = "), out[:300]
    value, ci = out.split("delta_Nspm = ")[1].split(")")[0].split(" ", 1)
    assert float(value) == pytest.approx(800.0, rel=0.1)
    lo, hi = (float(v) for v in ci.strip("[]").split(", "))
    assert lo <= 800.0 <= hi                                  # the 99 % interval holds the truth
