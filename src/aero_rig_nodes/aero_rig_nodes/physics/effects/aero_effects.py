"""Aerodynamic effects beyond thin-plate Theodorsen in free air: ground effect, force lag."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from scipy.signal import lfilter

from ..errors import PhysicsError
from .base import Effect, Forces, LinearTerms, Parameter, Signals, register


@register
class GroundEffect(Effect):
    """Ride-height-sensitive downforce (aero stiffness): ``-k_a y1`` extra downforce,
    so k_a > 0 means more downforce as the car drops (ground effect)."""

    name = "ground_effect"
    description = "ride-height-sensitive downforce: dF_down/d(ride-height drop) = k_a"
    acts_on = ("aero_N",)
    parameters = (Parameter("aero_stiffness_Npm", "N/m", -50000.0, 50000.0, 0.0, 1000.0,
                            "k_a = -dF_down/dy1"),)

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        return Forces(aero_N=-p["aero_stiffness_Npm"] * s.sprung_disp_m)

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms:
        return LinearTerms(gains=LinearTerms.gain("aero_N", "sprung_disp_m", -p["aero_stiffness_Npm"]))


@register
class AeroLag(Effect):
    """A first-order lag ``1 / (tau s + 1)`` on the circulatory aero force (loader or
    flow-development delay; for small tau the same as a pure delay tau)."""

    name = "aero_lag"
    description = "first-order lag tau on the circulatory aero force"
    acts_on = ("aero_N",)
    parameters = (Parameter("time_constant_s", "s", 0.0, 0.05, 0.0, 0.002, "lag time constant tau",
                            linear=False),)

    def is_active(self, p: Mapping[str, float]) -> bool:
        return p["time_constant_s"] > 0.0

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        """Lagged minus unlagged circulatory force on a whole record (exact ZOH lag)."""
        if s.circulatory_N is None or s.dt_s is None:
            raise PhysicsError("aero_lag.force needs a whole record with circulatory_N and dt_s")
        circ = np.asarray(s.circulatory_N, float)
        tau = p["time_constant_s"]
        if tau <= 0.0:
            return Forces(aero_N=np.zeros_like(circ))
        a = math.exp(-s.dt_s / tau)
        lagged = lfilter([0.0, 1.0 - a], [1.0, -a], circ)
        return Forces(aero_N=lagged - circ)

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms:
        return LinearTerms(aero_lag_s=p["time_constant_s"])

    def screen_grid(self, name: str, s: Signals) -> np.ndarray | None:
        return np.geomspace(2e-4, 0.05, 13)
