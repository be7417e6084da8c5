"""The README's main job: the quarter-car rig demo.

For now (issue 2) it brings the four rig nodes up in one process, checks they are all
on the graph, and prints what it ran; issues 4-5 turn it into the full bring-up,
recording and report.
"""
from __future__ import annotations

import sys

import rclpy
from rclpy.executors import SingleThreadedExecutor

from aero_rig_nodes.nodes.aero_load import AeroLoader
from aero_rig_nodes.nodes.bag_logger import BagLogger
from aero_rig_nodes.nodes.quarter_car_plant import QuarterCarPlant
from aero_rig_nodes.nodes.road_post import RoadPost


def main(argv=None) -> int:
    rclpy.init(args=argv)
    try:
        nodes = [cls() for cls in (RoadPost, QuarterCarPlant, AeroLoader, BagLogger)]
        executor = SingleThreadedExecutor()
        for node in nodes:
            executor.add_node(node)
        for _ in range(20):
            executor.spin_once(timeout_sec=0.05)
        seen = {name for name, _ns in nodes[0].get_node_names_and_namespaces()}
        for node in nodes:
            state = "on the graph" if node.get_name() in seen else "NOT SEEN"
            print(f"{node.get_fully_qualified_name():22s} {state}; parameters: "
                  + ", ".join(f"{k}={v}" for k, v in node.settings.items()))
        ok = all(node.get_name() in seen for node in nodes)
        for node in nodes:
            node.destroy_node()
        return 0 if ok else 1
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
