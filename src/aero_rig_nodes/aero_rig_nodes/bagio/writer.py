"""BagWriter: a rosbag2 bag (metadata.yaml + MCAP) written as it goes, safe to SIGKILL.

Built on rosbags' rosbag2 Writer with its MCAP storage. What it adds:

* a configurable chunk size (rosbags fixes 1 MiB) and ``flush()``, which closes the
  pending chunk now; each closed chunk is handed to the OS at once, so after a
  SIGKILL the file holds every chunk closed so far. The loss bound is the pending
  chunk: at most ``chunk_size_bytes`` of records, and no more than the time between
  two ``flush()`` calls (the logger node flushes on a timer);
* a CRC32 on every chunk (rosbags writes 0), so damaged data is detected, never decoded;
* an early metadata.yaml (message counts 0, ``custom_data: aero_rig.recording:
  in_progress``), rewritten when a topic is added, so a reader of a killed recording
  finds the storage file and the topic list; ``close()`` replaces it with the final one.
"""

from __future__ import annotations

import os
import struct
from binascii import crc32
from collections import defaultdict
from collections.abc import Mapping
from io import BytesIO, StringIO
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO

from rosbags.interfaces import Connection
from rosbags.rosbag2 import Writer, WriterError
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.rosbag2.storage_mcap import McapWriter, PendingChunk
from rosbags.typesys.store import Typestore
from ruamel.yaml import YAML

from .constants import COMPRESSIONS, DEFAULT_CHUNK_SIZE
from .errors import BagError, BagWriteError
from .typestore import normalize_msgtype, rig_typestore

__all__ = ["BagWriter", "COMPRESSIONS", "DEFAULT_CHUNK_SIZE", "RECORDING_KEY"]

MIN_CHUNK_SIZE = 1024
RECORDING_KEY = "aero_rig.recording"  # custom_data: "in_progress" early, "complete" at close
BAG_VERSION = 9  # rosbag2 metadata version of Jazzy
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_CHUNK_HEAD = struct.Struct("<QQQI")
_OPLEN = struct.Struct("<BQ")
_NEVER = 2**63 - 1


class _McapStorage(McapWriter):
    """rosbags' MCAP storage with a chosen chunk size, chunk CRCs and a flush per chunk."""

    chunk_size = 1 << 20
    fsync = False

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        chunk = self.chunk
        cid = connection.id
        self.message_start_time = min(timestamp, self.message_start_time)
        self.message_end_time = max(timestamp, self.message_end_time)
        self.channel_stats[cid] += 1
        chunk.message_start_time = min(timestamp, chunk.message_start_time)
        chunk.message_end_time = max(timestamp, chunk.message_end_time)
        bio = chunk.bio
        chunk.msgs[cid].append((timestamp, bio.tell()))
        bio.write(_MESSAGE_HEAD.pack(0x05, 22 + len(data), cid, 0, timestamp, timestamp))
        bio.write(data)
        if bio.tell() >= self.chunk_size:
            self.close_chunk()

    def close_chunk(self) -> None:
        """Write the pending chunk and its message indexes, then hand them to the OS.

        Same records as rosbags' ``close_chunk``, plus the chunk CRC and the flush.
        """
        chunk = self.chunk
        raw = chunk.bio.getvalue()
        start, end = (chunk.message_start_time, chunk.message_end_time) if chunk.msgs else (0, 0)
        compressed = self.compressor(raw)
        codec = self.compression.encode()
        chunk_start = self.bio.tell()
        _record(self.bio, 0x06, b"".join((
            _CHUNK_HEAD.pack(start, end, len(raw), crc32(raw)),
            struct.pack("<I", len(codec)), codec, struct.pack("<Q", len(compressed)), compressed)))
        chunk_end = self.bio.tell()

        offsets: list[tuple[int, int]] = []
        for cid, msgs in chunk.msgs.items():
            offsets.append((cid, self.bio.tell()))
            flat = [value for pair in msgs for value in pair]
            _record(self.bio, 0x07, struct.pack(f"<HI{len(flat)}Q", cid, 8 * len(flat), *flat))

        index = b"".join((
            struct.pack("<QQQQI", start, end, chunk_start, chunk_end - chunk_start, 10 * len(offsets)),
            b"".join(struct.pack("<HQ", cid, offset) for cid, offset in offsets),
            struct.pack("<QI", self.bio.tell() - chunk_end, len(codec)), codec,
            struct.pack("<QQ", len(compressed), len(raw))))
        rec = BytesIO()
        rec.write(index)
        self.chunks.append(rec)  # rosbags' close() writes these as the summary's chunk indexes

        self.chunk = PendingChunk(_NEVER, 0, BytesIO(), defaultdict(list))
        self.bio.flush()
        if self.fsync:
            os.fsync(self.bio.fileno())


