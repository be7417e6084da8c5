"""The command as an operator uses it: progress per run, Ctrl-C, and a resume where it stopped.

A short generated record on the core's loop (``--offline``; the node graph's runs are the
same maths, ``test_replay_graph.py``): SIGINT during a run exits 130 with one line saying how
to resume; the same command again resumes after the last completed run (it says so, does
not repeat the identification) and finishes with a report and a drive file.
"""
from __future__ import annotations

import json
import signal
import subprocess
import time

import pytest

from aero_rig_nodes.analysis.replay import motion_ratios, write_track_record
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig
from aero_rig_nodes.physics.vehicle.track import TrackLap, simulate_track

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]
CMD = ["ros2", "run", "aero_rig_nodes", "track_replay"]


def _wait_for(path, proc, timeout_s: float = 60.0) -> None:
    """Until ``path`` exists: the replay writes a run's drive file just before the rig takes it
    (after it saved the run before), so a signal then lands inside that run however fast the
    machine (a fixed half-second sleep let a fast one finish run 2 first)."""
    end = time.monotonic() + timeout_s
    while not path.exists():
        assert proc.poll() is None and time.monotonic() < end, f"{path} never appeared"
        time.sleep(0.002)


def test_an_interrupted_replay_resumes_from_its_last_completed_run(tmp_path):
    track, out = tmp_path / "track.csv", tmp_path / "out"
    params = CarParams.named("f4_single_seater")
    lap = TrackLap(duration_s=5.0, kerbs=0)        # a short lap's kerbs would come too thick and fast
    write_track_record(track, simulate_track(VehicleConfig.from_car_params(params), lap, motion_ratios(params)))
    args = [*CMD, str(track), "--out", str(out), "--offline", "--verbose", "--id-seconds", "20",
            "--iterations", "3", "--tolerance", "0.0001"]
    first = subprocess.Popen(args, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        seen = []
        for line in first.stderr:
            seen.append(line)
            if "run 1/3" in line:
                _wait_for(out / "iteration_02" / "drive.csv", first)   # run 2 is under way
                first.send_signal(signal.SIGINT)
                break
        _, err_rest = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    stderr = "".join(seen) + err_rest
    assert first.returncode == 130, stderr
    assert stderr.strip().splitlines()[-1] == "track_replay: interrupted; run the same command again to resume"
    state = json.loads((out / "replay.json").read_text())
    assert [it["index"] for it in state["result"]["iterations"]] == [1]
    again = subprocess.run(args, capture_output=True, text=True, timeout=240)
    assert "resuming after run 1" in again.stderr and "identification:" not in again.stderr
    assert again.returncode == 1 and "not converged" in again.stdout       # 0.01 % is out of reach: exit 1
    state = json.loads((out / "replay.json").read_text())
    assert [it["index"] for it in state["result"]["iterations"]] == [1, 2, 3]
    assert (out / "report.md").is_file() and (out / "final_drive.csv").is_file()
