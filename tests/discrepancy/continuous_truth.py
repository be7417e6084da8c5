"""An independent continuous-time truth for the discrepancy loop: measured-style records.

Nothing here calls the project's simulators or discretisations (no ``EffectSimulator``,
``TruthQuarterCar``, ``DiscreteQuarterCar``, ``ModalSimulator``, ``mechanical_ss``,
``circulatory_ss``, ``effect_ss``, ``physics.effects``). Only parameter VALUES are read
from ``RigParams`` and records are returned as ``MeasuredRecord``. The equations are
written out below from the paper (Eqs. 13-26, 33-37) and integrated with
``scipy.integrate.solve_ivp`` (LSODA: Adams where smooth, BDF where friction makes the
system stiff; rtol 1e-9, atol per state) on a road that is a continuous function of time
(a cubic spline through a band-limited signal on a 20 kHz grid, so r(t) and r'(t) exist at
every t). The solution is sampled at the record rate (any rate; 1 kHz and 500 Hz are used).

Model (y positive UP, absolute positions from the rig's zero with no aero load; gravity is
balanced by the spring preloads at that zero and drops out)::

    M1 y1'' = S - F_down + F_frame + F_act                       M1 = ms + m_a
    mu y2'' = T - S - F_act

    S      = ks (y2 - y1) + cs (y2' - y1') + S_eff(c, w)       suspension force, compression
                                                               positive (pushes y1 up, y2 down)
    c      = (y2 - y1) - D0/ks                                 compression from static equilibrium
    w      = y2' - y1'                                         compression rate (bump positive)
    T      = kt (r - y2) + ct (r' - y2')                       tyre force, compression positive
    F_down = D0 + F_circ + F_ground                            aero force on the sprung mass
                                                               other than m_a y1'', positive DOWN
    F_circ = c_a [0.5 y1' + b0 xi1 + b1 xi2]                   Theodorsen circulatory part
    kr xi1' = xi2,   kr xi2' = y1' - a0 xi1 - a1 xi2           wake states (companion form)

* Added mass m_a = pi/4 rho c^2 span and circulatory damping c_a = pi rho c U span
  (Eq. 13/24: L = m_a y'' + c_a C(k) y', downforce positive for upward heave). The
  m_a y1'' part is carried as inertia on the sprung mass (as the project does), and is part
  of the measured aero force: ``aero_force_N = F_down + m_a y1''``.
* C(k): Jones' two-lag approximation with the k <= 0.5 set a1 = 0.045, a2 = 0.30 (paper
  Eq. 21, the project's default "jones_low_k"); in x = kr s, kr = c / (2U):
  C = (0.5 x^2 + 0.280425 x + 0.0135) / (x^2 + 0.345 x + 0.0135)
    = 0.5 + (b1 x + b0) / (x^2 + a1 x + a0),  b1 = 0.280425 - 0.5*0.345 = 0.107925,
      b0 = 0.0135 - 0.5*0.0135 = 0.00675,  a1 = 0.345,  a0 = 0.0135,
  realised in controllable companion form in reduced time tau = t / kr (xi1 = y1' / D(x),
  xi2 = x xi1), NOT the project's diagonal lag form. C(0) = 1, C(inf) = 0.5.
* D0 = 1/2 rho U^2 c span CL (Eq. 14 with the span), positive down.
* Start: static equilibrium under D0, at rest: y1 = -D0 (1/ks + 1/kt), y2 = -D0/kt,
  wake states at 0, road r(0) = 0 (the road ramps in smoothly over ``ramp_s``).
* Linear tyre that never leaves the road (as the project's model).

Channels (CSV contract of ``analysis.measured``): ``road_m`` r(t_k); ``sprung_m`` y1 (+ the
sensor bracket's deflection with ``sensor_mode``); ``unsprung_m`` y2; ``tire_force_N`` T
(load change from the no-aero zero, compression positive, D0 included statically);
``aero_force_N`` F_down + m_a y1'' (force of the wing on the chassis, positive down, mean
included); optionally ``sprung_acc_mps2`` y1'' (chassis accelerometer) and
``actuator_force_N`` (the known force, only with ``known_force=True``). White Gaussian
sensor noise per channel (``NOISE``), seeded.

Effects (``EFFECTS``: name -> parameter defaults; each one's equation and sign is in
``_EFFECT_DOCS`` and printed by ``describe_effects()``); any subset at once. ``CATALOGUE``:
name -> ``Case(effects, kwargs, expected verdict, note)``; ``LIBRARY_ANALOGUE`` /
``expected_verdict`` say which library effect should be named for each truth effect.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Mapping, NamedTuple

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from aero_rig_nodes.analysis.measured import MeasuredRecord
from aero_rig_nodes.physics import RigParams

__all__ = ["NOISE", "EFFECTS", "LIBRARY_ANALOGUE", "expected_verdict", "JONES_A", "Signal", "iso_road",
           "chirp_road", "sine_road", "flat_road", "band_limited_force", "ContinuousQuarterCar", "simulate", "continuous_record", "Case", "CATALOGUE",
           "library_equivalent", "describe_effects", "theodorsen_jones_low_k"]

# Default white sensor noise (1 sigma, SI). Positions 5-50 um, tyre 1-3 N, aero 0.3-0.5 N are a rig
# DAQ's usual ranges; the accelerometer's is a choice (a good MEMS/ICP channel, 0.02 m/s^2 broadband).
NOISE = {"sprung_m": 50e-6, "unsprung_m": 50e-6, "tire_force_N": 3.0, "aero_force_N": 0.5,
         "sprung_acc_mps2": 0.02, "road_m": 0.0, "actuator_force_N": 0.0}

# Jones' lag coefficients, k <= 0.5 set (paper Eq. 21; aero.py's JONES_LOW_K has the same values).
JONES_A = (0.045, 0.30)

ROAD_GRID_HZ = 20000.0  # fine grid of the road / force splines (>= 10x any record rate used here)

EFFECTS: dict[str, dict[str, float]] = {
    "ground_effect_chassis": {"aero_stiffness_Npm": 400.0},
    "ground_effect_road": {"aero_stiffness_Npm": 400.0},
    "ground_effect_zero": {"aero_stiffness_Npm": 400.0},
    "damper_friction": {"friction_force_N": 40.0, "breakout_velocity_mps": 0.01},
    "frame_friction": {"friction_force_N": 30.0, "breakout_velocity_mps": 0.002},
    "frame_stiction": {"kinetic_force_N": 20.0, "static_force_N": 30.0},
    "bump_stop": {"gap_m": 0.006, "stiffness_Npm": 20000.0},
    "damper_asymmetry": {"half_difference_Nspm": 300.0},
    "spring_error": {"factor": 1.2},
    "damper_error": {"factor": 0.85},
    "sprung_mass_error": {"factor": 1.1},
    "unsprung_mass_error": {"factor": 1.15},
    "tire_stiffness_error": {"factor": 0.9},
    "tire_damping": {"damping_Nspm": 100.0},
    "cubic_spring": {"k3_Npm3": 2.0e7},
    "lift_coefficient_error": {"factor": 1.1},
    "sensor_mode": {"frequency_hz": 18.0, "damping_ratio": 0.03},
    "actuator_force": {"rms_N": 100.0, "f_lo_hz": 0.5, "f_hi_hz": 30.0},
    "damper_top_mount": {"mount_stiffness_Npm": 60000.0},
}

_EFFECT_DOCS = {
    "ground_effect_chassis": "F_down += -k_a (y1 - y1_static): ride height = chassis displacement over a flat "
                             "rig floor; k_a > 0 = more downforce as the chassis drops. Part of aero_force_N.",
    "ground_effect_road": "F_down += -k_a ((y1 - r) - (y1_static - r(0))): ride height measured to the road "
                          "under the car. Part of aero_force_N.",
    "ground_effect_zero": "F_down += -k_a y1: the same flat-floor ride height, but the downforce map referenced "
                          "to the rig's zero (no aero load), as a map measured on the car at its design height "
                          "would be: under the sag the steady downforce grows too, D = D0 / (1 - k_a (1/ks + "
                          "1/kt)), and the car starts at that equilibrium. Part of aero_force_N.",
    "damper_friction": "S += Fc tanh(w / v_b), w = y2' - y1' (compression rate): a suspension force "
                       "(compression positive) opposing compression; the library's coulomb_friction form "
                       "with v_s = v_b.",
    "frame_stiction": "the sprung mass's guide with a stick state, event by event: stuck (y1' = 0, the guide "
                      "holding whatever force keeps it so) until that force passes Fs, then sliding against "
                      "Fc sign(y1') until y1' = 0, where it sticks if the force to hold it is within Fs. "
                      "Integrated segment by segment (solve_ivp events), not smoothed.",
    "frame_friction": "force on the sprung mass (y up) -Fg tanh(y1' / v_b): the guide of the sprung mass on "
                      "the rig frame, opposing its absolute velocity. Not in any channel but the motion.",
    "bump_stop": "S += k max(c - gap, 0), c = (y2 - y1) - D0/ks: compression from static equilibrium.",
    "damper_asymmetry": "S += -d |w|: c_rebound = cs + d, c_bump = cs - d.",
    "spring_error": "ks -> factor * ks (static sag D0/ks follows: the truth starts at its own equilibrium).",
    "damper_error": "cs -> factor * cs.",
    "sprung_mass_error": "ms -> factor * ms (the wing's added mass m_a unchanged).",
    "unsprung_mass_error": "mu -> factor * mu.",
    "tire_stiffness_error": "kt -> factor * kt (static sag D0/kt follows).",
    "tire_damping": "T += ct (r' - y2'): a viscous tyre damper, part of the tyre load.",
    "cubic_spring": "S += k3 c^3, c from static equilibrium: a progressive spring (out of the library in the "
                    "brief; the library's progressive_spring since).",
    "lift_coefficient_error": "CL -> factor * CL: D0, the static sag and the mean aero force change; m_a, c_a "
                              "and C(k) (rho, U, c, span) do not (the library's downforce_error since).",
    "sensor_mode": "sprung_m reads y1 + q, q'' + 2 zeta wn q' + wn^2 q = -y1'': the displacement sensor on a "
                   "bracket with a lightly damped mode, base-excited by the chassis acceleration (not in the "
                   "library). The accelerometer stays on the chassis.",
    "actuator_force": "a force F_a(t) between the masses, positive extends the suspension: +F_a on the sprung "
                      "mass (up), -F_a on the unsprung (down); band-limited Gaussian, flat PSD f_lo..f_hi, "
                      "exactly rms_N on the grid; written as actuator_force_N only with known_force=True.",
    "damper_top_mount": "the damper on a compliant top mount (a Maxwell element): cs w is replaced by F_d, "
                        "F_d' = kb (w - F_d / cs), F_d(0) = 0 (the damper force lags w by tau = cs / kb; not in "
                        "the library).",
}

# The library effect (``physics.effects`` names, as of commit 0aebb9c) that models each truth
# effect, or None: no analogue (``expected_verdict``). The simulator never imports the library.
LIBRARY_ANALOGUE: dict[str, str | None] = {
    "ground_effect_chassis": "ground_effect", "ground_effect_road": "ground_effect_road",
    "ground_effect_zero": "ground_effect_zero", "damper_friction": "coulomb_friction", "frame_friction": "guide_friction",
    "frame_stiction": "guide_stiction", "bump_stop": "bump_stop",
    "damper_asymmetry": "damper_asymmetry", "spring_error": "spring_error", "damper_error": "damper_error",
    "sprung_mass_error": "sprung_mass_error", "unsprung_mass_error": "unsprung_mass_error",
    "tire_stiffness_error": "tire_stiffness_error", "tire_damping": "tire_damping",
    "cubic_spring": "progressive_spring", "lift_coefficient_error": "downforce_error",
    "sensor_mode": None, "damper_top_mount": None, "actuator_force": None,
}


def describe_effects() -> str:
    return "\n".join(f"{name}: {_EFFECT_DOCS[name]} defaults {EFFECTS[name]}" for name in EFFECTS)


def theodorsen_jones_low_k(k: np.ndarray | float) -> np.ndarray:
    """C(k) of paper Eq. 21 (Jones, k <= 0.5 set) at x = j k."""
    x = 1j * np.asarray(k, float)
    return (0.5 * x**2 + 0.280425 * x + 0.0135) / (x**2 + 0.345 * x + 0.0135)


# ---- continuous inputs ------------------------------------------------------------------------
class Signal:
    """A C1 function of time: value and derivative at any t (scalar fast path and arrays)."""

    def __call__(self, t: float) -> tuple[float, float]:  # scalar (value, derivative)
        raise NotImplementedError

    def values(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = np.array([self(float(ti)) for ti in np.asarray(t, float)]).reshape(-1, 2)
        return out[:, 0], out[:, 1]


class SplineSignal(Signal):
    """A cubic spline through samples on a uniform grid (value and derivative exact for the
    spline); the scalar evaluation uses plain Python floats for the integrator's speed."""

    def __init__(self, t_grid: np.ndarray, x: np.ndarray) -> None:
        self.spline = CubicSpline(t_grid, x, bc_type="clamped")  # r'(0) = 0: starts at rest
        self._t0 = float(t_grid[0])
        self._h = float(t_grid[1] - t_grid[0])
        self._n = len(t_grid) - 1
        c = self.spline.c
        self._c = [list(map(float, row)) for row in c]
        self._x = list(map(float, self.spline.x))

    def __call__(self, t: float) -> tuple[float, float]:
        i = int((t - self._t0) / self._h)
        i = 0 if i < 0 else (self._n - 1 if i >= self._n else i)
        s = t - self._x[i]
        c0, c1, c2, c3 = self._c[0][i], self._c[1][i], self._c[2][i], self._c[3][i]
        return ((c0 * s + c1) * s + c2) * s + c3, (3.0 * c0 * s + 2.0 * c1) * s + c2

    def values(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t, float)
        return self.spline(t), self.spline(t, 1)


