"""The rig graph in one process (lockstep) against the physics core's references.

References are computed independently of the nodes: the core's streaming loop and
its closed-form discrete state space (same scheme, so ~1e-12 m), python-control's
continuous step response of F1 (ZOH is exact for a step input), and the continuous
quarter car with aero (within the documented loop-delay error).
"""
from __future__ import annotations

import control
import numpy as np
import pytest

from aero_rig_nodes.physics import (DiscreteAeroFilter, DiscreteQuarterCar, RigParams, quarter_car_ss,
                                    road_transfer_functions, run_node_loop, simulate_node_loop)

from support.rig import IDEAL_POST

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]
DT = 1e-3
N = 1500  # 1.5 s of the 10 mm step: covers the peak and the settling


def _sprung(graph, n=N) -> np.ndarray:
    assert graph.run_ticks(n + 1, timeout_s=90), f"plant reached tick {graph.plant.k} of {n + 1}"
    assert graph.spin_until(lambda: len(graph.corners) >= n + 1, 10), len(graph.corners)
    corners = sorted(graph.corners, key=lambda c: c.seq)
    assert [c.seq for c in corners[:n + 1]] == list(range(n + 1)), "gap or duplicate in corner_state"
    return np.array([c.sprung_disp_m for c in corners[:n + 1]])


def _step_graph(rig_graph, aero: bool, **kw):
    return rig_graph(aero=aero, post={"test.signal": "step", "test.amplitude_m": 0.01, "test.duration_s": N * DT, **IDEAL_POST},
                     **kw)


def test_step_with_aero_equals_the_cores_discrete_loop(rig_graph):
    rig = RigParams.paper()
    y = _sprung(_step_graph(rig_graph, aero=True))
    road = np.full(N, 0.01)
    streaming = run_node_loop(DiscreteQuarterCar.from_params(rig, DT), DiscreteAeroFilter.from_params(rig.wing, DT), road)
    closed_form = simulate_node_loop(rig, road, DT)
    assert y[0] == 0.0
    assert np.max(np.abs(y[1:] - streaming[:, 0])) < 1e-12
    assert np.max(np.abs(y[1:] - closed_form[:, 0])) < 1e-9
    assert y.max() > 0.01  # it does overshoot: the reference is not trivially zero


def test_step_without_aero_equals_the_continuous_F1_step_response(rig_graph):
    rig = RigParams.paper()
    y = _sprung(_step_graph(rig_graph, aero=False))
    f1, _f2 = road_transfer_functions(rig.quarter_car, None)
    t = np.arange(N + 1) * DT
    _, y_cont = control.step_response(0.01 * f1, T=t)
    assert np.max(np.abs(y - y_cont)) < 1e-9


def test_step_with_aero_is_within_the_loop_delay_error_of_the_continuous_model(rig_graph):
    """Continuous quarter car + Theodorsen (no sample-and-hold in the loop) vs the graph.

    The aero force over a tick comes from the heave velocity at its start: at 1 kHz
    that changes the sprung trajectory by a few micrometres (physics report: loop
    delay table). We bound it at 2e-5 m (0.2 % of the step) and check it is not zero.
    """
    rig = RigParams.paper()
    y = _sprung(_step_graph(rig_graph, aero=True))
    sysc = quarter_car_ss(rig.quarter_car, rig.wing, "jones_low_k")
    t = np.arange(N + 1) * DT
    resp = control.forced_response(sysc[0, 0], T=t, U=np.full(t.size, 0.01))
    err = np.max(np.abs(y - resp.outputs))
    assert 1e-9 < err < 2e-5, err


def test_lockstep_runs_are_bit_identical_across_executors(rig_graph):
    a = _sprung(_step_graph(rig_graph, aero=True, executor="events"), n=300)
    b = _sprung(_step_graph(rig_graph, aero=True, executor="single"), n=300)
    assert np.array_equal(a, b)



def test_test_sequence_segments_drive_the_post_continuously(rig_graph):
    from aero_rig_nodes.physics.road import sequence_profile, sine_profile, step_profile

    segs = ["step amplitude_m=0.01 duration_s=0.3", "sine amplitude_m=0.002 frequency_hz=4 taper_s=0 duration_s=0.2"]
    graph = rig_graph(aero=True, post={**IDEAL_POST, "test.segments": segs})
    assert graph.post.n_ticks == 500
    _sprung(graph, n=500)
    road = np.array([c.road_disp_m for c in sorted(graph.corners, key=lambda c: c.seq)[1:501]])
    # Written out with the old profile functions (road.py): each segment continues from the last one's end.
    expected = sequence_profile([(0.3, lambda t: step_profile(t, 0.01)),
                                 (0.2, lambda t: sine_profile(t, 0.002, 4.0))])(np.arange(500) * DT)
    assert np.allclose(road, expected, atol=1e-15)


def test_bad_segment_is_refused_naming_it(ros_context):
    from aero_rig_nodes.apps.graph import overrides
    from aero_rig_nodes.nodes.road_post import RoadPost

    with pytest.raises(ValueError, match=r"test 'step heigth=3': test.heigth = '3': unknown key"):
        RoadPost(context=ros_context, parameter_overrides=overrides({"test.segments": ["step heigth=3"]}))
