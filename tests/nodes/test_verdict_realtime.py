"""The verdict on a real-time run's timing: a node beyond the run's limits on deadline misses
or stale inputs fails it, named with its figures; within them the run passes saying its worst."""
from __future__ import annotations

from aero_rig_nodes.run import RunSummary, decide

LIMITS = {"deadline_miss_fraction": 0.01, "stale_input_fraction": 0.02}
# As measured across processes at 1 kHz (a quiet machine): the plant at 532 Hz, 41 % of its
# deadlines missed, most of its ticks on stale inputs; the posts on time.
PLANT = {"ticks": 10_000, "deadline_miss_fraction": 0.41, "stale_inputs": 9_000}
POST = {"ticks": 10_000, "deadline_miss_fraction": 0.004, "stale_inputs": 0}


def _run(realtime: dict, limits: dict = LIMITS) -> RunSummary:
    return decide(RunSummary(run_id=1, ticks_planned=10_000, ticks_completed=10_000, realtime=realtime,
                             realtime_limits=dict(limits)))


def test_a_node_missing_its_deadlines_fails_the_run_with_its_figures():
    s = _run({"/car_plant": PLANT, "/road_post_fl": POST})
    assert s.verdict == "fail"
    assert s.reason == ("real time not kept: /car_plant missed 41.0 % of its deadlines (limit 1 %), ran 9,000 of "
                        "10,000 ticks (90.0 %) on stale inputs (limit 2 %)")


def test_stale_inputs_alone_fail_and_every_node_beyond_is_named():
    stale = {"ticks": 7_136, "deadline_miss_fraction": 0.0, "stale_inputs": 2_146}    # 30 %, as at 500 Hz
    late_post = {"ticks": 7_136, "deadline_miss_fraction": 0.03, "stale_inputs": 0}
    s = _run({"/car_plant": stale, "/road_post_fl": late_post})
    assert s.reason == ("real time not kept: /car_plant ran 2,146 of 7,136 ticks (30.1 %) on stale inputs "
                        "(limit 2 %); /road_post_fl missed 3.0 % of its deadlines (limit 1 %)"), s.reason


def test_within_the_limits_the_run_passes_and_says_its_worst_node():
    s = _run({"/car_plant": {"ticks": 10_000, "deadline_miss_fraction": 0.006, "stale_inputs": 150},
              "/road_post_fl": POST})
    assert s.verdict == "pass", s.reason
    assert "real time: at most 0.6 % of deadlines missed, at /car_plant" in s.reason


def test_the_limits_travel_with_the_record_and_judge_it_the_same_read_back():
    s = _run({"/car_plant": PLANT})
    back = decide(RunSummary.from_json(s.to_json()))
    assert (back.verdict, back.reason) == (s.verdict, s.reason)
    assert back.realtime_limits == LIMITS


def test_a_run_without_limits_is_not_judged_on_timing():
    """A lockstep run has no limits (its results do not depend on the wall clock)."""
    assert _run({"/car_plant": PLANT}, limits={}).verdict == "pass"
