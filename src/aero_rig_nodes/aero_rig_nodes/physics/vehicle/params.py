"""The full car's parameters: one typed, validated object, loaded from a ROS 2 params file.

Layout (``src/aero_rig_nodes/config/paper_corners.yaml`` is a complete example)::

    /**:
      ros__parameters:
        car:
          gravity_mps2: 9.80665
          chassis:    {sprung_mass_kg, pitch_inertia_kgm2, roll_inertia_kgm2, cg_to_front_axle_m, ...}
          front_axle: {track_m, unsprung_mass_kg, spring_rate_Npm, motion_ratio, ..., damper: {...}}
          rear_axle:  {...}
          aero:       {air_speed_mps, air_density_kgpm3, trim_*_ride_height_m, map: {...},
                       front_wing: {...}, rear_wing: {...}}
          loaders:    {front_x_m, front_y_m, rear_x_m, force_limit_N, bandwidth_hz}
          nonlinear:  {damper_curves, bump_stops, tire_lift_off}

Every number has a physical range (``schema.number``); unknown keys, missing keys, wrong
types (a boolean is not a number), non-finite and out-of-range values raise
``ParameterError`` naming the dotted key (``car.front_axle.spring_rate_Npm = -1.0: ...``).
The aero map is two flat, row-major lists (ROS 2 parameters hold no nested lists):
``front_downforce_N[i * len(rear_ride_height_m) + j]`` is the front axle's downforce at
front ride height i and rear ride height j.

Sign and axis conventions are those of ``vehicle`` (ISO 8855 / REP 103, x forward, y left,
z up; positions from the sprung CG); see the package docstring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Mapping

import yaml

from ..errors import ParameterError
from ..yaml_text import load_yaml
from .schema import Section, choice, flag, number, section, vector

__all__ = ["ChassisParams", "DamperParams", "AxleParams", "WingParams", "AeroMapParams", "AeroParams",
           "LoaderParams", "NonlinearParams", "CarParams", "config_path"]

STANDARD_GRAVITY_MPS2 = 9.80665


@dataclass(frozen=True)
class ChassisParams(Section):
    """Sprung body: mass, inertias about its CG (structural only, no air), CG position."""

    SECTION: ClassVar[str] = "chassis"
    sprung_mass_kg: float = field(metadata=number(1.0, 5000.0, "sprung mass incl. driver", lo_open=True))
    pitch_inertia_kgm2: float = field(metadata=number(0.01, 2e4, "Iyy about the sprung CG"))
    roll_inertia_kgm2: float = field(metadata=number(0.01, 1e4, "Ixx about the sprung CG"))
    cg_to_front_axle_m: float = field(metadata=number(0.05, 5.0, "a: CG to front axle"))
    cg_to_rear_axle_m: float = field(metadata=number(0.05, 5.0, "b: CG to rear axle"))
    cg_height_m: float = field(metadata=number(0.0, 2.0, "sprung CG above ground at trim (active CG)"))


@dataclass(frozen=True)
class DamperParams(Section):
    """Race damper at the damper (damper velocity = motion ratio * wheel velocity).

    Two-slope digressive curve per direction: force = c_low v up to the knee velocity,
    then c_high beyond it (c_high < c_low is digressive). Bump = compression.
    """

    SECTION: ClassVar[str] = "damper"
    bump_low_speed_Nspm: float = field(metadata=number(0.0, 1e6, "bump slope below the knee"))
    bump_high_speed_Nspm: float = field(metadata=number(0.0, 1e6, "bump slope above the knee"))
    bump_knee_mps: float = field(metadata=number(0.0, 10.0, "bump knee velocity", lo_open=True))
    rebound_low_speed_Nspm: float = field(metadata=number(0.0, 1e6, "rebound slope below the knee"))
    rebound_high_speed_Nspm: float = field(metadata=number(0.0, 1e6, "rebound slope above the knee"))
    rebound_knee_mps: float = field(metadata=number(0.0, 10.0, "rebound knee velocity", lo_open=True))


@dataclass(frozen=True)
class AxleParams(Section):
    """One axle's two (mirror-symmetric) corners: rates at the spring/damper, the tyre, the bar."""

    SECTION: ClassVar[str] = "axle"
    track_m: float = field(metadata=number(0.1, 5.0, "track (tyre centre to centre)"))
    unsprung_mass_kg: float = field(metadata=number(0.1, 500.0, "unsprung mass per corner"))
    spring_rate_Npm: float = field(metadata=number(0.0, 5e6, "spring rate at the spring", lo_open=True))
    motion_ratio: float = field(metadata=number(0.05, 5.0, "spring (and damper) travel per wheel travel"))
    anti_roll_bar_Nmprad: float = field(metadata=number(0.0, 1e7, "bar roll stiffness at the wheels"))
    tire_stiffness_Npm: float = field(metadata=number(1e3, 1e7, "tyre radial stiffness"))
    tire_damping_Nspm: float = field(metadata=number(0.0, 1e5, "tyre radial damping"))
    bump_stop_gap_m: float = field(metadata=number(0.0, 0.5, "wheel travel from trim to bump-stop contact",
                                                   lo_open=True))
    bump_stop_rate_Npm: float = field(metadata=number(0.0, 1e8, "bump-stop rate at the wheel"))
    damper: DamperParams = field(metadata=section(DamperParams, "damper curve"))


