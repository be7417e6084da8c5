"""Message <-> physics-core values, in one place (the nodes hold no maths).

Each function fills a preallocated message in place: rclpy serialises at publish
time, so reusing one message object per publisher is safe and spares an allocation
per tick.
"""
from __future__ import annotations

import struct

from aero_rig_msgs.msg import AeroLoad, CornerState, PostState
from builtin_interfaces.msg import Time

from aero_rig_nodes.physics.plant import CornerState as CoreCorner

NS_PER_S = 1_000_000_000


def tick_time(k: int, dt_ns: int) -> Time:
    """Stamp of tick k: t_k = k * dt, exact in integer nanoseconds."""
    ns = k * dt_ns
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def stamp(msg, k: int, dt_ns: int) -> None:
    ns = k * dt_ns
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns // NS_PER_S, ns % NS_PER_S


def fill_corner(msg: CornerState, k: int, dt_ns: int, road_m: float, core: CoreCorner,
                aero_force_n: float) -> CornerState:
    stamp(msg, k, dt_ns)
    msg.seq = k
    msg.road_disp_m = road_m
    msg.sprung_disp_m, msg.unsprung_disp_m = core.sprung_disp_m, core.unsprung_disp_m
    msg.sprung_vel_mps, msg.unsprung_vel_mps = core.sprung_vel_mps, core.unsprung_vel_mps
    msg.sprung_acc_mps2, msg.unsprung_acc_mps2 = core.sprung_acc_mps2, core.unsprung_acc_mps2
    msg.suspension_compression_m = core.suspension_compression_m
    msg.tire_compression_m = core.tire_compression_m
    msg.tire_load_change_n = core.tire_load_change_N
    msg.tire_load_n = core.tire_load_N
    msg.aero_force_applied_n = aero_force_n
    return msg


def fill_post(msg: PostState, k: int, dt_ns: int, mode: int, disp_m: float, vel_mps: float,
              acc_mps2: float, command_m: float) -> PostState:
    stamp(msg, k, dt_ns)
    msg.seq, msg.mode = k, mode
    msg.displacement_m, msg.velocity_mps, msg.acceleration_mps2 = disp_m, vel_mps, acc_mps2
    msg.command_m = command_m
    return msg


def fill_aero(msg: AeroLoad, k: int, dt_ns: int, steady_n: float, circulatory_n: float,
              added_mass_n: float, air_speed_mps: float) -> AeroLoad:
    stamp(msg, k, dt_ns)
    msg.seq = k
    msg.steady_force_n, msg.circulatory_force_n, msg.added_mass_force_n = steady_n, circulatory_n, added_mass_n
    msg.total_force_n = steady_n + circulatory_n + added_mass_n
    msg.air_speed_mps = air_speed_mps
    return msg


def seq_from_cdr(raw: bytes) -> int:
    """`seq` of a raw CDR message that starts `std_msgs/Header header` then `uint64 seq`.

    Lets a node that only needs the tick index (the post's flow control) skip the
    full deserialisation of a CornerState per tick. Layout (little-endian CDR):
    4-byte encapsulation, stamp (int32 sec, uint32 nanosec), frame_id (uint32 length
    incl. NUL, bytes), then seq aligned to 8 relative to the end of the encapsulation.
    """
    if raw[1] != 1:
        raise ValueError("seq_from_cdr: only little-endian CDR is supported")
    (length,) = _U32.unpack_from(raw, 12)
    offset = 16 + length - 4
    offset = 4 + ((offset + 7) & ~7)
    return _U64.unpack_from(raw, offset)[0]


_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
