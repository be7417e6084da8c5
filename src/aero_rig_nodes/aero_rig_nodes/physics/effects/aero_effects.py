"""Aerodynamic effects beyond thin-plate Theodorsen in free air: ground effect (ride height to
a fixed floor, about the equilibrium or with its map referenced to the rig's zero; or to the
road), a force lag, a steady downforce error."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..errors import PhysicsError
from .base import Effect, Forces, LinearTerms, Parameter, Signals, register


@register
class GroundEffect(Effect):
    """Ride-height-sensitive downforce (aero stiffness) with the ride height to a fixed
    floor (the chassis displacement: a rig's flat floor): ``-k_a y1`` extra downforce,
    so k_a > 0 means more downforce as the car drops. About the static equilibrium."""

    name = "ground_effect"
    description = "ride-height-sensitive downforce, ride height to a fixed floor: dF_down/d(drop of y1) = k_a"
    acts_on = ("aero_N",)
    parameters = (Parameter("aero_stiffness_Npm", "N/m", -50000.0, 50000.0, 0.0, 1000.0,
                            "k_a = -dF_down/dy1"),)

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        return Forces(aero_N=-p["aero_stiffness_Npm"] * s.sprung_disp_m)

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms:
        return LinearTerms(gains=LinearTerms.gain("aero_N", "sprung_disp_m", -p["aero_stiffness_Npm"]))


@register
class ZeroReferencedGroundEffect(Effect):
    """Ride-height-sensitive downforce to a fixed floor, its map referenced to the rig's zero
    (no aero load), not to the equilibrium: ``-k_a y1`` with y1 from the zero. Under the
    static sag (the paper's car: ~0.17 m) that is more steady downforce as well, so one
    parameter moves the equilibrium (``lti.static_outputs``) and the dynamics (as
    ``ground_effect``); about the equilibrium the two are the same."""

    name = "ground_effect_zero"
    description = ("ride-height-sensitive downforce to a fixed floor, the map referenced to the rig's zero: "
                   "the steady downforce at the sag and the dynamics from one k_a")
    acts_on = ("aero_N",)
    parameters = (Parameter("aero_stiffness_Npm", "N/m", -50000.0, 50000.0, 0.0, 1000.0,
                            "k_a = -dF_down/dy1, y1 from the rig's zero"),)

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        return Forces(aero_N=-p["aero_stiffness_Npm"] * s.sprung_disp_m)  # about the equilibrium

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms:
        k = p["aero_stiffness_Npm"]
        return LinearTerms(gains=LinearTerms.gain("aero_N", "sprung_disp_m", -k), zero_ref_aero_stiffness_Npm=k)


@register
class RoadGroundEffect(Effect):
    """Ride-height-sensitive downforce with the ride height to the road under the car (a
    car on a road, laser ride-height sensors): ``-k_a (y1 - r)`` extra downforce."""

    name = "ground_effect_road"
    description = "ride-height-sensitive downforce, ride height to the road: dF_down/d(drop of y1 - r) = k_a"
    acts_on = ("aero_N",)
    parameters = (Parameter("aero_stiffness_Npm", "N/m", -50000.0, 50000.0, 0.0, 1000.0,
                            "k_a = -dF_down/d(y1 - r)"),)

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        return Forces(aero_N=-p["aero_stiffness_Npm"] * (s.sprung_disp_m - s.road_m))

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms:
        k = p["aero_stiffness_Npm"]
        return LinearTerms(gains=LinearTerms.gain("aero_N", "sprung_disp_m", -k) + LinearTerms.gain("aero_N", "road_m", k))


@register
class DownforceError(Effect):
    """The steady downforce differs from the nominal D0 (a wrong steady lift coefficient,
    air density or speed): static only. It moves the car's equilibrium (more sag) and
    the mean aero and tyre forces; the dynamics about the equilibrium are unchanged. The
    corrected model folds it into the wing's lift coefficient."""

    name = "downforce_error"
    description = "steady downforce differs from nominal (lift coefficient): static sag and mean forces"
    acts_on = ("aero_N",)
    parameters = (Parameter("delta_N", "N", -1e4, 1e4, 0.0, 10.0, "D0 - D0_nominal"),)

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        return Forces()  # nothing about the equilibrium: see ``static_outputs``

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms:
        return LinearTerms(steady_downforce_N=p["delta_N"])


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
        from scipy.signal import lfilter  # whole records only; not at import (rig nodes list the effects)

        a = math.exp(-s.dt_s / tau)
        lagged = lfilter([0.0, 1.0 - a], [1.0, -a], circ)
        return Forces(aero_N=lagged - circ)

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms:
        return LinearTerms(aero_lag_s=p["time_constant_s"])

    def screen_grid(self, name: str, s: Signals) -> np.ndarray | None:
        return np.geomspace(2e-4, 0.05, 13)
