"""A setup study as an engineer writes it: one YAML file, validated before any case runs.

Over 400 lines because every key of the study file is validated here, with an error that
names the key and the value; the schema is one place to read.

::

    name: quarter_car_damping
    rig: quarter_car                  # quarter_car (one post) or seven_post (the full car)
    car: quarter_car_paper            # a packaged params set, or a params file (relative to this file)
    rate_hz: 1000                     # the simulation's sample rate
    test: {mode: heave, signal: random, road_class: C, speed_mps: 50, duration_s: 60, seed: 1}
    aero: [quasi_steady, transient]   # each case runs once per aero model (also: none)
    parameters:
      damping_Nspm:
        keys: [quarter_car.suspension_damping_Nspm]   # every key takes the value (ties)
        range: [200, 4000]
        scale: log                    # linear (default) or log
      # multiply: true makes the value a factor on each key's value in the car file
      # (front_damping: {keys: [car.front_axle.damper.bump_low_speed_Nspm, ...], multiply: true})
    conditions:                       # optional: the study is repeated at each combination
      air_speed_mps: {keys: [wing.air_speed_mps, test.speed_mps], values: [30, 50, 80]}
    objectives: [cpl_variation_N, ride_height_variation_m, body_acc_rms_mps2]
    method: {kind: grid, points: 25}  # grid | lhs (samples, seed) | differential_evolution
    batch_size: 8                     # cases per Dask task

``test`` is a rig test (``physics.rigtest.TestSpec``: its fields, or its one-line form),
the same description the rig nodes take. A parameter's ``keys`` are dotted names of the
car's params file (``car.front_axle.spring_rate_Npm``; the quarter car's
``quarter_car.suspension_damping_Nspm``, ``wing.span_m``) or of the test
(``test.speed_mps``): a speed study ties ``test.speed_mps`` to the air speed key. Every
range is checked at both ends against the parameter's physical bounds by building the car
there. ``conditions`` (same keys, a list of ``values``) are not setup but circumstance
(speed, wing size): every combination gets its own optimum, and the report says how far
the optimum moves under each. Unknown keys, unknown objectives, a bad method:
``StudySpecError`` naming the key.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from aero_rig_nodes.physics import ParameterError, RigParams
from aero_rig_nodes.physics.rigtest import TestSpec, TestSpecError, parse_test
from aero_rig_nodes.physics.vehicle import CarParams
from aero_rig_nodes.physics.vehicle.params import config_path
from aero_rig_nodes.physics.yaml_text import load_yaml

from ..errors import AnalysisError

__all__ = ["StudySpecError", "StudyParameter", "StudyCondition", "StudyMethod", "StudySpec", "load_study", "RIGS", "AERO_MODELS",
           "OBJECTIVES", "METHODS"]

RIGS = ("quarter_car", "seven_post")
AERO_MODELS = ("none", "quasi_steady", "transient")
METHODS = ("grid", "lhs", "differential_evolution")
# objective -> (rigs it exists on, description); computed in ``cases``.
OBJECTIVES: dict[str, tuple[tuple[str, ...], str]] = {
    "cpl_variation_N": (RIGS, "contact-patch load standard deviation (all corners' RMS) [N]"),
    "ride_height_variation_m": (RIGS, "ride-height standard deviation (axles' RMS) [m]"),
    "body_acc_rms_mps2": (RIGS, "body heave acceleration RMS [m/s^2]"),
    "cpl_variation_front_N": (("seven_post",), "front corners' contact-patch load standard deviation [N]"),
    "cpl_variation_rear_N": (("seven_post",), "rear corners' contact-patch load standard deviation [N]"),
    "ride_height_variation_front_m": (("seven_post",), "front ride-height standard deviation [m]"),
    "ride_height_variation_rear_m": (("seven_post",), "rear ride-height standard deviation [m]"),
    "aero_balance_variation_pct": (("seven_post",), "standard deviation of the front share of downforce [%]"),
}
TOP_KEYS = {"name", "rig", "car", "rate_hz", "test", "aero", "parameters", "conditions", "objectives", "method",
            "batch_size"}
METHOD_KEYS = {"grid": {"kind", "points"}, "lhs": {"kind", "samples", "seed"},
               "differential_evolution": {"kind", "minimise", "maxiter", "popsize", "seed", "tol"}}


class StudySpecError(AnalysisError):
    """A study file that cannot run: names the file, the key and the value."""


@dataclass(frozen=True)
class StudyParameter:
    name: str
    keys: tuple[str, ...]
    low: float
    high: float
    scale: str = "linear"          # linear | log
    multiply: bool = False         # the value is a factor on each key's value in the car file

    def grid(self, points: int) -> np.ndarray:
        if self.scale == "log":
            return np.geomspace(self.low, self.high, points)
        return np.linspace(self.low, self.high, points)

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """[0, 1] -> the range (log-uniform on a log scale)."""
        if self.scale == "log":
            return np.exp(np.log(self.low) + u * (np.log(self.high) - np.log(self.low)))
        return self.low + u * (self.high - self.low)


@dataclass(frozen=True)
class StudyCondition:
    """A circumstance the study is repeated under (each value its own optimum)."""

    name: str
    keys: tuple[str, ...]
    values: tuple[float, ...]


@dataclass(frozen=True)
class StudyMethod:
    kind: str
    points: int = 11
    samples: int = 32
    seed: int = 0
    minimise: str = ""
    maxiter: int = 30
    popsize: int = 8
    tol: float = 1e-3


@dataclass(frozen=True)
class StudySpec:
    name: str
    rig: str
    car: RigParams | CarParams
    car_source: str
    rate_hz: float
    test: TestSpec
    aero: tuple[str, ...]
    parameters: tuple[StudyParameter, ...]
    objectives: tuple[str, ...]
    method: StudyMethod
    batch_size: int = 8
    text: str = ""
    conditions: tuple[StudyCondition, ...] = ()                 # the file as read: the results folder keeps it, resume compares it

    @property
    def dt_s(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def digest(self) -> str:
        """What a results folder belongs to (the file's content, canonical)."""
        data = load_yaml(self.text) if self.text else {"name": self.name}
        return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]

    @property
    def condition_names(self) -> list[str]:
        return [c.name for c in self.conditions]

    def condition_points(self) -> list[dict[str, float]]:
        """Every combination of the conditions' values ([{}] without conditions)."""
        points: list[dict[str, float]] = [{}]
        for c in self.conditions:
            points = [{**p, c.name: v} for p in points for v in c.values]
        return points

    def with_values(self, values: Mapping[str, float]) -> tuple[RigParams | CarParams, TestSpec]:
        """The car and test with the conditions and parameters set (``ParameterError``/``TestSpecError``
        if out of range)."""
        changes: dict[str, float] = {}
        for c in self.conditions:
            for key in c.keys:
                changes[key] = float(values[c.name])
        for p in self.parameters:
            for key in p.keys:
                base = base_value(self.car, key) if p.multiply else 1.0
                changes[key] = base * float(values[p.name])
        return apply_changes(self.car, self.test, changes)


