"""Errors raised by the bag layer.

One module per subpackage (docs/architecture.md): callers catch ``BagError`` for anything
from here; command-line entry points print ``str(err)`` as one line and exit 2.
Every message starts with the file or folder it is about, then says the problem
and, where there is one, what to do about it.
"""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "BagError", "BagNotFoundError", "BagMetadataError", "BagEmptyError",
    "BagTruncatedError", "BagCorruptError", "BagTopicError", "BagTypeError",
    "BagWriteError", "BagRecoveryError",
]


class BagError(Exception):
    """Base class of every error raised by ``aero_rig_nodes.bagio``.

    ``path`` is the bag folder or storage file concerned (None only for an argument
    that names no file, e.g. a malformed type name); ``problem`` is the bare text.
    """

    def __init__(self, path: str | Path | None, problem: str) -> None:
        self.path = Path(path) if path is not None else None
        self.problem = " ".join(problem.split())  # always one line (YAML errors span several)
        super().__init__(f"{self.path}: {self.problem}" if self.path is not None else self.problem)


class BagNotFoundError(BagError):
    """The path does not exist or is not a bag folder."""


class BagMetadataError(BagError):
    """metadata.yaml is missing, unreadable, or disagrees with the storage (stale)."""


class BagEmptyError(BagError):
    """A storage file holds no bytes at all."""


class BagTruncatedError(BagError):
    """A storage file ends early: the writer was killed, or the file was cut.

    The message says how to read what is complete (``recover=True``).
    """


class BagCorruptError(BagError):
    """A storage file is not valid MCAP or holds data that does not decode."""


class BagTopicError(BagError):
    """A topic asked for is not in the bag; the message lists the topics that are."""


class BagTypeError(BagError):
    """A message type is unknown or two connections disagree on a topic's type."""


class BagWriteError(BagError):
    """A bag cannot be created or written (folder exists, unknown topic, I/O error)."""


class BagRecoveryError(BagError):
    """Nothing could be recovered from an interrupted recording."""
