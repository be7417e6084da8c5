"""The base of every rig node: settings, events, supervision, and a clean stop.

A subclass lists its parameters in ``PARAMS`` (``common.ParamSpec``); the base
declares them with the supervision parameters (``supervision.SUPERVISION_PARAMS``),
makes the node's event publisher and its ``RunLink``, and gives it ``request_stop``
/ ``shutdown`` for ``lifecycle.run_node``.
"""
from __future__ import annotations

import json
import os
import time
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.node import Node

from aero_rig_nodes.nodes.common import ParamSpec, declare
from aero_rig_nodes.nodes.lifecycle import SUPERVISOR_PID_ENV
from aero_rig_msgs.msg import RigEvent
from aero_rig_nodes.nodes.safety import EventPublisher
from aero_rig_nodes.nodes.supervision import SUPERVISION_PARAMS, RunLink

__all__ = ["RigNode"]

# At shutdown: how long the last messages may take to be acknowledged by every reader (a
# recorder that lags behind the run catches up meanwhile; a stopped one costs this wait).
FLUSH_WAIT_S = 10.0
# Without a supervisor (it died or hung), or for a reader that exited: those readers never
# acknowledge, and the recorder, if it is still there, does in milliseconds; the node must be
# gone within a second of its supervisor's death (both are totals over its publishers).
ORPHAN_FLUSH_WAIT_S = 0.1
FLUSH_SLICE_S = 0.05   # the wait for acknowledgements, in slices: is the supervisor still there?


class RigNode(Node):
    """A rig node: ``settings`` (declared parameters), ``events``, ``run`` (its RunLink)."""

    PARAMS: tuple[ParamSpec, ...] = ()

    def __init__(self, name: str, **node_kwargs: Any) -> None:
        super().__init__(name, **node_kwargs)
        self.settings: dict[str, Any] = declare(self, tuple(self.PARAMS) + SUPERVISION_PARAMS)
        self.events = EventPublisher(self, self.settings["run_id"])
        self.run = RunLink(self, self.events, self.settings, on_stop=self.on_run_stop,
                           on_lost=self._on_supervisor_lost, ready=self.ready_to_run)
        self.exit_code = 0
        self.stop_requested = False
        self.stop_reason: str | None = None
        # Until the node is built (``freeze_parameters``), declarations pass; after it, a
        # parameter the node reads only at start-up is refused, never accepted and ignored.
        self.parameters_frozen = False
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def runtime_parameters(self) -> frozenset[str]:
        """Parameters this node applies while it runs (``ros2 param set``); the rest are start-up only."""
        return frozenset()

    def apply_runtime_parameters(self, params) -> str | None:
        """Take run-time ``params`` (all in ``runtime_parameters``, in range): None when taken, or
        the reason they are refused (then nothing may have changed). Default: nothing to apply."""
        return None

    def freeze_parameters(self) -> None:
        """The node is built: from now on only ``runtime_parameters`` may change."""
        self.parameters_frozen = True

    def _on_set_parameters(self, params) -> SetParametersResult:
        if not self.parameters_frozen:
            return SetParametersResult(successful=True)
        live = self.runtime_parameters()
        for param in params:
            if param.name not in live and param.name != "use_sim_time":
                changeable = ", ".join(sorted(live)) or "none"
                return SetParametersResult(successful=False, reason=(
                    f"{param.name} is read when the node starts: restart {self.get_name()} with the new value "
                    f"(changeable while running: {changeable})"))
        reason = self.apply_runtime_parameters([p for p in params if p.name in live])
        return SetParametersResult(successful=reason is None, reason=reason or "")

    def model_description(self) -> dict[str, Any]:
        """What this node models, for the run's record (``node_model``); default nothing."""
        return {}

    def announce_model(self) -> None:
        """Once, at the node's first tick: ``node_model`` (INFO) with ``model_description`` as
        JSON, so the run's record says what ran (aero model, nonlinear plant, discretisation)."""
        if getattr(self, "_model_announced", False):
            return
        self._model_announced = True
        described = self.model_description()
        if described:
            self.events.publish(RigEvent.SEVERITY_INFO, "node_model", json.dumps(described, sort_keys=True),
                                log=False)

    def ready_to_run(self) -> bool:
        """Able to start (e.g. the readers of its outputs have matched); default yes."""
        gate = getattr(self, "gate", None)
        return gate is None or gate.ready()

    def supervisor_alive(self) -> bool:
        """False once the supervisor that started this process died or stopped beating."""
        pid = os.environ.get(SUPERVISOR_PID_ENV)
        return not self.run.lost and (not pid or os.getppid() == int(pid))

    def publishers_of(self, topic: str) -> str:
        """'/quarter_car_plant' (the nodes publishing ``topic``), for faults that name a culprit."""
        names = sorted({f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                        for i in self.get_publishers_info_by_topic(self.resolve_topic_name(topic))})
        return ", ".join(names) if names else "no publisher (none on the graph)"

    def on_run_stop(self) -> None:
        """The supervisor said STOP; subclasses stop ticking (default: nothing)."""

    def _on_supervisor_lost(self) -> None:
        self.exit_code = 1
        self.request_stop("supervisor lost")

    def request_stop(self, reason: str) -> None:
        """Leave the spin loop soon (safe from a signal handler); ``shutdown`` follows."""
        if not self.stop_requested:
            self.stop_requested, self.stop_reason = True, reason

    def published(self) -> dict[str, int]:
        """Tick messages this node published, per topic (for the recorder's loss count)."""
        return {}

    def shutdown(self, executor=None) -> None:
        """Before the node is destroyed: report what was held back and what it published
        (``published`` events: text = topic, value = messages), then let the last messages
        reach their readers (reliable writers keep them until acknowledged)."""
        if not self.context.ok():
            return
        self.events.flush_all()
        for topic, count in self.published().items():
            self.events.publish(0, "published", self.resolve_topic_name(topic), value=float(count), log=False)
        start = time.monotonic()  # one budget for all publishers, not one each
        for pub in list(self.publishers):
            # A reader in a process that died never acknowledges: waiting for it would hold
            # this node until the DDS lease ends (6 s); the live readers (the recorder) ack in
            # milliseconds. The supervisor's death is asked again every slice: the kernel's
            # SIGTERM for it can come before this process is reparented (getppid still the
            # supervisor's), and a budget fixed then held a post 6 s.
            orphan = self._read_by_exited(pub)
            while True:
                limit_s = ORPHAN_FLUSH_WAIT_S if orphan or not self.supervisor_alive() else FLUSH_WAIT_S
                left_s = min(start + limit_s - time.monotonic(), FLUSH_SLICE_S)
                if left_s <= 0:
                    break
                try:
                    if pub.wait_for_all_acked(Duration(seconds=left_s)):
                        break
                except Exception:  # a reader that vanished must not block the stop
                    break

    def _read_by_exited(self, pub) -> bool:
        """Does a node the supervisor saw exit early (told with STOP) read ``pub``'s topic?"""
        if not self.run.exited:
            return False
        try:
            readers = self.get_subscriptions_info_by_topic(pub.topic_name)
        except Exception:
            return True
        return any(info.node_name in self.run.exited for info in readers)
