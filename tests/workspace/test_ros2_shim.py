"""The thin ros2 command resolves executables through the ament index like ros2cli."""
from __future__ import annotations

import shutil
import subprocess

EXECUTABLES = {"road_post", "quarter_car_plant", "aero_load", "bag_logger"}


def _ros2(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=60)


def test_ros2_on_path_is_the_workspace_shim_or_a_real_cli():
    assert shutil.which("ros2"), "source ros2_ws/install/setup.bash puts ros2 on PATH"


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