@dataclass(frozen=True)
class WingParams(Section):
    """A wing (thin-plate Theodorsen, heave + pitch), rigidly on the chassis.

    ``x_m`` is its pitch axis from the sprung CG (forward +), ``elastic_axis_a`` the axis
    in semichords aft of mid-chord (classical a: -1 leading edge, -0.5 quarter chord).
    ``lift_slope_per_rad`` scales the circulatory terms (2 pi: thin plate). The steady
    ``lift_coefficient`` is informational: the aero map already holds the wing's steady load.
    ``halves``: two strips at y = +-span/4 (the front wing over the two front loaders).
    """

    SECTION: ClassVar[str] = "wing"
    x_m: float = field(metadata=number(-10.0, 10.0, "pitch axis, from the CG, forward +"))
    chord_m: float = field(metadata=number(0.01, 3.0, "chord"))
    span_m: float = field(metadata=number(0.01, 5.0, "span"))
    elastic_axis_a: float = field(metadata=number(-1.0, 1.0, "pitch axis, semichords aft of mid-chord"))
    lift_slope_per_rad: float = field(metadata=number(0.1, 8.0, "effective lift-curve slope"))
    lift_coefficient: float = field(metadata=number(-5.0, 5.0, "steady CL, downforce positive"))
    incidence_from_pitch: bool = field(metadata=flag("body pitch changes the wing's incidence"))
    halves: bool = field(metadata=flag("split into left/right strips at +-span/4"))


@dataclass(frozen=True)
class AeroMapParams(Section):
    """Steady downforce per axle on a (front, rear) ride-height grid at a reference speed/density.

    Ride heights at the axle lines, forces at the axle lines (on the centre line).
    """

    SECTION: ClassVar[str] = "map"
    reference_speed_mps: float = field(metadata=number(1.0, 150.0, "speed the table was measured at"))
    reference_density_kgpm3: float = field(metadata=number(0.5, 1.6, "density the table was measured at"))
    front_ride_height_m: tuple[float, ...] = field(metadata=vector(-0.1, 0.5, "front grid", min_len=2,
                                                                   increasing=True))
    rear_ride_height_m: tuple[float, ...] = field(metadata=vector(-0.1, 0.5, "rear grid", min_len=2,
                                                                  increasing=True))
    front_downforce_N: tuple[float, ...] = field(metadata=vector(-1e5, 1e5, "front axle, row-major"))
    rear_downforce_N: tuple[float, ...] = field(metadata=vector(-1e5, 1e5, "rear axle, row-major"))
    interpolation: str = field(default="cubic", metadata=choice(("cubic", "linear"), "spline degree"))

    def _check_consistency(self) -> None:
        n = len(self.front_ride_height_m) * len(self.rear_ride_height_m)
        for name in ("front_downforce_N", "rear_downforce_N"):
            values = getattr(self, name)
            if len(values) != n:
                raise self._error(name, list(values),
                                  f"needs len(front_ride_height_m) * len(rear_ride_height_m) = {n} values")


@dataclass(frozen=True)
class AeroParams(Section):
    """Trim air state, the linearisation point (trim ride heights), the map and two wings."""

    SECTION: ClassVar[str] = "aero"
    air_speed_mps: float = field(metadata=number(0.0, 150.0, "trim air speed", lo_open=True))
    air_density_kgpm3: float = field(metadata=number(0.5, 1.6, "trim air density"))
    trim_front_ride_height_m: float = field(metadata=number(-0.1, 0.5, "front ride height at trim"))
    trim_rear_ride_height_m: float = field(metadata=number(-0.1, 0.5, "rear ride height at trim"))
    map: AeroMapParams = field(metadata=section(AeroMapParams, "steady aero map"))
    front_wing: WingParams = field(metadata=section(WingParams, "front wing"))
    rear_wing: WingParams = field(metadata=section(WingParams, "rear wing"))
    theodorsen_model: str = field(default="jones_low_k", metadata=choice(
        ("jones_low_k", "jones_high_k", "quasi_steady"), "C(k) realisation in time domain"))

    def _check_consistency(self) -> None:
        for name, grid in (("trim_front_ride_height_m", self.map.front_ride_height_m),
                           ("trim_rear_ride_height_m", self.map.rear_ride_height_m)):
            value = getattr(self, name)
            if not grid[0] <= value <= grid[-1]:
                raise self._error(name, value, f"must lie inside the map's grid [{grid[0]:g}, {grid[-1]:g}]")


