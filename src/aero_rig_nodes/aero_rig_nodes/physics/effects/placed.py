"""What a car has beyond its car file: effects at named corners and changes of the car itself, in one file.

A car file (``f4_single_seater.yaml``) is per axle; what the discrepancy loop finds sits
at one corner (a bump stop at RL) or on the car (a bar's rate, the body's mass). The two
live together here, read and written as a small YAML file beside the car file::

    car_effects:
      - {name: bump_stop, at: RL, gap_m: 0.004, stiffness_Npm: 60000.0}
      - {name: anti_roll_bar_error, at: front, delta_Npm: 5000.0}

``name`` is a library effect (``base.REGISTRY``: ``at`` one of the car's corners) or a car
term (``car_terms.CAR_TERMS``: ``at`` an axle or ``body``); the other keys are its
parameters, validated with their bounds (an error names the entry and the key). The same
file is the plant's truth (a car with effects the nominal model lacks) and the loop's
corrected model (the nominal with what it found).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import yaml

from ..errors import ParameterError
from ..vehicle.config import VehicleConfig
from ..yaml_text import load_yaml
from .across_axle import AXLE_EFFECTS, car_effect
from .base import REGISTRY
from .car_terms import CAR_TERMS, apply_car_term, car_term_places
from .on_car import CarEffect, place_effect

__all__ = ["PlacedEffects", "SECTION"]

SECTION = "car_effects"


@dataclass(frozen=True)
class PlacedEffects:
    """Library effects at corners and car terms (name, where, value), in file order."""

    effects: tuple[CarEffect, ...] = ()
    car_terms: tuple[tuple[str, str, float], ...] = ()

    def __bool__(self) -> bool:
        return bool(self.effects or self.car_terms)

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(ce.label for ce in self.effects) + tuple(f"{n}[{w}]" for n, w, _ in self.car_terms)

    def on(self, config: VehicleConfig) -> tuple[VehicleConfig, list[CarEffect]]:
        """The car with the car terms applied, and the effects to place on it (corners checked)."""
        for name, where, value in self.car_terms:
            if where not in car_term_places(config, CAR_TERMS[name]):
                raise ParameterError(f"{SECTION}: {name} at {where!r}: the car {config.name!r} has it at "
                                     f"{car_term_places(config, CAR_TERMS[name])}")
            config = apply_car_term(config, name, where, value)
        placed: list[CarEffect] = []
        for ce in self.effects:
            try:
                placed += place_effect(config, ce.effect, ce.corner, ce.params)
            except ParameterError as err:
                raise ParameterError(f"{SECTION}: {err}") from None
        return config, placed

    @classmethod
    def from_list(cls, entries: Any, source: str = SECTION) -> "PlacedEffects":
        if entries is None:
            return cls()
        if not isinstance(entries, Sequence) or isinstance(entries, (str, bytes)):
            raise ParameterError(f"{source}: must be a list of {{name: ..., at: ..., <parameter>: value}}")
        effects, terms = [], []
        for i, entry in enumerate(entries):
            where = f"{source}[{i}]"
            if not isinstance(entry, Mapping) or "name" not in entry or "at" not in entry:
                raise ParameterError(f"{where} = {entry!r}: needs 'name' and 'at'")
            name, at = str(entry["name"]), str(entry["at"])
            params = {k: v for k, v in entry.items() if k not in ("name", "at")}
            if name in CAR_TERMS:
                terms.append(_car_term(where, name, at, params))
            elif name in REGISTRY or name in AXLE_EFFECTS:
                effect = car_effect(name)
                effects.append(CarEffect(effect, at, effect.validate(params, f"{where}.{name}")))
            else:
                raise ParameterError(f"{where}.name = {name!r}: not an effect ({', '.join([*REGISTRY, *AXLE_EFFECTS])}) "
                                     f"or a car term ({', '.join(CAR_TERMS)})")
        return cls(tuple(effects), tuple(terms))

    def to_list(self) -> list[dict[str, Any]]:
        out: list[dict[str, Any]] = [{"name": ce.effect.name, "at": ce.at or ce.corner, **{k: float(v) for k, v in ce.params.items()}}
                                     for ce in self.effects]
        out = [e for i, e in enumerate(out) if e not in out[:i]]   # an axle's effect: once
        return out + [{"name": n, "at": w, CAR_TERMS[n].parameter: float(v)} for n, w, v in self.car_terms]

    @classmethod
    def from_yaml(cls, path: str | Path) -> "PlacedEffects":
        path = Path(path)
        try:
            data = load_yaml(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
            raise ParameterError(f"{path}: cannot read the car's effects: {err}") from err
        if not isinstance(data, Mapping) or set(data) != {SECTION}:
            raise ParameterError(f"{path}: must hold one key, {SECTION}: (a list of placed effects)")
        return cls.from_list(data[SECTION], f"{path}: {SECTION}")

    def to_yaml(self, path: str | Path, comment: str = "") -> None:
        head = "".join(f"# {line}\n" for line in comment.splitlines())
        Path(path).write_text(head + yaml.safe_dump({SECTION: self.to_list()}, sort_keys=False), encoding="utf-8")


def _car_term(where: str, name: str, at: str, params: Mapping[str, Any]) -> tuple[str, str, float]:
    term = CAR_TERMS[name]
    if set(params) != {term.parameter}:
        raise ParameterError(f"{where}: {name} takes one parameter, {term.parameter}; got {sorted(params)}")
    try:
        value = float(params[term.parameter])
    except (TypeError, ValueError) as err:
        raise ParameterError(f"{where}.{term.parameter} = {params[term.parameter]!r}: not a number") from err
    if not term.lower <= value <= term.upper:
        raise ParameterError(f"{where}.{term.parameter} = {value!r}: outside [{term.lower:g}, {term.upper:g}]")
    return name, at, value
