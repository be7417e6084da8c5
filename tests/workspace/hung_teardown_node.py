"""The aero loader whose rclpy teardown hangs at exit as rclpy's once did: in C, the GIL held.

Usage: python hung_teardown_node.py [--ros-args ...]  (stops on SIGINT; its teardown then hangs)
"""
import ctypes
import sys

from aero_rig_nodes.nodes.aero_load import AeroLoader
from aero_rig_nodes.nodes.lifecycle import run_node


class HungTeardown(AeroLoader):
    def destroy_node(self):
        # PyDLL, unlike CDLL, keeps the GIL through the call: no Python thread can run.
        ctypes.PyDLL(None).sleep(60)


if __name__ == "__main__":
    sys.exit(run_node(HungTeardown))
