"""EffectSet: which effects are on, with their values; YAML / ROS params round trip.

The params shape (plain YAML or under ``/**: ros__parameters:``)::

    effects:
      bump_stop: {gap_m: 0.006, stiffness_Npm: 20000.0}
      damper_asymmetry: {half_difference_Nspm: 300.0}

so a node declares ``effects.<effect>.<parameter>`` doubles (``parameter_declarations``
lists them all with units, bounds and neutral defaults). Missing parameters take their
defaults; an effect whose values are all neutral is off, so a node can declare every
parameter and still run the nominal car.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Mapping, NamedTuple

import yaml

from ..errors import ParameterError
from ..params import RigParams, _unwrap_ros_params
from ..yaml_text import load_yaml
from .base import REGISTRY, Effect, LinearTerms, get_effect

__all__ = ["EffectSet", "ParamDeclaration", "parameter_declarations", "write_params_yaml", "load_model"]

SECTION = "effects"


@dataclass(frozen=True)
class EffectSet:
    """Active effects in registry order, each with its full parameter mapping (immutable)."""

    items: tuple[tuple[str, tuple[tuple[str, float], ...]], ...] = ()

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None) -> "EffectSet":
        """From ``{effect: {parameter: value}}`` (strict: unknown names and out-of-bound values
        raise ParameterError naming ``effects.<effect>.<parameter>``); neutral effects are dropped."""
        if data is None:
            return cls()
        if not isinstance(data, Mapping):
            raise ParameterError(f"{SECTION} = {data!r}: must be a mapping of effect names")
        chosen: dict[str, dict[str, float]] = {}
        for name, values in data.items():
            effect = get_effect(str(name))
            full = effect.validate(values or {}, SECTION)
            if effect.is_active(full):
                chosen[effect.name] = full
        return cls._ordered(chosen)

    @classmethod
    def _ordered(cls, chosen: Mapping[str, Mapping[str, float]]) -> "EffectSet":
        order = [n for n in REGISTRY if n in chosen]
        return cls(tuple((n, tuple((k, float(v)) for k, v in chosen[n].items())) for n in order))

    @classmethod
    def from_yaml(cls, path: str | Path) -> "EffectSet":
        """The ``effects`` section of a plain or ROS 2 params file (absent: no effects)."""
        path = Path(path)
        try:
            data = load_yaml(path.read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError) as err:
            raise ParameterError(f"{path}: cannot read effects: {err}") from err
        if not isinstance(data, Mapping):
            return cls()
        return cls.from_dict(_unwrap_ros_params(data, [SECTION]).get(SECTION))

    def to_dict(self) -> dict[str, dict[str, float]]:
        return {name: dict(values) for name, values in self.items}

    # ---- access ------------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.items)

    def params(self, name: str) -> dict[str, float]:
        return dict(dict(self.items)[name])

    def __iter__(self) -> Iterator[tuple[Effect, dict[str, float]]]:
        for name, values in self.items:
            yield REGISTRY[name], dict(values)

    def __len__(self) -> int:
        return len(self.items)

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def with_effect(self, name: str, values: Mapping[str, float]) -> "EffectSet":
        """Copy with ``name`` added or replaced (validated; neutral values remove it)."""
        chosen = self.to_dict()
        effect = get_effect(name)
        full = effect.validate(values, SECTION)
        chosen.pop(name, None)
        if effect.is_active(full):
            chosen[name] = full
        return self._ordered(chosen)

    def without(self, name: str) -> "EffectSet":
        return self._ordered({k: v for k, v in self.to_dict().items() if k != name})

    def __add__(self, other: "EffectSet") -> "EffectSet":
        return self._ordered({**self.to_dict(), **other.to_dict()})

    def linear_terms(self) -> LinearTerms:
        total = LinearTerms()
        for effect, p in self:
            terms = effect.linear_terms(p)
            if terms is not None:
                total = total + terms
        return total

    def nonlinear(self) -> list[tuple[Effect, dict[str, float]]]:
        return [(e, p) for e, p in self if e.linear_terms(p) is None]

    def describe(self) -> str:
        if not self.items:
            return "none"
        return "; ".join(f"{n}(" + ", ".join(f"{k}={v:.4g}" for k, v in vals) + ")" for n, vals in self.items)


class ParamDeclaration(NamedTuple):
    """One ROS parameter a node can declare for the effects (neutral default = off)."""

    name: str
    default: float
    unit: str
    lower: float
    upper: float
    description: str


def parameter_declarations() -> list[ParamDeclaration]:
    """``effects.<effect>.<parameter>`` for every registered effect."""
    return [ParamDeclaration(f"{SECTION}.{e.name}.{p.name}", p.default, p.unit, p.lower, p.upper,
                             f"{e.description}: {p.doc}")
            for e in REGISTRY.values() for p in e.parameters]


def write_params_yaml(path: str | Path, rig: RigParams, effects: EffectSet | None = None, *,
                      ros: bool = True) -> None:
    """One file for the rig nodes (``--params-file``), ``RigParams.from_yaml`` and
    ``EffectSet.from_yaml``: the rig sections plus ``effects`` (when any)."""
    data: dict[str, Any] = rig.to_dict()
    if effects:
        data[SECTION] = effects.to_dict()
    if ros:
        data = {"/**": {"ros__parameters": data}}
    Path(path).write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")


def load_model(path: str | Path) -> tuple[RigParams, EffectSet]:
    """Nominal parameters and effects from one params file: a plain rig YAML (an ``effects``
    key allowed beside the rig sections) or a ROS 2 params file such as ``write_params_yaml``'s."""
    path = Path(path)
    effects = EffectSet.from_yaml(path)
    try:
        data = load_yaml(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as err:
        raise ParameterError(f"{path}: cannot read parameters: {err}") from err
    if isinstance(data, Mapping) and SECTION in data:  # plain file: RigParams is strict about keys
        return RigParams.from_dict({k: v for k, v in data.items() if k != SECTION}), effects
    return RigParams.from_yaml(path), effects