def apply_changes(car: RigParams | CarParams, test: TestSpec, changes: Mapping[str, float]
                  ) -> tuple[RigParams | CarParams, TestSpec]:
    """Set dotted keys of the car (its params file's names) and of the test (``test.*``)."""
    test_fields = {k.removeprefix("test."): v for k, v in changes.items() if k.startswith("test.")}
    car_changes = {k: v for k, v in changes.items() if not k.startswith("test.")}
    if car_changes:
        data = _car_dict(car)
        for key, value in car_changes.items():
            parent, last = _leaf(data, key)
            parent[last] = value
        car = CarParams.from_dict(data["car"], "car") if isinstance(car, CarParams) else RigParams.from_dict(data)
    if test_fields:
        test = TestSpec.from_fields(test_fields, test)
    return car, test


def base_value(car: RigParams | CarParams, key: str) -> float:
    """A car key's value in the study's car file (what a ``multiply`` parameter scales)."""
    parent, last = _leaf(_car_dict(car), key)
    return float(parent[last])


def _car_dict(car: RigParams | CarParams) -> dict[str, Any]:
    """The car as its params file nests it (the full car under ``car``)."""
    return {"car": car.to_dict()} if isinstance(car, CarParams) else car.to_dict()


def _leaf(data: dict[str, Any], key: str) -> tuple[dict[str, Any], str]:
    """(the mapping holding ``key``'s value, its last part); raise unless it is a numeric leaf."""
    node: Any = data
    *head, last = key.split(".")
    for part in head + [last]:
        if not isinstance(node, Mapping) or part not in node:
            raise ParameterError(f"{key}: not a parameter of the car (unknown key {part!r})")
        parent, node = node, node[part]
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise ParameterError(f"{key} = {node!r}: not a number, cannot be a study parameter")
    return parent, last


