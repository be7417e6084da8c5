"""A study case re-run on the node graph (posts, plant, loaders on real DDS, lockstep) measures
what the study's offline car computed, for the quarter car and the full car, both aero models.
The difference allowed is the graph's one-sample aero loop delay (measured 0.03 % here)."""
from __future__ import annotations

import json
import subprocess

import pytest

from aero_rig_nodes.analysis.study import evaluate_case, run_study, study_from_dict
from aero_rig_nodes.apps.study_graph import compare, graph_case

from .common import small_grid

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]


@pytest.mark.parametrize("aero", ["transient", "quasi_steady"])
def test_a_quarter_car_case_on_the_graph_is_the_study_case(aero):
    spec = study_from_dict(small_grid())
    values = {"damping_Nspm": 700.0, "air_speed_mps": 60.0}
    diff = compare(evaluate_case(spec, values, aero), graph_case(spec, values, aero))
    assert set(diff) == {"cpl_variation_N", "ride_height_variation_m"}
    for name, d in diff.items():
        assert d["relative_difference"] < 2e-3, (name, d)


def test_a_full_car_case_on_the_graph_is_the_study_case():
    spec = study_from_dict({
        "name": "f4_graph", "rig": "seven_post", "car": "f4_single_seater", "rate_hz": 500.0,
        "test": {"mode": "road", "signal": "random", "road_class": "A", "speed_mps": 50.0, "duration_s": 8.0,
                 "band_hz": [0.5, 25.0], "taper_s": 1.0, "seed": 2},
        "aero": ["transient"],
        "parameters": {"front_damping": {"keys": ["car.front_axle.damper.bump_low_speed_Nspm",
                                                  "car.front_axle.damper.rebound_low_speed_Nspm"],
                                         "range": [0.5, 2.0], "multiply": True}},
        "objectives": ["cpl_variation_front_N", "cpl_variation_rear_N", "ride_height_variation_front_m",
                       "body_acc_rms_mps2"],
        "method": {"kind": "grid", "points": 2}})
    values = {"front_damping": 1.5}
    diff = compare(evaluate_case(spec, values, "transient"), graph_case(spec, values, "transient"))
    assert set(diff) == set(spec.objectives)
    for name, d in diff.items():
        assert d["relative_difference"] < 5e-3, (name, d)


def test_study_verify_reruns_the_best_cases_on_the_graph(tmp_path):
    spec = study_from_dict(small_grid(points=3))
    out = tmp_path / "study"
    run_study(spec, out, client=None)
    done = subprocess.run(["ros2", "run", "aero_rig_nodes", "study", "verify", str(out), "--cases", "1"],
                          capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr
    verdict = json.loads((out / "verify.json").read_text())
    assert len(verdict["cases"]) == 2                       # the best case of each aero model
    for case in verdict["cases"]:
        assert case["worst_relative_difference"] < 2e-3
    assert "agree" in done.stdout
