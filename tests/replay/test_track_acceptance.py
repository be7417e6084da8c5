"""A generated track record replayed: the car with undeclared nonlinear effects, found by iteration.

The record is the F4 on track (``physics.vehicle.track``, 30 mm kerbs): its digressive, asymmetric
dampers and its bump stops act (the kerbs put the front wheels on them), none of which
the linear model that the measured FRF stands for has. The rig holds the same car; the
iteration must get every damper within 3 % relative RMS error in at most six runs, and
the report must state the channels it did not control. Offline (the core's tick loop,
which the node-graph tests show is the graph to 1e-12), 20 s so the suite stays quick;
the 60 s figure of docs/results.md runs the node graph (``track_replay bags/track_f4_60s.csv``).
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from aero_rig_nodes.analysis.replay import (OfflineRig, ReplaySettings, TrackReplay, motion_ratios,
                                            read_track_record, write_track_record)
from aero_rig_nodes.analysis.replay.report import write_replay_report
from aero_rig_nodes.physics.vehicle import CarParams
from aero_rig_nodes.physics.vehicle.track import TrackLap, simulate_track

pytestmark = [pytest.mark.slow, pytest.mark.timeout(400)]


def test_a_generated_record_converges_within_3_percent_in_six_runs(tmp_path):
    params = CarParams.named("f4_single_seater")
    rig = OfflineRig(params, nonlinear=True)
    run = simulate_track(rig.config, TrackLap(duration_s=20.0, kerb_height_m=0.03), motion_ratios(params))
    wheel = np.column_stack([run.channels[f"damper_{c}_m"] for c in ("fl", "fr")]) / motion_ratios(params)[:2]
    assert np.any(wheel > rig.config.bump_stop_gap_m[:2])          # the bump stops do act on this lap
    record = read_track_record(write_track_record(tmp_path / "track.csv", run))
    result = TrackReplay(record, rig, tmp_path / "out", ReplaySettings()).run()
    assert result.converged and len(result.iterations) <= 6, result.stop
    best = next(it for it in result.iterations if it.index == result.best)
    assert all(best.errors[c].relative_rms <= 0.03 for c in result.controlled)
    assert result.iterations[0].worst > 0.05                       # the first drive alone was not enough
    write_replay_report(result, record, tmp_path / "out")
    report = (tmp_path / "out" / "report.md").read_text()
    assert "## Channels not controlled" in report and "tire_load_fl_N" in report
    saved = json.loads((tmp_path / "out" / "report.json").read_text())
    assert saved["converged"] and saved["iterations"][-1]["errors"]["tire_load_rr_N"]["relative_rms"] > 0
