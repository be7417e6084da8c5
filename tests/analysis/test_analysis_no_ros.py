"""The analysis must not import rclpy or rosbags (DESIGN.md): bags come in as arrays from bagio."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ANALYSIS = Path(__file__).resolve().parents[2] / "src" / "aero_rig_nodes" / "aero_rig_nodes" / "analysis"


def test_no_ros_or_bag_import_in_source() -> None:
    pattern = re.compile(r"^\s*(import|from)\s+(rclpy|rosbags|rosidl|aero_rig_msgs|mcap"
                         r"|aero_rig_nodes\.(bagio|nodes|cli)|\.\.(bagio|nodes|cli))\b", re.M)
    offenders = [p.name for p in ANALYSIS.glob("*.py") if pattern.search(p.read_text())]
    assert offenders == []


def test_importing_the_analysis_loads_no_ros_or_bag_module() -> None:
    code = ("import sys, aero_rig_nodes.analysis as a; a.write_report; "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosbags', 'mcap') "
            "or m.startswith(('aero_rig_nodes.bagio', 'aero_rig_nodes.nodes'))]; print(bad); sys.exit(1 if bad else 0)")
    env = dict(os.environ, PYTHONPATH=str(ANALYSIS.parents[1]))
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
