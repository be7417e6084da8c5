"""Timing for the rig nodes: lockstep input buffers and the soft real-time loop.

Lockstep (default): a node computes tick k only when it holds its inputs for tick k;
inputs wait in small bounded buffers keyed by tick index. Results are bit-identical
however fast the machine is.

Real time: ticks at wall-clock deadlines. These VMs stall now and then, so this is
soft real time: each tick is scheduled to an absolute deadline (no drift), the loop
sleeps in the executor until shortly before it and then spins on
``time.perf_counter()``; a tick that starts more than half a period late is a
deadline miss, and missed deadlines are skipped (counted, not made up). The garbage
collector is paused while the loop runs (it causes ms-scale pauses).
"""
from __future__ import annotations

import gc
import time
from dataclasses import dataclass, field
from typing import Callable, Generic, Sequence, TypeVar

import numpy as np
from rclpy.executors import ExternalShutdownException

T = TypeVar("T")


class TickBuffer(Generic[T]):
    """Values keyed by tick index inside the window [start, start + capacity).

    ``start`` is the next tick the consumer will take. A value for a tick already
    taken (a duplicate, a late message) or beyond the window (a stray seq far ahead)
    is refused, never stored: in lockstep the consumer only ever needs the next few
    ticks, and storing a stray would evict a real one (a flood of future seqs would
    wedge the run).
    """

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.start = 0
        self._items: dict[int, T] = {}
        self.latest_seq = -1

    def put(self, seq: int, value: T) -> str | None:
        """Store the value; None if stored, else why it was refused."""
        why = self.refusal(seq)
        if why is None:
            self._items[seq] = value
            self.latest_seq = max(self.latest_seq, seq)
        return why

    def refusal(self, seq: int) -> str | None:
        """Why a value for ``seq`` would be refused (None: it would be stored)."""
        if seq < self.start:
            return f"seq {seq} is already used (next needed: {self.start})"
        if seq >= self.start + self.capacity:
            return f"seq {seq} is beyond the window (next needed {self.start}, window {self.capacity})"
        if seq in self._items:
            return f"seq {seq} came twice"
        return None

    def make_room(self, seq: int) -> None:
        """Real time: slide the window so ``seq`` fits; the ticks it passes were never taken in
        time (the consumer holds the newest input) and are dropped."""
        if seq >= self.start + self.capacity:
            self.discard_before(seq - self.capacity + 1)

    def pop(self, seq: int) -> T | None:
        value = self._items.pop(seq, None)
        self.start = max(self.start, seq + 1)
        return value

    def has(self, seq: int) -> bool:
        return seq in self._items

    def discard_before(self, seq: int) -> None:
        for old in [s for s in self._items if s < seq]:
            del self._items[old]
        self.start = max(self.start, seq)


@dataclass
class LoopStats:
    """Wall-clock statistics of a real-time loop, reported at the end of a run."""

    period_s: float
    starts: list[float] = field(default_factory=list)
    misses: int = 0
    skipped: int = 0

    def summary(self) -> dict[str, float]:
        t = np.asarray(self.starts)
        periods = np.diff(t) if t.size > 1 else np.array([np.nan])
        return {
            "ticks": int(t.size),
            "achieved_rate_hz": float((t.size - 1) / (t[-1] - t[0])) if t.size > 1 else float("nan"),
            "period_p50_ms": float(np.percentile(periods, 50) * 1e3),
            "period_p99_ms": float(np.percentile(periods, 99) * 1e3),
            "period_max_ms": float(np.max(periods) * 1e3),
            "deadline_miss_fraction": self.misses / max(1, t.size),
            "skipped_deadlines": self.skipped,
        }


def spin_realtime(executor, period_s: float, ticks: Sequence[Callable[[], None]],
                  keep_going: Callable[[], bool], spin_margin_s: float = 2e-4) -> LoopStats:
    """Run `ticks` in order at each deadline, serving the executor in between."""
    stats = LoopStats(period_s)
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        deadline = time.perf_counter() + period_s
        while keep_going():
            remaining = deadline - time.perf_counter()
            if remaining > spin_margin_s:
                executor.spin_once(timeout_sec=remaining - spin_margin_s)
                continue
            while time.perf_counter() < deadline:
                pass
            start = time.perf_counter()
            stats.starts.append(start)
            for tick in ticks:
                tick()
            late = start - deadline
            if late > 0.5 * period_s:
                stats.misses += 1
            deadline += period_s
            behind = int((time.perf_counter() - deadline) // period_s)
            if behind > 0:  # skip deadlines we can no longer meet
                stats.skipped += behind
                deadline += behind * period_s
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # SIGINT/SIGTERM ends the run; the statistics so far are the result
    finally:
        if gc_was_enabled:
            gc.enable()
    return stats
