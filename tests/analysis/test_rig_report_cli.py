"""rig_report on good and bad input: bad input is ONE line naming the file and the problem, exit 2.

Bags are real rosbag2 MCAP bags written with bagio's writer from a simulated run (the
physics core's node loop), then damaged the ways a rig's disk and operators damage them.
"""
from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from aero_rig_nodes.analysis import MeasuredRecord, write_csv
from aero_rig_nodes.bagio import BagWriter, rig_typestore
from aero_rig_nodes.cli.rig_report import main
from aero_rig_nodes.physics import DiscreteQuarterCar, RigParams, simulate_node_loop, steady_downforce_N
from aero_rig_nodes.physics import road as road_profiles
from aero_rig_nodes.run import SUMMARY_KEY, Incident, RunSummary, decide

RIG = RigParams.paper()
DT = 1e-3
NS = 1_000_000_000
TYPES = {"/post_state": "aero_rig_msgs/msg/PostState", "/corner_state": "aero_rig_msgs/msg/CornerState",
         "/aero_load": "aero_rig_msgs/msg/AeroLoad"}


def drive() -> np.ndarray:
    """Step 10 mm at 0.3 s held to 1.5 s, a 2-20 Hz sweep of 2 mm over 3 s, 1 s of ring-down."""
    t = np.arange(1500) * DT
    sweep = road_profiles.sweep_profile(np.arange(3000) * DT, 0.002, 2.0, 20.0, 3.0)
    return np.concatenate([np.where(t >= 0.3, 0.01, 0.0), 0.01 + sweep, np.full(1000, 0.01)])


def passed_summary(n: int, topics) -> RunSummary:
    """What the rig supervisor and recorder store for a run that passed."""
    counts = {"/post_state": n, "/corner_state": n + 1, "/aero_load": n + 1}
    return decide(RunSummary(run_id=0, ticks_planned=n, ticks_completed=n,
                             recorded={t: counts[t] for t in topics if t in counts}))


def write_rig_bag(path, *, aero: bool = True, skip_corner: int | None = None, topics=None, chunk=16 * 1024,
                  summary: RunSummary | None | str = "passed", hold_from: int | None = None) -> None:
    """A bag like the logger's: PostState 0..n-1, CornerState and AeroLoad 0..n, stamped k dt,
    with the run summary the recorder stores (``summary``; "passed" by default, None for none)."""
    store = rig_typestore()
    T = store.types
    road = drive()
    n = road.size
    if aero:
        y = simulate_node_loop(RIG, road, DT)
    else:  # the no-aero plant: no wing mass, no force (last column: applied force 0)
        y = DiscreteQuarterCar.from_params(RIG, DT, with_wing_mass=False).simulate(road)
        y = np.column_stack([y, np.zeros(n)])
    steady = steady_downforce_N(RIG.wing)

    def header(k):
        ns = k * 1_000_000
        return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // NS, nanosec=ns % NS),
                                        frame_id="fl")

    wanted = topics or (TYPES if aero else {t: v for t, v in TYPES.items() if t != "/aero_load"})
    with BagWriter(path, topics=wanted, chunk_size_bytes=chunk) as bag:
        if summary == "passed":
            summary = passed_summary(n, wanted)
        if summary is not None:
            bag.set_custom_data(SUMMARY_KEY, summary.to_json())
        for k in range(n + 1):
            t_ns = k * 1_000_000 + 500
            row = y[k - 1] if k else np.zeros(y.shape[1])
            if "/corner_state" in wanted and k != skip_corner:
                bag.write("/corner_state", t_ns, T[TYPES["/corner_state"]](
                    header=header(k), seq=k, run_id=0, corner=0, road_disp_m=float(road[k - 1]) if k else 0.0,
                    sprung_disp_m=row[0], sprung_vel_mps=row[2], sprung_acc_mps2=row[4], unsprung_disp_m=row[1],
                    unsprung_vel_mps=row[3], unsprung_acc_mps2=row[5], suspension_compression_m=row[6],
                    tire_compression_m=row[7], tire_load_change_n=row[8], tire_load_n=row[9],
                    aero_force_applied_n=row[10] if k else 0.0))
            if "/aero_load" in wanted:
                circ = y[k, 10] if k < n else 0.0
                bag.write("/aero_load", t_ns + 100, T[TYPES["/aero_load"]](
                    header=header(k), seq=k, run_id=0, loader=0, total_force_n=steady + circ, steady_force_n=steady,
                    circulatory_force_n=circ, added_mass_force_n=0.0, unsteady_velocity_force_n=0.0,
                    inertial_force_n=0.0, demand_force_n=steady + circ, delivered_force_n=steady + circ,
                    force_error_n=0.0, air_speed_mps=50.0, longitudinal_acc_mps2=0.0, lateral_acc_mps2=0.0))
            if "/post_state" in wanted and k < n:
                bag.write("/post_state", t_ns + 200, T[TYPES["/post_state"]](
                    header=header(k), seq=k, run_id=0, corner=0, mode=int(hold_from is not None and k >= hold_from),
                    displacement_m=float(road[k]), velocity_mps=0.0,
                    acceleration_mps2=0.0, command_m=float(road[k])))


