"""Time responses of the continuous models: step, sine, arbitrary input; step metrics; tire load.

Simulation is exact for the stated input hold: the continuous state space is
discretised with the matrix exponential (ZOH: input constant between samples,
so a road step is reproduced exactly; FOH: input linear between samples, as
``control.forced_response`` assumes) and run by ``ModalSimulator``. Outputs
at sample k are y(t_k) = C x(t_k) + D u(t_k).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .aero import TimeDomainModel, steady_downforce_N
from .errors import PhysicsError
from .modal import Hold, ModalSimulator, discretise_exact
from .params import QuarterCarParams, RigParams, WingParams
from .quarter_car import quarter_car_ss

__all__ = ["Response", "StepMetrics", "simulate", "step_response", "sine_response", "step_metrics",
           "static_tire_load_N", "tire_compression_m", "tire_load_change_N", "tire_load_N", "lift_off"]


@dataclass(frozen=True)
class Response:
    """Sampled outputs of a simulation: ``t_s`` [s] and one array per named output."""

    t_s: NDArray[np.float64]
    outputs: dict[str, NDArray[np.float64]]

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.outputs[name]


def _uniform_dt(t_s: NDArray[np.float64]) -> float:
    if t_s.ndim != 1 or t_s.size < 2:
        raise PhysicsError("time vector must be 1-D with at least 2 samples")
    dt = (t_s[-1] - t_s[0]) / (t_s.size - 1)
    if dt <= 0 or not np.allclose(np.diff(t_s), dt, rtol=1e-9, atol=1e-12):
        raise PhysicsError("time vector must be uniformly spaced and increasing")
    return float(dt)


def _input_matrix(sys: control.StateSpace, n: int, inputs: Mapping[str, ArrayLike]) -> NDArray[np.float64]:
    names = list(sys.input_labels)
    unknown = set(inputs) - set(names)
    if unknown:
        raise PhysicsError(f"unknown input(s) {sorted(unknown)}; system inputs are {names}")
    u = np.zeros((n, len(names)))
    for j, name in enumerate(names):
        if name in inputs:
            u[:, j] = np.broadcast_to(np.asarray(inputs[name], float), (n,))
    return u


def simulate(sys: control.StateSpace, t_s: ArrayLike, inputs: Mapping[str, ArrayLike], *,
             hold: Hold = "zoh", outputs: Sequence[str] | None = None,
             x0: ArrayLike | None = None) -> Response:
    """Exact response of continuous ``sys`` to named, sampled ``inputs`` on a uniform grid.

    Inputs not given are zero; a scalar input is held constant (a step).
    """
    t_s = np.asarray(t_s, float)
    dt = _uniform_dt(t_s)
    labels = list(sys.output_labels)
    wanted = labels if outputs is None else list(outputs)
    rows = [labels.index(name) for name in wanted]
    ad, b0, b1 = discretise_exact(sys.A, sys.B, dt, hold)
    c, d = np.asarray(sys.C)[rows], np.asarray(sys.D)[rows]
    sim = ModalSimulator(ad, b0, c, d, b1 if hold == "foh" else None)
    y = sim.run(_input_matrix(sys, t_s.size, inputs), x0)
    return Response(t_s, {name: y[:, i] for i, name in enumerate(wanted)})


def step_response(qc: QuarterCarParams, wing: WingParams | None = None, *,
                  model: TimeDomainModel = "jones_low_k", step_m: float = 0.010,
                  t_end_s: float = 3.0, dt_s: float = 1e-4) -> Response:
    """Response to a road step of ``step_m`` [m] at t = 0 (paper sec. 5.3: 10 mm)."""
    t = np.arange(int(round(t_end_s / dt_s)) + 1) * dt_s
    return simulate(quarter_car_ss(qc, wing, model), t, {"road_m": step_m})


def sine_response(sys: control.StateSpace, freq_hz: float, amplitude: float, t_end_s: float,
                  dt_s: float, *, input_name: str = "road_m") -> Response:
    """Response to ``amplitude * sin(2 pi f t)`` on ``input_name`` (FOH hold: smooth input)."""
    t = np.arange(int(round(t_end_s / dt_s)) + 1) * dt_s
    return simulate(sys, t, {input_name: amplitude * np.sin(2 * np.pi * freq_hz * t)}, hold="foh")


@dataclass(frozen=True)
class StepMetrics:
    """Classic step-response figures; times in s, values in the signal's unit."""

    initial: float
    final: float
    peak: float
    time_to_peak_s: float
    overshoot_pct: float
    period_between_peaks_s: float
    settling_time_s: float
    settle_band: float


