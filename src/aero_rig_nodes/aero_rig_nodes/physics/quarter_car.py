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

The state spaces are produced by the vehicle core (``physics.vehicle``): the quarter car
is its 1-corner, heave-only configuration (``VehicleConfig.quarter_car``), so a fix there
lands here too. ``road_transfer_functions`` stays an independent polynomial form.
"""

from __future__ import annotations

from typing import NamedTuple

import control
import numpy as np
from numpy.typing import NDArray

from .aero import (TimeDomainModel, time_domain_coefficients, added_mass_kg, circulatory_damping_Nspm,
                   jones_polynomials, reduced_time_s)
from .params import QuarterCarParams, WingParams
from .vehicle.config import VehicleConfig
from .vehicle.statespace import car_ss, plant_ss

__all__ = ["CornerState", "CORNER_FIELDS", "INPUTS", "OUTPUTS", "AERO_OUTPUT", "MECH_STATES", "mechanical_ss", "quarter_car_ss",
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


def _vehicle_ss(sys: control.StateSpace, outputs: list[str], extra_states: list[str]) -> control.StateSpace:
    """The vehicle's 1-corner system with the quarter car's inputs, outputs and state names."""
    labels = list(sys.output_labels)
    rows = [labels.index(f"{name}[corner]") for name in OUTPUTS] + [labels.index(o) for o in outputs]
    cols = [list(sys.input_labels).index(name) for name in ("road_m[corner]", "loader_force_change_N[FL]")]
    a, b, c, d = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
    out_names = list(OUTPUTS) + ([AERO_OUTPUT] if outputs else [])
    return control.ss(a, b[:, cols], c[rows], d[np.ix_(rows, cols)], inputs=list(INPUTS), outputs=out_names,
                      states=list(MECH_STATES) + extra_states)


def mechanical_ss(qc: QuarterCarParams, wing: WingParams | None = None, *,
                  added_mass: bool = True) -> control.StateSpace:
    """4-state plant with ``downforce_N`` as an input (the node graph's plant).

    With ``wing`` the added mass joins the sprung mass; the circulatory force
    is expected on ``downforce_N`` from outside (the aero-load node).
    """
    config = VehicleConfig.quarter_car(qc, wing)
    return _vehicle_ss(plant_ss(config, added_mass=added_mass and wing is not None), [], [])


def quarter_car_ss(qc: QuarterCarParams, wing: WingParams | None = None,
                   model: TimeDomainModel = "jones_low_k") -> control.StateSpace:
    """Continuous quarter car; with ``wing`` the aero loop is closed inside (6 or 4 states).

    ``model``: ``jones_low_k`` (default) / ``jones_high_k`` add 2 wake-lag
    states; ``quasi_steady`` (C = 1) adds a pure c_a sky-hook damper.
    """
    if wing is None:
        return mechanical_ss(qc)
    time_domain_coefficients(model)  # a frequency-switched C(k) is refused here, by name
    config = VehicleConfig.quarter_car(qc, wing).with_(theodorsen_model=model)
    sys = car_ss(config, "transient")
    lags = sys.nstates - len(MECH_STATES)
    return _vehicle_ss(sys, ["circulatory_downforce_N[wing]"], [f"wake_lag_{i + 1}" for i in range(lags)])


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


CORNER_FIELDS = OUTPUTS + ("tire_load_N",)


class CornerState(NamedTuple):
    """One corner at one instant (SI units; compression and extra load positive)."""

    sprung_disp_m: float
    unsprung_disp_m: float
    sprung_vel_mps: float
    unsprung_vel_mps: float
    sprung_acc_mps2: float
    unsprung_acc_mps2: float
    suspension_compression_m: float
    tire_compression_m: float
    tire_load_change_N: float
    tire_load_N: float

    @property
    def lift_off(self) -> bool:
        """Total tire load below zero (flagged only: the linear tire never lets go)."""
        return self.tire_load_N < 0.0
