"""A 7-post record of the F4 whose loaders ran the rig's aero model and were not logged.

The record the speed-only path of the whole-car loop takes (posts, outputs, ``speed_mps``,
no loader forces), made by the rig's own loop as the node graph runs it
(``vehicle.loop.simulate_car_loop``: the plant stepped exactly over each tick, the loaders'
discrete Theodorsen filters (Tustin), map and force loop on the car state of the tick,
held over the next): a second formulation of what the loop's model (``car_lti``: the aero
closed inside the car in continuous time, through a continuous force loop) computes. They
differ by the loop's sample hold, which shrinks with the tick (``tests/physics/vehicle/
test_car_lti.py`` holds that).

The zero is the contract's: the loop's outputs are deviations from the plant's trim, so
the trim's static response from the zero (``statics.trim_outputs``, the rig bag's own
conversion) is added. The truths are ones that leave the static state as it is (a damper
rate: no force at rest), so the rig's trim (the file's ride heights under the trim loads)
and the car's in moving air (the map's downforce at the ride height it sits at) are the
same state.
"""
from __future__ import annotations

import numpy as np

from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig
from aero_rig_nodes.physics.vehicle.loader import loader_trim_N
from aero_rig_nodes.physics.vehicle.loop import loop_labels, simulate_car_loop
from aero_rig_nodes.physics.vehicle.statics import trim_outputs

from .f4_truth import CORNERS, channel_noise

__all__ = ["moving_air_record", "loop_channels", "random_road"]


def random_road(n: int, dt: float, rng: np.random.Generator) -> np.ndarray:
    """A random road on the four posts, 0.5-20 Hz, 3 mm RMS each, faded in over 0.5 s."""
    spec = np.fft.rfft(rng.standard_normal((n, 4)), axis=0)
    f = np.fft.rfftfreq(n, dt)
    spec[(f < 0.5) | (f > 20.0)] = 0.0
    road = np.fft.irfft(spec, n, axis=0)
    return road * 0.003 / road.std(axis=0) * np.clip(np.arange(n) * dt / 0.5, 0.0, 1.0)[:, None]


def loop_channels(config: VehicleConfig, road: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """The contract's channels of the rig's loop on ``road`` (N, 4), exact: sample k's outputs
    are the plant's left limits at t_k (the posts of sample k-1 held over the tick before, the
    contract's ``outputs_at = "previous"``), the car at trim before the first tick."""
    vel = np.vstack([np.zeros((1, 4)), np.diff(road, axis=0) / dt])    # the rig's backward difference
    y = simulate_car_loop(config, road[:-1], dt, road_vel_mps=vel[:-1])
    labels = loop_labels(config)
    offsets = trim_outputs(config, loader_trim_N(config, dt))

    def column(label: str, static: bool = True) -> np.ndarray:
        out = np.zeros(len(road))
        out[1:] = y[:, labels.index(label)]
        return out + (offsets[label] if static else 0.0)

    channels = {}
    for i, c in enumerate(CORNERS):
        name = config.corner_names[i]
        channels[f"post_{c}_m"], channels[f"post_vel_{c}_mps"] = road[:, i], vel[:, i]
        channels[f"damper_{c}_m"] = column(f"suspension_compression_m[{name}]")
        channels[f"tire_load_{c}_N"] = column(f"tire_load_change_N[{name}]")
        channels[f"body_acc_{c}_mps2"] = column(f"sprung_acc_mps2[{name}]", static=False)
    for axle in config.axle_names:
        channels[f"{axle}_ride_height_m"] = column(f"ride_height_change_m[{axle}]")
    channels["speed_mps"] = np.full(len(road), config.air_speed_mps)
    return channels


def moving_air_record(params: CarParams, *, rate_hz: float = 500.0, seconds: float = 4.0, seed: int = 7,
                      damper_rate_change: tuple[int, float] = (0, 0.0), noise: bool = True):
    """(time_s, channels) of the linear F4 (its file's aero, loaders and speed) on a random road,
    the loaders' forces left out; ``damper_rate_change``: (corner, N s/m at the wheel) the truth's
    damper has more than the file's; the outputs with DAQ noise (``f4_truth.channel_noise``)."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate_hz
    n = int(round(seconds * rate_hz)) + 1
    config = VehicleConfig.from_car_params(params).with_(nonlinear=())
    corner, delta = damper_rate_change
    if delta:
        rates = config.dampers.linear_Nspm.copy()
        rates[corner] += delta
        config = config.with_(dampers=type(config.dampers).linear(rates))
    channels = loop_channels(config, random_road(n, dt, rng), dt)
    if noise:
        for name in channels:
            if not name.startswith(("post_", "speed_")):
                channels[name] = channels[name] + channel_noise(name) * rng.standard_normal(n)
    return np.arange(n) * dt, channels
