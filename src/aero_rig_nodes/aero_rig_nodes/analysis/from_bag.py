"""Bag arrays -> a ``MeasuredRecord`` in the CSV contract, aligned on header stamps.

The analysis never reads a bag itself (it imports neither rclpy nor rosbags): a caller
reads the topics with ``aero_rig_nodes.bagio`` (``BagReader.arrays``, or chunk by
chunk with ``BagReader.batches`` into a ``BagRecordBuilder``, which keeps only the
columns used) and hands the structured arrays in here.

What the rig's messages mean, and what becomes of them (msg/*.msg):

* Tick k of every topic is stamped t_k = k dt; rows are joined on equal stamps. Row k
  is CornerState k (``sprung_m``, ``unsprung_m``...) and ``road_m`` is the road the
  plant then held over [t_k, t_k+1): CornerState k+1's ``road_disp_m``, which in
  lockstep is PostState k's displacement (stamped t_k) and in real time is what the
  plant really used (a late post is held over: ``meta["road_differs_from_post_ticks"]``
  counts those ticks when /post_state was recorded). The road is a zero-order hold of
  those samples, so against a continuous model the response is delayed by dt / 2:
  ``meta["road_hold_s"] = dt`` and ``meta["input_hold"] = "zoh"`` say so (``bode.model_frf(delay_s=hold / 2)``).
* CornerState displacements are deviations from the static equilibrium *at trim*
  (gravity and, with the wing, the steady downforce D0); the contract's zero is the
  rig's zero with no aero load. With the wing the record is moved by the static
  deflection under D0 (from the physics core's model) and ``tire_force_N`` gains D0;
  without it nothing moves. ``meta["zero_shift_m"]`` gives the shifts.
* ``tire_force_N`` at t_k is ku (road_m - unsprung) from the core, with the road of
  t_k; CornerState's own value is the left limit (the road of t_k-1) and is used to
  check that the parameters have the recording's tyre stiffness. ``sprung_acc_mps2``
  is the plant's value, a left limit too (its jump at t_k is the aero force change
  over m_s: negligible).
* A post in HOLD (an interlock tripped) is no longer running the test: the record
  ends at the first PostState in HOLD (``meta["hold_from_s"]``), so a held post is
  never analysed as a step response.
* ``aero_force_N`` is AeroLoad k's total force (steady + circulatory + added mass,
  positive down, its mean included); ``speed_mps`` its air speed.
* The rig's aero loop is sampled: the loader's force over [t_k, t_k+1) comes from
  CornerState k's heave velocity through the discrete Theodorsen filter
  (``physics.loop``), so ``meta["aero_loop"] = "sampled"`` and ``meta["rate_hz"]`` its
  tick rate (``"none"`` without /aero_load: no wing); a model of the record
  (``analysis.discrepancy``) simulates that loop, not a continuous one.

Anything that would make a silently wrong record (no corner messages, two corners
mixed, duplicate stamps, a dropped message inside the run, topics that do not
overlap) is a ``BagDataError`` naming the bag and the problem.
"""

from __future__ import annotations

from collections.abc import Mapping

import control
import numpy as np

from aero_rig_nodes.physics import RigParams, mechanical_ss, tire_load_change_N

from .errors import BagDataError
from .stamps import NS, check_unique, overlap, sorted_by_stamp, tick_of
from .measured import MeasuredRecord, validate

__all__ = ["TOPIC_CORNER", "TOPIC_POST", "TOPIC_AERO", "NEEDED_TOPICS", "USED_TOPICS", "TYPES", "BagRecordBuilder",
           "record_from_bag_arrays"]

TOPIC_CORNER, TOPIC_POST, TOPIC_AERO = "/corner_state", "/post_state", "/aero_load"
NEEDED_TOPICS = (TOPIC_CORNER,)
TYPES = {TOPIC_CORNER: "aero_rig_msgs/msg/CornerState", TOPIC_POST: "aero_rig_msgs/msg/PostState",
         TOPIC_AERO: "aero_rig_msgs/msg/AeroLoad"}
