"""main() of every rig executable: start, spin, stop cleanly, say why in the exit code.

* Exit codes: 0 after SIGINT/SIGTERM/SIGHUP or a normal finish; 2 for a bad parameter
  or file (one line on stderr naming it, no traceback); the node's own ``exit_code``
  when it stopped itself (1: its supervisor was lost); 1 for anything unexpected.
* Signals are the node's, not rclpy's: a signal asks the node to stop; it leaves the
  spin loop, then ``RigNode.shutdown`` lets its last messages reach their readers
  and the bag logger closes its bag, all while the context is still valid (rclpy's
  own handlers shut the context at once: callbacks then die with RCLError
  tracebacks and the last messages are lost).
* After a good stop, rclpy's teardown runs under an exit watchdog (SIGALRM, below): a
  teardown that hangs in C cannot keep a finished node alive until bringup kills it.
* Started by the rig supervisor (``AERO_RIG_SUPERVISOR_PID`` set), the node asks the
  kernel for SIGTERM when its parent dies (PR_SET_PDEATHSIG): a killed supervisor
  leaves no orphans.
"""
from __future__ import annotations

import ctypes
import faulthandler
import json
import os
import signal
import sys
from typing import Callable, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from aero_rig_nodes.nodes.common import NodeConfigError
from aero_rig_nodes.run.verdict import EXIT_WATCHDOG_SIGNAL

__all__ = ["run_node", "make_executor", "spin_until_stopped", "check_node_parameters", "SUPERVISOR_PID_ENV",
           "STACKS_SIGNAL"]

SUPERVISOR_PID_ENV = "AERO_RIG_SUPERVISOR_PID"
_PR_SET_PDEATHSIG = 1
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
# SIGUSR1: every thread's Python stack on stderr. The supervisor sends it to a node that did
# not stop within its timeout, before it kills it, so the run's output says where it hung.
STACKS_SIGNAL = signal.SIGUSR1


def make_executor(context=None):
    """EventsExecutor: the fastest executor for these loops (shared/ros2_on_pip.md)."""
    from rclpy.experimental import EventsExecutor

    return EventsExecutor(context=context)


def spin_until_stopped(executor, node, poll_s: float = 0.2) -> None:
    """Spin until the node is asked to stop or the context shuts down.

    Jazzy's EventsExecutor.spin() does not wake for a signal, so we spin in bounded
    windows (still in C++ between events) and check in between. 0.2 s: a window of 50 ms cost a
    7-post run about 2 CPU-s more (each window's set-up in the executor), for 0.15 s sooner out.
    """
    from rclpy.task import Future

    never = Future()
    while rclpy.ok(context=node.context) and not getattr(node, "stop_requested", False):
        executor.spin_until_future_complete(never, timeout_sec=poll_s)


def _run_realtime(node: Node, executor) -> None:
    """Tick the node at wall-clock deadlines until it stops; print the loop statistics."""
    from aero_rig_nodes.nodes.timing import spin_realtime

    period = 1.0 / node.settings["rate_hz"]
    stats = spin_realtime(executor, period, [node.realtime_tick],
                          lambda: rclpy.ok(context=node.context) and not node.stop_requested)
    summary = stats.summary()
    summary["stale_inputs"] = getattr(node, "stale_inputs", 0)
    print(json.dumps({"node": node.get_name(), "realtime": summary}), flush=True)


def _die_with_supervisor() -> str | None:
    """Ask for SIGTERM when the parent (the supervisor) dies; an error line if it is gone."""
    pid = os.environ.get(SUPERVISOR_PID_ENV)
    if not pid:
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    except (OSError, AttributeError):
        pass  # not Linux: the heartbeat watchdog still stops the node
    if os.getppid() != int(pid):
        return f"the rig supervisor (pid {pid}) is gone; not starting"
    return None


def check_node_parameters(node: Node, args: Sequence[str]) -> None:
    """Every override the node got (command line, params files, in-process) means something."""
    from aero_rig_nodes.nodes.param_check import Override, check_overrides, overrides_from_args
    from aero_rig_nodes.nodes.registry import physics_sections, rig_parameter_names

    declared = {name: p.value for name, p in node._parameters.items()}
    given = overrides_from_args(args, node.get_name())
    from_args = {o.name for o in given}
    # In-process overrides (parameter_overrides=...) are shared settings: any rig name will do.
    given += [Override(name, p.value, "parameter_overrides", shared=True)
              for name, p in node._parameter_overrides.items() if name not in from_args]
    check_overrides(given, declared, rig_parameter_names(), physics_sections())
    if hasattr(node, "freeze_parameters"):
        node.freeze_parameters()


