"""Read what a killed logger left: an MCAP file without summary or footer.

The mcap library's streaming reader walks the file record by record from the start;
it stops at the first record that is cut short or damaged. Everything before it is
complete: every chunk up to there passed its length and CRC checks. Two uses:

* ``BagReader(path, recover=True)`` reads such a file directly (``scan_storage`` once
  for the counts, then ``stream_chunks`` for the data), and reports what it found;
* ``recover_bag(src)`` rewrites it into a new, valid bag (MCAP with summary plus a
  complete metadata.yaml) that any rosbag2 tool reads.

What is lost is the tail after the last complete chunk: the logger's pending chunk
(at most its ``chunk_size_bytes``, at most ``flush_period_s`` of messages).
"""

from __future__ import annotations

import logging
import struct
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, NamedTuple

from mcap.exceptions import InvalidMagic, McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from ruamel.yaml import YAML

from .errors import BagCorruptError, BagEmptyError, BagError, BagNotFoundError, BagRecoveryError, \
    BagWriteError
from .mcapfile import ChannelRec, Directory, RawChunk, SchemaRec, decompress, walk
from .typestore import typestore_for
from .writer import DEFAULT_CHUNK_SIZE, BagWriter

__all__ = ["RecoveryReport", "scan_storage", "stream_chunks", "recover_bag", "storage_files"]

log = logging.getLogger(__name__)
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_LOOSE_BLOCK = 1 << 20  # un-chunked messages are decoded in blocks of about this size
_RECORD_LIMIT = 1 << 31


class RecoveryReport(NamedTuple):
    """What a streaming scan of one storage file found."""

    path: Path
    complete: bool  # the footer was reached: nothing is missing
    messages: int
    topics: dict[str, int]
    chunks: int
    bytes_used: int  # end of the last complete record
    bytes_total: int
    problem: str  # why the scan stopped early ("" when complete)

    def summary(self) -> str:
        """One line for a log or a report."""
        if self.complete:
            return f"{self.path}: complete, {self.messages} messages in {self.chunks} chunks"
        lost = self.bytes_total - self.bytes_used
        dropped = f"; the last {lost} bytes dropped" if lost else ""
        return (f"{self.path}: recovered {self.messages} messages in {self.chunks} complete chunks "
                f"(bytes 0-{self.bytes_used} of {self.bytes_total}{dropped}: {self.problem})")


class _Cut(Exception):
    """The file (or the trusted prefix) ends inside a record."""


class _Exact:
    """File reader for mcap's StreamReader: a short read raises, the position is tracked.

    (The library returns short data at the end of a cut file rather than failing.)
    """

    def __init__(self, f: BinaryIO, limit: int) -> None:
        self.f, self.limit, self.pos = f, limit, 0

    def read(self, size: int = -1) -> bytes:
        if size < 0:
            size = self.limit - self.pos
        if self.pos + size > self.limit:
            raise _Cut(self.pos)
        data = self.f.read(size)
        if len(data) != size:
            raise _Cut(self.pos)
        self.pos += size
        return data


@dataclass
class StreamScan:
    """Result of ``scan_storage``: the directory of the readable prefix and the report."""

    directory: Directory
    report: RecoveryReport
    limit: int  # bytes of the file that are trusted
    loose: int = 0  # messages outside chunks


class _Stream(StreamReader):
    """mcap's StreamReader, skipping message index records (``walk`` finds the messages;
    parsing the index entry by entry in Python would take most of the time)."""

    def _read_record(self, opcode: int, length: int) -> Any:
        if opcode == Opcode.MESSAGE_INDEX:
            self._stream.read(length)
            return _SKIPPED  # still yielded, so the scan knows this record is complete
        return super()._read_record(opcode, length)


class _Skipped:
    """Stands for a record read but not parsed."""


_SKIPPED = _Skipped()


def _records(path: Path, limit: int) -> Iterator[tuple[Any, int]]:
    """(record, end offset) for each complete record; _Cut/McapError/ValueError end it."""
    with path.open("rb") as f:
        exact = _Exact(f, limit)
        reader = _Stream(exact, emit_chunks=True, record_size_limit=_RECORD_LIMIT)
        for record in reader.records:
            yield record, exact.pos


def scan_storage(path: Path) -> StreamScan:
    """Walk one MCAP file up to its last complete record; count messages per channel."""
    size = path.stat().st_size
    if size == 0:
        raise BagEmptyError(path, "is empty (0 bytes): nothing was recorded")
    directory = Directory()
    counts: dict[int, int] = defaultdict(int)
    chunks = loose = 0
    good_end, complete, footer, problem = 0, False, False, ""
    try:
        for record, end in _records(path, size):
            if isinstance(record, Chunk):
                try:
                    data = decompress(record.data, record.compression, record.uncompressed_size,
                                      record.uncompressed_crc)
                    offsets = walk(data, directory)
                except ValueError as err:
                    problem = f"chunk ending at byte {end} is damaged ({err})"
                    break
                for cid, offs in offsets.items():
                    counts[cid] += len(offs)
                chunks += 1
            elif isinstance(record, Schema):
                directory.schemas[record.id] = SchemaRec(record.id, record.name, record.encoding,
                                                         record.data.decode("utf-8"))
            elif isinstance(record, Channel):
                directory.channels[record.id] = ChannelRec(record.id, record.schema_id, record.topic,
                                                           record.message_encoding)
            elif isinstance(record, Message):
                counts[record.channel_id] += 1
                loose += 1
            elif isinstance(record, Footer):
                footer = True
            good_end = end
        else:
            complete = footer  # the closing magic after the footer was read too
    except InvalidMagic as err:
        raise BagCorruptError(path, "is not an MCAP file (bad magic at byte 0)") from err
    except _Cut:
        problem = ("the file ends after its last complete record, without summary or footer"
                   if good_end == size else
                   f"the record after byte {good_end} is cut short by the end of the file")
        if good_end == 0:
            raise BagRecoveryError(path, f"is cut inside its MCAP header ({size} bytes): "
                                   "nothing was recorded") from None
    except (McapError, struct.error, ValueError, UnicodeDecodeError) as err:
        problem = f"damaged record after byte {good_end} ({err})"
    if footer and not complete:
        problem = "the MCAP footer is there but its closing magic is cut (all data intact)"
    if complete:
        good_end, problem = size, ""
    directory.counts = dict(counts)
    topics: dict[str, int] = defaultdict(int)
    for cid, count in counts.items():
        channel = directory.channels.get(cid)
        topics[channel.topic if channel else f"<channel {cid}>"] += count
    report = RecoveryReport(path, complete, sum(counts.values()), dict(topics), chunks,
                            good_end, size, problem)
    return StreamScan(directory, report, good_end, loose)