USED_TOPICS = (TOPIC_CORNER, TOPIC_POST, TOPIC_AERO)
# Columns kept per topic (the rest of each batch is dropped as it arrives).
FIELDS = {
    TOPIC_CORNER: ("stamp_ns", "corner", "road_disp_m", "sprung_disp_m", "unsprung_disp_m", "sprung_acc_mps2",
                   "tire_load_change_n"),
    TOPIC_POST: ("stamp_ns", "corner", "mode", "displacement_m"),  # late posts held by the plant; HOLD
    TOPIC_AERO: ("stamp_ns", "total_force_n", "steady_force_n", "air_speed_mps"),
}
MODE_HOLD = 1  # PostState.MODE_HOLD


class Columns:
    """Preallocated columns of one topic, filled batch by batch (``small``: the uint8 id fields)."""

    def __init__(self, fields: tuple[str, ...], count: int, small=("corner", "mode")) -> None:
        self.data = {name: np.empty(count, np.int64 if name == "stamp_ns" else
                                    np.uint8 if name in small else np.float64) for name in fields}
        self.filled = 0

    def add(self, batch: np.ndarray, topic: str, source: str) -> None:
        end = self.filled + len(batch)
        capacity = len(self.data["stamp_ns"])
        if end > capacity:
            raise BagDataError(f"{source}: {topic} has more messages than the bag's index counts ({capacity})")
        for name, col in self.data.items():
            if name not in batch.dtype.names:
                raise BagDataError(f"{source}: {topic} has no field {name!r} (recorded with another "
                                   "message definition?)")
            col[self.filled:end] = batch[name]
        self.filled = end

    def view(self) -> dict[str, np.ndarray]:
        return {name: col[:self.filled] for name, col in self.data.items()}


