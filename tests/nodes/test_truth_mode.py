"""The plant as "a real car on the rig": effects from the core's library, off by default.

In process: the graph in truth mode equals the core's truth car in the same loop.
Across processes: a bag recorded with an undeclared bump stop goes through the
discrepancy loop, which must name the bump stop and recover its parameters.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aero_rig_nodes.physics import DiscreteAeroFilter, RigParams, run_node_loop
from aero_rig_nodes.physics.effects import EffectSet, TruthQuarterCar

from support.rig import IDEAL_POST, run_bringup

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]
BUMP = {"gap_m": 0.006, "stiffness_Npm": 20000.0}
DT = 1e-3


def test_truth_mode_graph_equals_the_cores_truth_car_in_the_same_loop(rig_graph):
    n = 800
    plant = {f"effects.bump_stop.{k}": v for k, v in BUMP.items()}
    graph = rig_graph(aero=True, plant=plant, post={**IDEAL_POST, "test.signal": "step", "test.amplitude_m": 0.02,
                                                    "test.duration_s": n * DT})
    assert graph.run_ticks(n + 1, 60) and graph.spin_until(lambda: len(graph.corners) >= n + 1, 10)
    y = np.array([c.sprung_disp_m for c in sorted(graph.corners, key=lambda c: c.seq)[1:n + 1]])
    rig = RigParams.paper()
    truth = TruthQuarterCar.from_params(rig, DT, EffectSet.from_dict({"bump_stop": BUMP}))
    ref = run_node_loop(truth, DiscreteAeroFilter.from_params(rig.wing, DT), np.full(n, 0.02))
    nominal = run_node_loop(*_nominal(rig), np.full(n, 0.02))
    assert np.max(np.abs(y - ref[:, 0])) < 1e-12
    assert np.max(np.abs(y - nominal[:, 0])) > 1e-4  # the bump stop does act (20 mm step, 6 mm gap)


def _nominal(rig):
    from aero_rig_nodes.physics import DiscreteQuarterCar

    return DiscreteQuarterCar.from_params(rig, DT), DiscreteAeroFilter.from_params(rig.wing, DT)


# The ISO 8608 class C road at 20 m/s over the standard band (0.011-2.83 cycle/m), 10 s: one
# effect shows in 10 s (the independent records' single-effect length; the refinement fits
# 8 s of a record at most, ``identify.refine``), so a longer record adds only run time.
ROAD_POST = ["test.signal:=random", "test.road_class:=C", "test.speed_mps:=20.0", "test.band_hz:=[0.22,56.6]",
             "test.duration_s:=10.0", "test.seed:=4", *(f"{k}:={v}" for k, v in IDEAL_POST.items())]


def _record_bag(bag, plant=()):
    """Bring the graph up on the road, record a bag, read it as the analysis does (``analysis.from_bag``)."""
    from aero_rig_nodes.records import load_input

    args = ["--bag", str(bag), "--timeout", "200", "--post", *ROAD_POST]
    if plant:
        args += ["--plant", *plant]
    run = run_bringup(*args)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    record = load_input(bag, RigParams.paper())
    assert record.meta["aero_loop"] == "sampled"  # the rig's loader: the model must close the loop the same way
    rng = np.random.default_rng(0)  # sensor noise, as on a real rig's DAQ
    noisy = {k: v + rng.normal(0, {"tire_force_N": 3.0, "aero_force_N": 0.5}.get(k, 5e-5), v.size)
             if k not in ("road_m", "speed_mps") else v for k, v in record.channels.items()}
    return dataclasses.replace(record, channels=noisy)


def test_bag_from_a_truth_mode_rig_is_traced_to_the_bump_stop(tmp_path):
    from aero_rig_nodes.analysis.discrepancy.identify import identify

    record = _record_bag(tmp_path / "truth", [f"effects.bump_stop.{k}:={v}" for k, v in BUMP.items()])
    result = identify(record, RigParams.paper())
    assert result.selected.names == ("bump_stop",), (result.status, result.decisions[-5:])
    found = result.selected.added.to_dict()["bump_stop"]
    assert found["gap_m"] == pytest.approx(BUMP["gap_m"], abs=3e-4)
    assert found["stiffness_Npm"] == pytest.approx(BUMP["stiffness_Npm"], rel=0.08)
    assert result.selected.j_hold < result.baseline.j_hold


def test_nominal_bag_from_the_rig_graph_is_no_significant_effect(tmp_path):
    """The nominal plant in the graph's sampled aero loop, with sensor noise: nothing to find."""
    from aero_rig_nodes.analysis.discrepancy.identify import identify
    from aero_rig_nodes.analysis.discrepancy.report import to_json_dict

    result = identify(_record_bag(tmp_path / "nominal"), RigParams.paper())
    data = to_json_dict(result)
    assert result.status == "no significant effect", result.decisions
    assert abs(data["baseline"]["holdout_excess_ratio"]) < 0.05 and data["effects"] == []
