"""The verdict on the nodes' exit codes: a bad exit fails the run; the exit watchdog's is noted."""
from __future__ import annotations

import signal

from aero_rig_nodes.run import RunSummary, decide
from aero_rig_nodes.run.verdict import EXIT_WATCHDOG_SIGNAL


def _run(codes: dict[str, int | None]) -> RunSummary:
    return decide(RunSummary(run_id=1, ticks_planned=100, ticks_completed=100, exit_codes=codes))


def test_a_killed_node_fails_the_run_naming_it():
    s = _run({"road_post": 0, "aero_load_fl": -signal.SIGKILL})
    assert s.verdict == "fail"
    assert s.reason == f"aero_load_fl stopped with exit code {-signal.SIGKILL}"


def test_the_exit_watchdog_is_noted_not_failed():
    s = _run({"road_post": 0, "aero_load_fl": -EXIT_WATCHDOG_SIGNAL})
    assert s.verdict == "pass", s.reason
    assert "aero_load_fl left without rclpy's teardown at exit" in s.reason


def test_the_watchdog_beside_a_bad_exit_still_fails():
    s = _run({"aero_load_fl": -EXIT_WATCHDOG_SIGNAL, "car_plant": 1})
    assert (s.verdict, s.reason) == ("fail", "car_plant stopped with exit code 1")


def test_writers_not_of_the_run_are_noted_in_a_passed_run_not_failed():
    """What a stranger sent is judged as it came (ignored, rejected, a stray); a forged completion
    is the supervisor's fault (forged_completion); its mere presence is noted."""
    s = decide(RunSummary(run_id=1, ticks_planned=100, ticks_completed=100,
                          foreign_writers=["/rig_supervisor (pid 4242) on /rig_events"]))
    assert s.verdict == "pass" and "1 writer(s) not of the run seen on its inputs" in s.reason, s.reason
