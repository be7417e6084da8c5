"""Feedback on long commands (``cli.progress``): phase lines and a bar on a terminal, none
with ``--quiet``, nothing but errors and the result when not on a terminal.

The terminal is a real pseudo-terminal: ``bringup`` runs a short rig test with its output
on a pty, on pipes, and on a pty with ``--quiet``; the verdict is there every time.
"""
from __future__ import annotations

import io
import os
import pty
import re
import select
import subprocess

import pytest

from aero_rig_nodes.cli.progress import Progress

from support.rig import private_domain_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]
RUN = ["ros2", "run", "aero_rig_nodes", "bringup", "--test", "heave sine amplitude_m=0.001 frequency_hz=2 taper_s=0 duration_s=1"]


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_on_a_terminal_quiet_and_in_a_pipe():
    tty, pipe, quiet, log = _Terminal(), io.StringIO(), _Terminal(), io.StringIO()
    for stream, kw in ((tty, {}), (pipe, {}), (quiet, {"quiet": True}), (log, {"verbose": True})):
        progress = Progress("rig", stream=stream, **kw)
        progress.phase("reading the bag")
        with progress.bar("running", total=50, unit="tick") as bar:
            for _ in range(50):
                bar.update()
            assert bar.n == 50
    assert "] reading the bag" in tty.getvalue() and "/50 [" in tty.getvalue()   # the line and the bar
    assert pipe.getvalue() == "" and quiet.getvalue() == ""
    lines = log.getvalue().splitlines()
    assert [ln.split("] ", 1)[1] for ln in lines] == ["reading the bag", "running"] and "\r" not in log.getvalue()


def _on_pty(argv: list[str], env: dict) -> tuple[int, str]:
    """Run with stdout and stderr on a new pseudo-terminal; (exit code, everything it wrote)."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(argv, stdout=slave, stderr=slave, stdin=subprocess.DEVNULL, env=env,
                            start_new_session=True)
    os.close(slave)
    chunks = []
    try:
        while True:
            ready, _, _ = select.select([master], [], [], 120)
            if not ready:
                break
            try:
                data = os.read(master, 65536)
            except OSError:          # EIO: the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        code = proc.wait(timeout=120)
    finally:
        os.close(master)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return code, b"".join(chunks).decode(errors="replace")


def test_bringup_on_a_terminal_shows_its_phases_and_a_tick_bar():
    code, out = _on_pty(RUN, private_domain_env())
    assert code == 0, out[-3000:]
    assert "] all nodes up: RUN" in out and "[bringup] PASS: 1,000 of 1,000 ticks" in out
    assert re.search(r"\d+/1000 \[", out), out[-2000:]      # the tick bar: n/total [elapsed<left, rate]
    assert "[INFO]" in out                  # the nodes' log comes with the phases


def test_bringup_quiet_on_a_terminal_and_in_a_pipe_says_the_verdict_only():
    code, quiet = _on_pty([*RUN, "--quiet"], private_domain_env())
    assert code == 0, quiet[-3000:]
    piped = subprocess.run(RUN, capture_output=True, text=True, timeout=180, env=private_domain_env())
    assert piped.returncode == 0, piped.stderr[-3000:]
    for out in (quiet, piped.stdout + piped.stderr):
        assert "[bringup] PASS: 1,000 of 1,000 ticks" in out
        assert "all nodes up" not in out and "[INFO]" not in out and "tick/s" not in out
