"""Shared settings for rig-graph tests."""
from aero_rig_nodes.nodes.road_post import IDEAL_POST  # noqa: F401  (the ideal-post preset)
