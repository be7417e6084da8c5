"""Output-error refinement: ``scipy.optimize.least_squares`` on the full simulation of a
candidate model (within the physical bounds) over the fit segment, batched finite
differences (``physics.effects.run_batch``); the fitted model with its standard errors."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import optimize

from ...physics.effects import REGISTRY, EffectSet, run_batch
from .problem import ModelFit, Problem, SelectionRule

__all__ = ["refine"]

Progress = Callable[[str], None]


@dataclass
class _Free:
    effect: str
    param: str
    lower: float
    upper: float


def _free_params(problem: Problem, names: Sequence[str]) -> list[_Free]:
    out = []
    for name in names:
        effect = REGISTRY[name]
        bounds = effect.bounds(problem.rig)
        for p in effect.parameters:
            if p.fit:
                out.append(_Free(name, p.name, *bounds[p.name]))
    return out


def _set_from(free: list[_Free], x: NDArray[np.float64], start: EffectSet) -> EffectSet:
    values: dict[str, dict[str, float]] = {}
    for f, v in zip(free, x):
        values.setdefault(f.effect, start.params(f.effect) if f.effect in start else REGISTRY[f.effect].defaults())
        values[f.effect][f.param] = float(v)
    out = start
    for name, vals in values.items():
        full = {**REGISTRY[name].defaults(), **vals}
        out = EffectSet._ordered({**out.to_dict(), name: full})
    return out


def standard_errors(sol: optimize.OptimizeResult, span: NDArray[np.float64], dof: int,
                     inflation: float) -> NDArray[np.float64]:
    """Standard errors of the fitted parameters from the fit's Jacobian (inf if singular).

    In units of each parameter's range: a bump stop's gap (m) and rate (N/m) differ by 1e7
    in their Jacobian columns, and J^T J then lost the rate's variance to rounding."""
    try:
        scale = np.maximum(span, 1e-12)
        js = sol.jac * scale
        cov = np.linalg.pinv(js.T @ js) * np.outer(scale, scale) * (2 * sol.cost / dof) * inflation
        return np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        return np.full(span.size, np.inf)


def _at_bound(f: _Free, value: float) -> bool:
    """The fit stopped at a bound of ``f`` (a lower bound that is the effect's 'off' value is no bound)."""
    margin = SelectionRule.bound_margin * (f.upper - f.lower)
    return ((value - f.lower < margin and f.lower != REGISTRY[f.effect].defaults()[f.param])
            or f.upper - value < margin)


def refine(problem: Problem, start: EffectSet, *, window_s: float = 8.0, max_nfev: int = 20,
           progress: Progress | None = None) -> ModelFit:
    """Output-error fit of all fitted parameters of ``start``'s effects (within bounds)."""
    free = _free_params(problem, start.names)
    x0 = np.array([float(np.clip(start.params(f.effect)[f.param], f.lower, f.upper)) for f in free])
    lo, hi = np.array([f.lower for f in free]), np.array([f.upper for f in free])
    x0 = np.clip(x0, lo + 1e-6 * (hi - lo), hi - 1e-6 * (hi - lo))
    nonlinear = bool((problem.base + start).nonlinear())
    upto = problem.split if not nonlinear else min(problem.split, problem.start + int(round(window_s / problem.dt_s)))
    fit = problem.fit[:upto]
    step = 1e-4 * (hi - lo)
    substeps = problem.simulator(_set_from(free, np.minimum(2.0 * np.abs(x0), hi), start)).substeps
    cache: dict[bytes, NDArray[np.float64]] = {}

    def sims(xs: Sequence[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
        sets = [_set_from(free, x, start) for x in xs]
        models = [problem.simulator(e, substeps=substeps) for e in sets]
        problem.n_sims += len(xs)
        known = None if problem.known_forces is None else problem.known_forces[:upto]
        runs = run_batch(models, problem.road[:upto], known_forces=known)
        return [r.outputs + problem.static(e) for r, e in zip(runs, sets)]

    def resid_of(out: NDArray[np.float64]) -> NDArray[np.float64]:
        return problem.weighted_residual(out)[fit].ravel()

    def fun(x: NDArray[np.float64]) -> NDArray[np.float64]:
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = resid_of(sims([x])[0])
        return cache[key]

    def jac(x: NDArray[np.float64]) -> NDArray[np.float64]:
        r0 = fun(x)
        xs = []
        for i in range(x.size):
            xi = x.copy()
            xi[i] = x[i] + step[i] if x[i] + step[i] <= hi[i] else x[i] - step[i]
            xs.append(xi)
        outs = sims(xs)
        return np.column_stack([(resid_of(o) - r0) / (xi[i] - x[i]) for i, (o, xi) in enumerate(zip(outs, xs))])

    if progress:
        progress(f"  refining {start.names} ({len(free)} parameters, {upto * problem.dt_s:.0f} s of record)")
    sol = optimize.least_squares(fun, x0, jac=jac, bounds=(lo, hi), x_scale=np.maximum(hi - lo, 1e-12) * 0.01,
                                 max_nfev=max_nfev, method="trf")
    added = _set_from(free, sol.x, start)
    out = problem.predict(added)
    j_fit, j_hold = problem.costs(out)
    infl = problem.inflation(out)
    dof = max(fit.sum() * problem.n_noisy - len(free), 1)
    se = standard_errors(sol, hi - lo, dof, infl)
    stderr: dict[str, dict[str, float]] = {}
    for f, s in zip(free, se):
        stderr.setdefault(f.effect, {})[f.param] = float(s)
    at_bound = [f"{f.effect}.{f.param}" for f, v in zip(free, sol.x) if _at_bound(f, v)]
    return ModelFit(added, j_fit, j_hold, len(free), stderr, at_bound)
