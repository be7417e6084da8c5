"""Each rig executable starts, joins the graph, and exits 0 on SIGINT and on SIGTERM."""
from __future__ import annotations

import signal
import sys

import pytest

from support.procs import wait_for_node

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]

NODES = ["road_post", "quarter_car_plant", "aero_load", "bag_logger"]


@pytest.mark.parametrize("executable", NODES)
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_node_starts_and_stops_cleanly(procs, ros_context, executable, sig, tmp_path):
    extra = ["--ros-args", "-p", f"output_dir:={tmp_path / 'bag'}"] if executable == "bag_logger" else []
    proc = procs.start(["ros2", "run", "aero_rig_nodes", executable, *extra])
    assert wait_for_node(ros_context, executable), proc.stderr.read() if proc.poll() is not None else ""
    code = procs.stop(proc, sig)
    err = proc.stderr.read()
    assert code == 0, err
    assert "Traceback" not in err


@pytest.mark.parametrize("executable,override", [
    ("road_post", "rate_hz:=-5.0"),
    ("quarter_car_plant", "quarter_car.sprung_mass_kg:=0.0"),
    ("aero_load", "wing.chord_m:=-0.2"),
    ("aero_load", "wing.air_speed_mps:=nan"),
])
def test_invalid_parameter_exits_nonzero_naming_it(procs, executable, override):
    proc = procs.start(["ros2", "run", "aero_rig_nodes", executable, "--ros-args", "-p", override])
    proc.wait(timeout=30)
    err = proc.stderr.read()
    assert proc.returncode == 2, err
    assert override.split(":=")[0] in err
    assert "Traceback" not in err


def test_a_teardown_hung_with_the_gil_held_ends_by_the_exit_watchdog(procs, ros_context):
    """rclpy's destroy_node hanging in C (GIL held) at exit: the process leaves by SIGALRM within
    the watchdog's time, every thread's stack on stderr, instead of waiting to be SIGKILLed."""
    import time
    from pathlib import Path

    from aero_rig_nodes.nodes.lifecycle import EXIT_WATCHDOG_S
    from aero_rig_nodes.run.verdict import EXIT_WATCHDOG_SIGNAL

    script = Path(__file__).with_name("hung_teardown_node.py")
    proc = procs.start([sys.executable, str(script)])
    assert wait_for_node(ros_context, "aero_load"), proc.stderr.read() if proc.poll() is not None else ""
    assert proc.stdout.readline().strip() == "built", proc.stderr.read() if proc.poll() is not None else ""
    start = time.monotonic()
    proc.send_signal(signal.SIGINT)
    code = proc.wait(timeout=4 * EXIT_WATCHDOG_S)
    took = time.monotonic() - start
    err = proc.stderr.read()
    assert code == -EXIT_WATCHDOG_SIGNAL, err
    assert "in destroy_node" in err  # faulthandler's stack names where it hung
    assert took >= EXIT_WATCHDOG_S - 0.5, took  # armed after the stop, not before
