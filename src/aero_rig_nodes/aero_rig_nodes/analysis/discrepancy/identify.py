"""Trace a residual to the effects the model lacks: screen, refine, select.

1. **Baseline**: simulate the nominal model (``physics.effects.EffectSimulator``) with the
   record's aero loop (``AERO_LOOPS``: Theodorsen closed continuously, or the rig graph's
   sampled loop, or no wing) on the measured road; residual per channel, weighted
   by each channel's sensor noise (``residual.noise_sigma``), a constant offset per
   channel (sensor zero) fitted on the fit segment. Cost J = sum (r / sigma)^2.
2. **Screen** (equation-error-like, SINDy-style): for every library effect, its force
   regressors are evaluated on the current model's signals, pushed through the
   model's linear part (``force_response``) and fitted to the residual by linear least
   squares (nonlinear parameters such as a bump-stop gap or a lag on a grid). Cheap.
3. **Refine** the best few by output error: ``scipy.optimize.least_squares`` on the
   full simulation (within the physical bounds) over the fit segment.
4. **Pairs**: pairs of the top singles and the best single plus the best re-screened
   additions, refined jointly.
5. **Select** on the held-out segment (the last ``1 - fit_fraction`` of the record).

Selection rule (``SelectionRule``): the residual is *noise-like* when its held-out
excess ratio X = J / (N n_channels) - 1 <= ``noise_excess`` (RMS within ~2.5 % of the
noise). A model M is accepted over its parent P (nominal, or the single inside a
pair) only if on the held-out segment (a) dJ = J(P) - J(M) exceeds the 99.9 % chi-square
quantile for the added parameters times the residual's autocorrelation inflation
N / N_eff (a likelihood-ratio test that does not take correlated residuals for
independent samples), (b) dJ is at least ``min_gain`` of P's excess (practical
significance; ``min_gain_unexplained`` when M's own residual is still not noise-like),
(c) no fitted parameter sits on a bound and every fitted parameter is
``min_t`` standard errors from zero. The smallest accepted model wins; a larger one only
if it is accepted over it. Effects are *claimed* only when the selected model removes
at least ``claim_fraction`` of the baseline's held-out excess; otherwise the answer is
"unexplained residual" with its signature. BIC (J + k ln N_eff, fit segment) is reported.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import optimize, stats

from ...physics.effects import (FORCE_FIELDS, INPUT_HOLDS, MODEL_OUTPUTS, REGISTRY, Effect, EffectSet, EffectSimulator,
                                Forces, Signals, run_batch, sample_road_velocity, static_outputs)
from ...physics.errors import ParameterError, PhysicsError
from ...physics.effects.parameter_errors import ParameterErrorEffect
from ...physics.aero import steady_downforce_N
from ...physics.params import RigParams
from ..measured import KNOWN_FORCES, MeasuredDataError, MeasuredRecord
from .residual import ChannelResidual, analyse_channel, autocorrelation, noise_sigma

__all__ = ["Channel", "CHANNELS", "AERO_LOOPS", "SelectionRule", "ModelFit", "Identification", "Problem",
           "identify"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Channel:
    """A measured channel and the model output it is compared with."""

    name: str
    column: str     # MeasuredRecord channel
    output: str     # MODEL_OUTPUTS name
    unit: str


CHANNELS = (Channel("sprung", "sprung_m", "sprung_disp_m", "m"),
            Channel("unsprung", "unsprung_m", "unsprung_disp_m", "m"),
            Channel("tire_load", "tire_force_N", "tire_load_change_N", "N"),
            Channel("aero_force", "aero_force_N", "aero_force_N", "N"),
            Channel("sprung_acc", "sprung_acc_mps2", "sprung_acc_mps2", "m/s^2"))


# How the record's aero force came about -> the simulator's aero mode. ``sampled``: the rig's
# node graph (the loader's force over a tick from the heave velocity at its start, through the
# discrete Theodorsen filter; ``physics.loop``), what ``analysis.from_bag`` records in
# ``meta["aero_loop"]``; ``continuous``: force from the heave velocity at every instant (a
# DAQ record unless told otherwise); ``none``: no wing (a bag recorded with aero off).
AERO_LOOPS = {"continuous": "internal", "sampled": "sampled", "none": "none"}
# Relative precision of the simulated outputs: the floor of a channel's noise sigma.
NUMERICAL_PRECISION = 1e-9


@dataclass(frozen=True)
class SelectionRule:
    """The numbers of the selection rule (module docstring)."""

    noise_excess: float = 0.05
    significance: float = 1e-3
    min_gain: float = 0.10
    min_gain_unexplained: float = 0.5  # ... when the model's own residual is still not noise-like
    claim_fraction: float = 0.9
    min_t: float = 3.0
    bound_margin: float = 0.005   # fraction of the range that counts as "on the bound"
    max_effects: int = 2


@dataclass
class ModelFit:
    """One candidate model: the effects added to the nominal, its costs and evidence."""

    added: EffectSet
    j_fit: float
    j_hold: float
    n_params: int
    stderr: dict[str, dict[str, float]] = field(default_factory=dict)
    at_bound: list[str] = field(default_factory=list)
    stage: str = "refined"
    notes: list[str] = field(default_factory=list)

    @property
    def names(self) -> tuple[str, ...]:
        return self.added.names


@dataclass
class Identification:
    """Everything ``identify`` found (``report.py`` turns it into text, JSON and YAML)."""

    problem: "Problem"
    status: str
    baseline: ModelFit
    selected: ModelFit
    screen: list[dict]
    candidates: list[ModelFit]
    decisions: list[str]
    baseline_residuals: dict[str, ChannelResidual]
    final_residuals: dict[str, ChannelResidual]
    rule: SelectionRule


# The fit and the held-out parts need enough samples for a noise estimate and a fair score.
MIN_SEGMENT_SAMPLES = 500


class Problem:
    """The record, the nominal model and the cost: fit and held-out segments, weights."""

    def __init__(self, record: MeasuredRecord, rig: RigParams, base: EffectSet | None = None, *,
                 fit_fraction: float = 0.6, warmup_s: float = 1.0, channels: Sequence[str] | None = None,
                 aero_loop: str | None = None, input_hold: str | None = None,
                 zero_unknown: Sequence[str] | None = None) -> None:
        self.record, self.base = record, base or EffectSet()
        self.dt_s = record.dt_s
        self.aero_loop = _aero_loop(record, aero_loop)
        self.input_hold = _input_hold(record, self.aero_loop, input_hold)
        if record.has("speed_mps"):  # the air speed the wing saw (mean; the model is LTI)
            rig = rig.replace(wing=dataclasses.replace(rig.wing, air_speed_mps=float(np.mean(record["speed_mps"]))))
        self.rig = rig
        self.road = np.asarray(record["road_m"], float)
        self.channels = [c for c in CHANNELS if record.has(c.column) and (channels is None or c.name in channels)]
        self.y = np.column_stack([record[c.column] for c in self.channels])
        self.cols = [MODEL_OUTPUTS.index(c.output) for c in self.channels]
        self.known_forces = _known_forces(record)  # (N, 5) or None: inputs, not effects
        self.zero_unknown = _zero_unknown(record, zero_unknown)
        # Channels whose zero is not the contract's: a constant offset is fitted for them only.
        self.offset = np.array([c.column in self.zero_unknown for c in self.channels])
        n = self.road.size
        start = min(int(round(warmup_s / self.dt_s)), n // 4)
        split = start + int(round(fit_fraction * (n - start)))
        self.fit = np.zeros(n, bool)
        self.hold = np.zeros(n, bool)
        n_fit, n_hold = split - start, n - split
        if min(n_fit, n_hold) < MIN_SEGMENT_SAMPLES:
            need_s = (start + MIN_SEGMENT_SAMPLES / min(fit_fraction, 1 - fit_fraction)) * self.dt_s
            raise MeasuredDataError(
                f"{record.source}: too short for the discrepancy loop: {n} samples give {n_fit} to fit and "
                f"{n_hold} held out; each needs at least {MIN_SEGMENT_SAMPLES} (record at least {need_s:.2g} s "
                f"at {1 / self.dt_s:.0f} Hz)")
        self.fit[start:split], self.hold[split:] = True, True
        self.split, self.start = split, start
        self.sigma = np.ones(len(self.channels))
        self.noise_free = np.zeros(len(self.channels), bool)  # sigma at the numerical floor (set by identify)
        self.n_sims = 0

    # ---- model evaluation ----------------------------------------------------------------
    def simulator(self, added: EffectSet, substeps: int | None = None) -> EffectSimulator:
        loop = self.aero_loop
        return EffectSimulator(self.rig, self.base + added, self.dt_s, substeps=substeps, aero=AERO_LOOPS[loop["loop"]],
                               discretisation=loop.get("discretisation", "tustin"),
                               prewarp_hz=loop.get("prewarp_hz"), input_hold=self.input_hold)

    def static(self, added: EffectSet) -> NDArray[np.float64]:
        """The model's static equilibrium from the contract's zero (``static_outputs``)."""
        return static_outputs(self.rig, self.base + added, AERO_LOOPS[self.aero_loop["loop"]])

    def predict(self, added: EffectSet, upto: int | None = None) -> NDArray[np.float64]:
        """The model's outputs from the contract's zero: the dynamics plus the equilibrium."""
        self.n_sims += 1
        known = None if self.known_forces is None else self.known_forces[:upto]
        return self.simulator(added).run(self.road[:upto], known_forces=known).outputs + self.static(added)

    def weighted_residual(self, outputs: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N', nc) residual / sigma (N' = len(outputs)); the fit-segment mean is removed
        only on the zero-unknown channels (the others' zero is the contract's: data)."""
        n = outputs.shape[0]
        r = self.y[:n] - outputs[:, self.cols]
        if self.offset.any():
            fit = self.fit[:n]
            r[:, self.offset] -= r[fit][:, self.offset].mean(axis=0)
        return r / self.sigma

    def costs(self, outputs: NDArray[np.float64]) -> tuple[float, float]:
        w = self.weighted_residual(outputs)
        return float(np.sum(w[self.fit] ** 2)), float(np.sum(w[self.hold] ** 2))

    @property
    def n_noisy(self) -> int:
        """Channels whose residual is expected to be unit-variance noise: those with sensor
        noise (a noise-free channel reproduced to rounding adds ~0 to J, not 1 per sample)."""
        return int(np.count_nonzero(~self.noise_free)) or len(self.channels)

    @property
    def n_fit(self) -> int:
        return int(self.fit.sum()) * self.n_noisy

    @property
    def n_hold(self) -> int:
        return int(self.hold.sum()) * self.n_noisy

    def excess(self, j_hold: float) -> float:
        return j_hold / self.n_hold - 1.0

    def inflation(self, outputs: NDArray[np.float64], lags: int = 50) -> float:
        """N / N_eff of the held-out weighted residual (Bartlett: 1 + 2 sum rho_k), >= 1."""
        w = self.weighted_residual(outputs)[self.hold]
        infl = [1.0 + 2.0 * float(np.sum(autocorrelation(w[:, i], lags))) for i in range(w.shape[1])]
        return max(1.0, float(np.average(infl, weights=np.sum(w**2, axis=0) + 1e-12)))


