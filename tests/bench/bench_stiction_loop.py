"""Benchmark (not a test): a one-corner record with stick-slip friction to a verdict, wall and CPU seconds.

The record: 40 s at 1 kHz from the independent continuous truth (``tests/discrepancy/
continuous_truth.py``, stick and slide integrated event by event), a class C road at 20 m/s,
DAQ noise; the body's guide sticks (static 30 N over sliding 20 N), and a sharp damper friction
(25 N breaking out at 0.5 mm/s: the smooth form, the slowest to hold). Prints figures only;
timing is never asserted (a shared, noisy machine).

    ./rig python tests/bench/bench_stiction_loop.py [--seconds 40] [--rate-hz 1000]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "discrepancy"))

from continuous_truth import continuous_record  # noqa: E402

from aero_rig_nodes.analysis.discrepancy import identify  # noqa: E402
from aero_rig_nodes.physics import RigParams  # noqa: E402

CASES = {"guide stiction 30/20 N": {"frame_stiction": {"kinetic_force_N": 20.0, "static_force_N": 30.0}},
         "damper friction 25 N at 0.5 mm/s": {"damper_friction": {"friction_force_N": 25.0,
                                                                  "breakout_velocity_mps": 0.0005}}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=40.0)
    parser.add_argument("--rate-hz", type=float, default=1000.0)
    args = parser.parse_args()
    print(f"one-corner loop, the paper's car, {args.seconds:g} s at {args.rate_hz:g} Hz")
    print("| record | verdict | found | truth sim s | wall s | CPU s |\n|---|---|---|---:|---:|---:|")
    for name, truth in CASES.items():
        t0 = time.perf_counter()
        record = continuous_record(truth, duration_s=args.seconds, rate_hz=args.rate_hz)
        sim_s = time.perf_counter() - t0
        w0, c0 = time.perf_counter(), time.process_time()
        result = identify(record, RigParams.paper())
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        found = "; ".join(f"{n} " + ", ".join(f"{k}={v:.4g}" for k, v in result.selected.added.params(n).items())
                          for n in result.selected.names) or "-"
        print(f"| {name} | {result.status} | {found} | {sim_s:.1f} | {wall:.1f} | {cpu:.1f} |", flush=True)


if __name__ == "__main__":
    main()
