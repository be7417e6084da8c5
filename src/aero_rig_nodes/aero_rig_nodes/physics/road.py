"""Road-post drive signals and the post actuator: what a wheel post does to a tyre.

Just over 400 lines: the signal generators (step, sine, sweeps, ISO 8608 roads on two
correlated tracks) and the actuator model belong together (a post is both).

Profiles are functions of the tick index (t = k * dt) so a lockstep run is the same
whatever the machine speed. All displacements in m, positive up, from the rig's zero.

- step, sine, linear/log sine sweep (the phase of scipy.signal.chirp, written out: a post
  process need not load scipy.signal for a cosine) with an optional raised-cosine
  taper in and out, external drive files;
- random road after ISO 8608: displacement PSD Gd(n) = Gd(n0) (n/n0)^-2 with
  n0 = 0.1 cycle/m and Gd(n0) = 16e-6 * 4**i m^3 for class i = 0..7 (A..H, the class
  mean), synthesised as a sum of cosines at seeded random spatial frequencies (one per
  bin of a log-then-linear grid) with seeded random phases, driven at a vehicle speed
  (temporal f = n * V); ``TwoTrackRoad`` adds the right wheel track with the
  isotropic-road coherence;
- PostActuator: stroke, velocity and acceleration limits plus an optional
  first-order servo lag, like a hydraulic post under position control.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

ISO8608_CLASSES = "ABCDEFGH"
ISO8608_N0_CPM = 0.1  # reference spatial frequency, cycle/m
COHERENCE_MODELS = ("isotropic", "identical", "independent")
_ROWS_PER_CHUNK = 512  # sample times evaluated at once: bounds memory to rows x lines


def iso8608_gd0(road_class: str) -> float:
    """Gd(n0) in m^3 (class mean) for an ISO 8608 class letter A..H."""
    letter = road_class.strip().upper()
    if len(letter) != 1 or letter not in ISO8608_CLASSES:
        raise ValueError(f"road_class = {road_class!r}: must be one of {', '.join(ISO8608_CLASSES)}")
    return 16e-6 * 4.0 ** ISO8608_CLASSES.index(letter)


def iso8608_psd(n_cpm: np.ndarray, road_class: str) -> np.ndarray:
    """One-sided displacement PSD Gd(n) in m^3 (m^2 per cycle/m), waviness w = 2."""
    return iso8608_gd0(road_class) * (np.asarray(n_cpm, dtype=float) / ISO8608_N0_CPM) ** -2.0


def iso8608_band_power_m2(n_lo_cpm: np.ndarray | float, n_hi_cpm: np.ndarray | float, road_class: str) -> np.ndarray:
    """Integral of Gd(n) from n_lo to n_hi in m^2: Gd0 n0^2 (1/n_lo - 1/n_hi) for w = 2."""
    lo, hi = np.asarray(n_lo_cpm, dtype=float), np.asarray(n_hi_cpm, dtype=float)
    return iso8608_gd0(road_class) * ISO8608_N0_CPM ** 2 * (1.0 / lo - 1.0 / hi)


def road_grid_edges(n_min_cpm: float, n_max_cpm: float, n_lines: int) -> np.ndarray:
    """Bin edges (n_lines + 1, cycle/m): equal steps of u(n) = ln n + n / n_c, n_c = half the band.

    Why this grid: below n_c the steps are logarithmic, so the long waves, where an n^-2
    spectrum holds most of its power, get many lines and no single line carries much of
    the variance (on an equal grid the first line of the default band carries 38 %); above
    n_c they are linear, so the short waves are covered evenly (at most 2 (u1 - u0) n_c /
    n_lines apart). Solved for n by bisection (u is increasing), exact ends.
    """
    n_c = 0.5 * (n_max_cpm - n_min_cpm)
    u_of = lambda n: np.log(n) + n / n_c  # noqa: E731 - the grid's one formula
    target = np.linspace(u_of(n_min_cpm), u_of(n_max_cpm), n_lines + 1)[1:-1]
    lo, hi = np.full(target.size, n_min_cpm), np.full(target.size, n_max_cpm)
    for _ in range(80):  # halves the bracket to below one ulp of n
        mid = 0.5 * (lo + hi)
        below = u_of(mid) < target
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return np.concatenate([[n_min_cpm], 0.5 * (lo + hi), [n_max_cpm]])


def _road_lines(road_class: str, edges: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """(n_cpm, amplitude_m, phase_rad) of one line per bin.

    Each line sits at a random n inside its bin, drawn with density proportional to
    Gd(n) there (1/n uniform), and carries the bin's whole ISO power 2 * integral(Gd):
    the expected spectrum is Gd itself (no midpoint error), the variance is the band
    integral exactly, and no two runs of lines share a common period.
    """
    lo, hi = edges[:-1], edges[1:]
    u = rng.uniform(0.0, 1.0, lo.size)
    n = 1.0 / (1.0 / lo - u * (1.0 / lo - 1.0 / hi))
    amp = np.sqrt(2.0 * iso8608_band_power_m2(lo, hi, road_class))
    return n, amp, rng.uniform(0.0, 2 * np.pi, lo.size)


def _sum_of_cosines(t_s: np.ndarray | float, omega: np.ndarray, amp: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """sum_i amp_i cos(omega_i t + phase_i) per sample time, a fixed number of rows at a time.

    Each sample is reduced on its own row in the same order whatever the block, so any
    split of t into blocks gives the same bits, in constant memory.
    """
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    out = np.empty(t.shape)
    flat_t, flat_out = t.reshape(-1), out.reshape(-1)
    for i in range(0, flat_t.size, _ROWS_PER_CHUNK):
        rows = flat_t[i:i + _ROWS_PER_CHUNK]
        flat_out[i:i + rows.size] = (amp * np.cos(np.multiply.outer(rows, omega) + phase)).sum(axis=1)
    return out


@dataclass(frozen=True)
class RandomRoad:
    """A seeded ISO 8608 road as a sum of cosines, evaluated at any time.

    Spatial band [n_min, n_max] cycle/m cut into `n_lines` bins (``road_grid_edges``),
    one line per bin at a seeded random frequency inside it (``_road_lines``), with
    amplitude sqrt(2 * band power), so the variance equals the PSD's integral over the
    band. The random frequencies are why the road does not repeat: lines on an equal
    grid dn are all harmonics of 1/dn and the road comes back, phase-rotated, every
    1 / (dn V) seconds. The mean is removed by construction (cosines only). A pure
    function of t: any block of times gives the same values as one long call.
    """

    road_class: str
    speed_mps: float
    seed: int = 0
    n_min_cpm: float = 0.011
    n_max_cpm: float = 2.83
    n_lines: int = 1000

    def __post_init__(self) -> None:
        if not self.speed_mps > 0:
            raise ValueError(f"vehicle speed = {self.speed_mps}: must be > 0 m/s")
        if not 0 < self.n_min_cpm < self.n_max_cpm:
            raise ValueError(f"road band [{self.n_min_cpm}, {self.n_max_cpm}] cycle/m is empty")
        if not self.n_lines >= 1:
            raise ValueError(f"n_lines = {self.n_lines}: must be >= 1")
        iso8608_gd0(self.road_class)
        rng = np.random.default_rng(self.seed)
        n, amp, phase = _road_lines(self.road_class, self.edges_cpm, rng)
        object.__setattr__(self, "_n", n)
        object.__setattr__(self, "_omega", 2 * np.pi * n * self.speed_mps)
        object.__setattr__(self, "_amp", amp)
        object.__setattr__(self, "_phase", phase)

    @property
    def edges_cpm(self) -> np.ndarray:
        return road_grid_edges(self.n_min_cpm, self.n_max_cpm, self.n_lines)

    @property
    def line_frequencies_cpm(self) -> np.ndarray:
        return self._n.copy()

    def displacement(self, t_s: np.ndarray | float) -> np.ndarray:
        return _sum_of_cosines(t_s, self._omega, self._amp, self._phase)

    def variance_m2(self) -> float:
        """Variance of the synthesised road (sum of line powers)."""
        return float(0.5 * np.sum(self._amp ** 2))


def isotropic_coherence(n_cpm: np.ndarray | float, track_m: float) -> np.ndarray:
    """Left/right coherence of an isotropic road with an ISO 8608 (n^-2) spectrum.

    Dodds & Robson (1973, "The description of road surface roughness", J. Sound Vib.
    31(2) 175-183) showed typical roads behave as homogeneous, isotropic 2-D random
    surfaces; then the cross-spectrum of two parallel tracks a distance B apart follows
    from the one-track PSD alone (Kamash & Robson 1978, "The application of isotropy in
    road surface modelling", J. Sound Vib. 57(1) 89-100). For Gd ~ n^-2 the 2-D spectrum
    is ~ k^-3 and the cross-spectrum is real, G_lr = gamma G with

        gamma(n) = x K1(x),  x = 2 pi n B      (K1: modified Bessel function, 2nd kind)

    (1 for long waves, 0.5 at x = 1.26, below 0.01 for x > 6: for a 1.5 m track, wavelengths
    of 7.5 m are half coherent, those under 1.6 m independent).
    """
    from scipy.special import k1  # here: only two-track roads need it

    x = 2 * np.pi * np.asarray(n_cpm, dtype=float) * float(track_m)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return np.where(x > 0, x * k1(np.where(x > 0, x, 1.0)), 1.0)


@dataclass(frozen=True)
class TwoTrackRoad:
    """Left and right wheel tracks of one ISO 8608 road, with a left/right coherence model.

    The left track is ``RandomRoad(road_class, speed, seed, ...)`` itself. The right
    track is gamma times each left line plus sqrt(1 - gamma^2) times a line of its own
    (independent frequency in the same bin, independent phase), the two-channel
    spectral representation: both tracks have the ISO spectrum, their cross-spectrum is
    gamma G (real), so the magnitude-squared coherence over any band is gamma^2.
    ``coherence``: isotropic (``isotropic_coherence`` with ``track_m``), identical
    (gamma = 1: the right track is the left one) or independent (gamma = 0).
    """

    road_class: str
    speed_mps: float
    track_m: float
    seed: int = 0
    n_min_cpm: float = 0.011
    n_max_cpm: float = 2.83
    n_lines: int = 1000
    coherence: str = "isotropic"

    def __post_init__(self) -> None:
        if self.coherence not in COHERENCE_MODELS:
            raise ValueError(f"coherence = {self.coherence!r}: must be one of {', '.join(COHERENCE_MODELS)}")
        if self.coherence == "isotropic" and not self.track_m > 0:
            raise ValueError(f"track_m = {self.track_m}: the isotropic coherence needs a track width > 0 m")
        left = RandomRoad(self.road_class, self.speed_mps, self.seed, self.n_min_cpm, self.n_max_cpm, self.n_lines)
        n2, amp2, phase2 = _road_lines(self.road_class, left.edges_cpm, np.random.default_rng([self.seed, 1]))
        object.__setattr__(self, "left", left)
        object.__setattr__(self, "_shared_amp", left._amp * self.coherence_of(left._n))
        object.__setattr__(self, "_own_omega", 2 * np.pi * n2 * self.speed_mps)
        object.__setattr__(self, "_own_amp", amp2 * np.sqrt(1.0 - self.coherence_of(n2) ** 2))
        object.__setattr__(self, "_own_phase", phase2)

    def coherence_of(self, n_cpm: np.ndarray | float) -> np.ndarray:
        """The model's gamma(n): the cross-spectrum over the one-track PSD."""
        n = np.asarray(n_cpm, dtype=float)
        if self.coherence == "identical":
            return np.ones_like(n)
        if self.coherence == "independent":
            return np.zeros_like(n)
        return isotropic_coherence(n, self.track_m)

    def displacement(self, t_s: np.ndarray | float, track: int = 0) -> np.ndarray:
        """Track 0 (left) or 1 (right) at the times t_s [m]."""
        if track == 0 or self.coherence == "identical":
            return self.left.displacement(t_s)
        if track != 1:
            raise ValueError(f"track = {track!r}: must be 0 (left) or 1 (right)")
        own = _sum_of_cosines(t_s, self._own_omega, self._own_amp, self._own_phase)
        if self.coherence == "independent":
            return own
        return _sum_of_cosines(t_s, self.left._omega, self._shared_amp, self.left._phase) + own

    def variance_m2(self) -> float:
        return self.left.variance_m2()


def taper_window(t_s: np.ndarray, duration_s: float, taper_s: float = 0.0) -> np.ndarray:
    """1 on [0, duration_s], raised-cosine ramps of taper_s in and out, 0 outside.

    Why: a signal multiplied by it starts and ends at zero displacement and zero
    velocity (the ramp has zero slope at both ends), where a signal cut off at an
    arbitrary phase leaves the post holding (or jumping to) a non-zero value.
    """
    if taper_s < 0 or 2 * taper_s > duration_s:
        raise ValueError(f"taper_s = {taper_s}: must be >= 0 and fit twice in duration_s = {duration_s}")
    t = np.asarray(t_s, dtype=float)
    window = ((t >= 0) & (t <= duration_s)).astype(float)
    if taper_s > 0:
        window *= fade_in(t, taper_s) * fade_in(duration_s - t, taper_s)
    return window


def step_profile(t_s: np.ndarray, amplitude_m: float, start_s: float = 0.0) -> np.ndarray:
    return np.where(np.asarray(t_s) >= start_s, amplitude_m, 0.0)


def sine_profile(t_s: np.ndarray, amplitude_m: float, frequency_hz: float) -> np.ndarray:
    return amplitude_m * np.sin(2 * np.pi * frequency_hz * np.asarray(t_s))


def sweep_unit(t_s: np.ndarray, f0_hz: float, f1_hz: float, duration_s: float,
               method: str = "logarithmic") -> np.ndarray:
    """sin(phase) of a sine sweep f0 -> f1 over [0, duration_s], 0 outside (unit amplitude)."""
    if method not in ("linear", "logarithmic"):
        raise ValueError(f"sweep method = {method!r}: must be 'linear' or 'logarithmic'")
    t = np.asarray(t_s, dtype=float)
    inside = (t >= 0) & (t <= duration_s)
    out = np.zeros_like(t)
    out[inside] = np.sin(sweep_phase_rad(t[inside], f0_hz, f1_hz, duration_s, method))
    return out


def sweep_phase_rad(t_s: np.ndarray, f0_hz: float, f1_hz: float, duration_s: float,
                    method: str = "logarithmic") -> np.ndarray:
    """Phase of the sweep, 2 pi times the integral of ``sweep_frequency_hz`` from 0 (scipy.signal.chirp's)."""
    t = np.asarray(t_s, dtype=float)
    if method == "linear":
        return 2 * np.pi * (f0_hz * t + 0.5 * (f1_hz - f0_hz) / duration_s * t**2)
    if f0_hz == f1_hz:
        return 2 * np.pi * f0_hz * t
    beta = duration_s / math.log(f1_hz / f0_hz)
    return 2 * np.pi * beta * f0_hz * (np.power(f1_hz / f0_hz, t / duration_s) - 1.0)


def sweep_frequency_hz(t_s: np.ndarray, f0_hz: float, f1_hz: float, duration_s: float,
                       method: str = "logarithmic") -> np.ndarray:
    """Instantaneous frequency of ``sweep_unit`` (f0 before the start, f1 after the end)."""
    x = np.clip(np.asarray(t_s, dtype=float) / duration_s, 0.0, 1.0)
    if method == "linear":
        return f0_hz + (f1_hz - f0_hz) * x
    return f0_hz * (f1_hz / f0_hz) ** x


def sweep_profile(t_s: np.ndarray, amplitude_m: float, f0_hz: float, f1_hz: float,
                  duration_s: float, method: str = "logarithmic", taper_s: float = 0.0) -> np.ndarray:
    """Constant-amplitude sine sweep f0 -> f1 over duration_s, then zero.

    Starts at phase 0 (sine), so displacement is continuous at t = 0. ``taper_s`` > 0
    ramps the amplitude in and out (``taper_window``), so the sweep also ends at zero
    displacement and velocity instead of stopping dead at whatever phase it reached.
    """
    out = amplitude_m * sweep_unit(t_s, f0_hz, f1_hz, duration_s, method)
    if taper_s > 0:
        out = out * taper_window(t_s, duration_s, taper_s)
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
