"""rig_report on 7-post bags: the car report, the verdict gate, and bad input as ONE line naming the file, exit 2.

Bags are real rosbag2 MCAP bags written with bagio's writer from lockstep runs (``car_lockstep``),
with the run summary and the params YAML in their metadata as the bring-up's recorder stores them.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from aero_rig_nodes.cli.rig_report import main
from aero_rig_nodes.physics.vehicle import CarParams
from aero_rig_nodes.run import Incident, RunSummary, decide

from analysis.car.car_lockstep import config_of, lockstep_run, log_sweep, mode_drive, write_car_bag
from analysis.car.car_runs import MODE_SIGNS

pytestmark = pytest.mark.slow  # ROS-free; long for the quick loop

DT = 1e-3
F4 = "f4_single_seater"


def _run(aero_model: str = "transient", hold_from: int | None = None):
    _, config = config_of(F4)
    x, v = log_sweep(DT, 0.002, 1.0, 15.0, 6.0, rest_s=1.0, tail_s=2.0)
    road, velocity = mode_drive(MODE_SIGNS["pitch"], x, v)
    return lockstep_run(config, road, DT, road_vel_mps=velocity, aero_model=aero_model, hold_from=hold_from)


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("car_cli")
    params = CarParams.named(F4)
    transient, quasi = _run("transient"), _run("quasi_steady")
    write_car_bag(root / "transient", transient, params=params)
    write_car_bag(root / "quasi_steady", quasi, params=params)
    write_car_bag(root / "no_params", transient, params=None)
    write_car_bag(root / "dropped", transient, params=params, drop=("/corner_state", 4 * 3000 + 1))
    write_car_bag(root / "no_summary", transient, params=params, summary=None)
    trip = Incident(2, "plank_strike", "/car_plant", "interlock: front ride height below the plank", 5000, 5.0)
    tripped = decide(RunSummary(run_id=0, rig="seven_post", ticks_planned=9000, ticks_completed=9000, trips=[trip],
                                hold_ticks=4000))
    write_car_bag(root / "tripped", _run(hold_from=5000), params=params, summary=tripped.to_json())
    return root


def run(argv, capsys) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def refused(argv, capsys, names) -> str:
    code, out, err = run([*argv, "--quiet"], capsys)
    lines = err.strip().splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    assert str(names) in lines[0], lines[0]
    assert out == ""
    return lines[0]


def test_a_seven_post_bag_gives_the_car_report(bags, tmp_path, capsys):
    code, out, err = run([bags / "transient", "--out", tmp_path / "r"], capsys)
    assert code == 0, err
    assert "the car from its metadata (aero_rig.params)" in err
    assert out.splitlines()[0].startswith("transient: 7-post, aero transient; CPL variation FL/FR/RL/RR")
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["kind"] == "seven_post" and summary["verdicts"]["transient"].startswith("PASS")
    r = summary["runs"][0]
    assert r["aero_model"] == "transient" and r["samples"] == 9000 and list(r["frf"]) == ["pitch"]
    assert {m["label"] for m in r["frf"]["pitch"]["matches"]} >= {"heave", "pitch"}
    for name in ("bode_pitch.png", "grip_front.png", "grip_rear.png", "grip_car.png", "cpl_histogram.png",
                 "ride_heights.png", "dampers.png", "aero_balance.png", "summary.md"):
        assert (tmp_path / "r" / name).stat().st_size > 1000, name
    md = (tmp_path / "r" / "summary.md").read_text()
    assert md.startswith("# 7-post rig report") and "## FRFs per test mode" in md and "![pitch](bode_pitch.png)" in md


def test_two_runs_without_and_with_transient_aero_side_by_side(bags, tmp_path, capsys):
    code, out, err = run([bags / "quasi_steady", bags / "transient", "--out", tmp_path / "r", "--labels", "qs",
                          "theodorsen", "--window", "0.5", "8.5", "--quiet"], capsys)
    assert code == 0, err
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert [r["aero_model"] for r in summary["runs"]] == ["quasi_steady", "transient"]   # from each run summary
    assert all(r["samples"] == 8000 and r["t_start_s"] == pytest.approx(0.5) for r in summary["runs"])
    assert set(summary["differences"]["cpl_rms_pct"]) == {"FL", "FR", "RL", "RR"}
    assert out.splitlines()[2].startswith("theodorsen vs qs: CPL variation FL/FR/RL/RR")


def test_the_aero_model_can_be_given(bags, tmp_path, capsys):
    code, _, err = run([bags / "transient", "--out", tmp_path / "r", "--aero-model", "quasi_steady", "--quiet"],
                       capsys)
    assert code == 0, err
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["runs"][0]["aero_model"] == "quasi_steady"


def test_a_bag_without_its_car(bags, tmp_path, capsys):
    line = refused([bags / "no_params", "--out", tmp_path / "r"], capsys, bags / "no_params")
    assert "holds no car parameters" in line and "--params" in line
    paper = tmp_path / "paper.yaml"
    CarParams.named("paper_corners").to_yaml(paper)
    line = refused([bags / "no_params", "--out", tmp_path / "r", "--params", paper], capsys, bags / "no_params")
    assert "do not match the recording" in line
    CarParams.named(F4).to_yaml(tmp_path / "f4.yaml")
    code, _, err = run([bags / "no_params", "--out", tmp_path / "r", "--params", tmp_path / "f4.yaml", "--quiet"],
                       capsys)
    assert code == 0, err
    bad = tmp_path / "bad.yaml"
    bad.write_text("car: {chassis: {sprung_mass_kg: -1}}\n")
    refused([bags / "transient", "--out", tmp_path / "r", "--params", bad], capsys, bad)


def test_a_dropped_message_is_refused(bags, tmp_path, capsys):
    line = refused([bags / "dropped", "--out", tmp_path / "r"], capsys, bags / "dropped")
    assert "unequal message counts per corner" in line


def test_runs_that_did_not_pass_get_the_verdict_line_not_a_report(bags, tmp_path, capsys):
    line = refused([bags / "tripped", "--out", tmp_path / "r"], capsys, bags / "tripped")
    assert "FAIL: TRIP plank_strike at /car_plant, tick 5000" in line and "--allow-failed-run" in line
    assert not (tmp_path / "r").exists()
    line = refused([bags / "no_summary", "--out", tmp_path / "r"], capsys, bags / "no_summary")
    assert "INCOMPLETE: the bag holds no run summary" in line
    code, out, err = run([bags / "tripped", "--out", tmp_path / "r", "--allow-failed-run", "--quiet"], capsys)
    assert code == 0, err
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert out.startswith("WARNING: this run did not pass") and summary["runs"][0]["samples"] <= 5000


def _copy(src, dst):
    shutil.copytree(src, dst)
    (dst / f"{src.name}.mcap").rename(dst / f"{dst.name}.mcap")
    meta = dst / "metadata.yaml"
    meta.write_text(meta.read_text().replace(f"{src.name}.mcap", f"{dst.name}.mcap"))
    return dst


def test_a_truncated_bag(bags, tmp_path, capsys):
    bag = _copy(bags / "transient", tmp_path / "cut")
    mcap = bag / "cut.mcap"
    with mcap.open("r+b") as f:
        f.truncate(mcap.stat().st_size * 2 // 3)
    line = refused([bag, "--out", tmp_path / "r"], capsys, mcap)
    assert line.startswith("rig_report: ") and "(--recover does that)" in line
    line = refused([bag, "--out", tmp_path / "r", "--recover"], capsys, bag)
    assert "truncated" in line and "--allow-failed-run" in line
    assert not (tmp_path / "r").exists()


def test_one_rig_per_report(bags, tmp_path, capsys):
    from analysis.test_rig_report_cli import write_rig_bag   # the quarter-car CLI test's bag

    quarter = tmp_path / "quarter"
    write_rig_bag(quarter)
    line = refused([quarter, bags / "transient", "--out", tmp_path / "r"], capsys, quarter)
    assert "a report compares runs of one rig" in line
    code, _, err = run([quarter, "--out", tmp_path / "q", "--quiet"], capsys)   # the quarter car's report, as today
    assert code == 0, err
    assert "kind" not in json.loads((tmp_path / "q" / "summary.json").read_text())


def test_the_console_entry_point_in_a_fresh_process(bags, tmp_path):
    done = subprocess.run([sys.executable, "-m", "aero_rig_nodes.cli.rig_report", str(bags / "transient"), "--out",
                           str(tmp_path / "r"), "--quiet"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == f"report: {tmp_path / 'r' / 'summary.md'}"
    missing = subprocess.run([sys.executable, "-m", "aero_rig_nodes.cli.rig_report", str(tmp_path / "nope"), "--out",
                              str(tmp_path / "r2")], capture_output=True, text=True, timeout=120)
    assert missing.returncode == 2 and len(missing.stderr.strip().splitlines()) == 1
    assert str(tmp_path / "nope") in missing.stderr
