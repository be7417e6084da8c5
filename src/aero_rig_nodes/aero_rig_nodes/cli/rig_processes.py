"""The rig's node processes as bringup runs them: each node its own process (the executable
``ros2 run`` would start) with the run's parameters, its stderr relayed, early exits
noticed, all stopped together (SIGINT, then SIGKILL after a timeout), by PID; a real-time
node's loop statistics (its last line on stdout) kept for the verdict."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

__all__ = ["PACKAGE", "STOP_TIMEOUT_S", "NodeProcess", "executable_path", "start_nodes", "early_exits", "exit_text",
           "stop_node", "stop_nodes"]

PACKAGE = "aero_rig_nodes"
STOP_TIMEOUT_S = 15.0        # per node, after SIGINT, before SIGKILL


@dataclass
class NodeProcess:
    executable: str
    params: list[str] = field(default_factory=list)
    name: str = ""                  # the node name, when it is not the executable's
    proc: subprocess.Popen | None = None
    stopped_by_us: bool = False
    last_error: str | None = None   # the node's last 'error: ...' line on stderr
    realtime: dict | None = None    # its real-time loop's statistics (its last stdout line in real time)
    best_effort: bool = False       # a viewer's bridge: its exit is warned of, it does not end or fail the run
    warned: bool = False            # a best-effort node's exit, said once
    _relays: list = field(default_factory=list)

    def start(self, params_file: str, env: dict[str, str], show_info: bool = True) -> None:
        """Start the process; its stderr is passed through (its INFO/DEBUG log only with
        ``show_info``) and its error lines remembered."""
        # What `ros2 run` would exec (the command said is that line), without the CLI's own
        # Python start in between: a tenth of a node's start-up CPU, nine times a 7-post run.
        command = [executable_path(self.executable), *self.argv(params_file)[4:]]
        self.proc = subprocess.Popen(command, start_new_session=True, env=env, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, errors="replace")
        self._relays = [threading.Thread(target=target, args=args, daemon=True)
                        for target, args in ((self._relay, (show_info,)), (self._relay_stdout, ()))]
        for relay in self._relays:
            relay.start()

    def _relay_stdout(self) -> None:
        """Passed through; the real-time loop's statistics line is kept (``lifecycle``)."""
        for line in self.proc.stdout:
            if line.startswith('{"node"') and '"realtime"' in line:
                try:
                    self.realtime = json.loads(line)["realtime"]
                except (ValueError, KeyError, TypeError):
                    pass
            sys.stdout.write(line)
        sys.stdout.flush()

    def relayed(self, timeout_s: float = 1.0) -> None:
        """Wait until the relays have read what an exited process wrote."""
        for relay in self._relays:
            relay.join(timeout_s)

    def _relay(self, show_info: bool) -> None:
        for line in self.proc.stderr:
            if line.startswith("error:"):
                self.last_error = line.strip()
            if show_info or not line.startswith(("[INFO]", "[DEBUG]")):
                sys.stderr.write(line)
        sys.stderr.flush()

    @property
    def node_name(self) -> str:
        return self.name or self.executable

    def argv(self, params_file: str | None) -> list[str]:
        args = ["ros2", "run", PACKAGE, self.executable, "--ros-args"]
        if self.name and self.name != self.executable:
            args += ["-r", f"__node:={self.name}"]
        if params_file:
            args += ["--params-file", params_file]
        for p in self.params:
            args += ["-p", p]
        return args


def executable_path(executable: str) -> str:
    """The file ``ros2 run aero_rig_nodes <executable>`` runs: <prefix>/lib/aero_rig_nodes/<executable>."""
    from ament_index_python.packages import get_package_prefix

    return os.path.join(get_package_prefix(PACKAGE), "lib", PACKAGE, executable)


def start_nodes(nodes: list[NodeProcess], params_file: str, say=lambda _text: None, show_info: bool = True) -> None:
    """Start every node (``say`` gets each command line), supervised by this process."""
    from aero_rig_nodes.nodes.lifecycle import SUPERVISOR_PID_ENV

    env = dict(os.environ, **{SUPERVISOR_PID_ENV: str(os.getpid())})
    # A node's maths is small matrices on one thread; OpenBLAS's own worker threads would only
    # spin beside it (measured: 10 % of a 7-post run's CPU). The user's setting wins.
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    for node in nodes:
        say(" ".join(node.argv(params_file)))
        node.start(params_file, env, show_info)


def early_exits(nodes: list[NodeProcess], *, best_effort: bool = False) -> dict[str, int | None]:
    """The rig's nodes that exited before they were stopped (``best_effort``: the others instead)."""
    return {n.node_name: n.proc.returncode for n in nodes
            if n.proc is not None and n.best_effort == best_effort and not n.stopped_by_us
            and n.proc.poll() is not None}


def exit_text(nodes: list[NodeProcess], dead: dict[str, int | None], when: str) -> str:
    """'quarter_car_plant exited while starting (code 2: error: parameter ...)'."""
    by_name = {n.node_name: n for n in nodes}
    parts = []
    for name, code in dead.items():
        time.sleep(0.05)  # let the relay thread catch the last line
        err = by_name[name].last_error
        parts.append(f"{name} exited {when} (code {code}{': ' + err if err else ''})")
    return "; ".join(parts)


def stop_node(node: NodeProcess, timeout_s: float = STOP_TIMEOUT_S, spin=None) -> int | None:
    """SIGINT, wait (spinning ``spin`` meanwhile: the heartbeat goes on), SIGKILL after ``timeout_s``."""
    return stop_nodes([node], timeout_s, spin)[node.node_name]


def stop_nodes(nodes: list[NodeProcess], timeout_s: float = STOP_TIMEOUT_S, spin=None) -> dict[str, int | None]:
    """``stop_node`` for all at once: SIGINT to each, then one wait (each node's shutdown, its
    last messages acknowledged and its DDS participant gone, takes ~0.5 s: nine in a row were
    4-5 s of every run). Exit codes by node name (None: never started)."""
    from aero_rig_nodes.nodes.lifecycle import STACKS_SIGNAL  # the nodes register its stack dump
    from aero_rig_nodes.run.verdict import EXIT_WATCHDOG_SIGNAL

    running = [n for n in nodes if n.proc is not None and n.proc.poll() is None]
    for node in running:
        node.stopped_by_us = True
        os.kill(node.proc.pid, signal.SIGINT)
    end = time.monotonic() + timeout_s
    while any(n.proc.poll() is None for n in running) and time.monotonic() < end:
        if spin is not None:
            spin(0.05)
        else:
            time.sleep(0.05)
    hung = [node for node in running if node.proc.poll() is None]
    for node in hung:  # where it hangs, on its stderr (relayed), before it is killed
        print(f"[bringup] {node.node_name} did not stop within {timeout_s:g} s of SIGINT: its stacks, then SIGKILL",
              file=sys.stderr)
        os.kill(node.proc.pid, STACKS_SIGNAL)
    if hung:
        time.sleep(0.5)
    for node in running:
        if node.proc.poll() is None:
            os.kill(node.proc.pid, signal.SIGKILL)
        if node.proc.wait() == -EXIT_WATCHDOG_SIGNAL:
            print(f"[bringup] {node.node_name}: rclpy's teardown hung at exit, after its work ended; it left by "
                  "its exit watchdog (its stacks above)", file=sys.stderr)
    return {n.node_name: (None if n.proc is None else n.proc.returncode) for n in nodes}
