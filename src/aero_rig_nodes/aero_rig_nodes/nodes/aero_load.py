"""aero_load: the aero loader, running the discretised Theodorsen H(s) on chassis heave.

Skeleton (issue 2): declares its parameters, publisher and subscription and shuts
down cleanly. The discrete filter from the physics core arrives with issue 4.
"""
from __future__ import annotations

import sys

from aero_rig_msgs.msg import AeroLoad, CornerState, RigEvent
from rclpy.node import Node

from aero_rig_nodes.nodes.common import (
    TOPIC_AERO_LOAD, TOPIC_CORNER_STATE, TOPIC_RIG_EVENTS, ParamSpec, declare, run_node,
)

PARAMS = (
    ParamSpec("rate_hz", 1000.0, "loader tick rate", "Hz", 1.0, 20000.0),
    ParamSpec("air_speed_mps", 50.0, "free-stream air speed", "m/s", 0.0, 150.0),
    ParamSpec("chord_m", 0.241, "wing chord", "m", 1e-3, 5.0),
    ParamSpec("span_m", 1.0, "wing span", "m", 1e-3, 5.0),
    ParamSpec("air_density_kgpm3", 1.204, "air density (20 C, sea level)", "kg/m^3", 0.1, 2.0),
    ParamSpec("lift_coefficient", 0.66, "steady downforce coefficient CL", "", -5.0, 5.0),
    ParamSpec("discretisation", "tustin", "tustin | zoh"),
)


class AeroLoader(Node):
    def __init__(self, **overrides) -> None:
        super().__init__("aero_load", **overrides)
        self.settings = declare(self, PARAMS)
        self.pub_load = self.create_publisher(AeroLoad, TOPIC_AERO_LOAD, 10)
        self.pub_event = self.create_publisher(RigEvent, TOPIC_RIG_EVENTS, 10)
        self.create_subscription(CornerState, TOPIC_CORNER_STATE, lambda _m: None, 10)


def main(args=None) -> int:
    return run_node(AeroLoader, args)


if __name__ == "__main__":
    sys.exit(main())
