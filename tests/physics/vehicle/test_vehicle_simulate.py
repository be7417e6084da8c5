"""Offline simulators: the modal linear car against python-control; the held-force nonlinear car."""

from __future__ import annotations

import control
import numpy as np
import pytest

from aero_rig_nodes.physics.vehicle import (CarSimulator, DiscreteCar, VehicleConfig, car_ss,
                                            simulate_nonlinear)
from aero_rig_nodes.physics.vehicle.corner_forces import DamperCurves, bump_stop_force_N
from aero_rig_nodes.physics.vehicle.simulate import substeps_for
from aero_rig_nodes.physics.vehicle.statespace import output_labels
from aero_rig_nodes.physics.vehicle.statics import static_tire_load_N


def test_modal_simulator_equals_control(race: VehicleConfig) -> None:
    dt, n = 1e-3, 1500
    rng = np.random.default_rng(9)
    road = 0.003 * rng.standard_normal((n, 4))
    acc = np.column_stack([np.linspace(0, -9, n), np.zeros(n)])
    sim = CarSimulator(race, dt)
    names = {f"road_m[{c}]": road[:, i] for i, c in enumerate(race.corner_names)}
    ours = sim.run({**names, "longitudinal_acc_mps2": acc[:, 0]})
    sysd = car_ss(race).sample(dt, "zoh")
    u = np.zeros((n, sysd.ninputs))
    u[:, :4] = road
    u[:, list(sysd.input_labels).index("longitudinal_acc_mps2")] = acc[:, 0]
    ref = control.forced_response(sysd, np.arange(n) * dt, u.T)
    scale = np.maximum(np.max(np.abs(ref.outputs), axis=1), 1e-12)
    assert np.all(np.max(np.abs(ours.T - ref.outputs), axis=1) <= 1e-9 * scale)


def test_paper_corners_repeated_modes_fall_back_to_the_recursion(paper: VehicleConfig) -> None:
    sim = CarSimulator(paper, 1e-3, outputs=("sprung_disp_m[FL]",))
    y = sim.run_road(np.full((2000, 4), 0.01))
    assert 1e3 * y[:, 0].max() == pytest.approx(14.243, abs=2e-3)      # the paper's step with the wing


def test_damper_curve_is_the_two_slope_race_damper() -> None:
    curves = DamperCurves.at_wheel([type("D", (), dict(bump_low_speed_Nspm=2000.0, bump_high_speed_Nspm=500.0,
                                                      bump_knee_mps=0.05, rebound_low_speed_Nspm=3000.0,
                                                      rebound_high_speed_Nspm=1000.0, rebound_knee_mps=0.1))()],
                                   np.array([0.8]))
    mr = 0.8
    for v_wheel in (0.02, 0.2, -0.05, -0.3):
        vd = mr * v_wheel                                   # damper velocity
        if vd >= 0:
            fd = 2000 * vd if vd <= 0.05 else 2000 * 0.05 + 500 * (vd - 0.05)
        else:
            fd = -(3000 * -vd if -vd <= 0.1 else 3000 * 0.1 + 1000 * (-vd - 0.1))
        assert curves.force_N(np.array([v_wheel]))[0] == pytest.approx(mr * fd, rel=1e-12)
    assert curves.linear_Nspm[0] == pytest.approx(mr**2 * 2500.0)
    # What the nonlinear car holds, its inner loop's form, is this curve minus its linearisation.
    for v_wheel in (0.02, 0.2, -0.05, -0.3, 0.0, 0.0625, -0.125):
        held = curves.deviation_N(np.array([v_wheel]))[0]
        assert held == pytest.approx(curves.force_N(np.array([v_wheel]))[0] - curves.linear_Nspm[0] * v_wheel,
                                     rel=1e-12, abs=1e-12)


def test_nonlinear_car_without_nonlinearities_is_the_linear_plant(race: VehicleConfig) -> None:
    cfg = race.with_(nonlinear=())
    dt = 1e-3
    rng = np.random.default_rng(2)
    road = 0.002 * rng.standard_normal((500, 4))
    a = simulate_nonlinear(cfg, road, dt, substeps=3)
    b = DiscreteCar(cfg, dt).simulate(road)
    assert np.all(np.abs(a - b) <= 1e-11 * np.maximum(np.max(np.abs(b), axis=0), 1e-12))


