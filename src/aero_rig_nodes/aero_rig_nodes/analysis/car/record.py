"""``CarRecord``: one 7-post run as time-aligned arrays (SI units), whatever it was read from.

Row k is the car at t_k = k dt (ChassisState k, CornerState k, AeroLoad k) and the road
the plant then held over [t_k, t_k+1) (``road_m``: CornerState k+1's ``road_disp_m``, in
lockstep PostState k's displacement). The same pairing as the quarter car's record
(``analysis.from_bag``), so a response at t_k against the road sample of t_k is the
continuous car delayed by half a tick (the zero-order hold) and, exactly, the rig's
sampled loop delayed by one tick (``model.rig_frf``).

* ``chassis``: body heave/pitch/roll (deviations from the trim equilibrium), their rates
  and accelerations, front and rear ride heights ABSOLUTE (trim + change), each (n,);
* ``corners``: per corner (n, 4), columns FL, FR, RL, RR: ``unsprung_disp_m``,
  ``sprung_vel_mps`` (the body point above the tyre), ``unsprung_vel_mps``,
  ``suspension_compression_m``, ``tire_load_change_N`` and ``tire_load_N`` (the total
  contact-patch load: static + change; below 0 is lift-off);
* ``aero`` (None without loaders): per loader (n, 3), columns FL, FR, rear:
  ``steady_N``, ``circulatory_N``, ``demand_N``, ``delivered_N`` (what the plant
  applied over [t_k, t_k+1)), ``total_N`` (delivered + apparent mass), ``air_speed_mps``;
* ``post_velocity_mps`` (n, 4): the posts' velocity the plant held with the road (tyre
  damping), None when /post_state was not recorded.

Tyre loads and ride heights of tick k are the plant's left limits (computed with the
road held over the tick that ended at t_k); ``model.rig_frf`` models exactly that.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from aero_rig_nodes.physics.rigtest import mode_signs
from aero_rig_nodes.physics.vehicle import CORNER_NAMES, LOADER_NAMES

from ..errors import AnalysisError, InsufficientDataError

__all__ = ["CarRecord", "CHASSIS_FIELDS", "CORNER_FIELDS", "AERO_FIELDS", "CORNER_NAMES", "LOADER_NAMES",
           "AXLE_CORNERS"]

CHASSIS_FIELDS = ("heave_m", "pitch_rad", "roll_rad", "heave_vel_mps", "pitch_rate_radps", "roll_rate_radps",
                  "heave_acc_mps2", "pitch_acc_radps2", "roll_acc_radps2", "front_ride_height_m",
                  "rear_ride_height_m")
CORNER_FIELDS = ("unsprung_disp_m", "sprung_vel_mps", "sprung_acc_mps2", "unsprung_vel_mps",
                 "suspension_compression_m", "tire_load_change_N", "tire_load_N")
AERO_FIELDS = ("steady_N", "circulatory_N", "demand_N", "delivered_N", "total_N", "air_speed_mps")
AXLE_CORNERS = {"front": (0, 1), "rear": (2, 3)}


@dataclass(frozen=True)
class CarRecord:
    """A 7-post run's arrays on one tick grid (see the module docstring)."""

    time_s: NDArray[np.float64]
    road_m: NDArray[np.float64]
    chassis: dict[str, NDArray[np.float64]]
    corners: dict[str, NDArray[np.float64]]
    aero: dict[str, NDArray[np.float64]] | None = None
    post_velocity_mps: NDArray[np.float64] | None = None
    source: str = ""
    meta: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = self.time_s.size
        if self.road_m.shape != (n, 4):
            raise AnalysisError(f"{self.source}: road_m has shape {self.road_m.shape}, expected ({n}, 4)")
        for group in (self.chassis, self.corners, self.aero or {}):
            for name, values in group.items():
                if values.shape[0] != n:
                    raise AnalysisError(f"{self.source}: {name} has {values.shape[0]} rows, time_s {n}")

    def __len__(self) -> int:
        return int(self.time_s.size)

    @property
    def dt_s(self) -> float:
        """The tick [s] (the bag's stamp step, exact)."""
        return float(self.meta.get("dt_s") or np.median(np.diff(self.time_s)))

    @property
    def rate_hz(self) -> float:
        return 1.0 / self.dt_s

    @property
    def has_aero(self) -> bool:
        return self.aero is not None

    @property
    def duration_s(self) -> float:
        return float(len(self) * self.dt_s)

    def mode_input_m(self, mode: str) -> NDArray[np.float64]:
        """The test mode's combined post input [m]: sum(sign_c road_c) / sum(|sign_c|).

        For a drive of that mode (every post s_c u) it is u, the per-post amplitude; the
        other modes' inputs are then zero (heave/pitch/roll/warp signs are orthogonal).
        """
        signs = mode_signs(mode)
        return self.road_m @ signs / float(np.abs(signs).sum())

    def slice(self, start: int, stop: int) -> "CarRecord":
        """Rows [start, stop) (views, no copies)."""
        rows = slice(start, stop)

        def cut(group):
            return None if group is None else {k: v[rows] for k, v in group.items()}

        velocity = None if self.post_velocity_mps is None else self.post_velocity_mps[rows]
        return CarRecord(self.time_s[rows], self.road_m[rows], cut(self.chassis), cut(self.corners),
                         cut(self.aero), velocity, self.source, dict(self.meta))

    def window(self, t_start_s: float, t_stop_s: float) -> "CarRecord":
        """The rows with t_start <= t < t_stop (a track section of a long run); time keeps its origin."""
        if not t_stop_s > t_start_s:
            raise AnalysisError(f"{self.source}: window {t_start_s:g}-{t_stop_s:g} s: the end must be after "
                                "the start")
        lo = int(np.searchsorted(self.time_s, t_start_s - 1e-9 * self.dt_s))
        hi = int(np.searchsorted(self.time_s, t_stop_s - 1e-9 * self.dt_s))
        if hi - lo < 3:
            raise InsufficientDataError(f"{self.source}: window {t_start_s:g}-{t_stop_s:g} s holds {hi - lo} "
                                        f"tick(s) of the run's {self.time_s[0]:.3f}-"
                                        f"{self.time_s[-1] + self.dt_s:.3f} s; need at least 3")
        out = self.slice(lo, hi)
        out.meta["window_s"] = (float(out.time_s[0]), float(out.time_s[-1] + self.dt_s))
        return out
