"""The 7-post analysis on a bag the node graph recorded (bring-up: nine processes, lockstep).

A pitch log sweep 1-20 Hz of 2 mm on the packaged F4 car with transient aero, recorded by
the bag logger with its run summary and params file. Checked:

* the lockstep "bags" the other car tests analyse are what the nodes record: the same
  posts through ``car_lockstep`` give the recorded chassis, corners and loaders;
* rig_report gives the car report, the aero model read from the run summary; the measured
  FRFs match the rig loop model within 0.15 dB / 1 deg where the coherence is at least
  0.99, and the identified heave and pitch modes are within 2 % of ``physics.vehicle.modes``.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from aero_rig_nodes.bagio import read_arrays
from aero_rig_nodes.cli.rig_report import main
from aero_rig_nodes.physics.vehicle import car_ss, modes

from analysis.car.car_lockstep import config_of, lockstep_run
from support.rig import run_bringup

pytestmark = [pytest.mark.ros, pytest.mark.timeout(400)]
TEST = "pitch sweep_log amplitude_m=0.002 f0_hz=1 f1_hz=20 duration_s=16 start_s=1 taper_s=1"
# 500 Hz, not the rig's default 1 kHz: the sweep's 1-20 Hz lie far below either Nyquist and
# the FRF's resolution is the sweep's length (16 s), not its rate; the graph-vs-core
# equality holds tick for tick at any rate. Half the ticks of nine processes.
RATE_HZ = 500.0
TICKS = 8000


@pytest.fixture(scope="module")
def pitch_bag(tmp_path_factory):
    bag = tmp_path_factory.mktemp("seven_post") / "pitch"
    done = run_bringup("--rig", "seven_post", "--bag", str(bag), "--test", TEST, "--rate-hz", f"{RATE_HZ:g}", "--timeout", "300", timeout_s=380)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return bag


def test_the_lockstep_bags_are_what_the_nodes_record(pitch_bag):
    a = read_arrays(pitch_bag, ["/post_state", "/chassis_state", "/corner_state", "/aero_load"])
    post = a["/post_state"][np.lexsort((a["/post_state"]["corner"], a["/post_state"]["seq"]))]
    road = post["displacement_m"].reshape(TICKS, 4)
    _, config = config_of("f4_single_seater")
    mine = lockstep_run(config, road, 1.0 / RATE_HZ, road_vel_mps=post["velocity_mps"].reshape(TICKS, 4)).arrays
    for topic, key, fields in (("/chassis_state", None, ("pitch_rad", "heave_vel_mps", "front_ride_height_m")),
                               ("/corner_state", "corner", ("road_disp_m", "tire_load_n", "sprung_vel_mps")),
                               ("/aero_load", "loader", ("delivered_force_n", "circulatory_force_n", "total_force_n"))):
        rec = a[topic] if key is None else a[topic][np.lexsort((a[topic][key], a[topic]["seq"]))]
        assert rec.size == mine[topic].size, topic
        for field in fields:
            scale = float(np.max(np.abs(rec[field])))
            np.testing.assert_allclose(mine[topic][field], rec[field], rtol=0, atol=1e-9 * scale, err_msg=field)


def test_rig_report_of_the_recorded_sweep(pitch_bag, tmp_path, capsys):
    code = main([str(pitch_bag), "--out", str(tmp_path / "r"), "--quiet"])
    out = capsys.readouterr()
    assert code == 0, out.err
    run = json.loads((tmp_path / "r" / "summary.json").read_text())["runs"][0]
    assert run["aero_model"] == "transient" and run["samples"] == TICKS
    frf = run["frf"]["pitch"]
    assert set(frf["compare_rig"]) == {"heave_m", "pitch_rad", "front_ride_height_m", "rear_ride_height_m",
                                       "tire_load_N[FL]", "tire_load_N[FR]", "tire_load_N[RL]", "tire_load_N[RR]"}
    for output, cmp in frf["compare_rig"].items():
        assert cmp["n"] >= 40 and cmp["max_abs_db"] <= 0.15 and cmp["max_abs_deg"] <= 1.0, (output, cmp["text"])
    _, config = config_of("f4_single_seater")
    car = {m.label: m.freq_hz for m in modes(car_ss(config, "transient"), config) if m.oscillatory}
    found = {m["label"]: m for m in frf["matches"]}
    for label in ("heave", "pitch"):
        assert abs(found[label]["identified_freq_hz"] / car[label] - 1.0) < 0.02, found[label]
