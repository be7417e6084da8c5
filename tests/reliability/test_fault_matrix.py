"""The fault-injection matrix: every fault ends the run with a failed verdict, one line saying
what, a readable bag and no process left behind.

Each row brings the quarter-car rig (one row the 7-post rig) up as processes (bringup, its own ROS domain), does
one bad thing to it once it runs, and checks: the verdict is not a pass (bringup's exit
code, or for a killed supervisor the verdict stored in the bag), the one-line reason
names the fault, the bag reads back (strictly, or up to its last chunk for a killed
recorder) and no node outlives the run. The reliability table of docs/operating.md is this list.

A row's test is as long as its fault needs (what a row costs is the rig's start and its
ticks, not the fault): a kill or a stop ends the run when it lands, so 5 s of test is
plenty; a stray is rejected when it arrives, and its injector is started with the rig (it
waits for RUN, then sends within about a second), so 4 s of test (~3 s of wall here, more
on a loaded machine, which slows the rig's ticks more than the injector's sleeps) outlast it; the
recorder stall needs the rig to run on while the recorder is stopped until more ticks have
passed it than the writers keep for a late reader (their ``history_depth``, 10,000 by default;
a shorter stall loses nothing, as designed): the row sets 1,000 on every writer and stops the
recorder from 0.3 s after RUN until the plant is at tick 3,000 (watched by the injector,
however fast the machine), of a 6 s test. The recorder then has a tenth of the default's
backlog to work through: at 10,000 a slow machine's recorder took longer than its stop allows
and stored its own verdict, not the supervisor's.
"""
from __future__ import annotations

import signal
import time
from pathlib import Path
from dataclasses import dataclass
from typing import Callable

import pytest

from aero_rig_nodes.bagio import BagReader, read_run_summary

from .rig_run import RigRun

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]


def _signal(exe: str, sig: int, after_s: float = 0.0) -> Callable[[RigRun], None]:
    def act(run: RigRun) -> None:
        time.sleep(after_s)
        run.signal_node(exe, sig)
    return act


def _signal_all(sig: int, after_s: float = 0.0) -> Callable[[RigRun], None]:
    def act(run: RigRun) -> None:
        time.sleep(after_s)
        for pid in (run.proc.pid, *run.nodes):
            signal_pid(pid, sig)
    return act


def _stop_for(exe: str | None, seconds: float, after_s: float = 0.0) -> Callable[[RigRun], None]:
    """SIGSTOP a node (None: the supervisor itself) for ``seconds``, then SIGCONT."""
    def act(run: RigRun) -> None:
        time.sleep(after_s)
        pid = run.proc.pid if exe is None else run.pid_of(exe)
        signal_pid(pid, signal.SIGSTOP)
        time.sleep(seconds)
        signal_pid(pid, signal.SIGCONT)
    return act


def _stop_node_for(name: str, seconds: float) -> Callable[[RigRun], None]:
    """SIGSTOP the node of that name (one of several processes of one executable) for ``seconds``."""
    def act(run: RigRun) -> None:
        pid = next(p for p in run.nodes if f"__node:={name}" in Path(f"/proc/{p}/cmdline").read_bytes().decode(
            errors="replace").split("\0"))
        signal_pid(pid, signal.SIGSTOP)
        time.sleep(seconds)
        signal_pid(pid, signal.SIGCONT)
    return act


def signal_pid(pid: int, sig: int) -> None:
    import os

    try:
        os.kill(pid, sig)
    except ProcessLookupError:
        pass


def _stop_until_tick(exe: str, after_s: float) -> Callable[[RigRun], None]:
    """SIGSTOP a node ``after_s`` after RUN, SIGCONT once the plant is at the injector's tick."""
    def act(run: RigRun) -> None:
        time.sleep(after_s)
        pid = run.pid_of(exe)
        signal_pid(pid, signal.SIGSTOP)
        try:
            _injected(run)
        finally:
            signal_pid(pid, signal.SIGCONT)
    return act


def _injected(run: RigRun) -> None:
    """The stray was sent (the injector, started with the rig, waited for RUN)."""
    done = run.injected()
    assert done.returncode == 0, done.stderr


SHORT = ("test.duration_s:=5.0",)    # a kill or a stop: the run ends when it lands
SHORT_HISTORY = "history_depth:=1000"  # the writers keep 1,000 ticks for a late reader
STRAY = ("test.duration_s:=4.0",)    # outlasts an injector that sends at RUN


@dataclass(frozen=True)
class Row:
    fault: str
    act: Callable[[RigRun], None]
    reason: str                      # in the one-line verdict
    exit_code: int | None = 1        # bringup's; None: bringup itself was killed
    post: tuple[str, ...] = SHORT
    inject: str | None = None        # the stray the injector sends, started with the rig
    args: tuple[str, ...] = ()       # more bringup arguments (before --post)


