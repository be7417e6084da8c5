"""The car file's own nonlinear parts on the loader-driven car, measured from the rig's zero.

A car file switches on its own damper curves, bump stops and tyre lift-off in ``nonlinear``
(``vehicle.corner_forces``); the plant node's ``NonlinearCar`` holds them as hinges on its
state about trim (``vehicle.simulate.held_forces``). The whole-car loop's car
(``on_car.CarEffectSimulator``) is the same car about the 7-post contract's zero (gravity
alone, posts at zero, no loader force), so the same hinges are moved there: a hinge on
``rows [x_trim, u]`` is one on ``rows [x_zero, u]`` with its offset moved by what the
trim displacement contributes (``x_zero = x_trim + x_off``, x_off the linear car's static
displacement under the trim downforce at the axle lines, the plant's trim). So a bump stop
that closes 20 mm below trim closes ``20 mm + the trim's compression`` below the zero, and
the tyre lifts off when its load from gravity alone plus the change reaches zero.

Stated choices: the hinges are the car file's as given, before any effect the loop adds (a
corner's sprung-mass error does not move the lift-off threshold: its static share is a
few newtons of a tyre load of ~1.5 kN); the sub-steps are the plant's rule for them
(``vehicle.simulate.substeps_for``), so the loop's car holds them as the rig's plant does.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..vehicle.config import VehicleConfig
from ..vehicle.simulate import held_forces, substeps_for
from ..vehicle.statics import trim_displacement
from .base import FORCE_FIELDS

__all__ = ["OwnParts", "own_parts"]


class OwnParts(NamedTuple):
    """The car's own hinges on z = [x, u]: forces = weight @ max(rows_x x + rows_u u - offset, 0),
    row i of ``weight`` the corner-force column ``columns[i]`` (``FORCE_FIELDS`` per corner)."""

    rows_x: NDArray[np.float64]      # (n_hinges, n_x)
    rows_u: NDArray[np.float64]      # (n_hinges, n_drive): road, loader forces, road velocity
    offset: NDArray[np.float64]      # (n_hinges,)
    weight: NDArray[np.float64]      # (2 n_corners, n_hinges): suspension forces, then tyre forces
    columns: tuple[int, ...]         # the corner-force column of each weight row
    substeps: int                    # the plant's sub-steps for them at the tick


def own_parts(config: VehicleConfig, dt_s: float) -> OwnParts | None:
    """The car file's switched-on nonlinear parts about the zero (none switched on: None)."""
    if not config.nonlinear:
        return None
    rows, offset, weight = held_forces(config)
    x_off = trim_displacement(config)
    nx = x_off.size
    nc, n_fields = config.n_corners, len(FORCE_FIELDS)
    columns = tuple(c * n_fields + FORCE_FIELDS.index(f) for f in ("suspension_N", "tire_N") for c in range(nc))
    return OwnParts(np.ascontiguousarray(rows[:, :nx]), np.ascontiguousarray(rows[:, nx:]),
                    offset + rows[:, :nx] @ x_off, weight, columns, substeps_for(config, dt_s))