class BagRecordBuilder:
    """Collect the rig topics' needed columns batch by batch, then build one record.

    ``counts`` is {topic: message count} (``BagReader.topics``); columns are
    preallocated from it and nothing else of a batch is kept: about 100 bytes per
    tick (a 10-minute 1 kHz run: 60 MB), against ~400 for every column of every
    message (``BagReader.arrays``) and a chunk of the bag at a time. ``types`` ({topic: message type}, if
    known) is checked against the rig's types. ``corner`` picks one corner when the
    bag holds several.
    """

    def __init__(self, counts: Mapping[str, int], source: str, *, types: Mapping[str, str] | None = None,
                 corner: int | None = None) -> None:
        self.source, self.corner = source, corner
        for topic, msgtype in (types or {}).items():
            want = TYPES.get(topic)
            if want is not None and msgtype != want:
                raise BagDataError(f"{source}: {topic} is recorded as {msgtype}, the analysis reads {want}")
        missing = [t for t in NEEDED_TOPICS if t not in counts]
        if missing:
            have = ", ".join(f"{t} ({n})" for t, n in sorted(counts.items())) or "none"
            raise BagDataError(f"{source}: has no {', '.join(missing)} topic, which the analysis needs "
                               f"(topics: {have})")
        self._columns = {t: Columns(FIELDS[t], int(counts[t])) for t in USED_TOPICS if t in counts}

    @property
    def topics(self) -> list[str]:
        """The topics to read (pass to ``BagReader.batches``)."""
        return list(self._columns)

    def add(self, topic: str, batch: np.ndarray) -> None:
        """Keep the needed columns of one batch of ``topic``; other topics are ignored."""
        topic = topic if topic.startswith("/") else f"/{topic}"
        cols = self._columns.get(topic)
        if cols is not None and len(batch):
            cols.add(batch, topic, self.source)

    def build(self, rig: RigParams) -> MeasuredRecord:
        """The record on the corner's stamps (see the module docstring); ``rig`` for the zero shift."""
        corner = self._topic(TOPIC_CORNER, required=True)
        post, aero = self._topic(TOPIC_POST), self._topic(TOPIC_AERO)
        stamps = corner["stamp_ns"]
        dt_ns = tick_of(stamps, TOPIC_CORNER, self.source, reference=TOPIC_CORNER)
        lo, hi = 0, len(stamps) - 1  # row k needs corner k+1: the road the plant held over [t_k, t_k+1)
        if aero is not None:
            tick_of(aero["stamp_ns"], TOPIC_AERO, self.source, dt_ns, reference=TOPIC_CORNER)
            a_lo, a_hi = overlap(stamps, aero["stamp_ns"], dt_ns, TOPIC_AERO, self.source, reference=TOPIC_CORNER)
            lo, hi = max(lo, a_lo), min(hi, a_hi)
        hold_from = _first_hold_ns(post)
        if hold_from is not None:  # a post in HOLD is not the test: keep only what ran before it
            hi = min(hi, int(np.searchsorted(stamps, hold_from)))
        if hi - lo < 3:
            where = " before the posts went to HOLD" if hold_from is not None else ""
            raise BagDataError(f"{self.source}: the topics share {max(hi - lo, 0)} tick(s){where}; need at least 3")
        trim_n = float(aero["steady_force_n"][0]) if aero is not None else 0.0
        shift_sprung, shift_unsprung = _static_shift_m(rig, trim_n)
        rows, n = slice(lo, hi), hi - lo
        road = corner["road_disp_m"][lo + 1:hi + 1]
        channels = {
            "road_m": road,
            "sprung_m": _plus(corner["sprung_disp_m"][rows], shift_sprung),
            "unsprung_m": _plus(corner["unsprung_disp_m"][rows], shift_unsprung),
            "tire_force_N": _tire_force_N(rig, corner, rows, road, self.source) + trim_n,
            "sprung_acc_mps2": corner["sprung_acc_mps2"][rows],
        }
        if aero is not None:
            a_rows = _rows(aero["stamp_ns"], stamps[lo], n)
            channels["aero_force_N"] = aero["total_force_n"][a_rows]
            channels["speed_mps"] = aero["air_speed_mps"][a_rows]
        stamp0 = int(stamps[lo])
        time_s = (stamps[rows] - stamp0) * 1e-9
        meta = {"stamp0_ns": stamp0, "road_hold_s": dt_ns * 1e-9, "input_hold": "zoh", "aero": aero is not None,
                "aero_loop": "sampled" if aero is not None else "none", "rate_hz": NS / dt_ns,
                "trim_downforce_N": trim_n, "zero_shift_m": {"sprung_m": shift_sprung, "unsprung_m": shift_unsprung},
                "ticks": n, "messages": {t: c.filled for t, c in self._columns.items()},
                "hold_from_s": None if hold_from is None else (hold_from - stamp0) * 1e-9}
        if post is not None:
            meta["road_differs_from_post_ticks"] = _road_differences(post, stamps[rows], road, dt_ns, self.source)
        return validate(time_s, channels, self.source, meta=meta)

    # ---- internals ---------------------------------------------------------------------------
    def _topic(self, topic: str, required: bool = False) -> dict[str, np.ndarray] | None:
        cols = self._columns.get(topic)
        if cols is None or cols.filled == 0:
            if required:
                raise BagDataError(f"{self.source}: holds no {topic} messages")
            return None
        data = sorted_by_stamp(cols.view())
        if "corner" in data:
            data = self._one_corner(data, topic)
        check_unique(data["stamp_ns"], topic, self.source)
        return data

    def _one_corner(self, data: dict[str, np.ndarray], topic: str) -> dict[str, np.ndarray]:
        ids = np.unique(data["corner"])
        if self.corner is None:
            if ids.size > 1:
                raise BagDataError(f"{self.source}: {topic} holds corners {ids.tolist()}; choose one")
            return data
        keep = data["corner"] == self.corner
        if not keep.any():
            raise BagDataError(f"{self.source}: {topic} holds no corner {self.corner} (has {ids.tolist()})")
        return data if keep.all() else {k: v[keep] for k, v in data.items()}


def record_from_bag_arrays(arrays: Mapping[str, np.ndarray], rig: RigParams, source: str, *,
                           corner: int | None = None) -> MeasuredRecord:
    """The record of a bag read in one go (``bagio.read_arrays``): {topic: structured array}."""
    arrays = {t if t.startswith("/") else f"/{t}": a for t, a in arrays.items()}
    builder = BagRecordBuilder({t: len(a) for t, a in arrays.items()}, source, corner=corner)
    for topic in builder.topics:
        builder.add(topic, arrays[topic])
    return builder.build(rig)


