"""The practical resolution of a whole-car finding: a term too small to matter is named negligible.

Two rules (either makes a held term negligible, reported as such and not as found):

* a parameter-error term (a corner's spring, damper, tyre rate or wheel mass, an axle's bar,
  the body's mass or inertias) smaller than ``RESOLUTION`` of the nominal quantity it corrects:
  0.1 %, far below what a spring or damper is made to or a rig sets up (on a 4 s nominal F4
  record the loop once held an FR spring 18 N/m stiffer: 0.03 % of its 58.7 kN/m wheel rate);
  a CG position error, of the wheelbase (2.5 mm on the F4, 0.1 % of its weight on the front
  axle: below a corner-weight scale's 0.5 kg a pad; on a 12 s nominal F4 record riding on its
  packers, 3 N of load-cell noise once held a CG 0.4 mm back: the slow part of that noise is
  the same moment about the stops);
* any term that changes no channel by ``NEGLIGIBLE_SHARE`` of that channel's noise (RMS over
  the record): no transducer of the record would see it.

A long record makes a term significant long before it matters: its held-out gain grows with
the samples, its size does not.
"""
from __future__ import annotations

import numpy as np

from aero_rig_nodes.physics.vehicle.config import VehicleConfig

__all__ = ["RESOLUTION", "NEGLIGIBLE_SHARE", "CAR_MODEL_PRECISION", "REMNANT_SHARE", "nominal_quantity",
           "below_resolution"]

RESOLUTION = 1e-3
NEGLIGIBLE_SHARE = 0.1
# The whole car's own precision, relative to a parameter, against the F4 written out for the
# tests (tests/discrepancy/car_scoreboard.py, 4 s records): fits off by up to 1.5 % where the
# statistical s.e. alone is 0.3 % (a bump stop's gap: its held force sub-stepped; a ballast
# mass, 1.1 %: the loaders' load-cell noise enters the model as an input). The 99 % interval
# adds it to the s.e., as the one-corner loop adds its own (``report.MODEL_PRECISION``).
CAR_MODEL_PRECISION = 0.01
# What a found term's own imprecision can leave for a second to explain: its share of the first's
# held-out gain, the precision squared. Below it a second term is the first's remnant (a 20 s
# record with a bump stop at RL: after the stop, damper_error[RL] at 10.7 N s/m gained 3.6e-5
# of the stop's gain, and was named beside it).
REMNANT_SHARE = CAR_MODEL_PRECISION ** 2


def nominal_quantity(config: VehicleConfig, name: str, where: str) -> float | None:
    """The nominal value a parameter-error term corrects (None: the term is not one)."""
    m = config.body_mass_matrix
    if where in config.corner_names:
        c = config.corner_names.index(where)
        per_corner = {"spring_error": config.wheel_rate_Npm, "damper_error": config.dampers.linear_Nspm,
                      "tire_stiffness_error": config.tire_stiffness_Npm, "unsprung_mass_error": config.unsprung_mass_kg}
        if name in per_corner:
            return float(per_corner[name][c])
        return float(m[0, 0]) if name == "sprung_mass_error" else None
    if name == "anti_roll_bar_error" and where in config.axle_names:
        corners = config.axle_corners[config.axle_names.index(where)]
        bar = [k for left, right, k in config.anti_roll_bars if (left, right) == tuple(corners)]
        return float(bar[0]) if bar and bar[0] > 0 else float(config.wheel_rate_Npm[corners[0]])
    if name == "cg_position_error":
        return float(np.ptp(config.axle_x_m))                  # the wheelbase
    body = {"body_mass_error": 0, "pitch_inertia_error": 1, "roll_inertia_error": 2}
    return float(m[body[name], body[name]]) if name in body and body[name] < config.n_body else None


def below_resolution(config: VehicleConfig, name: str, where: str, params: dict, change_in_noise: np.ndarray) -> bool:
    """The term is negligible (module docstring); ``change_in_noise``: per channel, the RMS of what
    it changes over that channel's noise."""
    nominal = nominal_quantity(config, name, where)
    if nominal and len(params) == 1 and abs(next(iter(params.values()))) < RESOLUTION * abs(nominal):
        return True
    return bool(np.max(change_in_noise) < NEGLIGIBLE_SHARE)
