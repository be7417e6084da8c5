"""Benchmark (not a test): how soon a killed supervisor's nodes are gone.

Prints figures only; timing is never asserted (shared, noisy machine).

    ./rig python tests/bench/bench_orphan_exit.py [--rig quarter_car|seven_post] [--repeat 3]

Brings the rig up as processes (bringup, its own ROS domain), lets it run a second, SIGKILLs
bringup, and times each node's process until it is gone (the kernel's SIGTERM for the parent's
death, then the node's own stop: its last messages, the bag closed, the process ended).
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent), str(HERE.parent / "reliability")]

from rig_run import RigRun, alive  # noqa: E402  (the fault matrix's harness)


def node_name(pid: int, executable: str) -> str:
    argv = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    named = [a.split(":=", 1)[1] for a in argv if a.startswith("__node:=")]
    return named[0] if named else executable


def once(rig: str) -> dict[str, float]:
    run = RigRun(Path(tempfile.mkdtemp()) / "bag", "--rig", rig, post=("test.duration_s:=30.0",))
    try:
        run.wait_running()
        time.sleep(1.0)
        names = {pid: node_name(pid, exe) for pid, exe in run.nodes.items()}
        t0 = time.monotonic()
        os.kill(run.proc.pid, signal.SIGKILL)
        gone: dict[str, float] = {}
        while len(gone) < len(names) and time.monotonic() - t0 < 20:
            for pid, name in names.items():
                if name not in gone and not alive(pid):
                    gone[name] = time.monotonic() - t0
            time.sleep(0.01)
        return {name: gone.get(name, float("nan")) for name in names.values()}
    finally:
        run.kill_all()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rig", default="seven_post", choices=["quarter_car", "seven_post"])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    runs = [once(args.rig) for _ in range(args.repeat)]
    print(f"{args.rig}: seconds from SIGKILL of bringup until each node's process is gone, {args.repeat} runs")
    for name in runs[0]:
        print(f"  {name:16s} " + "  ".join(f"{r[name]:5.2f}" for r in runs))
    print(f"  {'last node':16s} " + "  ".join(f"{max(r.values()):5.2f}" for r in runs))


if __name__ == "__main__":
    main()
