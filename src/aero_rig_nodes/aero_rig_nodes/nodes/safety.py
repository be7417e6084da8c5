"""Rig events, interlocks and input validation shared by the rig nodes.

As on a real rig: an interlock compares a measured value with a limit; a trip is
published once as a RigEvent (SEVERITY_TRIP) and latched, and the road posts go to
HOLD when they hear it. Rejected input (NaN/Inf, out of range) is counted and
reported, never integrated.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from aero_rig_msgs.msg import RigEvent
from rclpy.node import Node

from aero_rig_nodes.nodes.common import TOPIC_RIG_EVENTS

# Events must not be lost behind a burst of ticks: reliable, deep queue.
EVENT_QOS_DEPTH = 100


class EventPublisher:
    """Publishes RigEvents stamped with the node's tick time and logs them."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._pub = node.create_publisher(RigEvent, TOPIC_RIG_EVENTS, EVENT_QOS_DEPTH)
        self._seq = 0
        self.counts: dict[str, int] = {}

    def publish(self, severity: int, code: str, text: str, *, stamp=None,
                value: float = math.nan, limit: float = math.nan) -> None:
        msg = RigEvent(seq=self._seq, severity=severity, source=self._node.get_fully_qualified_name(),
                       code=code, text=text, value=float(value), limit=float(limit))
        msg.header.stamp = stamp if stamp is not None else self._node.get_clock().now().to_msg()
        self._pub.publish(msg)
        self._seq += 1
        self.counts[code] = self.counts.get(code, 0) + 1
        # rclpy ties a severity to a call site: one call per severity.
        log, line = self._node.get_logger(), f"[{code}] {text}"
        if severity >= RigEvent.SEVERITY_TRIP:
            log.error(line)
        elif severity == RigEvent.SEVERITY_WARN:
            log.warning(line)
        else:
            log.info(line)


@dataclass
class Interlock:
    """|value| <= limit, or value >= limit for a lower bound; trips once, then latches."""

    code: str
    quantity: str
    limit: float
    lower_bound: bool = False
    tripped: bool = field(default=False, init=False)

    def violated(self, value: float) -> bool:
        if math.isinf(self.limit) and not self.lower_bound:
            return False
        return value < self.limit if self.lower_bound else abs(value) > self.limit

    def check(self, value: float, events: EventPublisher, stamp) -> bool:
        """True if this call trips the interlock (first violation only).

        `stamp` is a builtin_interfaces/Time or a callable giving one (built only on a trip).
        """
        if self.tripped or not self.violated(value):
            return False
        stamp = stamp() if callable(stamp) else stamp
        self.tripped = True
        relation = "below" if self.lower_bound else "beyond"
        events.publish(RigEvent.SEVERITY_TRIP, self.code,
                       f"interlock: {self.quantity} {value:.6g} {relation} limit {self.limit:.6g}; posts to HOLD",
                       stamp=stamp, value=value, limit=self.limit)
        return True


@dataclass
class InputGuard:
    """Rejects messages with non-finite or out-of-range fields; counts and reports them."""

    topic: str
    finite_fields: tuple[str, ...]
    ranges: dict[str, float] = field(default_factory=dict)  # field -> max |value|
    rejected: int = 0

    def reason(self, msg) -> str | None:
        for name in self.finite_fields:
            value = getattr(msg, name)
            if not math.isfinite(value):
                return f"{self.topic}.{name} = {value}"
        for name, bound in self.ranges.items():
            value = getattr(msg, name)
            if abs(value) > bound:
                return f"{self.topic}.{name} = {value:.6g} beyond +/-{bound:.6g}"
        return None

    def accept(self, msg, events: EventPublisher, stamp) -> bool:
        """True if `msg` (a message or a decoded view) may be used; else report it.

        `stamp` is a Time or a callable giving one (built only for a rejection: the hot
        path of every tick goes through here).
        """
        why = self.reason(msg)
        if why is None:
            return True
        stamp = stamp() if callable(stamp) else stamp
        self.rejected += 1
        events.publish(RigEvent.SEVERITY_WARN, "rejected_input",
                       f"rejected {why} (seq {getattr(msg, 'seq', '?')}); not integrated, "
                       f"{self.rejected} rejected so far", stamp=stamp)
        return False
