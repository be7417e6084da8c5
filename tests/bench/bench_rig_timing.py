"""Benchmark (not a test): lockstep throughput and real-time loop quality of the rig.

    ./rig python tests/bench/bench_rig_timing.py [--seconds 10] [--json out.json]

Reports
- lockstep ticks per second at 1 kHz sim rate, the three tick nodes (road_post,
  quarter_car_plant, aero_load) in one process (EventsExecutor) and each in its own
  process (`ros2 run`), on a random road;
- the real-time mode (one process, soft real time, see nodes/timing.py): achieved
  rate, p50/p99 loop period and deadline-miss fraction at 250, 500 and 1000 Hz.

Wall-clock figures on a shared 2-core VM: run it a few times, report the spread.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))

import rclpy  # noqa: E402
from aero_rig_msgs.msg import CornerState  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from support.rig import IDEAL_POST  # noqa: E402

from aero_rig_nodes.nodes.conversions import CORNER  # noqa: E402
from aero_rig_nodes.nodes.graph import RigGraph  # noqa: E402
from aero_rig_nodes.nodes.timing import spin_realtime  # noqa: E402

ROAD = {"profile": "random", "road_class": "C", **IDEAL_POST}


def lockstep_in_process(seconds: float) -> dict:
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    graph = RigGraph(ctx, aero=True, record=False, post={**ROAD, "duration_s": seconds + 2.0})
    try:
        graph.run_ticks(500, 60)  # warm up, discovery done
        k0, t0 = graph.plant.k, time.perf_counter()
        graph.run_ticks(k0 + int(seconds * 1000), 600)
        elapsed = time.perf_counter() - t0
        return {"ticks": graph.plant.k - k0, "seconds": elapsed, "ticks_per_s": (graph.plant.k - k0) / elapsed}
    finally:
        graph.close()
        ctx.try_shutdown()


def lockstep_processes(seconds: float) -> dict:
    """Each node its own process; the rate is measured from corner_state arrivals."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_watch", context=ctx)
    arrivals: list[tuple[int, float]] = []
    node.create_subscription(CornerState, "corner_state", lambda raw: arrivals.append((CORNER.decode(raw).seq,
                                                                         time.perf_counter())), 1000, raw=True)
    post = [f"{k}:={v}" for k, v in {**ROAD, "duration_s": seconds + 3.0}.items()]
    argv = {"aero_load": [], "quarter_car_plant": ["aero_enabled:=true"], "road_post": post}
    procs = [subprocess.Popen(["ros2", "run", "aero_rig_nodes", exe, "--ros-args",
                               *sum((["-p", p] for p in params), [])],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
             for exe, params in argv.items()]
    try:
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        end = time.monotonic() + seconds + 60
        while time.monotonic() < end and (not arrivals or arrivals[-1][0] < (seconds + 2.5) * 1000):
            executor.spin_once(timeout_sec=0.05)
        seqs = [(s, t) for s, t in arrivals if 1000 <= s <= (seconds + 1) * 1000]
        (s0, t0), (s1, t1) = seqs[0], seqs[-1]
        return {"ticks": s1 - s0, "seconds": t1 - t0, "ticks_per_s": (s1 - s0) / (t1 - t0)}
    finally:
        for p in procs:
            if p.poll() is None:
                os.kill(p.pid, signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
        node.destroy_node()
        ctx.try_shutdown()


def realtime(rate_hz: float, seconds: float) -> dict:
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    shared = {"rate_hz": rate_hz}
    graph = RigGraph(ctx, aero=True, record=False, shared=shared,
                     post={**ROAD, "timing": "realtime", "duration_s": seconds + 5},
                     plant={"timing": "realtime"},
                     loader={"accuracy_f_max_hz": min(30.0, rate_hz / 12.5)})  # 250 Hz: accurate to 20 Hz
    try:
        end = time.perf_counter() + seconds
        stats = spin_realtime(graph.executor, 1.0 / rate_hz, [graph.post.realtime_tick, graph.plant.realtime_tick],
                              lambda: time.perf_counter() < end)
        out = stats.summary()
        out["stale_inputs_fraction"] = graph.plant.stale_inputs / max(1, out["ticks"])
        return out
    finally:
        graph.close()
        ctx.try_shutdown()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="sim/wall seconds per case")
    parser.add_argument("--json", help="also write the figures here")
    args = parser.parse_args()
    results = {"lockstep_one_process": lockstep_in_process(args.seconds)}
    print(f"lockstep, one process:      {results['lockstep_one_process']['ticks_per_s']:8.0f} ticks/s", flush=True)
    results["lockstep_processes"] = lockstep_processes(args.seconds)
    print(f"lockstep, three processes:  {results['lockstep_processes']['ticks_per_s']:8.0f} ticks/s", flush=True)
    for rate in (250.0, 500.0, 1000.0):
        r = results[f"realtime_{rate:.0f}hz"] = realtime(rate, args.seconds)
        print(f"real time {rate:6.0f} Hz: achieved {r['achieved_rate_hz']:7.1f} Hz, period p50 "
              f"{r['period_p50_ms']:.3f} ms, p99 {r['period_p99_ms']:.3f} ms, max {r['period_max_ms']:.1f} ms, "
              f"misses {100 * r['deadline_miss_fraction']:.2f} %, stale inputs "
              f"{100 * r['stale_inputs_fraction']:.1f} %", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
