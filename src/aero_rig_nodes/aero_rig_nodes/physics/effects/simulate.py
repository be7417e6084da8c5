"""The quarter car with effects: exact linear part, held nonlinear forces.

Long (~760 lines) because it still holds the LTI assembly, the input holds, the sampled
aero loop and the truth car together; they are to become corner-force terms of the one car
model (``physics.vehicle``), which the whole-car discrepancy loop needs.

Integrator (stated, the same offline and streaming):

* The nominal car (``quarter_car.mechanical_ss``, the wing's added mass in the sprung
  mass), the Theodorsen circulatory force (``aero.circulatory_ss``, closed inside, or
  taken from outside as in the node graph) and every *linear* effect (parameter errors,
  tyre damping, ground effect, aero lag) form one LTI system, discretised exactly
  (ZOH, ``modal.discretise_exact``) with the road held over each step.
* *Nonlinear* effects (damper asymmetry, friction, bump stop) are evaluated at the
  state at the start of each (sub)step and held over it: exponential Euler, first
  order in the step for the nonlinear force only. The step is divided into
  ``substeps`` (chosen from each effect's ``max_slope`` so that the held force's
  stiffness and damping stay small against the unsprung mass: omega h <= 0.3,
  c h / mu <= 0.15: a sharp friction's slope F / v_s, held, biased its fitted force by
  0.35 % and its break-out velocity by +40 % at 0.5). ``scheme_error`` measures the error
  against 32 sub-steps.
* The road between samples (``input_hold``): ``zoh`` holds each sample over its step
  (the rig's posts do: a bag's road); ``foh`` joins the samples by straight lines (a DAQ
  record: samples of a continuous road; holding them would put a half-sample delay on
  the input) or ``cubic`` (a cubic Hermite segment through the samples with central-difference
  slopes: interpolation error O(dt^4), not O(dt^2), which matters at 500 Hz and 5 um noise;
  the road and its velocity enter exactly through a polynomial generator in the
  discretisation). The road velocity (tyre damping) is then the backward difference of the
  held samples (``zoh``, from 0 before the first: ``road_velocity``) or the slope of
  each segment (``foh``), held over the step. Effect forces are held either way.

Aero loop (``aero``): ``internal`` closes Theodorsen inside the continuous model (the
force follows the heave velocity at every instant: a car on a road, or a rig whose
loaders act continuously); ``sampled`` is the rig's node graph (``physics.loop``): the
aero loader's force over [t_k, t_k+1) is the discrete Theodorsen filter
(``discretise.sample_circulatory``, as the aero node runs it) on the heave velocity
sampled at t_k, held by the plant over the tick, with the wing's added mass in the
sprung mass. Still LTI without nonlinear effects: the car's ZOH map and the filter
form one discrete closed loop (``node_loop_ss``'s form, here with the linear
effects), run modally. With nonlinear effects the filter steps once per tick and the
held forces per sub-step. In ``sampled`` mode the outputs follow the rig's recording
(``analysis.from_bag``): accelerations, and the added-mass part m_a y1'' of
``aero_force_N``, are left limits at t_k (the inputs held over the tick before, as
CornerState k and AeroLoad k carry them); the tyre load is the right limit (road of
t_k), as the bag conversion rebuilds it. ``external`` takes ``downforce_N`` from
outside (the plant node); ``none`` has no wing at all.

Offline (``EffectSimulator.run``) the linear response is computed by
``ModalSimulator`` (C loops), and only the nonlinear force feedback is stepped in
Python, in modal coordinates and batched over parameter variants (``run_batch``:
a finite-difference Jacobian costs about one simulation). A 40 s, 1 kHz record with a
nonlinear effect takes ~0.3 s, without one ~0.02 s.

``TruthQuarterCar`` is the streaming twin with ``DiscreteQuarterCar``'s interface
(``step(road_m, downforce_N) -> CornerState``) for a plant node playing a real car.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Sequence

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from ..aero import TimeDomainModel, added_mass_kg, circulatory_ss, steady_downforce_N
from ..discretise import Method, sample_circulatory
from ..errors import ParameterError, PhysicsError
from ..modal import ModalSimulator, discretise_exact
from ..params import RigParams
from ..quarter_car import CornerState
from ..quarter_car import OUTPUTS, SPRUNG_VEL, mechanical_ss
from ..response import static_tire_load_N
from .base import FORCE_FIELDS, SIGNAL_INPUTS, LinearTerms, Signals
from .effect_set import EffectSet
from .stepping import held_forces

__all__ = ["AeroMode", "InputHold", "INPUT_HOLDS", "MODEL_OUTPUTS", "road_slope", "sample_road_velocity", "static_outputs", "SIM_INPUTS", "road_velocity", "effect_ss", "SimResult",
           "EffectSimulator", "run_batch", "TruthQuarterCar", "scheme_error"]

AeroMode = Literal["internal", "sampled", "external", "none"]
InputHold = Literal["zoh", "foh", "cubic"]
INPUT_HOLDS = ("zoh", "foh", "cubic")
SIM_INPUTS = ("road_m", "road_vel_mps") + FORCE_FIELDS
MODEL_OUTPUTS = OUTPUTS + ("aero_force_N", "aero_circulatory_N")
_N_MECH = 4
_ACC_ROWS = [MODEL_OUTPUTS.index("sprung_acc_mps2"), MODEL_OUTPUTS.index("unsprung_acc_mps2")]
_AERO_ROW = MODEL_OUTPUTS.index("aero_force_N")
_DOWNFORCE_IN = len(SIM_INPUTS)  # the held loader force's column in the external system's inputs


def road_velocity(road_m: ArrayLike, dt_s: float) -> NDArray[np.float64]:
    """Backward difference of the held road samples [m/s]; the road was at 0 before the
    first sample (a run starts from rest at the rig's zero, as ``TruthQuarterCar`` does)."""
    road = np.asarray(road_m, float)
    return np.diff(road, prepend=0.0) / dt_s


def static_outputs(rig: RigParams, effects: EffectSet | None = None, aero: AeroMode = "internal"
                   ) -> NDArray[np.float64]:
    """The static equilibrium under the steady downforce, from the rig's zero with no aero
    load (the measured-data contract's zero), per ``MODEL_OUTPUTS`` column.

    The simulators' outputs are deviations from this equilibrium; a record's channels are
    the sum. D = D0 (the wing's, unless ``aero="none"``) + the effects' steady-downforce
    change, on the quarter car with the effects' parameter changes: sprung -D (1/ks + 1/kt),
    unsprung -D / kt, tyre load change and aero force +D, compressions D / ks and D / kt.
    Ride-height effects (ground effect) are defined about this point and add nothing here.
    """
    terms = (effects or EffectSet()).linear_terms()
    qc = terms.apply(rig.quarter_car)
    d = (steady_downforce_N(rig.wing) if aero != "none" else 0.0) + terms.steady_downforce_N
    ks, kt = qc.suspension_stiffness_Npm, qc.tire_stiffness_Npm
    out = np.zeros(len(MODEL_OUTPUTS))
    for name, value in (("sprung_disp_m", -d * (1.0 / ks + 1.0 / kt)), ("unsprung_disp_m", -d / kt),
                        ("suspension_compression_m", d / ks), ("tire_compression_m", d / kt),
                        ("tire_load_change_N", d), ("aero_force_N", d)):
        out[MODEL_OUTPUTS.index(name)] = value
    return out


def sample_road_velocity(road_m: ArrayLike, dt_s: float, hold: InputHold = "zoh") -> NDArray[np.float64]:
    """The road's velocity at each sample [m/s] as the hold sees it: the backward difference of
    the held samples (``zoh``), the central difference of a continuous road's samples otherwise."""
    road = np.asarray(road_m, float)
    if hold == "zoh" or road.size < 2:
        return road_velocity(road, dt_s)
    return np.gradient(road, dt_s)


def road_slope(road_m: ArrayLike, dt_s: float) -> NDArray[np.float64]:
    """Slope of each straight segment of a first-order-held road [m/s]: (r[k+1] - r[k]) / dt
    over [t_k, t_k+1); the last sample's segment continues the one before."""
    road = np.asarray(road_m, float)
    if road.size < 2:
        return np.zeros(road.size)
    slope = np.diff(road) / dt_s
    return np.append(slope, slope[-1])


def effect_ss(rig: RigParams, terms: LinearTerms | None = None, aero: AeroMode = "internal",
              model: TimeDomainModel = "jones_low_k") -> control.StateSpace:
    """Continuous LTI part: nominal car + linear effects.

    Inputs ``SIM_INPUTS`` (+ ``downforce_N`` with ``aero="external"``); outputs
    ``MODEL_OUTPUTS`` where ``aero_force_N`` is the dynamic aero force on the chassis
    (circulatory, lagged if so, + added mass m_a y1'' + aero effects), without the steady D0.
    States: the 4 mechanical ones, then the aero states (wake lags, aero lag).
    """
    terms = terms or LinearTerms()
    qc = terms.apply(rig.quarter_car)
    wing = rig.wing if aero != "none" else None
    mech = mechanical_ss(qc, wing)
    a, b, c, d = (np.asarray(m, float) for m in (mech.A, mech.B, mech.C, mech.D))
    # An upward force on the unsprung mass acts like the road input over kt, except in the outputs
    # where the road enters kinematically (tyre compression, tyre load): there it has no feedthrough.
    b_down, b_up_u = b[:, 1], b[:, 0] / qc.tire_stiffness_Npm
    d_down, d_up_u = d[:, 1], d[:, 0] / qc.tire_stiffness_Npm
    d_up_u[[OUTPUTS.index("tire_compression_m"), OUTPUTS.index("tire_load_change_N")]] = 0.0
    # Force columns in FORCE_FIELDS order: suspension, tire, sprung (down), unsprung (down), aero (down).
    bf = np.column_stack([-b_down - b_up_u, b_up_u, b_down, -b_up_u, b_down])
    df = np.column_stack([-d_down - d_up_u, d_up_u, d_down, -d_up_u, d_down])
    df[OUTPUTS.index("tire_load_change_N"), 1] += 1.0  # the tyre force is part of the tyre load
    # Physical signals SIGNAL_INPUTS = P_x x + P_u [road, road_vel].
    p_x = np.vstack([np.eye(_N_MECH), np.zeros((2, _N_MECH))])
    p_u = np.vstack([np.zeros((_N_MECH, 2)), np.eye(2)])
    g = np.asarray(terms.gains, float)
    a = a + bf @ g @ p_x
    c = c + df @ g @ p_x
    b_road = np.column_stack([b[:, 0], np.zeros(_N_MECH)]) + bf @ g @ p_u
    d_road = np.column_stack([d[:, 0], np.zeros(len(OUTPUTS))]) + df @ g @ p_u
    aero_row_x = g[FORCE_FIELDS.index("aero_N")] @ p_x
    aero_row_u = g[FORCE_FIELDS.index("aero_N")] @ p_u
    # Aero block: input v1 (internal) or the external downforce, output the applied force.
    blocks = _aero_block(rig, aero, model, terms.aero_lag_s)
    aa, ba, ca, da = blocks
    na = aa.shape[0]
    n = _N_MECH + na
    sel = np.zeros((1, _N_MECH))
    sel[0, SPRUNG_VEL] = 1.0
    fb = sel if aero == "internal" else np.zeros((1, _N_MECH))  # what drives the aero block
    A = np.zeros((n, n))
    A[:_N_MECH, :_N_MECH] = a + np.outer(b_down, da @ fb)
    A[:_N_MECH, _N_MECH:] = np.outer(b_down, ca)
    A[_N_MECH:, :_N_MECH] = ba @ fb
    A[_N_MECH:, _N_MECH:] = aa
    extern = aero == "external"
    m_in = len(SIM_INPUTS) + (1 if extern else 0)
    B = np.zeros((n, m_in))
    B[:_N_MECH, :2], B[:_N_MECH, 2:7] = b_road, bf
    C_mech = np.hstack([c + np.outer(d_down, da @ fb), np.outer(d_down, ca)])
    D_mech = np.hstack([d_road, df, np.zeros((len(OUTPUTS), m_in - 7))])
    if extern:  # external downforce through the block: F = ca za + da u_ext
        B[:_N_MECH, 7] = b_down * float(da[0, 0])
        B[_N_MECH:, 7] = ba[:, 0]
        D_mech[:, 7] = d_down * float(da[0, 0])
    circ_x = np.hstack([da @ fb, ca.reshape(1, na)])
    circ_u = np.zeros((1, m_in))
    if extern:
        circ_u[0, 7] = float(da[0, 0])
    m_a = added_mass_kg(rig.wing) if wing is not None else 0.0
    acc = OUTPUTS.index("sprung_acc_mps2")
    aero_x = circ_x + m_a * C_mech[acc] + np.hstack([aero_row_x, np.zeros(na)])
    aero_u = circ_u + m_a * D_mech[acc]
    aero_u[0, :2] += aero_row_u
    aero_u[0, 2 + FORCE_FIELDS.index("aero_N")] += 1.0
    C = np.vstack([C_mech, aero_x, circ_x])
    D = np.vstack([D_mech, aero_u, circ_u])
    inputs = list(SIM_INPUTS) + (["downforce_N"] if extern else [])
    states = [f"x{i}" for i in range(n)]
    return control.ss(A, B, C, D, inputs=inputs, outputs=list(MODEL_OUTPUTS), states=states)


def _aero_block(rig: RigParams, aero: AeroMode, model: TimeDomainModel, lag_s: float
                ) -> tuple[NDArray[np.float64], ...]:
    """(A, B, C, D) of the force path: Theodorsen c_a C(s) on v1 (internal) or a unit
    pass-through of the external force, in series with the optional lag 1/(tau s + 1)."""
    if aero == "internal":
        circ = circulatory_ss(rig.wing, model)
        nc = circ.nstates
        aa = np.asarray(circ.A, float).reshape(nc, nc)
        ba, ca = np.asarray(circ.B, float).reshape(nc, 1), np.asarray(circ.C, float).reshape(1, nc)
        da = np.asarray(circ.D, float).reshape(1, 1)
    elif aero in ("external", "none"):
        aa, ba, ca, da = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
        if aero == "none":
            da = np.zeros((1, 1))
    else:
        raise ParameterError(f"aero = {aero!r}: must be 'internal', 'external' or 'none'")
    if lag_s < 0.0:
        raise ParameterError(f"aero lag time constant = {lag_s!r}: must be >= 0")
    if lag_s == 0.0:
        return aa, ba, ca, da
    n = aa.shape[0]
    # New state F_l: F_l' = (ca z + da u - F_l) / tau; output F_l.
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = aa
    A[n, :n], A[n, n] = ca[0] / lag_s, -1.0 / lag_s
    B = np.vstack([ba, da / lag_s])
    C = np.zeros((1, n + 1))
    C[0, n] = 1.0
    return A, B, C, np.zeros((1, 1))


@dataclass(frozen=True)
class SimResult:
    """Outputs at t_k (``MODEL_OUTPUTS`` columns) and the nonlinear forces held over each step."""

    outputs: NDArray[np.float64]
    forces: NDArray[np.float64]          # (N, 5) FORCE_FIELDS, first sub-step of each step
    substeps: int

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.outputs[:, MODEL_OUTPUTS.index(name)]


# Sub-step limits for a held nonlinear force: omega h (stiffness) and c h / mu (damping).
STIFFNESS_STEP, DAMPING_STEP = 0.3, 0.15


def _substeps_for(rig: RigParams, effects: EffectSet, dt_s: float) -> int:
    mu = rig.quarter_car.unsprung_mass_kg
    need = 1
    for effect, p in effects.nonlinear():
        k, c = effect.max_slope(p)
        need = max(need, math.ceil(dt_s * math.sqrt(max(k, 0.0) / mu) / STIFFNESS_STEP), math.ceil(dt_s * c / mu / DAMPING_STEP))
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
        self._g_cubic = _cubic_generator(self.sysc.A, self.sysc.B[:, :2], h) if input_hold == "cubic" else None
        self._c, self._d = np.asarray(self.sysc.C, float), np.asarray(self.sysc.D, float)
        used = sorted({FORCE_FIELDS.index(f) for e, _ in self._nonlinear for f in e.acts_on})
        self._used = used
        self._force_sim: ModalSimulator | None = None
        self._loop = (_SampledLoop(self, sample_circulatory(rig.wing, self.dt_s, discretisation, prewarp_hz, model))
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
    first = sims[0]
    dt = first.dt_s
    foh = first.input_hold == "foh"
    cubic = first.input_hold == "cubic"
    rvel = road_slope(road, dt) if foh else sample_road_velocity(road, dt, first.input_hold)
    names = [tuple(e.name for e, _ in s._nonlinear) for s in sims]
    if any(nm != names[0] for nm in names) or any(s.substeps != first.substeps or s.dt_s != dt for s in sims):
        raise PhysicsError("run_batch: simulators must share nonlinear effects, dt and substeps")
    if any(s.input_hold != first.input_hold for s in sims):
        raise PhysicsError("run_batch: simulators must share the input hold")
    ns = first.substeps if first._nonlinear else 1
    if any((s.aero == "sampled") != (first.aero == "sampled") for s in sims):
        raise PhysicsError("run_batch: simulators must share the aero loop")
    if first.aero == "sampled":
        if known is not None:
            raise PhysicsError("run_batch: known force inputs are not modelled in the rig's sampled loop")
        return _run_sampled(sims, road, rvel, ns)
    coeffs = _cubic_segments(road, dt) if cubic else None
    u_road = (_cubic_derivatives(coeffs, 0.0) if cubic else
              np.column_stack([road, rvel] + first._extra_inputs(n, downforce_N)))
    road_cols = [0, 1] + ([7] if first.aero == "external" else [])
    if known is not None:  # the known forces drive the car with the road: inputs of the linear part
        u_road = np.column_stack([u_road, known])
    # The road's tyre-damping feedthrough at t_k wants the road's velocity there, not the slope
    # of the segment after it (a first-order hold's velocity jumps at each sample).
    rvel_fix = (sample_road_velocity(road, dt, "foh") - rvel) if foh and road.size > 1 else None
    results: list[SimResult] = []
    if not first._nonlinear:
        for s in sims:
            b0, b1, d = s._driving(road_cols, known is not None)
            y = np.array(ModalSimulator(s._ad, b0, s._c, d, b1).run(u_road))
            results.append(SimResult(_fix_rvel(y, s, rvel_fix), np.zeros((n, len(FORCE_FIELDS))), 1))
        return results
    u_sub = np.repeat(u_road, ns, axis=0)
    if foh or cubic:  # the road (and known forces) at each sub-step on their segment's line or cubic
        at = np.arange(n * ns) / ns
        if cubic:
            tau = np.tile(np.arange(ns) * dt / ns, n)
            u_sub[:, :4] = _cubic_derivatives(np.repeat(coeffs, ns, axis=0), tau)
        else:
            u_sub[:, 0] = np.interp(at, np.arange(n), road)
        for j in range(u_road.shape[1] - len(FORCE_FIELDS), u_road.shape[1]) if known is not None else ():
            u_sub[:, j] = np.interp(at, np.arange(n), u_road[:, j])
    bases = []
    for s in sims:
        b0, b1, _ = s._driving(road_cols, known is not None)
        mech = ModalSimulator(s._ad, b0, np.eye(s._ad.shape[0])[:_N_MECH], np.zeros((_N_MECH, b0.shape[1])), b1)
        bases.append(mech.run(u_sub))
    base = np.stack(bases)                                   # (K, N*ns, 4)
    sub_rvel = u_sub[:, 1] if cubic else np.repeat(rvel, ns)
    forces, _ = _feedback_loop(sims, base, u_sub[:, 0], sub_rvel)  # (K, N*ns, nf)
    for i, s in enumerate(sims):
        b0, b1, d = s._driving(road_cols, known is not None)
        held = [2 + j for j in s._used]
        u_all = np.column_stack([u_sub, forces[i]])
        full = ModalSimulator(s._ad, np.hstack([b0, s._bd[:, held]]), s._c, np.hstack([d, s._d[:, held]]),
                              np.hstack([b1, np.zeros((b1.shape[0], len(held)))])).run(u_all)
        full = _fix_rvel(np.array(full[::ns]), s, rvel_fix)
        f5 = np.zeros((n, len(FORCE_FIELDS)))
        f5[:, s._used] = forces[i, ::ns]
        results.append(SimResult(np.ascontiguousarray(full), f5, ns))
    return results


def _cubic_generator(a: ArrayLike, b_road: ArrayLike, h: float) -> NDArray[np.float64]:
    """G (n, 4): x(h) = e^{Ah} x(0) + G [p, dp, d2p, d3p] at the step's start, for a cubic road p.

    The road and its velocity drive the car (B_road p + B_vel dp); the cubic is generated by a
    chain of integrators, so one matrix exponential of the augmented system is exact."""
    a, b = np.asarray(a, float), np.asarray(b_road, float)
    n = a.shape[0]
    big = np.zeros((n + 4, n + 4))
    big[:n, :n], big[:n, n], big[:n, n + 1] = a, b[:, 0], b[:, 1]
    big[n, n + 1] = big[n + 1, n + 2] = big[n + 2, n + 3] = 1.0
    return expm(big * h)[:n, n:]


def _cubic_segments(road: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    """(N, 4) coefficients c0..c3 of the cubic Hermite segment after each sample, slopes from
    central differences (one-sided at the ends); the last sample's segment is its tangent."""
    n = road.size
    c = np.zeros((n, 4))
    c[:, 0] = road
    if n < 2:
        return c
    m = np.gradient(road, dt)
    c[:, 1] = m
    d = np.diff(road) / dt
    c[:-1, 2] = (3.0 * d - 2.0 * m[:-1] - m[1:]) / dt
    c[:-1, 3] = (m[:-1] + m[1:] - 2.0 * d) / dt ** 2
    return c


def _cubic_derivatives(c: NDArray[np.float64], tau) -> NDArray[np.float64]:
    """[p, dp, d2p, d3p] of the segments ``c`` at ``tau`` seconds into them."""
    tau = np.asarray(tau, float)
    return np.column_stack([c[:, 0] + tau * (c[:, 1] + tau * (c[:, 2] + tau * c[:, 3])),
                            c[:, 1] + tau * (2.0 * c[:, 2] + 3.0 * tau * c[:, 3]),
                            np.broadcast_to(2.0 * c[:, 2] + 6.0 * tau * c[:, 3], c[:, 0].shape),
                            6.0 * c[:, 3]])


def _fix_rvel(y: NDArray[np.float64], sim: "EffectSimulator", fix: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """Outputs with the road velocity's feedthrough at t_k taken at the sample (central), not
    the segment's slope (first-order hold only; ``fix`` = central - slope)."""
    if fix is not None:
        y += np.outer(fix, sim._d[:, 1])
    return np.ascontiguousarray(y)


def _feedback_loop(sims: Sequence[EffectSimulator], base: NDArray[np.float64], road: NDArray[np.float64],
                   rvel: NDArray[np.float64], matrices: tuple[NDArray[np.float64], ...] | None = None,
                   period: int = 1) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """The nonlinear forces step by step: x_f(k+1) = Ad x_f(k) + Bf f(k), x = x_lin + x_f.

    Only the force-driven part x_f is stepped here (the road response ``base`` came
    from the modal simulator), by ``stepping.held_forces``; all variants advance together.
    ``matrices = (Ad, Ad_first, Bf)`` (each stacked over the variants) make the step
    periodic: ``Ad_first`` on every ``period``-th step (the sampled aero loop's tick
    boundary); then the state at those steps is returned too, (K, N / period, n).
    Returns the forces (K, N, nf) in the order of ``sims[0]._used``.
    """
    used = sims[0]._used
    if matrices is None:
        ad = np.stack([s._ad for s in sims])                               # (K, n, n)
        bf = np.stack([s._bd[:, [2 + j for j in used]] for s in sims])     # (K, n, nf)
        ad_first = ad
    else:
        ad, ad_first, bf = matrices
    step = np.concatenate([ad, bf], axis=2)                                # (K, n, n + nf): [Ad | Bf]
    first = step if ad_first is ad else np.concatenate([ad_first, bf], axis=2)
    return held_forces([s._nonlinear for s in sims], step, first, base, road, rvel, used, period,
                       snapshots=matrices is not None)


# ---- the rig's sampled aero loop ------------------------------------------------------------
class _SampledLoop:
    """The car (ZOH at the tick, linear effects in) closed with the discrete aero filter.

    State [x (the car's, ``effect_ss(..., "external")``), z (filter)]; over tick k the
    loader's force F_k = Cf z_k + Df v1(t_k) is held (``DiscreteAeroFilter``'s
    same-tick output), then z_k+1 = Af z_k + Bf v1(t_k): ``physics.loop.node_loop_ss``
    with the effects' car. Inputs [road, road velocity, FORCE_FIELDS] held over the
    tick; outputs MODEL_OUTPUTS (right limits) + F_k.
    """

    def __init__(self, sim: EffectSimulator, filt: control.StateSpace) -> None:
        nx = sim.sysc.nstates
        nz = filt.nstates
        af = np.asarray(filt.A, float).reshape(nz, nz)
        bfz = np.asarray(filt.B, float).reshape(nz)
        cf = np.asarray(filt.C, float).reshape(nz)
        df = float(np.asarray(filt.D, float).reshape(()))
        self.nx, self.nz = nx, nz
        sel = np.zeros(nx)
        sel[SPRUNG_VEL] = 1.0
        self.force_row = np.concatenate([df * sel, cf])                       # F_k = force_row @ [x; z]
        ad, bd, _ = discretise_exact(sim.sysc.A, sim.sysc.B, sim.dt_s, "zoh")
        c, d = sim._c, sim._d
        na = nx + nz
        a = np.zeros((na, na))
        a[:nx, :nx] = ad
        a[:nx] += np.outer(bd[:, _DOWNFORCE_IN], self.force_row)
        a[nx:, :nx], a[nx:, nx:] = np.outer(bfz, sel), af
        self.a = a
        self.b = np.vstack([bd[:, :_DOWNFORCE_IN], np.zeros((nz, _DOWNFORCE_IN))])
        self.c = np.vstack([np.hstack([c, np.zeros((c.shape[0], nz))]) + np.outer(d[:, _DOWNFORCE_IN], self.force_row),
                            self.force_row])
        self.d = np.vstack([d[:, :_DOWNFORCE_IN], np.zeros((1, _DOWNFORCE_IN))])
        self._d_acc = d[_ACC_ROWS]                                              # (2, 8)
        self._m_a = added_mass_kg(sim.rig.wing)
        self._force_sim: ModalSimulator | None = None
        if sim._nonlinear:
            self._substep_matrices(sim, af, bfz, sel)

    def _substep_matrices(self, sim: EffectSimulator, af: NDArray[np.float64], bfz: NDArray[np.float64],
                          sel: NDArray[np.float64]) -> None:
        """Sub-step maps: the car's state at sub-step j of a tick from its start (``phi``,
        ``gam`` on [road, road velocity, F]) and the periodic step of the force-driven
        part, state [x, z, F held]: ``first`` (tick boundary: F and z update, then a
        sub-step) and ``step`` (a sub-step: x only)."""
        nx, nz, ns = self.nx, self.nz, sim.substeps
        ad_h, bd_h = sim._ad, sim._bd
        cols = [0, 1, _DOWNFORCE_IN]
        self.phi, self.gam = [], []
        power, acc = np.eye(nx), np.zeros((nx, 3))
        for _ in range(ns):
            self.phi.append(power[:_N_MECH].copy())
            self.gam.append(acc[:_N_MECH].copy())
            acc = ad_h @ acc + bd_h[:, cols]
            power = ad_h @ power
        m = nx + nz + 1
        step = np.eye(m)
        step[:nx, :nx], step[:nx, -1] = ad_h, bd_h[:, _DOWNFORCE_IN]
        tick = np.eye(m)
        tick[nx:nx + nz] = 0.0
        tick[nx:nx + nz, :nx], tick[nx:nx + nz, nx:nx + nz] = np.outer(bfz, sel), af
        tick[-1] = 0.0
        tick[-1, :nx + nz] = self.force_row
        self.step, self.first = step, step @ tick
        self.bf = np.vstack([bd_h[:, [2 + j for j in sim._used]], np.zeros((nz + 1, len(sim._used)))])

    def rig_outputs(self, y: NDArray[np.float64], u_first: NDArray[np.float64],
                    u_last: NDArray[np.float64]) -> NDArray[np.float64]:
        """Right-limit outputs ``y`` (N, MODEL_OUTPUTS) at t_k from the inputs held over tick k
        (``u_first``: its first sub-step, [road, road vel, FORCE_FIELDS, F]) -> the rig's
        convention: accelerations and the added-mass force with tick k-1's last inputs."""
        prev = np.vstack([np.zeros((1, u_last.shape[1])), u_last[:-1]])
        jump = (u_first - prev) @ self._d_acc.T
        y[:, _ACC_ROWS] -= jump
        y[:, _AERO_ROW] -= self._m_a * jump[:, 0]
        return y

    def inputs(self, road: NDArray[np.float64], rvel: NDArray[np.float64], forces: NDArray[np.float64] | None,
               applied: NDArray[np.float64]) -> NDArray[np.float64]:
        u = np.zeros((applied.size, _DOWNFORCE_IN + 1))
        u[:, 0], u[:, 1], u[:, -1] = road, rvel, applied
        if forces is not None:
            u[:, 2:_DOWNFORCE_IN] = forces
        return u

    def force_response(self, forces: NDArray[np.float64]) -> NDArray[np.float64]:
        if self._force_sim is None:
            self._force_sim = ModalSimulator(self.a, self.b[:, 2:], self.c, self.d[:, 2:])
        y = np.array(self._force_sim.run(forces))
        zero = np.zeros(forces.shape[0])
        u = self.inputs(zero, zero, forces, y[:, -1])
        return self.rig_outputs(np.ascontiguousarray(y[:, :-1]), u, u)


def _run_sampled(sims: Sequence[EffectSimulator], road: NDArray[np.float64], rvel: NDArray[np.float64],
                 ns: int) -> list[SimResult]:
    """``run_batch`` with the rig's sampled aero loop (``_SampledLoop``)."""
    n = road.size
    u_road = np.column_stack([road, rvel])
    first = sims[0]
    results: list[SimResult] = []
    if not first._nonlinear:
        for s in sims:
            loop = s._loop
            y = np.array(ModalSimulator(loop.a, loop.b[:, :2], loop.c, loop.d[:, :2]).run(u_road))
            u = loop.inputs(road, rvel, None, y[:, -1])
            out = loop.rig_outputs(np.ascontiguousarray(y[:, :-1]), u, u)
            results.append(SimResult(out, np.zeros((n, len(FORCE_FIELDS))), 1))
        return results
    ticks, bases = [], []
    for s in sims:
        loop = s._loop
        na = loop.nx + loop.nz
        xt = np.array(ModalSimulator(loop.a, loop.b[:, :2], np.vstack([np.eye(na), loop.force_row]),
                                     np.zeros((na + 1, 2))).run(u_road))            # [x, z, F] at each tick
        w = np.column_stack([road, rvel, xt[:, -1]])
        sub = np.empty((n, ns, _N_MECH))
        for j in range(ns):
            sub[:, j] = xt[:, :loop.nx] @ loop.phi[j].T + w @ loop.gam[j].T
        ticks.append(xt)
        bases.append(sub.reshape(n * ns, _N_MECH))
    matrices = tuple(np.stack([getattr(s._loop, name) for s in sims]) for name in ("step", "first", "bf"))
    forces, snaps = _feedback_loop(sims, np.stack(bases), np.repeat(road, ns), np.repeat(rvel, ns), matrices, ns)
    for i, s in enumerate(sims):
        loop, xt = s._loop, ticks[i]
        na = loop.nx + loop.nz
        state = xt[:, :na] + snaps[i][:, :na]
        applied = xt[:, -1] + snaps[i][:, :na] @ loop.force_row
        f5_first, f5_last = (np.zeros((n, len(FORCE_FIELDS))) for _ in range(2))
        f5_first[:, s._used], f5_last[:, s._used] = forces[i, ::ns], forces[i, ns - 1::ns]
        u_first, u_last = loop.inputs(road, rvel, f5_first, applied), loop.inputs(road, rvel, f5_last, applied)
        y = state[:, :loop.nx] @ s._c.T + u_first @ s._d.T
        results.append(SimResult(loop.rig_outputs(y, u_first, u_last), f5_first, ns))
    return results


# ---- streaming ------------------------------------------------------------------------------
class TruthQuarterCar:
    """Streaming quarter car with effects: ``DiscreteQuarterCar``'s interface and tick semantics.

    ``step(road_m, downforce_N)`` holds road and downforce over [t_k, t_k+1) (the
    nonlinear forces held per sub-step from the state at its start) and returns the
    ``CornerState`` at t_k+1 (accelerations and tyre load are left limits). Default
    ``aero="external"``: added mass in the sprung mass, ``downforce_N`` from the aero
    node (through ``aero_lag`` when that effect is on; ``ground_effect`` adds its force
    here). ``last_forces`` holds the effect forces of the last step (FORCE_FIELDS order),
    ``last_aero_extra_N`` the aero force the effects added (for ``aero_force_applied_n``).
    Rows equal ``EffectSimulator(..., aero="external").run`` shifted by one sample.
    """

    def __init__(self, rig: RigParams, effects: EffectSet | None, dt_s: float, *, aero: AeroMode = "external",
                 model: TimeDomainModel = "jones_low_k", substeps: int | None = None) -> None:
        if aero == "sampled":
            raise ParameterError("TruthQuarterCar: aero = 'sampled' is the offline twin of the node loop; "
                                 "the streaming car takes the loader's force with aero = 'external'")
        self._sim = EffectSimulator(rig, effects, dt_s, aero=aero, model=model, substeps=substeps)
        self.rig, self.effects, self.dt_s = rig, self._sim.effects, self._sim.dt_s
        self.static_tire_load_N = static_tire_load_N(rig, with_downforce=aero != "none")
        self._ad, self._bd = self._sim._ad, self._sim._bd
        self._c, self._d = self._sim._c, self._sim._d
        self._ns = self._sim.substeps if self._sim._nonlinear else 1
        n = self._ad.shape[0]
        self._x = np.zeros(n)
        self._u = np.zeros(self._bd.shape[1])
        self._last_road = 0.0
        self._aero_row = MODEL_OUTPUTS.index("aero_force_N")
        self.last_forces = np.zeros(len(FORCE_FIELDS))
        self.last_aero_extra_N = 0.0

    @classmethod
    def from_params(cls, rig: RigParams, dt_s: float, effects: EffectSet | None = None, *,
                    with_wing_mass: bool = True) -> "TruthQuarterCar":
        """The plant node's truth car (aero from outside; ``with_wing_mass=False``: no wing at all)."""
        return cls(rig, effects, dt_s, aero="external" if with_wing_mass else "none")

    @property
    def state(self) -> NDArray[np.float64]:
        return self._x.copy()

    @property
    def sprung_velocity_mps(self) -> float:
        return float(self._x[SPRUNG_VEL])

    def reset(self, state: ArrayLike | None = None) -> None:
        self._x[:] = 0.0 if state is None else np.asarray(state, float)
        self._last_road = 0.0

    def step(self, road_m: float, downforce_N: float = 0.0) -> CornerState:
        u = self._u
        u[:] = 0.0
        u[0], u[1] = road_m, (road_m - self._last_road) / self.dt_s
        if u.size > 7:
            u[7] = downforce_N
        self._last_road = road_m
        x = self._x
        for _ in range(self._ns):
            u[2:7] = self._effect_forces(x, road_m, u[1])
            x = self._ad @ x + self._bd @ u
        self._x = x
        self.last_forces = u[2:7].copy()
        y = self._c @ x + self._d @ u
        if self._sim.aero == "external":  # aero force the effects add to the loader's (ground effect, lag)
            m_a = added_mass_kg(self.rig.wing)
            self.last_aero_extra_N = float(y[self._aero_row] - u[7] - m_a * y[OUTPUTS.index("sprung_acc_mps2")])
        vals = y[:len(OUTPUTS)].tolist()
        return CornerState(*vals, vals[-1] + self.static_tire_load_N)

    def _effect_forces(self, x: NDArray[np.float64], road: float, road_vel: float) -> NDArray[np.float64]:
        f = np.zeros(len(FORCE_FIELDS))
        if not self._sim._nonlinear:
            return f
        sig = Signals(x[0], x[1], x[2], x[3], road, road_vel)
        for effect, p in self._sim._nonlinear:
            f += np.asarray(effect.force(sig, p), float)
        return f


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
