"""Terms of the whole car that no one corner holds: an axle's anti-roll bar, the body's mass and inertias.

The effect library (``base.Effect``) is written for one corner; these act on the car
itself, as changes of its configuration (``VehicleConfig``), so the changed car is exact
(its matrices rebuilt, not a held force). Each has a name, where it acts (an axle, or the
body), one parameter with its SI unit, physical bounds and a typical scale (for fits and
finite differences), and a neutral value 0.

* ``anti_roll_bar_error[axle]``: the bar's rate at the wheel pair (N/m of wheel-travel
  difference) differs by ``delta_Npm``; an axle without a bar gets one of that rate;
* ``body_mass_error[body]``: the sprung mass differs by ``delta_kg`` at the CG;
* ``pitch_inertia_error[body]``, ``roll_inertia_error[body]``: ``delta_kgm2``;
* ``cg_position_error[body]``: the CG sits ``delta_m`` ahead of the car file's (``_cg``);
* ``chassis_torsion[chassis]``: the chassis twists between its axles with compliance
  ``compliance_radpNm`` (rad per N m; the nominal's 0 is a rigid chassis), one more coordinate
  of the car (``VehicleConfig``: the halves' roll joined by a torsion spring of 1 / compliance).
  A compliance, not a stiffness, so that the neutral value is 0 like every other term's; a
  warp test (diagonal posts in anti-phase) sees it most.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

from ..errors import ParameterError
from ..vehicle.config import VehicleConfig

__all__ = ["CarTerm", "CAR_TERMS", "car_term_places", "apply_car_term"]


@dataclass(frozen=True)
class CarTerm:
    name: str
    parameter: str
    lower: float
    upper: float
    scale: float
    doc: str
    change: Callable[[VehicleConfig, str, float], VehicleConfig]
    on_axle: bool
    place: str = "body"          # where a term not on an axle acts: the body, or the chassis
    # Values the screen also tries exactly, for a term whose effect is far from linear in its
    # parameter over its range (a twist mode that moves through the band as the compliance grows).
    grid: tuple[float, ...] = ()


def _bar(config: VehicleConfig, axle: str, delta: float) -> VehicleConfig:
    corners = config.axle_corners[config.axle_names.index(axle)]
    if len(corners) != 2:
        raise ParameterError(f"anti_roll_bar_error[{axle}]: the axle has {len(corners)} corner(s), a bar needs two")
    bars = [list(b) for b in config.anti_roll_bars]
    for bar in bars:
        if (bar[0], bar[1]) == tuple(corners):
            bar[2] += delta
            break
    else:
        bars.append([corners[0], corners[1], delta])
    if any(b[2] < 0 for b in bars):
        raise ParameterError(f"anti_roll_bar_error[{axle}] = {delta!r} N/m: leaves the bar's rate below 0")
    return config.with_(anti_roll_bars=tuple((int(b[0]), int(b[1]), float(b[2])) for b in bars))


def _body(index: int) -> Callable[[VehicleConfig, str, float], VehicleConfig]:
    def change(config: VehicleConfig, where: str, delta: float) -> VehicleConfig:
        if index >= config.n_body:
            raise ParameterError(f"{config.name}: a heave-only body has no pitch or roll inertia")
        m = config.body_mass_matrix.astype(float).copy()
        m[index, index] += delta
        if m[index, index] <= 0:
            raise ParameterError(f"a body inertia change of {delta!r} leaves it <= 0")
        return config.with_(body_mass_matrix=m)
    return change


def _cg(config: VehicleConfig, where: str, delta: float) -> VehicleConfig:
    """The CG ``delta`` m ahead of the car file's: every x measured from it (corners, axles,
    loaders, wings) ``delta`` less; the inertias about it unchanged (an assumption: ballast
    moved along the car changes them too, by m d^2, 0.2 % of the F4's pitch inertia at 2 cm)."""
    if config.n_body < 3:
        raise ParameterError(f"{config.name}: a heave-only body has no CG position along the car")
    strips = tuple(replace(s, x_m=s.x_m - delta) for s in config.strips)
    return config.with_(corner_x_m=config.corner_x_m - delta, axle_x_m=config.axle_x_m - delta,
                        loader_x_m=config.loader_x_m - delta, strips=strips)


def _twist(config: VehicleConfig, where: str, delta: float) -> VehicleConfig:
    if config.n_body < 3:
        raise ParameterError(f"{config.name}: a heave-only body has no chassis to twist")
    return config.with_(chassis_twist_compliance_radpNm=config.chassis_twist_compliance_radpNm + delta)


CAR_TERMS = {t.name: t for t in (
    CarTerm("anti_roll_bar_error", "delta_Npm", -2e6, 2e6, 1000.0, "bar rate at the wheel pair - nominal", _bar, True),
    CarTerm("body_mass_error", "delta_kg", -500.0, 500.0, 1.0, "sprung mass - nominal", _body(0), False),
    CarTerm("pitch_inertia_error", "delta_kgm2", -1000.0, 1000.0, 1.0, "pitch inertia - nominal", _body(1), False),
    CarTerm("roll_inertia_error", "delta_kgm2", -500.0, 500.0, 0.5, "roll inertia - nominal", _body(2), False),
    CarTerm("cg_position_error", "delta_m", -0.5, 0.5, 0.005, "CG position along the car - nominal (forward +)",
            _cg, False),
    # 3 kN m/deg (a soft open-wheeler tub) is 5.7e-6 rad/N m, 30 kN m/deg 5.7e-7; the upper bound
    # (0.17 kN m/deg) is a chassis no car has, far beyond any fit.
    CarTerm("chassis_torsion", "compliance_radpNm", 0.0, 1e-4, 1e-7,
            "torsional compliance between the axles (rad/N m; nominal 0: rigid)", _twist, False, "chassis",
            tuple(1.0 / (1e3 * 10.0 ** (i / 12.0) * 180.0 / math.pi) for i in range(25))),   # 1-100 kN m/deg
)}


def car_term_places(config: VehicleConfig, term: CarTerm) -> tuple[str, ...]:
    """Where the term can act on this car: its axles with two corners, or the body."""
    if term.on_axle:
        return config.paired_axles
    if term.place == "chassis":
        return ("chassis",) if config.n_body == 3 else ()
    return ("body",) if term.name == "body_mass_error" or config.n_body == 3 else ()


def apply_car_term(config: VehicleConfig, name: str, where: str, value: float) -> VehicleConfig:
    """The car with the term's change (bounds checked: a ParameterError names term and value)."""
    term = CAR_TERMS[name]
    if not term.lower <= value <= term.upper:
        raise ParameterError(f"{name}[{where}].{term.parameter} = {value!r}: outside [{term.lower:g}, {term.upper:g}]")
    return term.change(config, where, float(value))