def _input_hold(record: MeasuredRecord, loop: Mapping, override: str | None) -> str:
    """The road between samples: ``override`` (the CLI's ``--input-hold``), else the record's
    ``meta["input_hold"]`` (a rig bag says ``zoh``: its posts hold each tick), else ``zoh``
    for the rig's sampled loop and ``cubic`` for a DAQ record (samples of a continuous road,
    through which a cubic interpolates to O(dt^4); ``foh``, straight lines, is O(dt^2) and at
    500 Hz with 5 um noise its error alone reached X = 0.05)."""
    hold = override or (record.meta or {}).get("input_hold") or ("zoh" if loop["loop"] == "sampled" else "cubic")
    if hold not in INPUT_HOLDS:
        raise ValueError(f"input hold {hold!r}: must be one of {', '.join(INPUT_HOLDS)}")
    if hold != "zoh" and loop["loop"] == "sampled":
        raise ValueError(f"input hold {hold!r} with the sampled aero loop: the rig's posts hold each tick's road")
    return str(hold)


def _known_forces(record: MeasuredRecord) -> NDArray[np.float64] | None:
    """The record's known force inputs (``measured.KNOWN_FORCES``) as simulator force inputs."""
    present = [(col, field) for col, field in KNOWN_FORCES.items() if record.has(col)]
    if not present:
        return None
    out = np.zeros((len(record), len(FORCE_FIELDS)))
    for col, field in present:
        out[:, FORCE_FIELDS.index(field)] = record[col]
    return out


