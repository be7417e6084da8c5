"""bag_logger: records rig topics to a rosbag2 bag in MCAP storage.

Skeleton (issue 2): declares its parameters and shuts down cleanly. Recording
arrives with issue 4.
"""
from __future__ import annotations

import sys

from rclpy.node import Node

from aero_rig_nodes.nodes.common import ParamSpec, declare, run_node

PARAMS = (
    ParamSpec("output_dir", "bags/rig", "bag folder to create (must not exist)"),
    ParamSpec("topics", ["post_state", "corner_state", "aero_load", "rig_events", "/clock"],
              "topics to record"),
)


class BagLogger(Node):
    def __init__(self, **overrides) -> None:
        super().__init__("bag_logger", **overrides)
        self.settings = declare(self, PARAMS)


def main(args=None) -> int:
    return run_node(BagLogger, args)


if __name__ == "__main__":
    sys.exit(main())