@pytest.fixture(scope="module")
def good_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "good"
    write_rig_bag(path)
    return path


def copy_bag(src, dst):
    shutil.copytree(src, dst)
    (dst / f"{src.name}.mcap").rename(dst / f"{dst.name}.mcap")
    meta = dst / "metadata.yaml"
    meta.write_text(meta.read_text().replace(f"{src.name}.mcap", f"{dst.name}.mcap"))
    return dst


def run(argv, capsys) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def refused(argv, capsys, names) -> str:
    """Exit 2, exactly one stderr line, naming ``names`` (the file); returns the line."""
    code, out, err = run([*argv, "--quiet"], capsys)
    lines = err.strip().splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    assert str(names) in lines[0], lines[0]
    assert out == ""
    return lines[0]


def test_a_good_bag_gives_a_report(good_bag, tmp_path, capsys):
    code, out, err = run([good_bag, "--out", tmp_path / "r"], capsys)
    assert code == 0, err
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    step = summary["runs"][0]["step"]["sprung_m"]
    assert step["measured"]["peak"] == pytest.approx(step["model"]["peak"], abs=2e-5)
    assert summary["runs"][0]["aero"] is True and "good: step peak" in out
    assert "using the paper's quarter car" in err  # no --params: said so


def test_missing_and_non_bag_paths(tmp_path, capsys):
    refused([tmp_path / "nope", "--out", tmp_path / "r"], capsys, tmp_path / "nope")
    (tmp_path / "empty_dir").mkdir()
    assert "not a bag" in refused([tmp_path / "empty_dir", "--out", tmp_path / "r"], capsys, tmp_path / "empty_dir")


