"""Message <-> physics-core values, in one place (the nodes hold no maths).

The rig's tick messages go over the wire as CDR bytes packed by ``cdr.FixedLayout``
(see there for why); these helpers say which core value goes in which field.
"""
from __future__ import annotations

from aero_rig_msgs.msg import AeroLoad, ChassisState, CornerState, PostState
from builtin_interfaces.msg import Time
from numpy.typing import NDArray

from aero_rig_nodes.nodes.cdr import FixedLayout
from aero_rig_nodes.physics.vehicle.discrete import CarState
from aero_rig_nodes.physics.vehicle.loader import LoaderLoad

NS_PER_S = 1_000_000_000
POST = FixedLayout(PostState)
CORNER = FixedLayout(CornerState)
AERO = FixedLayout(AeroLoad)
CHASSIS = FixedLayout(ChassisState)


def split_ns(k: int, dt_ns: int) -> tuple[int, int]:
    """(sec, nanosec) of tick k: t_k = k * dt, exact in integer nanoseconds."""
    return divmod(k * dt_ns, NS_PER_S)


def tick_time(k: int, dt_ns: int) -> Time:
    sec, nanosec = split_ns(k, dt_ns)
    return Time(sec=sec, nanosec=nanosec)


def view_time(view) -> Time:
    """Stamp of a decoded message view."""
    return Time(sec=view.sec, nanosec=view.nanosec)


def encode_post(k: int, dt_ns: int, run_id: int, corner_id: int, mode: int, disp_m: float, vel_mps: float,
                acc_mps2: float, command_m: float) -> bytes:
    return POST.encode(*split_ns(k, dt_ns), k, run_id, corner_id, mode, disp_m, vel_mps, acc_mps2, command_m)


def encode_chassis(k: int, dt_ns: int, run_id: int, car: CarState, trim_ride_height_m: NDArray) -> bytes:
    """ChassisState k: body displacement, rates, accelerations (heave only: pitch and roll 0)
    and the absolute ride heights (trim + change; one axle: front = rear)."""
    q, v, a, rh = car.chassis_disp, car.chassis_vel, car.chassis_acc, car.ride_height_change_m
    three = q.size == 3
    front = float(trim_ride_height_m[0] + rh[0])
    rear = float(trim_ride_height_m[-1] + rh[-1])
    return CHASSIS.encode(*split_ns(k, dt_ns), k, run_id,
                          q[0], q[1] if three else 0.0, q[2] if three else 0.0,
                          v[0], v[1] if three else 0.0, v[2] if three else 0.0,
                          a[0], a[1] if three else 0.0, a[2] if three else 0.0, front, rear)


def encode_car_corner(k: int, dt_ns: int, run_id: int, i: int, road_m: float, car: CarState,
                      aero_force_n: float = 0.0) -> bytes:
    """CornerState k of corner ``i`` from the car (``aero_force_n``: the quarter car's applied aero)."""
    return CORNER.encode(
        *split_ns(k, dt_ns), k, run_id, i, road_m,
        car.sprung_disp_m[i], car.sprung_vel_mps[i], car.sprung_acc_mps2[i],
        car.unsprung_disp_m[i], car.unsprung_vel_mps[i], car.unsprung_acc_mps2[i],
        car.suspension_compression_m[i], car.tire_compression_m[i], car.tire_load_change_N[i], car.tire_load_N[i],
        aero_force_n)


def encode_load(k: int, dt_ns: int, run_id: int, load: LoaderLoad, speed_mps: float, ax_mps2: float,
                ay_mps2: float) -> bytes:
    """AeroLoad k from the loader model's parts (total = delivered + the apparent-mass record)."""
    return AERO.encode(*split_ns(k, dt_ns), k, run_id, load.loader, load.delivered_N + load.added_mass_N,
                       load.steady_N, load.circulatory_N, load.added_mass_N, load.unsteady_velocity_N,
                       load.inertial_N, load.demand_N, load.delivered_N, load.force_error_N, speed_mps,
                       ax_mps2, ay_mps2)