class SineSignal(Signal):
    """A sin(2 pi f t + phi) faded in by a C2 smoothstep over ``ramp_s`` (analytic)."""

    def __init__(self, amplitude: float, freq_hz: float, ramp_s: float = 1.0, phase_rad: float = 0.0) -> None:
        self.a, self.w, self.ramp, self.phi = amplitude, 2 * math.pi * freq_hz, ramp_s, phase_rad

    def __call__(self, t: float) -> tuple[float, float]:
        g, gd = _smoothstep(t, self.ramp)
        s, c = math.sin(self.w * t + self.phi), math.cos(self.w * t + self.phi)
        return self.a * g * s, self.a * (gd * s + g * self.w * c)


class ZeroSignal(Signal):
    def __call__(self, t: float) -> tuple[float, float]:
        return 0.0, 0.0


def _smoothstep(t: float, ramp: float) -> tuple[float, float]:
    """C2 quintic 0 -> 1 over [0, ramp] and its derivative."""
    if ramp <= 0.0 or t >= ramp:
        return 1.0, 0.0
    if t <= 0.0:
        return 0.0, 0.0
    u = t / ramp
    return u**3 * (10 - 15 * u + 6 * u * u), 30 * u * u * (1 - u) ** 2 / ramp


def _smoothstep_array(t: np.ndarray, ramp: float) -> np.ndarray:
    u = np.clip(t / ramp, 0.0, 1.0) if ramp > 0 else np.ones_like(t)
    return u**3 * (10 - 15 * u + 6 * u * u)


