"""A car on track, for track replay: what a logger on the car would record over a lap.

``simulate_track`` drives a car (``NonlinearCar`` for the car with its damper curves and
bump stops, ``DiscreteCar`` for the linear one) over a ``TrackLap``: an ISO 8608 road in
space (``road.TwoTrackRoad`` evaluated at the distance travelled, so a slower car sees
the same road at lower frequencies), kerbs (raised-cosine bumps on one wheel track), the
rear wheels a wheelbase behind the front, and a speed trace with its longitudinal and
lateral accelerations. The aero and the inertial load transfer come from the rig's
loader model (``LoaderModel``, fed speed, ax, ay): the track record's aero is the one
the rig emulates, so what a replay has to find is the road, not the aero model.

``car_channels`` turns the loop's outputs into the logger's channels, the same names the
track-record contract uses (``analysis.replay.track``): per corner ``damper_<c>_m``
(damper travel = motion ratio x wheel travel, bump positive, from trim), ``hub_acc_<c>_mps2``
and ``body_acc_<c>_mps2`` (the body above the wheel), and the channels a replay does not
control: ``tire_load_<c>_N`` (total contact-patch load) and ``ride_height_<axle>_m``
(absolute). Row k is the car at t_k = k dt (row 0 the car at rest at trim), the drive's
sample k held over [t_k, t_k+1): the rig graph's CornerState k.

Assumed (named here, as the rig has no track data of its own): the lap in ``TrackLap``'s
defaults (speed 50 +/- 14 m/s over a 16 s period from the trim speed, 10 m/s^2 corners at
the speed minima, a class A road (smoother than any public road) of wavelengths 2-50 m (below 32 Hz at
the top speed: a post drive's band), six 25 mm kerbs 8 m long, on
which the front wheels reach their bump stops); the road fades in over the first
second so the car starts at rest.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..road import TwoTrackRoad
from .config import VehicleConfig
from .discrete import DiscreteCar
from .loader import LoaderModel
from .loop import loop_labels, run_car_loop
from .params import CarParams
from .simulate import NonlinearCar
from .statics import static_tire_load_N

__all__ = ["TrackLap", "TrackRun", "simulate_track", "car_channels", "run_rig_loop", "CHANNEL_KINDS",
           "UNCONTROLLED_KINDS", "corner_channel", "loader_channel", "quasi_static_loader_demand_N", "motion_ratios"]

# Logger channel kind -> (loop output field, unit suffix); per corner, names like damper_fl_m.
CHANNEL_KINDS = {"damper": ("suspension_compression_m", "m"), "hub_acc": ("unsprung_acc_mps2", "mps2"),
                 "body_acc": ("sprung_acc_mps2", "mps2")}
UNCONTROLLED_KINDS = ("tire_load", "ride_height")


def motion_ratios(params: CarParams) -> NDArray[np.float64]:
    """Damper travel per wheel travel, per corner FL, FR, RL, RR."""
    return np.array([params.front_axle.motion_ratio] * 2 + [params.rear_axle.motion_ratio] * 2)


def corner_channel(kind: str, corner: str) -> str:
    unit = CHANNEL_KINDS[kind][1] if kind in CHANNEL_KINDS else "N"
    return f"{kind}_{corner.lower()}_{unit}"


@dataclass(frozen=True)
class TrackLap:
    """The lap: duration, rate, road, kerbs and speed trace (module docstring: assumed values)."""

    duration_s: float = 60.0
    rate_hz: float = 1000.0
    road_class: str = "A"
    road_min_cpm: float = 0.02
    road_max_cpm: float = 0.5
    seed: int = 0
    speed_mean_mps: float = 50.0
    speed_swing_mps: float = 14.0
    speed_period_s: float = 16.0
    corner_ay_mps2: float = 10.0
    kerb_height_m: float = 0.025
    kerb_length_m: float = 8.0
    kerbs: int = 6
    fade_in_s: float = 1.0

    @property
    def time_s(self) -> NDArray[np.float64]:
        return np.arange(round(self.duration_s * self.rate_hz)) / self.rate_hz

    def speed(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(speed, ax, ay): the speed starts at the mean (the car's trim), ay peaks at the speed minima."""
        phase = 2 * np.pi * self.time_s / self.speed_period_s
        speed = self.speed_mean_mps + self.speed_swing_mps * np.sin(phase)
        ax = self.speed_swing_mps * 2 * np.pi / self.speed_period_s * np.cos(phase)
        lap = np.floor(self.time_s / self.speed_period_s)
        ay = self.corner_ay_mps2 * np.clip(-np.sin(phase), 0.0, None) ** 2 * np.where(lap % 2 == 0, 1.0, -1.0)
        return speed, ax, ay

    def road(self, wheelbase_m: float, track_m: float) -> NDArray[np.float64]:
        """(N, 4) road under FL, FR, RL, RR [m]: the tracks at the distance travelled, kerbs added."""
        speed, _, _ = self.speed()
        x = np.concatenate([[0.0], np.cumsum(speed[:-1]) / self.rate_hz])
        tracks = TwoTrackRoad(self.road_class, 1.0, track_m, self.seed, n_min_cpm=self.road_min_cpm,
                              n_max_cpm=self.road_max_cpm)  # speed 1 m/s: "time" is distance
        fade = np.clip(self.time_s / self.fade_in_s, 0.0, 1.0) if self.fade_in_s > 0 else 1.0
        out = np.empty((x.size, 4))
        for c, (behind, side) in enumerate(((0.0, 0), (0.0, 1), (wheelbase_m, 0), (wheelbase_m, 1))):
            s = x - behind
            out[:, c] = fade * tracks.displacement(s, side) + self._kerbs(s, side, x[-1])
        return out

    def _kerbs(self, s: NDArray[np.float64], side: int, length_m: float) -> NDArray[np.float64]:
        """Raised-cosine kerbs at evenly spaced distances, alternating sides (the first on the left)."""
        out = np.zeros_like(s)
        for i in range(self.kerbs):
            if i % 2 != side:
                continue
            start = length_m * (i + 1) / (self.kerbs + 1)
            inside = (s >= start) & (s < start + self.kerb_length_m)
            out[inside] += self.kerb_height_m * 0.5 * (1 - np.cos(2 * np.pi * (s[inside] - start) / self.kerb_length_m))
        return out


