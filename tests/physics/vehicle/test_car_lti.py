"""The car with its aero closed inside, as the whole-car loop's model of a record in moving air.

``car_lti`` with held-force inputs against the plant's own (``plant_lti``), its loaders'
force loop against the node loop's (``simulate_car_loop``: discrete filters and actuator
recursion, sample-held), and the inputs that hold it at trim against the rig's trim.
"""
from __future__ import annotations

import control
import numpy as np
import pytest

from aero_rig_nodes.physics.vehicle import VehicleConfig, loop_labels, simulate_car_loop
from aero_rig_nodes.physics.vehicle.loader import loader_trim_N
from aero_rig_nodes.physics.vehicle.statespace import car_lti, car_ss, plant_lti
from aero_rig_nodes.physics.vehicle.statics import aero_car_trim_input_N, trim_outputs


def test_the_held_force_inputs_are_the_plants_and_leave_the_rest_as_it_was(race: VehicleConfig) -> None:
    """Without aero the car with held-force inputs is the plant's (still air, no wings), column
    for column; with aero the added columns change nothing of ``car_ss``."""
    bare = race.with_aero("none")
    ours, plant = car_lti(race, "none", corner_forces=True), plant_lti(bare, corner_forces=True)
    cols = [list(ours.input_labels).index(name) for name in plant.input_labels]
    rows = [list(ours.output_labels).index(name) for name in plant.output_labels]
    assert np.allclose(ours.A, plant.A, rtol=1e-12, atol=1e-9)
    assert np.allclose(ours.B[:, cols], plant.B, rtol=1e-12, atol=1e-9)
    assert np.allclose(ours.C[rows], plant.C, rtol=1e-12, atol=1e-9)
    assert np.allclose(ours.D[np.ix_(rows, cols)], plant.D, rtol=1e-12, atol=1e-9)
    full, ss = car_lti(race, corner_forces=True), car_ss(race)
    n_in = len(ss.input_labels)
    assert list(full.input_labels)[:n_in] == list(ss.input_labels)
    for mine, theirs in ((full.A, ss.A), (full.B[:, :n_in], ss.B), (full.C, ss.C), (full.D[:, :n_in], ss.D)):
        assert np.array_equal(mine, np.asarray(theirs))


def _pitch_error(config: VehicleConfig, rate: int, loader_lag: bool) -> float:
    """Largest pitch difference over 0.6 s between the node loop and the continuous car on a
    5 mm step of the front posts (the continuous car sampled at t_k+1, as the loop's row k)."""
    dt, n = 1.0 / rate, int(0.6 * rate)
    road = np.zeros((n, 4))
    road[:, :2] = 0.005
    loop = simulate_car_loop(config, road, dt)[:, loop_labels(config).index("pitch_rad")]
    lti = car_lti(config, loader_lag=loader_lag)
    sysd = control.c2d(lti.to_control(), dt, "zoh")
    u = np.zeros((n + 1, len(lti.input_labels)))
    u[:, :4] = np.vstack([road, road[-1:]])
    y = control.forced_response(sysd, U=u.T).outputs[list(lti.output_labels).index("pitch_rad")]
    return float(np.max(np.abs(loop - y[1:])))


def test_the_loaders_force_loop_is_the_node_loops_in_the_limit(race: VehicleConfig) -> None:
    """The F4's loaders have a 40 Hz force loop: with it in the continuous car, the node loop
    converges to it as a first-order error in dt (halving dt halves it); without it, the
    difference stays (the actuator's lag is not a sampling error)."""
    assert race.loader_bandwidth_hz == 40.0
    lagged = [_pitch_error(race, rate, True) for rate in (1000, 2000, 4000)]
    assert lagged[0] > lagged[1] > lagged[2]
    assert lagged[0] / lagged[1] == pytest.approx(2.0, rel=0.2)
    ideal = [_pitch_error(race, rate, False) for rate in (1000, 4000)]
    assert ideal[1] > 0.8 * ideal[0] and ideal[1] > 10.0 * lagged[2], (ideal, lagged)


@pytest.mark.parametrize("name", ["race", "paper"])
def test_the_trim_inputs_hold_the_car_at_the_rigs_trim_under_its_downforce(name: str, request) -> None:
    """Under ``aero_car_trim_input_N`` the car with its aero closed inside sits where the plain
    car sits under the loaders' trim loads (the rig's trim, ``trim_outputs``), and the aero it
    then feels (the inputs plus the map's and the wings' forces at that state) is the trim
    downforce."""
    config = request.getfixturevalue(name)
    lti = car_lti(config, loader_lag=True)
    inputs, outputs = list(lti.input_labels), list(lti.output_labels)
    u = np.zeros(len(inputs))
    trim_in = aero_car_trim_input_N(config)
    for j, loader in enumerate(config.loader_names):
        u[inputs.index(f"loader_force_change_N[{loader}]")] = trim_in[j]
    x = lti.equilibrium(u)
    y = dict(zip(outputs, lti.C @ x + lti.D @ u))
    rig = trim_outputs(config, loader_trim_N(config, 1e-3))
    for label in ("heave_m", "pitch_rad", "roll_rad", *(f"tire_load_change_N[{c}]" for c in config.corner_names),
                  *(f"ride_height_change_m[{a}]" for a in config.axle_names)):
        if label in rig:
            assert y[label] == pytest.approx(rig[label], rel=1e-9, abs=1e-12), label
    aero = trim_in.sum() + sum(v for k, v in y.items() if k.startswith(("map_downforce_change_N", "circulatory")))
    assert aero == pytest.approx(config.trim_downforce_N.sum(), rel=1e-9)
