"""Tyre damping: a (small) viscous damper in parallel with the tyre spring."""

from __future__ import annotations

from typing import Mapping

from .base import Effect, Forces, LinearTerms, Parameter, Signals, register


@register
class TyreDamping(Effect):
    """``ct (y3' - y2')`` in the tyre (part of the measured tyre load).

    The road velocity is the backward difference of the held road samples
    (``simulate.road_velocity``), the same offline and in the streaming plant."""

    name = "tire_damping"
    description = "tyre damping ct (road velocity - unsprung velocity)"
    acts_on = ("tire_N",)
    parameters = (Parameter("damping_Nspm", "N s/m", 0.0, 3000.0, 0.0, 50.0, "tyre damping ct"),)

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        return Forces(tire_N=p["damping_Nspm"] * s.tire_velocity_mps)

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms:
        ct = p["damping_Nspm"]
        return LinearTerms(gains=LinearTerms.gain("tire_N", "road_vel_mps", ct)
                           + LinearTerms.gain("tire_N", "unsprung_vel_mps", -ct))
