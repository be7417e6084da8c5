"""quarter_car_plant: integrates the quarter car from post displacement and aero force.

Skeleton (issue 2): declares its parameters, publishers and subscriptions and shuts
down cleanly. The integration (exact discretisation from the physics core) arrives
with issue 4.
"""
from __future__ import annotations

import sys

from aero_rig_msgs.msg import AeroLoad, CornerState, PostState, RigEvent
from rclpy.node import Node

from aero_rig_nodes.nodes.common import (
    TOPIC_AERO_LOAD, TOPIC_CORNER_STATE, TOPIC_POST_STATE, TOPIC_RIG_EVENTS,
    ParamSpec, declare, run_node,
)

PARAMS = (
    ParamSpec("rate_hz", 1000.0, "plant tick rate", "Hz", 1.0, 20000.0),
    ParamSpec("sprung_mass_kg", 40.0, "sprung (chassis) mass of the corner", "kg", 1e-3, 1e5),
    ParamSpec("unsprung_mass_kg", 8.0, "unsprung (wheel) mass", "kg", 1e-3, 1e4),
    ParamSpec("suspension_stiffness_npm", 2000.0, "suspension spring rate at the wheel", "N/m", 1e-3, 1e8),
    ParamSpec("suspension_damping_nspm", 1200.0, "damper rate at the wheel", "N*s/m", 0.0, 1e6),
    ParamSpec("tire_stiffness_npm", 15000.0, "tyre vertical stiffness", "N/m", 1e-3, 1e9),
)


class QuarterCarPlant(Node):
    def __init__(self, **overrides) -> None:
        super().__init__("quarter_car_plant", **overrides)
        self.settings = declare(self, PARAMS)
        self.pub_state = self.create_publisher(CornerState, TOPIC_CORNER_STATE, 10)
        self.pub_event = self.create_publisher(RigEvent, TOPIC_RIG_EVENTS, 10)
        self.create_subscription(PostState, TOPIC_POST_STATE, lambda _m: None, 10)
        self.create_subscription(AeroLoad, TOPIC_AERO_LOAD, lambda _m: None, 10)


def main(args=None) -> int:
    return run_node(QuarterCarPlant, args)


if __name__ == "__main__":
    sys.exit(main())
