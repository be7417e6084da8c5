"""What bringup refuses from its arguments alone: one line, exit 2, no process started, nothing
created (the run never begins: ``preflight`` returns before the first node)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aero_rig_nodes.cli import bringup, preflight

pytestmark = [pytest.mark.ros, pytest.mark.timeout(60)]   # bringup imports rclpy


@pytest.mark.parametrize("test, says", [
    ("heave sine amplitude_m=0.002 frequency_hz=2000 duration_s=3", "sine at 2000 Hz"),
    ("heave sine amplitude_m=0.002 frequency_hz=500 duration_s=3", "sine at 500 Hz"),
    ("pitch sweep_log f0_hz=1 f1_hz=600 duration_s=3", "sweep_log to 600 Hz"),
    ("heave step duration_s=1; heave random band_hz=0.5,700 duration_s=3", "segment 2: random to 700 Hz"),
])
def test_a_segment_the_posts_cannot_play_is_refused_before_anything_starts(tmp_path, capsys, test, says):
    """At 1 kHz the posts' Nyquist frequency is 500 Hz: a sine there or above, a sweep or a
    random road's band reaching it, would run and pass with posts that never moved."""
    bag = tmp_path / "bag"
    assert bringup.main(["--rig", "seven_post", "--rate-hz", "1000", "--test", test, "--bag", str(bag)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0] and "Nyquist frequency (500 Hz at 1000 Hz)" in err[0], err
    assert not bag.exists()


def test_a_segment_below_nyquist_passes_the_check(tmp_path):
    parser = bringup.build_parser()
    args = parser.parse_args(["--rig", "seven_post", "--rate-hz", "1000",
                              "--test", "heave sine amplitude_m=0.002 frequency_hz=499 duration_s=3"])
    preflight.check_test(args)
    assert args.segments[0]["frequency_hz"] == 499.0


def test_an_empty_test_is_refused_not_the_default_run(tmp_path, capsys):
    bag = tmp_path / "bag"
    assert bringup.main(["--rig", "seven_post", "--test", " ", "--bag", str(bag)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--test is empty" in err[0], err
    assert not bag.exists()


def _refused(tmp_path, capsys, *argv: str) -> str:
    """bringup's one line for a refused start; nothing created (no bag folder, no probe)."""
    bag = tmp_path / "out" / "bag"
    (tmp_path / "out").mkdir()
    assert bringup.main([*argv, "--bag", str(bag)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("[bringup] error: "), err
    assert not any((tmp_path / "out").iterdir())
    return err[0]


def _csv(path, text: str | bytes):
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return path


HEADER = "time_s,fl_m,fr_m,rl_m,rr_m\n"


@pytest.mark.parametrize("content, says", [
    (HEADER + "0,0,0,0,0\n0.001,0,0,0\n", "data row 2 has 4 cells, the header 5"),
    (HEADER + "0,0,0,0,0\n0.001,nan,0,0,0\n0.002,0,0,0,0\n", "column fl_m has 1 NaN/Inf value(s)"),
    (HEADER + "0,0,0,0,0\n0.001,inf,0,0,0\n0.002,0,0,0,0\n", "column fl_m has 1 NaN/Inf value(s)"),
    ("", "empty file"),
    (HEADER, "0 data row(s); need at least 2"),
    (bytes(range(128, 256)) * 3, "not a readable CSV"),
])
def test_a_bad_drive_file_is_refused_before_any_node_starts(tmp_path, capsys, content, says):
    """They were each refused by the posts, after nine processes had started and a bag folder
    was made; the reason is the drive file reader's, as the posts gave it."""
    drive = _csv(tmp_path / "drive.csv", content)
    line = _refused(tmp_path, capsys, "--rig", "seven_post", "--test",
                    f"road replay drive_file={drive} duration_s=1")
    assert says in line and str(drive) in line, line


def test_a_drive_beyond_the_posts_stroke_is_refused_naming_the_post_and_the_time(tmp_path, capsys):
    """0.2 m on every post at 1 Hz (its peak at t = 0.25 s) against the 0.08 m stroke interlock:
    it ran until the interlock tripped."""
    t = np.arange(0, 2.0, 0.001)
    z = 0.2 * np.sin(2 * np.pi * t)
    rows = "".join(f"{a:.6f},{b:.6f},{b:.6f},{b:.6f},{b:.6f}\n" for a, b in zip(t, z))
    drive = _csv(tmp_path / "drive.csv", HEADER + rows)
    line = _refused(tmp_path, capsys, "--rig", "seven_post", "--test",
                    f"road replay drive_file={drive} duration_s=2")
    assert "post road_post_fl is asked 0.2 m at t = 0.250 s, beyond its stroke interlock (interlock_stroke_m) " \
           "(0.08 m): the run would trip" in line, line
    # The limits are the posts' own: raised on the command line, the same drive passes the check.
    args = bringup.build_parser().parse_args(["--rig", "seven_post", "--test", f"road replay drive_file={drive} "
                                              "duration_s=2", "--post", "interlock_stroke_m:=0.3",
                                              "stroke_limit_m:=0.3"])
    assert preflight.preflight(args)


def test_a_sine_beyond_the_end_stop_of_a_quarter_car_post_is_refused(tmp_path, capsys):
    """With the interlock out of the way the end stop (0.1 m) is the stroke: the actuator would
    clip the sine's peaks and the car would see another road."""
    line = _refused(tmp_path, capsys, "--test", "heave sine amplitude_m=0.12 frequency_hz=2 duration_s=2",
                    "--post", "interlock_stroke_m:=0.5")
    assert "post road_post is asked 0.12 m" in line and line.endswith(
        "beyond its end stop (stroke_limit_m) (0.1 m): the run would clip"), line


def test_a_params_file_with_a_section_no_node_has_or_an_unknown_key_is_refused(tmp_path, capsys):
    from aero_rig_nodes.physics.vehicle.params import config_path

    car = config_path("f4_single_seater.yaml").read_text()
    stray = _csv(tmp_path / "stray.yaml", car + "bogus_key: 1\n")
    assert "section 'bogus_key' has no ros__parameters" in _refused(tmp_path, capsys, "--rig", "seven_post",
                                                                    "--params", str(stray))
    typo = _csv(tmp_path / "typo.yaml", car.replace("ros__parameters:", "ros__parameters:\n    rate_hzz: 500.0", 1))
    (tmp_path / "out").rmdir()
    assert "parameter rate_hzz = 500.0: unknown, no rig node declares it (did you mean rate_hz" in _refused(
        tmp_path, capsys, "--rig", "seven_post", "--params", str(typo))


def test_a_bag_folder_that_cannot_be_made_is_refused(tmp_path, capsys):
    assert bringup.main(["--bag", "/proc/forbidden/bag"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--bag /proc/forbidden/bag: cannot create a folder in /proc" in err[0], err
    assert not Path("/proc/forbidden").exists()
