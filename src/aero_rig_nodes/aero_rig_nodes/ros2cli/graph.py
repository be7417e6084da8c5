"""What the ros2 stand-in's graph verbs share: a short-lived node that waits for discovery like
ros2cli's ``--spin-time``, and a message class from its type name."""
from __future__ import annotations

import importlib
import os

__all__ = ["_Graph", "_import_type"]


class _Graph:
    """A short-lived node for graph queries; waits for discovery like ros2cli's --spin-time."""

    def __init__(self, spin_time_s: float) -> None:
        import rclpy

        self.rclpy = rclpy
        rclpy.init(args=None)
        self.node = rclpy.create_node(f"_ros2_shim_{os.getpid()}", start_parameter_services=False)
        self._spin(spin_time_s)

    def _spin(self, seconds: float) -> None:
        import time

        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.rclpy.spin_once(self.node, timeout_sec=0.05)

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def _import_type(type_name: str):
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)
