"""Benchmark (not a test): the whole-car loop's held-force stepping, one car and cars together.

Prints figures only; timing is never asserted (shared, noisy machine).

    ./rig python tests/bench/bench_car_stepping.py [--repeat 3] [--seconds 4]

The F4 (``f4_single_seater``) at 500 Hz on random posts and loaders near its packers: as filed
(its own damper curves, bump stops, lift-off), with a bump stop added, and the linear car with
two effects at two corners (``CarEffectSimulator.run``); then K copies of the car as filed
with other packer parameters stepped together (``on_car.run_together``), per car.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from aero_rig_nodes.physics.effects.on_car import CarEffect, CarEffectSimulator, run_together
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig

DT = 2e-3


def best_of(repeat: int, fn) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=4.0)
    args = parser.parse_args()
    filed = VehicleConfig.from_car_params(CarParams.named("f4_single_seater"))
    rng = np.random.default_rng(0)
    n = int(args.seconds / DT)
    road = 0.003 * rng.standard_normal((n, 4))
    loads = np.array([900.0, 900.0, 1300.0]) + 100.0 * rng.standard_normal((n, 3))
    stop = lambda gap: CarEffect.make("bump_stop", "RL", {"gap_m": gap, "stiffness_Npm": 1e5})  # noqa: E731
    cases = [("as filed", filed, []), ("as filed + a bump stop", filed, [stop(0.003)]),
             ("linear + two effects", filed.with_(nonlinear=()), [stop(0.003), CarEffect.make("coulomb_friction", "FL", {})])]
    print(f"{args.seconds:g} s at {1 / DT:g} Hz, CPU s, best of {args.repeat}\n")
    print("| car | sub-steps | one run s | us per sub-step |\n|---|---:|---:|---:|")
    for name, cfg, effects in cases:
        sim = CarEffectSimulator(cfg, effects, DT)
        s = best_of(args.repeat, lambda: sim.run(road, loads, start="static"))
        print(f"| {name} | {sim.substeps} | {s:.3f} | {s / (n * sim.substeps) * 1e6:.1f} |")
    print("\n| cars together (as filed + a bump stop) | s | per car s |\n|---:|---:|---:|")
    for k in (1, 4, 16):
        runs = [(CarEffectSimulator(filed, [stop(0.003 + 1e-4 * i)], DT), loads) for i in range(k)]
        s = best_of(args.repeat, lambda: run_together(runs, road, start="static"))
        print(f"| {k} | {s:.3f} | {s / k:.3f} |")


if __name__ == "__main__":
    main()
