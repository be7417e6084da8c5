"""The quarter car with effects, offline: exact linear part, held nonlinear forces.

Integrator (stated, the same offline and streaming, ``truth_car.TruthQuarterCar``):

* The nominal car and every *linear* effect form one LTI system (``lti.effect_ss``),
  discretised exactly (ZOH, ``modal.discretise_exact``) with the road held over each step
  as ``input_hold`` says (``holds``: zoh, foh or cubic).
* *Nonlinear* effects (damper asymmetry, friction, bump stop) are evaluated at the
  state at the start of each (sub)step and held over it: exponential Euler, first
  order in the step for the nonlinear force only. The step is divided into
  ``substeps`` (chosen from each effect's ``max_slope`` so that the held force's
  stiffness and damping stay small against the unsprung mass: omega h <= 0.3,
  c h / mu <= 0.15: a sharp friction's slope F / v_s, held, biased its fitted force by
  0.35 % and its break-out velocity by +40 % at 0.5). ``scheme_error`` measures the error
  against 32 sub-steps. Effect forces are held whatever the road's hold.

Aero loop (``aero``): ``internal`` closes Theodorsen inside the continuous model (the
force follows the heave velocity at every instant: a car on a road, or a rig whose
loaders act continuously); ``sampled`` is the rig's node graph (``sampled_loop``);
``external`` takes ``downforce_N`` from outside (the plant node); ``none`` has no wing.

The linear response is computed by ``ModalSimulator`` (C loops), and only the nonlinear
force feedback is stepped in Python (``stepping``), in modal coordinates and batched over
parameter variants (``run_batch``: a finite-difference Jacobian costs about one
simulation). A 40 s, 1 kHz record with a nonlinear effect takes ~0.3 s, without one ~0.02 s.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..aero import TimeDomainModel
from ..discretise import Method, sample_circulatory
from ..errors import ParameterError, PhysicsError
from ..modal import ModalSimulator, discretise_exact
from ..params import RigParams
from .base import FORCE_FIELDS, SIGNAL_INPUTS, Effect, Signals
from .effect_set import EffectSet
from .holds import INPUT_HOLDS, InputHold, cubic_derivatives, cubic_generator, cubic_segments, road_slope, \
    sample_road_velocity
from .lti import MODEL_OUTPUTS, N_MECH, AeroMode, SimResult, effect_ss
from .sampled_loop import SampledLoop, run_sampled
from .stepping import feedback_loop

__all__ = ["EffectSimulator", "run_batch", "scheme_error", "substeps_for_mass"]


# Sub-step limits for a held nonlinear force: omega h (stiffness) and c h / mu (damping).
STIFFNESS_STEP, DAMPING_STEP = 0.3, 0.15


def _substeps_for(rig: RigParams, effects: EffectSet, dt_s: float) -> int:
    return substeps_for_mass(rig.quarter_car.unsprung_mass_kg, effects.nonlinear(), dt_s)


def substeps_for_mass(mu: float, nonlinear: Sequence[tuple[Effect, Mapping[str, float]]], dt_s: float, *,
                      stiffness_step: float = STIFFNESS_STEP, damping_step: float = DAMPING_STEP) -> int:
    """Sub-steps per step for nonlinear effects held on a wheel of mass ``mu`` [kg] (the
    limits above unless given, from each effect's ``max_slope``, and its ``max_step_s``); at most 64."""
    need = 1
    for effect, p in nonlinear:
        k, c = effect.max_slope(p)
        need = max(need, math.ceil(dt_s * math.sqrt(max(k, 0.0) / mu) / stiffness_step),
                   math.ceil(dt_s * c / mu / damping_step), math.ceil(dt_s / effect.max_step_s(p) - 1e-9))
    return int(min(need, 64))


class EffectSimulator:
    """Offline simulator of (rig, effects) at ``dt_s``: ``run(road) -> SimResult``, from rest.

    ``aero``: ``internal`` (Theodorsen closed inside, no loop delay: a car on the road,
    or a DAQ record of a rig whose loaders act continuously), ``sampled`` (the node
    graph's sampled aero loop at ``dt_s``, its filter sampled by ``discretisation`` /
    ``prewarp_hz`` as the aero node's parameters say; module docstring), ``external``
    (``downforce_N`` from outside, as the plant node), ``none``. ``input_hold``: the road
    between samples (module docstring); ``foh`` is not the sampled loop's (its posts hold).
    """

    def __init__(self, rig: RigParams, effects: EffectSet | None, dt_s: float, *, aero: AeroMode = "internal",
                 model: TimeDomainModel = "jones_low_k", substeps: int | None = None,
                 discretisation: Method = "tustin", prewarp_hz: float | None = None,
                 input_hold: InputHold = "zoh") -> None:
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ParameterError(f"dt_s = {dt_s!r}: must be > 0")
        if aero not in ("internal", "sampled", "external", "none"):
            raise ParameterError(f"aero = {aero!r}: must be 'internal', 'sampled', 'external' or 'none'")
        if input_hold not in INPUT_HOLDS:
            raise ParameterError(f"input_hold = {input_hold!r}: must be 'zoh', 'foh' or 'cubic'")
        if input_hold != "zoh" and aero in ("sampled", "external"):
            raise ParameterError(f"input_hold = {input_hold!r} with aero = {aero!r}: the rig's loop holds each "
                                 "tick's road (its posts do); an interpolating hold is for a record of a continuous road")
        self.rig, self.effects, self.dt_s, self.aero = rig, effects or EffectSet(), float(dt_s), aero
        self.input_hold = input_hold
        self.sysc = effect_ss(rig, self.effects.linear_terms(), "external" if aero == "sampled" else aero, model)
        self._nonlinear = self.effects.nonlinear()
        self.substeps = int(substeps) if substeps else _substeps_for(rig, self.effects, self.dt_s)
        if self.substeps < 1:
            raise ParameterError(f"substeps = {substeps!r}: must be >= 1")
        h = self.dt_s / (self.substeps if self._nonlinear else 1)
        self.h_s = h
        self._ad, self._bd, _ = discretise_exact(self.sysc.A, self.sysc.B, h, "zoh")
        self._b1 = np.zeros_like(self._bd)  # the road's ramp over a step (first-order hold)
        forces = slice(2, 2 + len(FORCE_FIELDS))
        # Known force inputs follow the road's hold (a DAQ samples them too); effect forces are held.
        self._bk0, self._bk1 = self._bd[:, forces].copy(), np.zeros_like(self._bd[:, forces])
        if input_hold != "zoh":
            _, b0, b1 = discretise_exact(self.sysc.A, self.sysc.B[:, :1], h, "foh")
            self._bd[:, 0], self._b1[:, 0] = b0[:, 0], b1[:, 0]
            _, self._bk0, self._bk1 = discretise_exact(self.sysc.A, self.sysc.B[:, forces], h, "foh")
        self._g_cubic = cubic_generator(self.sysc.A, self.sysc.B[:, :2], h) if input_hold == "cubic" else None
        self._c, self._d = np.asarray(self.sysc.C, float), np.asarray(self.sysc.D, float)
        used = sorted({FORCE_FIELDS.index(f) for e, _ in self._nonlinear for f in e.acts_on})
        self._used = used
        self._force_sim: ModalSimulator | None = None
        self._loop = (SampledLoop(self, sample_circulatory(rig.wing, self.dt_s, discretisation, prewarp_hz, model))
                      if aero == "sampled" else None)

    # ---- offline -----------------------------------------------------------------------
    def _extra_inputs(self, n: int, downforce_N: ArrayLike | None) -> list[NDArray[np.float64]]:
        if self.aero != "external":
            return []
        return [np.zeros(n) if downforce_N is None else np.broadcast_to(np.asarray(downforce_N, float), (n,))]

    def run(self, road_m: ArrayLike, downforce_N: ArrayLike | None = None,
            known_forces: ArrayLike | None = None) -> SimResult:
        return run_batch([self], road_m, downforce_N, known_forces)[0]

    def _driving(self, road_cols: list[int], known: bool) -> tuple[NDArray[np.float64], ...]:
        """(B0, B1, D) of the driving inputs: the road columns (for ``cubic`` the road's four
        derivatives at the step's start), then the known forces if any."""
        if self._g_cubic is not None:
            g = self._g_cubic
            b0, b1 = g, np.zeros_like(g)
            d = np.hstack([self._d[:, :2], np.zeros((self._d.shape[0], 2))])
        else:
            b0, b1, d = self._bd[:, road_cols], self._b1[:, road_cols], self._d[:, road_cols]
        if not known:
            return b0, b1, d
        forces = slice(2, 2 + len(FORCE_FIELDS))
        return np.hstack([b0, self._bk0]), np.hstack([b1, self._bk1]), np.hstack([d, self._d[:, forces]])

    def force_response(self, forces: ArrayLike) -> NDArray[np.float64]:
        """Outputs (N, len(MODEL_OUTPUTS)) of the linear part to held ``FORCE_FIELDS`` inputs
        (N, 5) from rest with no road: the sensitivity of the outputs to an added force
        (the nonlinear effects' own feedback is left out, a linearisation)."""
        if self._loop is not None:
            return self._loop.force_response(np.asarray(forces, float))
        if self._force_sim is None:
            ad, bd, _ = discretise_exact(self.sysc.A, self.sysc.B, self.dt_s, "zoh")
            self._force_sim = ModalSimulator(ad, bd[:, 2:7], self._c, self._d[:, 2:7])
        return self._force_sim.run(np.asarray(forces, float))


def run_batch(sims: Sequence[EffectSimulator], road_m: ArrayLike, downforce_N: ArrayLike | None = None,
              known_forces: ArrayLike | None = None) -> list[SimResult]:
    """Run several simulators (same effect names, e.g. finite-difference variants) on one road.

    The nonlinear feedback of all of them advances in one Python loop (numpy over the
    variants), so K variants cost little more than one. ``known_forces`` (N, 5), in
    ``FORCE_FIELDS`` order, are forces applied to the car that are inputs, not effects
    (a rig actuator between the masses, a loader on the body), held over each step.
    """
    road = np.asarray(road_m, float)
    n = road.size
    known = None if known_forces is None else np.asarray(known_forces, float)
    if known is not None and known.shape != (n, len(FORCE_FIELDS)):
        raise PhysicsError(f"run_batch: known forces are {known.shape}, need ({n}, {len(FORCE_FIELDS)})")
    _check_batch(sims, known)
    first = sims[0]
    dt = first.dt_s
    foh, cubic = first.input_hold == "foh", first.input_hold == "cubic"
    rvel = road_slope(road, dt) if foh else sample_road_velocity(road, dt, first.input_hold)
    ns = first.substeps if first._nonlinear else 1
    if first.aero == "sampled":
        return run_sampled(sims, road, rvel, ns)
    coeffs = cubic_segments(road, dt) if cubic else None
    u_road = (cubic_derivatives(coeffs, 0.0) if cubic else
              np.column_stack([road, rvel] + first._extra_inputs(n, downforce_N)))
    road_cols = [0, 1] + ([7] if first.aero == "external" else [])
    if known is not None:  # the known forces drive the car with the road: inputs of the linear part
        u_road = np.column_stack([u_road, known])
    # The road's tyre-damping feedthrough at t_k wants the road's velocity there, not the slope
    # of the segment after it (a first-order hold's velocity jumps at each sample).
    rvel_fix = (sample_road_velocity(road, dt, "foh") - rvel) if foh and road.size > 1 else None
    drives = [s._driving(road_cols, known is not None) for s in sims]
    if not first._nonlinear:
        return [SimResult(_fix_rvel(np.array(ModalSimulator(s._ad, b0, s._c, d, b1).run(u_road)), s, rvel_fix),
                          np.zeros((n, len(FORCE_FIELDS))), 1) for s, (b0, b1, d) in zip(sims, drives)]
    u_sub = _substep_inputs(u_road, road, coeffs, ns, dt, first.input_hold, known is not None)
    sub_rvel = u_sub[:, 1] if cubic else np.repeat(rvel, ns)
    return _run_nonlinear(sims, drives, u_sub, sub_rvel, ns, rvel_fix)


def _check_batch(sims: Sequence[EffectSimulator], known: NDArray[np.float64] | None) -> None:
    """The simulators of one batch step together: the same effects, step, hold and aero loop."""
    first = sims[0]
    names = [tuple(e.name for e, _ in s._nonlinear) for s in sims]
    if any(nm != names[0] for nm in names) or any(s.substeps != first.substeps or s.dt_s != first.dt_s for s in sims):
        raise PhysicsError("run_batch: simulators must share nonlinear effects, dt and substeps")
    if any(s.input_hold != first.input_hold for s in sims):
        raise PhysicsError("run_batch: simulators must share the input hold")
    if any((s.aero == "sampled") != (first.aero == "sampled") for s in sims):
        raise PhysicsError("run_batch: simulators must share the aero loop")
    if first.aero == "sampled" and known is not None:
        raise PhysicsError("run_batch: known force inputs are not modelled in the rig's sampled loop")


def _substep_inputs(u_road: NDArray[np.float64], road: NDArray[np.float64], coeffs: NDArray[np.float64] | None,
                    ns: int, dt: float, hold: InputHold, known: bool) -> NDArray[np.float64]:
    """The inputs at each of the ``ns`` sub-steps of every step: held (``zoh``), or the road
    (and the known forces) on their segment's line (``foh``) or cubic (``cubic``)."""
    n = road.size
    u_sub = np.repeat(u_road, ns, axis=0)
    if hold == "zoh":
        return u_sub
    at = np.arange(n * ns) / ns
    if hold == "cubic":
        tau = np.tile(np.arange(ns) * dt / ns, n)
        u_sub[:, :4] = cubic_derivatives(np.repeat(coeffs, ns, axis=0), tau)
    else:
        u_sub[:, 0] = np.interp(at, np.arange(n), road)
    for j in range(u_road.shape[1] - len(FORCE_FIELDS), u_road.shape[1]) if known else ():
        u_sub[:, j] = np.interp(at, np.arange(n), u_road[:, j])
    return u_sub


def _run_nonlinear(sims: Sequence[EffectSimulator], drives: list[tuple[NDArray[np.float64], ...]],
                   u_sub: NDArray[np.float64], sub_rvel: NDArray[np.float64], ns: int,
                   rvel_fix: NDArray[np.float64] | None) -> list[SimResult]:
    """The road's response of each variant (modal), the held forces of all variants stepped
    together (``stepping``), then each variant's outputs with its forces as inputs."""
    bases = [ModalSimulator(s._ad, b0, np.eye(s._ad.shape[0])[:N_MECH], np.zeros((N_MECH, b0.shape[1])), b1).run(u_sub)
             for s, (b0, b1, _d) in zip(sims, drives)]
    forces, _ = feedback_loop(sims, np.stack(bases), u_sub[:, 0], sub_rvel)  # (K, N*ns, nf)
    n = u_sub.shape[0] // ns
    results = []
    for i, (s, (b0, b1, d)) in enumerate(zip(sims, drives)):
        held = [2 + j for j in s._used]
        u_all = np.column_stack([u_sub, forces[i]])
        full = ModalSimulator(s._ad, np.hstack([b0, s._bd[:, held]]), s._c, np.hstack([d, s._d[:, held]]),
                              np.hstack([b1, np.zeros((b1.shape[0], len(held)))])).run(u_all)
        full = _fix_rvel(np.array(full[::ns]), s, rvel_fix)
        f5 = np.zeros((n, len(FORCE_FIELDS)))
        f5[:, s._used] = forces[i, ::ns]
        results.append(SimResult(np.ascontiguousarray(full), f5, ns))
    return results


def _fix_rvel(y: NDArray[np.float64], sim: "EffectSimulator", fix: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """Outputs with the road velocity's feedthrough at t_k taken at the sample (central), not
    the segment's slope (first-order hold only; ``fix`` = central - slope)."""
    if fix is not None:
        y += np.outer(fix, sim._d[:, 1])
    return np.ascontiguousarray(y)


def scheme_error(rig: RigParams, effects: EffectSet, road_m: ArrayLike, dt_s: float,
                 reference_substeps: int = 32) -> dict[str, float]:
    """Max |difference| per output of the held-force scheme against ``reference_substeps``
    sub-steps per sample (a converged reference for the nonlinear part)."""
    a = EffectSimulator(rig, effects, dt_s).run(road_m)
    b = EffectSimulator(rig, effects, dt_s, substeps=reference_substeps).run(road_m)
    return {name: float(np.max(np.abs(a[name] - b[name]))) for name in MODEL_OUTPUTS}


def _check_signal_order() -> None:  # the simulator reads Signals positionally
    assert SIGNAL_INPUTS[:4] == Signals._fields[:4]


_check_signal_order()
