"""Effects of the whole car that act across an axle's two corners: an anti-roll bar's lash.

The library (``base.REGISTRY``) is written for one corner, and a quarter car has no axle; these
sit between the two corners of an axle (``Effect.across_axle``) and are kept apart from it
(``AXLE_EFFECTS``: not in the quarter car's plant parameters, not in the one-corner search).
Placed at an axle (``on_car.place_effect``) an effect here is one ``CarEffect`` at the left
corner with the right one as its ``partner``: its signals are the left corner's minus the
right's (so ``suspension_compression_m`` is the wheel-travel difference s_L - s_R, the bar's
twist), and its ``suspension_N`` acts at the left corner and, opposite, at the right.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .base import Effect, Forces, Parameter, Signals

__all__ = ["AntiRollBarLash", "AXLE_EFFECTS", "car_effect", "LASH_STEP_S"]

LASH_STEP_S = 2.5e-4     # the lash's longest sub-step (``AntiRollBarLash.max_step_s``)


class AntiRollBarLash(Effect):
    """Lash (free play) in an anti-roll bar's links: the bar carries no load until the
    wheel-travel difference d = s_L - s_R passes +-``lash_m``, then its rate k_bar beyond
    it. The nominal bar is k_bar d everywhere, so the correction is ``-k clip(d, -lash, lash)``
    at the left corner and its opposite at the right; ``bar_rate_Npm`` (k) is fitted with the
    lash (a record tells a bar's lash by the rate it loses inside it: k equals the bar's rate
    at the wheel pair when the lash is the only fault)."""

    name = "anti_roll_bar_lash"
    description = "anti-roll bar lash: no bar force while the wheel-travel difference is within +-lash"
    across_axle = True
    acts_on = ("suspension_N",)
    parameters = (Parameter("lash_m", "m", 0.0, 0.02, 0.001, 5e-4, "half the dead band in s_L - s_R", linear=False),
                  Parameter("bar_rate_Npm", "N/m", 0.0, 2e6, 0.0, 1e4, "the bar rate lost within the lash"))

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        lash = p["lash_m"]
        return Forces(suspension_N=-p["bar_rate_Npm"] * np.clip(s.suspension_compression_m, -lash, lash))

    def max_slope(self, p: Mapping[str, float]) -> tuple[float, float]:
        return p["bar_rate_Npm"], 0.0

    def max_step_s(self, p: Mapping[str, float]) -> float:
        # The force kinks where the bar takes up its lash, and the held force over a sub-step
        # misplaces the kink: at the stiffness rule's sub-step (0.67 ms for the F4's rear bar at
        # 500 Hz) 1 mm of lash came out with its rate 4.2 % low and outside its interval; at
        # 0.2 ms, 0.4 % (the truth inside).
        return LASH_STEP_S

    def screen_grid(self, name: str, s: Signals) -> np.ndarray | None:
        """Lashes the wheel-travel difference passes 10 ... 90 % of the time."""
        d = np.abs(np.asarray(s.suspension_compression_m, float))
        return np.quantile(d, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]) if name == "lash_m" else None


AXLE_EFFECTS: dict[str, Effect] = {e.name: e for e in (AntiRollBarLash(),)}


def car_effect(name: str) -> Effect:
    """An effect that can sit on the car: the one-corner library's, or one across an axle."""
    from .base import get_effect

    return AXLE_EFFECTS[name] if name in AXLE_EFFECTS else get_effect(name)
