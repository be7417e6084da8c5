"""7-post bag arrays -> a ``CarRecord``, in memory that grows only with the columns kept.

As the quarter car's ``analysis.from_bag``: the analysis never opens a bag. A caller reads
the topics with ``aero_rig_nodes.bagio`` (``BagReader.batches`` chunk by chunk into a
``CarRecordBuilder``, or ``BagReader.arrays`` and ``car_record_from_bag_arrays``) and
hands the structured arrays in. The builder preallocates the columns it keeps from the
bag's message counts and drops the rest of every batch as it arrives:
``BYTES_PER_TICK`` bytes per tick (a 10-minute 1 kHz run: ~0.4 GB), nothing per chunk.

What the rig records (msg/*.msg) and what becomes of it:

* /chassis_state, one per tick k = 0..n, /corner_state four per tick (corner 0..3 =
  FL, FR, RL, RR), /aero_load three per tick (loader 0..2 = FL, FR, rear), /post_state
  four per tick k = 0..n-1; every stamp t_k = k dt. Row k of the record is tick k, its
  road the one CornerState k+1 says the plant held over [t_k, t_k+1) (``record``).
* Every topic and every corner/loader must be gap-free on one tick grid; a dropped
  message, a duplicate stamp, a corner or loader missing, or topics that do not overlap
  is a ``BagDataError`` naming the bag and the problem (never a silently shifted row).
* A post in HOLD (an interlock tripped) ends the record at its stamp
  (``meta["hold_from_s"]``): a held post is not the test.
* The parameters must be the recording's: the static contact-patch loads the bag holds
  (``tire_load_n - tire_load_change_n``) are checked against the physics core's static
  loads of the parameters' car (``model.CarModel``); a mismatch is a ``BagDataError``.
* ``meta["road_differs_from_post_ticks"]`` counts ticks where the held road differs
  from PostState's displacement (0 in lockstep; late posts in real time).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from aero_rig_nodes.physics.vehicle import VehicleConfig

from ..errors import BagDataError
from ..from_bag import Columns
from ..stamps import NS, check_unique, overlap, sorted_by_stamp, tick_of
from .model import CarModel
from .record import CarRecord

__all__ = ["TOPIC_CHASSIS", "TOPIC_CORNER", "TOPIC_POST", "TOPIC_AERO", "CAR_TYPES", "CAR_NEEDED_TOPICS",
           "CAR_USED_TOPICS", "BYTES_PER_TICK", "CarRecordBuilder", "car_record_from_bag_arrays",
           "corners_in_bag"]

TOPIC_CHASSIS, TOPIC_CORNER = "/chassis_state", "/corner_state"
TOPIC_POST, TOPIC_AERO = "/post_state", "/aero_load"
CAR_TYPES = {TOPIC_CHASSIS: "aero_rig_msgs/msg/ChassisState", TOPIC_CORNER: "aero_rig_msgs/msg/CornerState",
             TOPIC_POST: "aero_rig_msgs/msg/PostState", TOPIC_AERO: "aero_rig_msgs/msg/AeroLoad"}
CAR_NEEDED_TOPICS = (TOPIC_CHASSIS, TOPIC_CORNER)
CAR_USED_TOPICS = (TOPIC_CHASSIS, TOPIC_CORNER, TOPIC_POST, TOPIC_AERO)
# bag field -> record name, per topic ("stamp_ns" and the id columns are kept as they are).
CHASSIS_COLUMNS = {name: name for name in (
    "heave_m", "pitch_rad", "roll_rad", "heave_vel_mps", "pitch_rate_radps", "roll_rate_radps", "heave_acc_mps2",
    "pitch_acc_radps2", "roll_acc_radps2", "front_ride_height_m", "rear_ride_height_m")}
CORNER_COLUMNS = {"unsprung_disp_m": "unsprung_disp_m", "sprung_vel_mps": "sprung_vel_mps",
                  "sprung_acc_mps2": "sprung_acc_mps2",
                  "unsprung_vel_mps": "unsprung_vel_mps", "suspension_compression_m": "suspension_compression_m",
                  "tire_load_change_n": "tire_load_change_N", "tire_load_n": "tire_load_N"}
POST_COLUMNS = {"mode": "mode", "displacement_m": "displacement_m", "velocity_mps": "velocity_mps"}
AERO_COLUMNS = {"steady_force_n": "steady_N", "circulatory_force_n": "circulatory_N", "demand_force_n": "demand_N",
                "delivered_force_n": "delivered_N", "total_force_n": "total_N", "air_speed_mps": "air_speed_mps"}
ID_COLUMN = {TOPIC_CORNER: "corner", TOPIC_POST: "corner", TOPIC_AERO: "loader"}
ID_COUNT = {TOPIC_CORNER: 4, TOPIC_POST: 4, TOPIC_AERO: 3}
FIELDS = {
    TOPIC_CHASSIS: ("stamp_ns", *CHASSIS_COLUMNS),
    TOPIC_CORNER: ("stamp_ns", "corner", "road_disp_m", *CORNER_COLUMNS),
    TOPIC_POST: ("stamp_ns", "corner", *POST_COLUMNS),
    TOPIC_AERO: ("stamp_ns", "loader", *AERO_COLUMNS),
}
SMALL = {"corner", "loader", "mode"}
BYTES_PER_TICK = sum(ID_COUNT.get(t, 1) * sum(1 if f in SMALL else 8 for f in fields) for t, fields in FIELDS.items())
MODE_HOLD = 1  # PostState.MODE_HOLD
STATIC_TOLERANCE = 1e-6  # relative: the bag's static loads are the plant's, to rounding


def corners_in_bag(counts: Mapping[str, int], source: str = "") -> int:
    """Corners the bag's rig has: CornerState messages per ChassisState (1 without /chassis_state).

    The quarter-car rig records one corner per tick (and, lately, a heave-only chassis
    state), the 7-post rig four: the counts decide, no message needs reading.
    """
    counts = {t if t.startswith("/") else f"/{t}": int(n) for t, n in counts.items()}
    chassis, corner = counts.get(TOPIC_CHASSIS, 0), counts.get(TOPIC_CORNER, 0)
    if not chassis or not corner:
        return 1
    ratio = corner / chassis
    for n in (1, 4):
        if abs(ratio - n) <= 0.5:
            return n
    raise BagDataError(f"{source}: {corner} {TOPIC_CORNER} messages for {chassis} {TOPIC_CHASSIS}: neither one "
                       "corner (quarter car) nor four (7-post rig) per tick")


class CarRecordBuilder:
    """Collect the 7-post topics' columns batch by batch, then build one ``CarRecord``.

    ``counts`` is {topic: message count} (``BagReader.topics``); ``types`` ({topic: type},
    if known) is checked against the rig's message types.
    """

    def __init__(self, counts: Mapping[str, int], source: str, *, types: Mapping[str, str] | None = None) -> None:
        self.source = source
        for topic, msgtype in (types or {}).items():
            want = CAR_TYPES.get(topic)
            if want is not None and msgtype != want:
                raise BagDataError(f"{source}: {topic} is recorded as {msgtype}, the analysis reads {want}")
        missing = [t for t in CAR_NEEDED_TOPICS if t not in counts]
        if missing:
            have = ", ".join(f"{t} ({n})" for t, n in sorted(counts.items())) or "none"
            raise BagDataError(f"{source}: has no {', '.join(missing)} topic, which the 7-post analysis needs "
                               f"(topics: {have})")
        self._columns = {t: Columns(FIELDS[t], int(counts[t]), SMALL) for t in CAR_USED_TOPICS if t in counts}

    @property
    def topics(self) -> list[str]:
        """The topics to read (pass to ``BagReader.batches``)."""
        return list(self._columns)

    @property
    def messages(self) -> dict[str, int]:
        """Messages kept so far per topic."""
        return {t: c.filled for t, c in self._columns.items()}

    def add(self, topic: str, batch: np.ndarray) -> None:
        """Keep the needed columns of one batch of ``topic``; other topics are ignored."""
        topic = topic if topic.startswith("/") else f"/{topic}"
        cols = self._columns.get(topic)
        if cols is not None and len(batch):
            cols.add(batch, topic, self.source)

    def build(self, config: VehicleConfig, aero_model: str | None = None) -> CarRecord:
        """The record (module docstring); ``config`` is the run's car (static-load check, model).

        ``aero_model`` is the aero the nodes ran (``physics.vehicle.AERO_MODELS``; None: from
        the loaders, ``model.CarModel.for_run``); ``none`` leaves /aero_load out. Consumes the
        builder: each kept column is released once it is on the record's grid.
        """
        chassis = self._chassis()
        stamps = chassis.pop("stamp_ns")
        dt_ns = tick_of(stamps, TOPIC_CHASSIS, self.source, reference=TOPIC_CHASSIS)
        messages = self.messages
        corner = self._aligned(TOPIC_CORNER, stamps, dt_ns, required=True)
        aero = None if aero_model == "none" else self._aligned(TOPIC_AERO, stamps, dt_ns)
        if aero is None and aero_model not in (None, "none"):
            raise BagDataError(f"{self.source}: the run's aero model is {aero_model}, but the bag holds no "
                               f"{TOPIC_AERO} messages")
        post = self._aligned(TOPIC_POST, stamps, dt_ns)
        lo, hi = corner.lo, corner.hi - 1   # row k needs CornerState k+1: the road held over [t_k, t_k+1)
        for part in (aero, post):
            if part is not None:
                lo, hi = max(lo, part.lo), min(hi, part.hi)
        hold = post.first_hold() if post is not None else None
        if hold is not None:                 # a post in HOLD is not the test: keep what ran before it
            hi = min(hi, hold)
        if hi - lo < 3:
            where = " before the posts went to HOLD" if hold is not None else ""
            raise BagDataError(f"{self.source}: the topics share {max(hi - lo, 0)} tick(s){where}; need at least 3")
        model = CarModel.for_run(config, aero_loaders=aero is not None, dt_s=dt_ns / NS, aero=aero_model)
        recorded_static = _static_loads(corner, model, self.source)
        road = corner.rows("road_disp_m", lo + 1, hi + 1)
        record = CarRecord(
            time_s=(stamps[lo:hi] - stamps[lo]) * 1e-9, road_m=road,
            chassis={name: col[lo:hi] for name, col in chassis.items()},
            corners={CORNER_COLUMNS[f]: corner.rows(f, lo, hi) for f in CORNER_COLUMNS},
            aero=None if aero is None else {AERO_COLUMNS[f]: aero.rows(f, lo, hi) for f in AERO_COLUMNS},
            post_velocity_mps=None if post is None else post.rows("velocity_mps", lo, hi),
            source=self.source,
            meta={"stamp0_ns": int(stamps[lo]), "dt_s": dt_ns / NS, "road_hold_s": dt_ns / NS, "rate_hz": NS / dt_ns,
                  "ticks": hi - lo, "aero": aero is not None, "aero_model": model.aero,
                  "aero_loop": "sampled" if aero is not None else "none", "messages": messages,
                  "hold_from_s": None if hold is None else (int(stamps[hold]) - int(stamps[lo])) * 1e-9,
                  "recorded_static_tire_load_N": recorded_static.tolist()})
        if post is not None:
            held = post.rows("displacement_m", lo, hi)
            record.meta["road_differs_from_post_ticks"] = int(np.count_nonzero(held != road))
        return record

    # ---- internals ---------------------------------------------------------------------------
    def _chassis(self) -> dict[str, np.ndarray]:
        cols = self._columns[TOPIC_CHASSIS]
        if cols.filled == 0:
            raise BagDataError(f"{self.source}: holds no {TOPIC_CHASSIS} messages")
        data = sorted_by_stamp(cols.view())
        check_unique(data["stamp_ns"], TOPIC_CHASSIS, self.source)
        return data

    def _aligned(self, topic: str, stamps: np.ndarray, dt_ns: int, required: bool = False) -> "_Aligned | None":
        """The topic's columns as (ticks, ids) arrays on the chassis tick grid (every id gap-free)."""
        cols = self._columns.get(topic)
        if cols is None or cols.filled == 0:
            if required:
                raise BagDataError(f"{self.source}: holds no {topic} messages")
            return None
        data = cols.view()
        id_name, n_ids = ID_COLUMN[topic], ID_COUNT[topic]
        ids = data[id_name]
        counts = np.bincount(ids, minlength=n_ids)
        if counts.size > n_ids:
            raise BagDataError(f"{self.source}: {topic} holds {id_name} id(s) "
                               f"{(np.flatnonzero(counts[n_ids:]) + n_ids).tolist()}, the rig has 0..{n_ids - 1}")
        if not (counts == counts[0]).all():
            have = ", ".join(f"{i}: {c}" for i, c in enumerate(counts))
            raise BagDataError(f"{self.source}: {topic} holds unequal message counts per {id_name} ({have}): "
                               f"a {id_name} missing, or messages dropped in recording?")
        index = np.lexsort((data["stamp_ns"], ids)).reshape(n_ids, counts[0]).T   # (ticks, ids)
        own = data["stamp_ns"][index]
        for i in range(n_ids):
            check_unique(own[:, i], f"{topic} ({id_name} {i})", self.source)
            tick_of(own[:, i], f"{topic} ({id_name} {i})", self.source, dt_ns, reference=TOPIC_CHASSIS)
        if not (own == own[:, :1]).all():
            raise BagDataError(f"{self.source}: {topic}: the {id_name}s are not stamped at the same ticks")
        lo, hi = overlap(stamps, own[:, 0], dt_ns, topic, self.source, reference=TOPIC_CHASSIS)
        first = int(np.searchsorted(own[:, 0], stamps[lo]))
        index = index[first:first + hi - lo]
        columns = {}
        for name in [n for n in data if n not in ("stamp_ns", id_name)]:
            columns[name] = data.pop(name)[index]
            del cols.data[name]              # the flat column (and its last view) released: memory stays flat
        del self._columns[topic], data, own, ids
        return _Aligned(columns, lo, hi)


