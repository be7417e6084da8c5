"""Benchmark (not a test): seconds to simulate one hour of 1 kHz road input offline.

Prints figures only; timing is never asserted (shared, noisy machine).

    PYTHONPATH=src/aero_rig_nodes python tests/bench/bench_offline_sim.py [--repeat 5]

Also times the streaming objects the nodes step once per tick.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from aero_rig_nodes.physics import DiscreteAeroFilter, DiscreteQuarterCar, OfflineSimulator, RigParams


def best_of(repeat: int, fn) -> tuple[float, float]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--rate-hz", type=float, default=1000.0)
    parser.add_argument("--hours", type=float, default=1.0)
    args = parser.parse_args()
    rig = RigParams.paper()
    dt = 1.0 / args.rate_hz
    n = int(args.hours * 3600 * args.rate_hz)
    road = 0.005 * np.random.default_rng(0).standard_normal(n)
    print(f"{n} samples ({args.hours:g} h at {args.rate_hz:g} Hz), quarter car + Theodorsen aero (6 states)")

    t0 = time.perf_counter()
    two = OfflineSimulator(rig, dt, outputs=("sprung_disp_m", "tire_load_change_N"))
    print(f"  build (expm + eig):               {1e3 * (time.perf_counter() - t0):8.1f} ms")
    lo, med = best_of(args.repeat, lambda: two.run(road))
    print(f"  run, 2 outputs:                   {lo:8.3f} s best, {med:.3f} s median")
    full = OfflineSimulator(rig, dt)
    lo, med = best_of(args.repeat, lambda: full.run(road))
    print(f"  run, all {len(full.outputs)} outputs:                {lo:8.3f} s best, {med:.3f} s median")
    force = 10.0 * np.random.default_rng(1).standard_normal(n)
    lo, med = best_of(args.repeat, lambda: two.run(road, force))
    print(f"  run, 2 outputs, road + force:     {lo:8.3f} s best, {med:.3f} s median")

    ticks = 20000
    plant = DiscreteQuarterCar.from_params(rig, dt)
    aero = DiscreteAeroFilter.from_params(rig.wing, dt)
    r = road[:ticks]

    def loop() -> None:
        for x in r:
            plant.step(x, aero.step(plant.sprung_velocity_mps))

    lo, med = best_of(args.repeat, loop)
    print(f"  streaming plant.step + aero.step: {1e6 * lo / ticks:8.2f} us per tick best, "
          f"{1e6 * med / ticks:.2f} median")


if __name__ == "__main__":
    main()