def _zero_unknown(record: MeasuredRecord, given: Sequence[str] | None) -> tuple[str, ...]:
    """Record columns whose zero is not the contract's (the CLI's ``--zero-unknown``, else
    ``meta["zero_unknown"]``): only these get a fitted constant offset."""
    names = tuple(given if given is not None else (record.meta or {}).get("zero_unknown", ()))
    known = [c.column for c in CHANNELS]
    bad = [n for n in names if n not in known]
    if bad:
        raise ValueError(f"zero-unknown channel(s) {', '.join(bad)}: must be among {', '.join(known)}")
    return names


def _aero_loop(record: MeasuredRecord, override: str | None) -> dict:
    """The aero loop to simulate: ``override`` (e.g. the CLI's ``--aero-loop``), else the
    record's ``meta["aero_loop"]`` (a rig bag says ``sampled``), else ``continuous``.

    A sampled loop runs at the record's rate (its filter is sampled at ``dt``), so a
    ``meta["rate_hz"]`` that differs from it (a resampled record) is an error; the
    filter's ``discretisation`` / ``prewarp_hz`` come from ``meta["aero_discretisation"]`` /
    ``meta["aero_prewarp_hz"]`` (default: the aero node's, Tustin without pre-warp).
    """
    meta = record.meta or {}
    loop = override or str(meta.get("aero_loop", "continuous"))
    if loop not in AERO_LOOPS:
        raise ValueError(f"aero loop {loop!r}: must be one of {', '.join(AERO_LOOPS)}")
    out: dict = {"loop": loop}
    if loop == "sampled":
        rate = float(meta.get("rate_hz", record.rate_hz))
        if not math.isclose(rate, record.rate_hz, rel_tol=1e-6):
            raise ValueError(f"{record.source or 'record'}: the aero loop ran at {rate:g} Hz but the record is "
                             f"at {record.rate_hz:g} Hz; a sampled loop is simulated at the record's own rate")
        prewarp = meta.get("aero_prewarp_hz")
        out.update(rate_hz=rate, discretisation=str(meta.get("aero_discretisation", "tustin")),
                   prewarp_hz=float(prewarp) if prewarp else None)
    return out