def stream_chunks(path: Path, limit: int) -> Iterator[RawChunk]:
    """The records of every complete chunk in the first ``limit`` bytes, in file order.

    Messages outside chunks come as blocks of re-encoded message records.
    """
    loose: list[bytes] = []
    size = 0
    try:
        for record, _end in _records(path, limit):
            if isinstance(record, Chunk):
                if loose:
                    yield RawChunk(b"".join(loose))
                    loose, size = [], 0
                try:
                    data = decompress(record.data, record.compression, record.uncompressed_size,
                                      record.uncompressed_crc)
                except ValueError as err:
                    raise BagCorruptError(path, f"chunk changed since it was scanned: {err}") from err
                yield RawChunk(data)
            elif isinstance(record, Message):
                loose.append(_MESSAGE_HEAD.pack(0x05, 22 + len(record.data), record.channel_id,
                                                record.sequence, record.log_time, record.publish_time))
                loose.append(record.data)
                size += 31 + len(record.data)
                if size >= _LOOSE_BLOCK:
                    yield RawChunk(b"".join(loose))
                    loose, size = [], 0
    except _Cut:
        pass  # the trusted prefix ends here, as the scan found
    except (McapError, struct.error, ValueError, UnicodeDecodeError) as err:
        raise BagCorruptError(path, f"changed since it was scanned: {err}") from err
    if loose:
        yield RawChunk(b"".join(loose))


def storage_files(bag: Path) -> list[Path]:
    """The bag's storage files: from metadata.yaml when it names existing files, else *.mcap."""
    meta = bag / "metadata.yaml"
    if meta.is_file():
        try:
            info = YAML(typ="safe").load(meta.read_text("utf8"))["rosbag2_bagfile_information"]
            files = [bag / Path(name).name for name in info["relative_file_paths"]]
            if files and all(p.is_file() for p in files):
                return files
        except Exception:  # unreadable or stale metadata: fall back to what is on disk
            pass
    return sorted(bag.glob("*.mcap"))


def recover_bag(src: str | Path, dst: str | Path | None = None, *, compression: str = "zstd",
                chunk_size_bytes: int = DEFAULT_CHUNK_SIZE) -> list[RecoveryReport]:
    """Rewrite an interrupted recording ``src`` into a valid bag ``dst``.

    ``dst`` defaults to ``<src>_recovered`` beside it and must not exist. Every
    message of every complete chunk is copied with its record time; the types come
    from the definitions stored in the file. Returns one report per storage file
    (each says how many messages were recovered); BagRecoveryError if none were.
    """
    src = Path(src)
    if not src.is_dir():
        raise BagNotFoundError(src, "is not a bag folder")
    dst = Path(dst) if dst is not None else src.with_name(f"{src.name}_recovered")
    if dst.exists():
        raise BagWriteError(dst, "exists already; choose another destination")
    files = storage_files(src)
    if not files:
        raise BagRecoveryError(src, "holds no .mcap storage file")
    scans = [scan_storage(p) for p in files]
    if not sum(s.report.messages for s in scans):
        raise BagRecoveryError(src, "no complete chunk holds a message: "
                               + "; ".join(s.report.problem or "no messages" for s in scans))
    try:
        with BagWriter(dst, compression=compression, chunk_size_bytes=chunk_size_bytes) as out:
            for path, scan in zip(files, scans):
                _copy(path, scan, out)
    except BagError:
        raise
    except Exception as err:
        raise BagRecoveryError(src, f"rewriting into {dst} failed: {err}") from err
    for scan in scans:
        log.warning("%s", scan.report.summary())
    return [s.report for s in scans]


def _copy(path: Path, scan: StreamScan, out: BagWriter) -> None:
    topics: dict[int, str] = {}
    for cid, channel in scan.directory.channels.items():
        schema = scan.directory.schemas.get(channel.schema_id)
        if schema is None or not scan.directory.counts.get(cid):
            continue
        store, _ = typestore_for(schema.name, schema.data, schema.encoding)
        out.add_topic(channel.topic, schema.name, typestore=store)
        topics[cid] = channel.topic
    for raw in stream_chunks(path, scan.limit):
        data = memoryview(raw.data)
        order = sorted((int(pos), cid) for cid, offs in walk(raw.data).items() if cid in topics
                       for pos in offs)
        for pos, cid in order:
            _, size, _, _, log_time, _ = _MESSAGE_HEAD.unpack_from(data, pos)
            out.write_raw(topics[cid], log_time, data[pos + 31:pos + 9 + size])