def _grid(duration_s: float, grid_hz: float) -> np.ndarray:
    n = int(math.ceil((duration_s + 0.5) * grid_hz)) + 1
    return np.arange(n) / grid_hz


def _band_noise(n: int, fs: float, psd: Callable[[np.ndarray], np.ndarray], f_lo: float, f_hi: float,
                rng: np.random.Generator) -> np.ndarray:
    """Gaussian, periodic, strictly band-limited to [f_lo, f_hi]: one-sided PSD ``psd(f)``."""
    f = np.fft.rfftfreq(n, 1.0 / fs)
    df = fs / n
    band = (f >= f_lo) & (f <= f_hi)
    sigma = np.zeros(f.size)
    sigma[band] = 0.5 * np.sqrt(psd(f[band]) * df)  # E|X|^2 = 2 sigma^2; line power 2|X|^2 = G df
    spec = (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)) * sigma
    return np.fft.irfft(spec, n) * n


def iso_road(duration_s: float, *, road_class: str = "C", speed_mps: float = 20.0, seed: int = 1,
             band_cpm: tuple[float, float] = (0.011, 2.83), ramp_s: float = 1.0,
             grid_hz: float = ROAD_GRID_HZ) -> SplineSignal:
    """ISO 8608 random road: Gd(n) = Gd0 (n / 0.1)^-2, Gd0 = 16e-6 * 4^class (class C: 256e-6 m^3),
    at ``speed_mps`` (temporal one-sided PSD G(f) = Gd(f / V) / V), spatial band ``band_cpm``
    (the project's standard band, 0.22-56.6 Hz at 20 m/s), faded in from 0 over ``ramp_s``."""
    gd0 = 16e-6 * 4.0 ** "ABCDEFGH".index(road_class.upper())
    psd = lambda f: gd0 * (f / speed_mps / 0.1) ** -2 / speed_mps  # noqa: E731
    t = _grid(duration_s, grid_hz)
    x = _band_noise(t.size, grid_hz, psd, band_cpm[0] * speed_mps, band_cpm[1] * speed_mps,
                    np.random.default_rng([seed, 11]))
    return SplineSignal(t, x * _smoothstep_array(t, ramp_s))


