"""The whole-car loop on a record without loader forces: the car's aero model run from the speed.

Records from the rig's own loop (``support.f4_moving_air``: the loaders' discrete filters,
map and force loop as the node graph runs them), 4 s at 500 Hz at DAQ noise, the loaders'
forces left out and the speed given. Checked: the model (the aero closed inside the car,
through the loaders' force loop) is the rig's loop to well under the DAQ's noise on every
channel, and without the aero it is not the record at all; a nominal record is nothing
found; a damper 600 N s/m stiffer at the rear left is that damper, at that corner; a speed
other than the car's is refused by name.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

from aero_rig_nodes.analysis.discrepancy.car import channel_residuals, predict_car
from aero_rig_nodes.analysis.discrepancy.car_refine import find_car_effect
from aero_rig_nodes.analysis.measured import MeasuredDataError
from aero_rig_nodes.analysis.measured_car import validate_car
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig

from support.f4_moving_air import moving_air_record
from support.f4_truth import channel_noise

PARAMS = CarParams.named("f4_single_seater")
CONFIG = VehicleConfig.from_car_params(PARAMS).with_(nonlinear=())


def _record(noise: bool = True, rate_hz: float = 500.0, **truth):
    t, channels = moving_air_record(PARAMS, noise=noise, rate_hz=rate_hz, **truth)
    return validate_car(t, channels, f"moving air {truth}", meta={"outputs_at": "previous"})


@functools.lru_cache(maxsize=None)
def finding(rate_hz: float = 2000.0, **truth):
    return find_car_effect(_record(rate_hz=rate_hz, **truth), CONFIG)


def test_the_aero_from_the_speed_is_the_rigs_loop_to_a_fraction_of_the_noise():
    """Exact records (no noise) against the model: at 500 Hz every channel within half its DAQ
    noise (the body accelerations at the front the worst, 0.45 of it; ride heights 0.19, tyre
    loads 0.1), and the difference is the loop's sample hold: at 2 kHz under a third of that
    on every channel (0.22-0.24 here: the tick). The still-air car (the same record without its
    speed) misses every position and load by over a hundred times the noise (the sag under the
    downforce, ~10 mm, and the map's stiffness), every acceleration by more than twice it."""
    def ratios(rate_hz: float) -> dict[str, float]:
        record = _record(noise=False, rate_hz=rate_hz)
        return {r.channel: r.residual_rms / channel_noise(r.channel)
                for r in channel_residuals(record, predict_car(record, CONFIG))}

    coarse, fine = ratios(500.0), ratios(2000.0)
    assert max(coarse.values()) < 0.5, coarse
    assert all(fine[ch] < coarse[ch] / 3.0 for ch in coarse), (coarse, fine)
    record = _record(noise=False)
    still = validate_car(record.time_s, {k: v for k, v in record.channels.items() if k != "speed_mps"},
                         "still air", meta=dict(record.meta))
    for r in channel_residuals(still, predict_car(still, CONFIG)):
        floor = 2.0 if r.channel.endswith("_mps2") else 100.0
        assert r.residual_rms > floor * channel_noise(r.channel), (r.channel, r.residual_rms)


@pytest.mark.slow
def test_a_nominal_record_in_moving_air_is_nothing_found():
    f = finding()
    assert f.status in ("no significant effect", "negligible effect"), (f.status, [e.label for e in f.effects])
    assert f.best is None and not f.effects


@pytest.mark.slow
def test_a_stiffer_damper_in_moving_air_is_found_at_its_corner():
    f = finding(damper_rate_change=(2, 600.0))                # RL
    assert f.status == "effect found" and f.best.label == "damper_error[RL]", (f.best, f.screened[:3])
    assert f.best.params["delta_Nspm"] == pytest.approx(600.0, rel=0.03)
    assert not f.indistinguishable


def test_a_speed_other_than_the_cars_is_refused_by_name():
    t, channels = moving_air_record(PARAMS, seconds=0.2, noise=False)
    channels["speed_mps"] = np.full(t.size, 0.9 * CONFIG.air_speed_mps)
    record = validate_car(t, channels, "lab.csv")
    with pytest.raises(MeasuredDataError, match=r"lab.csv: speed_mps from 45.000 to 45.000 m/s; the car .* is "
                                                r"trimmed at 50 m/s"):
        predict_car(record, CONFIG)
