"""The rig's nodes, by rig: names, ids and who waits for whom (one place for bring-up and tests).

quarter_car: road_post (corner 0), quarter_car_plant, aero_load (loader 0).
seven_post:  road_post_fl/_fr/_rl/_rr (corners 0-3), car_plant, aero_load_fl/_fr/_rear
             (loaders 0-2: the front wing's halves and the rear wing).
Plus bag_logger when recording. Start gates (``wait_for_nodes``): a post waits for the
plant (and the recorder) to read post_state; the plant waits for the loaders, the
recorder and any other named reader of its ticks (on chassis_state, and the recorders on
corner_state too); a loader waits for the plant and
the recorder to read aero_load. A lockstep message sent before its reader matched is
lost for good (volatile), so nobody speaks before its listeners listen.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["NodeSpec", "rig_layout", "role_names", "CORNER_SUFFIX", "LOADER_SUFFIX"]

CORNER_SUFFIX = ("fl", "fr", "rl", "rr")
LOADER_SUFFIX = ("fl", "fr", "rear")


@dataclass(frozen=True)
class NodeSpec:
    role: str                   # post | plant | loader | logger
    executable: str             # `ros2 run aero_rig_nodes <executable>`
    name: str                   # node name (a remap of the executable's when they differ)
    params: dict[str, Any] = field(default_factory=dict)


def role_names(rig: str) -> dict[str, list[str]]:
    """The rig's node names by role: ``{"post": [by corner id], "loader": [by loader id], "plant": [...]}``."""
    seven = rig == "seven_post"
    return {"post": [f"road_post_{c}" for c in CORNER_SUFFIX] if seven else ["road_post"],
            "loader": [f"aero_load_{s}" for s in LOADER_SUFFIX] if seven else ["aero_load"],
            "plant": ["car_plant" if seven else "quarter_car_plant"]}


def rig_layout(rig: str, *, aero: bool = True, logger: bool = False,
               readers: tuple[str, ...] = ()) -> list[NodeSpec]:
    """The nodes in start order (logger, loaders, plant, posts)."""
    names = role_names(rig)
    plant, posts = names["plant"][0], names["post"]
    loaders = names["loader"] if aero else []
    rec = ["bag_logger"] if logger else []
    nodes = [NodeSpec("logger", "bag_logger", "bag_logger")] if logger else []
    nodes += [NodeSpec("loader", "aero_load", name, {"rig": rig, "loader": j, "wait_for_nodes": [plant] + rec})
              for j, name in enumerate(loaders)]
    nodes.append(NodeSpec("plant", plant, plant, {
        "rig": rig, "aero_enabled": aero, "wait_for_nodes": loaders + rec + list(readers) or [""],
        "wait_for_corner_readers": rec + list(readers) or [""]}))
    nodes += [NodeSpec("post", "road_post", name, {"rig": rig, "corner": i, "wait_for_nodes": [plant] + rec})
              for i, name in enumerate(posts)]
    return nodes