def chirp_road(duration_s: float, *, f0_hz: float = 0.5, f1_hz: float = 25.0, amplitude_m: float = 0.01,
               velocity_mps: float = 0.1, ramp_s: float = 1.0, updown: bool = True,
               grid_hz: float = ROAD_GRID_HZ) -> SplineSignal:
    """A lab-style logarithmic sine sweep, amplitude min(amplitude_m, velocity_mps / (2 pi f))
    (displacement-limited low, velocity-limited high), faded in and out by ``ramp_s``.

    ``updown`` (default): f0 -> f1 -> f0, each half over half the sweep time, so the last part
    of the record (the discrepancy loop's held-out 40 %) sweeps the body and wheel-hop modes
    again; otherwise one sweep f0 -> f1 (its held-out part is all high frequency, small motion)."""
    t = _grid(duration_s, grid_hz)
    sweep = max(duration_s - 2 * ramp_s, 1.0)
    half = sweep / 2 if updown else sweep
    k = math.log(f1_hz / f0_hz) / half
    tau = np.clip(t - ramp_s, 0.0, sweep)
    up = f0_hz * np.exp(k * np.minimum(tau, half))
    phase = 2 * np.pi * f0_hz * (np.exp(k * np.minimum(tau, half)) - 1.0) / k
    if updown:
        down = np.maximum(tau - half, 0.0)
        f_inst = np.where(tau <= half, up, f0_hz * np.exp(k * (sweep - tau)))
        phase = phase + 2 * np.pi * f0_hz * (np.exp(k * half) - np.exp(k * (half - down))) / k
        end_f = f0_hz
    else:
        f_inst, end_f = up, f1_hz
    phase = phase + 2 * np.pi * end_f * np.maximum(t - ramp_s - sweep, 0.0)
    amp = np.minimum(amplitude_m, velocity_mps / (2 * np.pi * f_inst))
    env = _smoothstep_array(t, ramp_s) * _smoothstep_array(duration_s - t, ramp_s)
    return SplineSignal(t, amp * env * np.sin(phase))


def sine_road(amplitude_m: float, freq_hz: float, ramp_s: float = 1.0) -> SineSignal:
    return SineSignal(amplitude_m, freq_hz, ramp_s)


def flat_road() -> ZeroSignal:
    return ZeroSignal()


def band_limited_force(duration_s: float, *, rms_N: float, f_lo_hz: float, f_hi_hz: float, seed: int = 1,
                       ramp_s: float = 1.0, grid_hz: float = ROAD_GRID_HZ) -> SplineSignal:
    """Gaussian force with a flat PSD in [f_lo, f_hi], scaled to exactly ``rms_N`` after the fade-in."""
    t = _grid(duration_s, grid_hz)
    x = _band_noise(t.size, grid_hz, lambda f: np.ones_like(f), f_lo_hz, f_hi_hz, np.random.default_rng([seed, 23]))
    x *= rms_N / np.std(x[(t >= ramp_s) & (t <= duration_s)])
    return SplineSignal(t, x * _smoothstep_array(t, ramp_s))


# ---- the car -------------------------------------------------------------------------------------
def _effect_params(effects: Mapping[str, Mapping[str, float]] | None) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for name, values in (effects or {}).items():
        if name not in EFFECTS:
            raise ValueError(f"unknown effect {name!r} (known: {', '.join(EFFECTS)})")
        unknown = set(values or {}) - set(EFFECTS[name])
        if unknown:
            raise ValueError(f"effect {name}: unknown parameter(s) {sorted(unknown)} (known: {list(EFFECTS[name])})")
        out[name] = {**EFFECTS[name], **{k: float(v) for k, v in (values or {}).items()}}
    return out


