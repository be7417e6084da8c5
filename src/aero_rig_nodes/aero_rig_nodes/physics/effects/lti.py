"""The linear part of the quarter car with effects: one continuous LTI system.

The nominal car (the car's 1-corner configuration, ``VehicleConfig.quarter_car``, its plant with
the effects' corner forces, ``corner_terms``; the wing's added mass in the sprung mass),
the Theodorsen circulatory force (``aero.circulatory_ss``, closed inside, or taken from
outside as in the node graph) and every *linear* effect (parameter errors, tyre damping,
ground effect, aero lag) form one LTI system (``effect_ss``), which the simulator
discretises exactly (ZOH). The effects' forces enter through the ``FORCE_FIELDS`` columns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import control
import numpy as np
from numpy.typing import NDArray

from ..aero import TimeDomainModel, added_mass_kg, circulatory_ss, steady_downforce_N
from ..errors import ParameterError, PhysicsError
from ..params import RigParams
from ..quarter_car import OUTPUTS, SPRUNG_VEL
from ..vehicle.config import VehicleConfig
from ..vehicle.statespace import plant_lti
from .base import FORCE_FIELDS, LinearTerms
from .corner_terms import fold_gains, force_columns, signal_rows
from .effect_set import EffectSet

__all__ = ["AeroMode", "MODEL_OUTPUTS", "SIM_INPUTS", "SimResult", "effect_ss", "static_outputs"]

AeroMode = Literal["internal", "sampled", "external", "none"]
SIM_INPUTS = ("road_m", "road_vel_mps") + FORCE_FIELDS
MODEL_OUTPUTS = OUTPUTS + ("aero_force_N", "aero_circulatory_N")
N_MECH = 4
ACC_ROWS = [MODEL_OUTPUTS.index("sprung_acc_mps2"), MODEL_OUTPUTS.index("unsprung_acc_mps2")]
AERO_ROW = MODEL_OUTPUTS.index("aero_force_N")
DOWNFORCE_IN = len(SIM_INPUTS)  # the held loader force's column in the external system's inputs


def static_outputs(rig: RigParams, effects: EffectSet | None = None, aero: AeroMode = "internal"
                   ) -> NDArray[np.float64]:
    """The static equilibrium under the steady downforce, from the rig's zero with no aero
    load (the measured-data contract's zero), per ``MODEL_OUTPUTS`` column.

    The simulators' outputs are deviations from this equilibrium; a record's channels are
    the sum. D = D0 (the wing's, unless ``aero="none"``) + the effects' steady-downforce
    change, on the quarter car with the effects' parameter changes: sprung -D (1/ks + 1/kt),
    unsprung -D / kt, tyre load change and aero force +D, compressions D / ks and D / kt.
    Ride-height effects defined about this point (ground effect) add nothing here; one whose
    map is referenced to the zero (``ground_effect_zero``, stiffness k_z) adds -k_z y1 at
    the sag as well: D = D' + k_z D (1/ks + 1/kt), D' the steady downforce above.
    """
    terms = (effects or EffectSet()).linear_terms()
    qc = terms.apply(rig.quarter_car)
    d = (steady_downforce_N(rig.wing) if aero != "none" else 0.0) + terms.steady_downforce_N
    ks, kt = qc.suspension_stiffness_Npm, qc.tire_stiffness_Npm
    compliance = 1.0 / ks + 1.0 / kt
    if terms.zero_ref_aero_stiffness_Npm:
        gain = 1.0 - terms.zero_ref_aero_stiffness_Npm * compliance
        if gain <= 0.0:  # the aero stiffness beats the springs: no equilibrium (the car bottoms out)
            raise PhysicsError(f"ground_effect_zero: aero stiffness {terms.zero_ref_aero_stiffness_Npm:g} N/m "
                               f"leaves no static equilibrium (ks, kt in series: {1.0 / compliance:g} N/m)")
        d /= gain
    out = np.zeros(len(MODEL_OUTPUTS))
    for name, value in (("sprung_disp_m", -d * (1.0 / ks + 1.0 / kt)), ("unsprung_disp_m", -d / kt),
                        ("suspension_compression_m", d / ks), ("tire_compression_m", d / kt),
                        ("tire_load_change_N", d), ("aero_force_N", d)):
        out[MODEL_OUTPUTS.index(name)] = value
    return out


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
    mech = _MechWithEffects(qc, wing, np.asarray(terms.gains, float))
    # Aero block: input v1 (internal) or the external downforce, output the applied force.
    aa, ba, ca, da = _aero_block(rig, aero, model, terms.aero_lag_s)
    na = aa.shape[0]
    n = N_MECH + na
    sel = np.zeros((1, N_MECH))
    sel[0, SPRUNG_VEL] = 1.0
    fb = sel if aero == "internal" else np.zeros((1, N_MECH))  # what drives the aero block
    A = np.zeros((n, n))
    A[:N_MECH, :N_MECH] = mech.a + np.outer(mech.b_down, da @ fb)
    A[:N_MECH, N_MECH:] = np.outer(mech.b_down, ca)
    A[N_MECH:, :N_MECH] = ba @ fb
    A[N_MECH:, N_MECH:] = aa
    extern = aero == "external"
    m_in = len(SIM_INPUTS) + (1 if extern else 0)
    B = np.zeros((n, m_in))
    B[:N_MECH, :2], B[:N_MECH, 2:7] = mech.b_road, mech.bf
    C_mech = np.hstack([mech.c + np.outer(mech.d_down, da @ fb), np.outer(mech.d_down, ca)])
    D_mech = np.hstack([mech.d_road, mech.df, np.zeros((len(OUTPUTS), m_in - 7))])
    if extern:  # external downforce through the block: F = ca za + da u_ext
        B[:N_MECH, 7] = mech.b_down * float(da[0, 0])
        B[N_MECH:, 7] = ba[:, 0]
        D_mech[:, 7] = mech.d_down * float(da[0, 0])
    circ_x = np.hstack([da @ fb, ca.reshape(1, na)])
    circ_u = np.zeros((1, m_in))
    if extern:
        circ_u[0, 7] = float(da[0, 0])
    m_a = added_mass_kg(rig.wing) if wing is not None else 0.0
    acc = OUTPUTS.index("sprung_acc_mps2")
    aero_x = circ_x + m_a * C_mech[acc] + np.hstack([mech.aero_row_x, np.zeros(na)])
    aero_u = circ_u + m_a * D_mech[acc]
    aero_u[0, :2] += mech.aero_row_u
    aero_u[0, 2 + FORCE_FIELDS.index("aero_N")] += 1.0
    C = np.vstack([C_mech, aero_x, circ_x])
    D = np.vstack([D_mech, aero_u, circ_u])
    inputs = list(SIM_INPUTS) + (["downforce_N"] if extern else [])
    states = [f"x{i}" for i in range(n)]
    return control.ss(A, B, C, D, inputs=inputs, outputs=list(MODEL_OUTPUTS), states=states)


class _MechWithEffects:
    """The mechanical quarter car (the car's 1-corner configuration, its plant with corner
    forces) with the linear effects' gains closed on it (``corner_terms``, as on the whole car).

    Inputs [road, road_vel] (``b_road``/``d_road``), the five effect forces (``bf``/``df``)
    and the downforce on the body (``b_down``/``d_down``, the one loader); outputs ``OUTPUTS``;
    ``aero_row_x``/``aero_row_u``: the linear effects' ``aero_N`` in the state and [road, road_vel]."""

    def __init__(self, qc, wing, g: NDArray[np.float64]) -> None:
        config = VehicleConfig.quarter_car(qc, wing)
        corner, loader = config.corner_names[0], config.loader_names[0]
        plant = plant_lti(config, added_mass=wing is not None, corner_forces=True)
        inputs, outputs = list(plant.input_labels), list(plant.output_labels)
        rows = [outputs.index(f"{o}[{corner}]") for o in OUTPUTS]
        drive = [inputs.index(f"road_m[{corner}]"), inputs.index(f"road_vel_mps[{corner}]")]
        down = inputs.index(f"loader_force_change_N[{loader}]")
        a, b, c, d = (np.asarray(m, float) for m in (plant.A, plant.B, plant.C, plant.D))
        bf, df = force_columns(plant, corner)
        p_x, p_u = signal_rows(plant, corner, len(inputs))
        mats = [a.copy(), b[:, drive].copy(), c[rows].copy(), d[np.ix_(rows, drive)].copy()]
        fold_gains(mats, (bf, df[rows]), (p_x, p_u[:, drive]), g)
        self.a, self.b_road, self.c, self.d_road = mats
        self.bf, self.df = bf, df[rows]
        self.b_down, self.d_down = b[:, down], d[rows, down]
        aero = g[FORCE_FIELDS.index("aero_N")]
        self.aero_row_x, self.aero_row_u = aero @ p_x, aero @ p_u[:, drive]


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
