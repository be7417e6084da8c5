"""Every executable explains itself with --help and exits 0, starting nothing.

Every executable the workspace installs (the ament index's ``lib/aero_rig_nodes``) is a
console entry point of the installed package; each is loaded and run with ``--help`` here,
in this process (a process start per executable cost ~1.5 s each and tested nothing more),
and two of them, a node and a command, once more through ``ros2 run`` in a fresh process.
The rig nodes' help is held against the nodes themselves: a node built here declares its
parameters, and every one of them (name and default) is in the help text, nothing more. The
plant and the loaders declare the quarter car's physics or the full car's, as ``rig`` says;
their help lists both, so they are built once for each rig.
"""
from __future__ import annotations

import contextlib
import io
import os
import re
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]
ROS_OWN = {"use_sim_time", "start_type_description_service"}
PACKAGE = "aero_rig_nodes"


def installed_executables() -> set[str]:
    """The executables ``ros2 run aero_rig_nodes`` finds (the ament prefix's lib folder)."""
    prefix = next(p for p in os.environ["AMENT_PREFIX_PATH"].split(os.pathsep)
                  if (Path(p) / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).is_file())
    lib = Path(prefix) / "lib" / PACKAGE
    return {f.name for f in lib.iterdir() if f.is_file() and os.access(f, os.X_OK)}


ENTRY_POINTS = {ep.name: ep for ep in entry_points(group="console_scripts") if ep.value.startswith(f"{PACKAGE}.")}


def help_of(executable: str) -> tuple[int, str]:
    """(exit code, stdout) of the executable's entry point run with ``--help`` in this process."""
    main = ENTRY_POINTS[executable].load()
    out, argv = io.StringIO(), sys.argv
    sys.argv = [executable, "--help"]
    try:
        with contextlib.redirect_stdout(out):
            try:
                code = main()
            except SystemExit as done:
                code = done.code
    finally:
        sys.argv = argv
    return int(code or 0), out.getvalue()


def test_every_installed_executable_is_an_entry_point_that_explains_itself():
    installed = installed_executables()
    assert installed == set(ENTRY_POINTS), (installed ^ set(ENTRY_POINTS))
    assert {"road_post", "car_plant", "aero_load", "bag_logger", "bringup", "study"} <= installed
    for executable in sorted(installed):
        code, text = help_of(executable)
        assert code == 0, executable
        assert text.startswith("usage:") and executable in text.splitlines()[0], (executable, text[:200])


@pytest.mark.parametrize("executable", ["car_plant", "bringup"])
def test_help_through_ros2_run_in_a_fresh_process(executable):
    done = subprocess.run(["ros2", "run", PACKAGE, executable, "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout == help_of(executable)[1]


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
    text = help_of(executable)[1]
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
