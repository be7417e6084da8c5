"""Dry friction with a stick state: static friction above sliding, sticking at reversals.

A mass (or the damper) on dry friction stands still while the force needed to keep it
still stays within the break-away force ``Fs``; once that is exceeded it slides against
the kinetic force ``Fc <= Fs``, until the friction can stop it again within a step. The
smooth ``F tanh(v / v_s)`` of ``suspension.CoulombFriction`` has no such state (a mass
below v_s creeps as if viscous), and held over a step it needs sub-steps that grow as the
break-out sharpens (a 0.5 mm/s break-out: 40 s at 1 kHz took 7 CPU minutes).

Integrator: the stepping kernel (``stepping.held_forces``) solves each element's force
implicitly over the step it is held for (Moreau's time-stepping for Coulomb friction): with
the element's sliding velocity at the (sub)step's end affine in its force, v(k+1) = v_free +
g f (g < 0: friction slows what it opposes), the force that would stop it is f* = -v_free / g;
the element holds f = f* and sticks if |f*| is within its bound (``Fs`` while stuck, ``Fc``
while sliding), else it slides, its force at the bound: f = bound sign(f*) (at break-away
``Fs`` for that one step, ``Fc`` after). No sub-steps are needed for stability, whatever
the break-out: the stick is exact at the step's end; sub-steps of at most ``STICK_STEP_S``
place the transitions in time. Two elements on one car
(the two guides, or a guide and the damper) are solved one after the other, twice
(Gauss-Seidel: their coupling over one step is small).

Directions as ``base.Forces``: the force opposes its element's sliding velocity (a mass
moving up is pushed down: ``sprung_N`` positive; the damper compressing is pushed apart:
``suspension_N`` positive). ``force`` is the sliding limit ``Fc sign(v)``, for the screen's
regressors only; the simulators that run stick-slip are the one-corner ones, offline
(``simulate``) and streaming (``truth_car``, the plant node's truth mode); the whole car's
refuses them by name (``refuse_stick_slip``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Mapping

import numpy as np

from ..errors import ParameterError
from .base import Effect, Forces, Parameter, Signals, register

__all__ = ["StickElement", "StickSlipEffect", "DamperStiction", "GuideStiction", "WheelGuideStiction", "BREAKAWAY_GRID",
           "Contacts", "refuse_stick_slip"]

# A transition (stick to slide, slide to stick) is resolved to the step it falls in: against an
# event-driven truth on a class C road, 1 ms steps left 18-21 um RMS on the body's travel (the
# break-away ratio then unidentifiable), 0.25 ms 4.6 um (``tests/discrepancy/test_stiction.py``).
STICK_STEP_S = 2.5e-4
# Where the fit of static over kinetic friction starts: the screen's regressor (the sliding
# force) does not depend on it, so every grid point would tie; the output-error fit moves it.
BREAKAWAY_GRID = np.array([1.5])


@dataclass(frozen=True)
class StickElement:
    """One friction contact: the ``Forces`` field it acts through, its sliding velocity as
    weights on the four mechanical states (y1, y2, y1', y2'), its kinetic force parameter."""

    field: str
    velocity: tuple[float, float, float, float]
    kinetic: str


class StickSlipEffect(Effect):
    """Base of the stick-slip effects: ``elements``, a shared static/kinetic ratio ``breakaway_ratio``."""

    stick_slip = True
    elements: ClassVar[tuple[StickElement, ...]] = ()

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        mech = (s.sprung_disp_m, s.unsprung_disp_m, s.sprung_vel_mps, s.unsprung_vel_mps)
        out = {}
        for e in self.elements:
            v = sum(w * m for w, m in zip(e.velocity, mech) if w)
            out[e.field] = out.get(e.field, 0.0) + p[e.kinetic] * np.sign(v)
        return Forces(**out)

    def max_step_s(self, p: Mapping[str, float]) -> float:
        return STICK_STEP_S

    def screen_grid(self, name: str, s: Signals) -> np.ndarray | None:
        return BREAKAWAY_GRID if name == "breakaway_ratio" else None


_RATIO = Parameter("breakaway_ratio", "1", 1.0, 5.0, 1.0, 0.2,
                   "static over kinetic friction Fs / Fc (the break-away force in units of the sliding one)",
                   linear=False)


@register
class DamperStiction(StickSlipEffect):
    """Dry friction in the suspension (seals, bushes) with a stick state: the wheel travel
    stands still until the force across it passes ``Fs``, then slides at ``Fc``."""

    name = "damper_stiction"
    description = "suspension stick-slip friction: sticks below Fs = ratio * Fc, slides at Fc"
    contacts = ("suspension",)
    acts_on = ("suspension_N",)
    elements = (StickElement("suspension_N", (0.0, 0.0, -1.0, 1.0), "friction_force_N"),)
    parameters = (Parameter("friction_force_N", "N", 0.0, 500.0, 0.0, 20.0, "kinetic (sliding) friction Fc"),
                  _RATIO)


@register
class GuideStiction(StickSlipEffect):
    """The sprung mass on its guide (a linear bearing on a lab rig's frame) with a stick
    state, to ground: the body stands still at a reversal until its net force passes
    ``Fs``, then slides at ``Fc``."""

    name = "guide_stiction"
    description = "stick-slip friction of the sprung mass on its guide (to ground)"
    contacts = ("sprung_guide",)
    acts_on = ("sprung_N",)
    elements = (StickElement("sprung_N", (0.0, 0.0, 1.0, 0.0), "sprung_friction_N"),)
    parameters = (Parameter("sprung_friction_N", "N", 0.0, 500.0, 0.0, 20.0, "sprung-mass kinetic guide friction"),
                  _RATIO)


@register
class WheelGuideStiction(StickSlipEffect):
    """The unsprung mass on its guide with a stick state, to ground (a lab rig's middle
    plate): separate from the body's guide, so that a rig whose one guide sticks is not
    credited with the other."""

    name = "wheel_guide_stiction"
    description = "stick-slip friction of the unsprung mass on its guide (to ground)"
    contacts = ("unsprung_guide",)
    acts_on = ("unsprung_N",)
    elements = (StickElement("unsprung_N", (0.0, 0.0, 0.0, 1.0), "unsprung_friction_N"),)
    parameters = (Parameter("unsprung_friction_N", "N", 0.0, 500.0, 0.0, 20.0,
                            "unsprung-mass kinetic guide friction"),
                  _RATIO)


class Contacts:
    """The stick-slip contacts of one car corner and their state, solved step by step (module
    docstring): built from the effects' elements and the step map's rows, used by the offline
    kernel (``stepping``) and the streaming car (``truth_car``) alike."""

    def __init__(self, nonlinear, force_column: Mapping[str, int]) -> None:
        """``nonlinear``: (effect, params) pairs (the stick-slip ones are taken); ``force_column``:
        each ``Forces`` field's column in the vector the step map acts on ([x; inputs])."""
        self.columns, velocity, self.bounds = [], [], []   # per element
        for effect, p in nonlinear:
            for e in effect.elements if effect.stick_slip else ():
                self.columns.append(force_column[e.field])
                velocity.append(e.velocity)
                self.bounds.append((p[e.kinetic], p[e.kinetic] * p["breakaway_ratio"]))
        self.selector = np.array(velocity, float).reshape(-1, 4).T    # (4, ne)
        self.stuck = [True] * len(self.columns)  # from rest: every contact starts stuck
        self._sweeps = 2 if len(self.columns) > 1 else 1

    def __bool__(self) -> bool:
        return bool(self.columns)

    def reset(self) -> None:
        self.stuck = [True] * len(self.columns)

    def velocity_map(self, step_map: np.ndarray) -> tuple[np.ndarray, list[list[float]]]:
        """From a step map (n, n + n_inputs) whose first four rows are the mechanical states: the
        rows R (ne, n + n_inputs) giving the contacts' sliding velocities at the step's end, and
        G[i][j] = d v_i / d f_j; a contact whose force does not slow it is refused."""
        rows = self.selector.T @ step_map[:4]
        g = rows[:, self.columns].tolist()
        if any(g[i][i] >= 0.0 for i in range(len(g))):
            raise ValueError("a stick-slip contact's force does not slow its own sliding velocity over a step")
        return rows, g

    def solve(self, v_free: list[float], gains: list[list[float]]) -> list[float]:
        """The contacts' forces over the step, given their velocities at its end without them."""
        n = len(self.columns)
        stuck = self.stuck
        if n == 1:              # one contact (the usual case): no sweeps, the same arithmetic
            bound = self.bounds[0][1] if stuck[0] else self.bounds[0][0]
            need = -v_free[0] / gains[0][0]
            stuck[0] = abs(need) <= bound
            return [min(max(need, -bound), bound)]
        held = [0.0] * n
        bound = [self.bounds[i][1] if stuck[i] else self.bounds[i][0] for i in range(n)]
        for _ in range(self._sweeps):
            for i in range(n):
                v = v_free[i] + sum(gains[i][j] * held[j] for j in range(n) if j != i)
                need = -v / gains[i][i]
                held[i] = min(max(need, -bound[i]), bound[i])
                stuck[i] = abs(need) <= bound[i]
        return held


def refuse_stick_slip(nonlinear, where: str) -> None:
    """A simulator that holds forces explicitly (the whole car's) cannot run stick-slip:
    ParameterError naming the effect, rather than the sign-function chatter ``force`` gives."""
    for effect, _p in nonlinear:
        if effect.stick_slip:
            raise ParameterError(f"effect {effect.name}: stick-slip friction runs in the one-corner "
                                 f"simulators only, not in {where}")
