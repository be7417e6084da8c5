"""Errors raised by the analysis layer.

One module per subpackage (docs/architecture.md): callers catch ``AnalysisError`` for anything
from here; command-line entry points print ``str(err)`` as one line and exit 2.
Messages name the data (file or bag) they are about when there is one, then the
problem. They are ``ValueError`` subclasses because every one of them is a value
(a record, a window, a setting) that cannot give a trustworthy number.
"""

from __future__ import annotations

__all__ = ["AnalysisError", "InsufficientDataError", "BagDataError"]


class AnalysisError(ValueError):
    """Base class of every error raised by ``aero_rig_nodes.analysis``."""


class InsufficientDataError(AnalysisError):
    """A window holds too little data for the estimate asked for (too short, too few periods)."""


class BagDataError(AnalysisError):
    """Arrays read from a bag cannot become a measured record (missing topic, gaps, duplicates)."""
