"""The iteration: exact where the rig is linear, and every way it stops.

A known linear rig (``fakes.LtiRig``) can reproduce its record exactly, so with gain 1
the replay converges in one or two runs; a rig that answers three times harder than its
identification said makes the iteration diverge, which must be caught and the best drive
kept; a limit breach is refused before the run; a failed run stops the replay; an
interrupted replay resumes where it was, to the same result as one never interrupted.
The car itself: the core's linear loop reproduces a record it made in one or two runs.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from aero_rig_nodes.analysis.replay import (OfflineRig, ReplayError, ReplaySettings, TrackRecord, TrackReplay,
                                            motion_ratios)
from aero_rig_nodes.physics.rigtest.drive_file import read_drive_file
from aero_rig_nodes.physics.rigtest.limits import DriveLimits
from aero_rig_nodes.physics.vehicle import CarParams
from aero_rig_nodes.physics.vehicle.track import TrackLap

from replay.fakes import CHANNELS, LtiRig, lti_record

pytestmark = pytest.mark.slow

EXACT = ReplaySettings(first_level=1.0, gain=1.0, tolerance=0.025, id_band_hz=(0.3, 45.0), band_hz=(0.5, 40.0),
                       relative=1e-3)


def test_a_linear_rig_converges_in_one_or_two_runs(tmp_path):
    rig = LtiRig()
    record = lti_record(rig)
    result = TrackReplay(record, rig, tmp_path, EXACT).run()
    assert result.converged and len(result.iterations) <= 2, result.stop
    assert rig.runs == 1 + len(result.iterations)         # the identification, then the iterations
    # Inside the record the inverse is exact; what is left is at its ends (the drive fades in
    # from rest; past the end the inverse has only the error's mirror image to go on).
    with np.load(tmp_path / result.iterations[-1].folder / "response.npz") as z:
        response = z["controlled"]
    target = np.column_stack([record.targets[c] for c in CHANNELS])
    inner = slice(1000, len(record) - 1000)
    rel = np.sqrt(np.mean((response[inner] - target[inner]) ** 2, axis=0)) / target.std(axis=0)
    assert np.max(rel) < 0.01                              # (the FRF is estimated, at 0.25 Hz)
    final = read_drive_file(result.drive_file)             # the rig's drive-file format, readable as such
    assert final.n_posts == 4 and final.speed_mps is not None


def test_the_cars_linear_loop_reproduces_its_own_record_in_one_or_two_runs(tmp_path):
    """The car on the core's tick loop (plant + loaders, as the node graph steps them)."""
    params = CarParams.named("f4_single_seater")
    lap = TrackLap(duration_s=12.0, speed_swing_mps=0.0, corner_ay_mps2=0.0, kerbs=0)  # constant speed: fast
    rig = OfflineRig(params, nonlinear=False)
    from aero_rig_nodes.physics.vehicle.track import simulate_track
    run = simulate_track(rig.config, lap, motion_ratios(params), nonlinear=False)
    record = TrackRecord(run.time_s, {c: run.channels[c] for c in CHANNELS}, run.speed_mps, run.ax_mps2,
                         run.ay_mps2, source="")
    result = TrackReplay(record, rig, tmp_path, EXACT).run()
    assert result.converged and len(result.iterations) <= 2, result.stop


def test_a_diverging_iteration_stops_and_keeps_the_best_drive(tmp_path):
    rig = LtiRig(scale=3.0)                                 # loop gain 0.8 * 3: every correction overshoots
    result = TrackReplay(lti_record(rig), rig, tmp_path, ReplaySettings(iterations=8)).run()
    errors = [it.worst for it in result.iterations]
    assert not result.converged and result.stop.startswith("diverging"), result.stop
    assert len(errors) < 8 and errors[-1] > errors[-2] > errors[-3]
    assert result.best == int(np.argmin(errors)) + 1
    best = read_drive_file(result.drive_file).posts_m
    with np.load(tmp_path / f"iteration_{result.best:02d}" / "response.npz") as z:
        assert np.allclose(best, z["drive"], rtol=0, atol=1e-15)


def test_the_frf_update_turns_a_diverging_iteration_into_a_converging_one(tmp_path):
    """The rig answers 2.6 times harder than identified (a car well past its dampers' knee):
    gain 0.8 overshoots; corrected by each drive change (the secant update) it converges."""
    record = lti_record(LtiRig())
    plain = TrackReplay(record, LtiRig(scale=2.6), tmp_path / "plain", ReplaySettings(iterations=8)).run()
    updated = TrackReplay(record, LtiRig(scale=2.6), tmp_path / "updated",
                          ReplaySettings(iterations=8, update_frf=True)).run()
    assert plain.stop.startswith("diverging"), plain.stop
    assert updated.converged, updated.stop
    assert (tmp_path / "updated" / "frf_updated.npz").is_file()


def test_a_drive_beyond_the_limits_is_refused_before_it_runs(tmp_path):
    rig = LtiRig()
    limits = DriveLimits(velocity_mps=0.01)                  # below what the identification needs
    result = TrackReplay(lti_record(rig), rig, tmp_path, ReplaySettings(), limits=limits).run()
    assert rig.runs == 0 and not result.converged
    assert "refused before the run: post" in result.stop and "velocity" in result.stop
    assert "t = " in result.stop and "over its 0.01 m/s limit" in result.stop


def test_a_failed_rig_run_stops_the_replay_with_its_verdict(tmp_path):
    rig = LtiRig(fail_on=3)
    result = TrackReplay(lti_record(rig), rig, tmp_path, ReplaySettings(tolerance=1e-6)).run()
    assert "failed on the rig: FAIL: TRIP tire_lift_off" in result.stop
    assert len(result.iterations) == 1 and result.best == 1 and result.drive_file


def test_an_interrupted_replay_resumes_after_its_last_completed_run(tmp_path):
    record = lti_record(LtiRig(), source=str(tmp_path / "track.csv"))
    (tmp_path / "track.csv").write_text("stands in for the record: its hash is part of the state\n")
    settings = ReplaySettings(iterations=4, tolerance=1e-6)
    whole = TrackReplay(record, LtiRig(), tmp_path / "whole", settings).run()
    first = LtiRig(interrupt_on=3)                          # the identification and run 1 complete
    with pytest.raises(KeyboardInterrupt):
        TrackReplay(record, first, tmp_path / "cut", settings).run()
    state = json.loads((tmp_path / "cut" / "replay.json").read_text())
    assert [it["index"] for it in state["result"]["iterations"]] == [1]
    again = LtiRig()
    resumed = TrackReplay(record, again, tmp_path / "cut", settings).run()
    assert again.runs == 3                                   # runs 2, 3, 4 only
    assert [it.worst for it in resumed.iterations] == pytest.approx([it.worst for it in whole.iterations], rel=1e-9)
    other = ReplaySettings(iterations=4, tolerance=1e-6, gain=0.5)
    with pytest.raises(ReplayError, match="another settings"):
        TrackReplay(record, LtiRig(), tmp_path / "cut", other).run()
