"""Errors in the nominal parameters, as effects, so a mis-set parameter competes with
(and is not mistaken for) a new physical effect. Each is an absolute change of one
``QuarterCarParams`` field; the corrected model folds it into ``quarter_car``."""

from __future__ import annotations

from typing import ClassVar, Mapping

from ..params import RigParams
from .base import Effect, Forces, LinearTerms, Parameter, Signals, register


class ParameterErrorEffect(Effect):
    """Base: ``field`` of QuarterCarParams changed by ``delta``; bounds relative to nominal."""

    field: ClassVar[str] = ""
    relative_bounds: ClassVar[tuple[float, float]] = (-0.6, 1.5)
    signal: ClassVar[str] = ""   # the ``Signals`` quantity the change multiplies (force = delta * signal)

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        return Forces(**{self.acts_on[0]: p[self.parameters[0].name] * getattr(s, self.signal)})

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms:
        return LinearTerms(quarter_car={self.field: p[self.parameters[0].name]})

    def bounds(self, rig: RigParams | None = None) -> dict[str, tuple[float, float]]:
        """Relative to the nominal (at least the parameter's scale, so a zero nominal can move),
        and never past the physical limit: a corrected mass or stiffness stays > 0, a damping >= 0
        (a small nominal damping once gave a candidate of -17 N s/m, and the analysis aborted)."""
        if rig is None:
            return super().bounds(rig)
        value = getattr(rig.quarter_car, self.field)
        nominal = max(value, self.parameters[0].scale)
        lo, hi = self.relative_bounds
        floor = -value if self.field == "suspension_damping_Nspm" else -0.99 * value
        return {self.parameters[0].name: (max(lo * nominal, floor), hi * nominal)}

    def corrected(self, rig: RigParams, p: Mapping[str, float]) -> float:
        return getattr(rig.quarter_car, self.field) + p[self.parameters[0].name]


def _parameter_error(cls_name: str, name: str, description: str, field: str, acts_on: str, signal: str,
                     parameter: Parameter, relative_bounds: tuple[float, float] | None = None) -> type:
    """One parameter's error as a registered effect class (they differ only in these)."""
    attrs = {"name": name, "description": description, "field": field, "acts_on": (acts_on,), "signal": signal,
             "parameters": (parameter,), "__doc__": description, "__module__": __name__}
    if relative_bounds is not None:
        attrs["relative_bounds"] = relative_bounds
    return register(type(cls_name, (ParameterErrorEffect,), attrs))


# class name, effect name, what it says, the QuarterCarParams field, the force it adds and the
# signal it multiplies, its parameter (SI, bounds, neutral 0, scale), bounds relative to nominal.
SpringError = _parameter_error(
    "SpringError", "spring_error", "suspension spring rate differs from nominal", "suspension_stiffness_Npm",
    "suspension_N", "suspension_compression_m", Parameter("delta_Npm", "N/m", -1e6, 1e6, 0.0, 100.0, "ks - ks_nominal"))
DamperError = _parameter_error(
    "DamperError", "damper_error", "suspension damping differs from nominal (symmetric)", "suspension_damping_Nspm",
    "suspension_N", "suspension_velocity_mps", Parameter("delta_Nspm", "N s/m", -1e5, 1e5, 0.0, 100.0,
                                                         "cs - cs_nominal"), (-1.0, 1.5))
TyreStiffnessError = _parameter_error(
    "TyreStiffnessError", "tire_stiffness_error", "tyre stiffness differs from nominal", "tire_stiffness_Npm",
    "tire_N", "tire_compression_m", Parameter("delta_Npm", "N/m", -1e7, 1e7, 0.0, 1000.0, "ku - ku_nominal"))
SprungMassError = _parameter_error(
    "SprungMassError", "sprung_mass_error", "sprung mass differs from nominal", "sprung_mass_kg",
    "sprung_N", "sprung_acc_mps2", Parameter("delta_kg", "kg", -1e4, 1e4, 0.0, 1.0, "ms - ms_nominal"), (-0.5, 1.0))
UnsprungMassError = _parameter_error(
    "UnsprungMassError", "unsprung_mass_error", "unsprung mass differs from nominal", "unsprung_mass_kg",
    "unsprung_N", "unsprung_acc_mps2", Parameter("delta_kg", "kg", -1e4, 1e4, 0.0, 0.2, "mu - mu_nominal"),
    (-0.5, 1.0))
