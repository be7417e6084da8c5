"""Start rig processes for tests and make sure none outlives its test.

Every process is started in its own session (process group), remembered by PID and
stopped by PID: SIGINT, then SIGTERM, then SIGKILL. Fast DDS leaves shared-memory
files in /dev/shm when a process is killed; `clean_stale_shm` removes the ones created
during the test that no live process still maps.
"""
from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

SHM = Path("/dev/shm")


def _fastdds_shm() -> set[str]:
    try:
        return {p.name for p in SHM.iterdir() if "fastrtps" in p.name or "fastdds" in p.name}
    except OSError:
        return set()


def _mapped_shm() -> set[str]:
    """Names of /dev/shm files any live process maps or holds open."""
    used: set[str] = set()
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/maps") as maps:
                used.update(line.rsplit("/", 1)[-1].strip() for line in maps if "/dev/shm/" in line)
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith("/dev/shm/"):
                    used.add(target[len("/dev/shm/"):])
        except OSError:
            continue
    return used


class ProcessGroup:
    """The processes one test started."""

    def __init__(self) -> None:
        self.procs: list[subprocess.Popen] = []
        self._shm_before = _fastdds_shm()

    def start(self, argv: list[str], **kwargs) -> subprocess.Popen:
        kwargs.setdefault("stdout", subprocess.PIPE)
        kwargs.setdefault("stderr", subprocess.PIPE)
        kwargs.setdefault("text", True)
        proc = subprocess.Popen(argv, start_new_session=True, **kwargs)
        self.procs.append(proc)
        return proc

    @staticmethod
    def stop(proc: subprocess.Popen, sig: int = signal.SIGINT, timeout_s: float = 10.0) -> int:
        """Send `sig`, escalate to SIGTERM/SIGKILL if needed; return the exit code."""
        for step in (sig, signal.SIGTERM, signal.SIGKILL):
            if proc.poll() is not None:
                break
            try:
                os.kill(proc.pid, step)
            except ProcessLookupError:
                break
            try:
                proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                continue
        return proc.wait(timeout=timeout_s)

    def close(self) -> None:
        for proc in self.procs:
            self.stop(proc, signal.SIGTERM, timeout_s=5.0)
            for stream in (proc.stdout, proc.stderr):
                if stream:
                    stream.close()
        self.clean_stale_shm()

    def clean_stale_shm(self) -> None:
        new = _fastdds_shm() - self._shm_before
        if not new:
            return
        used = _mapped_shm()
        for name in new - used:
            try:
                (SHM / name).unlink()
            except OSError:
                pass


def wait_for(condition, timeout_s: float, poll_s: float = 0.05) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(poll_s)
    return condition()


def wait_for_node(context, name: str, timeout_s: float = 30.0) -> bool:
    """True once a node called `name` is on the DDS graph (seen from `context`)."""
    import rclpy

    node = rclpy.create_node(f"watch_{name}_{os.getpid()}", context=context)
    try:
        return wait_for(lambda: name in {n for n, _ in node.get_node_names_and_namespaces()}, timeout_s, 0.1)
    finally:
        node.destroy_node()