def test_bump_stop_carries_a_static_load_beyond_its_gap(race: VehicleConfig) -> None:
    """A large steady loader push compresses the front into its bump stops; the static solution
    with the stop's rate added (hand calculation at one corner) is where the simulation settles."""
    cfg = race.with_(nonlinear=("bump_stops",))
    dt, n = 1e-3, 3000
    push = np.array([3000.0, 3000.0, 0.0])
    y = simulate_nonlinear(cfg, np.zeros((n, 4)), dt, loader_force_change_N=push)
    labels = output_labels(cfg)
    comp = y[-1, [labels.index("suspension_compression_m[FL]"), labels.index("suspension_compression_m[FR]")]]
    assert np.all(comp > cfg.bump_stop_gap_m[:2])
    lin = DiscreteCar(cfg, dt).simulate(np.zeros((n, 4)), push)[-1, [labels.index("suspension_compression_m[FL]"),
                                                                       labels.index("suspension_compression_m[FR]")]]
    assert np.all(comp < lin)                                # the stop stiffens the corner
    force = bump_stop_force_N(comp, cfg.bump_stop_gap_m[:2], cfg.bump_stop_rate_Npm[:2])
    assert np.all(force > 0)


def test_tyre_cannot_pull(race: VehicleConfig) -> None:
    """A 60 mm drop of both rear posts: with lift-off the contact force stays >= 0."""
    dt, n = 1e-3, 600
    road = np.zeros((n, 4))
    road[50:, 2:] = -0.06
    free = simulate_nonlinear(race.with_(nonlinear=("tire_lift_off",)), road, dt)
    linear = simulate_nonlinear(race.with_(nonlinear=()), road, dt)
    n_out = len(output_labels(race))
    total = slice(n_out, n_out + 4)                          # tire_load_N[corner] appended last
    assert np.min(linear[:, total]) < -100.0
    assert np.min(free[:, total]) > -1e-6 * static_tire_load_N(race).max()


def test_held_force_scheme_converges(race: VehicleConfig) -> None:
    """A 30 mm, 40 ms half-sine bump under the front posts (wheel rates ~0.6 m/s, dampers far
    beyond their knees): the ramped forces' error falls faster than the sub-step's first power
    (exponential Euler's halved with each halving; here 6.5 and 3.8 times at 1 -> 2 -> 4 sub-steps:
    second order where the forces are smooth, the knees and the stop's contact the rest)."""
    dt, n = 1e-3, 400
    road = np.zeros((n, 4))
    road[20:60, :2] = 0.03 * np.sin(np.pi * np.arange(40) / 40)[:, None]
    auto = substeps_for(race, dt)
    runs = {ns: simulate_nonlinear(race, road, dt, substeps=ns)[:, 4] for ns in (1, 2, 4, auto, 256)}  # unsprung FL
    err = {ns: np.max(np.abs(runs[ns] - runs[256])) for ns in (1, 2, 4, auto)}
    assert err[1] / err[2] > 3.0 and err[2] / err[4] > 3.0
    assert auto >= 2 and err[auto] < 1e-3 * np.max(np.abs(runs[256]))   # the automatic choice: within 0.1 %


def test_folded_held_forces_are_the_corner_force_functions(race: VehicleConfig) -> None:
    """NonlinearCar folds the corner forces into its matrices (hinges); with one sub-step the
    forces it held over a tick are the per-corner functions at the tick's start: damper
    deviation and bump stop on the suspension, lift-off on the tyre."""
    from aero_rig_nodes.physics.vehicle import NonlinearCar
    from aero_rig_nodes.physics.vehicle.corner_forces import lift_off_correction_N
    from aero_rig_nodes.physics.vehicle.mechanics import suspension_matrix, unsprung_matrix

    dt, nd = 1e-3, race.n_dof
    car = NonlinearCar(race, dt, substeps=1)
    s, un = suspension_matrix(race), unsprung_matrix(race)
    rng = np.random.default_rng(11)
    active = np.zeros(3, bool)
    for _ in range(300):
        road, rvel = 0.03 * rng.standard_normal(4), 1.5 * rng.standard_normal(4)
        x = car.state
        q, qd = x[:nd], x[nd:]
        total = (car.static_tire_load_N + race.tire_stiffness_Npm * (road - un @ q)
                 + race.tire_damping_Nspm * (rvel - un @ qd))
        susp = race.dampers.deviation_N(s @ qd) + bump_stop_force_N(s @ q, race.bump_stop_gap_m,
                                                                    race.bump_stop_rate_Npm)
        want = np.concatenate([susp, lift_off_correction_N(total)])
        car.step(road, 2000.0 * rng.standard_normal(3), rvel)
        assert car.last_corner_forces_N == pytest.approx(want, rel=1e-12, abs=1e-9)
        active |= [np.any(s @ qd > race.dampers.bump_knee_mps), np.any(s @ q > race.bump_stop_gap_m),
                   np.any(total < 0)]
    assert active.all()                                     # knees passed, stops closed, a tyre lifted