def _static_shift_m(rig: RigParams, downforce_N: float) -> tuple[float, float]:
    """(sprung, unsprung) static deflection [m, up] under ``downforce_N``, from the core's plant.

    The DC gain of ``mechanical_ss`` from its downforce input (independent of the masses).
    """
    if downforce_N == 0.0:
        return 0.0, 0.0
    sys = mechanical_ss(rig.quarter_car)
    gain = np.asarray(control.dcgain(sys), float)
    outputs, inputs = list(sys.output_labels), list(sys.input_labels)
    col = inputs.index("downforce_N")
    return (float(gain[outputs.index("sprung_disp_m"), col] * downforce_N),
            float(gain[outputs.index("unsprung_disp_m"), col] * downforce_N))


def _tire_force_N(rig: RigParams, corner: dict[str, np.ndarray], rows: slice, road: np.ndarray,
                  source: str) -> np.ndarray:
    """Tyre load change at t_k with the road of t_k (the right limit, consistent with ``road_m``).

    CornerState k's ``tire_load_change_n`` is the left limit (the road held over the tick
    that ended at t_k, its ``road_disp_m``); the record's row k pairs the unsprung
    position with PostState k. The core's ku (y3 - y2) gives the right limit; the
    recorded left limit checks that ``rig`` has the tyre stiffness of the recording
    (the zero shift depends on it too), so wrong parameters cannot pass silently.
    """
    qc = rig.quarter_car
    unsprung = corner["unsprung_disp_m"][rows]
    left = tire_load_change_N(qc, unsprung, corner["road_disp_m"][rows])
    recorded = corner["tire_load_change_n"][rows]
    scale = float(np.max(np.abs(recorded))) if recorded.size else 0.0
    worst = float(np.max(np.abs(left - recorded))) if recorded.size else 0.0
    if worst > 1e-6 * scale + 1e-9:
        deflection = corner["road_disp_m"][rows] - unsprung
        i = int(np.argmax(np.abs(deflection)))
        implied = recorded[i] / deflection[i] if deflection[i] else float("nan")
        raise BagDataError(f"{source}: the parameters' tyre stiffness {qc.tire_stiffness_Npm:g} N/m does not "
                           f"match the recording (its tyre loads imply {implied:.6g} N/m); give the run's "
                           "parameter file")
    return tire_load_change_N(qc, unsprung, road)


def _road_differences(post: dict[str, np.ndarray], stamps: np.ndarray, road: np.ndarray, tick_ns: int,
                      source: str) -> int:
    """Ticks where the road the plant held differs from PostState's displacement at that stamp.

    0 in lockstep; in real time a late post makes the plant hold the previous road (and
    a rejected post value is held over too), so the count says how often that happened.
    """
    tick_of(post["stamp_ns"], TOPIC_POST, source, tick_ns, reference=TOPIC_CORNER)
    # both gap-free: slices, no copies
    lo, hi = overlap(stamps, post["stamp_ns"], tick_ns, TOPIC_POST, source, reference=TOPIC_CORNER)
    held = post["displacement_m"][_rows(post["stamp_ns"], stamps[lo], hi - lo)]
    return int(np.count_nonzero(road[lo:hi] != held))


def _first_hold_ns(post: dict[str, np.ndarray] | None) -> int | None:
    """Stamp of the first PostState in HOLD (an interlock tripped), or None."""
    if post is None or "mode" not in post:
        return None
    held = np.flatnonzero(post["mode"] == MODE_HOLD)
    return int(post["stamp_ns"][held[0]]) if held.size else None


def _plus(column: np.ndarray, offset: float) -> np.ndarray:
    """column + offset; the column itself (a view, no copy) when the offset is zero."""
    return column if offset == 0.0 else column + offset


def _rows(stamps: np.ndarray, first_ns: int, n: int) -> slice:
    start = int(np.searchsorted(stamps, first_ns))
    return slice(start, start + n)
