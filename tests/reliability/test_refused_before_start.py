"""What bringup refuses from its arguments alone: one line, exit 2, no process started, nothing
created (the run never begins: ``preflight`` returns before the first node)."""
from __future__ import annotations

import pytest

from aero_rig_nodes.cli import bringup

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
    bringup._check_test(args)
    assert args.segments[0]["frequency_hz"] == 499.0


def test_an_empty_test_is_refused_not_the_default_run(tmp_path, capsys):
    bag = tmp_path / "bag"
    assert bringup.main(["--rig", "seven_post", "--test", " ", "--bag", str(bag)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--test is empty" in err[0], err
    assert not bag.exists()
