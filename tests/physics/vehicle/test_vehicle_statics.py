"""Static equilibrium under gravity + trim downforce against a hand calculation."""

from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig
from aero_rig_nodes.physics.vehicle.statics import platform_at_speed, static_state, static_tire_load_N

G = 9.80665


def hand_corner_loads(p: CarParams, front_down_N: float, rear_down_N: float) -> np.ndarray:
    """Lever rule about the axles (downforce at the axle lines), symmetric car: half per side."""
    ch = p.chassis
    wheelbase = ch.cg_to_front_axle_m + ch.cg_to_rear_axle_m
    front = G * ch.sprung_mass_kg * ch.cg_to_rear_axle_m / wheelbase + front_down_N
    rear = G * ch.sprung_mass_kg * ch.cg_to_front_axle_m / wheelbase + rear_down_N
    front += 2 * G * p.front_axle.unsprung_mass_kg
    rear += 2 * G * p.rear_axle.unsprung_mass_kg
    return np.array([front, front, rear, rear]) / 2


def test_race_car_corner_loads_and_balance(race_params: CarParams, race: VehicleConfig) -> None:
    # Trim downforce from the map's stated form at the trim ride heights (yaml comment): 980 N / 1470 N.
    st = static_state(race)
    assert st.axle_downforce_N == pytest.approx([980.0, 1470.0], rel=1e-12)
    assert st.aero_balance_front == pytest.approx(0.40, rel=1e-12)        # the T-421 datum balance
    assert st.tire_load_N == pytest.approx(hand_corner_loads(race_params, 980.0, 1470.0), rel=1e-10)
    assert st.tire_load_N.sum() == pytest.approx(570.0 * G + 2450.0, rel=1e-12)   # 570 kg incl. driver


def test_paper_corners_each_corner_carries_a_quarter_car(paper_params: CarParams, paper: VehicleConfig) -> None:
    d0 = 0.5 * 1.204 * 50.0**2 * 0.241 * 1.0 * 0.6762        # the paper wing's steady load (Eq. 14)
    quarter = G * (40.0 + 8.0) + d0
    assert static_state(paper).tire_load_N == pytest.approx(np.full(4, quarter), rel=1e-12)
    assert static_state(paper).tire_load_N == pytest.approx(hand_corner_loads(paper_params, 2 * d0, 2 * d0))


def test_asymmetric_cg_is_statically_determinate_per_axle(race_params: CarParams) -> None:
    """Moving the CG rearwards moves load rearwards by the lever rule, whatever the springs."""
    ch = race_params.chassis.replace(cg_to_front_axle_m=1.9, cg_to_rear_axle_m=0.85)
    p = race_params.replace(chassis=ch)
    cfg = VehicleConfig.from_car_params(p)
    assert static_tire_load_N(cfg) == pytest.approx(hand_corner_loads(p, 980.0, 1470.0), rel=1e-10)


def test_platform_at_speed_is_an_equilibrium(race_params: CarParams, race: VehicleConfig) -> None:
    """At 70 m/s the car sits lower; the solution balances weight + downforce and the pitch moment."""
    st = platform_at_speed(race, 70.0)
    assert st.ride_height_m[0] < race.trim_ride_height_m[0] and st.ride_height_m[1] < race.trim_ride_height_m[1]
    weight = G * 570.0
    assert st.tire_load_N.sum() == pytest.approx(weight + st.axle_downforce_N.sum(), rel=1e-9)
    ch = race_params.chassis
    # Moments about the CG: tyre loads and axle downforces at the axle lines, weights at their points.
    a, b = ch.cg_to_front_axle_m, ch.cg_to_rear_axle_m
    tyres = a * st.tire_load_N[:2].sum() - b * st.tire_load_N[2:].sum()
    loads = (a * (st.axle_downforce_N[0] + 2 * G * race_params.front_axle.unsprung_mass_kg)
             - b * (st.axle_downforce_N[1] + 2 * G * race_params.rear_axle.unsprung_mass_kg))
    assert tyres == pytest.approx(loads, rel=1e-9)
    # and the map at the new ride heights gives those downforces (stated form, scaled by (70/50)^2)
    df, dr = st.ride_height_m - [0.020, 0.040]
    front = (980 - 8000 * df + 3000 * dr - 0.5 * 1.5e5 * df**2) * (70 / 50) ** 2
    assert st.axle_downforce_N[0] == pytest.approx(front, rel=1e-9)


def test_at_rest_the_car_carries_its_weight_alone_and_has_no_balance(race_params: CarParams,
                                                                     race: VehicleConfig) -> None:
    """0 m/s: no downforce, so no aero balance (NaN, without a RuntimeWarning); the corner loads
    are the lever rule's without downforce and the tyre loads carry the weight alone."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        st = platform_at_speed(race, 0.0)
    assert np.isnan(st.aero_balance_front) and np.all(st.axle_downforce_N == 0.0)
    assert st.tire_load_N == pytest.approx(hand_corner_loads(race_params, 0.0, 0.0), rel=1e-9)
    # unloaded from trim, the car rises: every ride height above its trim value
    assert np.all(st.ride_height_m > race.trim_ride_height_m)
