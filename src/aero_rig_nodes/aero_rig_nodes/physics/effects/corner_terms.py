"""An effect's forces as corner-force terms of the car's plant: its input columns, its signals, the fold.

Every effect of the library acts at one corner of the one car (``physics.vehicle``):
its five forces (``FORCE_FIELDS``) enter the plant (``vehicle.statespace.plant_lti(...,
corner_forces=True)``) through columns made of the plant's suspension and tyre force inputs
at that corner, and its signals (``SIGNAL_INPUTS``) are that corner's output rows and post
inputs. The one-corner simulator (``lti.effect_ss``, the quarter car as the car's
1-corner configuration) and the whole car (``on_car``) both build on these, so an effect
is folded into the car in one place:

* ``suspension_N`` -> ``suspension_force_N[c]`` (body up, wheel down; compression positive);
* ``tire_N``       -> ``tire_force_N[c]`` (wheel up, part of that tyre's load);
* ``unsprung_N``   -> down on the wheel (the tyre column without its share of the tyre load);
* ``sprung_N`` and ``aero_N`` -> down on the body at the point above the wheel (an aero force
  acts on the body like any other; it differs only in what a record measures as aero).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..lti import Lti
from .base import FORCE_FIELDS, SIGNAL_INPUTS, LinearTerms

__all__ = ["CORNER_SIGNALS", "force_columns", "signal_rows", "fold_gains", "stiffness_gains"]

CORNER_SIGNALS = ("sprung_disp_m", "unsprung_disp_m", "sprung_vel_mps", "unsprung_vel_mps")
_POST_SIGNALS = ("road_m", "road_vel_mps")


def force_columns(lti: Lti, corner: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(B, D) columns (n, 5) and (p, 5) of the five forces at ``corner``, in ``FORCE_FIELDS`` order."""
    inputs, outputs = list(lti.input_labels), list(lti.output_labels)
    s, t = inputs.index(f"suspension_force_N[{corner}]"), inputs.index(f"tire_force_N[{corner}]")
    load = np.zeros(len(outputs))
    load[outputs.index(f"tire_load_change_N[{corner}]")] = 1.0
    bs, bt = np.asarray(lti.B)[:, s], np.asarray(lti.B)[:, t]
    ds, dt = np.asarray(lti.D)[:, s], np.asarray(lti.D)[:, t]
    body_b, body_d = -bs - bt, -ds - dt + load
    return (np.column_stack([bs, bt, body_b, -bt, body_b]),
            np.column_stack([ds, dt, body_d, -dt + load, body_d]))


def signal_rows(lti: Lti, corner: str, n_inputs: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(P_x, P_u): the corner's ``SIGNAL_INPUTS`` = P_x x + P_u u, u the first ``n_inputs`` inputs
    (the corner's displacements and velocities are output rows without feedthrough)."""
    outputs, inputs = list(lti.output_labels), list(lti.input_labels)
    rows = [outputs.index(f"{s}[{corner}]") for s in CORNER_SIGNALS]
    assert not np.any(np.asarray(lti.D)[rows]), "a corner displacement or velocity with feedthrough"
    p_x = np.vstack([np.asarray(lti.C)[rows], np.zeros((len(_POST_SIGNALS), lti.A.shape[0]))])
    p_u = np.zeros((len(SIGNAL_INPUTS), n_inputs))
    for i, name in enumerate(_POST_SIGNALS):
        p_u[len(CORNER_SIGNALS) + i, inputs.index(f"{name}[{corner}]")] = 1.0
    return p_x, p_u


def fold_gains(mats: list[NDArray[np.float64]], columns: tuple[NDArray[np.float64], NDArray[np.float64]],
               signals: tuple[NDArray[np.float64], NDArray[np.float64]], gains: NDArray[np.float64]) -> None:
    """Close forces = gains @ signals on the system, in place: ``mats`` = [A, B_u, C, D_u] (the
    first inputs only), ``columns`` = (B_f, D_f), ``signals`` = (P_x, P_u)."""
    (bf, df), (p_x, p_u) = columns, signals
    mats[0] += bf @ gains @ p_x
    mats[1] += bf @ gains @ p_u
    mats[2] += df @ gains @ p_x
    mats[3] += df @ gains @ p_u


def stiffness_gains(terms: LinearTerms, masses: tuple[str, ...] = ("sprung_mass_kg", "unsprung_mass_kg")
                    ) -> NDArray[np.float64]:
    """``terms.gains`` plus its stiffness and damping changes as gains (forces = G @ signals);
    the mass changes (``masses``) are left to the caller's mass matrix."""
    g = np.array(terms.gains, float)
    pairs = {"suspension_stiffness_Npm": ("suspension_N", "unsprung_disp_m", "sprung_disp_m"),
             "suspension_damping_Nspm": ("suspension_N", "unsprung_vel_mps", "sprung_vel_mps"),
             "tire_stiffness_Npm": ("tire_N", "road_m", "unsprung_disp_m")}
    for key, delta in terms.quarter_car.items():
        if key in pairs:
            force, plus, minus = pairs[key]
            g += LinearTerms.gain(force, plus, delta) + LinearTerms.gain(force, minus, -delta)
        elif key not in masses:
            raise ParameterError(f"linear terms change {key!r}: not a corner quantity of the car")
    return g


def _check_orders() -> None:  # the rows above are built positionally
    assert SIGNAL_INPUTS == CORNER_SIGNALS + _POST_SIGNALS
    assert FORCE_FIELDS == ("suspension_N", "tire_N", "sprung_N", "unsprung_N", "aero_N")


_check_orders()
