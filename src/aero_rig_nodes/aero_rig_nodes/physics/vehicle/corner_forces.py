"""Nonlinear corner forces at the wheel: race damper curves, bump stops, tyre lift-off.

Everything here is per corner, vectorised over corners (arrays indexed by corner id),
and in wheel coordinates: suspension compression s = z_unsprung - z_body_point (m,
positive in bump), its rate s' (m/s), tyre compression t = road - z_unsprung.

Damper through the motion ratio MR (damper travel per wheel travel): the damper sees
v_d = MR s' and its force F_d acts on the wheel as MR F_d, so at the wheel every slope is
MR^2 times the damper's and every knee velocity 1/MR times. The curve is the common race
parameterisation: per direction a low-speed slope up to a knee velocity, then a
high-speed slope (digressive when smaller).

Linearisation used by every linear model: the **mean of the low-speed bump and rebound
slopes** at the wheel. Why: below the knees, a sinusoidal wheel velocity dissipates the
same energy per cycle in the asymmetric damper as in a linear one with that mean slope
(int c v^2 over the half cycles), so the linear model's damping is right for the small
amplitudes of rig work. Beyond the knee it is not; the nonlinear simulator carries the
difference as a held force (``deviation_N``).

Hinge form: every force the nonlinear simulator holds is a sum of weighted hinges in one
corner input x (compression rate, compression, tyre load), F = sum_r w_r max(s_r x - o_r, 0)
with s_r = +-1 (``Hinges``). The functions below evaluate that form per corner; because each
x is linear in the plant state, ``simulate.NonlinearCar`` folds the same hinges into its
matrices (its sub-step: one product for every hinge's argument, one max, one product on).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .params import DamperParams

__all__ = ["Hinges", "DamperCurves", "bump_stop_hinges", "bump_stop_force_N", "lift_off_hinges",
           "lift_off_correction_N"]


class Hinges(NamedTuple):
    """F(x) = sum_r weight_r max(sign_r x - offset_r, 0) [N] per corner, hinges r on the last axis.

    ``sign`` (n_hinges,) is +1 or -1; ``offset`` and ``weight`` are (n_hinges,) or
    (n_corners, n_hinges) (per-corner parameters). With at most two hinges active at any x
    (true of every force here), the sum is exact in any order: the per-corner evaluation
    and the folded one of the simulator round alike.
    """

    sign: NDArray[np.float64]
    offset: NDArray[np.float64]
    weight: NDArray[np.float64]

    def force_N(self, x: ArrayLike) -> NDArray[np.float64]:
        """F(x), elementwise over x (any shape that broadcasts against the per-corner parameters)."""
        x = np.asarray(x, float)[..., None]
        return (self.weight * np.maximum(self.sign * x - self.offset, 0.0)).sum(axis=-1)


@dataclass(frozen=True)
class DamperCurves:
    """Per-corner damper curves at the wheel (arrays of the corner count)."""

    bump_low_Nspm: NDArray[np.float64]
    bump_high_Nspm: NDArray[np.float64]
    bump_knee_mps: NDArray[np.float64]
    rebound_low_Nspm: NDArray[np.float64]
    rebound_high_Nspm: NDArray[np.float64]
    rebound_knee_mps: NDArray[np.float64]

    @classmethod
    def linear(cls, damping_Nspm: ArrayLike) -> "DamperCurves":
        """A linear damper (the paper's): both directions, both speeds the same slope."""
        c = np.atleast_1d(np.asarray(damping_Nspm, float))
        knee = np.ones_like(c)
        return cls(c, c.copy(), knee, c.copy(), c.copy(), knee.copy())

    @classmethod
    def at_wheel(cls, dampers: list[DamperParams], motion_ratio: ArrayLike) -> "DamperCurves":
        """From damper-side curves and motion ratios, one per corner."""
        mr = np.asarray(motion_ratio, float)

        def col(name: str) -> NDArray[np.float64]:
            return np.array([getattr(d, name) for d in dampers], float)

        return cls(col("bump_low_speed_Nspm") * mr**2, col("bump_high_speed_Nspm") * mr**2,
                   col("bump_knee_mps") / mr, col("rebound_low_speed_Nspm") * mr**2,
                   col("rebound_high_speed_Nspm") * mr**2, col("rebound_knee_mps") / mr)

    @property
    def linear_Nspm(self) -> NDArray[np.float64]:
        """The stated linearisation: mean low-speed slope of bump and rebound [N s/m]."""
        return 0.5 * (self.bump_low_Nspm + self.rebound_low_Nspm)

    def force_N(self, compression_vel_mps: ArrayLike) -> NDArray[np.float64]:
        """Damper force at the wheel [N], positive resisting compression (pushing the body up)."""
        v = np.asarray(compression_vel_mps, float)
        bump = np.where(v <= self.bump_knee_mps, self.bump_low_Nspm * v,
                        self.bump_low_Nspm * self.bump_knee_mps + self.bump_high_Nspm * (v - self.bump_knee_mps))
        r = -v
        reb = np.where(r <= self.rebound_knee_mps, self.rebound_low_Nspm * r,
                       self.rebound_low_Nspm * self.rebound_knee_mps
                       + self.rebound_high_Nspm * (r - self.rebound_knee_mps))
        return np.where(v >= 0.0, bump, -reb)

    def deviation_N(self, compression_vel_mps: ArrayLike) -> NDArray[np.float64]:
        """Curve minus the linearisation: the force the nonlinear simulator holds [N].

        ``force_N - linear_Nspm v`` rewritten as hinges (``deviation_hinges``): what the
        simulator folds into its matrices. Equal to rounding (tested)."""
        return self.deviation_hinges.force_N(compression_vel_mps)

    @cached_property
    def deviation_hinges(self) -> Hinges:
        """``deviation_N`` as four hinges on v (per corner), per direction:
        (low - linear) v, then the high-speed slope change (high - low)(|v| - knee) past the knee.

        Bump (v >= 0): (b_low - lin) max(v, 0) + (b_high - b_low) max(v - b_knee, 0); rebound
        (v < 0) the same in -v with the force's sign flipped: weights -(r_low - lin),
        -(r_high - r_low). At most two hinges act at once (one direction's slope and knee)."""
        lin = self.linear_Nspm
        zero = np.zeros_like(lin)
        return Hinges(sign=np.array([1.0, -1.0, 1.0, -1.0]),
                      offset=np.column_stack([zero, zero, self.bump_knee_mps, self.rebound_knee_mps]),
                      weight=np.column_stack([self.bump_low_Nspm - lin, -(self.rebound_low_Nspm - lin),
                                              self.bump_high_Nspm - self.bump_low_Nspm,
                                              -(self.rebound_high_Nspm - self.rebound_low_Nspm)]))


def bump_stop_hinges(gap_m: ArrayLike, rate_Npm: ArrayLike) -> Hinges:
    """The bump stop as one hinge on the compression s: rate max(s - gap, 0)."""
    gap, rate = np.broadcast_arrays(np.asarray(gap_m, float), np.asarray(rate_Npm, float))
    return Hinges(sign=np.ones(1), offset=gap[..., None], weight=rate[..., None])


def bump_stop_force_N(compression_m: ArrayLike, gap_m: ArrayLike, rate_Npm: ArrayLike) -> NDArray[np.float64]:
    """Bump-stop force at the wheel [N] (acts like the spring): rate * (compression - gap) once closed."""
    return bump_stop_hinges(gap_m, rate_Npm).force_N(compression_m)


def lift_off_hinges() -> Hinges:
    """The tyre's lift-off correction as one hinge on the total tyre load F: max(-F, 0)."""
    return Hinges(sign=-np.ones(1), offset=np.zeros(1), weight=np.ones(1))


def lift_off_correction_N(total_tire_load_N: ArrayLike) -> NDArray[np.float64]:
    """Force to add to the linear tyre so the contact force cannot pull: max(-F, 0) [N, push up]."""
    return lift_off_hinges().force_N(total_tire_load_N)
