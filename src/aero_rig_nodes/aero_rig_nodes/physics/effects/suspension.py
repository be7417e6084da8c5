"""Suspension and guide effects: damper bump/rebound asymmetry and knee, dry friction in the
suspension and on the rig's guides, bump stop, progressive spring.

All are nonlinear, memoryless forces (suspension forces compression positive, forces on
a mass positive down, see ``base``): the simulator holds them over each step. ``w`` is
the compression rate ``y2' - y1'`` (bump positive), ``c`` the compression ``y2 - y1``
from static equilibrium.

Dry friction is ``F tanh(v / v_s)``: Coulomb friction whose break-out sharpness is the
smoothing velocity v_s, fitted with the force (a seal breaks out over ~0.5-10 mm/s; a
fixed v_s of 10 mm/s cannot represent a sharp one and inflates F). Stick (zero velocity
held by friction) is not modelled; below v_s the force is viscous-like.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..params import RigParams
from .base import Effect, Forces, Parameter, Signals, register


@register
class DamperAsymmetry(Effect):
    """Rebound damping c_r = cs + d, bump damping c_b = cs - d (mean unchanged):
    extra force ``-d |w|``. A symmetric damper error is ``damper_error``, not this."""

    name = "damper_asymmetry"
    description = "damper bump/rebound asymmetry: c_rebound = cs + d, c_bump = cs - d"
    acts_on = ("suspension_N",)
    parameters = (Parameter("half_difference_Nspm", "N s/m", -5000.0, 5000.0, 0.0, 200.0,
                            "d = (c_rebound - c_bump) / 2"),)

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        return Forces(suspension_N=-p["half_difference_Nspm"] * np.abs(s.suspension_velocity_mps))

    def max_slope(self, p: Mapping[str, float]) -> tuple[float, float]:
        return 0.0, abs(p["half_difference_Nspm"])

    def bounds(self, rig: RigParams | None = None) -> dict[str, tuple[float, float]]:
        if rig is None:
            return super().bounds(rig)
        cs = rig.quarter_car.suspension_damping_Nspm
        return {"half_difference_Nspm": (-cs, cs)}  # neither c_bump nor c_rebound below 0


# Knee velocities to screen (at the wheel): a race damper's low-to-high-speed knee lies at
# about 0.02-0.3 m/s of shaft speed.
KNEE_GRID_MPS = np.geomspace(0.02, 0.3, 7)


@register
class DamperKnee(Effect):
    """A digressive damper the linear model does not have: above the knee velocity v_k the
    slope is lower by dc (``dc > 0``; ``dc < 0`` is a progressive one): extra force
    ``-dc (|w| - v_k) sign(w)`` for ``|w| > v_k``, the same in bump and rebound (their
    difference is ``damper_asymmetry``)."""

    name = "damper_knee"
    description = "damper knee: slope lower by dc above the knee velocity v_k (digressive)"
    acts_on = ("suspension_N",)
    parameters = (Parameter("slope_reduction_Nspm", "N s/m", -20000.0, 20000.0, 0.0, 200.0,
                            "dc: low-speed slope - high-speed slope"),
                  Parameter("knee_mps", "m/s", 1e-3, 2.0, 0.1, 0.02, "knee velocity v_k (at the wheel)",
                            linear=False))

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        w = s.suspension_velocity_mps
        over = np.maximum(np.abs(w) - p["knee_mps"], 0.0)
        return Forces(suspension_N=-p["slope_reduction_Nspm"] * over * np.sign(w))

    def max_slope(self, p: Mapping[str, float]) -> tuple[float, float]:
        return 0.0, abs(p["slope_reduction_Nspm"])

    def screen_grid(self, name: str, s: Signals) -> np.ndarray | None:
        return KNEE_GRID_MPS if name == "knee_mps" else None


# Break-out velocities to screen: sharp (a seal) to soft (a bush).
BREAKOUT_GRID_MPS = np.geomspace(4e-4, 0.02, 6)


@register
class CoulombFriction(Effect):
    """Dry friction in the suspension (seals, bushes): ``Fc tanh(w / v_s)``, both fitted.
    The simulator sub-steps when the slope Fc / v_s would make the held force unstable."""

    name = "coulomb_friction"
    contacts = ("suspension",)
    description = "dry suspension friction Fc tanh(w / v_s), break-out sharpness v_s fitted"
    acts_on = ("suspension_N",)
    parameters = (Parameter("friction_force_N", "N", 0.0, 500.0, 0.0, 20.0, "break-out friction force Fc"),
                  Parameter("smoothing_velocity_mps", "m/s", 3e-4, 0.05, 0.01, 0.005,
                            "break-out (tanh smoothing) velocity v_s", linear=False))

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        w = s.suspension_velocity_mps
        return Forces(suspension_N=p["friction_force_N"] * np.tanh(w / p["smoothing_velocity_mps"]))

    def max_slope(self, p: Mapping[str, float]) -> tuple[float, float]:
        return 0.0, p["friction_force_N"] / p["smoothing_velocity_mps"]

    def screen_grid(self, name: str, s: Signals) -> np.ndarray | None:
        return BREAKOUT_GRID_MPS if name == "smoothing_velocity_mps" else None


@register
class GuideFriction(Effect):
    """Dry friction of the masses on the rig's guides (linear bearings on a lab rig's
    frame): ``F tanh(v / v_s)`` against each mass's absolute velocity, to ground, not
    between the masses. Forces positive down, so a mass moving up is pushed down."""

    name = "guide_friction"
    contacts = ("sprung_guide", "unsprung_guide")
    description = "dry friction of the sprung and unsprung masses on the rig's guides (to ground)"
    acts_on = ("sprung_N", "unsprung_N")
    parameters = (Parameter("sprung_friction_N", "N", 0.0, 500.0, 0.0, 20.0, "sprung-mass guide friction"),
                  Parameter("unsprung_friction_N", "N", 0.0, 500.0, 0.0, 20.0, "unsprung-mass guide friction"),
                  Parameter("smoothing_velocity_mps", "m/s", 3e-4, 0.05, 0.01, 0.005,
                            "break-out (tanh smoothing) velocity v_s", linear=False))

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        v_s = p["smoothing_velocity_mps"]
        return Forces(sprung_N=p["sprung_friction_N"] * np.tanh(s.sprung_vel_mps / v_s),
                      unsprung_N=p["unsprung_friction_N"] * np.tanh(s.unsprung_vel_mps / v_s))

    def max_slope(self, p: Mapping[str, float]) -> tuple[float, float]:
        return 0.0, max(p["sprung_friction_N"], p["unsprung_friction_N"]) / p["smoothing_velocity_mps"]

    def screen_grid(self, name: str, s: Signals) -> np.ndarray | None:
        return BREAKOUT_GRID_MPS if name == "smoothing_velocity_mps" else None


@register
class ProgressiveSpring(Effect):
    """A rising-rate spring: extra force ``k3 c^3`` about static equilibrium (a progressive
    coil, a rising-rate linkage), symmetric in bump and rebound."""

    name = "progressive_spring"
    description = "progressive (cubic) spring rate: k3 c^3"
    acts_on = ("suspension_N",)
    parameters = (Parameter("cubic_stiffness_Npm3", "N/m^3", -1e9, 1e9, 0.0, 1e6, "k3"),)

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        return Forces(suspension_N=p["cubic_stiffness_Npm3"] * s.suspension_compression_m ** 3)

    def max_slope(self, p: Mapping[str, float]) -> tuple[float, float]:
        return 3.0 * abs(p["cubic_stiffness_Npm3"]) * 0.05 ** 2, 0.0  # at 50 mm of travel


@register
class BumpStop(Effect):
    """An elastic bump stop: ``k (c - gap)`` once the compression c passes ``gap``.

    ``gap_m`` is measured from the static equilibrium on the rig (the model's zero)."""

    name = "bump_stop"
    description = "bump stop: k (c - gap) for compression c > gap"
    per_axle = True
    acts_on = ("suspension_N",)
    parameters = (Parameter("gap_m", "m", 0.0, 0.1, 0.02, 0.005, "compression at first contact",
                            linear=False),
                  Parameter("stiffness_Npm", "N/m", 0.0, 5e5, 0.0, 1e4, "bump-stop rate k"))

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        c = s.suspension_compression_m
        return Forces(suspension_N=p["stiffness_Npm"] * np.maximum(c - p["gap_m"], 0.0))

    def screen_grid(self, name: str, s: Signals) -> np.ndarray | None:
        """Gaps at which the stop would be touched 0.5 ... 40 % of the time."""
        c = np.asarray(s.suspension_compression_m, float)
        return np.quantile(c, [0.6, 0.7, 0.8, 0.85, 0.9, 0.93, 0.96, 0.98, 0.99, 0.995]) if name == "gap_m" else None

    def max_slope(self, p: Mapping[str, float]) -> tuple[float, float]:
        return p["stiffness_Npm"], 0.0
