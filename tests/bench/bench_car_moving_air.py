"""Benchmark (not a test): the whole-car loop's aero from the speed against the rig's own loop.

    ./rig python tests/bench/bench_car_moving_air.py [--seconds 4]

Records of the F4 from the rig's sampled loop (``tests/support/f4_moving_air.py``: the
loaders' discrete filters, map and force loop, as the node graph runs them), the loaders'
forces left out and the speed given. Prints, per channel, the model's miss on the exact
record as a share of the channel's DAQ noise at 500 Hz and 2 kHz, and the same without the
loaders' force loop in the model (an ideal actuator); then a spring 4 kN/m stiffer at FR (a
truth that moves the static state) fitted on the noisy 500 Hz record as it is and with every
position and load channel marked zero-unknown. Figures only (docs/discrepancy.md).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from aero_rig_nodes.analysis.discrepancy.car import channel_residuals, predict_car  # noqa: E402
from aero_rig_nodes.analysis.discrepancy.car_refine import find_car_effect  # noqa: E402
from aero_rig_nodes.analysis.measured_car import OUTPUT_CHANNELS, validate_car  # noqa: E402
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig  # noqa: E402

from support.f4_moving_air import loop_channels, random_road  # noqa: E402
from support.f4_truth import channel_noise  # noqa: E402


def _ratios(truth: VehicleConfig, model: VehicleConfig, rate_hz: float, seconds: float) -> dict[str, float]:
    dt = 1.0 / rate_hz
    n = int(round(seconds * rate_hz)) + 1
    channels = loop_channels(truth, random_road(n, dt, np.random.default_rng(7)), dt)
    record = validate_car(np.arange(n) * dt, channels, "loop", meta={"outputs_at": "previous"})
    return {r.channel: r.residual_rms / channel_noise(r.channel)
            for r in channel_residuals(record, predict_car(record, model))}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=4.0)
    args = parser.parse_args()
    params = CarParams.named("f4_single_seater")
    car = VehicleConfig.from_car_params(params).with_(nonlinear=())
    rows = {"500 Hz": _ratios(car, car, 500.0, args.seconds), "2 kHz": _ratios(car, car, 2000.0, args.seconds),
            "500 Hz, ideal actuator in the model": _ratios(car, car.with_(loader_bandwidth_hz=0.0), 500.0,
                                                           args.seconds)}
    print("the model's miss on the rig loop's exact record, per channel, in units of its DAQ noise")
    print("| channel | " + " | ".join(rows) + " |\n|---|" + "---:|" * len(rows))
    for ch in rows["500 Hz"]:
        print(f"| {ch} | " + " | ".join(f"{r[ch]:.3f}" for r in rows.values()) + " |")
    rates = car.wheel_rate_Npm.copy()
    rates[1] += 4000.0
    # A record as moving_air_record makes one (seed 7, 500 Hz, DAQ noise), of the stiffer car.
    rng = np.random.default_rng(7)
    dt = 1.0 / 500.0
    t = np.arange(int(round(args.seconds * 500.0)) + 1) * dt
    stiff = loop_channels(car.with_(wheel_rate_Npm=rates), random_road(t.size, dt, rng), dt)
    for name in stiff:
        if not name.startswith(("post_", "speed_")):
            stiff[name] = stiff[name] + channel_noise(name) * rng.standard_normal(t.size)
    for label, unknown in (("as it is", ()), ("positions and loads zero-unknown",
                                               tuple(c for c in OUTPUT_CHANNELS if c in stiff and "_acc_" not in c))):
        record = validate_car(t, stiff, "stiff FR", meta={"outputs_at": "previous", "zero_unknown": unknown})
        f = find_car_effect(record, car)
        print(f"spring 4000 N/m stiffer at FR, {label}: {f.status}; "
              + ", ".join(f"{e.label} {dict(e.params)}" for e in f.effects))
    return 0


if __name__ == "__main__":
    sys.exit(main())
