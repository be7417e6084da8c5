"""What the analysis of one 7-post run holds, and the report's thresholds: the types the
report builds (``report``) and its figures draw (``plots``)."""

from __future__ import annotations

from dataclasses import dataclass, field

from aero_rig_nodes.physics.vehicle import CarParams

from .excitations import ModeTest
from .frf import ModeFrf
from .metrics import DEFAULT_PLANK_HEIGHT_M, DEFAULT_THRESHOLD_FRACTION
from .model import CarModel
from .record import CarRecord
from .spectra import DEFAULT_RESOLUTION_HZ

__all__ = ["CarReportOptions", "CarRunAnalysis"]


@dataclass(frozen=True)
class CarReportOptions:
    """Thresholds of the report (SI); ``None`` minimum ride heights: the aero map's lowest grid point."""

    threshold_fraction: float = DEFAULT_THRESHOLD_FRACTION
    min_coherence: float = 0.99
    resolution_hz: float = DEFAULT_RESOLUTION_HZ
    plank_height_m: float = DEFAULT_PLANK_HEIGHT_M
    min_ride_height_m: tuple[float, float] | None = None


@dataclass
class CarRunAnalysis:
    """Everything the report shows about one run."""

    label: str
    record: CarRecord
    params: CarParams
    model: CarModel
    tests: list[ModeTest]
    grip: dict[str, object]
    ride_height: dict[str, object]
    body: object
    aero: object | None
    dampers: dict[str, object]
    frf: dict[str, ModeFrf]
    by_mode: dict[str, dict] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
