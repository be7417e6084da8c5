"""The effect library's interface: a physical term the nominal quarter car lacks.

An effect is a small class (like a PySINDy feature-library term or a rosbags
storage plugin) with a ``name``, named ``parameters`` (SI unit in the name,
physical bounds, a *neutral* default at which it adds nothing) and the force it
adds, ``force(signals, params) -> Forces``. Adding one is one file plus
``@register``; nothing else changes (see ``effects/__init__.py``).

Force convention (``Forces``), all in N, deviations from static equilibrium:

* ``suspension_N`` - extra force in the suspension, compression positive: pushes the
  sprung mass up and the unsprung mass down (a stiffer spring adds ``dk (y2 - y1)``);
* ``tire_N``       - extra force in the tyre, compression positive: pushes the unsprung
  mass up and is part of the measured tyre load;
* ``sprung_N`` / ``unsprung_N`` - external force on that mass, positive DOWN (non-aero,
  e.g. an inertia error ``dm * acc``);
* ``aero_N``       - extra aerodynamic force on the sprung mass, positive DOWN
  (downforce); part of the measured aero force.

Signals (``Signals``) are y positive up: displacements, velocities, accelerations,
road and road velocity, and the Theodorsen circulatory downforce. Arrays (a whole
record) or floats (one step) alike.

Two kinds of effect:

* **linear** effects return ``LinearTerms`` from ``linear_terms(params)``: the simulator
  folds them into the exact discretisation (masses and stiffnesses, gains from signals
  to forces, a lag on the circulatory force). Their ``force`` is used only on whole
  records (screening regressors) and may use accelerations or the aero force.
* **nonlinear** effects (``linear_terms`` returns None) must be memoryless functions of
  displacements, velocities and road; the simulator holds their force over each step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping, NamedTuple

import numpy as np

from ..errors import ParameterError
from ..params import QuarterCarParams, RigParams

__all__ = ["Parameter", "Signals", "Forces", "FORCE_FIELDS", "SIGNAL_INPUTS", "LinearTerms", "Effect",
           "REGISTRY", "register", "get_effect"]

FORCE_FIELDS = ("suspension_N", "tire_N", "sprung_N", "unsprung_N", "aero_N")
SIGNAL_INPUTS = ("sprung_disp_m", "unsprung_disp_m", "sprung_vel_mps", "unsprung_vel_mps",
                 "road_m", "road_vel_mps")


@dataclass(frozen=True)
class Parameter:
    """One effect parameter: SI unit in the name, physical bounds, neutral default.

    ``linear``: the force is linear in this parameter (zero at 0) given the others, so
    the screen can fit it by least squares. ``fit``: identification estimates it
    (a fixed modelling choice such as a smoothing velocity has ``fit=False``).
    ``scale``: a typical magnitude, for normalising fits and finite differences.
    """

    name: str
    unit: str
    lower: float
    upper: float
    default: float
    scale: float
    doc: str
    linear: bool = True
    fit: bool = True


class Signals(NamedTuple):
    """State of the corner that an effect may use (SI, y positive up)."""

    sprung_disp_m: Any
    unsprung_disp_m: Any
    sprung_vel_mps: Any
    unsprung_vel_mps: Any
    road_m: Any
    road_vel_mps: Any
    sprung_acc_mps2: Any = None        # whole records only (linear effects)
    unsprung_acc_mps2: Any = None
    circulatory_N: Any = None          # Theodorsen circulatory downforce, whole records only
    dt_s: float | None = None

    @property
    def suspension_compression_m(self) -> Any:
        return self.unsprung_disp_m - self.sprung_disp_m

    @property
    def suspension_velocity_mps(self) -> Any:
        """Compression rate (bump positive)."""
        return self.unsprung_vel_mps - self.sprung_vel_mps

    @property
    def tire_compression_m(self) -> Any:
        return self.road_m - self.unsprung_disp_m

    @property
    def tire_velocity_mps(self) -> Any:
        return self.road_vel_mps - self.unsprung_vel_mps


class Forces(NamedTuple):
    """What an effect adds (see the module docstring for directions)."""

    suspension_N: Any = 0.0
    tire_N: Any = 0.0
    sprung_N: Any = 0.0
    unsprung_N: Any = 0.0
    aero_N: Any = 0.0


# Rows: FORCE_FIELDS; columns: SIGNAL_INPUTS (a linear effect's force = gains @ signals).
_QC_FIELDS = tuple(QuarterCarParams.__dataclass_fields__)


@dataclass(frozen=True)
class LinearTerms:
    """A linear effect in the form the simulator discretises exactly.

    ``quarter_car``: absolute changes of ``QuarterCarParams`` fields (kg, N/m, N s/m);
    ``gains``: (5, 6) matrix, forces ``FORCE_FIELDS`` = gains @ ``SIGNAL_INPUTS``;
    ``aero_lag_s``: first-order lag on the circulatory aero force;
    ``steady_downforce_N``: a change of the steady downforce D0 (static: it moves the
    equilibrium and the mean aero force, not the dynamics about it);
    ``zero_ref_aero_stiffness_Npm``: the part of the ride-height stiffness (already in
    ``gains`` for the dynamics) whose map is referenced to the contract's zero, not to the
    equilibrium: at the static sag it adds downforce too (``lti.static_outputs``).
    """

    quarter_car: Mapping[str, float] = field(default_factory=dict)
    gains: np.ndarray = field(default_factory=lambda: np.zeros((len(FORCE_FIELDS), len(SIGNAL_INPUTS))))
    aero_lag_s: float = 0.0
    steady_downforce_N: float = 0.0
    zero_ref_aero_stiffness_Npm: float = 0.0

    def __add__(self, other: "LinearTerms") -> "LinearTerms":
        qc = dict(self.quarter_car)
        for key, value in other.quarter_car.items():
            qc[key] = qc.get(key, 0.0) + value
        return LinearTerms(qc, self.gains + other.gains, self.aero_lag_s + other.aero_lag_s,
                           self.steady_downforce_N + other.steady_downforce_N,
                           self.zero_ref_aero_stiffness_Npm + other.zero_ref_aero_stiffness_Npm)

    @staticmethod
    def gain(force: str, signal: str, value: float) -> np.ndarray:
        g = np.zeros((len(FORCE_FIELDS), len(SIGNAL_INPUTS)))
        g[FORCE_FIELDS.index(force), SIGNAL_INPUTS.index(signal)] = value
        return g

    def apply(self, qc: QuarterCarParams) -> QuarterCarParams:
        """The quarter car with the parameter changes applied (validated: a mass or
        stiffness pushed to <= 0 is a ParameterError)."""
        unknown = set(self.quarter_car) - set(_QC_FIELDS)
        if unknown:
            raise ParameterError(f"linear terms change unknown quarter_car field(s) {sorted(unknown)}")
        values = qc.to_dict()
        for key, delta in self.quarter_car.items():
            values[key] += delta
        return QuarterCarParams(**values)


class Effect:
    """Base class: subclasses set ``name``, ``description``, ``parameters`` and ``force``."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    parameters: ClassVar[tuple[Parameter, ...]] = ()
    # The Forces fields this effect can make non-zero (the simulator feeds back only these).
    acts_on: ClassVar[tuple[str, ...]] = ()
    # Friction effects: the contacts they model ("suspension", "sprung_guide", ...). Two models of
    # one contact are alternatives, not a pair (the search does not combine them).
    contacts: ClassVar[tuple[str, ...]] = ()
    # Stick-slip friction (``stiction``): its contacts' forces are solved over each step by the
    # simulators, not taken from ``force`` (which is their sliding limit, for the screen).
    stick_slip: ClassVar[bool] = False
    # On the whole car: the effect can also sit at an axle, the same parameters at both its corners
    # (a setup set per axle: the packers' gap and rate).
    per_axle: ClassVar[bool] = False
    # On the whole car only (``across_axle``): the effect acts across an axle's two corners.
    across_axle: ClassVar[bool] = False

    def force(self, s: Signals, p: Mapping[str, float]) -> Forces:
        raise NotImplementedError

    def linear_terms(self, p: Mapping[str, float]) -> LinearTerms | None:
        """The exact linear form, or None for a nonlinear effect (held-force integration)."""
        return None

    def max_slope(self, p: Mapping[str, float]) -> tuple[float, float]:
        """Largest stiffness [N/m] and damping [N s/m] the force can show (nonlinear effects):
        the simulator sub-steps so that a force held over a step stays stable and accurate."""
        return 0.0, 0.0

    def max_step_s(self, p: Mapping[str, float]) -> float:
        """Longest (sub)step [s] the effect's scheme stays accurate on, whatever its slopes (a
        stick-slip friction's transitions are resolved to a step); inf: no limit."""
        return math.inf

    def screen_grid(self, name: str, s: Signals) -> np.ndarray | None:
        """Values of a nonlinear parameter ``name`` to try when screening on signals ``s``
        (None: 9 points across its bounds)."""
        return None

    @property
    def is_linear(self) -> bool:
        return self.linear_terms(self.defaults()) is not None

    # ---- parameters --------------------------------------------------------------------
    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        return tuple(p.name for p in cls.parameters)

    @classmethod
    def defaults(cls) -> dict[str, float]:
        return {p.name: p.default for p in cls.parameters}

    def bounds(self, rig: RigParams | None = None) -> dict[str, tuple[float, float]]:
        """Physical bounds; a nominal-parameter error narrows them to keep the car physical."""
        return {p.name: (p.lower, p.upper) for p in self.parameters}

    def is_active(self, p: Mapping[str, float]) -> bool:
        """False when the values make the effect add nothing (the neutral defaults)."""
        return any(p[q.name] != q.default for q in self.parameters if q.linear)

    def validate(self, values: Mapping[str, Any], prefix: str = "effects") -> dict[str, float]:
        """Complete ``values`` with defaults, check numbers and bounds (ParameterError names the key)."""
        known = self.parameter_names()
        where = f"{prefix}.{self.name}"
        if not isinstance(values, Mapping):
            raise ParameterError(f"{where} = {values!r}: must be a mapping of {', '.join(known)}")
        out = self.defaults()
        for key, value in values.items():
            if key not in known:
                raise ParameterError(f"{where}.{key} = {value!r}: unknown key (expected one of {', '.join(known)})")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"{where}.{key} = {value!r}: must be a finite number")
            out[key] = float(value)
        for q in self.parameters:
            if not q.lower <= out[q.name] <= q.upper:
                raise ParameterError(f"{where}.{q.name} = {out[q.name]!r}: must be in [{q.lower:g}, {q.upper:g}] "
                                     f"{q.unit}")
        return out

    def __repr__(self) -> str:
        return f"<effect {self.name}>"


REGISTRY: dict[str, Effect] = {}


def register(cls: type[Effect]) -> type[Effect]:
    """Class decorator: add one instance of ``cls`` to ``REGISTRY`` under ``cls.name``."""
    if not cls.name or cls.name in REGISTRY:
        raise ValueError(f"effect name {cls.name!r} is empty or already registered")
    names = [p.name for p in cls.parameters]
    if len(set(names)) != len(names):
        raise ValueError(f"effect {cls.name}: duplicate parameter names {names}")
    REGISTRY[cls.name] = cls()
    return cls


def get_effect(name: str) -> Effect:
    try:
        return REGISTRY[name]
    except KeyError:
        raise ParameterError(f"effects.{name}: unknown effect (known: {', '.join(sorted(REGISTRY))})") from None

