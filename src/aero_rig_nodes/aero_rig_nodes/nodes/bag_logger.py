"""bag_logger: records rig topics to a rosbag2 bag (metadata.yaml + MCAP), as it goes.

Subscriptions are raw (CDR bytes go straight to ``bagio.BagWriter``, nothing is
deserialised); the record time is the receive time at the logger (system clock, or
the node clock when use_sim_time is set; Jazzy's EventsExecutor cannot hand over the
middleware's MessageInfo), while analysis reads the header stamps. Rig topics of
known type are subscribed at once; any other topic when the graph shows its type
(polled every ``discovery_period_s``), with reliability/durability matching the
publishers', like rosbag2.

What it holds, and what it lost. Only its own run's messages are recorded (a message
of another run is counted and left out). The tick topics' seq (per corner/loader) and
each node's event seq are followed as they arrive: a gap is a message the recorder
never got (a stalled recorder whose publishers' histories overflowed, a dropped
connection), counted per topic. When the supervisor's ``run_summary`` event arrives,
the recorder completes it at the stop with what it recorded and what it lost (a loss
fails a run that had passed), writes it as the bag's last ``rig_events`` message and
into metadata.yaml (``custom_data["aero_rig.run_summary"]``, JSON). A bag whose run
never sent a summary (unsupervised, or its supervisor died) gets one with the verdict
``incomplete``. ``bagio.read_run_summary`` reads it back.

Stopping: SIGINT/SIGTERM/SIGHUP close the bag cleanly (summary, footer, final
metadata.yaml, ``custom_data`` with the stop reason). After a SIGKILL the bag is readable up to its
last complete chunk (``bagio.BagReader(path, recover=True)`` or ``bagio.recover_bag``).
A chunk goes to disk when it reaches ``chunk_size_bytes`` or ``flush_period_s`` after
the previous one (checked every 0.1 s), so a SIGKILL loses at most the messages of
the last min(chunk_size_bytes of records, flush_period_s + 0.1 s), plus what the
middleware had not handed over yet. Measured at 1 kHz (4 topics, defaults 256 KiB /
0.5 s): the last 0.19-0.60 s before the kill, i.e. at most ~2,400 messages.

Events (rig_events): recording_started, recording_stopped (INFO), bag_write_failed
(FAULT: recording stops, the file keeps its complete chunks), topic_type_mismatch
and topic_type_unknown (WARN).
"""
from __future__ import annotations

import functools
import importlib
import sys
import time
from pathlib import Path

from aero_rig_msgs.msg import AeroLoad, ChassisState, CornerState, PostState, RigEvent
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from aero_rig_nodes.bagio import COMPRESSIONS, BagError, BagWriter
from aero_rig_nodes.bagio.constants import PARAMS_KEY
from aero_rig_nodes.nodes.cdr import FixedLayout
from aero_rig_nodes.nodes import declarations
from aero_rig_nodes.nodes.common import (
    TOPIC_AERO_LOAD, TOPIC_CHASSIS_STATE, TOPIC_CORNER_STATE, TOPIC_POST_STATE, TOPIC_RIG_EVENTS, NodeConfigError,
)
from aero_rig_nodes.nodes.lifecycle import run_node
from aero_rig_nodes.nodes.rig_node import ORPHAN_FLUSH_WAIT_S, RigNode
from aero_rig_nodes.nodes.seq_tracker import SeqTracker
from aero_rig_nodes.run import SUMMARY_KEY, RunSummary, decide

DEFAULT_TOPICS = declarations.DEFAULT_TOPICS
# Types of the rig's own topics, by last name component: subscribed before any publisher is up.
KNOWN_TYPES = {
    TOPIC_POST_STATE: "aero_rig_msgs/msg/PostState",
    TOPIC_CORNER_STATE: "aero_rig_msgs/msg/CornerState",
    TOPIC_CHASSIS_STATE: "aero_rig_msgs/msg/ChassisState",
    TOPIC_AERO_LOAD: "aero_rig_msgs/msg/AeroLoad",
    TOPIC_RIG_EVENTS: "aero_rig_msgs/msg/RigEvent",
    "clock": "rosgraph_msgs/msg/Clock",
}
HOUSEKEEPING_S = 0.1  # flush deadlines are checked this often
# Tick types whose seq must run 0, 1, 2 ... per id field (corner or loader).
TICK_LAYOUTS = {
    "aero_rig_msgs/msg/PostState": (FixedLayout(PostState), "corner"),
    "aero_rig_msgs/msg/CornerState": (FixedLayout(CornerState), "corner"),
    "aero_rig_msgs/msg/ChassisState": (FixedLayout(ChassisState), None),
    "aero_rig_msgs/msg/AeroLoad": (FixedLayout(AeroLoad), "loader"),
}
EVENT_TYPE = "aero_rig_msgs/msg/RigEvent"

