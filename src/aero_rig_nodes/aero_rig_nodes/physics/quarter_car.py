"""Linear 2-DOF quarter car, without and with the wing's heave aerodynamics.

Paper Eq. 26 (y positive UP, deviations from static equilibrium)::

    ms y1'' + cs (y1' - y2') + ks (y1 - y2) = -F            (F: downforce, positive down)
    mu y2'' + cs (y2' - y1') + ks (y2 - y1) + ku (y2 - y3) = 0

With the wing (Eqs. 33-37) F = F_ext + H_p(s) Y1, H_p = m_a s^2 + c_a s C(s).
H_p is improper (the s^2 added-mass term), so it is not realised as a
filter: the added mass m_a joins the sprung mass (ms + m_a), and only the
circulatory part c_a C(s) acts, through the proper C(s), on the sprung mass's
absolute heave velocity (a "sky-hook" damper with wake lag). Eq. 38 (lost in
the text) is rebuilt from Eq. 37 by replacing ms s^2 + cs s + ks with
(ms + m_a) s^2 + cs s + ks + c_a s C(s).

State order: [y1, y2, y1', y2'] (+ 2 wake-lag states of C(s) with aero).
Inputs: ``road_m`` (y3) and ``downforce_N`` (external, positive down).
Outputs: ``OUTPUTS`` (+ ``AERO_OUTPUT`` when the aero states are included).
Compression is positive for both suspension (y2 - y1) and tire (y3 - y2);
the tire load change ku (y3 - y2) is positive when the tire is loaded more.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import NDArray

from .aero import (TimeDomainModel, time_domain_coefficients, added_mass_kg, circulatory_damping_Nspm,
                   circulatory_ss, jones_polynomials, reduced_time_s)
from .params import QuarterCarParams, WingParams

__all__ = ["INPUTS", "OUTPUTS", "AERO_OUTPUT", "MECH_STATES", "mechanical_ss", "quarter_car_ss",
           "road_transfer_functions", "sprung_mass_kg"]

INPUTS = ("road_m", "downforce_N")
OUTPUTS = ("sprung_disp_m", "unsprung_disp_m", "sprung_vel_mps", "unsprung_vel_mps",
           "sprung_acc_mps2", "unsprung_acc_mps2", "suspension_compression_m",
           "tire_compression_m", "tire_load_change_N")
AERO_OUTPUT = "aero_circulatory_downforce_N"
MECH_STATES = ("sprung_disp_m", "unsprung_disp_m", "sprung_vel_mps", "unsprung_vel_mps")
SPRUNG_VEL = 2  # index of y1' in the state and output vectors


def sprung_mass_kg(qc: QuarterCarParams, wing: WingParams | None, added_mass: bool = True) -> float:
    """Effective sprung mass: ms, plus the wing's added mass m_a when it is modelled."""
    return qc.sprung_mass_kg + (added_mass_kg(wing) if wing is not None and added_mass else 0.0)


def _mechanical_matrices(qc: QuarterCarParams, m1: float) -> tuple[NDArray[np.float64], ...]:
    """A, B, C, D of the 4-state model; inputs [road, total downforce], outputs OUTPUTS."""
    ks, cs, ku, m2 = qc.suspension_stiffness_Npm, qc.suspension_damping_Nspm, qc.tire_stiffness_Npm, qc.unsprung_mass_kg
    acc = np.array([[-ks / m1, ks / m1, -cs / m1, cs / m1],
                    [ks / m2, -(ks + ku) / m2, cs / m2, -cs / m2]])
    acc_in = np.array([[0.0, -1.0 / m1], [ku / m2, 0.0]])
    a = np.vstack([np.hstack([np.zeros((2, 2)), np.eye(2)]), acc])
    b = np.vstack([np.zeros((2, 2)), acc_in])
    c = np.vstack([np.eye(4), acc, [[-1.0, 1.0, 0, 0]], [[0, -1.0, 0, 0]], [[0, -ku, 0, 0]]])
    d = np.vstack([np.zeros((4, 2)), acc_in, [[0.0, 0.0]], [[1.0, 0.0]], [[ku, 0.0]]])
    return a, b, c, d


def mechanical_ss(qc: QuarterCarParams, wing: WingParams | None = None, *,
                  added_mass: bool = True) -> control.StateSpace:
    """4-state plant with ``downforce_N`` as an input (the node graph's plant).

    With ``wing`` the added mass joins the sprung mass; the circulatory force
    is expected on ``downforce_N`` from outside (the aero-load node).
    """
    a, b, c, d = _mechanical_matrices(qc, sprung_mass_kg(qc, wing, added_mass))
    return control.ss(a, b, c, d, inputs=list(INPUTS), outputs=list(OUTPUTS), states=list(MECH_STATES))


