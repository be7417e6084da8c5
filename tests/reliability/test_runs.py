"""Runs as an operator starts them: short runs pass every time, a crash leaves nothing that
spoils the next run, and a second rig on the same ROS domain is refused while the first goes on."""
from __future__ import annotations

import os
import signal
import time

import pytest

from aero_rig_nodes.bagio import read_run_summary

from support.rig import run_bringup

from .rig_run import RigRun, alive

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]


@pytest.mark.parametrize("duration_s", [0.5, 1.0, 0.5])
def test_a_short_run_passes(duration_s, tmp_path):
    """No false failures: the supervisor hears every node before RUN, however short the run."""
    bag = tmp_path / "bag"
    done = run_bringup("--bag", str(bag), "--timeout", "60", "--post", f"test.duration_s:={duration_s}")
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    ticks = int(round(duration_s * 1000))
    assert f"PASS: {ticks:,} of {ticks:,} ticks" in done.stdout
    summary = read_run_summary(bag)
    assert summary.passed and summary.recorded["/corner_state"] == ticks + 1 and summary.drops == {}


def test_a_run_after_a_crash_of_the_last_one_works(tmp_path):
    """kill -9 of a whole run (supervisor and nodes) leaves stale DDS state; the next run passes."""
    crashed = RigRun(tmp_path / "crashed", post=("test.duration_s:=60.0",))
    try:
        crashed.wait_running()
        for pid in [*crashed.nodes, crashed.proc.pid]:
            os.kill(pid, signal.SIGKILL)  # nothing can clean up: stale DDS discovery and shared memory
        crashed.finish()
        end = time.monotonic() + 5
        while any(alive(p) for p in crashed.nodes) and time.monotonic() < end:
            time.sleep(0.05)
    finally:
        crashed.kill_all()
    done = run_bringup("--bag", str(tmp_path / "next"), "--timeout", "60", "--post", "test.duration_s:=0.5",
                       env=crashed.env)  # the same ROS domain
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]


def test_a_second_rig_on_the_same_domain_is_refused_and_the_first_goes_on(tmp_path):
    first = RigRun(tmp_path / "first", post=("test.duration_s:=10.0",))  # outlasts the second's refusal (~3 s)
    try:
        first.wait_running()
        second = run_bringup("--bag", str(tmp_path / "second"), "--timeout", "60", "--post", "test.duration_s:=0.5",
                             env=first.env, timeout_s=60)
        code = first.finish()
    finally:
        first.kill_all()
    assert second.returncode == 2, second.stdout[-2000:] + second.stderr[-2000:]
    assert "another rig is on ROS_DOMAIN_ID=" in second.stderr and "supervisor of run" in second.stderr
    assert not (tmp_path / "second").exists()  # nothing was started
    assert code == 0, first.text()[-3000:]
    assert read_run_summary(tmp_path / "first").passed
