"""Track replay through the rig's node graph: every run a real lockstep run with its own bag.

In process (``GraphRig``): each run passes the supervisor's verdict, is recorded as a
bag in its folder, and gives exactly what the core's tick loop gives for the same drive
(the car with its damper curves and bump stops). As processes (``ProcessRig``: bringup,
one process per node): replaying the final drive file gives the same channels as the
in-process run of it, to the last bit (lockstep is deterministic across the process
boundary).
"""
from __future__ import annotations

import numpy as np
import pytest

from aero_rig_nodes.analysis.replay import OfflineRig, ReplaySettings, TrackRecord, TrackReplay, motion_ratios
from aero_rig_nodes.bagio.reader import BagReader
from aero_rig_nodes.bagio.summary import read_run_summary
from aero_rig_nodes.apps.replay_rig import GraphRig, ProcessRig
from aero_rig_nodes.nodes.vehicle_params import car_param_specs
from aero_rig_nodes.physics.rigtest.drive_file import read_drive_file
from aero_rig_nodes.physics.vehicle import CarParams
from aero_rig_nodes.physics.vehicle.track import TrackLap, simulate_track

from replay.fakes import CHANNELS
from support.rig import private_domain_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(400)]
SETTINGS = ReplaySettings(iterations=1, id_seconds=5.0, resolution_hz=1.0, tolerance=1e-6)


@pytest.fixture(scope="module")
def replayed(tmp_path_factory):
    params = CarParams.named("f4_single_seater")
    out = tmp_path_factory.mktemp("replay")
    rig = OfflineRig(params, nonlinear=True)
    run = simulate_track(rig.config, TrackLap(duration_s=3.0, seed=2), motion_ratios(params))
    record = TrackRecord(run.time_s, {c: run.channels[c] for c in CHANNELS}, run.speed_mps, run.ax_mps2,
                         run.ay_mps2, source="")
    graph = GraphRig(params, car_overrides={s.name: s.default for s in car_param_specs(params)},
                     plant={"nonlinear": True}, timeout_s=120.0)
    result = TrackReplay(record, graph, out, SETTINGS).run()
    return params, out, result


def test_every_run_is_a_passed_rig_run_with_its_own_bag(replayed):
    _, out, result = replayed
    assert [it.index for it in result.iterations] == [1] and result.drive_file
    for folder in ("identification", "iteration_01"):
        with BagReader(out / folder / "bag") as reader:
            counts = {t: i.count for t, i in reader.topics.items()}
        n = read_drive_file(out / folder / "drive.csv").time_s.size
        assert counts["/corner_state"] >= 4 * n and counts["/post_state"] >= 4 * n
        summary = read_run_summary(out / folder / "bag")
        assert summary.passed and summary.ticks_completed == n, summary.headline()


def test_the_graph_gives_what_the_cores_loop_gives_for_the_same_drive(replayed):
    params, out, _ = replayed
    offline = OfflineRig(params, nonlinear=True)
    for folder in ("identification", "iteration_01"):
        drive = read_drive_file(out / folder / "drive.csv")
        want = offline.run(drive, out, folder).channels
        with np.load(out / folder / "response.npz") as z:
            got = z["controlled"]
        for i, c in enumerate(CHANNELS):
            assert np.max(np.abs(got[:, i] - want[c])) < 1e-12, (folder, c)
        assert np.ptp(got) > 1e-3                            # the car moved (mm of damper travel)


def test_the_final_drive_through_processes_equals_its_in_process_run(replayed, tmp_path, monkeypatch):
    params, out, result = replayed
    for key, value in private_domain_env().items():
        monkeypatch.setenv(key, value)
    drive = read_drive_file(result.drive_file)
    run = ProcessRig(params, None, extra=["--plant", "nonlinear:=true"], timeout_s=300).run(drive, tmp_path, "final")
    assert run.passed, run.verdict
    with np.load(out / f"iteration_{result.best:02d}" / "response.npz") as z:
        in_process = z["controlled"]
    for i, c in enumerate(CHANNELS):
        assert np.array_equal(run.channels[c], in_process[:, i]), c


def test_a_rig_bag_is_a_track_record_of_that_run(replayed):
    """A recorded run to reproduce: its damper travels are the targets, its loaders' traces the
    speed, ax and ay; exactly what the run recorded."""
    from aero_rig_nodes.apps.replay_rig import track_record_from_bag

    params, out, _ = replayed
    record = track_record_from_bag(out / "iteration_01" / "bag", params)
    drive = read_drive_file(out / "iteration_01" / "drive.csv")
    assert len(record) == drive.time_s.size and record.rate_hz == pytest.approx(1000.0)
    with np.load(out / "iteration_01" / "response.npz") as z:
        for i, c in enumerate(CHANNELS):
            assert np.array_equal(record.targets[c], z["controlled"][:, i]), c
    assert np.allclose(record.speed_mps, drive.speed_mps, rtol=0, atol=1e-9)
    assert np.allclose(record.ax_mps2, drive.ax_mps2, rtol=0, atol=1e-9)
    assert set(record.references) >= {"tire_load_fl_N", "ride_height_rear_m"}


def test_the_command_replays_a_rig_bag_as_its_track_record(replayed, tmp_path):
    import subprocess

    _, out, _ = replayed
    done = subprocess.run(["ros2", "run", "aero_rig_nodes", "track_replay", str(out / "iteration_01" / "bag"),
                           "--out", str(tmp_path / "again"), "--offline", "--verbose", "--id-seconds", "20",
                           "--iterations", "1",
                           "--tolerance", "0.5"], capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "controlled damper_fl_m, damper_fr_m, damper_rl_m, damper_rr_m" in done.stderr
    assert done.stdout.startswith("track_replay: converged")
