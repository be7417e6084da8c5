"""The 7-post plant as "a real car on the rig": effects at named corners from a car_effects file.

In process, on real DDS: the graph's plant in truth mode (``car_effects_file``) equals the
core's truth car (``TruthFullCar``) stepped in the tick loop the graph runs
(``vehicle.run_car_loop``, with the nominal loaders), and differs from the nominal car
where the effects sit. A bad effects file is refused before the first tick, by name.
"""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.physics.effects import PlacedEffects, TruthFullCar
from aero_rig_nodes.physics.vehicle import DiscreteCar, LoaderModel, loop_labels, run_car_loop
from aero_rig_nodes.physics.vehicle.loader import CarAeroLoads

from aero_rig_nodes.apps.graph import overrides

from nodes.test_seven_post_graph import DT, N, drive, graph_columns

pytestmark = [pytest.mark.ros, pytest.mark.timeout(180)]
TRUTH = [{"name": "bump_stop", "at": "FR", "gap_m": 0.002, "stiffness_Npm": 60000.0},
         {"name": "spring_error", "at": "RL", "delta_Npm": 8000.0}]


def test_truth_mode_graph_equals_the_cores_truth_car_in_the_same_loop(rig_graph, tmp_path):
    placed = PlacedEffects.from_list(TRUTH)
    path = tmp_path / "truth.yaml"
    placed.to_yaml(path)
    post, road = drive("warp")
    graph = rig_graph(rig="seven_post", post=post, plant={"car_effects_file": str(path)})
    assert graph.run_ticks(N + 1, 120), graph.plant.k
    assert graph.spin_until(lambda: len(graph.corners) >= 4 * (N + 1) and len(graph.chassis) >= N + 1, 20)
    config = graph.plant.vehicle.config
    vel = np.diff(road, axis=0, prepend=np.zeros((1, 4))) / DT
    loaders = lambda: [LoaderModel(j, config, DT) for j in range(3)]  # noqa: E731
    truth = TruthFullCar(config, placed, DT, CarAeroLoads(config, DT).trim_N)
    ref = run_car_loop(truth, loaders(), road, road_vel_mps=vel)
    nominal = run_car_loop(DiscreteCar(config, DT), loaders(), road, road_vel_mps=vel)
    labels = loop_labels(config)
    got = graph_columns(graph, config)
    moved = {}
    for i, name in enumerate(config.corner_names):
        col = labels.index(f"sprung_disp_m[{name}]")
        assert np.max(np.abs(got["sprung_disp_m"][1:, i] - ref[:, col])) < 1e-12, name
        col = labels.index(f"unsprung_disp_m[{name}]")
        assert np.max(np.abs(got["unsprung_disp_m"][1:, i] - ref[:, col])) < 1e-12, name
        col = labels.index(f"suspension_compression_m[{name}]")
        moved[name] = np.max(np.abs(ref[:, col] - nominal[:, col]))
    assert moved["FR"] > 1e-4 and moved["RL"] > 1e-5, moved      # the stop engages, the spring acts


def test_a_bad_effects_file_is_refused_by_the_plant_naming_the_entry(ros_context, tmp_path):
    from aero_rig_nodes.nodes.car_plant import CarPlant
    from aero_rig_nodes.nodes.common import NodeConfigError

    bad = tmp_path / "bad.yaml"
    for text, says in [("car_effects:\n  - {name: bump_stop, at: FX, gap_m: 0.01}\n", r"bump_stop\[FX\].*corners"),
                       ("car_effects:\n  - {name: bump_stop, at: FL, gap_m: -0.01}\n", r"bump_stop\.gap_m = -0\.01"),
                       ("car_effects: 3\n", "must be a list")]:
        bad.write_text(text)
        with pytest.raises(NodeConfigError, match=rf"car_effects_file.*{says}"):
            CarPlant(context=ros_context, parameter_overrides=overrides({"rig": "seven_post",
                                                                         "car_effects_file": str(bad)}))
