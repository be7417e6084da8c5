"""Rig metrics of a measured record: step, ride/platform, grip, aero load.

Definitions (SI units; a record follows the CSV contract, ``measured.py``):

* **Step** (``step_metrics_of``): the physics core's ``step_metrics`` on the signal's
  deviation from the sample before the step, time from the step sample. The finals
  are the statics after the step: sprung and unsprung ``delta road`` higher, the tyre
  back at its static compression (as ``physics.paper_checks.step_comparison``).
* **Ride / platform** (``ride_metrics``): sprung displacement RMS about its mean and
  peak-to-peak; sprung acceleration RMS; suspension travel used = peak-to-peak of the
  compression ``unsprung - sprung``, and the largest compression / extension from the
  first sample (the record starts at rest).
* **Grip** (``grip_metrics``): total tyre load = static weight g (ms + mu) +
  ``tire_force_N`` (the change from the no-aero zero, so the steady downforce is in
  it); static load = weight + mean aero force. Load variation RMS (its standard
  deviation), the dynamic load coefficient RMS / static, min and max, the fraction of
  time below ``threshold_fraction`` x static, and lift-off (total < 0): fraction and
  number of separate events. The linear tyre never lets go, so lift-off is a flag.
* **Aero** (``aero_metrics``): mean, RMS variation, min, max, peak-to-peak of the
  wing's force on the chassis, and the variation relative to the mean.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from aero_rig_nodes.physics import RigParams, StepMetrics, static_tire_load_N, step_metrics, tire_compression_m

from .errors import AnalysisError, InsufficientDataError
from .measured import MeasuredRecord

__all__ = ["RideMetrics", "GripMetrics", "AeroMetrics", "ride_metrics", "grip_metrics", "aero_metrics",
           "step_metrics_of", "step_index", "rms_about_mean", "tire_compression_of", "total_tire_load_N",
           "DEFAULT_THRESHOLD_FRACTION"]

DEFAULT_THRESHOLD_FRACTION = 0.5  # "tyre below half its static load": grip is clearly compromised


def rms_about_mean(x: np.ndarray) -> float:
    """RMS of the variation about the mean (the standard deviation, population form)."""
    return float(np.std(np.asarray(x, float)))


class _Metrics:
    """A metrics record: its fields as a dict of floats (JSON-ready)."""

    def as_dict(self) -> dict[str, float]:
        return {k: (float(v) if not isinstance(v, int) else v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class RideMetrics(_Metrics):
    sprung_rms_m: float
    sprung_peak_to_peak_m: float
    sprung_acc_rms_mps2: float  # NaN without a sprung_acc_mps2 channel
    suspension_travel_used_m: float
    suspension_max_compression_m: float
    suspension_max_extension_m: float


@dataclass(frozen=True)
class GripMetrics(_Metrics):
    static_load_N: float
    load_variation_rms_N: float
    dynamic_load_coefficient: float
    min_load_N: float
    max_load_N: float
    threshold_fraction: float
    time_below_threshold_fraction: float
    lift_off_fraction: float
    lift_off_events: int


@dataclass(frozen=True)
class AeroMetrics(_Metrics):
    mean_N: float
    variation_rms_N: float
    min_N: float
    max_N: float
    peak_to_peak_N: float
    relative_variation: float  # variation RMS / |mean|


def ride_metrics(record: MeasuredRecord) -> RideMetrics:
    """Sprung displacement RMS and peak-to-peak, acceleration RMS, suspension travel used."""
    sprung = record["sprung_m"]
    compression = record["unsprung_m"] - sprung
    moved = compression - compression[0]
    acc = rms_about_mean(record["sprung_acc_mps2"]) if record.has("sprung_acc_mps2") else float("nan")
    return RideMetrics(rms_about_mean(sprung), float(np.ptp(sprung)), acc, float(np.ptp(compression)),
                       float(max(moved.max(), 0.0)), float(max(-moved.min(), 0.0)))


def total_tire_load_N(record: MeasuredRecord, rig: RigParams) -> np.ndarray:
    """Total tyre load [N]: weight g (ms + mu) + ``tire_force_N`` (contract: change from the no-aero zero)."""
    if not record.has("tire_force_N"):
        raise AnalysisError(f"{record.source}: no tire_force_N channel; grip metrics need the tyre load")
    return static_tire_load_N(rig, with_downforce=False) + record["tire_force_N"]


def _events(mask: np.ndarray) -> int:
    """Number of separate runs of True."""
    m = np.asarray(mask, bool)
    return int(m[0]) + int(np.count_nonzero(m[1:] & ~m[:-1])) if m.size else 0


def grip_metrics(record: MeasuredRecord, rig: RigParams, *,
                 threshold_fraction: float = DEFAULT_THRESHOLD_FRACTION) -> GripMetrics:
    """Tyre load variation: RMS, DLC, min/max, time below a fraction of static, lift-off."""
    if not 0.0 <= threshold_fraction <= 1.0:
        raise AnalysisError(f"threshold_fraction = {threshold_fraction!r}: must be in [0, 1]")
    load = total_tire_load_N(record, rig)
    mean_aero = float(np.mean(record["aero_force_N"])) if record.has("aero_force_N") else 0.0
    static = static_tire_load_N(rig, with_downforce=False) + mean_aero
    rms = rms_about_mean(load)
    below = load < threshold_fraction * static
    lifted = load < 0.0
    return GripMetrics(static, rms, rms / static, float(load.min()), float(load.max()), float(threshold_fraction),
                       float(below.mean()), float(lifted.mean()), _events(lifted))


def aero_metrics(record: MeasuredRecord) -> AeroMetrics | None:
    """Variation of the aero force on the chassis; None without an aero_force_N channel."""
    if not record.has("aero_force_N"):
        return None
    f = record["aero_force_N"]
    mean, rms = float(np.mean(f)), rms_about_mean(f)
    return AeroMetrics(mean, rms, float(f.min()), float(f.max()), float(np.ptp(f)),
                       rms / abs(mean) if mean else float("nan"))


def tire_compression_of(record: MeasuredRecord) -> np.ndarray:
    """Tyre compression road - unsprung [m] (physics core's definition), positive compressed."""
    return tire_compression_m(record["unsprung_m"], record["road_m"])


def step_index(road_m: np.ndarray) -> int:
    """First sample at which the road has moved half of its net change (the step sample)."""
    road = np.asarray(road_m, float)
    change = road[-1] - road[0]
    if change == 0.0:
        raise InsufficientDataError("no road step in the window (the road ends where it starts)")
    return int(np.argmax((road - road[0]) / change >= 0.5))


def step_metrics_of(record: MeasuredRecord, signal: str = "sprung_m", *,
                    settle_band: float = 0.02) -> StepMetrics:
    """Step metrics of ``signal`` (a channel or "tire_compression_m") over a step window.

    The window is the record (slice it to one step and its hold). The step sample k
    is where the road first covers half its net change; values are deviations from
    sample k-1 (the static state before the step) and times are from t_k.
    """
    road = record["road_m"]
    k = step_index(road)
    if k == 0:
        raise InsufficientDataError(f"{record.source}: the window starts at the step; keep a sample before it")
    if signal == "tire_compression_m":
        y, final = tire_compression_of(record), 0.0
    else:
        y, final = record[signal], road[-1] - road[k - 1]
    dev = y[k:] - y[k - 1]
    if dev.size < 3:
        raise InsufficientDataError(f"{record.source}: {dev.size} samples after the step; need at least 3")
    return step_metrics(record.time_s[k:] - record.time_s[k], dev, final=final, settle_band=settle_band)
