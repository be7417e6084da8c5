"""Bags recorded from the node graph, replayed into the analysis.

The graph (road_post + quarter_car_plant [+ aero_load]) runs in lockstep in one process
with the bag_logger node recording it; the bags are read back through bagio and the
CLI's loader, exactly as ``rig_report`` does. One drive file (road_post profile
``replay``) chains the tests: a 10 mm step, a stepped-sine dwell series, and a 20 s
0.5-30 Hz log sweep with a ring-down.

References, and why they are the right ones:

* The plant is the exact ZOH discretisation of the quarter car and the road it holds
  over [t_k, t_k+1) is PostState k, stamped t_k. Against the continuous F1/F2 of the
  physics core the recorded response is therefore F(jw) e^{-jw dt/2} sinc(f dt)
  (+ aliasing), and with the wing also the one-tick aero loop delay. The required
  0.02 dB / 0.06 deg (the 0.013 dB of docs/results.md / 0.04 deg with a margin) is checked
  against the continuous F1/F2 with the half-tick delay;
  without it the phase is 5.4 deg off at 30 Hz (checked too: the delay is needed,
  and it is the only correction).
* The exact references (python-control's ZOH of F1/F2 without the wing; the core's
  closed-form node loop ``node_loop_ss`` with it) bound the estimator alone: sine
  fits within 0.01 dB / 0.05 deg (measured 3e-3 dB / 6e-3 deg, the 1.5 s settling's
  leftover), so a one-tick misalignment (10.8 deg at 30 Hz) or a wrong sign cannot pass.
* H1 of the sweep (Hann 4 s, 75 % overlap) against the continuous model with the
  half-tick delay, where the coherence is >= 0.99 in 1-25 Hz: within 0.15 dB / 1 deg
  (measured 0.086 dB / 0.53 deg; the bias is the 0.25 Hz resolution on the body
  mode's flank, 4-5 Hz).
"""
from __future__ import annotations

import json

import control
import numpy as np
import pytest

from aero_rig_nodes.analysis import Dwell, h1_bode, model_frf, sine_dwell_bode
from aero_rig_nodes.physics import RigParams, node_loop_ss, road_transfer_functions
from aero_rig_nodes.physics import road as road_profiles

from support.rig import IDEAL_POST

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]

DT = 1e-3
STEP_M, STEP_AT_S, STEP_HOLD_END_S = 0.010, 0.5, 3.0
AMPLITUDE_M = 0.002
DWELLS_HZ_S = ((1.0, 4.0), (3.0, 3.0), (5.0, 2.4), (8.0, 2.5), (20.0, 2.5), (30.0, 2.5))  # whole periods each
SETTLE_S = 1.5
REST_S, SWEEP_S, TAIL_S = 2.0, 20.0, 2.5
SWEEP_HZ = (0.5, 30.0)


def drive_profile() -> tuple[np.ndarray, np.ndarray, list[Dwell], tuple[float, float]]:
    """(time_s, road_m) at the tick times, the dwell schedule, and the sweep's (start, end) [s]."""
    t_step = np.arange(int(round(STEP_HOLD_END_S / DT))) * DT
    parts = [np.where(t_step >= STEP_AT_S, STEP_M, 0.0)]
    dwells, t0 = [], STEP_HOLD_END_S
    for f, dur in DWELLS_HZ_S:
        n = int(round(dur / DT))
        parts.append(STEP_M + AMPLITUDE_M * np.sin(2 * np.pi * f * np.arange(n) * DT))
        dwells.append(Dwell(f, t0, t0 + dur))
        t0 += dur
    parts.append(np.full(int(round(REST_S / DT)), STEP_M))
    sweep_start = t0 + REST_S
    parts.append(STEP_M + road_profiles.sweep_profile(np.arange(int(round(SWEEP_S / DT))) * DT, AMPLITUDE_M,
                                                      *SWEEP_HZ, SWEEP_S, "logarithmic"))
    parts.append(np.full(int(round(TAIL_S / DT)), STEP_M))
    road = np.concatenate(parts)
    return np.arange(road.size) * DT, road, dwells, (sweep_start, sweep_start + SWEEP_S)


