"""Screening the effect library at every corner of the car against a 7-post record's residual.

The whole car's first pass, as the one-corner ``screen``: each candidate (an effect of the
library at one corner, or at an axle: the same parameters at both its corners for an effect
set per axle, ``Effect.per_axle``, their responses summed; across it for ``across_axle``)
has its force regressors evaluated on the nominal car's signals at that corner, pushed
through the car's linear part at that corner's force inputs (``physics.effects.corner_terms``:
the same columns the effect would act through) and fitted to the noise-weighted residual of
all channels at once by linear least squares (nonlinear parameters on the effect's screening
grid). Each candidate is scored by how much
it lowers the weighted sum of squares on the held-out end of the record; the ranking says
which effect, and where on the car, a refinement should fit first.

Stated choices:
* noise per channel: the residual's spectrum near Nyquist (``residual.noise_sigma``), so it
  does not depend on the model being right;
* fit on the first ``FIT_FRACTION`` of the record, held-out on the rest;
* a candidate is significant when its held-out gain passes ``min_gain(n)``: 25 (a chi-square
  of one degree of freedom at about 5 sigma) and 0.1 % of the held-out noise sum of squares;
* a regressor's response starts at its own equilibrium under its first value (the car was
  at rest under it before the record, as ``predict_car`` starts the car);
* left out on the car: aero effects (the loaders' measured forces are all the aero there is),
  the rig's guide friction (a 7-post car rides on its tyres, not on guides) and stick-slip
  friction (not in the whole car's simulator yet);
* the car's own terms (``physics.effects.car_terms``: an axle's anti-roll bar, the body's
  mass and inertias, the chassis's torsion) are screened by their finite-difference
  sensitivity (one simulation of the changed car each, at ``TERM_STEPS`` of the term's
  scale), and on the term's own grid where it has one (``CarTerm.grid``);
* sensor faults are candidates too (``SENSOR_FAULTS``): a channel's gain error (measured =
  (1 + g) x the truth, regressor the model's channel) or offset (regressor 1), in that
  channel alone; physics moves several channels at once, a sensor one, which is how the
  screen tells them apart. Their least-squares fit is exact (linear in the parameter).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from aero_rig_nodes.physics.effects import FORCE_FIELDS, REGISTRY, SIGNAL_INPUTS, Effect, Signals, sample_road_velocity
from aero_rig_nodes.physics.effects.across_axle import AXLE_EFFECTS
from aero_rig_nodes.physics.effects.car_terms import CAR_TERMS, apply_car_term, car_term_places
from aero_rig_nodes.physics.effects.on_car import CarEffect, CarEffectSimulator, place_effect
from aero_rig_nodes.physics.modal import ModalSimulator, discretise_exact
from aero_rig_nodes.physics.vehicle.config import VehicleConfig

from ..measured import MeasuredRecord
from ..measured_car import car_inputs, model_outputs
from .car import run_all_on, run_on
from .car_noise import load_noise_response, noise_floor
from .residual import noise_sigma
from .screen import force_matrix, screen_points

__all__ = ["PlacedTerm", "CarCandidate", "CarResidual", "Explained", "SENSOR_FAULTS", "screen_car", "sensor_model",
           "term_response", "term_responses", "min_gain", "FIT_FRACTION", "FIT_WINDOW_S", "NOT_ON_THE_CAR"]

FIT_FRACTION = 0.7
# A fit's trials simulate at most this much of the fit part (the one-corner loop fits 8 s):
# on a 70 s record at 500 Hz with a bump stop the pass took 128 s fitting all 49 s of its fit
# part, 54-64 s with 20; the scores (fit and held-out) are always over the whole parts.
FIT_WINDOW_S = 20.0
# A lab rig's guides: a 7-post car rides on its tyres. (Stick-slip effects are left out too, by
# their kind: the whole car's simulator holds forces explicitly and refuses them.)
NOT_ON_THE_CAR = ("guide_friction", "guide_stiction", "wheel_guide_stiction")
SENSOR_FAULTS = {"sensor_gain": "gain_error", "sensor_offset": "offset"}   # kind -> its parameter
TERM_STEPS = 10.0


@dataclass(frozen=True)
class PlacedTerm:
    """A term of the whole-car search where it sits: a library effect at a corner, a car term at
    an axle or the body, a sensor fault on a channel; with its parameters."""

    effect: str
    where: str
    params: Mapping[str, float]

    @property
    def is_sensor(self) -> bool:
        return self.effect in SENSOR_FAULTS

    @property
    def is_car_term(self) -> bool:
        return self.effect in CAR_TERMS

    @property
    def label(self) -> str:
        return f"{self.effect}[{self.where}]"


@dataclass(frozen=True)
class CarCandidate(PlacedTerm):
    """A screened term: its screened parameters and its gains (weighted SSE drops)."""

    gain_fit: float
    gain_hold: float
    significant: bool


def min_gain(n_hold_values: int) -> float:
    """The held-out gain a candidate needs to be significant (module docstring)."""
    return max(25.0, 1e-3 * n_hold_values)


@dataclass(frozen=True)
class Explained:
    """What a model already holds beyond the nominal car: effects at corners, changes of the car
    itself (name, where, value) and misreading sensors (kind, channel, value)."""

    effects: tuple[CarEffect, ...] = ()
    car_terms: tuple[tuple[str, str, float], ...] = ()
    sensors: tuple[tuple[str, str, float], ...] = ()

    @property
    def labels(self) -> set[str]:
        return ({ce.label for ce in self.effects} | {f"{n}[{w}]" for n, w, _ in self.car_terms}
                | {f"{k}[{c}]" for k, c, _ in self.sensors})


class CarResidual:
    """The car (nominal, or with what is ``explained``) on the record: its outputs, the weighted
    residual, the force responses. ``sigma``: the channels' noise, when an earlier stage has it."""

    def __init__(self, record: MeasuredRecord, config: VehicleConfig, explained: Explained = Explained(),
                 sigma: NDArray[np.float64] | None = None) -> None:
        for name, where, value in explained.car_terms:
            config = apply_car_term(config, name, where, value)
        self.config, self.dt, self.explained = config, record.dt_s, explained
        self.effects = list(explained.effects)
        self.inputs = car_inputs(record, config)
        self.road, self.loads = self.inputs.road_m, self.inputs.loader_force_N
        channels = model_outputs(record, config)
        self.channels = list(channels)
        self.sim = self.simulator(self.effects)
        self.out = self.run(self.sim)
        labels = list(self.out.labels)
        self.rows = [labels.index(label) for label in channels.values()]
        n = len(record)
        self.fit = np.arange(n) < int(FIT_FRACTION * n)
        self.hold = ~self.fit
        # Channels whose zero is not the contract's (``meta["zero_unknown"]``): each compared
        # about its own mean over the first samples a fit sees, record and model alike (their
        # offset fitted exactly for every model; the static sag on them is no evidence).
        self.zero_unknown = [j for j, ch in enumerate(self.channels) if ch in record.meta.get("zero_unknown", ())]
        self._n_mean = min(int(self.fit.sum()), int(round(FIT_WINDOW_S / self.dt)))
        measured = np.column_stack([record[ch] for ch in channels])
        raw = self._raw_channels(self.out)
        self.zero_offsets = {self.channels[j]: float(np.mean(measured[:self._n_mean, j] - raw[:self._n_mean, j]))
                             for j in self.zero_unknown}
        self.noise_bias = np.zeros_like(raw)       # the load-cell noise rectified by the car's own parts
        self.base = self._about_zero(raw)
        residual = self._about_zero(measured) - self.base
        self.sigma = sigma if sigma is not None else np.array(
            [noise_sigma(residual[:, j], record.rate_hz) for j in range(residual.shape[1])])
        # A perfect model's mean square: exact for the linear car, simulated on its own nonlinear parts
        # (``car_noise``), which also rectify the noise the model takes in with the loads: taken off.
        self.load_noise_variance = 0.0      # what the load-cell noise's response adds to the held-out spread
        if self.sim.own is None:
            self.floor = noise_floor(record, self.sim.sysc, self.rows, self.sigma)
        else:
            measured = self.loads if self.inputs.aero == "none" else None    # the aero from the speed: no load cells
            self.floor, self.noise_bias, self.load_noise_variance = load_noise_response(
                measured, record.rate_hz, self._with_loads, self.base, self.sigma, self.hold)
            self.base = self.base - self.noise_bias
            residual = residual + self.noise_bias
        self.w0 = residual / self.sigma
        self._responses: dict[str, ModalSimulator] = {}

    def _with_loads(self, loader_forces: Sequence[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
        """The record's channels of this car driven with each of other loader forces (together)."""
        return [self.channels_of(r) for r in run_all_on([self.sim] * len(loader_forces), self.inputs,
                                                          loads=loader_forces)]

    def _raw_channels(self, result) -> NDArray[np.float64]:
        out = np.array(result.outputs[:, self.rows])
        for kind, channel, value in self.explained.sensors:
            j = self.channels.index(channel)
            out[:, j] = sensor_model(kind, value, out[:, j])
        return out

    def _about_zero(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """``y`` with the zero-unknown channels about their mean over the first samples."""
        if self.zero_unknown:
            y = np.array(y, float)
            cols = self.zero_unknown
            y[:, cols] -= y[:self._n_mean, cols].mean(axis=0)
        return y

    def channels_of(self, result) -> NDArray[np.float64]:
        """The record's channels (N, m) of a simulation, as the explained sensors read them
        (a zero-unknown channel about its own mean), less the load-cell noise's rectified part."""
        y = self._about_zero(self._raw_channels(result))
        return y - self.noise_bias[:len(y)]

    def simulator(self, effects, config: VehicleConfig | None = None) -> CarEffectSimulator:
        """The car (this residual's, or ``config``) with ``effects``, run as this record needs
        (its aero closed inside when the record has the speed and no loader forces)."""
        return CarEffectSimulator(self.config if config is None else config, effects, self.dt, aero=self.inputs.aero)

    def run(self, sim: CarEffectSimulator, upto: int | None = None):
        """``sim`` on this record's inputs (its first ``upto`` samples), as the nominal ran."""
        return run_on(sim, self.inputs, upto)

    def run_all(self, sims: Sequence[CarEffectSimulator], upto: int | None = None):
        """Every simulator on this record's inputs, as the nominal ran, stepped together where they hold."""
        return run_all_on(sims, self.inputs, upto)

    def run_variants(self, sim: CarEffectSimulator, variants, upto: int | None = None):
        return run_on(sim, self.inputs, upto, variants)

    def signals(self, corner: str) -> Signals:
        o, i = self.out, self.config.corner_names.index(corner)
        road = self.road[:, i]
        rvel = sample_road_velocity(road, self.dt) if self.inputs.road_vel_mps is None else self.inputs.road_vel_mps[:, i]
        return Signals(o[f"sprung_disp_m[{corner}]"], o[f"unsprung_disp_m[{corner}]"], o[f"sprung_vel_mps[{corner}]"],
                       o[f"unsprung_vel_mps[{corner}]"], road, rvel,
                       o[f"sprung_acc_mps2[{corner}]"], o[f"unsprung_acc_mps2[{corner}]"], None, self.dt)

    def response(self, corner: str, forces: NDArray[np.float64]) -> NDArray[np.float64]:
        """The weighted channels' response to the five forces (N, 5) held over each sample at
        ``corner``: through the linear car, or a car with its own nonlinear parts linearised
        about the nominal run (``CarEffectSimulator.equivalent``: on a car riding on its
        packers the linear car's response ranks a damper change below a tyre's)."""
        sysc = self.sim.sysc
        cols = [list(sysc.input_labels).index(f"{f}[{corner}]") for f in FORCE_FIELDS]
        a, b = (np.asarray(m, float) for m in (self.linearised.sysc.A, self.linearised.sysc.B))
        if corner not in self._responses:
            ad, bd, _ = discretise_exact(a, b[:, cols], self.dt, "zoh")
            c, d = np.asarray(sysc.C)[self.rows], np.asarray(sysc.D)[np.ix_(self.rows, cols)]
            self._responses[corner] = ModalSimulator(ad, bd, c, d)
        x0 = np.linalg.solve(a, -b[:, cols] @ forces[0])
        return self._about_zero(np.asarray(self._responses[corner].run(forces, x0))) / self.sigma

    @functools.cached_property
    def engaged(self) -> NDArray[np.float64] | None:
        """The share of the nominal run's samples each of the car's own hinges was engaged in."""
        return self.sim.engagement(self.out, self.road, self.loads, self.inputs.road_vel_mps)

    @functools.cached_property
    def linearised(self) -> CarEffectSimulator:
        """The car linearised about the nominal run (the linear car, without own parts)."""
        return self.sim.equivalent(self.engaged)


def _signals_of(res: CarResidual, ce: CarEffect) -> Signals:
    """The signals an effect placed on the car sees: its corner's, or across an axle the left
    corner's minus the right's (``across_axle``)."""
    sig = res.signals(ce.corner)
    if not ce.partner:
        return sig
    other = res.signals(ce.partner)
    return Signals(*[a - b if name in SIGNAL_INPUTS[:4] else a for name, a, b in zip(Signals._fields, sig, other)])


def _response_of(res: CarResidual, ce: CarEffect, forces: NDArray[np.float64]) -> NDArray[np.float64]:
    """The weighted channels' response to the effect's forces where it acts (opposite at a partner)."""
    out = res.response(ce.corner, forces)
    return out - res.response(ce.partner, forces) if ce.partner else out


def _screen_one(res: CarResidual, effect: Effect, where: str) -> CarCandidate | None:
    """The effect at a corner, or at an axle (the same parameters at its corners, their responses
    summed; or across it)."""
    placed = place_effect(res.config, effect, where, effect.defaults())
    sigs = [_signals_of(res, ce) for ce in placed]
    # The screening grid (a gap's quantiles) over every place's signals, end to end.
    sig = sigs[0] if len(sigs) == 1 else Signals(*[np.concatenate(v) if isinstance(v[0], np.ndarray) else v[0]
                                                  for v in zip(*sigs)])
    n = sigs[0].road_m.size
    lin = [p for p in effect.parameters if p.fit and p.linear]
    if not lin:
        return None
    j0_fit, j0_hold = float(np.sum(res.w0[res.fit] ** 2)), float(np.sum(res.w0[res.hold] ** 2))
    bounds = effect.bounds(None)
    best = None
    for point in screen_points(effect, sig):
        base = {**effect.defaults(), **point, **{p.name: 0.0 for p in lin}}
        cols = [sum(_response_of(res, ce, force_matrix(effect.force(sg, {**base, p.name: 1.0}), n))
                    for ce, sg in zip(placed, sigs)) for p in lin]
        a = np.column_stack([c[res.fit].ravel() for c in cols])
        theta, *_ = np.linalg.lstsq(a, res.w0[res.fit].ravel(), rcond=None)
        theta = np.array([np.clip(t, *bounds[p.name]) for t, p in zip(theta, lin)])
        model = sum(t * c for t, c in zip(theta, cols))
        j_fit = float(np.sum((res.w0[res.fit] - model[res.fit]) ** 2))
        j_hold = float(np.sum((res.w0[res.hold] - model[res.hold]) ** 2))
        if best is None or j_fit < best[1]:
            best = ({**point, **{p.name: float(t) for p, t in zip(lin, theta)}}, j_fit, j_hold)
    params, j_fit, j_hold = best
    gain_hold = j0_hold - j_hold
    return CarCandidate(effect.name, where, params, j0_fit - j_fit, gain_hold,
                        gain_hold >= min_gain(int(res.hold.sum()) * res.w0.shape[1]))


def sensor_model(kind: str, value: float, model: NDArray[np.float64]) -> NDArray[np.float64]:
    """A channel as a faulty sensor reads it: ``model`` with a gain error or an offset."""
    return model * (1.0 + value) if kind == "sensor_gain" else model + value


def _screen_sensors(res: CarResidual) -> list[CarCandidate]:
    """Every channel's gain error and offset, each fitted alone on that channel (exact)."""
    rows = []
    n_hold = int(res.hold.sum()) * res.w0.shape[1]
    for j, channel in enumerate(res.channels):
        w, sigma = res.w0[:, j], res.sigma[j]
        for kind, name in SENSOR_FAULTS.items():
            reg = (res.base[:, j] if kind == "sensor_gain" else np.ones(len(w))) / sigma
            theta = float(reg[res.fit] @ w[res.fit] / (reg[res.fit] @ reg[res.fit]))
            gain = lambda m: float(np.sum(w[m] ** 2) - np.sum((w[m] - theta * reg[m]) ** 2))  # noqa: E731
            rows.append(CarCandidate(kind, channel, {name: theta}, gain(res.fit), gain(res.hold),
                                     gain(res.hold) >= min_gain(n_hold)))
    return rows


def term_response(res: CarResidual, name: str, where: str, value: float, upto: int | None = None
                  ) -> NDArray[np.float64]:
    """The weighted channels of the car with a car term at ``value``, minus the nominal's (the
    record's first ``upto`` samples)."""
    return term_responses(res, [(name, where, value)], upto)[0]


def term_responses(res: CarResidual, changes: Sequence[tuple[str, str, float]], upto: int | None = None
                   ) -> list[NDArray[np.float64]]:
    """``term_response`` of each (name, where, value), the cars stepped together where they hold forces."""
    sims = [res.simulator(res.effects, apply_car_term(res.config, name, where, value))
            for name, where, value in changes]
    models = [res.channels_of(r) for r in res.run_all(sims, upto)]
    return [(model - res.base[:len(model)]) / res.sigma for model in models]


def _grid_leaders(res: CarResidual, term, where: str, theta: float) -> list[float]:
    """The values of a gridded term to simulate in full: the linearised fit's (its linear
    extrapolation can promise a gain the car does not give: on the F4 as filed a twist
    compliance half the truth's claimed 46,667 and made the record worse) and the grid's. Where
    the car holds forces (its own parts, an explained effect: a run costs seconds, and 25 of
    them doubled the rig day's 70 s record to two minutes) the grid is ranked on the fit
    window only (``FIT_WINDOW_S``, the part the gain is taken on; the car linearised about the
    nominal run, each stop a spring by its share of contact, ranked a stiff chassis's twist
    wrong: its 53 Hz mode lives in the stops' contacts) and only its best simulated in full."""
    if not res.sim.holds:
        return [theta, *term.grid]
    n = min(int(res.fit.sum()), int(round(FIT_WINDOW_S / res.dt)))
    w = res.w0[:n]
    grid = term_responses(res, [(term.name, where, v) for v in term.grid], n)
    best = max(zip(term.grid, grid), key=lambda vr: -float(np.sum((w - vr[1]) ** 2)))[0]
    return [theta, best]


def _screen_car_terms(res: CarResidual) -> list[CarCandidate]:
    rows = []
    n_hold = int(res.hold.sum()) * res.w0.shape[1]
    places = [(term, where) for term in CAR_TERMS.values() for where in car_term_places(res.config, term)]
    steps = [TERM_STEPS * term.scale for term, _ in places]
    sensitivities = term_responses(res, [(term.name, where, h) for (term, where), h in zip(places, steps)])
    for (term, where), h, resp_h in zip(places, steps, sensitivities):
        sens = resp_h / h
        a, b = sens[res.fit].ravel(), res.w0[res.fit].ravel()
        theta = float(np.clip(a @ b / (a @ a), term.lower, term.upper))
        gain = lambda m, r: float(np.sum(res.w0[m] ** 2) - np.sum((res.w0[m] - r[m]) ** 2))  # noqa: E731
        tries = [(theta, theta * sens)]
        if term.grid:    # the term's own grid, and the linearised fit, simulated exactly: the best on the fit part
            values = _grid_leaders(res, term, where, theta)
            tries = list(zip(values, term_responses(res, [(term.name, where, v) for v in values])))
        theta, resp = max(tries, key=lambda t: gain(res.fit, t[1]))
        rows.append(CarCandidate(term.name, where, {term.parameter: theta}, gain(res.fit, resp),
                                 gain(res.hold, resp), gain(res.hold, resp) >= min_gain(n_hold)))
    return rows


def screen_car(record: MeasuredRecord, config: VehicleConfig, *,
               residual: "CarResidual | None" = None) -> list[CarCandidate]:
    """Every library effect that can sit on the car, at every corner, ranked by held-out gain
    (``residual``: the nominal car on this record, when the caller has it already)."""
    res = residual or CarResidual(record, config)
    rows = []
    axles = list(config.paired_axles)
    barred = [a for a, c in zip(config.axle_names, config.axle_corners)
              if any((left, right) == tuple(c) and k > 0 for left, right, k in config.anti_roll_bars)]
    for name, effect in [*REGISTRY.items(), *AXLE_EFFECTS.items()]:
        if name in NOT_ON_THE_CAR or "aero_N" in effect.acts_on or effect.stick_slip:
            continue
        # Across an axle: only where it has a bar (the one across-axle effect is the bar's lash).
        places = barred if effect.across_axle else list(config.corner_names) + (axles if effect.per_axle else [])
        for where in places:
            row = _screen_one(res, effect, where)
            if row is not None:
                rows.append(row)
    done = res.explained.labels
    rows = [r for r in rows + _screen_car_terms(res) + _screen_sensors(res) if r.label not in done]
    return sorted(rows, key=lambda r: -r.gain_hold)
