"""The effect library on the one car: each effect a corner-force term of ``physics.vehicle``.

An effect (``base.Effect``) is written for one corner: its signals are that corner's (the
body point above the wheel, the wheel, the post under it) and its forces act there. On the
car, a placed effect (``CarEffect``: the effect, the corner it sits at, its parameters)
acts through the plant's corner-force inputs (``corner_terms``), so the car with effects is
the same car the plant node steps. Effects on the wing's aero force are refused: the car
here is the 7-post rig's, in still air, whose loaders' measured forces (inputs
``loader_force_change_N``) are all the aero there is.

Linear effects fold into the matrices exactly: their gains (forces linear in the corner's
signals) close on the plant as feedback; a mass change goes into the mass matrix (an
unsprung-mass error into that wheel's mass, a sprung-mass error as a point mass at the body
point above the wheel: what a one-corner sprung-mass error is on a car). Nonlinear effects
are held over each sub-step, evaluated at the state at its start (exponential Euler, the
one-corner simulator's scheme and its sub-step rule, on that corner's wheel mass).

A record without loader forces but with the car's speed (the loaders ran the rig's aero model
and were not logged) takes the car with its aero closed inside instead (``aero="transient"``:
``vehicle.statespace.car_lti``, the wings' apparent mass and circulatory lift and the map's
ride-height stiffness about trim, through the loaders' force loop, no sample delay), its loader inputs then the constant
``statics.aero_car_trim_input_N`` that hold it at its trim sag: the effects act on the same
corner-force inputs, so an effect that moves the body moves the aero with it.

The zero (the 7-post measured-data contract's): the car's static equilibrium under gravity
with the posts at zero and no loader force. States are deviations from it, the loader
inputs are the loaders' whole forces (positive down, their mean included), so an effect's
signals (a bump stop's gap, a friction's velocity) are taken from that zero.

Cost: the held forces step in a Python loop (``car_stepping``: about 9 us a sub-step for the
F4's own parts, about 15 us with one or two effects: ``tests/bench/bench_car_stepping.py``), the linear response modally; without a nonlinear
effect a run is modal only. Cars that hold the same forces step together (``run_together``:
16 cars cost about three of one).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, PhysicsError
from ..lti import Lti
from ..modal import ModalSimulator, discretise_exact
from ..vehicle.config import VehicleConfig
from ..vehicle.statespace import AeroMode, car_lti, plant_lti
from .base import FORCE_FIELDS, Effect, LinearTerms, Signals, get_effect
from .corner_terms import CORNER_SIGNALS, fold_gains, force_columns, signal_rows, stiffness_gains
from .holds import sample_road_velocity
from .own_parts import own_parts
from .simulate import substeps_for_mass
from .car_stepping import CarMaps, EffectPlan, step_cars
from .stepping import held_forces
from .stiction import refuse_stick_slip

__all__ = ["CarEffect", "place_effect", "CarEffectSimulator", "CarSimResult", "car_with_effects", "car_substeps",
           "run_together", "MAX_TOGETHER",
           "CAR_STIFFNESS_STEP", "CAR_DAMPING_STEP", "CAR_MAX_SUBSTEPS"]

# omega h per sub-step for a held stiffness on a wheel (the one-corner rule's 0.3 is too coarse
# here: a 100 kN/m bump stop on the F4's rear wheel at 500 Hz, one sub-step, was fitted 5 % soft
# with a held-out residual 6 times the noise's; at 0.02 (8 sub-steps) 0.2 % and 5 % above it).
CAR_STIFFNESS_STEP = 0.02
# c h / mu per sub-step for a held damping slope, likewise (the one-corner 0.15 gave a 1.5 kN s/m
# damper knee at RL 2 sub-steps at 500 Hz and its knee velocity 3 % low; at 0.02, 10, 0.1 %).
CAR_DAMPING_STEP = 0.02
# At most this many sub-steps: an effect's max_slope is its bound over any travel (a cubic
# spring's at 50 mm, 60 sub-steps at 500 Hz for a fit's trial value), not over a record's.
CAR_MAX_SUBSTEPS = 16

@dataclass(frozen=True)
class CarEffect:
    """One effect of the library at one corner of the car, with its parameters (validated);
    ``at``: the axle it was placed at, when it sits there (``place_effect``: one per corner, or
    one across the axle with the right corner its ``partner``)."""

    effect: Effect
    corner: str
    params: Mapping[str, float] = field(default_factory=dict)
    at: str = ""
    partner: str = ""      # an effect across an axle (``across_axle``): the right corner, opposite the left

    @property
    def corners(self) -> tuple[str, ...]:
        """The corners whose forces it sets."""
        return (self.corner, self.partner) if self.partner else (self.corner,)

    @property
    def signed_corners(self) -> tuple[tuple[str, float], ...]:
        """Each corner it sets with the sign of its force there (across an axle: the right opposite)."""
        return tuple(zip(self.corners, (1.0, -1.0)))

    @classmethod
    def make(cls, name: str, corner: str, params: Mapping[str, float] | None = None) -> "CarEffect":
        effect = get_effect(name)
        return cls(effect, corner, effect.validate(params or {}, f"effects.{corner}"))

    @property
    def label(self) -> str:
        return f"{self.effect.name}[{self.at or self.corner}]"


def place_effect(config: VehicleConfig, effect: Effect, where: str, params: Mapping[str, float]
                 ) -> tuple[CarEffect, ...]:
    """The effect at a corner, or at an axle: an effect set per axle (``Effect.per_axle``) with
    the same parameters at each of its corners, one ``CarEffect`` per corner; one across the
    axle (``Effect.across_axle``) as one ``CarEffect`` at its left corner, the right its partner."""
    two = config.paired_axles
    if where in config.corner_names and not effect.across_axle:
        return (CarEffect(effect, where, params),)
    if where in two and (effect.per_axle or effect.across_axle):
        left, right = (config.corner_names[c] for c in config.axle_corners[config.axle_names.index(where)])
        if effect.across_axle:
            return (CarEffect(effect, left, params, at=where, partner=right),)
        return (CarEffect(effect, left, params, at=where), CarEffect(effect, right, params, at=where))
    places = (f"axles {two}" if effect.across_axle else
              f"corners {config.corner_names}" + (f" or axles {two}" if effect.per_axle else ""))
    raise ParameterError(f"effect {effect.name}[{where}]: the car {config.name!r} has {places}")


@dataclass(frozen=True)
class CarSimResult:
    """The car's outputs at t_k (``labels``: the plant's output labels) and the held forces."""

    outputs: NDArray[np.float64]             # (N, len(labels))
    labels: tuple[str, ...]
    forces: NDArray[np.float64]              # (N, n_nonlinear): each nonlinear effect's main force, first sub-step
    substeps: int
    states: NDArray[np.float64] | None = None   # (N, n_x) at t_k, where stepped (the car's own parts)

    def __getitem__(self, label: str) -> NDArray[np.float64]:
        return self.outputs[:, self.labels.index(label)]


def _corner_index(config: VehicleConfig, corner: str) -> int:
    if corner not in config.corner_names:
        raise ParameterError(f"effect corner {corner!r}: the car {config.name!r} has corners {config.corner_names}")
    return config.corner_names.index(corner)


def _apply_masses(config: VehicleConfig, placed: Sequence[tuple[CarEffect, LinearTerms]]) -> VehicleConfig:
    """The car with the linear effects' mass changes (each one corner's)."""
    unsprung = config.unsprung_mass_kg.astype(float).copy()
    body = config.body_mass_matrix.astype(float).copy()
    for ce, terms in placed:
        c = _corner_index(config, ce.corner)
        for key, delta in terms.quarter_car.items():
            if key == "unsprung_mass_kg":
                unsprung[c] += delta
            elif key == "sprung_mass_kg":
                # On the rigid body's coordinates: on a chassis that twists, the point mass's share
                # of the twist inertia is left out (y^2 of one half's mass, beside s (1 - s) Ixx).
                r = config.corner_rows[c]
                body += delta * np.outer(r, r)
    if np.any(unsprung <= 0) or np.any(np.linalg.eigvalsh(body) <= 0):
        raise ParameterError(f"{config.name}: the effects' mass changes leave a mass <= 0")
    return config.with_(unsprung_mass_kg=unsprung, body_mass_matrix=body)


def car_substeps(config: VehicleConfig, nonlinear: Sequence[CarEffect], dt_s: float) -> int:
    """Sub-steps per tick for the held nonlinear effects (each on its corner's wheel mass; 1 without any)."""
    return min(CAR_MAX_SUBSTEPS, max(
        [substeps_for_mass(float(config.unsprung_mass_kg[_corner_index(config, ce.corner)]),
                           [(ce.effect, ce.params)], dt_s, stiffness_step=CAR_STIFFNESS_STEP,
                           damping_step=CAR_DAMPING_STEP)
         for ce in nonlinear] or [1]))


def car_with_effects(config: VehicleConfig, effects: Sequence[CarEffect], *, added_mass: bool = False,
                     aero: AeroMode = "none") -> tuple[Lti, list[CarEffect]]:
    """The loader-driven car (default without the wings' apparent mass: still air) with the
    linear effects folded in, inputs ``road_m[c]``, ``loader_force_change_N[l]``,
    ``road_vel_mps[c]``, then the five forces of every corner (``<field>[c]``); and the
    nonlinear effects left to hold. ``added_mass``: the plant node's car (the wings' apparent
    mass in its mass matrix, their circulatory force from the loaders). ``aero`` other than
    "none": the car with its aero closed inside (``car_lti``; its apparent mass whatever
    ``added_mass``), the loader inputs then what holds it at trim (module docstring)."""
    linear, nonlinear = [], []
    for ce in effects:
        _corner_index(config, ce.corner)
        if "aero_N" in ce.effect.acts_on:
            raise ParameterError(f"effect {ce.label} acts on the wing's aero force: on the 7-post rig the loaders' "
                                 "measured forces are all the aero there is")
        terms = ce.effect.linear_terms(ce.params)
        if terms is None:
            nonlinear.append(ce)
        elif terms.aero_lag_s or terms.steady_downforce_N:
            raise ParameterError(f"effect {ce.label} changes the aero force: not a term of the loader-driven car")
        else:
            linear.append((ce, terms))
    config = _apply_masses(config, linear)
    lti = (plant_lti(config, added_mass=added_mass, corner_forces=True) if aero == "none"
           else car_lti(config, aero, corner_forces=True, loader_lag=True))
    n_drive = 2 * config.n_corners + len(config.loader_names)
    a, b, c, d = (np.array(m, float) for m in (lti.A, lti.B, lti.C, lti.D))
    columns = {name: force_columns(lti, name) for name in config.corner_names}
    mats = [a, b[:, :n_drive], c, d[:, :n_drive]]
    for ce, terms in linear:
        fold_gains(mats, columns[ce.corner], signal_rows(lti, ce.corner, n_drive), stiffness_gains(terms))
    a, b_u, c, d_u = mats
    labels = [f"{f}[{n}]" for n in config.corner_names for f in FORCE_FIELDS]
    out = Lti(a, np.hstack([b_u] + [columns[n][0] for n in config.corner_names]), c,
              np.hstack([d_u] + [columns[n][1] for n in config.corner_names]),
              list(lti.input_labels)[:n_drive] + labels, list(lti.output_labels), list(lti.state_labels))
    return out, nonlinear


def _padded(own, n_x: int):
    """The own parts' hinges on a state with more than the mechanical states (the aero-closed
    car's wake lags come after them and move no hinge)."""
    if own is None or own.rows_x.shape[1] == n_x:
        return own
    rows = np.zeros((own.rows_x.shape[0], n_x))
    rows[:, :own.rows_x.shape[1]] = own.rows_x
    return own._replace(rows_x=rows)


class CarEffectSimulator:
    """The loader-driven car with effects at its corners, at ``dt_s``: ``run(road, loaders)``, from the zero.

    The car is the linear car (``DiscreteCar``'s, the plant node's default) with the parts its
    file switches on in ``nonlinear`` (its own damper curves, bump stops, lift-off: ``own_parts``,
    the plant's ``NonlinearCar``'s hinges moved to the zero), held like the effects' forces."""

    def __init__(self, config: VehicleConfig, effects: Sequence[CarEffect], dt_s: float, *,
                 substeps: int | None = None, aero: AeroMode = "none") -> None:
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ParameterError(f"dt_s = {dt_s!r}: must be > 0")
        self.config, self.dt_s, self.aero = config, float(dt_s), aero
        self.sysc, self.nonlinear = car_with_effects(config, effects, aero=aero)
        refuse_stick_slip([(ce.effect, ce.params) for ce in self.nonlinear], "the whole car's simulator")
        self.labels = tuple(self.sysc.output_labels)
        self.own = _padded(own_parts(config, self.dt_s), self.sysc.nstates)
        self.substeps = int(substeps) if substeps else max(car_substeps(config, self.nonlinear, self.dt_s),
                                                           self.own.substeps if self.own else 1)
        if self.substeps < 1:
            raise ParameterError(f"substeps = {substeps!r}: must be >= 1")
        self._n_drive = 2 * config.n_corners + len(config.loader_names)
        h = self.dt_s / (self.substeps if self.holds else 1)
        self._ad, self._bd, _ = discretise_exact(self.sysc.A, self.sysc.B, h, "zoh")

    @property
    def holds(self) -> bool:
        """Whether a run holds forces over sub-steps (an effect's or the car's own nonlinear parts)."""
        return bool(self.nonlinear) or self.own is not None

    def _inputs(self, road_m: ArrayLike, loader_force_N: ArrayLike | None,
                road_vel_mps: ArrayLike | None = None) -> NDArray[np.float64]:
        cfg = self.config
        road = np.atleast_2d(np.asarray(road_m, float))
        if road.ndim != 2 or road.shape[1] != cfg.n_corners:
            raise PhysicsError(f"road_m is {road.shape}: need (N, {cfg.n_corners}), one column per corner")
        n = road.shape[0]
        loads = np.zeros((n, len(cfg.loader_names))) if loader_force_N is None else \
            np.asarray(loader_force_N, float).reshape(n, len(cfg.loader_names))
        if not (np.all(np.isfinite(road)) and np.all(np.isfinite(loads))):
            raise PhysicsError("road or loader forces hold a NaN or inf: nothing simulated")
        if road_vel_mps is None:
            rvel = np.column_stack([sample_road_velocity(road[:, i], self.dt_s) for i in range(cfg.n_corners)])
        else:
            rvel = np.asarray(road_vel_mps, float).reshape(road.shape)
            if not np.all(np.isfinite(rvel)):
                raise PhysicsError("post velocities hold a NaN or inf: nothing simulated")
        return np.hstack([road, loads, rvel])

    def run(self, road_m: ArrayLike, loader_force_N: ArrayLike | None = None, *,
            start: str = "rest", road_vel_mps: ArrayLike | None = None,
            outputs_at: str = "sample") -> CarSimResult:
        """Outputs at t_k for the posts ``road_m`` (N, n_corners) and the loaders' whole forces
        ``loader_force_N`` (N, n_loaders; positive down; none: no loader force).

        ``start``: ``"rest"`` at the zero; ``"static"`` at the linear car's equilibrium under the
        first sample's inputs (a record that begins with the loaders already pushing: the car
        has sagged under them before it); the nonlinear effects' forces there are not in it.
        ``road_vel_mps``: the posts' velocity (tyre damping; default: the backward difference of
        the samples). ``outputs_at``: ``"sample"``, the outputs at t_k with the inputs of sample k
        (a DAQ's samples of one instant); ``"previous"``, with those held over the tick before
        (the rig plant's left limits: its tyre loads, accelerations and ride heights at t_k)."""
        u, x0 = self._prepare(road_m, loader_force_N, start, road_vel_mps)
        if outputs_at not in ("sample", "previous"):
            raise ParameterError(f"outputs_at = {outputs_at!r}: must be 'sample' or 'previous'")
        left = outputs_at == "previous"
        if not self.holds:
            nd = self._n_drive
            d = np.asarray(self.sysc.D)[:, :nd]
            y = np.array(ModalSimulator(self._ad, self._bd[:, :nd], self.sysc.C, d).run(u, x0))
            return CarSimResult(_left_limits(y, u, d, left, self._rest(u)), self.labels,
                                np.zeros((len(u), 0)), 1)
        corners = {c for ce in self.nonlinear for c in ce.corners}
        if len(corners) == 1 and self.own is None:
            forces = self._one_corner_forces(u, x0, corners.pop(), [[dict(ce.params) for ce in self.nonlinear]])[0]
            return self._result(u, x0, forces, left)
        return self._stepped([self], [u], [x0], left)[0]

    def run_variants(self, road_m: ArrayLike, loader_force_N: ArrayLike | None,
                     variants: Sequence[Sequence[Mapping[str, float]]], *, start: str = "rest",
                     road_vel_mps: ArrayLike | None = None, outputs_at: str = "sample") -> list[CarSimResult]:
        """The car with the same nonlinear effects under other parameters (per variant, one
        mapping per effect in ``nonlinear`` order; all at one corner), stepped together by the
        one-corner kernel's batch: a finite-difference Jacobian costs about one run. The
        sub-steps are this simulator's, whatever a variant's own rule would ask."""
        corners = {c for ce in self.nonlinear for c in ce.corners}
        if len(corners) != 1 or any(len(v) != len(self.nonlinear) for v in variants) or self.own is not None:
            raise PhysicsError("run_variants: nonlinear effects at one corner, one parameter mapping each per variant, "
                               "on a car without its own nonlinear parts")
        u, x0 = self._prepare(road_m, loader_force_N, start, road_vel_mps)
        validated = [[ce.effect.validate(p, f"effects.{ce.corner}") for ce, p in zip(self.nonlinear, v)] for v in variants]
        left = outputs_at == "previous"
        return [self._result(u, x0, f, left) for f in self._one_corner_forces(u, x0, corners.pop(), validated)]

    def _prepare(self, road_m: ArrayLike, loader_force_N: ArrayLike | None, start: str,
                 road_vel_mps: ArrayLike | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        u = self._inputs(road_m, loader_force_N, road_vel_mps)
        nd = self._n_drive
        if start not in ("rest", "static"):
            raise ParameterError(f"start = {start!r}: must be 'rest' or 'static'")
        if start == "static" and road_vel_mps is None:   # at rest before: the first difference is 0
            u[0, nd - self.config.n_corners:] = 0.0
        x0 = self.sysc.equilibrium(self._rest(u)) if start == "static" else np.zeros(self._ad.shape[0])
        return u, x0

    def _rest(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """The first sample's inputs without post velocity: the car at rest before the record."""
        rest = u[0].copy()
        rest[self._n_drive - self.config.n_corners:self._n_drive] = 0.0
        return rest

    def _result(self, u: NDArray[np.float64], x0: NDArray[np.float64], forces: NDArray[np.float64],
                left: bool = False) -> CarSimResult:
        """The outputs at t_k with the forces held over every sub-step (re-run modally)."""
        ns = self.substeps
        u_all = np.hstack([np.repeat(u, ns, axis=0), forces])
        y = np.array(ModalSimulator(self._ad, self._bd, self.sysc.C, self.sysc.D).run(u_all, x0)[::ns])
        main = [self._main_column(ce) for ce in self.nonlinear]
        held = np.hstack([u, forces[ns - 1::ns]])      # what was held over the last sub-step before t_k+1
        return CarSimResult(_left_limits(y, held, np.asarray(self.sysc.D), left, self._rest(u), u_all[::ns]),
                            self.labels, forces[::ns][:, main], ns)

    def _main_column(self, ce: CarEffect) -> int:
        return self.config.corner_names.index(ce.corner) * len(FORCE_FIELDS) + FORCE_FIELDS.index(ce.effect.acts_on[0])

    def _one_corner_forces(self, u: NDArray[np.float64], x0: NDArray[np.float64], corner: str,
                           variants: Sequence[Sequence[Mapping[str, float]]]) -> list[NDArray[np.float64]]:
        """The held forces (per variant) of effects that all sit at one corner, by the one-corner simulator's
        kernel (``stepping.held_forces``: quiet stretches skipped, the same held-force scheme):
        in coordinates whose first four are that corner's signals, the road's response modal."""
        from scipy.linalg import null_space

        ns, nd, cfg = self.substeps, self._n_drive, self.config
        labels, inputs = list(self.labels), list(self.sysc.input_labels)
        rows = np.asarray(self.sysc.C)[[labels.index(f"{s}[{corner}]") for s in CORNER_SIGNALS]]
        t = np.vstack([rows, null_space(rows).T])             # x' = T x: x'[:4] the corner's signals
        base_col = cfg.corner_names.index(corner) * len(FORCE_FIELDS)
        fields = sorted({FORCE_FIELDS.index(f) for ce in self.nonlinear for f in ce.effect.acts_on})
        bf = self._bd[:, nd:][:, [base_col + f for f in fields]]
        k = len(variants)
        step = np.repeat(np.hstack([t @ self._ad @ np.linalg.inv(t), t @ bf])[None], k, axis=0)
        u_sub = np.repeat(u, ns, axis=0)
        base = ModalSimulator(self._ad, self._bd[:, :nd], rows, np.zeros((4, nd))).run(u_sub, x0)
        road = u_sub[:, inputs.index(f"road_m[{corner}]")]
        rvel = u_sub[:, inputs.index(f"road_vel_mps[{corner}]")]
        effects = [[(ce.effect, dict(p)) for ce, p in zip(self.nonlinear, v)] for v in variants]
        held, _ = held_forces(effects, step, step, np.repeat(np.asarray(base)[None], k, axis=0), road, rvel, fields)
        if not np.all(np.isfinite(held)):
            raise PhysicsError("the effects' forces diverged (a NaN or inf): the car with these effects is unstable")
        out = []
        for i in range(k):
            forces = np.zeros((len(u_sub), len(FORCE_FIELDS) * cfg.n_corners))
            forces[:, [base_col + f for f in fields]] = held[i]
            out.append(forces)
        return out

    def _pieces(self, u: NDArray[np.float64]) -> dict:
        """This car's part of a batch's fused maps (``car_stepping.CarMaps``, unstacked) on the
        inputs ``u`` (N, n_u), its effects' plan (parameters of this car) and the force columns used."""
        nd, cfg, own = self._n_drive, self.config, self.own
        labels, inputs = list(self.labels), list(self.sysc.input_labels)
        c = np.asarray(self.sysc.C)
        used: list[int] = list(own.columns) if own else []
        plan = []
        for ce in self.nonlinear:
            slots = []
            for corner, sign in ce.signed_corners:
                base = cfg.corner_names.index(corner) * len(FORCE_FIELDS)
                for field_name in ce.effect.acts_on:
                    col = base + FORCE_FIELDS.index(field_name)
                    if col not in used:
                        used.append(col)
                    slots.append((FORCE_FIELDS.index(field_name), used.index(col), sign))
            road_i = inputs.index(f"road_m[{ce.corner}]"), inputs.index(f"road_vel_mps[{ce.corner}]")
            plan.append(EffectPlan(ce.effect, dict(ce.params), road_i, tuple(slots)))
        n = self._ad.shape[0]
        rows = np.vstack([signal_rows_of(c, labels, ce) for ce in self.nonlinear] or [np.zeros((0, n))])
        drive = u @ self._bd[:, :nd].T
        be = self._bd[:, nd:][:, used]
        if own:
            hx, hu = own.rows_x, u @ own.rows_u.T - own.offset
            bh, br = (m @ own.weight for m in self._own_holds())
        else:
            hx, hu, bh, br = np.zeros((0, n)), np.zeros((len(u), 0)), np.zeros((n, 0)), np.zeros((n, 0))
        return dict(g=np.vstack([self._ad, rows, hx, hx @ self._ad]),
                    pre=np.hstack([drive, np.zeros((len(u), rows.shape[0])), hu, drive @ hx.T + hu]),
                    inputs=u, be=be, hbe=hx @ be, hbh=hx @ bh, b2=np.hstack([bh - br, br]),
                    plan=plan, used=used)

    def _batch_key(self) -> tuple:
        """What cars stepped together must share: sub-steps, effects (and where), own hinges."""
        own = None if self.own is None else (self.own.columns, self.own.rows_x.shape)
        return (self.substeps, tuple((ce.effect.name, ce.signed_corners) for ce in self.nonlinear), own,
                self._ad.shape)

    def _stepped(self, cars: Sequence["CarEffectSimulator"], us: Sequence[NDArray[np.float64]],
                 x0s: Sequence[NDArray[np.float64]], left: bool) -> list[CarSimResult]:
        """``cars`` (this one first, each ``_batch_key`` equal) stepped together (``car_stepping``)."""
        pieces = [car._pieces(u) for car, u in zip(cars, us)]
        one = len(cars) == 1
        maps = CarMaps(*(np.stack([p[k] for p in pieces], axis=1 if k in ("pre", "inputs") else 0)
                         for k in ("g", "pre", "inputs", "be", "hbe", "hbh", "b2")),
                       n_signals=4 * len(self.nonlinear))
        plan = [EffectPlan(e.effect, e.params if one else
                           {k: np.array([p["plan"][i].params[k] for p in pieces]) for k in e.params},
                           e.road_columns, e.slots) for i, e in enumerate(pieces[0]["plan"])]
        states, held, hinges = step_cars(maps, plan, np.stack(x0s), self.substeps)
        if not (np.all(np.isfinite(states)) and np.all(np.isfinite(held))):
            raise PhysicsError("the effects' forces diverged (a NaN or inf): the car with these effects is unstable")
        used, out = pieces[0]["used"], []
        for k, (car, u) in enumerate(zip(cars, us)):
            f = np.zeros((len(u), 2, len(FORCE_FIELDS) * car.config.n_corners))
            f[:, :, used] = held[:, :, k]
            if car.own is not None:
                f[:, :, list(car.own.columns)] += hinges[:, :, k] @ car.own.weight.T
            out.append(car._stepped_result(u, states[:, k], f[:, 0], f[:, 1], left))
        return out

    def _stepped_result(self, u: NDArray[np.float64], states: NDArray[np.float64], first: NDArray[np.float64],
                        last: NDArray[np.float64], left: bool) -> CarSimResult:
        """The outputs at t_k from the states and the forces of each sample's first and last sub-steps."""
        d = np.asarray(self.sysc.D)
        at_sample = np.hstack([u, first])
        y = states @ np.asarray(self.sysc.C).T + at_sample @ d.T
        main = [self._main_column(ce) for ce in self.nonlinear]
        return CarSimResult(_left_limits(y, np.hstack([u, last]), d, left, self._rest(u), at_sample),
                            self.labels, first[:, main], self.substeps, states)

    def engagement(self, result: CarSimResult, road_m: ArrayLike, loader_force_N: ArrayLike | None = None,
                   road_vel_mps: ArrayLike | None = None) -> NDArray[np.float64] | None:
        """The share of ``result``'s samples each of the car's own hinges was engaged in (a closed
        stop, a damper curve's slope in use); None without own parts."""
        if self.own is None:
            return None
        if result.states is None:
            raise PhysicsError("engagement: a run of this simulator (its states at t_k) is needed")
        own, u = self.own, self._inputs(road_m, loader_force_N, road_vel_mps)
        return np.mean(result.states @ own.rows_x.T + u @ own.rows_u.T - own.offset > 0.0, axis=0)

    def equivalent(self, engaged: NDArray[np.float64] | None) -> "CarEffectSimulator":
        """This car with its own parts' hinges as linear springs and dampers weighted by ``engaged``
        (``engagement`` of a run: equivalent linearisation about it), its held effects left out:
        a linear car that responds like this one on that run, run modally. Without own parts, the
        linear car itself (the held effects left out too)."""
        a, b = np.asarray(self.sysc.A, float), np.asarray(self.sysc.B, float).copy()
        if self.own is not None and engaged is not None:
            own, nd = self.own, self._n_drive
            b_own = b[:, [nd + c for c in own.columns]] @ own.weight * engaged        # (n_x, n_hinges)
            a = a + b_own @ own.rows_x
            b[:, :nd] += b_own @ own.rows_u
        linear = copy.copy(self)
        linear.sysc = Lti(a, b, self.sysc.C, self.sysc.D, self.sysc.input_labels, self.sysc.output_labels,
                          self.sysc.state_labels)
        linear.nonlinear, linear.own, linear.substeps = [], None, 1
        linear._ad, linear._bd, _ = discretise_exact(a, b, self.dt_s, "zoh")
        return linear

    def _own_holds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(B_held, B_ramp) of the own parts' force columns at the sub-step: a force held at its start
        value, and the part of the end value's change that a ramp to it adds (``discretise_exact``'s FOH B1)."""
        cols = [self._n_drive + c for c in self.own.columns]
        h = self.dt_s / self.substeps
        _, b0, b1 = discretise_exact(self.sysc.A, np.asarray(self.sysc.B)[:, cols], h, "foh")
        return b0 + b1, b1


MAX_TOGETHER = 16   # cars per batch: a sub-step's stacked products grow with it (25: ~4x one car's)


def run_together(runs: Sequence[tuple[CarEffectSimulator, ArrayLike | None]], road_m: ArrayLike, *,
                 start: str = "rest", road_vel_mps: ArrayLike | None = None,
                 outputs_at: str = "sample") -> list[CarSimResult]:
    """``CarEffectSimulator.run`` of each (simulator, its loader forces) on the same posts, the cars
    that hold forces stepped together (``car_stepping``: the same effects at the same places and
    the same own parts, each with its own matrices, parameters and loads), at most
    ``MAX_TOGETHER`` at a time; the rest, and a car alone, by its own ``run``. A car stepped in a
    batch and alone agree to rounding (~1e-15 of its outputs)."""
    if outputs_at not in ("sample", "previous"):
        raise ParameterError(f"outputs_at = {outputs_at!r}: must be 'sample' or 'previous'")
    out: list[CarSimResult | None] = [None] * len(runs)
    groups: dict[tuple, list[int]] = {}
    for i, (sim, _) in enumerate(runs):
        if sim.holds:
            groups.setdefault(sim._batch_key(), []).append(i)
    for members in groups.values():
        for at in range(0, len(members), MAX_TOGETHER):
            batch = members[at:at + MAX_TOGETHER]
            if len(batch) < 2:
                continue
            cars = [runs[i][0] for i in batch]
            prepared = [car._prepare(road_m, runs[i][1], start, road_vel_mps) for car, i in zip(cars, batch)]
            results = cars[0]._stepped(cars, [u for u, _ in prepared], [x0 for _, x0 in prepared],
                                       outputs_at == "previous")
            for i, result in zip(batch, results):
                out[i] = result
    for i, (sim, loads) in enumerate(runs):
        if out[i] is None:
            out[i] = sim.run(road_m, loads, start=start, road_vel_mps=road_vel_mps, outputs_at=outputs_at)
    return out


def signal_rows_of(c: NDArray[np.float64], labels: Sequence[str], ce: CarEffect) -> NDArray[np.float64]:
    """The output rows (4, n) of the effect's signals (``CORNER_SIGNALS``): its corner's, or across
    an axle the left corner's minus the right's."""
    rows = c[[labels.index(f"{s}[{ce.corner}]") for s in CORNER_SIGNALS]]
    if ce.partner:
        rows = rows - c[[labels.index(f"{s}[{ce.partner}]") for s in CORNER_SIGNALS]]
    return rows


def _left_limits(y: NDArray[np.float64], held: NDArray[np.float64], d: NDArray[np.float64], left: bool,
                 rest: NDArray[np.float64], at_sample: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """With ``left`` (``outputs_at="previous"``): each output's feedthrough taken with what was
    held just before t_k (the last sub-step of the tick before; at k = 0 the car at rest:
    ``rest``, the first inputs without post velocity, no effect force)."""
    if not left:
        return np.ascontiguousarray(y)
    now = held if at_sample is None else at_sample
    first = np.zeros(now.shape[1])
    first[:rest.size] = rest
    before = np.vstack([first[None], held[:-1]])
    return np.ascontiguousarray(y + (before - now) @ d.T)