class ContinuousQuarterCar:
    """The truth car (module docstring) with ``effects``; ``wing=False``: no aero at all."""

    def __init__(self, effects: Mapping[str, Mapping[str, float]] | None = None, *, rig: RigParams | None = None,
                 wing: bool = True) -> None:
        rig = rig or RigParams.paper()
        self.rig, self.wing = rig, wing
        self.effects = _effect_params(effects)
        e = self.effects
        qc, wg = rig.quarter_car, rig.wing
        f = lambda name: e[name]["factor"] if name in e else 1.0  # noqa: E731
        self.ms = qc.sprung_mass_kg * f("sprung_mass_error")
        self.mu = qc.unsprung_mass_kg * f("unsprung_mass_error")
        self.ks = qc.suspension_stiffness_Npm * f("spring_error")
        self.cs = qc.suspension_damping_Nspm * f("damper_error")
        self.kt = qc.tire_stiffness_Npm * f("tire_stiffness_error")
        self.ct = e["tire_damping"]["damping_Nspm"] if "tire_damping" in e else 0.0
        if wing:
            self.m_a = math.pi / 4.0 * wg.air_density_kgpm3 * wg.chord_m**2 * wg.span_m
            self.c_a = math.pi * wg.air_density_kgpm3 * wg.chord_m * wg.air_speed_mps * wg.span_m
            self.kr = wg.chord_m / (2.0 * wg.air_speed_mps)
            cl = wg.lift_coefficient * f("lift_coefficient_error")
            self.d0 = 0.5 * wg.air_density_kgpm3 * wg.air_speed_mps**2 * wg.chord_m * wg.span_m * cl
        else:
            self.m_a = self.c_a = self.d0 = 0.0
            self.kr = 1.0
        a1, a2 = JONES_A
        self.a1c, self.a0c = a1 + a2, a1 * a2                                  # denominator x^2 + a1c x + a0c
        self.b1c = (0.665 * a1 + 0.835 * a2) - 0.5 * self.a1c                   # C - 0.5 numerator
        self.b0c = a1 * a2 - 0.5 * self.a0c
        self.m1 = self.ms + self.m_a
        # static equilibrium under D0 (the no-aero zero is where gravity and preloads balance);
        # a zero-referenced ride-height map adds -k_a y1 there too: D = D0 + k_a D (1/ks + 1/kt)
        k_zero = e["ground_effect_zero"]["aero_stiffness_Npm"] if "ground_effect_zero" in e else 0.0
        self.d_static = self.d0 / (1.0 - k_zero * (1.0 / self.ks + 1.0 / self.kt))
        self.y2_static = -self.d_static / self.kt
        self.y1_static = -self.d_static * (1.0 / self.ks + 1.0 / self.kt)
        self.c_static = self.y2_static - self.y1_static  # = D / ks
        self.sensor = "sensor_mode" in e
        self.mount = "damper_top_mount" in e
        self.n_states = 6 + (2 if self.sensor else 0) + (1 if self.mount else 0)
        self._i_mount = 6 + (2 if self.sensor else 0)
        self.stick_mode = 0  # frame_stiction: 0 stuck, +1 / -1 sliding up / down (``simulate`` sets it)

    def initial_state(self, offset: tuple[float, float] | None = None) -> np.ndarray:
        x = np.zeros(self.n_states)
        x[0], x[1] = self.y1_static, self.y2_static
        if offset is not None:
            x[0] += offset[0]
            x[1] += offset[1]
        return x

    def evaluate(self, t: float, x, road: Signal, force: Signal | None):
        """(state derivative list, dict of forces) at (t, x): the one place the equations live."""
        e = self.effects
        y1, y2, v1, v2, z1, z2 = x[0], x[1], x[2], x[3], x[4], x[5]
        r, rd = road(t)
        c = (y2 - y1) - self.c_static
        w = v2 - v1
        s_eff = 0.0
        if "damper_friction" in e:
            p = e["damper_friction"]
            s_eff += p["friction_force_N"] * math.tanh(w / p["breakout_velocity_mps"])
        if "bump_stop" in e:
            p = e["bump_stop"]
            if c > p["gap_m"]:
                s_eff += p["stiffness_Npm"] * (c - p["gap_m"])
        if "damper_asymmetry" in e:
            s_eff -= e["damper_asymmetry"]["half_difference_Nspm"] * abs(w)
        if "cubic_spring" in e:
            s_eff += e["cubic_spring"]["k3_Npm3"] * c * c * c
        if self.mount:
            f_d = x[self._i_mount]
            susp = self.ks * (y2 - y1) + f_d + s_eff
        else:
            susp = self.ks * (y2 - y1) + self.cs * w + s_eff
        tyre = self.kt * (r - y2) + self.ct * (rd - v2)
        circ = self.c_a * (0.5 * v1 + self.b0c * z1 + self.b1c * z2)
        ground = 0.0
        if "ground_effect_chassis" in e:
            ground -= e["ground_effect_chassis"]["aero_stiffness_Npm"] * (y1 - self.y1_static)
        if "ground_effect_road" in e:
            ground -= e["ground_effect_road"]["aero_stiffness_Npm"] * ((y1 - r) - self.y1_static)
        if "ground_effect_zero" in e:
            ground -= e["ground_effect_zero"]["aero_stiffness_Npm"] * y1
        down = self.d0 + circ + ground
        fa = force(t)[0] if force is not None else 0.0
        free = susp - down + fa  # the sprung mass's net force but the guide's
        frame = 0.0
        if "frame_stiction" in e:  # stuck: whatever holds y1' = 0; sliding: Fc against the motion
            frame = -free if self.stick_mode == 0 else -e["frame_stiction"]["kinetic_force_N"] * self.stick_mode
        if "frame_friction" in e:
            p = e["frame_friction"]
            frame = -p["friction_force_N"] * math.tanh(v1 / p["breakout_velocity_mps"])
        acc1 = (free + frame) / self.m1
        acc2 = (tyre - susp - fa) / self.mu
        dx = [v1, v2, acc1, acc2, z2 / self.kr, (v1 - self.a0c * z1 - self.a1c * z2) / self.kr]
        sensor_q = 0.0
        if self.sensor:
            p = e["sensor_mode"]
            wn = 2 * math.pi * p["frequency_hz"]
            q, qd = x[6], x[7]
            sensor_q = q
            dx += [qd, -acc1 - 2 * p["damping_ratio"] * wn * qd - wn * wn * q]
        if self.mount:
            dx.append(e["damper_top_mount"]["mount_stiffness_Npm"] * (w - x[self._i_mount] / self.cs))
        return dx, {"road": r, "susp": susp, "tyre": tyre, "circ": circ, "ground": ground, "down": down,
                    "acc1": acc1, "acc2": acc2, "actuator": fa, "frame": frame, "sensor_q": sensor_q,
                    "free": free}

    def atol(self) -> np.ndarray:
        # positions 1e-11 m, velocities 1e-9 m/s; wake states are O(y1'/a0) and O(y1'): 1e-9
        base = [1e-11, 1e-11, 1e-9, 1e-9, 1e-9, 1e-9]
        return np.array(base + ([1e-11, 1e-9] if self.sensor else []) + ([1e-7] if self.mount else []))


class SimResult(NamedTuple):
    t: np.ndarray
    states: np.ndarray          # (N, n_states)
    signals: dict[str, np.ndarray]
    wall_s: float
    nfev: int


def simulate(car: ContinuousQuarterCar, road: Signal, t_samples: np.ndarray, *, force: Signal | None = None,
             initial_offset: tuple[float, float] | None = None, rtol: float = 1e-9,
             method: str = "LSODA", max_step: float = 2e-3) -> SimResult:
    """Integrate from t = 0 at static equilibrium (plus ``initial_offset``) and sample at ``t_samples``."""
    t_samples = np.asarray(t_samples, float)
    t0 = time.perf_counter()

    def rhs(t, x):
        return car.evaluate(t, x, road, force)[0]

    x0 = car.initial_state(initial_offset)
    if "frame_stiction" in car.effects:
        x, modes, nfev = _stick_slip_segments(car, rhs, x0, t_samples, road, force, rtol, method, max_step)
    else:
        modes = np.zeros(t_samples.size, int)
        sol = solve_ivp(rhs, (0.0, float(t_samples[-1])), x0, method=method,
                        t_eval=t_samples, rtol=rtol, atol=car.atol(), max_step=max_step)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        x, nfev = sol.y.T, int(sol.nfev)
    rows = []
    for t, xi, mode in zip(t_samples, x, modes):
        car.stick_mode = int(mode)
        rows.append(car.evaluate(float(t), xi, road, force)[1])
    car.stick_mode = 0
    signals = {k: np.array([row[k] for row in rows]) for k in rows[0]}
    return SimResult(t_samples, x, signals, time.perf_counter() - t0, nfev)


