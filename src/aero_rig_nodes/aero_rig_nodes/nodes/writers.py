"""Who writes a topic: the processes behind its publishers, from their DDS endpoint GIDs.

Jazzy's rclpy gives a subscription's message no publisher GID, so a message cannot be traced
to its writer; the graph can: ``get_publishers_info_by_topic`` lists every writer with its
endpoint GID. Fast DDS builds a participant's GUID prefix as vendor id (2 bytes), host id (2),
the process id's low 16 bits (2, little-endian), a random part (2) and a participant counter
(4) (``GuidUtils`` in Fast DDS 2.x; measured here: pid 0x248a gave bytes ``8a 24`` at offset 4).
So a writer whose process is not one the supervisor started can be named. Assumptions: the
rmw is Fast DDS (another rmw: no check, said by ``supported``) and no two of the run's and a
stranger's pids agree in their low 16 bits (a stranger so named is missed, never a run's node
blamed).
"""
from __future__ import annotations

from typing import Iterable

__all__ = ["supported", "gid_pid", "foreign_writers"]


def supported() -> bool:
    """Whether endpoint GIDs carry the process id (the rmw is Fast DDS)."""
    from rclpy.utilities import get_rmw_implementation_identifier

    return get_rmw_implementation_identifier() == "rmw_fastrtps_cpp"


def gid_pid(gid: Iterable[int]) -> int:
    """The low 16 bits of the writer's process id, from its endpoint GID."""
    raw = bytes(gid)
    return raw[4] | (raw[5] << 8)


def foreign_writers(node, topics: Iterable[str], pids: Iterable[int]) -> dict[str, str]:
    """Writers of ``topics`` whose process is none of ``pids``: GID hex -> "/name (pid N) on /topic"."""
    mine = {pid & 0xFFFF for pid in pids}
    out = {}
    for topic in topics:
        for info in node.get_publishers_info_by_topic(topic):
            pid = gid_pid(info.endpoint_gid)
            if pid not in mine:
                known = info.node_name != "_NODE_NAME_UNKNOWN_"   # its node's name comes a little later
                name = f"{info.node_namespace.rstrip('/')}/{info.node_name}" if known else "a node not yet named"
                out[bytes(info.endpoint_gid).hex()] = f"{name} (pid {pid}) on {topic}"
    return out
