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

import itertools
import math
from typing import Callable, Sequence

import numpy as np
from scipy import stats

from ...physics.effects import REGISTRY, EffectSet
from ...physics.errors import ParameterError, PhysicsError
from ...physics.params import RigParams
from ..measured import MeasuredRecord
from .problem import (AERO_LOOPS, CHANNELS, NUMERICAL_PRECISION, Channel, Identification, ModelFit, Problem,
                      SelectionRule, corrected_model, describe_aero_loop, describe_input, residuals_of)
from .refine import refine
from .residual import noise_sigma
from .screen import screen

__all__ = ["Channel", "CHANNELS", "AERO_LOOPS", "SelectionRule", "ModelFit", "Identification", "Problem",
           "identify", "accept", "screen", "refine", "corrected_model", "describe_input", "describe_aero_loop"]

Progress = Callable[[str], None]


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
    out0, baseline, infl0, decisions = _baseline(problem, rule)
    search = _Search(problem, rule, baseline, infl0, decisions, say, exclude)
    rows: list[dict] = []
    selected = baseline
    if problem.excess(baseline.j_hold) <= rule.noise_excess:
        status = "no significant effect"
        decisions.append("baseline residual is noise-like: no effect is looked for")
    else:
        say("screening the effect library (linearised least squares)")
        rows = screen(problem, EffectSet(), out0, exclude)
        best_single = search.singles(rows, n_refine)
        pairs: list[ModelFit] = []
        if rule.max_effects >= 2 and (best_single is None or problem.excess(best_single.j_hold) > rule.noise_excess):
            say("looking for a second effect")
            pairs = search.pairs(best_single)
        selected = search.select(best_single or baseline, pairs)
        selected, status = _verdict(problem, rule, baseline, selected, decisions)
    out_final = problem.predict(selected.added) if selected is not baseline else out0
    return Identification(problem, status, baseline, selected, rows, search.candidates, decisions,
                          residuals_of(problem, out0), residuals_of(problem, out_final), rule)


def _baseline(problem: Problem, rule: SelectionRule) -> tuple[np.ndarray, ModelFit, float, list[str]]:
    """The nominal model's outputs and fit, the residual's inflation, and the first decisions;
    the channels' noise (``problem.sigma``) is set from the nominal residual here."""
    out0 = problem.predict(EffectSet())
    r0 = problem.y - out0[:, problem.cols]
    rate = problem.record.rate_hz
    raw = np.array([noise_sigma(r0[problem.start:, i], rate) for i in range(r0.shape[1])])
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
    return out0, baseline, infl0, decisions


# Sets that are one model written twice: a ride-height map referenced to the zero differs from
# one about the equilibrium only by the steady downforce at the sag, which a downforce error
# spans too, so the pair is ground_effect + downforce_error (the record cannot tell the map's
# reference apart from a steady downforce error: both are named in the decisions).
_SAME_AS_WITH = {("ground_effect_zero", "downforce_error"): "ground_effect"}


def _canonical(effects: EffectSet, decisions: list[str]) -> EffectSet:
    for (name, beside), same in _SAME_AS_WITH.items():
        if name in effects and beside in effects:
            decisions.append(f"{name} with {beside} is {same} with another {beside} (indistinguishable in any "
                             f"record: the reference of the map is a steady downforce); refined as {same}")
            effects = effects.without(name).with_effect(same, effects.params(name))
    return effects


def _one_model_per_contact(effects: EffectSet) -> bool:
    """No two of ``effects`` model the same friction contact (smooth and stick-slip friction of one
    guide are alternatives: together they would only trade force between them)."""
    seen: list[str] = []
    for name in effects.names:
        contacts = REGISTRY[name].contacts
        if set(contacts) & set(seen):
            return False
        seen += contacts
    return True


