"""The physics core must not import rclpy or rosbags (DESIGN.md: imports run one way)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

PHYSICS = Path(__file__).resolve().parents[2] / "src" / "aero_rig_nodes" / "aero_rig_nodes" / "physics"


def test_no_ros_import_in_source() -> None:
    pattern = re.compile(r"^\s*(import|from)\s+(rclpy|rosbags|rosidl|aero_rig_msgs)\b", re.M)
    offenders = [p.name for p in PHYSICS.glob("*.py") if pattern.search(p.read_text())]
    assert offenders == []


def test_importing_physics_loads_no_ros_module() -> None:
    code = ("import sys, aero_rig_nodes.physics as p; p.RigParams.paper(); "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosbags')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    env = dict(os.environ, PYTHONPATH=str(PHYSICS.parents[1]))
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
