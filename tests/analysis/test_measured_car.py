"""The 7-post measured-data contract, and the whole car set against a record in it.

Records come from the F4 written out for the tests (``tests/support/f4_truth.py``: its own
equations and integrator) at a DAQ's noise (wheel travel and ride heights 20 um, tyre loads
3 N, accelerations 0.05 m/s^2, the loaders' load cells 3 N). A nominal record against the
nominal car leaves a residual at the noise on every channel; a bump stop the model lacks
shows at its corner.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

from aero_rig_nodes.analysis.discrepancy.car import channel_residuals, predict_car
from aero_rig_nodes.analysis.measured import MeasuredDataError, MeasuredRecord
from aero_rig_nodes.analysis.measured_car import (OUTPUT_CHANNELS, POSTS, car_inputs, load_car_csv, validate_car,
                                                  write_car_csv)
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig

from support.f4_truth import CORNERS, channel_noise, f4_record

PARAMS = CarParams.named("f4_single_seater")
CONFIG = VehicleConfig.from_car_params(PARAMS).with_(nonlinear=())   # the linear car, as the written-out truth
DT = 1.0 / 500.0


@functools.lru_cache(maxsize=None)
def record(bump_corner: int | None = None) -> MeasuredRecord:
    truth = {} if bump_corner is None else {"bump": (bump_corner, 0.003, 100000.0)}
    t, channels = f4_record(PARAMS, **truth)
    return validate_car(t, channels, f"f4 truth (bump stop at {bump_corner})")


def test_a_nominal_record_leaves_the_noise_on_every_channel():
    rec = record()
    rows = channel_residuals(rec, predict_car(rec, CONFIG))
    assert {r.channel for r in rows} == set(OUTPUT_CHANNELS)
    for r in rows:
        sigma = channel_noise(r.channel)
        # The loaders' load-cell noise (3 N) drives the model too: it reaches the body accelerations
        # directly (about 0.7 of their own noise here), the rest stays at the sensors' noise.
        assert 0.8 * sigma <= r.residual_rms <= 1.5 * sigma, (r.channel, r.residual_rms, sigma)
        assert r.measured_rms > 3 * sigma, r.channel        # the test moved every channel


def test_a_bump_stop_the_model_lacks_shows_at_its_corner():
    rec = record(bump_corner=2)                             # rear left
    excess = {}
    for r in channel_residuals(rec, predict_car(rec, CONFIG)):
        excess[r.channel] = r.residual_rms / channel_noise(r.channel)
    dampers = {c: excess[f"damper_{c}_m"] for c in CORNERS}
    assert dampers["rl"] > 5.0, dampers
    assert max(dampers, key=dampers.get) == "rl", dampers


def test_the_record_round_trips_through_its_csv(tmp_path):
    rec = record()
    path = tmp_path / "seven_post.csv"
    write_car_csv(rec, path)
    back = load_car_csv(path)
    assert np.array_equal(back.time_s, rec.time_s)
    assert set(back.channels) == set(rec.channels)
    for name, values in rec.channels.items():
        assert np.array_equal(back[name], values), name


def test_the_posts_and_loaders_go_to_the_cars_own_columns():
    rec = record()
    inputs = car_inputs(rec, CONFIG)
    road, loads = inputs.road_m, inputs.loader_force_N
    for i, c in enumerate(CORNERS):
        assert np.array_equal(road[:, CONFIG.corner_names.index(c.upper())], rec[f"post_{c}_m"])
    assert np.array_equal(loads[:, CONFIG.loader_names.index("rear")], rec["loader_rear_N"])
    assert np.array_equal(loads[:, CONFIG.loader_names.index("FR")], rec["loader_fr_N"])


def _minimal(n: int = 5) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    t = np.arange(n) * DT
    channels = {p: np.zeros(n) for p in POSTS}
    channels.update({f"damper_{c}_m": np.zeros(n) for c in CORNERS})
    return t, channels


@pytest.mark.parametrize("change, message", [
    (lambda ch: ch.pop("post_rr_m"), "missing required column(s): post_rr_m"),
    (lambda ch: ch.update(loader_fl_N=np.zeros(5)), "loader forces loader_fl_N without loader_fr_N, loader_rear_N"),
    (lambda ch: ch.pop("damper_fr_m"), "no output channel at corner(s) fr"),
    (lambda ch: ch.update(damper_rl_in=np.zeros(5)), "unknown channel(s) damper_rl_in"),
    (lambda ch: ch["damper_fl_m"].__setitem__(2, np.nan), "column damper_fl_m has 1 NaN"),
    (lambda ch: ch["post_fl_m"].__setitem__(3, 5.0), "column post_fl_m has 1 value(s) beyond +/-1 m"),
])
def test_a_record_outside_the_contract_is_refused_by_name(change, message):
    t, channels = _minimal()
    change(channels)
    with pytest.raises(MeasuredDataError) as err:
        validate_car(t, channels, "lab.csv")
    assert message in str(err.value) and str(err.value).startswith("lab.csv: ")


def test_speed_without_loader_forces_on_a_car_without_aero_is_refused_not_guessed():
    """The car's aero model runs from the speed (tests/discrepancy/test_car_moving_air.py), but a
    car whose file has no downforce has none to run."""
    t, channels = _minimal()
    channels["speed_mps"] = np.full(5, 50.0)
    with pytest.raises(MeasuredDataError, match="speed_mps without loader forces, but the car"):
        predict_car(validate_car(t, channels, "lab.csv"), CONFIG.with_aero("none"))
