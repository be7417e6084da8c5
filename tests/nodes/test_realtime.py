"""Real-time mode runs and reports its loop statistics (figures are benchmarks, not asserted)."""
from __future__ import annotations

import json
import math
import signal
import time

import pytest

from aero_rig_nodes.nodes.timing import LoopStats, spin_realtime

from support.procs import wait_for_node
from support.rig import IDEAL_POST

pytestmark = [pytest.mark.realtime, pytest.mark.ros, pytest.mark.timeout(90)]


def test_realtime_graph_ticks_on_the_wall_clock_and_counts_what_it_missed(rig_graph):
    graph = rig_graph(aero=True, shared={"rate_hz": 250.0}, loader={"accuracy_f_max_hz": 20.0},
                      post={**IDEAL_POST, "timing": "realtime", "test.signal": "sine", "test.amplitude_m": 0.002,
                            "test.frequency_hz": 2.0, "test.duration_s": 10.0},
                      plant={"timing": "realtime"})
    start = time.perf_counter()
    end = start + 1.0
    stats = spin_realtime(graph.executor, 1 / 250.0, [graph.post.realtime_tick, graph.plant.realtime_tick],
                          lambda: time.perf_counter() < end)
    elapsed = time.perf_counter() - start
    summary = stats.summary()
    assert summary["ticks"] == graph.plant.k == graph.post.k > 0
    # never more ticks (run or skipped) than deadlines that passed while it ran
    assert summary["ticks"] + summary["skipped_deadlines"] <= elapsed * 250 + 2
    assert 0 <= graph.plant.stale_inputs <= summary["ticks"]
    assert all(math.isfinite(summary[k]) for k in ("achieved_rate_hz", "period_p50_ms", "period_p99_ms"))
    graph.spin_until(lambda: len(graph.corners) >= summary["ticks"] - 5, 5)
    assert all(math.isfinite(c.sprung_disp_m) for c in graph.corners)


def test_loop_stats_summary_from_known_start_times():
    stats = LoopStats(period_s=0.001, starts=[0.0, 0.001, 0.002, 0.0045, 0.0055], misses=1, skipped=1)
    s = stats.summary()
    assert s["ticks"] == 5 and s["achieved_rate_hz"] == pytest.approx(4 / 0.0055)
    assert s["period_max_ms"] == pytest.approx(2.5) and s["deadline_miss_fraction"] == pytest.approx(0.2)


def test_realtime_node_process_prints_its_statistics_on_sigint(procs, ros_context):
    proc = procs.start(["ros2", "run", "aero_rig_nodes", "quarter_car_plant", "--ros-args",
                        "-p", "timing:=realtime", "-p", "aero_enabled:=false", "-p", "rate_hz:=250.0"])
    assert wait_for_node(ros_context, "quarter_car_plant")
    time.sleep(1.0)
    assert procs.stop(proc, signal.SIGINT) == 0
    lines = [json.loads(line) for line in proc.stdout.read().splitlines() if line.startswith("{")]
    assert lines and lines[-1]["node"] == "quarter_car_plant"
    rt = lines[-1]["realtime"]
    assert rt["ticks"] > 0 and rt["stale_inputs"] == rt["ticks"]  # no post: every tick is stale