def quarter_car_ss(qc: QuarterCarParams, wing: WingParams | None = None,
                   model: TimeDomainModel = "jones_low_k") -> control.StateSpace:
    """Continuous quarter car; with ``wing`` the aero loop is closed inside (6 or 4 states).

    ``model``: ``jones_low_k`` (default) / ``jones_high_k`` add 2 wake-lag
    states; ``quasi_steady`` (C = 1) adds a pure c_a sky-hook damper.
    """
    if wing is None:
        return mechanical_ss(qc)
    a, b, c, d = _mechanical_matrices(qc, sprung_mass_kg(qc, wing))
    circ = circulatory_ss(wing, model)
    ac, bc, cc, dc = (np.atleast_2d(np.asarray(m, float)) for m in (circ.A, circ.B, circ.C, circ.D))
    nc = ac.shape[0] if circ.nstates else 0
    sel = np.zeros((1, 4))
    sel[0, SPRUNG_VEL] = 1.0
    bf, df = b[:, 1:2], d[:, 1:2]
    a_cl = np.block([[a + bf @ dc @ sel, bf @ cc.reshape(1, nc)],
                     [bc.reshape(nc, 1) @ sel, ac.reshape(nc, nc)]])
    b_cl = np.vstack([b, np.zeros((nc, 2))])
    c_mech = np.hstack([c + df @ dc @ sel, df @ cc.reshape(1, nc)])
    c_aero = np.hstack([dc @ sel, cc.reshape(1, nc)])
    c_cl = np.vstack([c_mech, c_aero])
    d_cl = np.vstack([d, np.zeros((1, 2))])
    states = list(MECH_STATES) + [f"wake_lag_{i + 1}" for i in range(nc)]
    return control.ss(a_cl, b_cl, c_cl, d_cl, inputs=list(INPUTS),
                      outputs=list(OUTPUTS) + [AERO_OUTPUT], states=states)


def _theodorsen_polys_s(wing: WingParams, model: TimeDomainModel) -> tuple[NDArray[np.float64], ...]:
    """C(s) = nc(s) / dc(s), coefficients in s, highest power first."""
    coeffs = time_domain_coefficients(model)
    if coeffs is None:
        return np.array([1.0]), np.array([1.0])
    kr = reduced_time_s(wing)
    num, den = jones_polynomials(coeffs)
    return num * [kr**2, kr, 1.0], den * [kr**2, kr, 1.0]


def road_transfer_functions(qc: QuarterCarParams, wing: WingParams | None = None,
                            model: TimeDomainModel = "jones_low_k", *, aero_scale: float = 1.0
                            ) -> tuple[control.TransferFunction, control.TransferFunction]:
    """F1 = Y1/Y3 and F2 = Y2/Y3 as polynomial transfer functions (Eq. 32; Eq. 38 rebuilt).

    Eq. 37 solved by Cramer's rule with C = nc/dc multiplied through:
    A1 = ((ms+m_a) s^2 + cs s + ks) dc + c_a s nc, B = cs s + ks,
    D2 = mu s^2 + cs s + ks + ku, den = A1 D2 - B^2 dc,
    F1 = ku B dc / den, F2 = ku A1 / den. Without aero nc = 0, dc = 1.
    ``aero_scale`` multiplies H(s) (m_a and c_a) for diagnostics only:
    1 is the physics, -1 the force with the wrong sign, r a span r times larger.
    """
    ks, cs, ku = qc.suspension_stiffness_Npm, qc.suspension_damping_Nspm, qc.tire_stiffness_Npm
    if wing is None:
        nc, dc, ca = np.array([0.0]), np.array([1.0]), 0.0
    else:
        (nc, dc), ca = _theodorsen_polys_s(wing, model), aero_scale * circulatory_damping_Nspm(wing)
    m1 = qc.sprung_mass_kg + (aero_scale * added_mass_kg(wing) if wing is not None else 0.0)
    b = np.array([cs, ks])
    a1 = np.polyadd(np.polymul([m1, cs, ks], dc), ca * np.polymul([1.0, 0.0], nc))
    d2 = np.array([qc.unsprung_mass_kg, cs, ks + ku])
    den = np.polysub(np.polymul(a1, d2), np.polymul(np.polymul(b, b), dc))
    f1 = control.tf(ku * np.polymul(b, dc), den, inputs="road_m", outputs="sprung_disp_m")
    f2 = control.tf(ku * a1, den, inputs="road_m", outputs="unsprung_disp_m")
    return f1, f2