class _Search:
    """The candidates of one identification: single effects from the screen, then pairs, each
    refined and tested against its parents (``accept``); every model tried is kept."""

    def __init__(self, problem: Problem, rule: SelectionRule, baseline: ModelFit, infl0: float,
                 decisions: list[str], say: Progress, exclude: Sequence[str]) -> None:
        self.problem, self.rule, self.baseline, self.infl0 = problem, rule, baseline, infl0
        self.decisions, self.say, self.exclude = decisions, say, exclude
        self.candidates: list[ModelFit] = []
        self.single_fits: list[ModelFit] = []

    def _refine(self, start: EffectSet) -> ModelFit | None:
        return _refine_or_reject(self.problem, start, self.decisions, self.say)

    def singles(self, rows: list[dict], n_refine: int) -> ModelFit | None:
        """Refine the best few of the screen; the best single accepted over the nominal, or None."""
        for row in [r for r in rows if r["gain_hold"] > 0][:n_refine]:
            start = EffectSet().with_effect(row["name"], {**REGISTRY[row["name"]].defaults(), **row["params"]})
            if start:  # a screen fit clipped to the neutral value adds nothing
                fitted = self._refine(start)
                if fitted is not None:
                    self.single_fits.append(fitted)
        self.single_fits.sort(key=lambda m: m.j_hold)
        self.candidates += self.single_fits
        accepted = []
        for m in self.single_fits:
            ok, why = accept(self.problem, m, self.baseline, self.infl0, self.rule)
            m.notes.append(f"vs nominal: {why}")
            if ok:
                accepted.append(m)
        return accepted[0] if accepted else None

    def pairs(self, best_single: ModelFit | None) -> list[ModelFit]:
        """Pairs of the top singles, and the best single with the best re-screened additions."""
        problem = self.problem
        starts: list[EffectSet] = [a.added + b.added for a, b in itertools.combinations(self.single_fits[:2], 2)]
        if best_single is not None:
            out1 = problem.predict(best_single.added)
            for row in [r for r in screen(problem, best_single.added, out1, self.exclude) if r["gain_hold"] > 0][:2]:
                s = best_single.added.with_effect(row["name"], {**REGISTRY[row["name"]].defaults(), **row["params"]})
                if len(s) == 2 and all(set(s.names) != set(x.names) for x in starts):
                    starts.append(s)
        starts = [_canonical(s, self.decisions) for s in starts]
        pairs = [m for m in (self._refine(s) for s in starts if _one_model_per_contact(s)) if m is not None]
        # A pair must beat each of its effects alone: refine the singles not refined yet
        # (a parameter error only rides along if the effect alone fails against the pair).
        for m in pairs:
            for name in m.names:
                if not any(c.names == (name,) for c in self.single_fits):
                    alone = self._refine(EffectSet().with_effect(name, m.added.params(name)))
                    if alone is not None:
                        alone.notes.append("vs nominal: " + accept(problem, alone, self.baseline, self.infl0,
                                                                   self.rule)[1])
                        self.single_fits.append(alone)
                        self.candidates.append(alone)
        self.candidates += pairs
        return pairs

    def select(self, selected: ModelFit, pairs: list[ModelFit]) -> ModelFit:
        """A pair replaces the selected model only if accepted over each of its effects alone."""
        problem = self.problem
        for m in sorted(pairs, key=lambda m: m.j_hold):
            parents = [c for c in self.single_fits if set(c.names) < set(m.names)]
            verdicts = [accept(problem, m, p, problem.inflation(problem.predict(p.added)), self.rule)
                        for p in parents]
            m.notes += [f"vs {p.names[0]}: {why}" for p, (_, why) in zip(parents, verdicts)]
            complete = len(parents) == len(m.names)  # tested against every one of its effects alone
            if complete and all(ok for ok, _ in verdicts) and (selected is self.baseline
                                                               or m.j_hold < selected.j_hold):
                return m
        return selected


def _verdict(problem: Problem, rule: SelectionRule, baseline: ModelFit, selected: ModelFit,
             decisions: list[str]) -> tuple[ModelFit, str]:
    """What is claimed: nothing unless the selected model removes ``claim_fraction`` of the
    baseline's held-out excess; and whether a residual remains."""
    gain = baseline.j_hold - selected.j_hold
    excess0 = baseline.j_hold - problem.n_hold
    frac = gain / excess0 if excess0 > 0 else 0.0
    if selected is baseline:
        decisions.append("no candidate passes the acceptance tests")
        return baseline, "unexplained residual"
    if frac < rule.claim_fraction:
        decisions.append(f"best model {selected.names} removes only {frac:.1%} of the baseline's held-out "
                         f"excess (< {rule.claim_fraction:.0%}): nothing is claimed")
        return baseline, "unexplained residual"
    if problem.excess(selected.j_hold) > rule.noise_excess:
        decisions.append(f"{selected.names} remove {frac:.1%} of the held-out excess; X = "
                         f"{problem.excess(selected.j_hold):.4g} remains")
        return selected, "effects found; unexplained residual remains"
    decisions.append(f"{selected.names} remove {frac:.1%} of the held-out excess; the residual is noise-like")
    return selected, "effects found"


def _refine_or_reject(problem: Problem, start: EffectSet, decisions: list[str], say: Progress) -> ModelFit | None:
    """``refine``, or None with a decision line when the candidate cannot be a physical car
    (a corrected parameter beyond its limit): one bad candidate never ends the analysis."""
    try:
        return refine(problem, start, progress=say)
    except (ParameterError, PhysicsError, np.linalg.LinAlgError) as err:
        decisions.append(f"candidate {start.names} rejected: {err}")
        return None