# ---- screening ---------------------------------------------------------------------------------
def _signals(out: NDArray[np.float64], road: NDArray[np.float64], dt: float, hold: str = "zoh") -> Signals:
    """The effects' signals from outputs about the equilibrium (``predict`` minus ``static``)."""
    col = {name: out[:, i] for i, name in enumerate(MODEL_OUTPUTS)}
    rvel = sample_road_velocity(road, dt, hold)  # at the samples, as the simulator's feedthrough
    return Signals(col["sprung_disp_m"], col["unsprung_disp_m"], col["sprung_vel_mps"], col["unsprung_vel_mps"],
                   road, rvel, col["sprung_acc_mps2"], col["unsprung_acc_mps2"], col["aero_circulatory_N"], dt)


def _force_matrix(forces: Forces, n: int) -> NDArray[np.float64]:
    return np.column_stack([np.broadcast_to(np.asarray(f, float), (n,)) for f in forces])


def _grid(effect: Effect, sig: Signals) -> list[dict[str, float]]:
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
        for point in _grid(effect, fsig):
            base_p = {**effect.defaults(), **point, **{p.name: 0.0 for p in lin}}
            regs, shifts = [], []
            if lin:
                for p in lin:
                    regs.append(_force_matrix(effect.force(sig, {**base_p, p.name: 1.0}), n))
                    shifts.append(_static_slope(problem, current, name, base_p, p))
            else:
                regs.append(_force_matrix(effect.force(sig, base_p), n))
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


# ---- output-error refinement ----------------------------------------------------------------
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
    stderr: dict[str, dict[str, float]] = {}
    try:
        # In units of each parameter's range: a bump stop's gap (m) and rate (N/m) differ by
        # 1e7 in their Jacobian columns, and J^T J then lost the rate's variance to rounding.
        scale = np.maximum(hi - lo, 1e-12)
        js = sol.jac * scale
        cov = np.linalg.pinv(js.T @ js) * np.outer(scale, scale) * (2 * sol.cost / dof) * infl
        se = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        se = np.full(len(free), np.inf)
    at_bound = []
    for f, v, s in zip(free, sol.x, se):
        stderr.setdefault(f.effect, {})[f.param] = float(s)
        margin = SelectionRule.bound_margin * (f.upper - f.lower)
        if (v - f.lower < margin and f.lower != REGISTRY[f.effect].defaults()[f.param]) or f.upper - v < margin:
            at_bound.append(f"{f.effect}.{f.param}")
    return ModelFit(added, j_fit, j_hold, len(free), stderr, at_bound)