def test_a_truncated_bag_is_refused_then_read_with_recover(good_bag, tmp_path, capsys):
    bag = copy_bag(good_bag, tmp_path / "cut")
    mcap = bag / "cut.mcap"
    with mcap.open("r+b") as f:
        f.truncate(mcap.stat().st_size * 2 // 3)
    line = refused([bag, "--out", tmp_path / "r"], capsys, mcap)
    assert line.startswith("rig_report: ") and "(--recover does that)" in line
    # Recovered, it is not the whole run the recorder wrote: refused, then analysed on request.
    line = refused([bag, "--out", tmp_path / "r", "--recover"], capsys, bag)
    assert "truncated" in line and "--allow-failed-run" in line
    code, out, err = run([bag, "--out", tmp_path / "r", "--recover", "--allow-failed-run"], capsys)
    assert code == 0, err
    assert "interrupted recording" in err and out.startswith("WARNING: this is not the whole run")
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert 0 < summary["runs"][0]["samples"] < drive().size  # a prefix, not the whole run


def test_an_empty_storage_file(good_bag, tmp_path, capsys):
    bag = copy_bag(good_bag, tmp_path / "empty")
    (bag / "empty.mcap").write_bytes(b"")
    refused([bag, "--out", tmp_path / "r"], capsys, bag / "empty.mcap")


def test_damaged_chunk_data_is_refused_not_analysed(good_bag, tmp_path, capsys):
    bag = copy_bag(good_bag, tmp_path / "bad")
    mcap = bag / "bad.mcap"
    data = bytearray(mcap.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)  # zeros over record bytes inside a chunk (CRC-protected)
    mcap.write_bytes(bytes(data))
    refused([bag, "--out", tmp_path / "r"], capsys, bag)


def test_a_bag_without_corner_state(tmp_path, capsys):
    path = tmp_path / "posts_only"
    write_rig_bag(path, topics={"/post_state": TYPES["/post_state"]})
    line = refused([path, "--out", tmp_path / "r"], capsys, path)
    assert "/corner_state" in line


def test_a_bag_with_no_messages(tmp_path, capsys):
    path = tmp_path / "none"
    with BagWriter(path, topics=TYPES) as bag:  # even a summary that says "passed" does not make data
        bag.set_custom_data(SUMMARY_KEY, passed_summary(0, TYPES).to_json())
    assert "holds no /corner_state messages" in refused([path, "--out", tmp_path / "r"], capsys, path)


def test_a_dropped_message_is_refused(tmp_path, capsys):
    path = tmp_path / "dropped"
    write_rig_bag(path, aero=False, skip_corner=2000)
    line = refused([path, "--out", tmp_path / "r"], capsys, path)
    assert "/corner_state has 1 message(s) missing between 1.999000000 s and 2.001000000 s" in line


def _csv(tmp_path, name="run.csv", **edit) -> object:
    road = drive()
    t = np.arange(road.size) * DT
    y = simulate_node_loop(RIG, road, DT)
    rec = MeasuredRecord(t, {"road_m": road, "sprung_m": np.r_[0.0, y[:-1, 0]], "unsprung_m": np.r_[0.0, y[:-1, 1]],
                             "tire_force_N": np.r_[0.0, y[:-1, 8]]}, "x")
    path = tmp_path / name
    write_csv(rec, path)
    if edit:
        lines = path.read_text().splitlines()
        for i, text in edit.get("rows", {}).items():
            lines[i] = text
        if "header" in edit:
            lines[0] = edit["header"]
        path.write_text("\n".join(lines) + "\n")
    return path


def test_a_good_csv_with_its_yaml_beside_it(tmp_path, capsys):
    path = _csv(tmp_path)
    heavier = RIG.replace(quarter_car=dataclasses.replace(RIG.quarter_car, sprung_mass_kg=41.0))
    heavier.to_yaml(tmp_path / "run.yaml")
    code, out, err = run([path, "--out", tmp_path / "r"], capsys)
    assert code == 0, err
    assert f"parameters from {tmp_path / 'run.yaml'}" in err
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["rig"]["quarter_car"]["sprung_mass_kg"] == 41.0
    assert summary["runs"][0]["road_hold_s"] == 0.0  # a DAQ's road is not a held one


@pytest.mark.parametrize("case, problem", [
    ("missing_column", "missing required column(s): unsprung_m"),
    ("nan", "column sprung_m has 1 NaN"),
    ("empty_cell", "column road_m has 1 NaN/Inf/empty value(s), first at data row 7"),
    ("not_monotonic", "time_s is not strictly increasing (data row 11)"),
    ("not_a_number", "data row 5, column sprung_m: 'abc' is not a number"),
    ("unknown_column", "unknown column(s) speed"),
    ("empty_file", "empty file"),
])
def test_bad_csvs_are_refused_with_one_line(tmp_path, capsys, case, problem):
    if case == "empty_file":
        path = tmp_path / "run.csv"
        path.write_text("")
    else:
        path = _csv(tmp_path)
        lines = path.read_text().splitlines()
        cells = [row.split(",") for row in lines]
        if case == "missing_column":
            cells = [row[:3] + row[4:] for row in cells]
        elif case == "nan":
            cells[3][2] = "nan"
        elif case == "empty_cell":
            cells[7][1] = ""
        elif case == "not_monotonic":
            cells[11][0] = cells[9][0]
        elif case == "not_a_number":
            cells[5][2] = "abc"
        elif case == "unknown_column":
            cells[0][4] = "speed"
        path.write_text("\n".join(",".join(row) for row in cells) + "\n")
    line = refused([path, "--out", tmp_path / "r"], capsys, path)
    assert problem in line, line


def test_bad_parameter_files(good_bag, tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("quarter_car: {sprung_mass_kg: -1}\n")
    refused([good_bag, "--out", tmp_path / "r", "--params", bad], capsys, bad)
    refused([good_bag, "--out", tmp_path / "r", "--params", tmp_path / "none.yaml"], capsys, tmp_path / "none.yaml")


def test_wrong_parameters_for_a_bag_are_caught(good_bag, tmp_path, capsys):
    other = RIG.replace(quarter_car=dataclasses.replace(RIG.quarter_car, tire_stiffness_Npm=18000.0))
    other.to_yaml(tmp_path / "other.yaml")
    line = refused([good_bag, "--out", tmp_path / "r", "--params", tmp_path / "other.yaml"], capsys, good_bag)
    assert "does not match the recording" in line


def test_argument_errors(good_bag, tmp_path, capsys):
    code, _, err = run([good_bag, good_bag, good_bag, "--out", tmp_path / "r"], capsys)
    assert code == 2 and "one or two runs" in err
    code, _, err = run([good_bag, "--out", tmp_path / "r", "--labels", "a", "b"], capsys)
    assert code == 2 and "label" in err


def test_two_runs_and_the_console_entry_point_in_a_fresh_process(good_bag, tmp_path):
    """As the shell runs it: the module's main, a real exit code, and stdout/stderr apart."""
    no_aero = tmp_path / "no_aero"
    write_rig_bag(no_aero, aero=False)
    done = subprocess.run([sys.executable, "-m", "aero_rig_nodes.cli.rig_report", str(no_aero), str(good_bag),
                           "--out", str(tmp_path / "r"), "--labels", "no_aero", "aero"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[0].startswith("no_aero: step peak 15.0")
    assert "aero vs no_aero: sprung_peak -5." in done.stdout
    cut = copy_bag(good_bag, tmp_path / "cut")
    with (cut / "cut.mcap").open("r+b") as f:
        f.truncate(1000)
    done = subprocess.run([sys.executable, "-m", "aero_rig_nodes.cli.rig_report", str(cut), "--out",
                           str(tmp_path / "r2")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    errors = [line for line in done.stderr.splitlines() if "using the paper" not in line]
    assert len(errors) == 1 and str(cut / "cut.mcap") in errors[0] and "Traceback" not in done.stderr


# ---- the run's verdict travels with the bag ---------------------------------------------------------
def tripped_summary(n: int) -> RunSummary:
    trip = Incident(2, "post_velocity", "/road_post", "interlock: post velocity 2 beyond limit 1.5", 1500, 1.5)
    return decide(RunSummary(run_id=0, ticks_planned=n, ticks_completed=n, trips=[trip], hold_ticks=n - 1500))


def test_a_run_that_did_not_pass_is_refused_with_its_verdict(tmp_path, capsys):
    path = tmp_path / "tripped"
    write_rig_bag(path, summary=tripped_summary(drive().size), hold_from=1500)
    line = refused([path, "--out", tmp_path / "r"], capsys, path)
    assert "FAIL: TRIP post_velocity at /road_post, tick 1500" in line and "--allow-failed-run" in line
    assert not (tmp_path / "r").exists()  # no report from a run that did not pass


def test_a_failed_run_on_request_is_analysed_only_up_to_the_hold_and_says_so_first(tmp_path, capsys):
    path = tmp_path / "tripped"
    write_rig_bag(path, summary=tripped_summary(drive().size), hold_from=1500)
    code, out, err = run([path, "--out", tmp_path / "r", "--allow-failed-run"], capsys)
    assert code == 0, err
    assert out.splitlines()[0].startswith("WARNING: this run did not pass") and "TRIP post_velocity" in out
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["warnings"][0].startswith("WARNING: this run did not pass")
    assert summary["runs"][0]["samples"] <= 1500  # nothing from the post's HOLD was analysed
    md = (tmp_path / "r" / "summary.md").read_text().splitlines()
    assert md[2].startswith("> **WARNING: this run did not pass")


def test_a_bag_without_a_run_summary_is_refused(tmp_path, capsys):
    path = tmp_path / "unsupervised"
    write_rig_bag(path, summary=None)
    line = refused([path, "--out", tmp_path / "r"], capsys, path)
    assert "INCOMPLETE: the bag holds no run summary" in line
