"""The rig as nodes in one process: for tests, the demo and benchmarks.

``RigGraph`` builds the rig's nodes (``rig_layout``: the quarter car's road_post,
quarter_car_plant and aero_load, or the 7-post rig's four posts, car_plant and three
loaders; a bag_logger with ``bag``) in one rclpy context with parameter overrides, spins
them on one executor (EventsExecutor: the fastest here, see shared/ros2_on_pip.md) and
collects what the plant publishes. The nodes are the same classes `ros2 run` starts;
only the process boundary differs.
"""
from __future__ import annotations

import time
from typing import Any, Mapping

import rclpy
from aero_rig_msgs.msg import ChassisState, CornerState, RigEvent
from rclpy.context import Context
from rclpy.task import Future
from rclpy.parameter import Parameter

from aero_rig_nodes.nodes.aero_load import AeroLoader
from aero_rig_nodes.nodes.bag_logger import BagLogger
from aero_rig_nodes.nodes import lifecycle
from aero_rig_nodes.nodes.car_plant import CarPlant
from aero_rig_nodes.nodes.common import TOPIC_CHASSIS_STATE, TOPIC_CORNER_STATE, TOPIC_RIG_EVENTS
from aero_rig_nodes.nodes.rig_layout import rig_layout
from aero_rig_nodes.nodes.road_post import RoadPost
from aero_rig_nodes.nodes.supervisor import RunSupervisor


def overrides(values: Mapping[str, Any]) -> list[Parameter]:
    return [Parameter(name, value=value) for name, value in values.items()]


def make_executor(context: Context, kind: str = "events"):
    if kind == "events":
        return lifecycle.make_executor(context)
    from rclpy.executors import SingleThreadedExecutor

    return SingleThreadedExecutor(context=context)


RECORDER = "rig_graph_recorder"
NODE_CLASSES = {"post": RoadPost, "plant": CarPlant, "loader": AeroLoader, "logger": BagLogger}


class RigGraph:
    """The rig's nodes in one context, plus a recorder of corners, chassis and events.

    ``post``/``plant``/``loader`` are parameter overrides for every node of that role
    (``shared`` for all); ``self.posts``/``self.loaders`` list them (``self.post`` and
    ``self.loader`` are the first, the quarter car's only ones).
    """

    def __init__(self, context: Context, *, rig: str = "quarter_car", aero: bool = True,
                 post: Mapping[str, Any] | None = None, plant: Mapping[str, Any] | None = None,
                 loader: Mapping[str, Any] | None = None, shared: Mapping[str, Any] | None = None,
                 executor: str = "events", record: bool = True, with_post: bool = True, supervise: bool = False,
                 bag: str | None = None) -> None:
        shared = dict(shared or {})
        extra = {"post": post or {}, "plant": plant or {}, "loader": loader or {},
                 "logger": {"output_dir": str(bag)} if bag else {}}
        layout = rig_layout(rig, aero=aero, logger=bool(bag), readers=(RECORDER,) if record else ())
        made: dict[str, list] = {"post": [], "plant": [], "loader": [], "logger": []}
        for spec in layout:
            if spec.role == "post" and not with_post:
                continue
            values = {**spec.params, **(shared if spec.role != "logger" else {}), **extra[spec.role]}
            made[spec.role].append(NODE_CLASSES[spec.role](spec.name, parameter_overrides=overrides(values),
                                                           context=context))
        self.logger = made["logger"][0] if made["logger"] else None
        self.posts, self.loaders = made["post"], made["loader"]
        self.plant = made["plant"][0]
        self.post = self.posts[0] if self.posts else None
        self.loader = self.loaders[0] if self.loaders else None
        self.nodes = [n for role in ("logger", "post", "plant", "loader") for n in made[role]]
        for node in self.nodes:  # every override means something, as under `ros2 run`
            lifecycle.check_node_parameters(node, [])
        # The in-process nodes are unsupervised (run 0, no start gate); the supervisor
        # only watches and judges, for tests of verdicts.
        self.supervisor = (RunSupervisor(run_id=0, rate_hz=self.plant.settings["rate_hz"], n_posts=len(self.posts),
                                         rig=rig, context=context) if supervise or bag else None)
        if self.supervisor is not None:
            self.nodes.append(self.supervisor)
            if self.posts:
                self.supervisor.segments = [sp.to_dict() for sp in self.posts[0].specs]
        self.executor = make_executor(context, executor)
        for node in self.nodes:
            self.executor.add_node(node)
        self._dropped: list = []
        self.corners: list[CornerState] = []
        self.chassis: list[ChassisState] = []
        self.events: list[RigEvent] = []
        if record:
            self.recorder = rclpy.create_node(RECORDER, context=context)
            self.recorder.create_subscription(CornerState, TOPIC_CORNER_STATE, self.corners.append, 4000)
            self.recorder.create_subscription(ChassisState, TOPIC_CHASSIS_STATE, self.chassis.append, 1000)
            self.recorder.create_subscription(RigEvent, TOPIC_RIG_EVENTS, self.events.append, 1000)
            self.executor.add_node(self.recorder)
            self.nodes.append(self.recorder)

    def spin_until(self, condition, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while not condition():
            if time.monotonic() > end:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def run_ticks(self, n_corners: int, timeout_s: float = 60.0) -> bool:
        """Spin until the plant has published CornerState 0..n_corners-1.

        The plant completes a Future at the target tick, so the executor spins in C++
        between ticks instead of returning to a Python loop per event.
        """
        if self.plant.k >= n_corners:
            return True
        future = Future()
        self.plant.tick_target = (n_corners, future)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        self.plant.tick_target = None
        return self.plant.k >= n_corners

    def summary(self, **kw):
        """The supervisor's run summary and verdict (``supervise=True``)."""
        if self.supervisor is None:
            raise RuntimeError("RigGraph(supervise=True) gives a run summary")
        return self.supervisor.summary(**kw)

    def end_run(self, timeout_s: float = 10.0):
        """End the run as bringup does: the supervisor's summary to the recorder, which completes
        it with what it lost and closes the bag; returns the summary stored with the bag."""
        summary = self.summary()
        if self.logger is None:
            return summary
        self.supervisor.publish_summary(summary)
        self.spin_until(lambda: self.logger.run_summary is not None, timeout_s)
        self.logger.stop_recording("run ended")
        return self.logger.final_summary

    def drop(self, node) -> None:
        """Take a node out of the running graph (it stops, as if it died); destroyed at ``close``."""
        self.executor.remove_node(node)
        self.nodes.remove(node)
        self._dropped.append(node)

    def close(self) -> None:
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        for node in self._dropped:
            node.destroy_node()