@dataclass(frozen=True)
class TrackRun:
    """A simulated lap: the logger's channels (``car_channels``) and what produced them."""

    time_s: NDArray[np.float64]
    channels: dict[str, NDArray[np.float64]]
    speed_mps: NDArray[np.float64]
    ax_mps2: NDArray[np.float64]
    ay_mps2: NDArray[np.float64]
    road_m: NDArray[np.float64]


def run_rig_loop(config: VehicleConfig, drive_m: NDArray[np.float64], speed_mps: NDArray[np.float64],
                 ax_mps2: NDArray[np.float64], ay_mps2: NDArray[np.float64], motion_ratio: NDArray[np.float64],
                 *, nonlinear: bool, dt_s: float) -> dict[str, NDArray[np.float64]]:
    """The car between ideal posts ``drive_m`` (N, 4) and the loaders, tick by tick as the graph runs it.

    The posts' velocity is the ideal post's backward difference; row k of the result is
    the car at t_k (``car_channels``).
    """
    drive = np.asarray(drive_m, float)
    plant = NonlinearCar(config, dt_s) if nonlinear else DiscreteCar(config, dt_s)
    loaders = [LoaderModel(j, config, dt_s) for j in range(len(config.loader_names))]
    vel = np.diff(drive, axis=0, prepend=np.zeros((1, drive.shape[1]))) / dt_s
    first = plant.output_vector.copy()  # the car at rest, t_0
    out = run_car_loop(plant, loaders, drive, road_vel_mps=vel, accel_mps2=np.column_stack([ax_mps2, ay_mps2]),
                       speed_mps=speed_mps)
    # Row k of the loop is the plant's step k (the car at t_k+1) and the loaders' tick k.
    at_tick = out.copy()
    at_tick[0, :first.size] = first
    at_tick[1:, :first.size] = out[:-1, :first.size]
    return car_channels(at_tick, config, motion_ratio)


def car_channels(loop_out: NDArray[np.float64], config: VehicleConfig, motion_ratio: NDArray[np.float64]
                 ) -> dict[str, NDArray[np.float64]]:
    """The logger's channels from rows of ``loop_labels`` outputs (module docstring)."""
    labels = loop_labels(config)
    col = {label: i for i, label in enumerate(labels)}
    out: dict[str, NDArray[np.float64]] = {}
    static = static_tire_load_N(config)
    for c, name in enumerate(config.corner_names):
        for kind, (field, _) in CHANNEL_KINDS.items():
            values = loop_out[:, col[f"{field}[{name}]"]]
            out[corner_channel(kind, name)] = values * motion_ratio[c] if kind == "damper" else values.copy()
        out[corner_channel("tire_load", name)] = loop_out[:, col[f"tire_load_change_N[{name}]"]] + static[c]
    for a, axle in enumerate(config.axle_names):
        out[f"ride_height_{axle}_m"] = loop_out[:, col[f"ride_height_change_m[{axle}]"]] + config.trim_ride_height_m[a]
    for name in config.loader_names:
        out[loader_channel(name)] = loop_out[:, col[f"demand_N[{name}]"]].copy()
    return out


def loader_channel(name: str) -> str:
    """The loader's demanded force channel (``loader_demand_fl_N``): what its interlock watches."""
    return f"loader_demand_{name.lower()}_N"


def quasi_static_loader_demand_N(config: VehicleConfig, speed_mps: NDArray[np.float64], ax_mps2: NDArray[np.float64],
                                 ay_mps2: NDArray[np.float64], dt_s: float) -> NDArray[np.float64]:
    """(N, loaders): each loader's demand with the car at trim ride height: the steady downforce
    at each speed (dynamic pressure over the trim's) plus the load transfer of ax, ay."""
    loads = LoaderModel(0, config, dt_s).loads
    q = (np.asarray(speed_mps, float) / config.air_speed_mps) ** 2
    steady = np.outer(q, loads.share_axle @ config.trim_downforce_N)
    return steady + np.column_stack([ax_mps2, ay_mps2]) @ loads.share_inertial.T


def simulate_track(config: VehicleConfig, lap: TrackLap, motion_ratio: NDArray[np.float64], *,
                   nonlinear: bool = True) -> TrackRun:
    """The car ``config`` over ``lap`` (``nonlinear``: its damper curves and bump stops as configured)."""
    wheelbase = float(config.axle_x_m[0] - config.axle_x_m[1])
    track = float(np.mean(np.abs(config.corner_y_m)) * 2)
    road = lap.road(wheelbase, track)
    speed, ax, ay = lap.speed()
    channels = run_rig_loop(config, road, speed, ax, ay, motion_ratio, nonlinear=nonlinear, dt_s=1.0 / lap.rate_hz)
    return TrackRun(lap.time_s, channels, speed, ax, ay, road)