PARAMS = declarations.BAG_LOGGER_PARAMS


def default_output_dir() -> Path:
    """bags/rig_<stamp> (rosbag2's naming), with a suffix if that second is taken."""
    base = Path("bags") / time.strftime("rig_%Y_%m_%d-%H_%M_%S")
    path, n = base, 1
    while path.exists():
        n += 1
        path = base.with_name(f"{base.name}_{n}")
    return path


def message_class(msgtype: str):
    """'pkg/msg/Name' -> the rosidl Python class (ImportError/AttributeError if absent)."""
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class BagLogger(RigNode):
    """Records ``topics`` into ``output_dir`` from construction until stop_recording()/destroy."""

    PARAMS = PARAMS

    def __init__(self, node_name: str = "bag_logger", **overrides) -> None:
        super().__init__(node_name, **overrides)
        p = self.settings
        if p["timing"] not in ("lockstep", "realtime"):
            raise ValueError(f"parameter timing = {p['timing']!r}: must be 'lockstep' or 'realtime'")
        if p["compression"] not in COMPRESSIONS:
            raise NodeConfigError(f"parameter compression = {p['compression']!r}: must be one of "
                                  f"{' | '.join(COMPRESSIONS)}")
        topics = [t.strip() for t in p["topics"] if t.strip()]
        if not topics:
            raise NodeConfigError("parameter topics = []: name at least one topic")
        self.topics = list(dict.fromkeys(self.resolve_topic_name(t) for t in topics))
        self.output_dir = Path(p["output_dir"]) if p["output_dir"] else default_output_dir()
        if self.output_dir.exists():
            raise NodeConfigError(f"parameter output_dir = {str(self.output_dir)!r}: exists already; "
                                  "a bag is never overwritten, choose a new folder")
        self.writer = BagWriter(self.output_dir, compression=p["compression"],
                                chunk_size_bytes=p["chunk_size_bytes"], fsync=p["fsync"])
        try:
            self.writer.open()
        except BagError as err:
            raise NodeConfigError(f"parameter output_dir = {str(self.output_dir)!r}: {err.problem}") from err
        self.recording = True
        self.failure: str | None = None
        self.subscriptions_by_topic: dict[str, object] = {}
        self.seqs = SeqTracker()
        self.sent_counts: dict[tuple[str, str], int] = {}  # (topic, node) -> messages the node sent
        self.foreign = 0
        self.strays: dict[str, int] = {}   # topic -> tick messages with this run's id no rig node can have sent
        self.run_summary: RunSummary | None = None   # the supervisor's, completed at the stop
        self.final_summary: RunSummary | None = None
        self._checks: dict[str, tuple] = {}          # topic -> (layout, id field) or "event"
        self._warned: set[str] = set()
        self._use_sim_time = self.get_parameter("use_sim_time").value
        self._last_flush = self._last_message = time.monotonic()
        try:
            for topic in self.topics:
                known = KNOWN_TYPES.get(topic.rsplit("/", 1)[-1])
                if known is not None:
                    self._subscribe(topic, known, self._default_qos())
        except BaseException:
            self.writer.abort()
            raise
        self.create_timer(HOUSEKEEPING_S, self._housekeeping)
        self.create_timer(p["discovery_period_s"], self._discover)
        self._discover()
        self._event(RigEvent.SEVERITY_INFO, "recording_started",
                    f"recording {len(self.topics)} topics to {self.output_dir} "
                    f"({p['compression']}, chunks {p['chunk_size_bytes']} B or {p['flush_period_s']} s)")

    # ---- subscriptions ---------------------------------------------------------------------
    def _default_qos(self) -> QoSProfile:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self.settings["queue_depth"],
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

    def _subscribe(self, topic: str, msgtype: str, qos: QoSProfile) -> None:
        self.writer.add_topic(topic, msgtype)
        if msgtype in TICK_LAYOUTS:
            self._checks[topic] = TICK_LAYOUTS[msgtype]
        elif msgtype == EVENT_TYPE:
            self._checks[topic] = "event"
        self.subscriptions_by_topic[topic] = self.create_subscription(
            message_class(msgtype), topic, functools.partial(self._on_message, topic), qos, raw=True)
        self.get_logger().info(f"recording {topic} [{msgtype}]")

    def _discover(self) -> None:
        """Subscribe to topics whose type the graph now shows; warn on a type mismatch."""
        if not self.recording:
            return
        graph = dict(self.get_topic_names_and_types())
        for topic in self.topics:
            types = graph.get(topic)
            if not types:
                continue
            if topic in self.subscriptions_by_topic:
                recorded = self.writer.topics[topic]
                if types != [recorded]:
                    self._warn_once(f"type:{topic}", "topic_type_mismatch",
                                    f"{topic} is published as {types}; recording only {recorded}")
                continue
            if len(types) != 1:
                self._warn_once(f"types:{topic}", "topic_type_mismatch",
                                f"{topic} has several types {types}; not recorded")
                continue
            try:
                self._subscribe(topic, types[0], self._adapted_qos(topic))
            except (ImportError, AttributeError, ValueError, BagError) as err:
                self._warn_once(f"unknown:{topic}", "topic_type_unknown",
                                f"{topic} [{types[0]}] cannot be recorded: {err}")

    def _adapted_qos(self, topic: str) -> QoSProfile:
        """Reliable/transient-local only if every publisher offers it (as rosbag2 does)."""
        qos = self._default_qos()
        offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
        if any(q.reliability == ReliabilityPolicy.BEST_EFFORT for q in offered):
            qos.reliability = ReliabilityPolicy.BEST_EFFORT
        if offered and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered):
            qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
        return qos

    # ---- hot path ----------------------------------------------------------------------------
    def _on_message(self, topic: str, data: bytes) -> None:
        if not self.recording:
            return
        self._last_message = time.monotonic()
        check = self._checks.get(topic)
        if check is not None and not self._follow(topic, check, data):
            return
        stamp = self.get_clock().now().nanoseconds if self._use_sim_time else time.time_ns()
        try:
            self.writer.write_raw(topic, stamp, data)
        except BagError as err:
            self._fail(err)

    def _follow(self, topic: str, check, data: bytes) -> bool:
        """Follow the seq of a tick or event message; False for another run's (not recorded)."""
        if check == "event":
            msg = deserialize_message(data, RigEvent)
            if msg.run_id != self.run.run_id:
                self.foreign += 1
                return False
            self.seqs.see(topic, msg.source, msg.seq, from_zero=False)
            if msg.code == "run_summary" and msg.source != self.get_fully_qualified_name():
                self._take_summary(msg.text)
            elif msg.code == "published":  # a node's last word: how many it sent on a topic
                self.sent_counts[(msg.text, msg.source)] = int(msg.value)
            return True
        layout, id_field = check
        view = layout.decode(data)
        if view.run_id != self.run.run_id:
            self.foreign += 1
            return False
        key = getattr(view, id_field) if id_field else 0
        if self.seqs.is_stray(topic, key, view.seq, int(self.run.ticks_planned),
                              realtime=self.settings["timing"] == "realtime"):
            self.strays[topic] = self.strays.get(topic, 0) + 1    # recorded as it came, not followed
            return True
        self.seqs.see(topic, key, view.seq)
        return True

    def _take_summary(self, text: str) -> None:
        try:
            self.run_summary = RunSummary.from_json(text)
        except (ValueError, TypeError) as err:
            self._warn_once("summary", "run_summary_unreadable", f"the supervisor's run summary: {err}")

    # ---- timers, stop and failure ------------------------------------------------------------
    def _housekeeping(self) -> None:
        now = time.monotonic()
        if self.recording and now - self._last_flush >= self.settings["flush_period_s"]:
            self._last_flush = now
            try:
                self.writer.flush()
            except BagError as err:
                self._fail(err)

    def shutdown(self, executor=None) -> None:
        """run_node's stop: take what the middleware still holds, close the bag with the stop
        reason, then let the events out."""
        if executor is not None:
            self.drain(executor)
        self.stop_recording(self.stop_reason or "stopped")
        super().shutdown(executor)

    def drain(self, executor, quiet_s: float = 0.3, max_s: float = 10.0) -> None:
        """Spin until no message came for ``quiet_s`` (at most ``max_s``): a recorder that lags
        behind records the backlog the publishers already sent before it closes.

        The supervisor's summary comes last, behind that backlog: after a stall of 10,000
        ticks (the writers' depth) a loaded machine once needed more than 5 s to reach it, and
        the bag then held no verdict. 10 s stays inside bringup's 15 s stop timeout."""
        start = time.monotonic()
        while self.recording and time.monotonic() - start < max_s:
            executor.spin_once(timeout_sec=0.05)
            quiet = quiet_s if self.supervisor_alive() else min(quiet_s, ORPHAN_FLUSH_WAIT_S)
            if time.monotonic() - self._last_message >= quiet and not self._summary_due():
                break

    def _summary_due(self) -> bool:
        """Stopped (a signal to every process at once) before the run's summary came while its
        supervisor lives: wait for it, so that the bag stores the verdict bringup prints (it
        stored 'incomplete: recording stopped' beside bringup's ABORTED)."""
        return self.run_summary is None and self.supervisor_alive() and self.run.heartbeat_recent()

    def completed_summary(self, reason: str) -> RunSummary:
        """The supervisor's summary (or an 'incomplete' one) with what this recorder holds and lost."""
        summary = self.run_summary
        if summary is None:
            summary = RunSummary(run_id=self.run.run_id, verdict="incomplete",
                                 reason=f"no supervisor ended this run (recording stopped: {reason})")
        summary.recorded = {t: n for t, n in self.writer.counts.items()}
        drops = self.seqs.missing_by_topic()
        for topic, lost in self._unreceived().items():  # the tail the seqs cannot show
            drops[topic] = max(drops.get(topic, 0), lost)
        if self.foreign:
            summary.foreign_messages = {**summary.foreign_messages, self.get_fully_qualified_name(): self.foreign}
        summary.drops = {t: n for t, n in drops.items() if n}
        summary.strays = dict(self.strays)
        if summary.passed and (summary.drops or self.foreign or self.strays):
            decide(summary)  # a loss fails a run that had passed
        return summary

    def _unreceived(self) -> dict[str, int]:
        """Per topic: messages its nodes said they sent that the recorder does not hold."""
        sent: dict[str, int] = {}
        for (topic, _node), count in self.sent_counts.items():
            sent[topic] = sent.get(topic, 0) + count
        counts = self.writer.counts
        return {topic: n - counts.get(topic, 0) for topic, n in sent.items() if n > counts.get(topic, 0)}

    def _write_summary(self, summary: RunSummary) -> None:
        events = self.resolve_topic_name(TOPIC_RIG_EVENTS)
        text = summary.to_json()
        self.writer.set_custom_data(SUMMARY_KEY, text)
        if events in self.writer.topics:
            msg = RigEvent(run_id=self.run.run_id, severity=(RigEvent.SEVERITY_INFO if summary.passed
                                                             else RigEvent.SEVERITY_FAULT),
                           source=self.get_fully_qualified_name(), code="run_summary", text=text)
            msg.header.stamp = self.get_clock().now().to_msg()
            self.writer.write_raw(events, time.time_ns(), serialize_message(msg))

    def _write_params(self) -> None:
        path = self.settings["params_file"]
        if not path:
            return
        try:
            self.writer.set_custom_data(PARAMS_KEY, Path(path).read_text(encoding="utf-8"))
        except OSError as err:
            self._warn_once("params", "params_not_recorded", f"params file {path} not stored in the bag: {err}")

    def stop_recording(self, reason: str = "stopped") -> None:
        """Close the bag (complete: summary, footer, final metadata.yaml) and say so."""
        if not self.recording:
            return
        self.recording = False
        summary = self.final_summary = self.completed_summary(reason)
        counts = self.writer.counts
        try:
            self._write_summary(summary)
            self._write_params()
            self.writer.set_custom_data("aero_rig.stop_reason", reason)
            self.writer.close()
        except BagError as err:
            self._event(RigEvent.SEVERITY_FAULT, "bag_write_failed", f"closing the bag failed: {err}",
                        wait_acked=True)
            return
        self._event(RigEvent.SEVERITY_INFO, "recording_stopped",
                    f"{reason}: wrote {sum(counts.values())} messages on {len(counts)} topics to "
                    f"{self.output_dir}; {summary.headline()}", value=float(sum(counts.values())),
                    wait_acked=True)

    def _fail(self, err: BagError) -> None:
        """A write failed: stop recording; the file keeps every complete chunk."""
        self.recording = False
        self.failure = str(err)
        self.exit_code = 1
        self.writer.abort()
        self._event(RigEvent.SEVERITY_FAULT, "bag_write_failed",
                    f"{err}; recording stopped, the bag is readable up to its last complete chunk")

    def _warn_once(self, key: str, code: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self._event(RigEvent.SEVERITY_WARN, code, text)

    def _event(self, severity: int, code: str, text: str, *, wait_acked: bool = False, **kw) -> None:
        """Publish a RigEvent; ``wait_acked`` (only once recording is over) lets it reach its
        subscribers before the node shuts down."""
        if not self.context.ok():  # the context is gone: log only
            self.get_logger().info(f"[{code}] {text}")
            return
        try:
            self.events.publish(severity, code, text, **kw)
            if wait_acked:   # without a supervisor nobody waits for it (gone within a second)
                wait_s = 0.5 if self.supervisor_alive() else ORPHAN_FLUSH_WAIT_S
                self.events.publisher.wait_for_all_acked(Duration(seconds=wait_s))
        except Exception as err:  # publishing must never hide the bag's state
            self.get_logger().warning(f"[{code}] {text} (event not published: {err})")

    def destroy_node(self) -> None:
        self.stop_recording(self.stop_reason or "node destroyed")
        super().destroy_node()


def help_text() -> str:
    from aero_rig_nodes.nodes.node_help import node_help

    return node_help("bag_logger", __doc__, BagLogger.PARAMS)


def main(args=None) -> int:
    return run_node(BagLogger, args, help_text)


if __name__ == "__main__":
    sys.exit(main())
