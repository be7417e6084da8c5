"""BagReader: a rosbag2 MCAP bag into per-topic numpy structured arrays or DataFrames.

Over 400 lines because one reader covers the strict and the recovering read (a killed
recording up to its last complete chunk), each error named by file and problem.

rosbags opens and validates the bag (metadata.yaml, storage files, MCAP summary);
then each chunk is read as one block and each channel's messages in it decode in a
few numpy operations (see ``layout``). Memory beyond the result is one chunk and its
temporaries, whatever the bag's size: ``arrays()`` fills arrays preallocated from the
summary's message counts; ``batches()`` streams chunk-sized arrays instead.

Rows come in record-time order (as rosbags' readers yield them); ``stamp_ns`` is the
header stamp, ``log_time_ns`` the record (receive) time.

A bag whose recording was interrupted (no MCAP footer, metadata.yaml stale or
missing) is refused with a BagError saying so, unless ``recover=True``: then every
storage file is streamed from its start with the mcap library, read up to its last
complete, undamaged chunk, and ``recovery`` says how many messages that is (logged
as a warning too). Nothing in the bag folder is changed; ``recover_bag`` writes a
repaired copy.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from rosbags.rosbag2 import Reader, ReaderError
from ruamel.yaml import YAML

from .errors import BagCorruptError, BagError, BagMetadataError, BagNotFoundError, BagRecoveryError, \
    BagTopicError, BagTruncatedError, BagTypeError
from .layout import Decoder, LayoutError, rows
from .mcapfile import MESSAGE_FIXED, OP_MESSAGE, RECORD_HEAD, RECORD_HEAD_SIZE, Directory, RawChunk, \
    check_structure, read_chunk, read_directory, walk
from .recover import RecoveryReport, scan_storage, storage_files, stream_chunks
from .typestore import typestore_for
from .writer import RECORDING_KEY

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["BagReader", "TopicInfo", "read_arrays", "read_frames"]

log = logging.getLogger(__name__)


class TopicInfo(NamedTuple):
    """One topic of an open bag."""

    name: str
    msgtype: str
    count: int
    fixed: bool  # True: decoded straight from CDR; False: per message through rosbags
    definition: str  # "package" (aero_rig_msgs .msg files / Jazzy) or "bag" (stored in the bag)


class _Storage:
    """One storage file: its channels and counts, and its chunks in file order."""

    def __init__(self, path: Path, directory: Directory, chunk_refs: list | None = None,
                 scan_limit: int | None = None, report: RecoveryReport | None = None) -> None:
        self.path = path
        self.directory = directory
        self.chunk_refs = chunk_refs
        self.scan_limit = scan_limit
        self.report = report

    def chunks(self) -> Iterator[RawChunk]:
        if self.chunk_refs is None:
            yield from stream_chunks(self.path, self.scan_limit)
            return
        with self.path.open("rb") as f:
            for ref in self.chunk_refs:
                yield read_chunk(self.path, f, ref)


class _Topic:
    def __init__(self, name: str, msgtype: str, decoder: Decoder, from_bag: bool) -> None:
        self.name, self.msgtype, self.decoder, self.from_bag = name, msgtype, decoder, from_bag
        self.count = 0
        self.channels: dict[Path, set[int]] = {}


class BagReader:
    """Read a rosbag2 bag recorded by the rig (MCAP storage).

    Use as a context manager::

        with BagReader("bags/step_wing") as bag:
            corner = bag.arrays(["corner_state"])["/corner_state"]
            corner["stamp_ns"], corner["sprung_disp_m"]

    Topic names may be given without the leading "/". Every problem (missing,
    empty, truncated, corrupt or stale files, a topic not in the bag) is one BagError
    naming the file and the problem.
    """

    def __init__(self, path: str | Path, *, recover: bool = False) -> None:
        self.path = Path(path)
        self.recover = recover
        self._storages: list[_Storage] = []
        self._topics: dict[str, _Topic] = {}
        self._conflicts: dict[str, str] = {}
        self._open = False

    # ---- life cycle ------------------------------------------------------------------------
    def __enter__(self) -> BagReader:
        self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def open(self) -> None:
        if self._open or self._storages:
            raise BagError(self.path, "reader was already opened")
        if not self.path.exists():
            raise BagNotFoundError(self.path, "does not exist")
        if not self.path.is_dir():
            hint = " (give its folder)" if self.path.suffix == ".mcap" else ""
            raise BagNotFoundError(self.path, f"is a file, not a rosbag2 bag folder{hint}")
        if self.recover:
            self._open_recovering()
        else:
            self._open_strict()
        self._build_topics()
        self._open = True

    def close(self) -> None:
        """Nothing stays open between reads; after close only the reading methods refuse."""
        self._open = False

    def _open_strict(self) -> None:
        """metadata.yaml, then each file's structure, then rosbags' checks, then the counts."""
        meta = self.path / "metadata.yaml"
        if not meta.is_file():
            found = sorted(p.name for p in self.path.glob("*.mcap"))
            if found:
                raise BagMetadataError(self.path, f"has no metadata.yaml (storage {', '.join(found)} "
                                       "found: the recording was interrupted?); open with "
                                       "recover=True to read what is complete")
            raise BagNotFoundError(self.path, "has no metadata.yaml and no .mcap file: not a bag")
        info = _load_metadata(meta)
        files = _metadata_files(meta, info)
        if info.get("storage_identifier") != "mcap":
            raise BagCorruptError(self.path, f"storage {info.get('storage_identifier')!r} is not "
                                  "supported: the rig reads MCAP bags")
        if info.get("compression_mode"):
            raise BagCorruptError(self.path, f"compression mode {info['compression_mode']!r} is not "
                                  "supported (use MCAP chunk compression)")
        in_progress = (info.get("custom_data") or {}).get(RECORDING_KEY) == "in_progress"
        for path in files:
            try:
                check_structure(path)
            except BagTruncatedError as err:
                hint = " metadata.yaml says the recording never finished;" if in_progress else ""
                raise BagTruncatedError(path, f"{err.problem};{hint} open with recover=True to read "
                                        "the complete chunks") from None
        try:  # rosbags validates the metadata against the storage
            with Reader(self.path) as reader:
                listed = {c.topic: c.msgcount for c in reader.connections}
        except (ReaderError, FileNotFoundError, KeyError, ValueError) as err:
            raise BagCorruptError(self.path, f"rosbags cannot open it: {err}") from err
        for path in files:
            with path.open("rb") as f:
                directory, refs = read_directory(path, f)
            self._storages.append(_Storage(path, directory, chunk_refs=refs))
        self._check_counts(meta, listed)

    def _check_counts(self, meta: Path, listed: dict[str, int]) -> None:
        """metadata.yaml's counts must be the storage's: else it is stale (or the files were mixed)."""
        stored: dict[str, int] = {}
        for storage in self._storages:
            for cid, count in storage.directory.counts.items():
                channel = storage.directory.channels.get(cid)
                if channel is not None:
                    stored[channel.topic] = stored.get(channel.topic, 0) + count
        stale = sorted((t, listed.get(t, 0), stored.get(t, 0)) for t in set(listed) | set(stored)
                       if listed.get(t, 0) != stored.get(t, 0))
        if stale:
            topic, says, holds = stale[0]
            raise BagMetadataError(meta, f"is stale: it counts {says} messages on {topic}, the storage "
                                   f"holds {holds} (recording not closed cleanly?); open with "
                                   "recover=True to read the storage as it is")

    def _open_recovering(self) -> None:
        """Stream every storage file from its start, trusting no summary or metadata counts."""
        files = storage_files(self.path)
        if not files:
            raise BagNotFoundError(self.path, "holds no .mcap storage file: nothing to recover")
        for path in files:
            scan = scan_storage(path)
            if not scan.report.complete:
                log.warning("%s", scan.report.summary())
            self._storages.append(_Storage(path, scan.directory, scan_limit=scan.limit,
                                           report=scan.report))
        reports = [s.report for s in self._storages if s.report is not None]
        if not sum(r.messages for r in reports) and not all(r.complete for r in reports):
            problems = "; ".join(r.summary() for r in reports)
            raise BagRecoveryError(self.path, f"no complete chunk holds a message ({problems})")

    def _build_topics(self) -> None:
        for storage in self._storages:
            directory = storage.directory
            for cid, channel in directory.channels.items():
                schema = directory.schemas.get(channel.schema_id)
                if schema is None or channel.encoding != "cdr":
                    self._conflicts[channel.topic] = (f"channel {cid} has no ROS 2 schema or is not "
                                                      f"CDR ({channel.encoding!r})")
                    continue
                topic = self._topics.get(channel.topic)
                if topic is None:
                    try:
                        store, from_bag = typestore_for(schema.name, schema.data, schema.encoding)
                        decoder = Decoder(store, schema.name)
                    except (BagTypeError, KeyError) as err:
                        self._conflicts[channel.topic] = f"type {schema.name} cannot be decoded: {err}"
                        continue
                    topic = self._topics[channel.topic] = _Topic(channel.topic, schema.name, decoder,
                                                                 from_bag)
                elif topic.msgtype != schema.name:
                    self._conflicts[channel.topic] = f"recorded as both {topic.msgtype} and {schema.name}"
                    continue
                topic.channels.setdefault(storage.path, set()).add(cid)
                topic.count += directory.counts.get(cid, 0)

    # ---- what is in the bag ----------------------------------------------------------------
    @property
    def topics(self) -> dict[str, TopicInfo]:
        return {name: TopicInfo(name, t.msgtype, t.count, t.decoder.fixed, "bag" if t.from_bag else "package")
                for name, t in sorted(self._topics.items())}

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics.values())

    @property
    def recovery(self) -> list[RecoveryReport]:
        """With recover=True, one report per storage file (complete or not); else empty."""
        return [s.report for s in self._storages if s.report is not None]

    @property
    def recovered_messages(self) -> int | None:
        """With recover=True, the messages found in complete chunks; None otherwise."""
        reports = self.recovery
        return sum(r.messages for r in reports) if reports else None

    # ---- reading -----------------------------------------------------------------------------
    def arrays(self, topics: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """{topic: structured array} for ``topics`` (default: all), rows in record-time order."""
        wanted = self._select(topics)
        out = {t.name: np.empty(t.count, t.decoder.dtype) for t in wanted}
        fill = {t.name: 0 for t in wanted}
        for topic, start, part_len, decode in self._parts(wanted):
            n = fill[topic.name]
            if n + part_len > topic.count:
                raise BagCorruptError(self.path, f"{topic.name} holds more messages than the index "
                                      f"counts ({topic.count})")
            decode(out[topic.name][n:n + part_len])
            fill[topic.name] = n + part_len
        for topic in wanted:
            if fill[topic.name] != topic.count:
                raise BagCorruptError(self.path, f"{topic.name}: the index counts {topic.count} "
                                      f"messages, the chunks hold {fill[topic.name]}")
            out[topic.name] = _time_ordered(out[topic.name])
        return out

    def frames(self, topics: Iterable[str] | None = None) -> dict[str, pd.DataFrame]:
        """{topic: DataFrame} with the columns of ``arrays()`` (fixed arrays split per element)."""
        return {name: to_frame(arr) for name, arr in self.arrays(topics).items()}

    def batches(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, np.ndarray]]:
        """(topic, array) per chunk and topic, in file order: constant memory for any bag."""
        for topic, _start, part_len, decode in self._parts(self._select(topics)):
            arr = np.empty(part_len, topic.decoder.dtype)
            decode(arr)
            yield topic.name, arr

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, int, Any]]:
        """(topic, record time ns, rosbags message object) in file order, for inspection."""
        wanted = self._select(topics)
        for storage in self._storages:
            cids = {cid: t for t in wanted for cid in t.channels.get(storage.path, ())}
            for raw in storage.chunks():
                offsets = self._offsets(storage, raw)
                order = sorted((int(p), cid) for cid, offs in offsets.items() if cid in cids for p in offs)
                buf = np.frombuffer(raw.data, np.uint8)
                for pos, cid in order:
                    head = rows(buf, np.array([pos]), RECORD_HEAD)[0]
                    topic = cids[cid]
                    data = raw.data[pos + RECORD_HEAD_SIZE:pos + 9 + int(head["len"])]
                    yield topic.name, int(head["log_time"]), topic.decoder.store.deserialize_cdr(
                        data, topic.msgtype)

    # ---- internals ---------------------------------------------------------------------------
    def _require_open(self) -> None:
        if not self._open:
            raise BagError(self.path, "bag is not open (use BagReader as a context manager)")

    def _select(self, topics: Iterable[str] | None) -> list[_Topic]:
        self._require_open()
        if topics is None:
            names = list(self._topics)
        else:
            names = [t if t.startswith("/") else f"/{t}" for t in ([topics] if isinstance(topics, str)
                                                                    else topics)]
        for name in names:
            if name in self._conflicts:
                raise BagTypeError(self.path, f"topic {name}: {self._conflicts[name]}")
        missing = [n for n in names if n not in self._topics]
        if missing:
            have = ", ".join(f"{n} ({t.count})" for n, t in sorted(self._topics.items())) or "none"
            raise BagTopicError(self.path, f"has no topic {', '.join(missing)} (topics: {have})")
        return [self._topics[n] for n in dict.fromkeys(names)]

    def _offsets(self, storage: _Storage, raw: RawChunk) -> dict[int, np.ndarray]:
        if raw.offsets is not None:
            return raw.offsets
        try:
            return walk(raw.data)
        except ValueError as err:
            raise BagCorruptError(storage.path, f"damaged chunk: {err}") from err

    def _parts(self, wanted: list[_Topic]) -> Iterator[tuple[_Topic, int, int, Any]]:
        """(topic, index, n, decode(dst)) per chunk and topic; decode fills a length-n array."""
        seen = {t.name: 0 for t in wanted}
        for storage in self._storages:
            cids = {cid: t for t in wanted for cid in t.channels.get(storage.path, ())}
            if not cids:
                continue
            for raw in storage.chunks():
                buf = np.frombuffer(raw.data, np.uint8)
                for cid, offs in self._offsets(storage, raw).items():
                    topic = cids.get(cid)
                    if topic is None or not len(offs):
                        continue
                    starts, lens, log_times = _payloads(storage.path, buf, offs, cid)
                    first = seen[topic.name]
                    seen[topic.name] += len(offs)
                    yield topic, first, len(offs), _decode_call(storage.path, topic, buf, starts, lens,
                                                                log_times, first)


def _payloads(path: Path, buf: np.ndarray, offs: np.ndarray, cid: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CDR payload starts, lengths and record times of the message records at ``offs``."""
    if offs.min() < 0 or offs.max() + RECORD_HEAD_SIZE > len(buf):
        raise BagCorruptError(path, f"message index of channel {cid} points outside its chunk")
    head = rows(buf, offs, RECORD_HEAD)
    size = head["len"].astype(np.int64)
    bad = (head["op"] != OP_MESSAGE) | (head["cid"] != cid) | (size < MESSAGE_FIXED) \
        | (offs + 9 + size > len(buf))
    if bool(bad.any()):
        at = int(offs[np.flatnonzero(bad)[0]])
        raise BagCorruptError(path, f"no valid message record of channel {cid} at chunk byte {at}")
    return offs + RECORD_HEAD_SIZE, size - MESSAGE_FIXED, head["log_time"].astype(np.int64)


