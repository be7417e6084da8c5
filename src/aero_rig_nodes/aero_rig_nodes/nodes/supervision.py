"""A rig node's side of supervision: its run, its supervisor's heartbeat, its own stalls.

* **Run id.** Every message carries the ``run_id`` of its run; a node takes only its
  own run's messages (two rigs on one ROS domain never mix). Others are counted and
  reported (rate-limited), never used.
* **Run control.** The supervisor publishes ``run_control`` (RunControl, latched):
  ARMED, then RUN (the start: the plant publishes tick 0 only then, when
  ``wait_for_start`` is set), then STOP; and a heartbeat while the run lasts. A node
  with ``supervisor_timeout_s`` > 0 that hears no beat for that long reports
  ``supervisor_lost`` (FAULT) and stops: a hung or dead supervisor leaves no orphans.
* **Ready.** A supervised node says ``node_ready`` (INFO) every half second while
  it is ARMED and able to run (its outputs' readers have matched), until it hears
  RUN: the supervisor counts these, per node of its own run, rather than trusting
  node names on the graph (a crashed run's nodes linger there until their lease ends).
* **Own stalls.** A housekeeping timer sees the node's own wall-clock gaps (the
  process was stopped, or the machine stalled). A gap is reported as ``self_stall``
  (WARN) and listeners are told, so a node does not blame its peers for a silence
  that was its own (input watchdogs measure from the end of the stall). The supervisor's
  heartbeat watchdog waits as long again after it (at most ``CATCH_UP_MAX_S``): a node
  that was stopped for g seconds works through what queued meanwhile for up to about g,
  and a heartbeat not yet taken then is not the supervisor's silence (seen on a loaded
  machine: the recorder, stopped past 10,000 ticks, blamed the supervisor 3 s after).
"""
from __future__ import annotations

import time
from typing import Callable

from aero_rig_msgs.msg import RigEvent, RunControl
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from aero_rig_nodes.nodes.common import TOPIC_RUN_CONTROL, ParamSpec

__all__ = ["SUPERVISION_PARAMS", "RUN_CONTROL_QOS", "RunLink", "STALL_GAP_S"]

SUPERVISION_PARAMS = (
    ParamSpec("run_id", 0, "run this node belongs to; messages of other runs are ignored (0: unsupervised)",
              "", 0, 2**32 - 1),
    ParamSpec("wait_for_start", False, "hold tick 0 until the supervisor's RUN on run_control"),
    ParamSpec("supervisor_timeout_s", 0.0, "stop when no supervisor heartbeat for this long (0: not supervised)",
              "s", 0.0, 3600.0),
)
# Latched: a node that comes up late still hears the current state.
RUN_CONTROL_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
HOUSEKEEPING_S = 0.1
STALL_GAP_S = 1.0  # a housekeeping gap this long is the node's own stall, not a slow peer
CATCH_UP_MAX_S = 10.0  # the longest catch-up after an own stall the heartbeat watchdog allows