def record_bag(context, out, aero: bool, drive_csv, n_ticks: int) -> None:
    """Run the lockstep graph with a bag_logger in one executor to the end of the drive, and end
    the run as bringup does (the supervisor's summary, completed by the recorder, in the bag)."""
    from aero_rig_nodes.apps.graph import RigGraph

    graph = RigGraph(context, aero=aero, record=False, bag=str(out),
                     post={"test.signal": "replay", "test.drive_file": str(drive_csv), "test.duration_s": n_ticks * DT,
                           **IDEAL_POST})
    try:
        assert graph.run_ticks(n_ticks + 1, timeout_s=150), f"plant reached tick {graph.plant.k}"
        logger = graph.logger
        want = {"/post_state": n_ticks, "/corner_state": n_ticks + 1, **({"/aero_load": n_ticks + 1} if aero else {})}
        assert graph.spin_until(lambda: all(logger.writer.counts.get(t, 0) >= c for t, c in want.items())
                                and graph.supervisor.complete(), 20), logger.writer.counts
        summary = graph.end_run()
        assert summary.passed, summary.headline()
    finally:
        graph.close()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """{aero: bag folder} for the drive profile, without and with the wing."""
    import rclpy

    base = tmp_path_factory.mktemp("graph_bags")
    t, road, _dwells, _sweep = drive_profile()
    drive = base / "drive.csv"
    np.savetxt(drive, np.column_stack([t, road]), delimiter=",", header="time_s,road_m", comments="", fmt="%.17g")
    bags = {}
    for aero in (False, True):
        context = rclpy.Context()
        rclpy.init(context=context)
        try:
            bags[aero] = base / ("aero" if aero else "no_aero")
            record_bag(context, bags[aero], aero, drive, road.size)
        finally:
            context.try_shutdown()
    return bags


@pytest.fixture(scope="module")
def records(recorded):
    """The bags read back the way rig_report reads them (bagio batches -> BagRecordBuilder)."""
    from aero_rig_nodes.records import load_input

    rig = RigParams.paper()
    return {aero: load_input(path, rig) for aero, path in recorded.items()}


def _models(aero: bool):
    rig = RigParams.paper()
    return dict(zip(("sprung_m", "unsprung_m"), road_transfer_functions(rig.quarter_car, rig.wing if aero else None)))


def _exact(aero: bool, channel: str, freq_hz: np.ndarray) -> np.ndarray:
    """The discrete graph's own FRF from PostState k to CornerState k (see the module docstring)."""
    if not aero:
        return model_frf(control.sample_system(_models(False)[channel], DT, "zoh"), freq_hz)
    loop = node_loop_ss(RigParams.paper(), DT)[0 if channel == "sprung_m" else 1, 0]  # row k = corner k+1
    return model_frf(loop, freq_hz) * np.exp(-2j * np.pi * freq_hz * DT)


def test_bags_hold_every_tick_on_the_header_stamps(records):
    t, road, _, _ = drive_profile()
    for aero, rec in records.items():
        assert len(rec) == road.size
        np.testing.assert_array_equal(rec["road_m"], road)  # the ideal post replays the drive bit for bit
        assert rec.meta["road_hold_s"] == DT and rec.meta["aero"] is aero
        np.testing.assert_allclose(rec.time_s, t, atol=1e-12)
        assert rec.has("aero_force_N") is aero