def _init_rclpy(argv: list[str]) -> bool:
    """rclpy.init with the node's arguments; False (said on stderr) if they are malformed.

    Files and NAME:=VALUE syntax are checked first: rcl would refuse them with a traceback."""
    from aero_rig_nodes.nodes.param_check import overrides_from_args

    try:
        overrides_from_args(argv, "")
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except (NodeConfigError, RCLError) as err:
        print(f"error: {' '.join(str(err).split())}", file=sys.stderr)
        return False
    return True


def _spin(node: Node) -> int:
    """Spin until stopped (on the wall clock's ticks in real time), shut down, the exit code."""
    executor = make_executor()
    executor.add_node(node)
    try:
        if node.settings.get("timing") == "realtime" and hasattr(node, "realtime_tick"):
            _run_realtime(node, executor)
        else:
            spin_until_stopped(executor, node)
        if hasattr(node, "shutdown"):
            node.shutdown(executor)
    finally:
        # The node leaves the executor before rclpy destroys it (as the in-process graph does):
        # a node still in an EventsExecutor is "in use", and destroy_node waited on it for good,
        # in C++ with the GIL held, so no timeout in Python could end it (aero_load_fr, killed
        # by bringup 15 s after SIGINT, its stack in destroy_when_not_in_use).
        executor.remove_node(node)
        executor.shutdown()
    return int(getattr(node, "exit_code", 0))


def run_node(factory: Callable[[], Node], args: Sequence[str] | None = None,
             help_text: Callable[[], str] | None = None) -> int:
    """Build the node, spin it until a signal or its own stop, shut it down cleanly.

    With ``--help`` before ``--ros-args`` it prints ``help_text()`` (``node_help``) and exits 0
    instead: no rclpy, no node. It owns the process (an executable's main): its signal handlers,
    and after a good stop the exit watchdog, which ends the process ``EXIT_WATCHDOG_S`` later."""
    argv = list(sys.argv if args is None else args)
    if help_text is not None:
        from aero_rig_nodes.nodes.node_help import wants_help

        if wants_help(argv):
            sys.stdout.write(help_text())
            return 0
    problem = _die_with_supervisor()
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return 1
    stop = {"signal": None}
    node = None

    def on_signal(signum, _frame) -> None:
        stop["signal"] = signal.Signals(signum).name
        if node is not None and hasattr(node, "request_stop"):
            node.request_stop(stop["signal"])
        elif node is None:
            raise KeyboardInterrupt  # still constructing: give up at once

    if not _init_rclpy(argv):
        return 2
    faulthandler.register(STACKS_SIGNAL, all_threads=True)
    for sig in _STOP_SIGNALS:
        signal.signal(sig, on_signal)
    code = 0
    try:
        node = factory()
        check_node_parameters(node, argv)
        if stop["signal"] and hasattr(node, "request_stop"):
            node.request_stop(stop["signal"])
        code = _spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except (NodeConfigError, InvalidParameterValueException, ParameterException, ValueError) as err:
        if not stop["signal"]:  # else a signal landed while the node was being built
            print(f"error: {err}", file=sys.stderr)
            code = 2
    finally:
        if node is not None:
            _arm_exit_watchdog(node)
            node.destroy_node()
        rclpy.try_shutdown()
    if args is None:
        _leave_now(code)
    return code


def _leave_now(code: int) -> None:
    """End the process as soon as its work is out (outputs flushed, bag closed, rclpy down),
    without the interpreter's finalisation: tearing down numpy, scipy and rclpy's modules took
    0.1-0.3 CPU-s a node, on two cores most of the second in which a killed supervisor's nine
    nodes must be gone (1.3 s, now 0.6 s), and a part of every run's stop. Only for the
    process's own main (``args`` None): a caller in Python keeps its interpreter."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


# rclpy's teardown at exit (destroy_node, then the context) once in a few hundred exits blocked
# for good on a loaded machine, in C++ with the GIL held (in destroy_when_not_in_use of the node,
# later of a service), after the node had stopped and its outputs were out. No Python timeout
# can end a call that holds the GIL, so the watchdog is the kernel's: a SIGALRM whose handler is
# faulthandler's (every thread's stack on stderr, no GIL needed), chained to the default action,
# which ends the process. The supervisor reads that exit (-SIGALRM) as "left without rclpy's
# teardown, the work done" (run.verdict); the next run on the domain waits out the DDS lease of
# the participant left behind, as after a crash (cli.run_station.other_rig).
EXIT_WATCHDOG_S = 5.0


def _arm_exit_watchdog(node: Node, seconds: float = EXIT_WATCHDOG_S) -> None:
    """From here to the process's end, at most ``seconds``: only for a node whose work ended well
    (any other exit code is a failure anyway, and bringup's own SIGKILL says so)."""
    if int(getattr(node, "exit_code", 0)) != 0:
        return
    faulthandler.register(EXIT_WATCHDOG_SIGNAL, all_threads=True, chain=True)
    signal.setitimer(signal.ITIMER_REAL, seconds)
