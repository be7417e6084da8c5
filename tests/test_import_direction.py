"""Imports run one way (docs/architecture.md): physics and analysis import neither ROS nor bag I/O.

Checked twice: in the source of every module of the package, subpackages included
(physics/effects, analysis/discrepancy), and by importing the package in a fresh
interpreter and looking at what got loaded.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from support.imports import cycles, import_graph

PKG = Path(__file__).resolve().parents[1] / "src" / "aero_rig_nodes" / "aero_rig_nodes"
ROS = ("rclpy", "rosbags", "rosidl", "aero_rig_msgs")
# package -> (top-level modules it must not import, own subpackages it must not import, a name to touch)
RULES = {
    "physics": (ROS, ("bagio", "records", "nodes", "apps", "cli", "ros2cli", "analysis"), "RigParams.paper()"),
    "analysis": (ROS + ("mcap",), ("bagio", "records", "nodes", "apps", "cli", "ros2cli"), "write_report"),
    "run": (ROS + ("mcap",), ("bagio", "records", "nodes", "apps", "cli", "ros2cli", "analysis", "physics"),
            "RunSummary(run_id=1)"),
}


@pytest.mark.parametrize("package", sorted(RULES))
def test_no_forbidden_import_in_any_module(package: str) -> None:
    mods, subs, _ = RULES[package]
    pattern = re.compile(rf"^\s*(import|from)\s+({'|'.join(mods)}|aero_rig_nodes\.({'|'.join(subs)})"
                         rf"|\.\.+({'|'.join(subs)}))\b", re.M)
    files = sorted((PKG / package).rglob("*.py"))
    if package in ("physics", "analysis"):
        assert any(f.parent != PKG / package for f in files)  # the subpackages are looked at too
    offenders = [str(f.relative_to(PKG)) for f in files if pattern.search(f.read_text())]
    assert offenders == []


@pytest.mark.parametrize("package", sorted(RULES))
def test_importing_the_package_loads_no_forbidden_module(package: str) -> None:
    mods, subs, touch = RULES[package]
    code = (f"import sys, aero_rig_nodes.{package} as p; p.{touch}; "
            f"bad = [m for m in sys.modules if m.split('.')[0] in {mods!r} "
            f"or m.startswith({tuple('aero_rig_nodes.' + s for s in subs)!r})]; "
            "print(bad); sys.exit(1 if bad else 0)")
    env = dict(os.environ, PYTHONPATH=str(PKG.parent))
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr


# What a rig node's process must not load while it starts (imports and builds its model):
# python-control pulls in matplotlib and scipy.signal (~2 s of CPU in each of a 7-post rig's ten
# processes); the posts need no aero map (scipy.interpolate), no node reads bags (the recorder writes).
# (The full car's aero map is a scipy.interpolate spline, which loads scipy.optimize with it.)
NODE_HEAVY = ("control", "matplotlib", "scipy.signal", "scipy.stats", "rosbags.highlevel", "pandas")
NO_MAP = ("scipy.interpolate", "scipy.optimize")
NODES = {"road_post": ("RoadPost", NODE_HEAVY + NO_MAP), "car_plant": ("CarPlant", NODE_HEAVY),
         "aero_load": ("AeroLoader", NODE_HEAVY), "bag_logger": ("BagLogger", NODE_HEAVY + NO_MAP)}


@pytest.mark.ros
@pytest.mark.parametrize("rig", ["quarter_car", "seven_post"])
@pytest.mark.parametrize("node", sorted(NODES))
def test_a_rig_node_starts_without_the_analysis_libraries(node: str, rig: str, tmp_path) -> None:
    cls, heavy = NODES[node]
    params = {"rig": rig} if node != "bag_logger" else {"output_dir": str(tmp_path / "bag")}
    code = (f"import sys, rclpy; from rclpy.parameter import Parameter; from aero_rig_nodes.nodes import {node} as n; "
            "from aero_rig_nodes.nodes.registry import rig_parameter_names; rig_parameter_names(); rclpy.init(); "
            f"node = n.{cls}(parameter_overrides=[Parameter(k, value=v) for k, v in {params!r}.items()]); "
            f"bad = sorted(m for m in sys.modules if any(m == h or m.startswith(h + '.') for h in {heavy!r})); "
            "node.destroy_node(); rclpy.shutdown(); print(bad); sys.exit(1 if bad else 0)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr


def test_no_module_imports_itself_round_a_circle() -> None:
    """No circle of imports anywhere in the package (function-level imports included): each
    room can be read, tested and moved without the rooms that use it."""
    graph = import_graph(PKG)
    assert len(graph) > 100 and sum(map(len, graph.values())) > 300  # the graph was read, not empty
    assert cycles(graph) == []


def test_the_circle_finder_finds_a_circle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]


# The package's rooms, top floor first: a module imports only from rooms below its own
# (or from its own room). Two rooms on one floor do not import each other.
FLOORS = {"cli": 6, "ros2cli": 6, "apps": 5, "nodes": 4, "records": 3, "analysis": 2, "bagio": 2, "physics": 1,
          "run": 1}


def test_imports_run_down_the_floors_only() -> None:
    graph = import_graph(PKG)
    rooms = {m.split(".")[1] for m in graph if m.count(".")}
    assert rooms - {"__init__"} <= set(FLOORS) | {"__init__"}, f"a room without a floor: {rooms - set(FLOORS)}"
    up = [(a, b) for a, targets in graph.items() for b in targets
          if a.count(".") and b.count(".") and a.split(".")[1] != b.split(".")[1]
          and FLOORS[b.split(".")[1]] >= FLOORS[a.split(".")[1]]]
    assert up == []