class RunLink:
    """The node's run id, the supervisor's state and heartbeat, and the node's own stalls."""

    def __init__(self, node: Node, events, settings: dict, *, on_stop: Callable[[], None] | None = None,
                 on_lost: Callable[[], None] | None = None, ready: Callable[[], bool] | None = None) -> None:
        self._node, self._events = node, events
        self.run_id = int(settings["run_id"])
        self.needs_start = bool(settings["wait_for_start"])
        self.timeout_s = float(settings["supervisor_timeout_s"])
        self.state: int | None = None
        self.ticks_planned = 0
        self.exited: frozenset[str] = frozenset()  # nodes the supervisor saw exit early (with STOP)
        self.foreign = 0
        self._foreign_reported_at = -1e9
        self._on_stop, self._on_lost, self._ready = on_stop, on_lost, ready or (lambda: True)
        self._ready_said_at = -1e9
        self._last_beat = time.monotonic()
        self._last_housekeeping: float | None = None  # the first timer call starts the clock
        self.stall_ended_at = -1e9     # monotonic time the last own stall ended
        self._catch_up_until = -1e9    # the heartbeat watchdog counts silence from here at the earliest
        self.stall_listeners: list[Callable[[float], None]] = []
        self.lost = False
        node.create_subscription(RunControl, TOPIC_RUN_CONTROL, self._on_control, RUN_CONTROL_QOS)
        node.create_timer(HOUSEKEEPING_S, self._housekeeping)

    # -- state ----------------------------------------------------------------------------
    @property
    def started(self) -> bool:
        """May the node start ticking (RUN heard, or no start gate)?"""
        return not self.needs_start or self.state in (RunControl.STATE_RUN, RunControl.STATE_STOP)

    @property
    def stopped(self) -> bool:
        return self.state == RunControl.STATE_STOP

    def mine(self, run_id: int) -> bool:
        """True for a message of this node's run; other runs' messages are counted and reported."""
        if run_id == self.run_id:
            return True
        self.foreign += 1
        now = time.monotonic()
        if now - self._foreign_reported_at >= 1.0:  # one event a second at most
            self._foreign_reported_at = now
            self._events.publish(RigEvent.SEVERITY_WARN, "foreign_run",
                                 f"ignoring messages of run {run_id} (this is run {self.run_id}): another rig on "
                                 f"this ROS domain? {self.foreign} ignored so far", value=float(self.foreign))
        return False

    def _on_control(self, msg: RunControl) -> None:
        if msg.run_id != self.run_id:
            return
        self._last_beat = time.monotonic()
        before, self.state = self.state, msg.state
        self.ticks_planned = int(msg.ticks_planned)
        self.exited = frozenset(msg.exited)
        if msg.state == RunControl.STATE_STOP and before != RunControl.STATE_STOP and self._on_stop:
            self._on_stop()

    def heartbeat_recent(self) -> bool:
        """A supervised node whose supervisor's heartbeat came within its timeout."""
        return self.timeout_s > 0 and not self.lost and time.monotonic() - self._last_beat < self.timeout_s

    # -- housekeeping ---------------------------------------------------------------------
    def _housekeeping(self) -> None:
        now = time.monotonic()
        if self._last_housekeeping is None:  # construction and start-up are not a stall
            self._last_housekeeping = self._last_beat = now
        gap = now - self._last_housekeeping
        self._last_housekeeping = now
        if gap >= STALL_GAP_S:
            self._own_stall(gap, now)
        self._say_ready(now)
        if self.timeout_s > 0 and not self.lost and not self.stopped:
            silent = now - max(self._last_beat, self._catch_up_until)
            if silent >= self.timeout_s:
                self.lost = True
                self._events.publish(RigEvent.SEVERITY_FAULT, "supervisor_lost",
                                     f"no heartbeat from the rig supervisor (run {self.run_id}) for {silent:.1f} s; "
                                     "stopping", value=silent, limit=self.timeout_s)
                if self._on_lost:
                    self._on_lost()

    def _say_ready(self, now: float) -> None:
        supervised = self.needs_start or self.timeout_s > 0
        if not supervised or self.state not in (None, RunControl.STATE_ARMED) or now - self._ready_said_at < 0.5:
            return
        if self._ready():
            self._ready_said_at = now
            self._events.publish(RigEvent.SEVERITY_INFO, "node_ready",
                                 f"{self._node.get_name()} ready (run {self.run_id})", log=False)

    def _own_stall(self, gap_s: float, now: float) -> None:
        self.stall_ended_at = now
        self._catch_up_until = now + min(gap_s, CATCH_UP_MAX_S)
        self._events.publish(RigEvent.SEVERITY_WARN, "self_stall",
                             f"{self._node.get_name()} had no CPU for {gap_s:.1f} s (process stopped or machine "
                             "stalled); silences over that gap are its own, not its peers'", value=gap_s,
                             limit=STALL_GAP_S)
        for listener in self.stall_listeners:
            listener(now)