def _stick_slip_segments(car: ContinuousQuarterCar, rhs, x0: np.ndarray, t_samples: np.ndarray, road: Signal,
                         force: Signal | None, rtol: float, method: str, max_step: float
                         ) -> tuple[np.ndarray, np.ndarray, int]:
    """``frame_stiction``: one solve_ivp per stick or slide segment, each ended by its event
    (stuck: |net force| reaches Fs; sliding: y1' back to 0, where it sticks if the force to hold
    it is within Fs, else slides the other way). Starts stuck (at rest at equilibrium). Returns
    the states and the mode at each sample."""
    fs = car.effects["frame_stiction"]["static_force_N"]
    free = lambda t, x: car.evaluate(t, x, road, force)[1]["free"]  # noqa: E731

    def breaks_free(t, x):
        return abs(free(t, x)) - fs
    breaks_free.terminal, breaks_free.direction = True, 1.0

    def stops(t, x):
        return x[2]
    stops.terminal = True

    t_end, t, x = float(t_samples[-1]), 0.0, np.array(x0, float)
    out, nfev, car.stick_mode = np.zeros((t_samples.size, x0.size)), 0, 0
    modes = np.zeros(t_samples.size, int)
    while True:
        if car.stick_mode == 0:
            x[2] = 0.0
            event = breaks_free
        else:
            stops.direction = -float(car.stick_mode)
            event = stops
        keep = (t_samples >= t) & (t_samples <= t_end)
        sol = solve_ivp(rhs, (t, t_end), x, method=method, t_eval=t_samples[keep], events=event, rtol=rtol,
                        atol=car.atol(), max_step=max_step)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        nfev += int(sol.nfev)
        idx = np.flatnonzero(keep)[:len(sol.t)]  # no sample inside a short segment: none
        if idx.size:
            out[idx] = np.asarray(sol.y).T
            modes[idx] = car.stick_mode
        if sol.status != 1:  # reached the end
            car.stick_mode = 0
            return out, modes, nfev
        t, x = float(sol.t_events[0][0]), np.array(sol.y_events[0][0], float)
        if car.stick_mode == 0:
            car.stick_mode = 1 if free(t, x) > 0 else -1
        else:
            x[2] = 0.0
            net = free(t, x)
            car.stick_mode = 0 if abs(net) <= fs else (1 if net > 0 else -1)


def continuous_record(effects: Mapping[str, Mapping[str, float]] | None = None, *, duration_s: float = 20.0,
                      rate_hz: float = 1000.0, noise: Mapping[str, float] | None = None, seed: int = 1,
                      road: str | Signal = "iso_c", speed_mps: float = 20.0, with_acc: bool = False,
                      known_force: bool = False, rig: RigParams | None = None, wing: bool = True,
                      rtol: float = 1e-9) -> MeasuredRecord:
    """A measured-style record of the truth car with ``effects`` (module docstring).

    ``road``: "iso_c" (ISO 8608 class C at ``speed_mps``, seeded), "chirp" (lab sweep) or a
    ``Signal``. ``noise`` overrides ``NOISE`` per channel (0 = none). ``record.meta`` has
    "truth" (the effects dict as given), "sim_wall_s", "nfev", the road kind and the seed.
    """
    car = ContinuousQuarterCar(effects, rig=rig, wing=wing)
    n = int(round(duration_s * rate_hz))
    t = np.arange(n) / rate_hz
    if isinstance(road, Signal):
        road_sig, road_name = road, type(road).__name__
    elif road in ("iso_c", "iso_C"):
        road_sig, road_name = iso_road(duration_s, road_class="C", speed_mps=speed_mps, seed=seed), "iso_c"
    elif road == "chirp":
        road_sig, road_name = chirp_road(duration_s), "chirp"
    else:
        raise ValueError(f"road = {road!r}: 'iso_c', 'chirp' or a Signal")
    force = None
    if "actuator_force" in car.effects:
        p = car.effects["actuator_force"]
        force = band_limited_force(duration_s, rms_N=p["rms_N"], f_lo_hz=p["f_lo_hz"], f_hi_hz=p["f_hi_hz"],
                                   seed=seed)
    if known_force and force is None:
        raise ValueError("known_force=True needs the actuator_force effect")
    res = simulate(car, road_sig, t, force=force, rtol=rtol)
    sig, x = res.signals, res.states
    clean = {"road_m": sig["road"], "sprung_m": x[:, 0] + sig["sensor_q"], "unsprung_m": x[:, 1],
             "tire_force_N": sig["tyre"], "aero_force_N": sig["down"] + car.m_a * sig["acc1"]}
    if with_acc:
        clean["sprung_acc_mps2"] = sig["acc1"]
    if known_force:
        clean["actuator_force_N"] = sig["actuator"]
    if not wing:
        clean.pop("aero_force_N")
    sigma = {**NOISE, **(noise or {})}
    rng = np.random.default_rng([seed, 1000])
    channels = {}
    for name in ("road_m", "sprung_m", "unsprung_m", "tire_force_N", "aero_force_N", "sprung_acc_mps2",
                 "actuator_force_N"):  # fixed order: the same seed gives the same noise per channel
        draw = rng.standard_normal(n)
        if name in clean:
            channels[name] = clean[name] + sigma.get(name, 0.0) * draw
    meta: dict[str, Any] = {"truth": dict(effects or {}), "sim_wall_s": res.wall_s, "nfev": res.nfev,
                            "road": road_name, "seed": seed, "noise": {k: sigma[k] for k in channels if k in sigma},
                            "generator": "tests/discrepancy/continuous_truth.py"}
    return MeasuredRecord(t, channels, f"continuous_truth({', '.join(effects or {}) or 'nominal'})", meta)


# ---- the catalogue ---------------------------------------------------------------------------------
NO_EFFECT = "no significant effect"
UNEXPLAINED = "unexplained"