def _decode_call(path: Path, topic: _Topic, buf: np.ndarray, starts: np.ndarray, lens: np.ndarray,
                 log_times: np.ndarray, first: int):
    def decode(dst: np.ndarray) -> None:
        try:
            topic.decoder.decode_into(dst, buf, starts, lens, log_times)
        except LayoutError as err:
            raise BagCorruptError(path, f"{topic.name} message {first + err.index} {err}") from err
    return decode


def _time_ordered(arr: np.ndarray) -> np.ndarray:
    times = arr["log_time_ns"]
    if len(times) < 2 or bool(np.all(times[1:] >= times[:-1])):
        return arr
    return arr[np.argsort(times, kind="stable")]


def _load_metadata(meta: Path) -> dict:
    try:
        info = YAML(typ="safe").load(meta.read_text("utf8"))["rosbag2_bagfile_information"]
        if not isinstance(info, dict):
            raise TypeError("rosbag2_bagfile_information is not a mapping")
        return info
    except Exception as err:  # YAML errors, missing keys, wrong types
        raise BagMetadataError(meta, f"is not rosbag2 metadata: {err}") from err


def _metadata_files(meta: Path, info: dict) -> list[Path]:
    try:
        files = [meta.parent / Path(name).name for name in info["relative_file_paths"]]
    except (KeyError, TypeError) as err:
        raise BagMetadataError(meta, f"lists no storage files: {err}") from err
    if not files:
        raise BagMetadataError(meta, "lists no storage files")
    missing = [p.name for p in files if not p.is_file()]
    if missing:
        raise BagMetadataError(meta, f"names storage file(s) that do not exist: {', '.join(missing)}")
    return files


def to_frame(arr: np.ndarray) -> pd.DataFrame:
    """A DataFrame of a structured array; a fixed-array field becomes one column per element."""
    import pandas as pd  # only here: the logger node imports bagio and needs no pandas

    columns: dict[str, np.ndarray] = {}
    for name in arr.dtype.names:
        col = arr[name]
        if col.ndim > 1:
            for i in range(col.shape[1]):
                columns[f"{name}[{i}]"] = col[:, i]
        else:
            columns[name] = col
    return pd.DataFrame(columns)


def read_arrays(path: str | Path, topics: Iterable[str] | None = None, *,
                recover: bool = False) -> dict[str, np.ndarray]:
    """``BagReader(path, recover=recover).arrays(topics)`` in one call."""
    with BagReader(path, recover=recover) as bag:
        return bag.arrays(topics)


def read_frames(path: str | Path, topics: Iterable[str] | None = None, *,
                recover: bool = False) -> dict[str, pd.DataFrame]:
    """``BagReader(path, recover=recover).frames(topics)`` in one call."""
    with BagReader(path, recover=recover) as bag:
        return bag.frames(topics)
