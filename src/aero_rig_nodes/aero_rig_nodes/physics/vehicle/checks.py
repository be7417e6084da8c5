"""Numbers the physics report gives for the full car (the report only formats them).

* ``mode_table``: modes of the car without aero, quasi-steady and transient;
* ``frf_table``: FRF magnitudes from post patterns and loaders to body, ride heights, tyre loads;
* ``platform_table``: the aero platform (ride heights, loads, balance) against speed;
* ``split_table``: how the wings, the axle loads and ax/ay reach the three loaders;
* ``wing_moment_ratio``: size of the wings' own pitching moment against the lift's moment;
* ``loop_table``: the rig's sampled loop against the continuous car, per rate;
* ``actuator_table``: the force loop's amplitude and phase per frequency;
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .config import VehicleConfig
from .loader import CarAeroLoads, actuator_pole
from .loop import loop_labels, simulate_car_loop
from .modes import Mode, frf, modes
from .simulate import CarSimulator
from .statespace import car_ss
from .statics import platform_at_speed
from .wings import strip_loads_frf

__all__ = ["PATTERNS", "mode_table", "frf_table", "platform_table", "split_table", "wing_moment_ratio",
           "loop_table", "actuator_table"]

PATTERNS = {"heave": (1, 1, 1, 1), "pitch": (1, 1, -1, -1), "roll": (1, -1, 1, -1), "warp": (1, -1, -1, 1)}


def mode_table(config: VehicleConfig) -> dict[str, list[Mode]]:
    """Oscillatory modes per aero model ("none", "quasi_steady", "transient")."""
    return {aero: [m for m in modes(car_ss(config, aero), config) if m.oscillatory]
            for aero in ("none", "quasi_steady", "transient")}


class FrfRow(NamedTuple):
    source: str
    output: str
    aero: str
    magnitude: tuple[float, ...]
    phase_deg: tuple[float, ...]


def frf_table(config: VehicleConfig, freq_hz: tuple[float, ...], outputs: tuple[str, ...]) -> list[FrfRow]:
    """|H| and phase from each post pattern (unit amplitude on the pattern's posts) and each loader."""
    rows = []
    for aero in ("none", "transient"):
        sys = car_ss(config, aero)
        posts = [f"road_m[{c}]" for c in config.corner_names]
        h_posts = frf(sys, posts, list(outputs), freq_hz)
        for name, pattern in PATTERNS.items():
            h = np.tensordot(h_posts, np.asarray(pattern, float), axes=([1], [0]))
            rows += [FrfRow(f"posts {name}", o, aero, tuple(np.abs(h[i])), tuple(np.angle(h[i], deg=True)))
                     for i, o in enumerate(outputs)]
        loaders = [f"loader_force_change_N[{n}]" for n in config.loader_names]
        h_l = frf(sys, loaders, list(outputs), freq_hz)
        rows += [FrfRow(f"loader {n}", o, aero, tuple(np.abs(h_l[i, j])), tuple(np.angle(h_l[i, j], deg=True)))
                 for j, n in enumerate(config.loader_names) for i, o in enumerate(outputs)]
    return rows


class PlatformRow(NamedTuple):
    speed_mps: float
    front_ride_height_mm: float
    rear_ride_height_mm: float
    front_downforce_N: float
    rear_downforce_N: float
    balance_front_pct: float
    min_tire_load_N: float


def platform_table(config: VehicleConfig, speeds_mps: tuple[float, ...]) -> list[PlatformRow]:
    out = []
    for v in speeds_mps:
        st = platform_at_speed(config, v)
        out.append(PlatformRow(v, 1e3 * st.ride_height_m[0], 1e3 * st.ride_height_m[1], st.axle_downforce_N[0],
                               st.axle_downforce_N[1], 100 * st.aero_balance_front, float(st.tire_load_N.min())))
    return out


class SplitRow(NamedTuple):
    source: str
    shares: tuple[float, ...]   # loader force per unit of the source (N/N, or N per m/s^2)


def split_table(config: VehicleConfig) -> list[SplitRow]:
    loads = CarAeroLoads(config, 1e-3)
    rows = [SplitRow(f"1 N at {s.name} wing quarter chord (x = {s.x_quarter_chord_m:.3f} m)",
                     tuple(loads.share_qc[:, i])) for i, s in enumerate(config.strips)]
    rows += [SplitRow(f"1 N of {a} axle map load (x = {x:.3f} m)", tuple(loads.share_axle[:, i]))
             for i, (a, x) in enumerate(zip(config.axle_names, config.axle_x_m))]
    if config.n_body == 3:
        rows += [SplitRow("1 m/s^2 longitudinal (active CG)", tuple(loads.share_inertial[:, 0])),
                 SplitRow("1 m/s^2 lateral (active CG)", tuple(loads.share_inertial[:, 1])),
                 SplitRow("trim load [N]", tuple(loads.trim_N))]
    return rows


def wing_moment_ratio(config: VehicleConfig, freq_hz: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
    """|wing moment about its axis| / |its downforce x its lever to the CG| for a pure pitch of the
    body (the motion that excites the moment most), per incidence strip."""
    out = {}
    for s in config.strips:
        if not s.incidence_from_pitch:
            continue
        h = strip_loads_frf(s, config.air_density_kgpm3, config.air_speed_mps, freq_hz, "jones_low_k")
        z_axis = -s.x_m                       # axis heave per radian of body pitch
        down, moment = h[0] * z_axis + h[1], h[2] * z_axis + h[3]
        out[s.name] = np.abs(moment) / np.abs(down * s.x_m)
    return out


class LoopRow(NamedTuple):
    rate_hz: float
    max_pitch_error_mrad: float
    max_heave_error_mm: float
    peak_pitch_mrad: float


def loop_table(config: VehicleConfig, rates_hz: tuple[float, ...], step_m: float = 0.005) -> list[LoopRow]:
    """Front posts step (heave + pitch): sampled loop with ideal loaders vs the continuous car."""
    cfg = config.with_(loader_bandwidth_hz=0.0)
    rows = []
    labels = loop_labels(cfg)
    for rate in rates_hz:
        dt, n = 1.0 / rate, int(1.0 * rate)
        road = np.zeros((n, cfg.n_corners))
        road[:, :2] = step_m
        loop = simulate_car_loop(cfg, road, dt)
        cont = CarSimulator(cfg, dt, outputs=("pitch_rad", "heave_m")).run_road(np.vstack([road, road[-1:]]))[1:]
        pitch, heave = loop[:, labels.index("pitch_rad")], loop[:, labels.index("heave_m")]
        rows.append(LoopRow(rate, 1e3 * np.max(np.abs(pitch - cont[:, 0])), 1e3 * np.max(np.abs(heave - cont[:, 1])),
                            1e3 * np.max(np.abs(cont[:, 0]))))
    return rows


def actuator_table(config: VehicleConfig, dt_s: float, freq_hz: tuple[float, ...]) -> list[tuple[float, float, float]]:
    """(f, |delivered / demand|, phase deg) of the discrete force loop (first-order lag)."""
    p = actuator_pole(config.loader_bandwidth_hz, dt_s)
    z = np.exp(2j * np.pi * np.asarray(freq_hz) * dt_s)
    h = (1 - p) * z / (z - p)
    return [(f, float(abs(x)), float(np.angle(x, deg=True))) for f, x in zip(freq_hz, h)]