def expected_verdict(effects: Mapping[str, Mapping[str, float]], kwargs: Mapping[str, Any] | None = None,
                     library: set[str] | frozenset | None = None) -> str | frozenset:
    """The right verdict for a truth record against a library of effect names (None: every
    ``LIBRARY_ANALOGUE``): a known input (``actuator_force`` with ``known_force``) needs nothing;
    an effect without an analogue in ``library`` makes the record "unexplained"; otherwise the
    set of library names, or "no significant effect" when there is none."""
    kwargs = kwargs or {}
    names = set()
    for name in effects:
        if name == "actuator_force" and kwargs.get("known_force"):
            continue
        lib = LIBRARY_ANALOGUE[name]
        if lib is None or (library is not None and lib not in library):
            return UNEXPLAINED
        names.add(lib)
    return frozenset(names) if names else NO_EFFECT


@dataclass(frozen=True)
class Case:
    """A catalogue record: truth effects, ``continuous_record`` kwargs, the right verdict
    against the library of commit 0aebb9c ("no significant effect", a frozenset of library
    effect names, or "unexplained"; ``expected_verdict`` gives it for any library) and why."""

    effects: Mapping[str, Mapping[str, float]]
    kwargs: Mapping[str, Any]
    expected: str | frozenset
    note: str = ""

    def __iter__(self):  # (effects, kwargs, expected) unpacking
        return iter((self.effects, self.kwargs, self.expected))

    def record(self) -> MeasuredRecord:
        return continuous_record(self.effects, **self.kwargs)


def _fs(*names: str) -> frozenset:
    return frozenset(names)


_E = EFFECTS
_FORCE = {"known_force": True}
CATALOGUE: dict[str, Case] = {
    # nominal
    "nominal_1khz": Case({}, {}, NO_EFFECT),
    "nominal_500hz": Case({}, {"rate_hz": 500.0}, NO_EFFECT),
    "nominal_chirp": Case({}, {"road": "chirp"}, NO_EFFECT, "up-down log sweep 0.5-25-0.5 Hz"),
    "nominal_acc": Case({}, {"with_acc": True}, NO_EFFECT, "with the chassis accelerometer (0.02 m/s^2 noise)"),
    "nominal_low_noise": Case({}, {"noise": {"sprung_m": 5e-6, "unsprung_m": 5e-6, "tire_force_N": 1.0,
                                             "aero_force_N": 0.3}}, NO_EFFECT,
                              "the low end of the noise ranges: the input sampling shows most here"),
    "nominal_low_noise_500hz": Case({}, {"rate_hz": 500.0, "noise": {"sprung_m": 5e-6, "unsprung_m": 5e-6,
                                                                     "tire_force_N": 1.0, "aero_force_N": 0.3}},
                                    NO_EFFECT),
    # single effects with a library analogue
    "ground_effect_chassis": Case({"ground_effect_chassis": _E["ground_effect_chassis"]}, {}, _fs("ground_effect")),
    "ground_effect_road": Case({"ground_effect_road": _E["ground_effect_road"]}, {}, _fs("ground_effect_road")),
    "ground_effect_zero": Case({"ground_effect_zero": _E["ground_effect_zero"]}, {}, _fs("ground_effect_zero"),
                               "the ride-height map referenced to the rig's zero, under the 0.17 m sag: one "
                               "effect for the static shift (~68 N more downforce) and the dynamics"),
    "damper_friction": Case({"damper_friction": _E["damper_friction"]}, {}, _fs("coulomb_friction"),
                            "v_b = 10 mm/s"),
    "damper_friction_sharp": Case({"damper_friction": {"friction_force_N": 40.0, "breakout_velocity_mps": 0.001}},
                                  {}, _fs("coulomb_friction"), "v_b = 1 mm/s"),
    "frame_friction": Case({"frame_friction": _E["frame_friction"]}, {}, _fs("guide_friction"),
                           "friction of the sprung mass's guide, on its absolute velocity"),
    "frame_stiction": Case({"frame_stiction": _E["frame_stiction"]}, {}, _fs("guide_stiction"),
                           "the sprung mass's guide sticks at reversals: static 30 N over sliding 20 N"),
    "frame_stiction_40s": Case({"frame_stiction": _E["frame_stiction"]}, {"duration_s": 40.0},
                               _fs("guide_stiction"), "the same, 40 s at 1 kHz (the benchmark's record)"),
    "bump_stop": Case({"bump_stop": _E["bump_stop"]}, {}, _fs("bump_stop")),
    "bump_stop_500hz": Case({"bump_stop": _E["bump_stop"]}, {"rate_hz": 500.0}, _fs("bump_stop")),
    "bump_stop_chirp": Case({"bump_stop": {"gap_m": 0.003, "stiffness_Npm": 20000.0}}, {"road": "chirp"},
                            _fs("bump_stop")),
    "damper_asymmetry": Case({"damper_asymmetry": _E["damper_asymmetry"]}, {}, _fs("damper_asymmetry")),
    "spring_error": Case({"spring_error": _E["spring_error"]}, {}, _fs("spring_error")),
    "damper_error": Case({"damper_error": _E["damper_error"]}, {}, _fs("damper_error")),
    "sprung_mass_error": Case({"sprung_mass_error": _E["sprung_mass_error"]}, {}, _fs("sprung_mass_error")),
    "unsprung_mass_error": Case({"unsprung_mass_error": _E["unsprung_mass_error"]}, {}, _fs("unsprung_mass_error")),
    "tire_stiffness_error": Case({"tire_stiffness_error": _E["tire_stiffness_error"]}, {},
                                 _fs("tire_stiffness_error")),
    "tire_damping": Case({"tire_damping": _E["tire_damping"]}, {}, _fs("tire_damping")),
    "cubic_spring": Case({"cubic_spring": _E["cubic_spring"]}, {}, _fs("progressive_spring"),
                         "first outside the library; progressive_spring since"),
    "lift_coefficient_error": Case({"lift_coefficient_error": _E["lift_coefficient_error"]}, {},
                                   _fs("downforce_error"),
                                   "static only (sag, mean aero and tyre force); downforce_error since"),
    # known input
    "actuator_force_known": Case({"actuator_force": _E["actuator_force"]}, _FORCE, NO_EFFECT,
                                 "a known 100 N RMS force between the masses, in actuator_force_N"),
    "actuator_force_known+bump_stop": Case({"actuator_force": _E["actuator_force"], "bump_stop": _E["bump_stop"]},
                                           _FORCE, _fs("bump_stop")),
    "actuator_force_unknown": Case({"actuator_force": _E["actuator_force"]}, {}, UNEXPLAINED,
                                   "the same force, not in the record"),
    # two effects
    "ground_effect_chassis+bump_stop": Case({"ground_effect_chassis": {"aero_stiffness_Npm": 600.0},
                                             "bump_stop": _E["bump_stop"]}, {}, _fs("ground_effect", "bump_stop"),
                                            "the worked example's truth (20 s)"),
    "ground_effect_road+bump_stop": Case({"ground_effect_road": _E["ground_effect_road"],
                                          "bump_stop": _E["bump_stop"]}, {}, _fs("ground_effect_road", "bump_stop")),
    "damper_friction+ground_effect_chassis": Case({"damper_friction": _E["damper_friction"],
                                                   "ground_effect_chassis": _E["ground_effect_chassis"]}, {},
                                                  _fs("coulomb_friction", "ground_effect")),
    "spring_error+bump_stop": Case({"spring_error": _E["spring_error"], "bump_stop": _E["bump_stop"]}, {},
                                   _fs("spring_error", "bump_stop")),
    "lift_coefficient_error+ground_effect_chassis": Case({"lift_coefficient_error": _E["lift_coefficient_error"],
                                                          "ground_effect_chassis": _E["ground_effect_chassis"]}, {},
                                                         _fs("downforce_error", "ground_effect")),
    # no analogue in the library
    "sensor_mode": Case({"sensor_mode": _E["sensor_mode"]}, {}, UNEXPLAINED, "18 Hz bracket mode on the sprung sensor"),
    "damper_top_mount": Case({"damper_top_mount": _E["damper_top_mount"]}, {}, UNEXPLAINED,
                             "Maxwell damper, tau = cs / kb = 20 ms"),
    "sensor_mode+bump_stop": Case({"sensor_mode": _E["sensor_mode"], "bump_stop": _E["bump_stop"]}, {}, UNEXPLAINED,
                                  "a library effect plus one without analogue: the bump stop may be found, the "
                                  "residual must stay (effects found; unexplained residual remains = partial)"),
}


