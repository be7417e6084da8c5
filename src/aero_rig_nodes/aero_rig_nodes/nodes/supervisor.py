"""The rig supervisor (a station manager): knows the run, starts it, watches it, ends it.

One ``RunSupervisor`` node per run. It publishes ``run_control`` (latched: ARMED, RUN,
STOP, and a heartbeat while the run lasts), listens to every node's ``rig_events``
and to the plant's ticks, and knows when the run is over: the test plan ran to its
end, or something tripped or faulted, or the plant went silent. ``summary`` then
gives the ``run.RunSummary`` with its verdict. Bring-up (processes), the demo and the
in-process test graph use it; the bag logger completes the summary and stores it with
the data.

Event codes it reads (``RigEvent.value`` / ``limit`` by code): ``test_plan`` (value =
ticks planned), ``profile_complete`` (value = post ticks in HOLD, limit = ticks),
``actuator_saturation`` (value = post ticks at a limit), ``rejected_input`` (value =
the node's total rejected so far), ``foreign_run`` (value = other runs' messages
ignored so far); every TRIP and FAULT; every WARN by code.
"""
from __future__ import annotations

import json
import math
import time

from aero_rig_msgs.msg import ChassisState, RigEvent, RunControl
from rclpy.node import Node
from rclpy.qos import QoSProfile

from aero_rig_nodes.nodes import writers
from aero_rig_nodes.nodes.cdr import FixedLayout
from aero_rig_nodes.nodes.common import TOPIC_PLANT_PROGRESS, TOPIC_RIG_EVENTS, TOPIC_RUN_CONTROL
from aero_rig_nodes.nodes.supervision import RUN_CONTROL_QOS, STALL_GAP_S
from aero_rig_nodes.run import Incident, RunSummary, decide

__all__ = ["RunSupervisor"]

CHASSIS = FixedLayout(ChassisState)
SIM_TIME_MAX_S = 1e8  # event stamps below this are sim (tick) times, above it wall-clock times