@pytest.mark.parametrize("aero", [False, True], ids=["no_aero", "aero"])
@pytest.mark.parametrize("channel", ["sprung_m", "unsprung_m"], ids=["F1", "F2"])
def test_sine_dwell_bode_of_the_recorded_plant_matches_F1_F2(records, aero, channel):
    rec = records[aero]
    _, _, dwells, _ = drive_profile()
    bode = sine_dwell_bode(rec.time_s, rec["road_m"], rec[channel], dwells, settle_s=SETTLE_S)
    assert np.all(bode.coherence > 0.9999), bode.coherence
    f = bode.freq_hz
    continuous = model_frf(_models(aero)[channel], f, delay_s=DT / 2)
    issue = bode.compare(continuous)
    assert issue.n == len(DWELLS_HZ_S)
    # docs/results.md claims 0.013 dB / 0.04 deg against the continuous model with the half-tick delay.
    assert issue.max_abs_db < 0.02 and issue.max_abs_deg < 0.06, issue.summary()
    exact = bode.compare(_exact(aero, channel, f))
    assert exact.max_abs_db < 0.01 and exact.max_abs_deg < 0.05, exact.summary()
    # Negative controls: the half-tick hold delay is needed, and the wing's effect is resolved.
    assert bode.compare(model_frf(_models(aero)[channel], f)).max_abs_deg > 5.0
    other = bode.compare(model_frf(_models(not aero)[channel], f, delay_s=DT / 2))
    assert other.max_abs_db > 0.3 or other.max_abs_deg > 3.0, other.summary()


@pytest.mark.parametrize("aero", [False, True], ids=["no_aero", "aero"])
@pytest.mark.parametrize("channel", ["sprung_m", "unsprung_m"], ids=["F1", "F2"])
def test_sweep_h1_of_the_recorded_plant_matches_F1_F2_within_the_stated_bounds(records, aero, channel):
    rec = records[aero]
    _, _, _, (start, end) = drive_profile()
    window = (rec.time_s >= start - REST_S / 2) & (rec.time_s < end + TAIL_S)
    bode = h1_bode(rec["road_m"][window], rec[channel][window], rec.rate_hz)
    band = bode.band(1.0, 25.0, min_coherence=0.99)
    assert len(band) >= 80  # nearly every one of the 97 bins (0.25 Hz) in 1-25 Hz qualifies
    cmp = band.compare(model_frf(_models(aero)[channel], band.freq_hz, delay_s=DT / 2))
    assert cmp.max_abs_db < 0.15 and cmp.max_abs_deg < 1.0, cmp.summary()
    assert cmp.rms_db < 0.05 and cmp.rms_deg < 0.5, cmp.summary()


def test_rig_report_of_the_two_bags_reproduces_the_paper_step_numbers(recorded, tmp_path, capsys):
    """rig_report on the recorded bags, against the physics core's continuous step (paper sec. 5.3)."""
    from aero_rig_nodes.cli.rig_report import main
    from aero_rig_nodes.physics.paper_checks import step_comparison

    code = main([str(recorded[False]), str(recorded[True]), "--out", str(tmp_path), "--labels", "no_aero", "aero"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert captured.out.splitlines()[:3] == summary["headline"]
    ref = step_comparison(RigParams.paper())
    for run, case in zip(summary["runs"], ("no_aero", "aero")):
        got = run["step"]["sprung_m"]["measured"]
        want = ref.metrics[case]["sprung_disp_m"]
        assert got["peak"] == pytest.approx(want.peak, abs=5e-6)  # the node loop's few-um delay error
        assert got["period_between_peaks_s"] == pytest.approx(want.period_between_peaks_s, abs=5e-4)
        tire = run["step"]["tire_compression_m"]["measured"]
        assert tire["peak"] == pytest.approx(ref.metrics[case]["tire_compression_m"].peak, abs=5e-6)
        for cmp in run["bode"].values():  # the report's own H1 comparison over the sweep's band
            assert cmp["n"] > 50 and cmp["max_abs_db"] < 0.3 and cmp["max_abs_deg"] < 2.0, cmp["text"]
    assert summary["differences"]["sprung_peak_pct"] == pytest.approx(-100 * (1 - ref.metrics["aero"][
        "sprung_disp_m"].peak / ref.metrics["no_aero"]["sprung_disp_m"].peak), abs=0.05)
    for name in ("summary.md", "summary.json", "step_sprung.png", "step_tire_deflection.png", "bode_sprung_m.png",
                 "bode_unsprung_m.png", "tire_load_histogram.png", "overview.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert (tmp_path / "summary.md").read_text().startswith("# Rig report")