def _refine_extremum(t: NDArray[np.float64], y: NDArray[np.float64], i: int) -> tuple[float, float]:
    """Parabola through samples i-1, i, i+1: sub-sample time and value of the extremum."""
    if i <= 0 or i >= y.size - 1:
        return float(t[i]), float(y[i])
    y0, y1, y2 = y[i - 1], y[i], y[i + 1]
    den = y0 - 2.0 * y1 + y2
    if den == 0.0:
        return float(t[i]), float(y1)
    off = 0.5 * (y0 - y2) / den
    dt = t[i + 1] - t[i]
    return float(t[i] + off * dt), float(y1 - 0.25 * (y0 - y2) * off)


def step_metrics(t_s: ArrayLike, y: ArrayLike, *, final: float | None = None,
                 settle_band: float = 0.02) -> StepMetrics:
    """Peak, time to peak, overshoot [%], period between the first two peaks, settling time.

    Peaks are maxima for a rising step, minima for a falling one, refined by a
    parabola through three samples. ``final`` defaults to the last sample.
    Settling is the first time after which |y - final| stays within
    ``settle_band`` * |final - initial|; NaN if not settled in the record;
    the period is NaN when fewer than two peaks are seen.
    """
    t, y = np.asarray(t_s, float), np.asarray(y, float)
    y0, yf = float(y[0]), float(y[-1] if final is None else final)
    sign = 1.0 if yf >= y0 else -1.0
    z = sign * (y - y0)
    i_pk = int(np.argmax(z))
    t_pk, z_pk = _refine_extremum(t, z, i_pk)
    span = abs(yf - y0)
    overshoot = 100.0 * (z_pk - span) / span if span > 0 else np.nan
    peaks = np.flatnonzero((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:])) + 1
    period = np.nan
    if peaks.size >= 2:
        period = _refine_extremum(t, z, int(peaks[1]))[0] - _refine_extremum(t, z, int(peaks[0]))[0]
    outside = np.flatnonzero(np.abs(y - yf) > settle_band * span)
    if outside.size == 0:
        settle = float(t[0])
    elif outside[-1] == y.size - 1:
        settle = np.nan
    else:
        settle = float(t[outside[-1] + 1])
    return StepMetrics(y0, yf, y0 + sign * z_pk, t_pk, overshoot, float(period), settle, settle_band)


def static_tire_load_N(rig: RigParams, *, with_downforce: bool = True) -> float:
    """Static tire load [N]: g (ms + mu) plus the steady downforce D0 (Eq. 14) at speed."""
    qc = rig.quarter_car
    weight = rig.gravity_mps2 * (qc.sprung_mass_kg + qc.unsprung_mass_kg)
    return weight + (steady_downforce_N(rig.wing) if with_downforce else 0.0)


def tire_compression_m(unsprung_disp_m: ArrayLike, road_m: ArrayLike) -> NDArray[np.float64]:
    """Tire compression y3 - y2 [m], positive when compressed beyond static."""
    return np.asarray(road_m, float) - np.asarray(unsprung_disp_m, float)


def tire_load_change_N(qc: QuarterCarParams, unsprung_disp_m: ArrayLike, road_m: ArrayLike) -> NDArray[np.float64]:
    """Dynamic tire load ku (y3 - y2) [N], positive = more load."""
    return qc.tire_stiffness_Npm * tire_compression_m(unsprung_disp_m, road_m)


def tire_load_N(rig: RigParams, load_change_N: ArrayLike) -> NDArray[np.float64]:
    """Total tire load [N] = static (with downforce) + dynamic change."""
    return static_tire_load_N(rig) + np.asarray(load_change_N, float)


def lift_off(rig: RigParams, load_change_N: ArrayLike) -> NDArray[np.bool_]:
    """True where the total tire load would be negative (the linear model does not let go)."""
    return tire_load_N(rig, load_change_N) < 0.0
