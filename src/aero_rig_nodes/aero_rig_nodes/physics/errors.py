"""Errors raised by the physics core.

One module per subpackage (docs/architecture.md): callers catch ``PhysicsError`` for
anything from here; command-line entry points turn it into one line and exit 2.
"""

from __future__ import annotations

__all__ = ["PhysicsError", "ParameterError", "SampleRateError"]


class PhysicsError(Exception):
    """Base class of every error raised by ``aero_rig_nodes.physics``."""


class ParameterError(PhysicsError, ValueError):
    """A parameter is missing, unknown, non-numeric, non-finite or out of range.

    The message always names the dotted key and the offending value, e.g.
    ``quarter_car.sprung_mass_kg = -40.0: must be > 0``.
    """


class SampleRateError(PhysicsError, ValueError):
    """A discrete-time model was asked to run at a rate too low for the accuracy wanted."""
