"""Output-error refinement of the whole car's screened candidates, and which of them holds.

Each surviving candidate of ``car_screen`` (an effect at one corner or at an axle) is fitted by
``scipy.optimize.least_squares`` on the full simulation of the car with that effect
(``physics.effects.on_car``), every parameter the effect fits, within its physical bounds,
over the fit part of the record and all channels at once (noise-weighted, as the screen);
then scored on the held-out part. The best held-out score wins; candidates whose held-out
sums of squares lie within ``indistinguishable`` of the best's (the noise's own spread,
sqrt(2 n) for n weighted values) are named with it: this record cannot tell them apart.

Stated choices: the candidates refined are the significant ones within ``REFINE_SHARE`` of
the best screened gain, at most ``MAX_REFINED`` (a screen ranks; it does not decide);
``least_squares`` with at most ``MAX_EVALUATIONS`` evaluations from the screened values, to
``FIT_TOLERANCE``, each trial simulating the fit part (the record's first samples) only, at
most ``FIT_WINDOW_S`` of it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

import numpy as np
from scipy import optimize

from aero_rig_nodes.physics.effects.across_axle import car_effect
from aero_rig_nodes.physics.effects.on_car import CarEffect, place_effect
from aero_rig_nodes.physics.effects.car_terms import CAR_TERMS
from aero_rig_nodes.physics.errors import ParameterError, PhysicsError
from aero_rig_nodes.physics.vehicle.config import VehicleConfig

from ..measured import MeasuredRecord
from .car_resolution import NEGLIGIBLE_SHARE, REMNANT_SHARE, below_resolution
from .refine import standard_errors
from .residual import autocorrelation, spectrum_peak
from .car_screen import (FIT_WINDOW_S, SENSOR_FAULTS, CarCandidate, CarResidual, Explained, PlacedTerm, screen_car,
                         term_response)

__all__ = ["RefinedCandidate", "CarFinding", "refine_car", "find_car_effect", "explain", "channel_change", "MAX_EFFECTS",
           "REFINE_SHARE", "MAX_REFINED", "NEGLIGIBLE_SHARE"]

REFINE_SHARE, MAX_REFINED, MAX_EVALUATIONS = 0.3, 4, 40

# least_squares' relative tolerances on the cost and the step: the noise decides a candidate
# far above 1e-5 of the cost (scipy's default 1e-8: on an 8 s record with a bump stop the pass
# took 33.7 CPU-s against 29.0, for the same fit to 1e-7).
FIT_TOLERANCE = 1e-5
MAX_EFFECTS, SECOND_SHARE = 2, 0.5
# What the found effects must explain of the nominal's held-out excess over the noise to be
# named: a part of a residual that something outside the library makes is not a finding.
EXPLAINED_SHARE = 0.9
# ... unless what they leave is within this many standard deviations of the noise's own sum
# of squares (sqrt(2 n) for n weighted values) above the noise floor (``car_noise``): nominal
# F4 records leave 8-260 there (seeds 7-9, sqrt(2 n) = 147), an accelerometer bracket 10^6.
UNEXPLAINED_SPREADS = 3.0


@dataclass(frozen=True)
class RefinedCandidate(PlacedTerm):
    """A term fitted by output error: its weighted sums of squares on the fit and held-out parts."""

    j_fit: float
    j_hold: float
    stderr: Mapping[str, float] = field(default_factory=dict)   # each fitted parameter's standard error


@dataclass(frozen=True)
class CarFinding:
    """The verdict of the first whole-car pass: the effect and corner that hold, or none."""

    status: str             # "no significant effect" | "effect found" | "effects found" | "sensor fault"
                            # | "unexplained residual" | "negligible effect"
    best: RefinedCandidate | None
    indistinguishable: tuple[RefinedCandidate, ...]
    j0_hold: float
    screened: tuple[CarCandidate, ...]
    effects: tuple[RefinedCandidate, ...] = ()  # what holds, in the order found (best first)
    explained_share: float = 0.0               # of the held-out excess over the noise, what they explain
    signature: dict | None = None              # an unexplained residual's channels and frequency
    negligible: tuple[RefinedCandidate, ...] = ()  # held, but below the practical resolution (car_resolution)


def indistinguishable(n_values: int) -> float:
    """Held-out sums of squares closer than this are the same within the noise (module docstring)."""
    return math.sqrt(2.0 * n_values)


def _simulate(res: CarResidual, cand: Sequence[CarEffect], upto: int | None = None) -> np.ndarray:
    """The record's channels (its first ``upto`` samples) of the car with what is explained and the
    candidate (one effect at a corner, or at each corner of an axle)."""
    return res.channels_of(res.run(res.simulator(res.effects + list(cand)), upto))


class _Fit:
    """The weighted residual of one candidate as a function of its free parameters, and its
    Jacobian by forward differences, all variants in one batched run (``run_variants``, or cars
    stepped together)."""

    def __init__(self, res: CarResidual, effect, where: str, free, fixed: Mapping[str, float]) -> None:
        self.res, self.effect, self.where, self.free, self.fixed = res, effect, where, free, dict(fixed)
        self.base = res.base
        # The trials' samples: the fit part is the record's first samples, at most FIT_WINDOW_S of them.
        self.n_fit = min(int(res.fit.sum()), int(round(FIT_WINDOW_S / res.dt)))
        # Held forces alone at the candidate's one corner: the variants go in one batch (at an
        # axle's two corners, least_squares' own differences: the batch kernel is one corner's).
        held = effect.linear_terms(effect.defaults()) is None
        self.batched = (held and where in res.config.corner_names and not res.config.nonlinear
                        and not any(ce.effect.linear_terms(ce.params) is None for ce in res.effects))
        # Otherwise, where a trial holds forces (a run costs a Python loop), the variants are cars
        # stepped together (``run_all``); a modal car's are cheap, least_squares' own differences.
        self.together = not self.batched and (held or res.sim.holds)
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def params(self, x: np.ndarray) -> dict[str, float]:
        return {**self.fixed, **{p.name: float(v) for p, v in zip(self.free, x)}}

    def placed(self, x: np.ndarray) -> tuple[CarEffect, ...]:
        return place_effect(self.res.config, self.effect, self.where, self.params(x))

    def _weighted(self, model: np.ndarray) -> np.ndarray:
        n = model.shape[0]
        return (self.res.w0[:n] - (model - self.base[:n]) / self.res.sigma).ravel()

    def residual(self, x: np.ndarray, upto: int | None = None) -> np.ndarray:
        """The weighted residual of the record's first ``upto`` samples (all: None)."""
        try:
            r = self._weighted(_simulate(self.res, self.placed(x), upto))
        except PhysicsError:
            return np.full(self.res.w0[:upto].size, 1e6)      # a diverging car: far from the record
        if upto == self.n_fit:
            self._last = (np.array(x, float), r)              # least_squares asks the Jacobian where it just was
        return r

    def jacobian(self, x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        steps = np.array([p.scale for p in self.free]) * 1e-3
        steps = np.where(x + steps <= hi, steps, -steps)
        points = [x + np.eye(len(x))[i] * steps[i] for i in range(len(x))]
        known = self._last is not None and np.array_equal(self._last[0], x)
        if not known:
            points.insert(0, x)
        res = self.res
        placed = self.placed(x)
        try:
            if self.batched:
                sim = res.simulator(res.effects + list(placed))
                outs = res.run_variants(sim, [[self.params(p)] * len(placed) for p in points], upto=self.n_fit)
            else:
                outs = res.run_all([res.simulator(res.effects + list(self.placed(p)))
                                    for p in points], upto=self.n_fit)
        except PhysicsError:
            return np.zeros((self.n_fit * self.res.w0.shape[1], len(x)))
        r = ([self._last[1]] if known else []) + [self._weighted(res.channels_of(o)) for o in outs]
        return np.column_stack([(r[i + 1] - r[0]) / steps[i] for i in range(len(x))])


def refine_car(res: CarResidual, cand: CarCandidate) -> RefinedCandidate:
    """One candidate fitted by output error (module docstring)."""
    effect = car_effect(cand.effect)
    free = [p for p in effect.parameters if p.fit]
    bounds = effect.bounds(None)
    lo = np.array([bounds[p.name][0] for p in free])
    hi = np.array([bounds[p.name][1] for p in free])
    start = {**effect.defaults(), **cand.params}
    x0 = np.clip([start[p.name] for p in free], lo, hi)
    fit = _Fit(res, effect, cand.where, free, {k: v for k, v in start.items() if k not in {p.name for p in free}})
    jac = (lambda x: fit.jacobian(x, lo, hi)) if fit.batched or fit.together else "2-point"
    # The fit part is the record's beginning: a trial simulates only that far.
    sol = optimize.least_squares(lambda x: fit.residual(x, fit.n_fit), x0, jac=jac, bounds=(lo, hi),
                                 x_scale=np.array([p.scale for p in free]), max_nfev=MAX_EVALUATIONS, ftol=FIT_TOLERANCE,
                                 xtol=FIT_TOLERANCE)
    w = fit.residual(sol.x).reshape(res.w0.shape)
    se = _stderr(sol, hi - lo, w[:fit.n_fit], [p.name for p in free])
    return RefinedCandidate(cand.effect, cand.where, fit.params(sol.x), float(np.sum(w[res.fit] ** 2)),
                            float(np.sum(w[res.hold] ** 2)), se)


def refine_car_term(res: CarResidual, cand: CarCandidate) -> RefinedCandidate:
    """A car term fitted by output error on the exactly changed car (one parameter)."""
    term = CAR_TERMS[cand.effect]

    def weighted(x: np.ndarray) -> np.ndarray:
        try:
            return (res.w0 - term_response(res, term.name, cand.where, float(x[0]))).ravel()
        except ParameterError:
            return np.full(res.w0.size, 1e6)          # a car the change makes unphysical
    fit_rows = np.repeat(res.fit, res.w0.shape[1])
    x0 = np.clip([cand.params[term.parameter]], term.lower, term.upper)
    sol = optimize.least_squares(lambda x: weighted(x)[fit_rows], x0, bounds=([term.lower], [term.upper]),
                                 x_scale=[term.scale], max_nfev=MAX_EVALUATIONS)
    w = weighted(sol.x).reshape(res.w0.shape)
    se = _stderr(sol, np.array([term.upper - term.lower]), w[res.fit], [term.parameter])
    return RefinedCandidate(cand.effect, cand.where, {term.parameter: float(sol.x[0])},
                            float(np.sum(w[res.fit] ** 2)), float(np.sum(w[res.hold] ** 2)), se)


def _stderr(sol: optimize.OptimizeResult, span: np.ndarray, w_fit: np.ndarray, names: Sequence[str]
            ) -> dict[str, float]:
    """Standard errors from the fit's Jacobian (the one-corner loop's rule: J^T J in units of the
    parameters' ranges, the residual's variance per value), inflated by the fit residual's
    correlation (Bartlett, 1 + 2 sum rho_k over 50 lags, weighted by each channel's power)."""
    infl = [1.0 + 2.0 * float(np.sum(autocorrelation(w_fit[:, i], 50))) for i in range(w_fit.shape[1])]
    inflation = max(1.0, float(np.average(infl, weights=np.sum(w_fit ** 2, axis=0) + 1e-12)))
    se = standard_errors(sol, span, max(w_fit.size - len(names), 1), inflation)
    return {n: float(v) for n, v in zip(names, se)}


def _sensor_stderr(res: CarResidual, cand: CarCandidate) -> dict[str, float]:
    """A sensor fault is linear in its one parameter: its weighted residual's slope is the
    channel as modelled (a gain) or 1 (an offset), over the channel's noise."""
    j = res.channels.index(cand.where)
    slope = (res.base[res.fit, j] if cand.effect == "sensor_gain" else np.ones(int(res.fit.sum()))) / res.sigma[j]
    r = res.w0[res.fit, j] - slope * next(iter(cand.params.values()))
    infl = max(1.0, 1.0 + 2.0 * float(np.sum(autocorrelation(r, 50))))
    var = float(np.mean(r ** 2)) * infl / float(np.sum(slope ** 2))
    return {SENSOR_FAULTS[cand.effect]: math.sqrt(var)}


def _refined(res: CarResidual, cand: CarCandidate, j0_fit: float, j0_hold: float) -> RefinedCandidate:
    if cand.is_sensor:
        return replace(_as_refined(cand, j0_fit, j0_hold), stderr=_sensor_stderr(res, cand))
    return refine_car_term(res, cand) if cand.is_car_term else refine_car(res, cand)


def _as_refined(cand: CarCandidate, j0_fit: float, j0_hold: float) -> RefinedCandidate:
    """A sensor fault: the screen's fit is the exact one (linear in its one parameter)."""
    return RefinedCandidate(cand.effect, cand.where, dict(cand.params), j0_fit - cand.gain_fit, j0_hold - cand.gain_hold)


def _to_refine(screened: Sequence[CarCandidate]) -> list[CarCandidate]:
    significant = [c for c in screened if c.significant]
    if not significant:
        return []
    best = significant[0].gain_hold
    return [c for c in significant if c.gain_hold >= REFINE_SHARE * best][:MAX_REFINED]


def explain(config: VehicleConfig, explained: Explained, found: RefinedCandidate) -> Explained:
    """``explained`` with ``found`` added: an effect at a corner (or at each corner of an axle of
    ``config``), a change of the car, or a sensor."""
    value = next(iter(found.params.values()))
    if found.effect in SENSOR_FAULTS:
        return replace(explained, sensors=explained.sensors + ((found.effect, found.where, value),))
    if found.effect in CAR_TERMS:
        return replace(explained, car_terms=explained.car_terms + ((found.effect, found.where, value),))
    placed = place_effect(config, car_effect(found.effect), found.where, dict(found.params))
    return replace(explained, effects=explained.effects + placed)


def _stage(res: CarResidual, record: MeasuredRecord, config: VehicleConfig, need_gain: float = 0.0
           ) -> tuple[tuple[CarCandidate, ...], list[RefinedCandidate]]:
    """Screen, then refine the leaders whose screened held-out gain reaches ``need_gain``."""
    screened = tuple(screen_car(record, config, residual=res))
    j0_fit, j0_hold = float(np.sum(res.w0[res.fit] ** 2)), float(np.sum(res.w0[res.hold] ** 2))
    leaders = [c for c in _to_refine(screened) if c.gain_hold >= need_gain]
    return screened, sorted((_refined(res, c, j0_fit, j0_hold) for c in leaders), key=lambda r: r.j_hold)


def find_car_effect(record: MeasuredRecord, config: VehicleConfig) -> CarFinding:
    """Screen every candidate everywhere, refine the few that lead, keep what holds; then the
    same on what is left with the first found in the model, for a second (``MAX_EFFECTS``).

    A second is kept when it lowers the held-out sum of squares by at least ``SECOND_SHARE``
    of what the first left above the noise floor, and by more than the first's own imprecision
    can leave (``REMNANT_SHARE`` of the first's gain): a remnant of the first (its fit's last
    percent) is not a second effect."""
    res = CarResidual(record, config)
    n_hold = int(res.hold.sum()) * res.w0.shape[1]
    floor = float(np.sum(res.floor)) * int(res.hold.sum())     # what a perfect model leaves held out
    screened, refined = _stage(res, record, config)
    j0_hold = float(np.sum(res.w0[res.hold] ** 2))
    if not refined:
        return CarFinding("no significant effect", None, (), j0_hold, screened)
    best = refined[0]
    twins = tuple(r for r in refined[1:] if r.j_hold - best.j_hold < indistinguishable(n_hold))
    found, explained = [best], explain(config, Explained(), best)
    while len(found) < MAX_EFFECTS and not twins:
        res = CarResidual(record, config, explained, sigma=res.sigma)
        left = float(np.sum(res.w0[res.hold] ** 2))
        # A second's screen already shows most of its gain (the refinement adds the rest): one far
        # below the share is not refined at all.
        remnant = REMNANT_SHARE * (j0_hold - found[0].j_hold)
        _, more = _stage(res, record, config, need_gain=max(0.5 * SECOND_SHARE * (left - floor), remnant))
        if (not more or left - more[0].j_hold < SECOND_SHARE * (left - floor)
                or left - more[0].j_hold < remnant):
            break
        found.append(more[0])
        explained = explain(config, explained, more[0])
    j_left = found[-1].j_hold
    if len(found) > 1:
        found = _backfit(record, config, found, res.sigma)
        best, explained = found[0], Explained()
        for f in found:
            explained = explain(config, explained, f)
        whole = CarResidual(record, config, explained, sigma=res.sigma)
        j_left = float(np.sum(whole.w0[whole.hold] ** 2))
    share = (j0_hold - j_left) / max(j0_hold - floor, 1e-12)
    # What the library explains is not most of it, and what is left stands out of the noise's
    # own spread (with the load-cell noise's response where it is simulated: ``car_noise``), at
    # UNEXPLAINED_SPREADS of its standard deviation (a small effect's excess is itself mostly
    # that spread): no name.
    spread = math.sqrt(indistinguishable(n_hold) ** 2 + res.load_noise_variance)
    if share < EXPLAINED_SHARE and j_left - floor > UNEXPLAINED_SPREADS * spread:
        return CarFinding("unexplained residual", None, (), j0_hold, screened, (), share,
                          signature(CarResidual(record, config, explained, sigma=res.sigma), record.rate_hz))
    found, small = _resolved(record, config, found, res.sigma)
    if not found:
        return CarFinding("negligible effect", None, (), j0_hold, screened, (), share, negligible=tuple(small))
    best = found[0]
    if len(found) > 1:
        status = "effects found"
    else:
        status = "sensor fault" if best.effect in SENSOR_FAULTS else "effect found"
    return CarFinding(status, best, twins, j0_hold, screened, tuple(found), share, negligible=tuple(small))


def channel_change(record: MeasuredRecord, config: VehicleConfig, found: Sequence[RefinedCandidate], i: int,
                   sigma: np.ndarray) -> np.ndarray:
    """Per channel, the RMS of what ``found[i]`` changes (the model with all found minus the
    model without it), in units of that channel's noise."""
    def model(items: Sequence[RefinedCandidate]) -> np.ndarray:
        explained = Explained()
        for g in items:
            explained = explain(config, explained, g)
        return CarResidual(record, config, explained, sigma=sigma).base
    change = model(found) - model([g for j, g in enumerate(found) if j != i])
    return np.sqrt(np.mean(change ** 2, axis=0)) / sigma


def _resolved(record: MeasuredRecord, config: VehicleConfig, found: Sequence[RefinedCandidate], sigma: np.ndarray
              ) -> tuple[list[RefinedCandidate], list[RefinedCandidate]]:
    """(what matters, what is below the practical resolution: ``car_resolution``)."""
    keep, small = [], []
    for i, f in enumerate(found):
        change = channel_change(record, config, found, i, sigma)
        (small if not f.is_sensor and below_resolution(config, f.effect, f.where, dict(f.params), change) else keep).append(f)
    return keep, small


def _backfit(record: MeasuredRecord, config: VehicleConfig, found: Sequence[RefinedCandidate],
             sigma: np.ndarray) -> list[RefinedCandidate]:
    """Each found effect refitted with the others in the model, in the order found (one pass):
    the first was fitted while the second's residual was still in the record (a spring 8 kN/m
    stiffer beside a bump stop on a rig record came out 2.6 % high, its channels' residual at
    1.5 times the noise; refitted, within the noise)."""
    out = list(found)
    for i, f in enumerate(out):
        if f.effect in SENSOR_FAULTS:            # a sensor's fit is exact and linear: nothing to refit
            continue
        others = Explained()
        for g in out[:i] + out[i + 1:]:
            others = explain(config, others, g)
        res = CarResidual(record, config, others, sigma=sigma)
        j0_fit, j0_hold = float(np.sum(res.w0[res.fit] ** 2)), float(np.sum(res.w0[res.hold] ** 2))
        out[i] = _refined(res, CarCandidate(f.effect, f.where, dict(f.params), 0.0, 0.0, True), j0_fit, j0_hold)
    return out


def signature(res: CarResidual, rate_hz: float) -> dict:
    """Where an unexplained residual lives: its channels (held-out excess over the noise, in
    noise powers, the largest first) and, on the largest, the frequency of its excess power."""
    excess = np.mean(res.w0[res.hold] ** 2, axis=0) - res.floor
    order = np.argsort(-excess)[:3]
    top = int(order[0])
    peak = spectrum_peak(res.w0[:, top] * res.sigma[top], rate_hz, float(res.sigma[top]))
    return {"channels": [{"channel": res.channels[j], "excess": float(excess[j])} for j in order],
            "peak_hz": peak["peak_hz"], "centroid_hz": peak["centroid_hz"]}
