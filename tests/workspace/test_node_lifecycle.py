"""Each rig executable starts, joins the graph, and exits 0 on SIGINT and on SIGTERM."""
from __future__ import annotations

import signal
import time

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]

NODES = ["road_post", "quarter_car_plant", "aero_load", "bag_logger"]


def _wait_for_node(context, name: str, timeout_s: float = 30.0) -> bool:
    import rclpy

    node = rclpy.create_node(f"watch_{name}", context=context)
    try:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if name in {n for n, _ in node.get_node_names_and_namespaces()}:
                return True
            time.sleep(0.1)
        return False
    finally:
        node.destroy_node()


@pytest.mark.parametrize("executable", NODES)
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_node_starts_and_stops_cleanly(procs, ros_context, executable, sig):
    proc = procs.start(["ros2", "run", "aero_rig_nodes", executable])
    assert _wait_for_node(ros_context, executable), proc.stderr.read() if proc.poll() is not None else ""
    code = procs.stop(proc, sig)
    err = proc.stderr.read()
    assert code == 0, err
    assert "Traceback" not in err


@pytest.mark.parametrize("executable,override", [
    ("road_post", "rate_hz:=-5.0"),
    ("quarter_car_plant", "quarter_car.sprung_mass_kg:=0.0"),
    ("aero_load", "wing.chord_m:=-0.2"),
    ("aero_load", "air_speed_mps:=nan"),
])
def test_invalid_parameter_exits_nonzero_naming_it(procs, executable, override):
    proc = procs.start(["ros2", "run", "aero_rig_nodes", executable, "--ros-args", "-p", override])
    proc.wait(timeout=30)
    err = proc.stderr.read()
    assert proc.returncode == 2, err
    assert override.split(":=")[0] in err
    assert "Traceback" not in err
