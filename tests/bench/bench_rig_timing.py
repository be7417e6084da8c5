"""Benchmark (not a test): lockstep throughput and real-time loop quality of the rig.

    ./rig python tests/bench/bench_rig_timing.py [--rig quarter_car|seven_post] [--seconds 10]
        [--json out.json] [--profile N]

Reports, for the rig chosen (``nodes.rig_layout``: the quarter car's three tick nodes, or
the 7-post rig's four posts, car plant and three loaders):
- lockstep ticks per second at 1 kHz sim rate, every node in one process
  (EventsExecutor), and every node in its own process (`ros2 run`), on a random road; for
  the latter, the CPU each node's process spends per tick (the floor two cores put on it);
- the real-time mode in one process (soft real time, see nodes/timing.py): achieved
  rate, p50/p99 loop period and deadline-miss fraction at 250, 500 and 1000 Hz;
- ``--profile N``: where the time of the one-process lockstep run goes (cProfile, the
  N most expensive functions by own time).

Wall-clock figures on a shared 2-core VM: run it a few times, report the spread.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import signal
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))

import rclpy  # noqa: E402
from aero_rig_msgs.msg import ChassisState  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from support.rig import IDEAL_POST  # noqa: E402

from aero_rig_nodes.nodes.conversions import CHASSIS  # noqa: E402
from aero_rig_nodes.apps.graph import RigGraph  # noqa: E402
from aero_rig_nodes.nodes.rig_layout import rig_layout  # noqa: E402
from aero_rig_nodes.nodes.timing import spin_realtime  # noqa: E402

# The drive: a random road (class B: no corner lifts off on either car; each post synthesises
# its wheel track, 1000 cosines a sample) or, --drive sweep, a constant-velocity pitch sweep
# (a few operations a sample: the rig's own cost).
DRIVES = {"road": {"test.mode": "road", "test.signal": "random", "test.road_class": "B", "test.speed_mps": 30.0},
          "sweep": {"test.mode": "pitch", "test.signal": "sweep_log", "test.velocity_mps": 0.1, "test.f0_hz": 1.0,
                    "test.f1_hz": 20.0}}
ROAD = {**DRIVES["road"], **IDEAL_POST}


def _graph(ctx, rig: str, **kw) -> RigGraph:
    return RigGraph(ctx, rig=rig, aero=True, record=False, **kw)


def lockstep_in_process(rig: str, seconds: float, profile: int = 0) -> dict:
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    graph = _graph(ctx, rig, post={**ROAD, "test.duration_s": seconds + 2.0})
    try:
        graph.run_ticks(500, 60)  # warm up, discovery done
        prof = cProfile.Profile() if profile else None
        k0, t0 = graph.plant.k, time.perf_counter()
        if prof:
            prof.enable()
        graph.run_ticks(k0 + int(seconds * 1000), 600)
        elapsed = time.perf_counter() - t0
        if prof:
            prof.disable()
        out = {"ticks": graph.plant.k - k0, "seconds": elapsed, "ticks_per_s": (graph.plant.k - k0) / elapsed}
        if prof:
            text = io.StringIO()
            pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(profile)
            out["profile"] = text.getvalue()
        return out
    finally:
        graph.close()
        ctx.try_shutdown()


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ",".join(f"'{x}'" if isinstance(x, str) else str(x) for x in v) + "]"
    return str(v)


def _cpu_s(pid: int) -> float:
    """A process's CPU seconds so far (user + system, /proc/<pid>/stat; `ros2 run` execs the node)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def lockstep_processes(rig: str, seconds: float) -> dict:
    """Each node its own process; the rate is measured from plant_progress arrivals (every 8th
    tick: a watcher that woke for every tick would be a ninth process on the critical CPUs).
    Each node's CPU per tick: its process's CPU time (``_cpu_s``) read at the first arrival of
    the measured window and at its last, over the ticks between (start-up and shut-down out)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_watch", context=ctx)
    arrivals: list[tuple[int, float]] = []
    procs, names = [], []
    cpu: dict[str, tuple[int, list[float]]] = {}
    window = (1000, int((seconds + 1) * 1000))

    def arrived(raw) -> None:
        seq = CHASSIS.decode(raw).seq
        arrivals.append((seq, time.perf_counter()))
        for edge, key in zip(window, ("start", "end")):
            if seq >= edge and key not in cpu:
                cpu[key] = (seq, [_cpu_s(p.pid) for p in procs])

    node.create_subscription(ChassisState, "plant_progress", arrived, 1000, raw=True)
    post = {**ROAD, "test.duration_s": seconds + 3.0}
    for spec in rig_layout(rig, aero=True):
        names.append(spec.name)
        params = {**spec.params, **(post if spec.role == "post" else {})}
        argv = ["ros2", "run", "aero_rig_nodes", spec.executable, "--ros-args", "-r", f"__node:={spec.name}"]
        argv += sum((["-p", f"{k}:={_value(v)}"] for k, v in params.items()), [])
        procs.append(subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True))
    try:
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        end = time.monotonic() + seconds + 90
        while time.monotonic() < end and (not arrivals or arrivals[-1][0] < (seconds + 2.5) * 1000):
            executor.spin_once(timeout_sec=0.05)
        seqs = [(s, t) for s, t in arrivals if 1000 <= s <= (seconds + 1) * 1000]
        (s0, t0), (s1, t1) = seqs[0], seqs[-1]
        (c0, start), (c1, stop) = cpu["start"], cpu["end"]
        per_tick = {name: 1e3 * (b - a) / (c1 - c0) for name, a, b in zip(names, start, stop)}
        return {"ticks": s1 - s0, "seconds": t1 - t0, "ticks_per_s": (s1 - s0) / (t1 - t0),
                "processes": len(procs), "cpu_ms_per_tick": per_tick}
    finally:
        for p in procs:
            if p.poll() is None:
                os.kill(p.pid, signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
        node.destroy_node()
        ctx.try_shutdown()


def realtime(rig: str, rate_hz: float, seconds: float) -> dict:
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    graph = _graph(ctx, rig, shared={"rate_hz": rate_hz},
                   post={**ROAD, "timing": "realtime", "test.duration_s": seconds + 5},
                   plant={"timing": "realtime"},
                   loader={"accuracy_f_max_hz": min(30.0, rate_hz / 12.5)})  # 250 Hz: accurate to 20 Hz
    try:
        end = time.perf_counter() + seconds
        ticks = [p.realtime_tick for p in graph.posts] + [graph.plant.realtime_tick]
        stats = spin_realtime(graph.executor, 1.0 / rate_hz, ticks, lambda: time.perf_counter() < end)
        out = stats.summary()
        out["stale_inputs_fraction"] = graph.plant.stale_inputs / max(1, out["ticks"])
        return out
    finally:
        graph.close()
        ctx.try_shutdown()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rig", default="quarter_car", choices=["quarter_car", "seven_post"])
    parser.add_argument("--seconds", type=float, default=10.0, help="sim/wall seconds per case")
    parser.add_argument("--json", help="also write the figures here")
    parser.add_argument("--profile", type=int, default=0, help="print the N costliest functions (one process)")
    parser.add_argument("--skip-realtime", action="store_true")
    parser.add_argument("--drive", default="road", choices=sorted(DRIVES), help="what the posts run")
    args = parser.parse_args()
    ROAD.clear()
    ROAD.update({**DRIVES[args.drive], **IDEAL_POST})
    rig = args.rig
    one = lockstep_in_process(rig, args.seconds, args.profile)
    results = {"rig": rig, "drive": args.drive, "lockstep_one_process": {k: v for k, v in one.items() if k != "profile"}}
    print(f"[{rig}] lockstep, one process:        {one['ticks_per_s']:8.0f} ticks/s", flush=True)
    if args.profile:
        print(one["profile"], flush=True)
    multi = results["lockstep_processes"] = lockstep_processes(rig, args.seconds)
    print(f"[{rig}] lockstep, {multi['processes']} processes:        {multi['ticks_per_s']:8.0f} ticks/s", flush=True)
    per_tick = multi["cpu_ms_per_tick"]
    print(f"[{rig}] CPU per tick, each node's process (ms; /proc, {multi['ticks']} ticks):", flush=True)
    for name, ms in per_tick.items():
        print(f"    {name:24s} {ms:6.3f}", flush=True)
    total = sum(per_tick.values())
    print(f"    {'all nodes':24s} {total:6.3f}  (two cores: at most {2000.0 / total:.0f} ticks/s if the CPU "
          "were all there is)", flush=True)
    for rate in () if args.skip_realtime else (250.0, 500.0, 1000.0):
        r = results[f"realtime_{rate:.0f}hz"] = realtime(rig, rate, args.seconds)
        print(f"[{rig}] real time {rate:6.0f} Hz: achieved {r['achieved_rate_hz']:7.1f} Hz, period p50 "
              f"{r['period_p50_ms']:.3f} ms, p99 {r['period_p99_ms']:.3f} ms, max {r['period_max_ms']:.1f} ms, "
              f"misses {100 * r['deadline_miss_fraction']:.2f} %, stale inputs "
              f"{100 * r['stale_inputs_fraction']:.1f} %", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
