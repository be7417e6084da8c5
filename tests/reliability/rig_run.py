"""A bring-up run as a process the test can poke: its nodes, its output, its verdict.

Started in a ROS domain of its own (support.rig.private_domain_env); the nodes are the
bring-up's direct children (``ros2 run`` execs), found through /proc; everything is
stopped by PID at the end, and the test can check that nothing was left behind.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from support.rig import private_domain_env

HERE = Path(__file__).resolve().parent
RUN_LINE = "all nodes up: RUN"


def children(pid: int) -> dict[int, str]:
    """{pid: executable name} of the direct children of ``pid``."""
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                cmd = Path(f"/proc/{entry}/cmdline").read_bytes().split(b"\0")
                exe = next((Path(c.decode()).name for c in cmd[1:3] if b"aero_rig_nodes/" in c), cmd[0].decode())
                out[int(entry)] = exe
        except (OSError, ValueError, IndexError):
            continue
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        return state != "Z"
    except OSError:
        return False


class RigRun:
    def __init__(self, bag: Path, *args: str, post: tuple[str, ...] = ("test.duration_s:=30.0",),
                 inject: str | None = None) -> None:
        """``inject``: start ``injector.py`` with this kind beside the rig now; it waits for RUN."""
        self.bag = bag
        self.env = private_domain_env()
        argv = ["ros2", "run", "aero_rig_nodes", "bringup", "--verbose", "--bag", str(bag), "--timeout", "120",
                *args, "--post", *post]
        self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     env=self.env, start_new_session=True)
        self.out: list[str] = []
        self.err: list[str] = []
        for stream, sink in ((self.proc.stdout, self.out), (self.proc.stderr, self.err)):
            threading.Thread(target=self._read, args=(stream, sink), daemon=True).start()
        self.nodes: dict[int, str] = {}
        self.injector = None if inject is None else subprocess.Popen(
            [sys.executable, str(HERE / "injector.py"), inject], env=self.env, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True, start_new_session=True)

    @staticmethod
    def _read(stream, sink: list[str]) -> None:
        for line in stream:
            sink.append(line)

    def wait_running(self, timeout_s: float = 90.0) -> None:
        end = time.monotonic() + timeout_s
        while not any(RUN_LINE in line for line in self.out + self.err):   # a phase line, on stderr
            if self.proc.poll() is not None or time.monotonic() > end:
                raise AssertionError(f"the run never started:\n{self.text()[-3000:]}")
            time.sleep(0.05)
        self.nodes = children(self.proc.pid)

    def pid_of(self, executable: str) -> int:
        return next(pid for pid, exe in self.nodes.items() if exe == executable)

    def signal_node(self, executable: str, sig: int) -> None:
        os.kill(self.pid_of(executable), sig)

    def injected(self, timeout_s: float = 60.0) -> subprocess.CompletedProcess:
        """The injector's end (it exits once it sent its strays)."""
        out, err = self.injector.communicate(timeout=timeout_s)
        return subprocess.CompletedProcess(self.injector.args, self.injector.returncode, out, err)

    def finish(self, timeout_s: float = 120.0) -> int:
        try:
            return self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.kill_all()
            raise

    def verdict(self) -> str:
        """The bring-up's last '[bringup] PASS/FAIL/ABORTED/INCOMPLETE: ...' line."""
        lines = [line.strip() for line in self.out + self.err
                 if line.startswith("[bringup] ") and line.split(" ", 2)[1].rstrip(":") in
                 ("PASS", "FAIL", "ABORTED", "INCOMPLETE")]
        return lines[-1] if lines else ""

    def text(self) -> str:
        return "".join(self.out) + "".join(self.err)

    def left_running(self, grace_s: float = 15.0) -> list[str]:
        """The nodes still alive ``grace_s`` after the run ended. Orphaned nodes (the supervisor
        killed) stop themselves after its heartbeat has been gone for their timeout (3 s), then
        flush and exit: on a machine loaded by two other test workers that took over 5 s once."""
        end = time.monotonic() + grace_s
        while time.monotonic() < end and any(alive(p) for p in self.nodes):
            time.sleep(0.05)
        return [f"{exe} ({pid})" for pid, exe in self.nodes.items() if alive(pid)]

    def kill_all(self) -> None:
        extra = [self.injector.pid] if self.injector is not None else []
        for pid in [self.proc.pid, *self.nodes, *extra]:
            for sig in (signal.SIGCONT, signal.SIGKILL):
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    break
