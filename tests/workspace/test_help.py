"""Every executable explains itself with --help and exits 0, starting nothing.

The rig nodes' help is held against the nodes themselves: a node built here declares its
parameters, and every one of them (name and default) is in the help text, nothing more. The
plant and the loaders declare the quarter car's physics or the full car's, as ``rig`` says;
their help lists both, so they are built once for each rig.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.timeout(300)
SETUP = Path(__file__).resolve().parents[2] / "src" / "aero_rig_nodes" / "setup.py"
EXECUTABLES = sorted(re.findall(r'^\s+"(\w+)": "aero_rig_nodes\.', SETUP.read_text(), re.M))
ROS_OWN = {"use_sim_time", "start_type_description_service"}


def _help(executable: str) -> subprocess.CompletedProcess:
    return subprocess.run(["ros2", "run", "aero_rig_nodes", executable, "--help"], capture_output=True, text=True,
                          timeout=60)


def test_every_executable_is_listed():
    assert {"road_post", "car_plant", "aero_load", "bag_logger", "bringup", "study"} <= set(EXECUTABLES)


@pytest.mark.parametrize("executable", EXECUTABLES)
def test_help_exits_zero_with_usage(executable):
    done = _help(executable)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage:") and executable in done.stdout.splitlines()[0]


NODES = {"road_post": ("aero_rig_nodes.nodes.road_post", "RoadPost", ({},)),
         "car_plant": ("aero_rig_nodes.nodes.car_plant", "CarPlant", ({"rig": "seven_post"}, {"rig": "quarter_car"})),
         "aero_load": ("aero_rig_nodes.nodes.aero_load", "AeroLoader", ({"rig": "seven_post"}, {"rig": "quarter_car"})),
         "bag_logger": ("aero_rig_nodes.nodes.bag_logger", "BagLogger", ({},)),
         "live_bridge": ("aero_rig_nodes.nodes.live_bridge", "LiveBridge", ({"port": 0},))}


@pytest.mark.ros
@pytest.mark.parametrize("executable", sorted(NODES))
def test_a_nodes_help_lists_every_parameter_it_declares(executable, ros_context, tmp_path):
    import importlib

    from rclpy.parameter import Parameter

    module, cls, variants = NODES[executable]
    declared, set_here = {}, set()
    for extra in variants:
        if executable == "bag_logger":
            extra = {"output_dir": str(tmp_path / "bag")}
        set_here |= set(extra)
        node = getattr(importlib.import_module(module), cls)(
            executable, context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in extra.items()])
        try:
            declared.update({name: p.value for name, p in node._parameters.items() if name not in ROS_OWN})
        finally:
            node.destroy_node()
    text = _help(executable).stdout
    listed = dict(re.findall(r"^  (\S+)\s+default (.+?)(?:  |$)", text, re.M))
    assert set(listed) == set(declared), (set(declared) - set(listed), set(listed) - set(declared))
    for name, value in declared.items():
        if name in set_here:
            continue
        shown = listed[name]          # the default, then its unit (which may hold spaces: "N s/m")
        if isinstance(value, bool):
            assert shown.split()[0] == str(value).lower(), name
        elif isinstance(value, float):
            assert float(shown.split()[0]) == pytest.approx(value, rel=1e-5), name
        elif isinstance(value, str):
            assert shown.startswith(repr(value)), name
