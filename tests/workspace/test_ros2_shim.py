"""The thin ros2 command resolves executables through the ament index like ros2cli."""
from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

EXECUTABLES = {"road_post", "quarter_car_plant", "aero_load", "bag_logger"}


def _ros2(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=60)


SHIM = Path(__file__).resolve().parents[2] / "ros2_ws" / "tools" / "bin" / "ros2"


def test_ros2_on_path_is_the_workspace_shim_unless_a_real_cli_comes_first():
    found = shutil.which("ros2")
    assert found, "source ros2_ws/install/setup.bash puts ros2 on PATH"
    if importlib.util.find_spec("ros2cli") is None:  # no real ros2cli here: the shim answers
        assert Path(found).resolve() == SHIM.resolve()
    # The shim is the LAST entry that has a ros2: a real ros2cli earlier on PATH wins.
    dirs = [d for d in os.environ["PATH"].split(os.pathsep) if (Path(d) / "ros2").is_file()]
    assert Path(dirs[-1]).resolve() == SHIM.parent.resolve()


def test_pkg_executables_lists_the_rig_nodes():
    result = _ros2("pkg", "executables", "aero_rig_nodes")
    assert result.returncode == 0, result.stderr
    listed = {line.split()[1] for line in result.stdout.splitlines()}
    assert EXECUTABLES <= listed
    assert all(line.startswith("aero_rig_nodes ") for line in result.stdout.splitlines())


def test_pkg_list_has_both_packages_and_the_venv_underlay():
    names = set(_ros2("pkg", "list").stdout.split())
    assert {"aero_rig_msgs", "aero_rig_nodes", "rclpy", "std_msgs"} <= names


def test_run_unknown_package_or_executable_fails_clearly():
    bad_pkg = _ros2("run", "no_such_pkg", "x")
    assert bad_pkg.returncode == 1 and "Package 'no_such_pkg' not found" in bad_pkg.stderr
    bad_exe = _ros2("run", "aero_rig_nodes", "no_such_exe")
    assert bad_exe.returncode == 1 and "No executable found" in bad_exe.stderr
