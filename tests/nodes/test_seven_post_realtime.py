"""The 7-post rig in real time across processes ends with a verdict that tells its timing.

bringup starts every node its own process on the wall clock (250 Hz, a 3 s heave sine, the
recorder on) and judges the run by its default limits (1 % deadline misses, 2 % stale inputs
per node). How well a shared 2-core machine keeps time is the benchmark's to measure
(``tests/bench/bench_rig_timing.py``), not this test's: it holds that every real-time tick node's
figures are in the record, and that the verdict is what those figures and the limits make
it (a node beyond a limit fails the run, named; none beyond, the run passes and says its
worst), printed and stored alike.
"""
from __future__ import annotations

import pytest

from aero_rig_nodes.bagio import read_run_summary

from support.rig import run_bringup

pytestmark = [pytest.mark.ros, pytest.mark.realtime, pytest.mark.timeout(240)]
TICK_NODES = {"/car_plant", "/road_post_fl", "/road_post_fr", "/road_post_rl", "/road_post_rr"}


def test_a_realtime_seven_post_run_ends_with_every_nodes_misses_and_stale_inputs_judged(tmp_path):
    bag = tmp_path / "rt"
    run = run_bringup("--rig", "seven_post", "--timing", "realtime", "--rate-hz", "250", "--bag", str(bag),
                      "--timeout", "150", "--test", "heave sine amplitude_m=0.002 frequency_hz=2 duration_s=3",
                      timeout_s=200)
    summary = read_run_summary(bag)
    assert summary is not None, run.stdout[-2000:] + run.stderr[-2000:]
    assert summary.realtime_limits == {"deadline_miss_fraction": 0.01, "stale_input_fraction": 0.02}
    assert set(summary.realtime) == TICK_NODES, summary.realtime
    beyond = []
    for node, stats in summary.realtime.items():
        ticks, misses, stale = stats["ticks"], stats["deadline_miss_fraction"], stats["stale_inputs"]
        assert ticks > 0 and 0.0 <= misses <= 1.0 and 0 <= stale <= ticks, (node, stats)
        if misses > 0.01 or stale / ticks > 0.02:
            beyond.append(node)
    if beyond:
        assert summary.verdict == "fail" and summary.reason.startswith("real time not kept: "), summary.reason
        named = {part.split(" ", 1)[0] for part in summary.reason.removeprefix("real time not kept: ").split("; ")}
        assert named == set(beyond), (summary.reason, beyond)
        assert run.returncode == 1
    else:
        assert summary.verdict == "pass" and "real time: at most" in summary.reason, summary.reason
        assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert f"[bringup] {summary.headline()}" in run.stdout + run.stderr
