"""Follow message sequence numbers per stream and count what never arrived.

A stream is (topic, id): a tick topic per corner or loader (seq 0, 1, 2 ... from the
first tick), or ``rig_events`` per publishing node (its own event counter, whose
first events may predate the recorder: only gaps after the first one count). A tick
message that repeats a seq of its stream, or lies beyond the run's plan, is a stray
(``is_stray``): another writer with the run's id, counted apart, not as losses.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SeqTracker", "Stream"]


@dataclass
class Stream:
    first: int
    last: int
    missing: int = 0      # seqs skipped (never received)
    repeated: int = 0     # seqs at or below the last one seen

    def see(self, seq: int) -> None:
        if seq == self.last + 1:
            self.last = seq
        elif seq > self.last + 1:
            self.missing += seq - self.last - 1
            self.last = seq
        else:
            self.repeated += 1


# A real-time run's ticks past its plan while the stop travels: 100 s at 1 kHz is far beyond
# any stop seen (under 1 s, seconds on a loaded machine) and far below a forged seq.
REALTIME_OVERRUN_TICKS = 100_000


class SeqTracker:
    def __init__(self) -> None:
        self.streams: dict[tuple[str, object], Stream] = {}

    def see(self, topic: str, key: object, seq: int, *, from_zero: bool = True) -> None:
        stream = self.streams.get((topic, key))
        if stream is None:
            # A tick stream starts at seq 0: a later first seq means its head was lost.
            self.streams[(topic, key)] = Stream(seq, seq, missing=seq if from_zero else 0)
        else:
            stream.see(seq)

    def is_stray(self, topic: str, key: object, seq: int, ticks_planned: int = 0, *, realtime: bool = False) -> bool:
        """Whether a tick message cannot be the rig's: its seq at or below the last its stream
        had (one writer per stream counts up), or beyond the run's plan (``ticks_planned``, 0
        unknown). In lockstep one tick of slack; in real time the plant ticks on past the plan
        until the stop reaches it, so the bound is as long again as the plan (at least
        ``REALTIME_OVERRUN_TICKS``). Such a message is not followed: a stray with a huge seq is
        not a loss of everything below it."""
        stream = self.streams.get((topic, key))
        slack = max(ticks_planned, REALTIME_OVERRUN_TICKS) if realtime else 1
        if ticks_planned and seq > ticks_planned + slack:
            return True
        return stream is not None and seq <= stream.last

    def missing_by_topic(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for (topic, _), stream in self.streams.items():
            out[topic] = out.get(topic, 0) + stream.missing
        return out

    def last(self, topic: str, key: object | None = None) -> int | None:
        """Highest seq seen on ``topic`` (for one key, or over all of them)."""
        lasts = [s.last for (t, k), s in self.streams.items() if t == topic and (key is None or k == key)]
        return max(lasts) if lasts else None
