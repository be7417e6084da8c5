"""Typed, validated model parameters (SI units in every field name).

One frozen dataclass per model (``QuarterCarParams``, ``WingParams``) and
``RigParams`` combining them, loaded from nested YAML such as
``src/aero_rig_nodes/config/quarter_car_paper.yaml``::

    quarter_car: {sprung_mass_kg: 40.0, ...}
    wing: {chord_m: 0.241, ...}
    gravity_mps2: 9.80665

Validation happens in ``__post_init__`` so a directly constructed object is
checked exactly like a loaded one. Unknown keys, missing keys, non-numbers
(including booleans), non-finite values and out-of-range values raise
``ParameterError`` naming the dotted key and the value. Nothing is clamped.

Extending: add a field with ``metadata=_positive()`` (or another check) to a
section, or a new section dataclass deriving from ``_Section`` and a field on
``RigParams`` (list it in ``RigParams._SECTIONS``); optional keys are fields
with a default.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, ClassVar, Mapping, TypeVar

import yaml

from .errors import ParameterError
from .yaml_text import load_yaml

__all__ = ["QuarterCarParams", "WingParams", "RigParams", "STANDARD_GRAVITY_MPS2", "field_range"]

STANDARD_GRAVITY_MPS2 = 9.80665

_Check = tuple[Callable[[float], bool], str]
_S = TypeVar("_S", bound="_Section")


def _positive(high: float | None = None) -> dict[str, Any]:
    """> 0 (and <= ``high``, a physical bound, when given)."""
    if high is None:
        return {"check": (lambda v: v > 0.0, "must be > 0"), "range": (0.0, math.inf)}
    return {"check": (lambda v: 0.0 < v <= high, f"must be > 0 and <= {high:g}"), "range": (0.0, high)}


def _non_negative(high: float | None = None) -> dict[str, Any]:
    """>= 0 (and <= ``high`` when given)."""
    if high is None:
        return {"check": (lambda v: v >= 0.0, "must be >= 0"), "range": (0.0, math.inf)}
    return {"check": (lambda v: 0.0 <= v <= high, f"must be >= 0 and <= {high:g}"), "range": (0.0, high)}


def _within(low: float, high: float) -> dict[str, Any]:
    """low <= value <= high."""
    return {"check": (lambda v: low <= v <= high, f"must be in [{low:g}, {high:g}]"), "range": (low, high)}


def _any_finite() -> dict[str, _Check]:
    return {"check": (lambda v: True, "")}


def field_range(f: dataclasses.Field) -> tuple[float, float] | None:
    """(low, high) physical range of a parameter field, if it has one (for node descriptors)."""
    return f.metadata.get("range")


def _as_float(key: str, value: Any) -> float:
    """Return ``value`` as a finite float or raise naming ``key`` and the value."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{key} = {value!r}: must be a number")
    number = float(value)
    if not math.isfinite(number):
        raise ParameterError(f"{key} = {number!r}: must be finite")
    return number


def _check_keys(prefix: str, given: Mapping[str, Any], known: list[str], required: list[str]) -> None:
    if not isinstance(given, Mapping):
        raise ParameterError(f"{prefix or '<root>'} = {given!r}: must be a mapping")
    for key in given:
        if key not in known:
            where = f"{prefix}.{key}" if prefix else str(key)
            raise ParameterError(f"{where} = {given[key]!r}: unknown key (expected one of {', '.join(known)})")
    for key in required:
        if key not in given:
            where = f"{prefix}.{key}" if prefix else key
            raise ParameterError(f"{where}: missing key")


def _required(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]


@dataclass(frozen=True)
class _Section:
    """Base of a flat section of numeric parameters; ``SECTION`` is its YAML key."""

    SECTION: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            key = f"{self.SECTION}.{f.name}"
            number = _as_float(key, getattr(self, f.name))
            check, rule = f.metadata.get("check", _any_finite()["check"])
            if not check(number):
                raise ParameterError(f"{key} = {number!r}: {rule}")
            object.__setattr__(self, f.name, number)

    @classmethod
    def from_dict(cls: type[_S], data: Mapping[str, Any]) -> _S:
        """Build from a flat mapping of this section's keys (strict, see module doc)."""
        _check_keys(cls.SECTION, data, [f.name for f in dataclasses.fields(cls)], _required(cls))
        return cls(**data)

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class QuarterCarParams(_Section):
    """Linear 2-DOF quarter car (paper Eq. 26, data of sec. 5.2).

    The sprung mass includes the wing's structural mass; the wing's *added*
    (air) mass is not in here, it comes from ``WingParams``.
    """

    SECTION: ClassVar[str] = "quarter_car"
    # Physical bounds: generous for any car on a rig (a bound catches a unit slip or a
    # garbage value, it is not a design limit).
    sprung_mass_kg: float = field(metadata=_positive(5000.0))
    unsprung_mass_kg: float = field(metadata=_positive(500.0))
    tire_stiffness_Npm: float = field(metadata=_positive(1e7))
    suspension_stiffness_Npm: float = field(metadata=_positive(1e7))
    suspension_damping_Nspm: float = field(metadata=_non_negative(1e6))


