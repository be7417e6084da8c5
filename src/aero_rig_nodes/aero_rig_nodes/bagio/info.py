"""What ``ros2 bag info`` tells of a rig bag: files, size, duration, start/end, topics with types
and counts, and the run's verdict (the summary the recorder stored with the bag).

From the bag's metadata.yaml when it has one, as rosbag2 does, once the storage is read through
and found to be what the metadata says (every chunk whole, its CRC right, a summary and footer
at its end). A recording whose metadata was never written or still says "in progress" (a killed
recorder), and a storage that is cut short or garbled, are read in recovery mode up to the last
complete chunk instead, and the info says why ("Damaged:"), how many messages that is, and how
to read them (``rig_report --recover``, ``bagio.recover_bag``): the metadata's full counts and
stored verdict of a damaged file are not what it holds. Times are the messages' receive (log)
times.
"""
from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field
from pathlib import Path

from .errors import BagNotFoundError
from .reader import BagReader, _load_metadata
from .summary import read_run_summary

__all__ = ["BagInfo", "bag_info", "format_bag_info"]


@dataclass
class BagInfo:
    path: Path
    files: list[str]
    size_bytes: int
    storage_id: str
    start_ns: int
    duration_ns: int
    message_count: int
    topics: list[tuple[str, str, int]] = field(default_factory=list)   # (name, type, count)
    verdict: str = ""
    recovered: bool = False
    damage: str | None = None   # why the storage is not what its metadata says (None: it is)


def bag_info(path: str | Path) -> BagInfo:
    path = Path(path)
    if not path.is_dir():
        raise BagNotFoundError(path, "is not a bag folder")
    files = sorted(p.name for p in path.glob("*.mcap"))
    size = sum((path / f).stat().st_size for f in files)
    meta = path / "metadata.yaml"
    damage = _damage(path) if meta.is_file() else None
    recovered = damage is not None or not meta.is_file()
    if not recovered:
        m = _load_metadata(meta)
        topics = [(t["topic_metadata"]["name"], t["topic_metadata"]["type"], int(t["message_count"]))
                  for t in m.get("topics_with_message_count", [])]
        start = int(m["starting_time"]["nanoseconds_since_epoch"])
        duration = int(m["duration"]["nanoseconds"])
        count, storage = int(m.get("message_count", sum(c for *_, c in topics))), m.get("storage_identifier", "mcap")
    else:
        with BagReader(path, recover=True) as bag:
            topics = [(t.name, t.msgtype, t.count) for t in bag.topics.values()]
            stamps = [t for _topic, t, _msg in bag.messages()]
        start = min(stamps) if stamps else 0
        duration = (max(stamps) - start) if stamps else 0
        count, storage = len(stamps), "mcap"
    summary = read_run_summary(path, recover=recovered)
    verdict = summary.headline() if summary is not None else "none stored (an unsupervised run, or cut short)"
    if damage is not None and summary is not None:
        verdict += " (as stored; the storage is damaged: see below)"
    return BagInfo(path, files, size, storage, start, duration, count, sorted(topics), verdict, recovered, damage)


def _damage(path: Path) -> str | None:
    """Read the storage through, strictly: None if it is whole, else the reader's reason."""
    from .errors import BagError

    try:
        with BagReader(path) as bag:
            for _ in bag.messages():
                pass
    except BagError as err:
        return " ".join(str(err).split())
    return None


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024
    return f"{n} B"


def _stamp(ns: int) -> str:
    t = dt.datetime.fromtimestamp(ns / 1e9, tz=dt.timezone.utc)
    return f"{t:%b %d %Y %H:%M:%S}.{ns % 1_000_000_000:09d} ({ns / 1e9:.9f})"


def format_bag_info(info: BagInfo) -> str:
    """ros2 bag info's layout, plus the run's verdict."""
    width = max((len(n) for n, _, _ in info.topics), default=0)
    lines = [f"Files:             {', '.join(info.files)}",
             f"Bag size:          {_size(info.size_bytes)}",
             f"Storage id:        {info.storage_id}",
             f"Duration:          {info.duration_ns / 1e9:.9f}s",
             f"Start:             {_stamp(info.start_ns)}",
             f"End:               {_stamp(info.start_ns + info.duration_ns)}",
             f"Messages:          {info.message_count}"]
    for i, (name, msgtype, count) in enumerate(info.topics):
        head = "Topic information: " if i == 0 else " " * 19
        lines.append(f"{head}Topic: {name:<{width}} | Type: {msgtype} | Count: {count} | Serialization Format: cdr")
    lines.append(f"Run verdict:       {info.verdict}")
    if info.damage is not None:
        lines.append(f"Damaged:           {info.damage}")
        lines.append(f"Note:              the counts above are the {info.message_count} messages of its complete "
                     "chunks; `rig_report --recover` reads them, bagio.recover_bag rewrites them as a bag")
    elif info.recovered:
        lines.append("Note:              no metadata.yaml (the recorder did not finish): read up to the last "
                     "complete chunk")
    return "\n".join(lines)