# ---- selection ---------------------------------------------------------------------------------
def _t_ok(model: ModelFit, rule: SelectionRule) -> tuple[bool, str]:
    for name in model.names:
        effect = REGISTRY[name]
        values = model.added.params(name)
        for p in effect.parameters:
            if not (p.fit and p.linear):
                continue
            se = model.stderr.get(name, {}).get(p.name, math.inf)
            if not abs(values[p.name] - p.default) >= rule.min_t * se:
                return False, f"{name}.{p.name} = {values[p.name]:.4g} within {rule.min_t:g} s.e. ({se:.3g}) of 0"
    return True, ""


def accept(problem: Problem, model: ModelFit, parent: ModelFit, infl: float, rule: SelectionRule) -> tuple[bool, str]:
    """The acceptance tests of the selection rule (module docstring), with the reason."""
    dk = model.n_params - parent.n_params
    gain = parent.j_hold - model.j_hold
    need = infl * stats.chi2.isf(rule.significance, max(dk, 1))
    excess = max(parent.j_hold - problem.n_hold, 0.0)
    if gain <= need:
        return False, f"held-out gain {gain:.4g} below the significance threshold {need:.4g}"
    if gain < rule.min_gain * excess:
        return False, (f"held-out gain {gain:.4g} is {gain / excess:.1%} of the parent's excess "
                       f"(< {rule.min_gain:.0%})")
    if problem.excess(model.j_hold) > rule.noise_excess and gain < rule.min_gain_unexplained * excess:
        # Something outside the library remains: a term that only nibbles at it (a small ride-height
        # stiffness soaking up part of a sensor mode) is not evidence of that term.
        return False, (f"held-out gain {gain:.4g} is {gain / excess:.1%} of the parent's excess and the residual "
                       f"is not noise-like (X = {problem.excess(model.j_hold):.3g}): needs "
                       f">= {rule.min_gain_unexplained:.0%}")
    if model.at_bound:
        return False, f"parameter on its bound: {', '.join(model.at_bound)}"
    ok, why = _t_ok(model, rule)
    return (True, "accepted") if ok else (False, why)


def identify(record: MeasuredRecord, rig: RigParams, base: EffectSet | None = None, *,
             fit_fraction: float = 0.6, warmup_s: float = 1.0, rule: SelectionRule | None = None,
             n_refine: int = 4, library: Sequence[str] | None = None, progress: Progress | None = None,
             aero_loop: str | None = None, input_hold: str | None = None,
             zero_unknown: Sequence[str] | None = None) -> Identification:
    """Run the whole loop on one record (see the module docstring).

    ``aero_loop`` (``AERO_LOOPS``) overrides the record's ``meta["aero_loop"]``; every
    model, nominal and candidate, is simulated with that loop. ``input_hold`` (``zoh`` |
    ``foh``) overrides how the road is taken between samples (a rig bag's posts hold it,
    a DAQ record's road is continuous); ``zero_unknown``: record columns whose zero is not
    the contract's (a constant offset is fitted for those alone).
    """
    rule = rule or SelectionRule()
    say = progress or (lambda _msg: None)
    problem = Problem(record, rig, base, fit_fraction=fit_fraction, warmup_s=warmup_s, aero_loop=aero_loop,
                      input_hold=input_hold, zero_unknown=zero_unknown)
    exclude = [n for n in REGISTRY if (library is not None and n not in library) or n in problem.base]
    say(f"baseline: nominal model on {len(record)} samples at {record.rate_hz:.0f} Hz, "
        f"channels {', '.join(c.name for c in problem.channels)}, {describe_aero_loop(problem.aero_loop)}, "
        f"{describe_input(problem)}")
    out0 = problem.predict(EffectSet())
    r0 = problem.y - out0[:, problem.cols]
    raw = np.array([noise_sigma(r0[problem.start:, i], record.rate_hz) for i in range(r0.shape[1])])
    # A channel without sensor noise (a simulated rig's bag) that the nominal reproduces to rounding
    # would get a sigma of rounding error; the model's numerical precision is the floor.
    spread = np.std(problem.y[problem.start:], axis=0)
    floor = NUMERICAL_PRECISION * np.where(spread > 0, spread, 1.0)
    problem.sigma = np.maximum(raw, floor)
    problem.noise_free = raw < floor
    j_fit, j_hold = problem.costs(out0)
    baseline = ModelFit(EffectSet(), j_fit, j_hold, 0, stage="nominal")
    infl0 = problem.inflation(out0)
    decisions = [f"baseline held-out excess ratio X = {problem.excess(j_hold):.4g} "
                 f"(noise-like if <= {rule.noise_excess:g}); residual inflation N/N_eff = {infl0:.3g}"]
    if problem.noise_free.any():
        decisions.append(f"no sensor noise above the model's numerical precision on "
                         f"{', '.join(c.name for c, low in zip(problem.channels, problem.noise_free) if low)}: "
                         f"sigma set to {NUMERICAL_PRECISION:g} of the channel's spread, the channel "
                         "not counted in the noise-only expectation of J")
    candidates: list[ModelFit] = []
    rows: list[dict] = []
    selected = baseline
    if problem.excess(j_hold) <= rule.noise_excess:
        status = "no significant effect"
        decisions.append("baseline residual is noise-like: no effect is looked for")
    else:
        say("screening the effect library (linearised least squares)")
        rows = screen(problem, EffectSet(), out0, exclude)
        singles = []
        for row in [r for r in rows if r["gain_hold"] > 0][:n_refine]:
            start = EffectSet().with_effect(row["name"], {**REGISTRY[row["name"]].defaults(), **row["params"]})
            if start:  # a screen fit clipped to the neutral value adds nothing
                fitted = _refine_or_reject(problem, start, decisions, say)
                if fitted is not None:
                    singles.append(fitted)
        singles.sort(key=lambda m: m.j_hold)
        candidates += singles
        accepted = []
        for m in singles:
            ok, why = accept(problem, m, baseline, infl0, rule)
            m.notes.append(f"vs nominal: {why}")
            if ok:
                accepted.append(m)
        best_single = accepted[0] if accepted else None
        pairs: list[ModelFit] = []
        if rule.max_effects >= 2 and (best_single is None or problem.excess(best_single.j_hold) > rule.noise_excess):
            say("looking for a second effect")
            starts: list[EffectSet] = []
            for a, b in itertools.combinations(singles[:2], 2):
                starts.append(a.added + b.added)
            if best_single is not None:
                out1 = problem.predict(best_single.added)
                for row in [r for r in screen(problem, best_single.added, out1, exclude) if r["gain_hold"] > 0][:2]:
                    s = best_single.added.with_effect(row["name"], {**REGISTRY[row["name"]].defaults(), **row["params"]})
                    if len(s) == 2 and all(set(s.names) != set(x.names) for x in starts):
                        starts.append(s)
            for s in starts:
                fitted = _refine_or_reject(problem, s, decisions, say)
                if fitted is not None:
                    pairs.append(fitted)
            # A pair must beat each of its effects alone: refine the singles not refined yet
            # (a parameter error only rides along if the effect alone fails against the pair).
            for m in pairs:
                for name in m.names:
                    if not any(c.names == (name,) for c in singles):
                        alone = _refine_or_reject(problem, EffectSet().with_effect(name, m.added.params(name)),
                                                  decisions, say)
                        if alone is not None:
                            alone.notes.append("vs nominal: " + accept(problem, alone, baseline, infl0, rule)[1])
                            singles.append(alone)
                            candidates.append(alone)
            candidates += pairs
        selected = best_single or baseline
        for m in sorted(pairs, key=lambda m: m.j_hold):
            parents = [c for c in singles if set(c.names) < set(m.names)]
            verdicts = [accept(problem, m, p, problem.inflation(problem.predict(p.added)), rule) for p in parents]
            m.notes += [f"vs {p.names[0]}: {why}" for p, (_, why) in zip(parents, verdicts)]
            complete = len(parents) == len(m.names)  # tested against every one of its effects alone
            if complete and all(ok for ok, _ in verdicts) and (selected is baseline or m.j_hold < selected.j_hold):
                selected = m
                break
        gain = baseline.j_hold - selected.j_hold
        excess0 = baseline.j_hold - problem.n_hold
        frac = gain / excess0 if excess0 > 0 else 0.0
        if selected is baseline:
            status = "unexplained residual"
            decisions.append("no candidate passes the acceptance tests")
        elif frac < rule.claim_fraction:
            decisions.append(f"best model {selected.names} removes only {frac:.1%} of the baseline's held-out "
                             f"excess (< {rule.claim_fraction:.0%}): nothing is claimed")
            selected, status = baseline, "unexplained residual"
        elif problem.excess(selected.j_hold) > rule.noise_excess:
            status = "effects found; unexplained residual remains"
            decisions.append(f"{selected.names} remove {frac:.1%} of the held-out excess; X = "
                             f"{problem.excess(selected.j_hold):.4g} remains")
        else:
            status = "effects found"
            decisions.append(f"{selected.names} remove {frac:.1%} of the held-out excess; the residual is noise-like")
    out_final = problem.predict(selected.added) if selected is not baseline else out0
    return Identification(problem, status, baseline, selected, rows, candidates, decisions,
                          _residuals(problem, out0), _residuals(problem, out_final), rule)


def _refine_or_reject(problem: Problem, start: EffectSet, decisions: list[str], say: Progress) -> ModelFit | None:
    """``refine``, or None with a decision line when the candidate cannot be a physical car
    (a corrected parameter beyond its limit): one bad candidate never ends the analysis."""
    try:
        return refine(problem, start, progress=say)
    except (ParameterError, PhysicsError, np.linalg.LinAlgError) as err:
        decisions.append(f"candidate {start.names} rejected: {err}")
        return None


def describe_input(problem: Problem) -> str:
    """How the road was taken between samples, and where the channels' zero came from."""
    hold = {"foh": "road joined by straight lines between samples (first-order hold: samples of a continuous road)",
            "cubic": "road through its samples by cubic segments (samples of a continuous road)",
            "zoh": "road held over each sample (zero-order hold, as the rig's posts)"}[problem.input_hold]
    zero = (f"offsets fitted on {', '.join(problem.zero_unknown)} (zero unknown), the contract's zero elsewhere"
            if problem.zero_unknown else "the contract's zero on every channel (no offsets fitted)")
    return f"{hold}; {zero}"


def describe_aero_loop(loop: Mapping) -> str:
    if loop["loop"] == "sampled":
        warp = f", pre-warped at {loop['prewarp_hz']:g} Hz" if loop.get("prewarp_hz") else ""
        return (f"the rig's sampled aero loop (force held over each {1e3 / loop['rate_hz']:g} ms tick from the heave "
                f"velocity at its start, {loop['discretisation']} Theodorsen filter{warp})")
    if loop["loop"] == "none":
        return "no wing (no aero loop)"
    return "the continuous aero loop (Theodorsen closed in the model)"


def _residuals(problem: Problem, outputs: NDArray[np.float64]) -> dict[str, ChannelResidual]:
    """Per-channel residual analysis over the record after the warm-up."""
    sl = slice(problem.start, None)
    col = {name: outputs[sl, i] for i, name in enumerate(MODEL_OUTPUTS)}
    states = {"suspension_velocity_mps": col["unsprung_vel_mps"] - col["sprung_vel_mps"],
              "suspension_compression_m": col["suspension_compression_m"], "ride_height_m": col["sprung_disp_m"],
              "tire_load_N": col["tire_load_change_N"]}
    w = problem.weighted_residual(outputs)[sl] * problem.sigma
    return {c.name: analyse_channel(c.name, c.unit, w[:, i], problem.y[sl, i], float(problem.sigma[i]),
                                    problem.road[sl], states, problem.record.rate_hz)
            for i, c in enumerate(problem.channels)}


def corrected_model(rig: RigParams, base: EffectSet, added: EffectSet) -> tuple[RigParams, EffectSet]:
    """Fold parameter errors into ``quarter_car`` and a steady downforce error into the
    wing's lift coefficient; the other effects stay effects."""
    qc = rig.quarter_car.to_dict()
    wing = rig.wing
    rest = base
    for effect, p in added:
        if isinstance(effect, ParameterErrorEffect):
            qc[effect.field] = effect.corrected(rig, p)
        elif effect.name == "downforce_error" and steady_downforce_N(wing) > 0.0:
            d0 = steady_downforce_N(wing)
            wing = dataclasses.replace(wing, lift_coefficient=wing.lift_coefficient * (d0 + p["delta_N"]) / d0)
        else:
            rest = rest.with_effect(effect.name, p)
    return rig.replace(quarter_car=type(rig.quarter_car)(**qc), wing=wing), rest
