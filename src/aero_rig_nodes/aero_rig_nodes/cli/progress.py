"""Feedback on the rig's long commands: one line per phase and a progress bar, on stderr.

The rule every command follows: on a terminal, ``[prog  12.3 s] phase`` lines and a tqdm
bar while a phase counts something (ticks, cases, fits); ``--quiet``: none of it; not on a
terminal (a pipe, a log file, CI): nothing but errors, unless ``--verbose`` asks for the
phase lines in the log (never a bar there: a bar is for eyes, its carriage returns garble a
log). Results (a verdict, a report's path, a summary) are the command's own output, not
progress, and are printed whatever these say.
"""
from __future__ import annotations

import argparse
import io
import os
import sys
import time
from typing import TextIO

__all__ = ["Progress", "add_progress_arguments"]


def add_progress_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quiet", action="store_true", help="no progress lines or bars")
    parser.add_argument("--verbose", action="store_true",
                        help="progress lines even when not on a terminal (for logs); no bars there")


class _Bar:
    """A tqdm bar (on a terminal) or nothing; ``update(n)`` adds, ``to(n)`` sets the count."""

    def __init__(self, bar) -> None:
        self._bar, self.n = bar, 0

    def update(self, n: int = 1) -> None:
        self.to(self.n + n)

    def to(self, n: int) -> None:
        if self._bar is not None and n > self.n:
            self._bar.update(n - self.n)
        self.n = max(self.n, n)

    def set_total(self, total: int) -> None:
        if self._bar is not None and self._bar.total != total:
            self._bar.total = total
            self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> "_Bar":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Progress:
    """``phase(text)`` lines and ``bar(text, total, unit)`` bars for command ``prog``."""

    def __init__(self, prog: str, *, quiet: bool = False, verbose: bool = False,
                 stream: TextIO | None = None) -> None:
        self.prog, self.stream = prog, stream if stream is not None else sys.stderr
        tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.lines = not quiet and (tty or verbose)
        self.bars = not quiet and tty
        self._t0 = time.monotonic()

    @classmethod
    def from_args(cls, prog: str, args: argparse.Namespace) -> "Progress":
        return cls(prog, quiet=getattr(args, "quiet", False), verbose=getattr(args, "verbose", False))

    def phase(self, text: str) -> None:
        if self.lines:
            print(f"[{self.prog} {time.monotonic() - self._t0:6.1f} s] {text}", file=self.stream, flush=True)

    __call__ = phase   # a Progress is also the ``progress(msg)`` callback the analysis takes

    def bar(self, text: str, total: int | None = None, unit: str = "it") -> _Bar:
        """A bar for one phase (its line first); nothing but the count when bars are off."""
        self.phase(text)
        if not self.bars:
            return _Bar(None)
        from tqdm import tqdm

        # A terminal that reports no size (a fresh pty, some consoles) makes tqdm hide its bar
        # (0 rows, 0 columns): give it 80 x 24 there.
        sized = _columns(self.stream) > 0
        return _Bar(tqdm(total=total, unit=unit, file=self.stream, dynamic_ncols=sized, ncols=None if sized else 80,
                         nrows=None if sized else 24, leave=False, desc=f"[{self.prog}]"))


def _columns(stream) -> int:
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError, io.UnsupportedOperation):
        return 0
