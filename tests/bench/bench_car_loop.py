"""Benchmark (not a test): a whole-car 7-post record to a verdict, wall and CPU seconds.

The rig day's record: 70 s at 500 Hz of the F4 (written out in ``tests/support/f4_truth.py``)
on a random road on the four posts with swinging loaders, at DAQ noise; nominal, and with a
bump stop at the rear left (the slowest kind: held forces), on the linear car (the car file
without its ``nonlinear`` parts, truth and model) and on the car as filed (its damper curves,
bump stops and lift-off in both: every run holds forces). Prints figures only; timing is
never asserted (a shared, noisy machine).

    ./rig python tests/bench/bench_car_loop.py [--seconds 70] [--rate-hz 500] [--only linear|as_filed]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from aero_rig_nodes.analysis.discrepancy.car_refine import find_car_effect  # noqa: E402
from aero_rig_nodes.analysis.measured_car import validate_car  # noqa: E402
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig  # noqa: E402

from support.f4_truth import f4_record  # noqa: E402

CASES = {"nominal": {}, "bump stop at RL": {"bump": (2, 0.003, 100000.0)}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=70.0)
    parser.add_argument("--rate-hz", type=float, default=500.0)
    parser.add_argument("--only", choices=("linear", "as_filed"))
    args = parser.parse_args()
    params = CarParams.named("f4_single_seater")
    filed = VehicleConfig.from_car_params(params)
    cars = {"linear": filed.with_(nonlinear=()), "as_filed": filed}
    print(f"whole-car pass, F4, {args.seconds:g} s at {args.rate_hz:g} Hz "
          f"({int(args.seconds * args.rate_hz)} samples, 18 channels)")
    print("| car | record | verdict | wall s | CPU s |\n|---|---|---|---:|---:|")
    for car, config in cars.items():
        if args.only and car != args.only:
            continue
        for name, truth in CASES.items():
            t, channels = f4_record(params, rate_hz=args.rate_hz, seconds=args.seconds,
                                    own_nonlinear=bool(config.nonlinear), **truth)
            record = validate_car(t, channels, name)
            wall, cpu = time.perf_counter(), time.process_time()
            finding = find_car_effect(record, config)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            said = finding.status + "".join(
                f", {e.label} ({', '.join(f'{k} {v:.4g}' for k, v in e.params.items())})" for e in finding.effects)
            print(f"| {car} | {name} | {said} | {wall:.1f} | {cpu:.1f} |", flush=True)


if __name__ == "__main__":
    main()