class _Aligned:
    """(ticks, ids) columns whose row 0 is chassis tick ``lo``; valid for chassis ticks [lo, hi)."""

    def __init__(self, columns: dict[str, np.ndarray], lo: int, hi: int) -> None:
        self.columns, self.lo, self.hi = columns, lo, hi

    def rows(self, name: str, lo: int, hi: int) -> np.ndarray:
        """Chassis ticks [lo, hi) of a column (a view)."""
        return self.columns[name][lo - self.lo:hi - self.lo]

    def first_hold(self) -> int | None:
        """Chassis tick of the first PostState in HOLD (any post), or None."""
        held = np.flatnonzero((self.columns["mode"] == MODE_HOLD).any(axis=1))
        return int(self.lo + held[0]) if held.size else None


def _static_loads(corner: _Aligned, model: CarModel, source: str) -> np.ndarray:
    """The bag's static contact-patch loads (total - change), checked against the parameters' car."""
    loads, change = corner.columns["tire_load_n"], corner.columns["tire_load_change_n"]
    recorded = np.median(loads - change, axis=0)
    expected = model.static_tire_load_N
    worst = float(np.max(np.abs(recorded - expected)))
    if worst > STATIC_TOLERANCE * float(np.max(np.abs(expected))) + 1e-6:
        rec = ", ".join(f"{x:.6g}" for x in recorded)
        exp = ", ".join(f"{x:.6g}" for x in expected)
        raise BagDataError(f"{source}: the parameters' static tyre loads [{exp}] N ({model.config.name}, aero "
                           f"{model.aero}) do not match the recording's [{rec}] N; give the run's parameter file")
    return recorded


def car_record_from_bag_arrays(arrays: Mapping[str, np.ndarray], config: VehicleConfig, source: str, *,
                               aero_model: str | None = None) -> CarRecord:
    """The record of a bag read in one go (``bagio.read_arrays``): {topic: structured array}."""
    arrays = {t if t.startswith("/") else f"/{t}": a for t, a in arrays.items()}
    builder = CarRecordBuilder({t: len(a) for t, a in arrays.items()}, source)
    for topic in builder.topics:
        builder.add(topic, arrays[topic])
    return builder.build(config, aero_model)
