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
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .params import DamperParams

__all__ = ["DamperCurves", "bump_stop_force_N", "lift_off_correction_N"]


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
        """Curve minus the linearisation: the force the nonlinear simulator holds.

        ``force_N - linear_Nspm v`` rewritten for the simulator's inner loop (one call per
        sub-step): per direction, (low - linear) v plus the high-speed slope change beyond
        the knee, (high - low)(|v| - knee)+ sign(v). Equal to rounding (tested)."""
        v = np.asarray(compression_vel_mps, float)
        low_minus_lin, high_minus_low, knee = self._pieces
        bump = v >= 0.0
        i = bump.astype(np.intp)
        rows = np.arange(v.shape[-1])
        past = np.maximum(np.abs(v) - knee[i, rows], 0.0)
        return low_minus_lin[i, rows] * v + high_minus_low[i, rows] * np.where(bump, past, -past)

    @cached_property
    def _pieces(self) -> tuple[NDArray[np.float64], ...]:
        """(low - linear, high - low, knee), each (2, n_corners): row 0 rebound, row 1 bump."""
        lin = self.linear_Nspm
        return (np.stack([self.rebound_low_Nspm - lin, self.bump_low_Nspm - lin]),
                np.stack([self.rebound_high_Nspm - self.rebound_low_Nspm, self.bump_high_Nspm - self.bump_low_Nspm]),
                np.stack([self.rebound_knee_mps, self.bump_knee_mps]))


def bump_stop_force_N(compression_m: ArrayLike, gap_m: ArrayLike, rate_Npm: ArrayLike) -> NDArray[np.float64]:
    """Bump-stop force at the wheel [N] (acts like the spring): rate * (compression - gap) once closed."""
    return np.asarray(rate_Npm, float) * np.maximum(np.asarray(compression_m, float) - gap_m, 0.0)


def lift_off_correction_N(total_tire_load_N: ArrayLike) -> NDArray[np.float64]:
    """Force to add to the linear tyre so the contact force cannot pull: max(-F, 0) [N, push up]."""
    return np.maximum(-np.asarray(total_tire_load_N, float), 0.0)
