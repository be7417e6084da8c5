"""The verdict of a run, from its summary: pass only if it did what was asked.

A run passes when every planned tick ran, nothing tripped or faulted, no input was
rejected, no node left early or stopped badly and the recorder lost nothing. Anything
else fails, and the reason is the first cause in this order (one line; what, where,
when): operator abort, trip, fault, rejected input, strays, early exit, recorder loss,
real time not kept (a node's deadline misses or stale inputs beyond the run's limits,
``realtime_limits``), ticks missing, bad exit code. A node that stopped well but whose rclpy teardown hung at exit
leaves by its exit watchdog's SIGALRM (nodes.lifecycle): that exit is noted, not failed, as
its work (outputs out, bag closed) was done before the watchdog was armed. Warnings (a VM
stall in lockstep, slow start-up) are counted,
they do not fail a run: lockstep results do not depend on wall-clock time.
"""
from __future__ import annotations

import signal

from .summary import RunSummary

__all__ = ["decide", "EXIT_PASS", "EXIT_FAIL", "EXIT_USAGE", "exit_code", "EXIT_WATCHDOG_SIGNAL"]

EXIT_PASS, EXIT_FAIL, EXIT_USAGE = 0, 1, 2
EXIT_WATCHDOG_SIGNAL = signal.SIGALRM  # a node's exit watchdog: armed only after its work ended well


def decide(summary: RunSummary, *, aborted_by: str | None = None,
           early_exits: dict[str, int | None] | None = None) -> RunSummary:
    """Set ``summary.verdict`` and ``summary.reason``; returns the same object.

    ``aborted_by``: the signal or reason the operator stopped the run with;
    ``early_exits``: nodes that ended before the supervisor stopped them (exit codes).
    """
    verdict, reason = _judge(summary, aborted_by, early_exits or {})
    summary.verdict, summary.reason = verdict, reason
    return summary


def exit_code(summary: RunSummary, signal_number: int | None = None) -> int:
    """Process exit code for a verdict: 0 pass, 128 + signal if aborted by one, else 1."""
    if summary.passed:
        return EXIT_PASS
    if summary.verdict == "aborted" and signal_number:
        return 128 + signal_number
    return EXIT_FAIL


def _progress(s: RunSummary) -> str:
    planned = "?" if s.ticks_planned is None else f"{s.ticks_planned:,}"
    return f"{s.ticks_completed:,} of {planned} ticks"


def _more(n: int) -> str:
    return f" (+{n} more)" if n > 0 else ""


def _judge(s: RunSummary, aborted_by: str | None, early: dict[str, int | None]) -> tuple[str, str]:
    if aborted_by:
        return "aborted", f"stopped by the operator ({aborted_by}) after {_progress(s)}"
    if s.trips:
        hold = f"; {s.hold_ticks:,} post ticks in HOLD" if s.hold_ticks else ""
        return "fail", s.trips[0].line() + _more(len(s.trips) - 1) + hold
    if s.faults:
        return "fail", s.faults[0].line() + _more(len(s.faults) - 1)
    rejected = {k: v for k, v in {**_sum(s.rejected_inputs), **_sum(s.foreign_messages, "foreign")}.items() if v}
    if rejected:
        return "fail", "input rejected: " + ", ".join(f"{n:,} at {node}" for node, n in rejected.items())
    strays = {t: n for t, n in s.strays.items() if n}
    if strays:
        return "fail", ("stray messages with this run's id that no rig node sent (a second writer on the rig's "
                        "topics; in the bag as they came): " + ", ".join(f"{t} {n:,}" for t, n in strays.items()))
    if early:
        return "fail", ", ".join(f"{node} exited early (code {code})" for node, code in early.items())
    lost = {t: n for t, n in s.drops.items() if n}
    if lost:
        return "fail", (f"the recorder lost {sum(lost.values()):,} messages ("
                        + ", ".join(f"{t} {n:,}" for t, n in lost.items()) + ")")
    late = _realtime_breaches(s)
    if late:
        return "fail", "real time not kept: " + "; ".join(late)
    if s.ticks_planned is None:
        return "fail", f"no test plan was announced; {s.ticks_completed:,} ticks ran"
    if s.ticks_completed < s.ticks_planned:
        return "fail", f"only {_progress(s)} ran"
    bad = {node: code for node, code in s.exit_codes.items() if code not in (0, -EXIT_WATCHDOG_SIGNAL)}
    if bad:
        return "fail", ", ".join(f"{node} stopped with exit code {code}" for node, code in bad.items())
    warned = sum(s.warnings.values())
    notes = [f"{warned} warning(s)"] if warned else []
    unfinished = [node for node, code in s.exit_codes.items() if code == -EXIT_WATCHDOG_SIGNAL]
    if unfinished:
        notes.append(f"{', '.join(unfinished)} left without rclpy's teardown at exit")
    if s.parameter_changes:
        notes.append(f"{len(s.parameter_changes)} parameter change(s) while running")
    if s.saturated_ticks:
        notes.append(f"{s.saturated_ticks:,} post ticks at an actuator limit")
    if s.foreign_writers:   # e.g. a second rig's supervisor, refused on this domain: noted, as what it sent was
        notes.append(f"{len(s.foreign_writers)} writer(s) not of the run seen on its inputs")   # judged on its own
    if s.realtime:
        node, stats = max(s.realtime.items(), key=lambda kv: float(kv[1].get("deadline_miss_fraction", 0.0)))
        notes.append(f"real time: at most {100 * float(stats.get('deadline_miss_fraction', 0.0)):.2g} % of "
                     f"deadlines missed, at {node}")
    tail = f" ({', '.join(notes)})" if notes else ""
    return "pass", f"{_progress(s)}, no trip, no fault, nothing lost{tail}"


def _realtime_breaches(s: RunSummary) -> list[str]:
    """'/car_plant missed 41.0 % of its deadlines (limit 1 %)': every node over a limit."""
    out = []
    miss_limit = s.realtime_limits.get("deadline_miss_fraction")
    stale_limit = s.realtime_limits.get("stale_input_fraction")
    for node, stats in s.realtime.items():
        ticks = max(1, int(stats.get("ticks", 0)))
        misses = float(stats.get("deadline_miss_fraction", 0.0))
        stale = int(stats.get("stale_inputs", 0))
        said = []
        if miss_limit is not None and misses > miss_limit:
            said.append(f"missed {100 * misses:.1f} % of its deadlines (limit {100 * miss_limit:g} %)")
        if stale_limit is not None and stale / ticks > stale_limit:
            said.append(f"ran {stale:,} of {ticks:,} ticks ({100 * stale / ticks:.1f} %) on stale inputs "
                        f"(limit {100 * stale_limit:g} %)")
        if said:
            out.append(f"{node} " + ", ".join(said))
    return out


def _sum(counts: dict[str, int], tag: str = "") -> dict[str, int]:
    return {(f"{node} [{tag}]" if tag else node): n for node, n in counts.items()}
