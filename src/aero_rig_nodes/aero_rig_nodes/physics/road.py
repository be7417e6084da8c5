"""Road-post drive signals and the post actuator: what a wheel post does to a tyre.

Profiles are functions of the tick index (t = k * dt) so a lockstep run is the same
whatever the machine speed. All displacements in m, positive up, from the rig's zero.

- step, sine, linear/log sine sweep (scipy.signal.chirp), external drive files;
- random road after ISO 8608: displacement PSD Gd(n) = Gd(n0) (n/n0)^-2 with
  n0 = 0.1 cycle/m and Gd(n0) = 16e-6 * 4**i m^3 for class i = 0..7 (A..H, the class
  mean), synthesised as a sum of cosines on a uniform spatial-frequency grid with
  seeded random phases, driven at a vehicle speed (temporal f = n * V);
- PostActuator: stroke, velocity and acceleration limits plus an optional
  first-order servo lag, like a hydraulic post under position control.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.signal import chirp

ISO8608_CLASSES = "ABCDEFGH"
ISO8608_N0_CPM = 0.1  # reference spatial frequency, cycle/m


def iso8608_gd0(road_class: str) -> float:
    """Gd(n0) in m^3 (class mean) for an ISO 8608 class letter A..H."""
    letter = road_class.strip().upper()
    if len(letter) != 1 or letter not in ISO8608_CLASSES:
        raise ValueError(f"road_class = {road_class!r}: must be one of {', '.join(ISO8608_CLASSES)}")
    return 16e-6 * 4.0 ** ISO8608_CLASSES.index(letter)


def iso8608_psd(n_cpm: np.ndarray, road_class: str) -> np.ndarray:
    """One-sided displacement PSD Gd(n) in m^3 (m^2 per cycle/m), waviness w = 2."""
    return iso8608_gd0(road_class) * (np.asarray(n_cpm, dtype=float) / ISO8608_N0_CPM) ** -2.0


@dataclass(frozen=True)
class RandomRoad:
    """A seeded ISO 8608 road as a sum of cosines, evaluated at any time.

    Spatial band [n_min, n_max] cycle/m cut into `n_lines` equal bins, a line at each
    bin centre; each
    line has amplitude sqrt(2 Gd(n) dn), so the variance equals the PSD's integral
    over the band. The mean is removed by construction (cosines only).
    """

    road_class: str
    speed_mps: float
    seed: int = 0
    n_min_cpm: float = 0.011
    n_max_cpm: float = 2.83
    n_lines: int = 400

    def __post_init__(self) -> None:
        if not self.speed_mps > 0:
            raise ValueError(f"vehicle speed = {self.speed_mps}: must be > 0 m/s")
        if not 0 < self.n_min_cpm < self.n_max_cpm:
            raise ValueError(f"road band [{self.n_min_cpm}, {self.n_max_cpm}] cycle/m is empty")
        rng = np.random.default_rng(self.seed)
        edges = np.linspace(self.n_min_cpm, self.n_max_cpm, self.n_lines + 1)
        n, dn = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)  # midpoint rule
        object.__setattr__(self, "_omega", 2 * np.pi * n * self.speed_mps)
        object.__setattr__(self, "_amp", np.sqrt(2.0 * iso8608_psd(n, self.road_class) * dn))
        object.__setattr__(self, "_phase", rng.uniform(0.0, 2 * np.pi, self.n_lines))

    def displacement(self, t_s: np.ndarray | float) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        return (self._amp * np.cos(np.outer(t, self._omega) + self._phase)).sum(axis=1)

    def variance_m2(self) -> float:
        """Variance of the synthesised road (sum of line powers)."""
        return float(0.5 * np.sum(self._amp ** 2))


def step_profile(t_s: np.ndarray, amplitude_m: float, start_s: float = 0.0) -> np.ndarray:
    return np.where(np.asarray(t_s) >= start_s, amplitude_m, 0.0)


def sine_profile(t_s: np.ndarray, amplitude_m: float, frequency_hz: float) -> np.ndarray:
    return amplitude_m * np.sin(2 * np.pi * frequency_hz * np.asarray(t_s))


def sweep_profile(t_s: np.ndarray, amplitude_m: float, f0_hz: float, f1_hz: float,
                  duration_s: float, method: str = "logarithmic") -> np.ndarray:
    """Constant-amplitude sine sweep f0 -> f1 over duration_s, then zero.

    Starts at phase 0 (sine), so displacement is continuous at t = 0.
    """
    if method not in ("linear", "logarithmic"):
        raise ValueError(f"sweep method = {method!r}: must be 'linear' or 'logarithmic'")
    t = np.asarray(t_s, dtype=float)
    inside = (t >= 0) & (t <= duration_s)
    out = np.zeros_like(t)
    out[inside] = amplitude_m * chirp(t[inside], f0_hz, duration_s, f1_hz, method=method, phi=-90.0)
    return out


def table_profile(t_s: np.ndarray, time_s: np.ndarray, disp_m: np.ndarray) -> np.ndarray:
    """A drive file (time, displacement) interpolated linearly onto the tick times.

    Before the first sample the first value holds; after the last, the last value.
    """
    time_s = np.asarray(time_s, dtype=float)
    if time_s.ndim != 1 or time_s.size < 2 or np.any(np.diff(time_s) <= 0):
        raise ValueError("drive file time column must be strictly increasing with >= 2 rows")
    if not np.all(np.isfinite(disp_m)):
        raise ValueError("drive file displacement column holds NaN/Inf")
    return np.interp(np.asarray(t_s, dtype=float), time_s, np.asarray(disp_m, dtype=float))


@dataclass
class PostActuator:
    """A position-controlled post with a servo lag and hard limits, stepped per tick.

    Per tick: the servo target moves towards the command through an exact
    first-order lag exp(-dt/tau) (tau = 0: target = command); the velocity needed to
    reach it in one tick is limited to +/- velocity_limit, the change of velocity to
    +/- acceleration_limit * dt, and the position to +/- stroke_limit (the post stops
    at the end stop). With no limit active the post sits exactly on the target, so an
    ideal post (tau = 0, limits inf) reproduces the command bit for bit.
    """

    dt_s: float
    stroke_limit_m: float = math.inf
    velocity_limit_mps: float = math.inf
    acceleration_limit_mps2: float = math.inf
    servo_time_constant_s: float = 0.0
    disp_m: float = 0.0
    vel_mps: float = 0.0
    acc_mps2: float = 0.0
    target_m: float = 0.0

    def __post_init__(self) -> None:
        if not self.dt_s > 0:
            raise ValueError(f"dt_s = {self.dt_s}: must be > 0")
        for name in ("stroke_limit_m", "velocity_limit_mps", "acceleration_limit_mps2"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)}: must be > 0")
        if not self.servo_time_constant_s >= 0:
            raise ValueError(f"servo_time_constant_s = {self.servo_time_constant_s}: must be >= 0")
        tau = self.servo_time_constant_s
        self._lag = 1.0 - math.exp(-self.dt_s / tau) if tau > 0 else 1.0

    def step(self, command_m: float) -> tuple[float, float, float, bool]:
        """Advance one tick; return (disp_m, vel_mps, acc_mps2, saturated)."""
        dt = self.dt_s
        if self._lag == 1.0:
            self.target_m = command_m  # exact, not target + (command - target)
        else:
            self.target_m += (command_m - self.target_m) * self._lag
        target = max(-self.stroke_limit_m, min(self.stroke_limit_m, self.target_m))
        vel = (target - self.disp_m) / dt
        vel_lim = max(-self.velocity_limit_mps, min(self.velocity_limit_mps, vel))
        dv_max = self.acceleration_limit_mps2 * dt
        vel_lim = max(self.vel_mps - dv_max, min(self.vel_mps + dv_max, vel_lim))
        saturated = vel_lim != vel or target != self.target_m
        new_disp = target if not saturated else self.disp_m + vel_lim * dt
        new_disp = max(-self.stroke_limit_m, min(self.stroke_limit_m, new_disp))
        new_vel = (new_disp - self.disp_m) / dt
        self.acc_mps2 = (new_vel - self.vel_mps) / dt
        self.disp_m, self.vel_mps = new_disp, new_vel
        return self.disp_m, self.vel_mps, self.acc_mps2, saturated


def sequence_profile(segments: list[tuple[float, Callable[[np.ndarray], np.ndarray]]]) -> Callable:
    """Profiles one after another, each relative to where the last one ended.

    ``segments`` are (duration_s, profile(t_in_segment)) pairs. Segment i adds to the
    end value of segment i-1, so a 10 mm step followed by a sweep sweeps around
    10 mm: the post never jumps between segments. After the last segment its end
    value holds.
    """
    if not segments:
        raise ValueError("a sequence needs at least one segment")
    durations = np.array([d for d, _ in segments], dtype=float)
    if np.any(durations <= 0):
        raise ValueError(f"segment durations {durations.tolist()} must all be > 0 s")
    starts = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
    offsets = [0.0]
    for (duration, fn) in segments[:-1]:
        offsets.append(offsets[-1] + float(fn(np.array([duration]))[0]))

    def profile(t_s: np.ndarray) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segments) - 1)
        out = np.zeros_like(t)
        for i in np.unique(idx):
            sel = idx == i
            local = np.minimum(t[sel] - starts[i], durations[i])
            out[sel] = offsets[i] + segments[i][1](local)
        return out

    return profile


def fade_in(t_s: np.ndarray, duration_s: float) -> np.ndarray:
    """Raised-cosine ramp 0 -> 1 over duration_s (1 after it): a random road starts
    from rest instead of jumping to its first value (a post would hit its limits)."""
    t = np.asarray(t_s, dtype=float)
    if duration_s <= 0:
        return np.ones_like(t)
    x = np.clip(t / duration_s, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * x))