@dataclass(frozen=True)
class LoaderParams(Section):
    """The three aero loaders: FL at (front_x, +front_y), FR at (front_x, -front_y), rear at (rear_x, 0)."""

    SECTION: ClassVar[str] = "loaders"
    front_x_m: float = field(metadata=number(-10.0, 10.0, "front loaders, from the CG, forward +"))
    front_y_m: float = field(metadata=number(0.0, 3.0, "front loaders' half spacing", lo_open=True))
    rear_x_m: float = field(metadata=number(-10.0, 10.0, "rear loader, from the CG, forward +"))
    force_limit_N: float = field(metadata=number(0.0, 1e6, "|force| each loader can deliver", lo_open=True))
    bandwidth_hz: float = field(metadata=number(0.0, 1e5, "force-loop bandwidth (first order); 0 = ideal"))

    def _check_consistency(self) -> None:
        if abs(self.front_x_m - self.rear_x_m) < 0.05:
            raise self._error("rear_x_m", self.rear_x_m, "must be >= 0.05 m from front_x_m (loaders collinear)")


@dataclass(frozen=True)
class NonlinearParams(Section):
    """Which nonlinear corner forces the nonlinear simulator adds (the linear model has none)."""

    SECTION: ClassVar[str] = "nonlinear"
    damper_curves: bool = field(default=True, metadata=flag("bump/rebound, low/high speed curves"))
    bump_stops: bool = field(default=True, metadata=flag("bump stops"))
    tire_lift_off: bool = field(default=True, metadata=flag("tyre contact force cannot pull"))


@dataclass(frozen=True)
class CarParams(Section):
    """The full car on the 7-post rig (root key ``car``)."""

    SECTION: ClassVar[str] = "car"
    chassis: ChassisParams = field(metadata=section(ChassisParams, "sprung body"))
    front_axle: AxleParams = field(metadata=section(AxleParams, "front corners"))
    rear_axle: AxleParams = field(metadata=section(AxleParams, "rear corners"))
    aero: AeroParams = field(metadata=section(AeroParams, "aerodynamics"))
    loaders: LoaderParams = field(metadata=section(LoaderParams, "aero loaders"))
    nonlinear: NonlinearParams = field(default_factory=lambda: NonlinearParams(),
                                       metadata=section(NonlinearParams, "nonlinear options"))
    gravity_mps2: float = field(default=STANDARD_GRAVITY_MPS2, metadata=number(0.0, 30.0, "gravity",
                                                                               lo_open=True))

    @classmethod
    def from_yaml(cls, path: str | Path) -> "CarParams":
        """Load a ROS 2 params file (``<node or /**>: ros__parameters: car: ...``) or a plain YAML."""
        path = Path(path)
        try:
            data = load_yaml(path.read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError) as err:
            raise ParameterError(f"{path}: cannot read parameters: {err}") from err
        if not isinstance(data, Mapping):
            raise ParameterError(f"{path}: top level must be a mapping, got {type(data).__name__}")
        car = _unwrap_ros(data).get("car")
        if car is None:
            raise ParameterError(f"{path}: car: missing key")
        return cls.from_dict(car, "car")

    @classmethod
    def from_flat(cls, flat: Mapping[str, Any]) -> "CarParams":
        """From dotted names (``car.front_axle.spring_rate_Npm``: what a node's parameters hold)."""
        nested: dict[str, Any] = {}
        for name, value in flat.items():
            parts = name.split(".")
            node = nested
            for part in parts[:-1]:
                node = node.setdefault(part, {})
            node[parts[-1]] = value
        return cls.from_dict(nested.get("car", {}), "car")

    @classmethod
    def named(cls, name: str) -> "CarParams":
        """A packaged set: ``paper_corners`` or ``race_car`` (``config/<name>.yaml``)."""
        return cls.from_yaml(config_path(f"{name}.yaml"))

    def to_yaml(self, path: str | Path, *, ros: bool = True) -> None:
        data: dict[str, Any] = {"car": self.to_dict()}
        if ros:
            data = {"/**": {"ros__parameters": data}}
        Path(path).write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")

    @property
    def wheelbase_m(self) -> float:
        return self.chassis.cg_to_front_axle_m + self.chassis.cg_to_rear_axle_m

    def _check_consistency(self) -> None:
        if not math.isfinite(self.wheelbase_m):  # pragma: no cover - ranges make it finite
            raise self._error("chassis", self.chassis, "wheelbase not finite")


def _unwrap_ros(data: Mapping[str, Any]) -> Mapping[str, Any]:
    """Merge every ``ros__parameters`` section in file order; a plain mapping passes through."""
    wrapped = [v["ros__parameters"] for v in data.values()
               if isinstance(v, Mapping) and isinstance(v.get("ros__parameters"), Mapping)]
    if not wrapped:
        return data
    merged: dict[str, Any] = {}
    for params in wrapped:
        if isinstance(params.get("car"), Mapping):
            merged["car"] = _deep_merge(merged.get("car", {}), params["car"])
    return merged


def _deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        out[key] = _deep_merge(out[key], value) if isinstance(value, Mapping) and isinstance(
            out.get(key), Mapping) else value
    return out


def config_path(name: str) -> Path:
    """``src/aero_rig_nodes/config/<name>`` in the source tree or the installed share folder."""
    here = Path(__file__).resolve()
    candidates = [here.parents[3] / "config" / name]
    candidates += [p / "share" / "aero_rig_nodes" / "config" / name for p in here.parents]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise ParameterError(f"parameter file {name} not found (looked in {candidates[0]})")