def library_equivalent(effects: Mapping[str, Mapping[str, float]], rig: RigParams | None = None
                       ) -> dict[str, dict[str, float]]:
    """The truth in the library's names and parameters (``LIBRARY_ANALOGUE``), for scoring what
    ``identify`` found. Parameter errors are absolute deltas from ``rig``'s nominal."""
    rig = rig or RigParams.paper()
    qc, wg = rig.quarter_car, rig.wing
    e = _effect_params(effects)
    out: dict[str, dict[str, float]] = {}
    if "ground_effect_chassis" in e:
        out["ground_effect"] = {"aero_stiffness_Npm": e["ground_effect_chassis"]["aero_stiffness_Npm"]}
    if "ground_effect_road" in e:
        out["ground_effect_road"] = {"aero_stiffness_Npm": e["ground_effect_road"]["aero_stiffness_Npm"]}
    if "ground_effect_zero" in e:
        out["ground_effect_zero"] = {"aero_stiffness_Npm": e["ground_effect_zero"]["aero_stiffness_Npm"]}
    if "damper_friction" in e:
        p = e["damper_friction"]
        out["coulomb_friction"] = {"friction_force_N": p["friction_force_N"],
                                   "smoothing_velocity_mps": p["breakout_velocity_mps"]}
    if "frame_stiction" in e:
        p = e["frame_stiction"]
        out["guide_stiction"] = {"sprung_friction_N": p["kinetic_force_N"],
                                 "breakaway_ratio": p["static_force_N"] / p["kinetic_force_N"]}
    if "frame_friction" in e:
        p = e["frame_friction"]
        out["guide_friction"] = {"sprung_friction_N": p["friction_force_N"], "unsprung_friction_N": 0.0,
                                 "smoothing_velocity_mps": p["breakout_velocity_mps"]}
    if "bump_stop" in e:
        out["bump_stop"] = {"gap_m": e["bump_stop"]["gap_m"], "stiffness_Npm": e["bump_stop"]["stiffness_Npm"]}
    if "damper_asymmetry" in e:
        out["damper_asymmetry"] = dict(e["damper_asymmetry"])
    if "tire_damping" in e:
        out["tire_damping"] = {"damping_Nspm": e["tire_damping"]["damping_Nspm"]}
    if "cubic_spring" in e:
        out["progressive_spring"] = {"cubic_stiffness_Npm3": e["cubic_spring"]["k3_Npm3"]}
    if "lift_coefficient_error" in e:
        d0 = 0.5 * wg.air_density_kgpm3 * wg.air_speed_mps**2 * wg.chord_m * wg.span_m * wg.lift_coefficient
        out["downforce_error"] = {"delta_N": (e["lift_coefficient_error"]["factor"] - 1.0) * d0}
    for name, fld, key in (("spring_error", "suspension_stiffness_Npm", "delta_Npm"),
                           ("damper_error", "suspension_damping_Nspm", "delta_Nspm"),
                           ("tire_stiffness_error", "tire_stiffness_Npm", "delta_Npm"),
                           ("sprung_mass_error", "sprung_mass_kg", "delta_kg"),
                           ("unsprung_mass_error", "unsprung_mass_kg", "delta_kg")):
        if name in e:
            out[name] = {key: (e[name]["factor"] - 1.0) * getattr(qc, fld)}
    return out


__doc__ += "\nEffects, their equations and signs (``describe_effects()``)::\n\n" + "\n".join(
    f"    {name}: {text}" for name, text in _EFFECT_DOCS.items()) + "\n"
