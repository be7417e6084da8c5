"""The aero loader whose rclpy teardown hangs at exit as rclpy's once did: in C, the GIL held.

Usage: python hung_teardown_node.py [--ros-args ...]  (stops on SIGINT; its teardown then hangs)

It prints "built" once the node is constructed: the node is in the graph before its constructor
returns, and a SIGINT in between ends the process at once (no node to tear down), so the test
waits for that line, not for the graph.
"""
import ctypes
import sys

from aero_rig_nodes.nodes.aero_load import AeroLoader
from aero_rig_nodes.nodes.lifecycle import run_node


class HungTeardown(AeroLoader):
    def destroy_node(self):
        # PyDLL, unlike CDLL, keeps the GIL through the call: no Python thread can run.
        ctypes.PyDLL(None).sleep(60)


def _built() -> HungTeardown:
    node = HungTeardown()
    print("built", flush=True)
    return node


if __name__ == "__main__":
    sys.exit(run_node(_built))