ROWS = [
    Row("kill -9 road_post", _signal("road_post", signal.SIGKILL), "road_post exited early (code -9)"),
    Row("kill -9 quarter_car_plant", _signal("quarter_car_plant", signal.SIGKILL),
        "quarter_car_plant exited early (code -9)"),
    Row("kill -9 aero_load", _signal("aero_load", signal.SIGKILL), "aero_load exited early (code -9)"),
    # The recorder's bag keeps what its complete chunks hold (one at least every flush period,
    # 0.5 s): killed at RUN on a loaded machine it had written none, and "readable" is then
    # an empty file. Killed a second into the run, its bag must read back up to that chunk.
    Row("kill -9 bag_logger", _signal("bag_logger", signal.SIGKILL, after_s=1.0), "bag_logger exited early (code -9)"),
    Row("SIGSTOP quarter_car_plant for 5 s", _stop_for("quarter_car_plant", 5.0),
        "from /quarter_car_plant"),  # the post, blocked on the plant, names it (not itself)
    # The posts wait on the plant, the plant on the loaders: the silent loader is named, not the
    # plant it holds up (the posts' timeout is the longer; it once fired first and blamed the plant).
    Row("SIGSTOP aero_load_rear of the 7-post rig for 4 s", _stop_node_for("aero_load_rear", 4.0),
        "of loader rear from /aero_load_rear", args=("--rig", "seven_post")),
    Row("SIGSTOP bag_logger for over its writers' history (recorder stall)", _stop_until_tick("bag_logger", after_s=0.3),
        "the recorder lost", post=("test.duration_s:=6.0", SHORT_HISTORY), inject="ticks:3000",
        args=("--plant", SHORT_HISTORY, "--aero", SHORT_HISTORY)),
    Row("kill -9 the supervisor (bringup)", lambda run: signal_pid(run.proc.pid, signal.SIGKILL),
        "INCOMPLETE: no supervisor ended this run", exit_code=None),
    Row("SIGSTOP the supervisor for 5 s", _stop_for(None, 5.0), "supervisor_stalled"),
    # Every process at once (a kill of the session's group): the recorder, stopped before the
    # supervisor's summary came, stored 'incomplete' beside bringup's ABORTED; it now waits for it.
    Row("SIGINT to bringup and every node at once", _signal_all(signal.SIGINT, after_s=0.5),
        "ABORTED: stopped by the operator (SIGINT)", exit_code=128 + signal.SIGINT),
    Row("SIGTERM the supervisor (operator stop)", lambda run: signal_pid(run.proc.pid, signal.SIGTERM),
        "ABORTED: stopped by the operator (SIGTERM)", exit_code=128 + signal.SIGTERM),
    Row("SIGHUP the supervisor (terminal closed)", lambda run: signal_pid(run.proc.pid, signal.SIGHUP),
        "ABORTED: stopped by the operator (SIGHUP)", exit_code=128 + signal.SIGHUP),
    # The supervisor refuses every stray plant tick itself (5, exact); the post's own count
    # reaches the summary through its rate-limited events and may be short of 5 when the run
    # ends within their period, so the row holds the supervisor's.
    Row("stray plant tick (plant_progress) with seq 10^12", _injected, "5 at /rig_supervisor", post=STRAY,
        inject="chassis_seq"),
    Row("stray post_state of another corner", _injected, "input rejected", post=STRAY, inject="post_corner"),
    Row("flood of post_state from the future", _injected, "input rejected", post=STRAY, inject="post_seq"),
    Row("air speed 1e300 and inf on air_speed", _injected, "input rejected", post=STRAY, inject="air_speed"),
    # A forged completion (the post's profile_complete and the plant at its plan's last tick,
    # from another process): it ended a 20 s run as complete at a tenth of it; the completion
    # is not believed while a writer that is not the run's is on the supervisor's inputs.
    Row("forged profile_complete and plant_progress at the planned tick", _injected, "FAULT forged_completion",
        post=("test.duration_s:=20.0",), inject="forged_completion"),
    # Strays only the recorder reads (corner_state): stored as they came, and the run fails
    # naming them (it passed with them in the bag; a huge seq was "lost 999,999,999,990,200").
    Row("stray corner_state repeating tick 0 (only the recorder reads it)", _injected, "stray messages",
        post=STRAY, inject="corner_repeat"),
    Row("stray corner_state with seq 10^15", _injected, "stray messages with this run's id that no rig node sent",
        post=STRAY, inject="corner_future"),
]


@pytest.mark.parametrize("row", ROWS, ids=[r.fault for r in ROWS])
def test_fault_ends_the_run_failed_with_its_reason_a_readable_bag_and_no_orphan(row: Row, tmp_path):
    bag = tmp_path / "bag"
    run = RigRun(bag, *row.args, post=row.post, inject=row.inject)
    try:
        run.wait_running()
        row.act(run)
        code = run.finish()
        left = run.left_running()
    finally:
        run.kill_all()
    assert not left, f"left running: {left}"
    if row.exit_code is None:  # the supervisor was killed: the bag says how the run ended
        summary = read_run_summary(bag)
        assert summary is not None and row.reason in summary.headline(), summary
        return
    line = run.verdict()
    assert code == row.exit_code, run.text()[-3000:]
    assert row.reason in line, line or run.text()[-3000:]
    assert "Traceback" not in run.text(), run.text()[-3000:]
    summary = read_run_summary(bag, recover=True)
    if summary is not None:   # what is stored is what was printed (or the line says what the bag holds)
        stored = summary.headline()
        assert not summary.passed and (line == f"[bringup] {stored}" or line.endswith(
            f"(the bag stores {stored}: its recorder stopped first)")), (line, stored)
    with BagReader(bag, recover=summary is None) as reader:  # strict if it was closed, else to its last chunk
        assert reader.message_count > 0