@dataclass(frozen=True)
class WingParams(_Section):
    """Wing in heave, thin-plate (Theodorsen) model, per the paper sec. 2-3.

    ``lift_coefficient`` is the steady coefficient in the downforce sense
    (positive = downforce, inverted wing); it only sets the steady load
    D0 = 1/2 rho U^2 c span CL (Eq. 14) and the static tire load, not the
    unsteady transfer function, which depends on rho, U, c and span only.
    """

    SECTION: ClassVar[str] = "wing"
    chord_m: float = field(metadata=_positive(5.0))
    span_m: float = field(metadata=_positive(10.0))
    # Theodorsen's theory is incompressible: beyond ~150 m/s (Mach 0.45) it is not this model.
    air_speed_mps: float = field(metadata=_positive(150.0))
    air_density_kgpm3: float = field(metadata=_positive(2.0))
    lift_coefficient: float = field(metadata=_within(-5.0, 5.0))


@dataclass(frozen=True)
class RigParams:
    """Everything one corner of the rig needs: quarter car, wing, gravity."""

    _SECTIONS: ClassVar[dict[str, type[_Section]]] = {
        "quarter_car": QuarterCarParams, "wing": WingParams}

    quarter_car: QuarterCarParams
    wing: WingParams
    gravity_mps2: float = STANDARD_GRAVITY_MPS2

    def __post_init__(self) -> None:
        for name, cls in self._SECTIONS.items():
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"{name} = {getattr(self, name)!r}: must be a {cls.__name__}")
        g = _as_float("gravity_mps2", self.gravity_mps2)
        if not 0.0 < g <= 100.0:
            raise ParameterError(f"gravity_mps2 = {g!r}: must be > 0 and <= 100")
        object.__setattr__(self, "gravity_mps2", g)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "RigParams":
        """Build from the nested mapping (sections required, ``gravity_mps2`` optional)."""
        known = list(cls._SECTIONS) + ["gravity_mps2"]
        _check_keys("", data, known, list(cls._SECTIONS))
        sections = {name: sec.from_dict(data[name]) for name, sec in cls._SECTIONS.items()}
        return cls(**sections, gravity_mps2=data.get("gravity_mps2", STANDARD_GRAVITY_MPS2))

    @classmethod
    def from_yaml(cls, path: str | Path) -> "RigParams":
        """Load a YAML parameter file; a YAML syntax error is a ParameterError too."""
        path = Path(path)
        try:
            data = load_yaml(path.read_text(encoding="utf-8"))
        except yaml.YAMLError as err:
            raise ParameterError(f"{path}: not valid YAML: {err}") from err
        if data is None:
            raise ParameterError(f"{path}: empty parameter file")
        if not isinstance(data, Mapping):
            raise ParameterError(f"{path}: top level must be a mapping, got {type(data).__name__}")
        return cls.from_dict(_unwrap_ros_params(data, list(cls._SECTIONS) + ["gravity_mps2"]))

    @classmethod
    def paper(cls) -> "RigParams":
        """The paper's parameters, read from the packaged default YAML."""
        return cls.from_yaml(default_params_path())

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {name: getattr(self, name).to_dict() for name in self._SECTIONS}
        out["gravity_mps2"] = self.gravity_mps2
        return out

    def to_yaml(self, path: str | Path, *, ros: bool = False) -> None:
        """Write the parameters; ``ros=True`` wraps them as a ROS 2 params file
        (``/**: ros__parameters:``) that the rig nodes load with ``--params-file``."""
        data: dict[str, Any] = self.to_dict()
        if ros:
            data = {"/**": {"ros__parameters": data}}
        Path(path).write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")

    def replace(self, **sections: Any) -> "RigParams":
        """Copy with whole sections or ``gravity_mps2`` replaced (validated again)."""
        return dataclasses.replace(self, **sections)


def _unwrap_ros_params(data: Mapping[str, Any], keys: list[str]) -> Mapping[str, Any]:
    """A ROS 2 params file (``<node or /**>: ros__parameters: {...}``) -> the rig's keys.

    Sections are merged in file order (a node's section after ``/**`` overrides it);
    only the rig's own keys are kept, the nodes' other parameters are not ours.
    A plain physics YAML passes through unchanged.
    """
    wrapped = [v["ros__parameters"] for v in data.values()
               if isinstance(v, Mapping) and isinstance(v.get("ros__parameters"), Mapping)]
    if not wrapped:
        return data
    merged: dict[str, Any] = {}
    for params in wrapped:
        for key in keys:
            if key in params:
                value = params[key]
                merged[key] = {**merged.get(key, {}), **value} if isinstance(value, Mapping) else value
    return merged


def default_params_path() -> Path:
    """``src/aero_rig_nodes/config/quarter_car_paper.yaml`` (source tree or installed share)."""
    here = Path(__file__).resolve()
    candidates = [here.parents[2] / "config" / "quarter_car_paper.yaml"]
    for parent in here.parents:
        candidates.append(parent / "share" / "aero_rig_nodes" / "config" / "quarter_car_paper.yaml")
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise ParameterError(f"default parameter file not found (looked in {candidates[0]})")
