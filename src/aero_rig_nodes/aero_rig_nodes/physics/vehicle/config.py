"""``VehicleConfig``: one vehicle description for the quarter car and the full car.

Corners are arrays indexed by corner id (1 corner, or FL, FR, RL, RR), the chassis has 1
(heave) or 3 (heave, pitch, roll) body DOF, wing strips and loaders are lists. Every model
in ``vehicle`` (state spaces, streaming plant, loaders, loops, simulators) is built from
this one object, so the quarter car and the full car run the same code:

* ``VehicleConfig.from_rig_params(rig)``: the paper's quarter car (``physics.params.RigParams``);
  1 corner and 1 loader at the CG, the paper's heave-only wing, no aero map (the steady
  load is the wing's D0 at the trim speed).
* ``VehicleConfig.from_car_params(car)``: the full car (``vehicle.params.CarParams``).

Assumptions stated here: a rigid chassis unless ``chassis_twist_compliance_radpNm`` > 0
(below); small angles; the suspension acts vertically
at each tyre's (x, y) with a constant motion ratio; wheel rate = spring rate * MR^2,
damper likewise (``corner_forces``); the anti-roll bar adds k_bar (s_L - s_R) at the
wheels, k_bar = bar roll stiffness / track^2; unsprung masses move vertically only;
no anti-dive/anti-squat or roll-centre load paths (all load goes through the springs).
A chassis that twists (``chassis_twist_compliance_radpNm`` > 0, rad per N m; 0: rigid): the
body's roll is two rotations, the front half's (every point ahead of the CG: the front corners
and loaders) and the rear half's, joined by a torsion spring of stiffness 1 / compliance; the
roll inertia is split between the halves as the sprung mass is (front share s = b / wheelbase).
In the coordinates roll (the inertia-weighted mean of the halves') and twist tau (front roll
minus rear) the kinetic energy stays diagonal: roll keeps Ixx, twist has s (1 - s) Ixx. Twist is
one more coordinate at the end of q (``n_twist``); a point ahead of the CG moves
(1 - s) y tau with it, one behind -s y tau. The wings' apparent mass and aero forces act on the
rigid coordinates only (their roll coupling is small beside the body's; an assumption).
States are deviations from the static equilibrium at trim (gravity + trim downforce on
the rig), solved in ``statics`` (``static_tire_load_N``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..params import QuarterCarParams, RigParams, WingParams
from .aeromap import AeroMap
from .corner_forces import DamperCurves
from .geometry import AXLE_NAMES, CORNER_NAMES, LOADER_NAMES, FL, FR, RL, RR, body_rows
from .params import CarParams
from .wings import WingStrip, strips_from_params

__all__ = ["VehicleConfig", "AERO_MODELS"]


AERO_MODELS = ("none", "steady", "quasi_steady", "transient")


@dataclass(frozen=True, eq=False)
class VehicleConfig:
    """The vehicle as arrays (SI units; positions from the sprung CG, x forward, y left)."""

    name: str
    body_mass_matrix: NDArray[np.float64]          # structural, (n_body, n_body): diag(m, Iyy, Ixx)
    corner_names: tuple[str, ...]
    corner_x_m: NDArray[np.float64]
    corner_y_m: NDArray[np.float64]
    unsprung_mass_kg: NDArray[np.float64]
    wheel_rate_Npm: NDArray[np.float64]
    dampers: DamperCurves                          # at the wheel; linear models use dampers.linear_Nspm
    tire_stiffness_Npm: NDArray[np.float64]
    tire_damping_Nspm: NDArray[np.float64]
    bump_stop_gap_m: NDArray[np.float64]
    bump_stop_rate_Npm: NDArray[np.float64]
    anti_roll_bars: tuple[tuple[int, int, float], ...]   # (left corner, right corner, k_bar N/m)
    axle_names: tuple[str, ...]
    axle_x_m: NDArray[np.float64]
    axle_corners: tuple[tuple[int, ...], ...]      # corners under each axle (road under it = their mean)
    strips: tuple[WingStrip, ...]
    air_speed_mps: float
    air_density_kgpm3: float
    theodorsen_model: str
    trim_downforce_N: NDArray[np.float64]          # per axle, at trim
    loader_names: tuple[str, ...]
    loader_x_m: NDArray[np.float64]
    loader_y_m: NDArray[np.float64]
    loader_force_limit_N: float = 1e9
    loader_bandwidth_hz: float = 0.0               # 0: ideal actuator
    aero_map: AeroMap | None = None
    trim_ride_height_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    cg_height_m: float = 0.0
    gravity_mps2: float = 9.80665
    nonlinear: tuple[str, ...] = ()                # subset of ("damper_curves", "bump_stops", "tire_lift_off")
    chassis_twist_compliance_radpNm: float = 0.0   # 0: a rigid chassis (module docstring)

    def __post_init__(self) -> None:
        if self.n_body not in (1, 3):
            raise ParameterError(f"{self.name}: body mass matrix {self.body_mass_matrix.shape}: need 1 or 3 DOF")
        if self.n_body == 1 and any(s.incidence_from_pitch for s in self.strips):
            raise ParameterError(f"{self.name}: a wing with incidence from pitch needs the pitch DOF")
        if len(self.loader_names) != self.n_body:
            raise ParameterError(f"{self.name}: {len(self.loader_names)} loaders for {self.n_body} body DOF")
        twist = self.chassis_twist_compliance_radpNm
        if not (np.isfinite(twist) and twist >= 0.0):
            raise ParameterError(f"{self.name}: chassis_twist_compliance_radpNm = {twist!r}: must be >= 0 (0: rigid)")
        if twist > 0 and (self.n_body != 3 or not (self.axle_x_m.min() < 0.0 < self.axle_x_m.max())):
            raise ParameterError(f"{self.name}: a chassis that twists needs the roll DOF and an axle each side "
                                 "of the CG")

    # ---- sizes and geometry -----------------------------------------------------------------
    @property
    def n_body(self) -> int:
        return self.body_mass_matrix.shape[0]

    @property
    def n_corners(self) -> int:
        return self.corner_x_m.size

    @property
    def n_twist(self) -> int:
        """1 when the chassis twists between its axles (the last coordinate of q), else 0."""
        return 1 if self.chassis_twist_compliance_radpNm > 0 else 0

    @property
    def n_dof(self) -> int:
        return self.n_body + self.n_corners + self.n_twist

    @property
    def sprung_mass_kg(self) -> float:
        return float(self.body_mass_matrix[0, 0])

    @property
    def corner_rows(self) -> NDArray[np.float64]:
        """(n_corners, n_body): body-point heave above each tyre per body coordinate."""
        return body_rows(self.corner_x_m, self.corner_y_m, self.n_body)

    @property
    def front_roll_share(self) -> float:
        """s = b / wheelbase: the front half's share of the roll inertia (and of the sprung mass)."""
        front, rear = self.axle_x_m.max(), self.axle_x_m.min()
        return float(-rear / (front - rear))

    @property
    def twist_inertia_kgm2(self) -> float:
        """s (1 - s) Ixx: the inertia of the twist coordinate (module docstring)."""
        s = self.front_roll_share
        return s * (1.0 - s) * float(self.body_mass_matrix[2, 2])

    def point_rows(self, x_m, y_m) -> NDArray[np.float64]:
        """(n_points, n_dof): heave of body points per coordinate of q (the body's, the wheels'
        zeros, and the twist's when the chassis twists)."""
        g = body_rows(x_m, y_m, self.n_body)
        out = np.zeros((g.shape[0], self.n_dof))
        out[:, :self.n_body] = g
        if self.n_twist:
            x, y = np.atleast_1d(np.asarray(x_m, float)), np.atleast_1d(np.asarray(y_m, float))
            s = self.front_roll_share
            out[:, -1] = y * np.where(x > 0.0, 1.0 - s, -s)
        return out

    @property
    def corner_point_rows(self) -> NDArray[np.float64]:
        """(n_corners, n_dof): the body point above each tyre per coordinate of q."""
        return self.point_rows(self.corner_x_m, self.corner_y_m)

    @property
    def axle_rows(self) -> NDArray[np.float64]:
        """(n_axles, n_body): heave of the axle line on the centre line (ride heights, map forces)."""
        return body_rows(self.axle_x_m, np.zeros_like(self.axle_x_m), self.n_body)

    @property
    def paired_axles(self) -> tuple[str, ...]:
        """The axles with a left and a right corner (where a bar, an axle's packers or a lash can sit)."""
        return tuple(a for a, c in zip(self.axle_names, self.axle_corners) if len(c) == 2)

    @property
    def axle_road_matrix(self) -> NDArray[np.float64]:
        """(n_axles, n_corners): the road under each axle as the mean of its posts."""
        out = np.zeros((len(self.axle_corners), self.n_corners))
        for i, corners in enumerate(self.axle_corners):
            out[i, list(corners)] = 1.0 / len(corners)
        return out

    def with_(self, **changes: object) -> "VehicleConfig":
        """Copy with fields replaced (e.g. ``with_(strips=())`` for the car without wings)."""
        from dataclasses import replace
        return replace(self, **changes)

    def with_aero(self, model: str) -> "VehicleConfig":
        """The same car with as much of its aero as a rig test asks for (``AERO_MODELS``):

        * ``none``: no wings, no map, no downforce (the car on the rig with the loaders off);
        * ``steady``: the steady map only (platform-dependent downforce, ground-effect
          stiffness), no wing dynamics (no apparent mass, no circulatory lift on the motion);
        * ``quasi_steady``: the wings with C(k) = 1 (lift follows the downwash at once);
        * ``transient``: as configured (Theodorsen with the config's C(k)).
        """
        if model == "transient":
            return self
        if model == "quasi_steady":
            return self.with_(theodorsen_model="quasi_steady")
        if model == "steady":
            return self.with_(strips=())
        if model == "none":
            return self.with_(strips=(), aero_map=None, trim_downforce_N=np.zeros_like(self.trim_downforce_N))
        raise ParameterError(f"aero_model = {model!r}: must be one of {', '.join(AERO_MODELS)}")

    # ---- builders -----------------------------------------------------------------------------
    @classmethod
    def from_rig_params(cls, rig: RigParams, *, wing: bool = True) -> "VehicleConfig":
        """The paper's quarter car; ``wing=False``: no wing (no added mass, no steady downforce)."""
        return cls.quarter_car(rig.quarter_car, rig.wing if wing else None, gravity_mps2=rig.gravity_mps2)

    @classmethod
    def quarter_car(cls, qc: QuarterCarParams, wing: WingParams | None = None, *,
                    gravity_mps2: float = 9.80665) -> "VehicleConfig":
        """One corner and one loader at the CG, heave only; the paper's heave-only wing if given."""
        strips: tuple[WingStrip, ...] = ()
        trim, speed, density = 0.0, 1.0, 1.204
        if wing is not None:
            strips = (WingStrip("wing", 0.0, 0.0, wing.chord_m, wing.span_m, lift_coefficient=wing.lift_coefficient),)
            speed, density = wing.air_speed_mps, wing.air_density_kgpm3
            trim = strips[0].steady_downforce_N(density, speed)
        one = np.ones(1)
        return cls(
            name="quarter_car", body_mass_matrix=np.array([[qc.sprung_mass_kg]]), corner_names=("corner",),
            corner_x_m=np.zeros(1), corner_y_m=np.zeros(1), unsprung_mass_kg=qc.unsprung_mass_kg * one,
            wheel_rate_Npm=qc.suspension_stiffness_Npm * one,
            dampers=DamperCurves.linear(qc.suspension_damping_Nspm * one),
            tire_stiffness_Npm=qc.tire_stiffness_Npm * one, tire_damping_Nspm=np.zeros(1),
            bump_stop_gap_m=np.full(1, 1.0), bump_stop_rate_Npm=np.zeros(1), anti_roll_bars=(),
            axle_names=("axle",), axle_x_m=np.zeros(1), axle_corners=((0,),), strips=strips,
            air_speed_mps=speed, air_density_kgpm3=density, theodorsen_model="jones_low_k",
            trim_downforce_N=np.array([trim]), loader_names=("FL",), loader_x_m=np.zeros(1),
            loader_y_m=np.zeros(1), gravity_mps2=gravity_mps2)

    @classmethod
    def from_car_params(cls, car: CarParams, name: str = "car") -> "VehicleConfig":
        """The full car: 4 corners (FL, FR, RL, RR), 3 body DOF, front wing halves + rear wing, 3 loaders."""
        ch, fa, ra, aero, ld = car.chassis, car.front_axle, car.rear_axle, car.aero, car.loaders
        a, b = ch.cg_to_front_axle_m, ch.cg_to_rear_axle_m
        axles = (fa, fa, ra, ra)
        x = np.array([a, a, -b, -b])
        y = np.array([fa.track_m, -fa.track_m, ra.track_m, -ra.track_m]) / 2.0

        def per_corner(name: str) -> NDArray[np.float64]:
            return np.array([getattr(ax, name) for ax in axles], float)

        mr = per_corner("motion_ratio")
        amap = AeroMap(aero.map)
        trim_rh = np.array([aero.trim_front_ride_height_m, aero.trim_rear_ride_height_m])
        lin = amap.linearise(*trim_rh, aero.air_speed_mps, aero.air_density_kgpm3)
        bars = tuple((left, right, axle.anti_roll_bar_Nmprad / axle.track_m**2)
                     for left, right, axle in ((FL, FR, fa), (RL, RR, ra)) if axle.anti_roll_bar_Nmprad > 0)
        nl = car.nonlinear
        return cls(
            name=name, body_mass_matrix=np.diag([ch.sprung_mass_kg, ch.pitch_inertia_kgm2, ch.roll_inertia_kgm2]),
            corner_names=CORNER_NAMES, corner_x_m=x, corner_y_m=y, unsprung_mass_kg=per_corner("unsprung_mass_kg"),
            wheel_rate_Npm=per_corner("spring_rate_Npm") * mr**2,
            dampers=DamperCurves.at_wheel([ax.damper for ax in axles], mr),
            tire_stiffness_Npm=per_corner("tire_stiffness_Npm"), tire_damping_Nspm=per_corner("tire_damping_Nspm"),
            bump_stop_gap_m=per_corner("bump_stop_gap_m"), bump_stop_rate_Npm=per_corner("bump_stop_rate_Npm"),
            anti_roll_bars=bars, axle_names=AXLE_NAMES, axle_x_m=np.array([a, -b]),
            axle_corners=((FL, FR), (RL, RR)), strips=strips_from_params(aero.front_wing, aero.rear_wing),
            air_speed_mps=aero.air_speed_mps, air_density_kgpm3=aero.air_density_kgpm3,
            theodorsen_model=aero.theodorsen_model, trim_downforce_N=np.array([lin.front_N, lin.rear_N]),
            loader_names=LOADER_NAMES, loader_x_m=np.array([ld.front_x_m, ld.front_x_m, ld.rear_x_m]),
            loader_y_m=np.array([ld.front_y_m, -ld.front_y_m, 0.0]), loader_force_limit_N=ld.force_limit_N,
            loader_bandwidth_hz=ld.bandwidth_hz, aero_map=amap, trim_ride_height_m=trim_rh,
            cg_height_m=ch.cg_height_m, gravity_mps2=car.gravity_mps2,
            nonlinear=tuple(k for k in ("damper_curves", "bump_stops", "tire_lift_off") if getattr(nl, k)))
