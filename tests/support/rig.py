"""Shared settings for rig-graph tests, and bring-up in a ROS domain of its own."""
from __future__ import annotations

import os
import subprocess

from aero_rig_nodes.nodes.road_post import IDEAL_POST  # noqa: F401  (the ideal-post preset)

from support.domains import process_domain


def private_domain_env(**extra: str) -> dict[str, str]:
    """The environment for a rig started as processes: a new domain (``support.domains``), so a
    run never meets the nodes of an earlier test (a killed process's nodes stay on the DDS graph
    until their lease ends), of the in-process tests or of the other worker."""
    return dict(os.environ, ROS_DOMAIN_ID=str(process_domain()), **extra)


def run_bringup(*args: str, timeout_s: float = 260.0, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """`ros2 run aero_rig_nodes bringup ARGS` to its end, in a private domain; its output captured."""
    argv = ["ros2", "run", "aero_rig_nodes", "bringup", *args]
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout_s, env=env or private_domain_env())