def load_study(path: str | Path) -> StudySpec:
    """Read and validate a study file; every error names the file and the key."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        data = load_yaml(text)
    except (OSError, yaml.YAMLError) as err:
        raise StudySpecError(f"{path}: cannot read the study: {err}") from err
    if not isinstance(data, Mapping):
        raise StudySpecError(f"{path}: a study is a mapping of {', '.join(sorted(TOP_KEYS))}")
    try:
        return _build(data, path.parent, text)
    except StudySpecError as err:
        raise StudySpecError(f"{path}: {err}") from err


def study_from_dict(data: Mapping[str, Any], base_dir: Path | None = None) -> StudySpec:
    """The same validation for a study given as a mapping (tests, scripts)."""
    return _build(data, base_dir or Path.cwd(), yaml.safe_dump(dict(data), sort_keys=True))


def _build(data: Mapping[str, Any], base_dir: Path, text: str) -> StudySpec:
    unknown = set(data) - TOP_KEYS
    if unknown:
        key = sorted(unknown)[0]
        raise StudySpecError(f"{key} = {data[key]!r}: unknown key (expected {', '.join(sorted(TOP_KEYS))})")
    for key in ("name", "rig", "car", "test", "parameters", "objectives", "method"):
        if key not in data:
            raise StudySpecError(f"{key}: missing key")
    rig = _choice("rig", data["rig"], RIGS)
    car, source = _car(rig, data["car"], base_dir)
    rate = _number("rate_hz", data.get("rate_hz", 1000.0), 10.0, 1e5)
    test = _test(data["test"])
    aero = _aero(data.get("aero", ["quasi_steady", "transient"]))
    objectives = _objectives(rig, data["objectives"])
    params = tuple(_parameter(name, entry, car, test) for name, entry in _mapping("parameters", data["parameters"]))
    if not params:
        raise StudySpecError("parameters = {}: a study varies at least one parameter")
    conditions = tuple(_condition(name, entry, car, test)
                       for name, entry in _mapping("conditions", data.get("conditions", {})))
    clash = {p.name for p in params} & {c.name for c in conditions}
    if clash:
        raise StudySpecError(f"conditions.{sorted(clash)[0]}: also a parameter (a name is one or the other)")
    method = _method(data["method"], objectives)
    batch = data.get("batch_size", 8)
    if isinstance(batch, bool) or not isinstance(batch, int) or not 1 <= batch <= 10000:
        raise StudySpecError(f"batch_size = {batch!r}: must be an integer in [1, 10000]")
    return StudySpec(str(data["name"]), rig, car, source, rate, test, aero, params, objectives, method, batch, text,
                     conditions)


def _mapping(key: str, value: Any):
    if not isinstance(value, Mapping):
        raise StudySpecError(f"{key} = {value!r}: must be a mapping")
    return value.items()


def _choice(key: str, value: Any, options: tuple[str, ...]) -> str:
    if value not in options:
        raise StudySpecError(f"{key} = {value!r}: must be one of {', '.join(options)}")
    return value


def _number(key: str, value: Any, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= float(value) <= hi:
        raise StudySpecError(f"{key} = {value!r}: must be a number in [{lo:g}, {hi:g}]")
    return float(value)


def _car(rig: str, name: Any, base_dir: Path) -> tuple[RigParams | CarParams, str]:
    if not isinstance(name, str) or not name:
        raise StudySpecError(f"car = {name!r}: must name a packaged params set or a params file")
    candidate = (base_dir / name).expanduser()
    try:
        path = candidate if candidate.is_file() else config_path(f"{name}.yaml")
        car = RigParams.from_yaml(path) if rig == "quarter_car" else CarParams.from_yaml(path)
    except ParameterError as err:
        raise StudySpecError(f"car = {name!r}: {err}") from err
    return car, str(path)


def _test(value: Any) -> TestSpec:
    try:
        if isinstance(value, str):
            return parse_test(value)
        if isinstance(value, Mapping):
            return TestSpec.from_fields(value)
    except TestSpecError as err:
        raise StudySpecError(str(err)) from err
    raise StudySpecError(f"test = {value!r}: must be a rig test (its fields as a mapping, or its one-line form)")


def _aero(value: Any) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items:
        raise StudySpecError(f"aero = {value!r}: must be a list of {', '.join(AERO_MODELS)}")
    for item in items:
        _choice("aero", item, AERO_MODELS)
    if len(set(items)) != len(items):
        raise StudySpecError(f"aero = {value!r}: lists a model twice")
    return tuple(items)


def _objectives(rig: str, value: Any) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not items:
        raise StudySpecError(f"objectives = {value!r}: must be a list of {', '.join(OBJECTIVES)}")
    for item in items:
        if item not in OBJECTIVES or rig not in OBJECTIVES[item][0]:
            known = [k for k, (rigs, _) in OBJECTIVES.items() if rig in rigs]
            raise StudySpecError(f"objectives: {item!r} is not an objective of the {rig} rig "
                                 f"(one of {', '.join(known)})")
    return tuple(items)


def _keys(where: str, entry: Mapping[str, Any]) -> list[str]:
    keys = entry.get("keys")
    keys = [keys] if isinstance(keys, str) else keys
    if not isinstance(keys, list) or not keys or not all(isinstance(k, str) for k in keys):
        raise StudySpecError(f"{where}.keys = {entry.get('keys')!r}: must list the dotted keys it sets")
    return keys


def _check_builds(where: str, label: str, values: list, keys: list[str], car, test) -> None:
    for value in values:
        try:
            apply_changes(car, test, {k: float(value) for k in keys})
        except (ParameterError, TestSpecError) as err:
            raise StudySpecError(f"{where}.{label} = {values!r}: {err}") from err


def _condition(name: str, entry: Any, car: RigParams | CarParams, test: TestSpec) -> StudyCondition:
    where = f"conditions.{name}"
    if not isinstance(entry, Mapping):
        raise StudySpecError(f"{where} = {entry!r}: must be a mapping with keys and values")
    extra = set(entry) - {"keys", "values"}
    if extra:
        raise StudySpecError(f"{where}.{sorted(extra)[0]}: unknown key (expected keys, values)")
    keys = _keys(where, entry)
    values = entry.get("values")
    if (not isinstance(values, list) or not values
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
            or not np.all(np.isfinite(values)) or len(set(values)) != len(values)):
        raise StudySpecError(f"{where}.values = {values!r}: must be a list of distinct numbers")
    _check_builds(where, "values", values, keys, car, test)
    return StudyCondition(name, tuple(keys), tuple(float(v) for v in values))


def _parameter(name: str, entry: Any, car: RigParams | CarParams, test: TestSpec) -> StudyParameter:
    where = f"parameters.{name}"
    if not isinstance(entry, Mapping):
        raise StudySpecError(f"{where} = {entry!r}: must be a mapping with keys and range")
    extra = set(entry) - {"keys", "range", "scale", "multiply"}
    if extra:
        raise StudySpecError(f"{where}.{sorted(extra)[0]}: unknown key (expected keys, range, scale, multiply)")
    multiply = entry.get("multiply", False)
    if not isinstance(multiply, bool):
        raise StudySpecError(f"{where}.multiply = {multiply!r}: must be true or false")
    keys = _keys(where, entry)
    rng = entry.get("range")
    if (not isinstance(rng, list) or len(rng) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in rng)
            or not np.all(np.isfinite(rng)) or not rng[0] < rng[1]):
        raise StudySpecError(f"{where}.range = {rng!r}: must be [low, high] with low < high")
    scale = _choice(f"{where}.scale", entry.get("scale", "linear"), ("linear", "log"))
    if scale == "log" and rng[0] <= 0:
        raise StudySpecError(f"{where}.range = {rng!r}: a log scale needs low > 0")
    if multiply:
        try:
            bases = {k: base_value(car, k) for k in keys}
        except ParameterError as err:
            raise StudySpecError(f"{where}.keys: {err}") from err
        for value in rng:
            try:
                apply_changes(car, test, {k: b * float(value) for k, b in bases.items()})
            except (ParameterError, TestSpecError) as err:
                raise StudySpecError(f"{where}.range = {rng!r} (factors): {err}") from err
    else:
        _check_builds(where, "range", rng, keys, car, test)
    return StudyParameter(name, tuple(keys), float(rng[0]), float(rng[1]), scale, multiply)


def _method(value: Any, objectives: tuple[str, ...]) -> StudyMethod:
    if not isinstance(value, Mapping):
        raise StudySpecError(f"method = {value!r}: must be a mapping with kind")
    kind = _choice("method.kind", value.get("kind"), METHODS)
    extra = set(value) - METHOD_KEYS[kind]
    if extra:
        key = sorted(extra)[0]
        raise StudySpecError(f"method.{key}: unknown key for {kind} (expected {', '.join(sorted(METHOD_KEYS[kind]))})")
    ints = {"points": (2, 10000), "samples": (1, 10 ** 6), "seed": (0, 2 ** 32 - 1), "maxiter": (1, 10000),
            "popsize": (2, 1000)}
    kwargs: dict[str, Any] = {"kind": kind}
    for key, (lo, hi) in ints.items():
        if key in value:
            v = value[key]
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise StudySpecError(f"method.{key} = {v!r}: must be an integer in [{lo}, {hi}]")
            kwargs[key] = v
    if "tol" in value:
        kwargs["tol"] = _number("method.tol", value["tol"], 0.0, 1.0)
    if kind == "differential_evolution":
        target = value.get("minimise", objectives[0])
        if target not in objectives:
            raise StudySpecError(f"method.minimise = {target!r}: must be one of the study's objectives "
                                 f"({', '.join(objectives)})")
        kwargs["minimise"] = target
    return StudyMethod(**kwargs)