class RunSupervisor(Node):
    """Start, watch and end one run; ``summary()`` gives its record and verdict."""

    def __init__(self, *, run_id: int, rate_hz: float, rig: str = "quarter_car", test: str = "",
                 n_posts: int = 1, heartbeat_s: float = 0.25, stall_timeout_s: float = 10.0,
                 trip_grace_s: float = 0.3, node_timeout_s: float = 0.0, name: str = "rig_supervisor",
                 timing: str = "lockstep", **node_kwargs) -> None:
        super().__init__(name, **node_kwargs)
        # In real time the plant ticks on the wall clock until STOP, past the posts' last tick.
        self.timing = timing
        self.run_id, self.rate_hz, self.rig, self.test = int(run_id), float(rate_hz), rig, test
        self.n_posts, self.stall_timeout_s, self.trip_grace_s = n_posts, stall_timeout_s, trip_grace_s
        self.node_timeout_s = node_timeout_s  # the nodes' supervisor_timeout_s (0: not supervised)
        self.state, self.beat = RunControl.STATE_ARMED, 0
        self.exited: list[str] = []  # told with STOP: nodes of the run that exited early
        self.segments: list[dict] = []  # the test's segments (rigtest.TestSpec fields), for the record
        self.models: dict[str, dict] = {}  # node name -> its node_model description
        self.ticks_planned: int | None = None
        self.last_tick = -1
        self.events: list[RigEvent] = []
        self.trips: list[Incident] = []
        self.parameter_changes: list[Incident] = []
        self.faults: list[Incident] = []
        self.warnings: dict[str, int] = {}
        self.rejected: dict[str, int] = {}
        self.foreign: dict[str, int] = {}
        self.complete_posts: dict[str, tuple[int, int]] = {}  # source -> (hold ticks, ticks)
        self.ready_nodes: set[str] = set()                     # names that said node_ready
        self.saturated: dict[str, int] = {}
        # The run's processes (bringup's children and itself): the only writers the supervisor
        # believes on its own inputs; a stranger seen there is named (``nodes.writers``).
        self.trusted_pids: set[int] = set()
        self.foreign_writers: dict[str, str] = {}   # GID hex -> who, seen during the run
        self.realtime: dict[str, dict] = {}          # node -> its real-time loop's statistics (bringup's)
        self.realtime_limits: dict[str, float] = {}  # the run's limits on them (none: not judged)
        self._first_trip_at: float | None = None
        self._started_at: float | None = None
        self._last_progress = time.monotonic()
        self._last_own_tick: float | None = None
        self._own_stall_end = -1e9
        self.pub = self.create_publisher(RunControl, TOPIC_RUN_CONTROL, RUN_CONTROL_QOS)
        self.summary_pub = self.create_publisher(RigEvent, TOPIC_RIG_EVENTS, 100)  # the run_summary event
        self._events_sub = self.create_subscription(RigEvent, TOPIC_RIG_EVENTS, self._on_event,
                                                    QoSProfile(depth=1000))
        self._ticks_sub = self.create_subscription(ChassisState, TOPIC_PLANT_PROGRESS, self._on_tick, 100, raw=True)
        self.other_runs: dict[int, float] = {}  # run id -> when its supervisor was last heard
        self.create_subscription(RunControl, TOPIC_RUN_CONTROL, self._on_control, RUN_CONTROL_QOS)
        self.create_timer(heartbeat_s, self._heartbeat)
        self._send()

    # -- control ------------------------------------------------------------------------
    def _send(self) -> None:
        msg = RunControl(run_id=self.run_id, state=self.state, beat=self.beat,
                         ticks_planned=self.ticks_planned or 0, test=self.test,
                         exited=list(self.exited))
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub.publish(msg)

    def _heartbeat(self) -> None:
        self.check_own_stall()
        self.beat += 1
        self._send()
        self.check_writers()

    def check_writers(self) -> dict[str, str]:
        """The writers on plant_progress and rig_events that are not the run's, now (and kept)."""
        if not self.trusted_pids or not writers.supported():
            return {}
        now = writers.foreign_writers(self, (TOPIC_PLANT_PROGRESS, TOPIC_RIG_EVENTS), self.trusted_pids)
        self.foreign_writers.update(now)
        return now

    def check_own_stall(self) -> None:
        """Call often (the heartbeat does; so should a loop that spins us): a gap since the
        last call is the supervisor's own stall (stopped, or the machine stalled)."""
        now = time.monotonic()
        gap = now - self._last_own_tick if self._last_own_tick is not None else 0.0
        self._last_own_tick = now
        if gap < STALL_GAP_S:
            return
        self._own_stall_end = now
        if self.node_timeout_s and gap >= self.node_timeout_s and self.state != RunControl.STATE_STOP:
            # Its nodes stopped themselves meanwhile: that, not their reports, is the first cause.
            self.faults.insert(0, Incident(RigEvent.SEVERITY_FAULT, "supervisor_stalled", self.get_fully_qualified_name(),
                                           f"the supervisor had no CPU for {gap:.1f} s; its nodes stop after "
                                           f"{self.node_timeout_s:g} s without its heartbeat", None))

    def ready(self, nodes: list[str]) -> bool:
        """Every node of this run said node_ready, and the plant's ticks will reach us."""
        return set(nodes) <= self.ready_nodes and self._ticks_sub.get_publisher_count() >= 1

    def missing(self, nodes: list[str]) -> list[str]:
        return [n for n in nodes if n not in self.ready_nodes]

    def start(self) -> None:
        self.state, self._started_at = RunControl.STATE_RUN, time.monotonic()
        self._last_progress = self._started_at
        self._send()

    def stop(self, exited: list[str] | tuple[str, ...] = ()) -> None:
        """STOP, telling the nodes which of them ``exited`` early (node names)."""
        self.exited = sorted(set(self.exited) | set(exited))
        if self.state != RunControl.STATE_STOP:
            self.state = RunControl.STATE_STOP
            self._send()

    def _on_control(self, msg: RunControl) -> None:
        if msg.run_id != self.run_id:  # another supervisor on this ROS domain: a live rig
            self.other_runs[int(msg.run_id)] = time.monotonic()

    # -- what happens -------------------------------------------------------------------
    def _on_tick(self, raw: bytes) -> None:
        seq, run_id = CHASSIS.lead(raw)
        if run_id != self.run_id or seq <= self.last_tick:
            return
        if self.ticks_planned is not None and seq > self.ticks_planned and self.timing == "realtime":
            seq = self.ticks_planned     # the plan ran; the ticks after it hold the last post inputs
            if seq <= self.last_tick:
                return
        elif self.ticks_planned is not None and seq > self.ticks_planned:
            # No plant of this run can be past its plan: a stray (a test tool, a wrong node).
            # Taken as progress, it would hide the real plant's ticks behind it until the
            # stall timeout, and the verdict would blame a silent plant.
            me = self.get_fully_qualified_name()
            self.rejected[me] = self.rejected.get(me, 0) + 1
            return
        self.last_tick = seq
        self._last_progress = time.monotonic()

    def _incident(self, msg: RigEvent) -> Incident:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        tick = round(t * self.rate_hz) if t < SIM_TIME_MAX_S and self.rate_hz > 0 else None
        return Incident(int(msg.severity), msg.code, msg.source, msg.text, tick,
                        t if tick is not None else None)

    def _on_event(self, msg: RigEvent) -> None:
        if msg.run_id != self.run_id:
            return
        self.events.append(msg)
        code, source = msg.code, msg.source
        if msg.severity == RigEvent.SEVERITY_TRIP:
            self.trips.append(self._incident(msg))
            self._first_trip_at = self._first_trip_at or time.monotonic()
        elif msg.severity >= RigEvent.SEVERITY_FAULT:
            self.faults.append(self._incident(msg))
        elif msg.severity == RigEvent.SEVERITY_WARN and code not in ("rejected_input", "foreign_run"):
            self.warnings[code] = self.warnings.get(code, 0) + 1
        if code == "node_ready":
            self.ready_nodes.add(source.rsplit("/", 1)[-1])
        elif code == "parameter_changed":
            self.parameter_changes.append(self._incident(msg))
        elif code == "node_model":
            self.models[source.rsplit("/", 1)[-1]] = _model_of(msg.text)
        elif code == "test_plan" and math.isfinite(msg.value):
            self.ticks_planned = max(self.ticks_planned or 0, int(msg.value))
        elif code == "profile_complete":
            self.complete_posts[source] = (int(msg.value) if math.isfinite(msg.value) else 0,
                                           int(msg.limit) if math.isfinite(msg.limit) else 0)
        elif code == "actuator_saturation" and math.isfinite(msg.value):
            self.saturated[source] = int(msg.value)
        elif code == "rejected_input" and math.isfinite(msg.value):
            self.rejected[source] = max(self.rejected.get(source, 0), int(msg.value))
        elif code == "foreign_run" and math.isfinite(msg.value):
            self.foreign[source] = max(self.foreign.get(source, 0), int(msg.value))

    def complete(self) -> bool:
        """Every post finished its plan and the plant stepped every planned tick."""
        if len(self.complete_posts) < self.n_posts or self.ticks_planned is None:
            return False
        return self.last_tick >= self.ticks_planned

    def outcome(self) -> str | None:
        """Why the run should end now ('complete', 'trip', 'fault', 'stalled'), or None."""
        if self.faults:
            return "fault"
        if self._first_trip_at is not None and time.monotonic() - self._first_trip_at >= self.trip_grace_s:
            return "trip"  # a short grace, so the HOLD and the plant's last ticks are recorded
        if self.complete():
            strangers = self.check_writers()
            if strangers:   # a completion another writer may have forged is not believed
                self.add_fault("forged_completion", "the run's completion came with writers that are not the run's "
                               "on its progress and events: " + ", ".join(sorted(strangers.values())))
                return "fault"
            return "complete"
        if self.state == RunControl.STATE_RUN:
            silent = time.monotonic() - max(self._last_progress, self._own_stall_end)
            if silent >= self.stall_timeout_s:
                self.faults.append(Incident(RigEvent.SEVERITY_FAULT, "plant_silent", self.get_fully_qualified_name(),
                                            f"no plant tick for {silent:.1f} s (last tick {self.last_tick})",
                                            self.last_tick if self.last_tick >= 0 else None))
                return "fault"
        return None

    def add_fault(self, code: str, text: str) -> None:
        """A fault the supervisor itself found (an early exit, a timeout)."""
        self.faults.append(Incident(RigEvent.SEVERITY_FAULT, code, self.get_fully_qualified_name(), text,
                                    self.last_tick if self.last_tick >= 0 else None))

    def summary(self, *, exit_codes: dict[str, int | None] | None = None, aborted_by: str | None = None,
                early_exits: dict[str, int | None] | None = None) -> RunSummary:
        wall = time.monotonic() - self._started_at if self._started_at else math.nan
        s = RunSummary(run_id=self.run_id, rig=self.rig, test=self.test, rate_hz=self.rate_hz,
                       segments=[dict(seg) for seg in self.segments], models=dict(self.models),
                       ticks_planned=self.ticks_planned, ticks_completed=max(0, self.last_tick),
                       hold_ticks=sum(h for h, _ in self.complete_posts.values()),
                       saturated_ticks=sum(self.saturated.values()), trips=list(self.trips),
                       parameter_changes=list(self.parameter_changes),
                       faults=list(self.faults), warnings=dict(self.warnings), rejected_inputs=dict(self.rejected),
                       foreign_messages=dict(self.foreign), exit_codes=dict(exit_codes or {}), wall_s=wall,
                       realtime={k: dict(v) for k, v in self.realtime.items()},
                       realtime_limits=dict(self.realtime_limits),
                       foreign_writers=sorted(set(self.foreign_writers.values())))
        return decide(s, aborted_by=aborted_by, early_exits=early_exits)

    def publish_summary(self, summary: RunSummary) -> None:
        """The summary as a ``run_summary`` event, for the recorder to complete and store."""
        msg = RigEvent(seq=len(self.events), run_id=self.run_id,
                       severity=RigEvent.SEVERITY_INFO if summary.passed else RigEvent.SEVERITY_FAULT,
                       source=self.get_fully_qualified_name(), code="run_summary", text=summary.to_json(),
                       value=float(summary.ticks_completed), limit=float(summary.ticks_planned or 0))
        msg.header.stamp = self.get_clock().now().to_msg()
        self.summary_pub.publish(msg)


def _model_of(text: str) -> dict:
    """A node_model event's JSON (a text that is not JSON is kept as it is: the record loses nothing)."""
    try:
        value = json.loads(text)
    except ValueError:
        return {"text": text}
    return value if isinstance(value, dict) else {"text": text}
