"""The record of one rig run: what was planned, what happened, and the verdict.

A ``RunSummary`` is made by the rig supervisor at the end of a run, completed by the
recorder (messages it holds, messages it lost) and stored with the data: as the last
``rig_events`` message of the bag and in the bag's metadata
(``custom_data[SUMMARY_KEY]``, JSON). Analysis reads it back and refuses a run that
did not pass unless asked to go on (``require_passed``).

ROS-free: plain dataclasses and JSON, so the analysis can read it without rclpy.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = ["SUMMARY_KEY", "VERDICTS", "Incident", "RunSummary", "severity_name"]

SUMMARY_KEY = "aero_rig.run_summary"  # bag metadata custom_data key
# pass: every planned tick ran, no trip, no fault, nothing lost.
# fail: a trip, a fault, a lost message, an early exit, or not every tick ran.
# aborted: stopped by the operator (a signal) before the end.
# incomplete: the supervisor never ended the run (it died, or the bag was cut short).
VERDICTS = ("pass", "fail", "aborted", "incomplete")
SEVERITIES = ("INFO", "WARN", "TRIP", "FAULT")  # RigEvent.SEVERITY_* 0..3


def severity_name(severity: int) -> str:
    return SEVERITIES[severity] if 0 <= severity < len(SEVERITIES) else f"SEVERITY_{severity}"


@dataclass(frozen=True)
class Incident:
    """Something that happened in the run: where (node), what (code), when (tick, sim time)."""

    severity: int
    code: str
    source: str
    text: str
    tick: int | None = None
    sim_time_s: float | None = None

    def line(self) -> str:
        """'TRIP post_velocity at /road_post, tick 4 (t = 0.004 s): ...'."""
        when = ""
        if self.tick is not None:
            when = f", tick {self.tick}"
            if self.sim_time_s is not None and math.isfinite(self.sim_time_s):
                when += f" (t = {self.sim_time_s:.3f} s)"
        return f"{severity_name(self.severity)} {self.code} at {self.source or '?'}{when}: {self.text}"


@dataclass
class RunSummary:
    """Counts and incidents of one run, and its verdict (see ``VERDICTS``)."""

    run_id: int
    rig: str = "quarter_car"
    test: str = ""
    rate_hz: float = math.nan
    segments: list[dict] = field(default_factory=list)  # the test, one dict of rigtest.TestSpec fields per segment
    models: dict[str, dict] = field(default_factory=dict)  # node -> what it modelled (its node_model event)
    ticks_planned: int | None = None
    ticks_completed: int = 0          # plant ticks stepped (CornerState 1..n each holds one)
    hold_ticks: int = 0               # post ticks published in HOLD
    saturated_ticks: int = 0          # post ticks at an actuator limit (a warning, not a failure)
    trips: list[Incident] = field(default_factory=list)
    faults: list[Incident] = field(default_factory=list)
    parameter_changes: list[Incident] = field(default_factory=list)  # run-time ``ros2 param set``s taken
    warnings: dict[str, int] = field(default_factory=dict)         # event code -> count
    rejected_inputs: dict[str, int] = field(default_factory=dict)  # node -> messages rejected
    foreign_messages: dict[str, int] = field(default_factory=dict)  # node -> other runs' messages ignored
    exit_codes: dict[str, int | None] = field(default_factory=dict)
    recorded: dict[str, int] = field(default_factory=dict)         # topic -> messages in the bag
    drops: dict[str, int] = field(default_factory=dict)            # topic -> messages lost by the recorder
    strays: dict[str, int] = field(default_factory=dict)           # topic -> this run's messages no rig node sent
    realtime: dict[str, dict] = field(default_factory=dict)        # node -> its real-time loop (timing.LoopStats)
    foreign_writers: list[str] = field(default_factory=list)       # writers on the supervisor's inputs not of the run
    realtime_limits: dict[str, float] = field(default_factory=dict)  # deadline_miss_fraction, stale_input_fraction
    wall_s: float = math.nan
    verdict: str = "incomplete"
    reason: str = "the run has not ended"

    @property
    def aero_model(self) -> str | None:
        """The aero model the plant (else a loader) said it ran, or None if no node said."""
        said = [m.get("aero_model") for _, m in sorted(self.models.items(), key=lambda kv: "plant" not in kv[0])]
        return next((m for m in said if m), None)

    @property
    def passed(self) -> bool:
        return self.verdict == "pass"

    def headline(self) -> str:
        """One line: verdict and why ('PASS: 4000 of 4000 ticks, ...' or 'FAIL: <first cause>')."""
        return f"{self.verdict.upper()}: {self.reason}"

    # -- serialisation -------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return _finite(dataclasses.asdict(self))

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "RunSummary":
        known = {f.name for f in dataclasses.fields(cls)}
        values = {k: v for k, v in data.items() if k in known}
        for key in ("trips", "faults", "parameter_changes"):
            values[key] = [Incident(**i) for i in values.get(key, [])]
        if values.get("rate_hz") is None:
            values["rate_hz"] = math.nan
        if values.get("wall_s") is None:
            values["wall_s"] = math.nan
        if values.get("verdict") not in VERDICTS:
            raise ValueError(f"run summary: verdict {values.get('verdict')!r} is not one of {', '.join(VERDICTS)}")
        return cls(**values)

    @classmethod
    def from_json(cls, text: str) -> "RunSummary":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise ValueError(f"run summary is not valid JSON: {err}") from err
        if not isinstance(data, dict):
            raise ValueError("run summary must be a JSON object")
        return cls.from_dict(data)


def _finite(obj: Any) -> Any:
    """NaN/Inf -> None, so the JSON is standard (json.dumps would write NaN)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj
