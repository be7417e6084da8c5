"""road_post: the wheel-post actuator node (displacement-controlled post under one tyre).

Skeleton (issue 2): declares its parameters and publishers and shuts down cleanly.
The profiles, actuator limits and lockstep timing arrive with issue 4.
"""
from __future__ import annotations

import sys

from aero_rig_msgs.msg import PostState, RigEvent
from rclpy.node import Node

from aero_rig_nodes.nodes.common import (
    TOPIC_POST_STATE, TOPIC_RIG_EVENTS, ParamSpec, declare, run_node,
)

PARAMS = (
    ParamSpec("rate_hz", 1000.0, "post sample rate", "Hz", 1.0, 20000.0),
    ParamSpec("profile", "step", "step | sine | sweep_log | sweep_lin | random | replay"),
    ParamSpec("amplitude_m", 0.01, "step height or sine amplitude", "m", -0.2, 0.2),
    ParamSpec("stroke_limit_m", 0.05, "post stroke limit (+/-)", "m", 0.0, 0.5),
)


class RoadPost(Node):
    def __init__(self, **overrides) -> None:
        super().__init__("road_post", **overrides)
        self.settings = declare(self, PARAMS)
        self.pub_state = self.create_publisher(PostState, TOPIC_POST_STATE, 10)
        self.pub_event = self.create_publisher(RigEvent, TOPIC_RIG_EVENTS, 10)


def main(args=None) -> int:
    return run_node(RoadPost, args)


if __name__ == "__main__":
    sys.exit(main())
