"""`ros2 param set` on the plant and the loader of a real-time rig run (bringup's processes):
taken while the rig runs, refused with the node's reason when invalid or start-up only, and
in the run's record: the bag's events and its stored verdict."""
from __future__ import annotations

import subprocess

import pytest

from aero_rig_nodes.bagio import read_run_summary
from aero_rig_nodes.bagio.reader import read_arrays

from support.procs import ProcessGroup, wait_for
from support.rig import private_domain_env

pytestmark = [pytest.mark.ros, pytest.mark.realtime, pytest.mark.timeout(240)]


def test_param_set_during_a_realtime_run_is_taken_and_recorded(tmp_path):
    env = private_domain_env()
    bag = tmp_path / "run"

    def ros2(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=60, env=env)

    group = ProcessGroup()
    try:
        # The timing limits are lifted: this run is about parameters, and this shared machine's
        # deadline misses are the rig's real-time benchmark's to measure, not a test's to hold.
        rig = group.start(["ros2", "run", "aero_rig_nodes", "bringup", "--timing", "realtime", "--bag", str(bag),
                           "--max-deadline-misses", "1", "--max-stale-inputs", "1",
                           "--test", "heave sine amplitude_m=0.002 frequency_hz=2 duration_s=14"], env=env)
        assert wait_for(lambda: {"/quarter_car_plant", "/aero_load"} <= set(ros2("node", "list").stdout.split()),
                        90)
        damper = ros2("param", "set", "/quarter_car_plant", "quarter_car.suspension_damping_Nspm", "2400")
        assert damper.stdout.strip() == "Set parameter successful", damper.stdout + damper.stderr
        gain = ros2("param", "set", "/aero_load", "load_gain", "0.5")
        assert gain.stdout.strip() == "Set parameter successful", gain.stdout + gain.stderr
        bad = ros2("param", "set", "/quarter_car_plant", "quarter_car.suspension_damping_Nspm", "-4")
        assert bad.returncode == 1 and "out of range" in bad.stdout
        start_up = ros2("param", "set", "/quarter_car_plant", "quarter_car.sprung_mass_kg", "45")
        assert start_up.returncode == 1 and "is read when the node starts" in start_up.stdout
        out, err = rig.communicate(timeout=150)
    finally:
        group.close()
    assert rig.returncode == 0, out + err
    assert "2 parameter change(s) while running" in err + out
    events = read_arrays(bag, ["/rig_events"])["/rig_events"]
    changed = {s: (v, t) for c, s, v, t in zip(events["code"].tolist(), events["source"].tolist(),
                                               events["value"].tolist(), events["text"].tolist())
               if c == "parameter_changed"}
    assert changed["/quarter_car_plant"][0] == 2400.0 and "was 1200" in changed["/quarter_car_plant"][1]
    assert changed["/aero_load"][0] == 0.5
    summary = read_run_summary(bag)
    assert summary.passed and len(summary.parameter_changes) == 2
    # Every real-time tick node's loop is in the record, with the limits the run was judged by.
    assert summary.realtime_limits == {"deadline_miss_fraction": 1.0, "stale_input_fraction": 1.0}
    assert set(summary.realtime) == {"/quarter_car_plant", "/road_post"}, summary.realtime
    for node, stats in summary.realtime.items():
        assert stats["ticks"] > 0 and 0.0 <= stats["deadline_miss_fraction"] <= 1.0, (node, stats)
        assert 0 <= stats["stale_inputs"] <= stats["ticks"], (node, stats)
