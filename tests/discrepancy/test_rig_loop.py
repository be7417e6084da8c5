"""The discrepancy loop closed on the 7-post rig, across processes (``rig_loop``).

A car with a bump stop at its rear-left corner that the nominal model lacks runs the 7-post
test (every node its own process, the plant in truth mode); its bag, read through a DAQ's
noise, goes through the whole-car loop, which must name the bump stop at RL (nothing else)
with parameters near the truth; the rig re-run on the corrected model then leaves at most a
fiftieth of the nominal's difference from the record on every channel the stop moves, and the
record on file gives the same verdict through ``discrepancy --car``.
"""
from __future__ import annotations

import json
import subprocess

import pytest
import yaml

from support.rig import private_domain_env

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(900), pytest.mark.xdist_group("car_loop")]
# The F4's RL wheel travel at trim is 6.0 mm (its loaders' trim downforce): the stop engages
# 2 mm beyond it, on the road's bigger rear bumps.
TRUTH = {"name": "bump_stop", "at": "RL", "gap_m": 0.008, "stiffness_Npm": 60000.0}
TEST = "road random road_class=B speed_mps=50 duration_s=4 taper_s=0.5 seed=3"


def test_a_hidden_bump_stop_is_found_at_its_corner_and_the_rerun_on_the_fix_matches_the_rig(tmp_path):
    truth = tmp_path / "truth.yaml"
    truth.write_text(yaml.safe_dump({"car_effects": [TRUTH]}))
    out = tmp_path / "loop"
    done = subprocess.run(["ros2", "run", "aero_rig_nodes", "rig_loop", "--truth", str(truth), "--test", TEST,
                           "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=840,
                          env=private_domain_env())
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "the loop found the truth" in done.stdout
    found = yaml.safe_load((out / "corrected_effects.yaml").read_text())["car_effects"]
    assert [(e["name"], e["at"]) for e in found] == [("bump_stop", "RL")]
    assert found[0]["gap_m"] == pytest.approx(TRUTH["gap_m"], abs=1e-4)       # 8.01 mm here
    assert found[0]["stiffness_Npm"] == pytest.approx(TRUTH["stiffness_Npm"], rel=0.03)   # 60.3 kN/m
    report = json.loads((out / "loop.json").read_text())
    assert report["status"] == "effect found"
    table = (out / "before_after.md").read_text().splitlines()
    rows = {r.split("|")[1].strip(): [float(v) for v in r.split("|")[4:6]] for r in table if r.startswith("| ") and
            "_" in r.split("|")[1] and "channel" not in r}
    assert {"damper_rl_m", "tire_load_rl_N", "rear_ride_height_m"} <= set(rows), rows
    for ch in ("damper_rl_m", "tire_load_rl_N", "body_acc_rl_mps2"):
        before, after = rows[ch]
        assert after <= 0.02 * before, (ch, before, after)    # 0.2-0.3 % here
    from aero_rig_nodes.cli.discrepancy import main as discrepancy   # the command, in this process

    assert discrepancy([str(out / "record.csv"), "--car", str(_packaged_car()), "--outputs-at", "previous",
                        "--linear", "--json", str(tmp_path / "again.json"), "--quiet"]) == 0
    assert json.loads((tmp_path / "again.json").read_text())["effects"] == report["effects"]


def _packaged_car():
    from aero_rig_nodes.physics.vehicle.params import config_path

    return config_path("f4_single_seater.yaml")


def test_a_bad_truth_file_or_test_is_refused_before_anything_starts(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("car_effects:\n  - {name: bump_stop, at: RX, gap_m: 0.01}\n")
    for args, says in [(["--truth", str(bad)], "bump_stop[RX]"),
                       (["--truth", str(tmp_path / "none.yaml")], "none.yaml"),
                       (["--truth", str(bad), "--test", "road wobble"], "bump_stop[RX]")]:
        out = tmp_path / "out"
        done = subprocess.run(["ros2", "run", "aero_rig_nodes", "rig_loop", *args, "--out", str(out)],
                              capture_output=True, text=True, timeout=120, env=private_domain_env())
        assert done.returncode == 2 and says in done.stderr, (args, done.stderr)
        assert len(done.stderr.strip().splitlines()) == 1 and not out.exists()
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump({"car_effects": [TRUTH]}))
    done = subprocess.run(["ros2", "run", "aero_rig_nodes", "rig_loop", "--truth", str(good), "--test", "road wobble",
                           "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=120,
                          env=private_domain_env())
    assert done.returncode == 2 and "wobble" in done.stderr and not (tmp_path / "out").exists(), done.stderr
