"""A node's supervisor watchdog after the node's own stall: it allows the catch-up before it
blames the supervisor, and still stops the node when the supervisor is really gone.

``RunLink`` driven directly (its housekeeping on a clock the test moves), no DDS: the fault
matrix's recorder-stall row covers the same on real processes.
"""
from __future__ import annotations

import pytest

from aero_rig_msgs.msg import RunControl

from aero_rig_nodes.nodes import supervision


class _Node:
    def create_subscription(self, *args, **kwargs):
        return None

    def create_timer(self, *args, **kwargs):
        return None

    def get_name(self) -> str:
        return "bag_logger"


class _Events:
    def __init__(self) -> None:
        self.kinds: list[str] = []

    def publish(self, severity, kind, text, **kwargs) -> None:
        if kind != "node_ready":          # said every half second before RUN: not what is watched here
            self.kinds.append(kind)


@pytest.fixture
def clock(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(supervision.time, "monotonic", lambda: now[0])
    return now


def _link(events: _Events) -> supervision.RunLink:
    return supervision.RunLink(_Node(), events, {"run_id": 7, "wait_for_start": False, "supervisor_timeout_s": 3.0})


def _beat(link: supervision.RunLink) -> None:
    msg = RunControl()
    msg.run_id, msg.state = 7, RunControl.STATE_RUN
    link._on_control(msg)


def _run_for(link: supervision.RunLink, clock, seconds: float) -> None:
    for _ in range(int(round(seconds / supervision.HOUSEKEEPING_S))):
        clock[0] += supervision.HOUSEKEEPING_S
        link._housekeeping()


def test_after_its_own_stall_a_node_allows_the_catch_up_before_it_blames_the_supervisor(clock):
    events = _Events()
    link = _link(events)
    link._housekeeping()
    _beat(link)
    clock[0] += 6.0                       # SIGSTOP for 6 s: no housekeeping, no heartbeat
    link._housekeeping()
    assert events.kinds == ["self_stall"]
    _run_for(link, clock, 6.0 + 2.5)      # catching up: the 6 s again, then most of the timeout
    assert not link.lost and "supervisor_lost" not in events.kinds
    _beat(link)                           # the heartbeat, taken once the backlog is through
    _run_for(link, clock, 2.5)
    assert not link.lost


def test_a_supervisor_gone_for_good_is_still_found_after_the_catch_up(clock):
    events = _Events()
    link = _link(events)
    link._housekeeping()
    _beat(link)
    clock[0] += 4.0
    link._housekeeping()
    _run_for(link, clock, 4.0 + 3.0 + 0.2)   # the catch-up, then the timeout: lost
    assert link.lost and events.kinds.count("supervisor_lost") == 1


def test_a_supervisor_silent_without_any_stall_is_lost_after_the_timeout(clock):
    events = _Events()
    link = _link(events)
    link._housekeeping()
    _beat(link)
    _run_for(link, clock, 2.8)
    assert not link.lost
    _run_for(link, clock, 0.4)
    assert link.lost and events.kinds == ["supervisor_lost"]
