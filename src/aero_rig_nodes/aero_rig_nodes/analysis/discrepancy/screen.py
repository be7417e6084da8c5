"""Screening the effect library (equation-error-like, SINDy-style): each effect's force
regressors on the current model's signals, pushed through the model's linear part and
fitted to the residual by linear least squares (nonlinear parameters on a grid). Cheap;
it ranks the candidates ``refine`` then fits by output error."""

from __future__ import annotations

import itertools
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ...physics.effects import MODEL_OUTPUTS, REGISTRY, Effect, EffectSet, Forces, Signals, sample_road_velocity
from ...physics.errors import ParameterError
from .problem import Problem

__all__ = ["screen", "force_matrix", "screen_points"]


def _signals(out: NDArray[np.float64], road: NDArray[np.float64], dt: float, hold: str = "zoh") -> Signals:
    """The effects' signals from outputs about the equilibrium (``predict`` minus ``static``)."""
    col = {name: out[:, i] for i, name in enumerate(MODEL_OUTPUTS)}
    rvel = sample_road_velocity(road, dt, hold)  # at the samples, as the simulator's feedthrough
    return Signals(col["sprung_disp_m"], col["unsprung_disp_m"], col["sprung_vel_mps"], col["unsprung_vel_mps"],
                   road, rvel, col["sprung_acc_mps2"], col["unsprung_acc_mps2"], col["aero_circulatory_N"], dt)


def force_matrix(forces: Forces, n: int) -> NDArray[np.float64]:
    return np.column_stack([np.broadcast_to(np.asarray(f, float), (n,)) for f in forces])


def screen_points(effect: Effect, sig: Signals) -> list[dict[str, float]]:
    """Grid points over the effect's fitted nonlinear parameters (defaults elsewhere)."""
    axes = []
    for p in effect.parameters:
        if p.fit and not p.linear:
            values = effect.screen_grid(p.name, sig)
            axes.append((p.name, np.linspace(p.lower, p.upper, 9) if values is None else np.asarray(values)))
    points = []
    for combo in itertools.product(*[v for _, v in axes]):
        points.append({name: float(v) for (name, _), v in zip(axes, combo)})
    return points or [{}]


def screen(problem: Problem, current: EffectSet, outputs: NDArray[np.float64],
           exclude: Sequence[str] = ()) -> list[dict]:
    """Linearised least-squares fit of every library effect to the current residual."""
    sim = problem.simulator(current)
    n = outputs.shape[0]
    static0 = problem.static(current)
    sig = _signals(outputs - static0, problem.road, problem.dt_s, problem.input_hold)
    fsig = Signals(*[v[problem.fit] if isinstance(v, np.ndarray) else v for v in sig])
    w0 = problem.weighted_residual(outputs)
    fit, hold = problem.fit, problem.hold
    j0_fit, j0_hold = float(np.sum(w0[fit] ** 2)), float(np.sum(w0[hold] ** 2))
    rows = []
    for name, effect in REGISTRY.items():
        if name in exclude or name in current:
            continue
        lin = [p for p in effect.parameters if p.fit and p.linear]
        best = None
        for point in screen_points(effect, fsig):
            base_p = {**effect.defaults(), **point, **{p.name: 0.0 for p in lin}}
            regs, shifts = [], []
            if lin:
                for p in lin:
                    regs.append(force_matrix(effect.force(sig, {**base_p, p.name: 1.0}), n))
                    shifts.append(_static_slope(problem, current, name, base_p, p))
            else:
                regs.append(force_matrix(effect.force(sig, base_p), n))
                shifts.append(np.zeros(len(problem.cols)))
            sens = [(sim.force_response(f)[:, problem.cols] + dz) / problem.sigma for f, dz in zip(regs, shifts)]
            # zero-unknown channels: the response shifts are absorbed by re-estimating their fit-segment mean
            cols = [np.where(problem.offset, s - s[fit].mean(axis=0), s) for s in sens]
            if lin:
                a = np.column_stack([c[fit].ravel() for c in cols])
                theta, *_ = np.linalg.lstsq(a, w0[fit].ravel(), rcond=None)
            else:
                theta = np.array([1.0])
            bounds = effect.bounds(problem.rig)
            for i, p in enumerate(lin):
                theta[i] = float(np.clip(theta[i], *bounds[p.name]))
            model = sum(t * c for t, c in zip(theta, cols))
            j_fit = float(np.sum((w0[fit] - model[fit]) ** 2))
            j_hold = float(np.sum((w0[hold] - model[hold]) ** 2))
            if best is None or j_fit < best["j_fit"]:
                params = {**point, **{p.name: float(t) for p, t in zip(lin, theta)}}
                best = {"name": name, "params": params, "j_fit": j_fit, "j_hold": j_hold,
                        "gain_fit": j0_fit - j_fit, "gain_hold": j0_hold - j_hold}
        if best is not None:
            best["gain_hold_fraction"] = best["gain_hold"] / max(j0_hold - problem.n_hold, 1e-9)
            rows.append(best)
    return sorted(rows, key=lambda r: -r["gain_hold"])


def _static_slope(problem: Problem, current: EffectSet, name: str, base_p: Mapping[str, float], p) -> NDArray:
    """d(equilibrium)/d(parameter) on the measured channels: a spring rate or downforce error
    moves the static sag, which the contract's zero makes visible (a finite difference)."""
    h = p.scale
    lo, hi = REGISTRY[name].bounds(problem.rig)[p.name]
    h = h if base_p[p.name] + h <= hi else -h
    try:
        moved = problem.static(current.with_effect(name, {**base_p, p.name: base_p[p.name] + h}))
    except ParameterError:
        return np.zeros(len(problem.cols))
    return (moved - problem.static(current))[problem.cols] / h