def _record(bio: BinaryIO, op: int, payload: bytes) -> None:
    bio.write(_OPLEN.pack(op, len(payload)))
    bio.write(payload)


class _Rosbag2Writer(Writer):
    STORAGE_PLUGINS = {StoragePlugin.MCAP: _McapStorage}


class BagWriter:
    """Write a rosbag2 bag with MCAP storage, one raw CDR message at a time.

    Use as a context manager::

        with BagWriter(path, topics={"/corner_state": "aero_rig_msgs/msg/CornerState"},
                       compression="zstd") as bag:
            bag.write_raw("/corner_state", receive_time_ns, cdr_bytes)

    ``path`` is the bag folder to create; an existing path is refused. ``topics`` maps
    absolute topic names to message types (``pkg/msg/Name``); more can be added with
    ``add_topic``. ``compression`` is "none" or "zstd" (zstd chunks: MCAP-native, read by
    rosbags, rosbag2 and Foxglove). Leaving the ``with`` block closes the bag, also
    after an exception, so what was written stays readable.
    """

    def __init__(self, path: str | Path, *, topics: Mapping[str, str] | None = None,
                 compression: str = "none", chunk_size_bytes: int = DEFAULT_CHUNK_SIZE,
                 typestore: Typestore | None = None, fsync: bool = False) -> None:
        self.path = Path(path)
        if compression not in COMPRESSIONS:
            raise BagWriteError(self.path, f"compression {compression!r} is not one of {COMPRESSIONS}")
        if int(chunk_size_bytes) < MIN_CHUNK_SIZE:
            raise BagWriteError(self.path, f"chunk_size_bytes {chunk_size_bytes} is below {MIN_CHUNK_SIZE}")
        if self.path.exists():
            raise BagWriteError(self.path, "exists already; a bag is never overwritten")
        self.compression = compression
        self.chunk_size_bytes = int(chunk_size_bytes)
        self.fsync = fsync
        self.typestore = typestore or rig_typestore()
        self._initial = dict(topics or {})
        self._writer: _Rosbag2Writer | None = None
        self._connections: dict[str, Connection] = {}
        self._types: dict[str, str] = {}
        self._stores: dict[str, Typestore] = {}
        self._closed = False

    # ---- life cycle -------------------------------------------------------------------
    def open(self) -> BagWriter:
        """Create the bag folder, the MCAP file and the early metadata.yaml."""
        if self._writer is not None or self._closed:
            raise BagWriteError(self.path, "writer was already opened")
        writer = _Rosbag2Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        if self.compression == "zstd":
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            writer.open()
        except (WriterError, OSError) as err:
            raise BagWriteError(self.path, f"cannot create the bag: {err}") from err
        storage = writer.storage
        assert isinstance(storage, _McapStorage)
        storage.chunk_size = self.chunk_size_bytes
        storage.fsync = self.fsync
        storage.bio.flush()  # the MCAP magic and header are on disk from the start
        self._writer = writer
        try:
            for topic, msgtype in self._initial.items():
                self._add(topic, msgtype, self.typestore)
            self._write_early_metadata()
        except BaseException:
            self.abort()
            raise
        return self

    def close(self) -> None:
        """Write the last chunk, the MCAP summary and footer, and the final metadata.yaml."""
        writer, self._writer = self._writer, None
        if writer is None:
            return
        self._closed = True
        writer.set_custom_data(RECORDING_KEY, "complete")
        try:
            writer.close()
        except Exception as err:
            try:
                writer.abort()
            finally:
                raise BagWriteError(self.path, f"closing the bag failed: {err}") from err

    def abort(self) -> None:
        """Stop without a summary: the file keeps every chunk flushed so far (recoverable)."""
        writer, self._writer = self._writer, None
        self._closed = True
        if writer is not None:
            writer.abort()

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._writer is None:
            return
        try:
            self.close()
        except BagError:
            if exc_type is None:
                raise

    # ---- topics and messages -------------------------------------------------------------
    def add_topic(self, topic: str, msgtype: str, *, typestore: Typestore | None = None) -> None:
        """Register a topic (absolute name) with its message type; new topics may come late.

        ``typestore`` overrides the writer's store for this topic's definition.
        """
        self._require_open()
        self._add(topic, msgtype, typestore or self.typestore)
        self._write_early_metadata()

    def write_raw(self, topic: str, stamp_ns: int, data: bytes | memoryview) -> None:
        """Append one CDR-serialised message; ``stamp_ns`` is the record (receive) time."""
        writer = self._writer
        if writer is None:
            raise BagWriteError(self.path, "write to a bag that is not open")
        try:
            connection = self._connections[topic]
        except KeyError:
            raise BagWriteError(self.path, f"topic {topic!r} was not added "
                                f"(known: {sorted(self._connections)})") from None
        try:
            writer.write(connection, stamp_ns, data)
        except (OSError, WriterError) as err:
            raise BagWriteError(self.path, f"writing to {topic} failed: {err}") from err

    def write(self, topic: str, stamp_ns: int, msg: Any) -> None:
        """Serialise a rosbags message object with the typestore, then ``write_raw``."""
        msgtype = self._types.get(topic)
        if msgtype is None:
            raise BagWriteError(self.path, f"topic {topic!r} was not added")
        self.write_raw(topic, stamp_ns, bytes(self._stores[topic].serialize_cdr(msg, msgtype)))

    def set_custom_data(self, key: str, value: str) -> None:
        """A key/value for metadata.yaml ``custom_data`` (written at close)."""
        writer = self._require_open()
        try:
            writer.set_custom_data(key, str(value))
        except WriterError as err:
            raise BagWriteError(self.path, str(err)) from err

    def flush(self) -> bool:
        """Close the pending chunk now (bounds what a SIGKILL can lose); True if one was written."""
        writer = self._require_open()
        storage = writer.storage
        assert isinstance(storage, _McapStorage)
        if not storage.chunk.bio.tell():
            return False
        try:
            storage.close_chunk()
        except OSError as err:
            raise BagWriteError(self.path, f"flushing a chunk failed: {err}") from err
        return True

    # ---- state ---------------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self._writer is not None

    @property
    def storage_path(self) -> Path:
        return self.path / f"{self.path.name}.mcap"

    @property
    def topics(self) -> dict[str, str]:
        """{topic: message type} registered so far."""
        return dict(self._types)

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic (including any still in the pending chunk)."""
        if self._writer is None:
            return {t: 0 for t in self._types}
        return {c.topic: self._writer.counts[c.id] for c in self._connections.values()}

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    def pending_bytes(self) -> int:
        """Bytes of records in the chunk not yet on disk (what a SIGKILL now would lose)."""
        if self._writer is None:
            return 0
        storage = self._writer.storage
        assert isinstance(storage, _McapStorage)
        return storage.chunk.bio.tell()

    # ---- internals -----------------------------------------------------------------------
    def _require_open(self) -> _Rosbag2Writer:
        if self._writer is None:
            raise BagWriteError(self.path, "bag is not open")
        return self._writer

    def _add(self, topic: str, msgtype: str, store: Typestore) -> None:
        if not topic.startswith("/") or topic.endswith("/") or "//" in topic:
            raise BagWriteError(self.path, f"topic {topic!r} is not an absolute ROS name")
        msgtype = normalize_msgtype(msgtype)
        if topic in self._types:
            if self._types[topic] != msgtype:
                raise BagWriteError(self.path, f"topic {topic} already has type {self._types[topic]}, "
                                    f"not {msgtype}")
            return
        if msgtype not in store.fielddefs:
            raise BagWriteError(self.path, f"topic {topic}: message type {msgtype} is not in the typestore")
        writer = self._require_open()
        try:
            self._connections[topic] = writer.add_connection(topic, msgtype, typestore=store)
        except (WriterError, OSError) as err:
            raise BagWriteError(self.path, f"adding topic {topic} failed: {err}") from err
        self._types[topic] = msgtype
        self._stores[topic] = store

    def _write_early_metadata(self) -> None:
        """metadata.yaml for a recording in progress: files and topics, counts 0."""
        writer = self._require_open()
        name = self.storage_path.name
        zero = {"nanoseconds": 0}
        info = {
            "version": BAG_VERSION,
            "storage_identifier": "mcap",
            "relative_file_paths": [name],
            "duration": zero,
            "starting_time": {"nanoseconds_since_epoch": 0},
            "message_count": 0,
            "topics_with_message_count": [
                {"topic_metadata": {"name": c.topic, "type": c.msgtype, "serialization_format": "cdr",
                                    "offered_qos_profiles": [], "type_description_hash": c.digest},
                 "message_count": 0}
                for c in writer.connections
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [{"path": name, "starting_time": {"nanoseconds_since_epoch": 0},
                       "duration": zero, "message_count": 0}],
            "custom_data": {RECORDING_KEY: "in_progress"},
            "ros_distro": "rosbags",
        }
        yaml = YAML(typ="safe")
        yaml.default_flow_style = False
        text = StringIO()
        yaml.dump({"rosbag2_bagfile_information": info}, text)
        meta = self.path / "metadata.yaml"
        tmp = meta.with_suffix(".yaml.tmp")
        try:
            tmp.write_text(text.getvalue(), "utf8")
            tmp.replace(meta)
        except OSError as err:
            raise BagWriteError(self.path, f"writing metadata.yaml failed: {err}") from err
