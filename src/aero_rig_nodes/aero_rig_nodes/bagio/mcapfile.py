"""The few MCAP structures the fast reader needs, parsed with struct and numpy.

rosbags opens and validates a bag; this module then reads each chunk as one block
(decompress, check the CRC) and finds the message records in it, so that a whole
chunk's messages of one channel decode in a few numpy operations. Record layouts are
from the MCAP specification (https://mcap.dev/spec); all integers are little-endian.
"""

from __future__ import annotations

import struct
import sys
from binascii import crc32
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO, NamedTuple

import numpy as np
from lz4.frame import decompress as _lz4_decompress

if sys.version_info >= (3, 14):
    from compression import zstd
else:  # pragma: no cover - Python 3.11 here
    from backports import zstd

from .errors import BagCorruptError, BagEmptyError, BagTruncatedError

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_STATISTICS, OP_DATA_END = 0x07, 0x08, 0x0B, 0x0F
FOOTER_SIZE = 9 + 20 + len(MAGIC)

_OPLEN = struct.Struct("<BQ")
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
_CHUNK_HEAD = struct.Struct("<QQQI")  # message_start_time, message_end_time, uncompressed_size, crc
_CHUNK_INDEX_HEAD = struct.Struct("<QQQQ")  # start, end, chunk_start_offset, chunk_length
_STATS_HEAD = struct.Struct("<QHIIIIQQ")

# A message record's fixed head: opcode, record length, channel, sequence, log and publish time.
RECORD_HEAD = np.dtype([("op", "u1"), ("len", "<u8"), ("cid", "<u2"), ("seq", "<u4"),
                        ("log_time", "<u8"), ("publish_time", "<u8")])
RECORD_HEAD_SIZE = RECORD_HEAD.itemsize  # 31; the CDR payload follows
MESSAGE_FIXED = RECORD_HEAD_SIZE - 9  # 22 bytes of a message record before its data


class SchemaRec(NamedTuple):
    id: int
    name: str
    encoding: str
    data: str


class ChannelRec(NamedTuple):
    id: int
    schema_id: int
    topic: str
    encoding: str


class ChunkRef(NamedTuple):
    """Where one chunk and its message index records sit in the file (from the summary)."""

    offset: int
    length: int
    index_length: int
    compression: str
    uncompressed_size: int


@dataclass
class RawChunk:
    """The uncompressed records of one chunk and, if known, each channel's record offsets."""

    data: bytes
    offsets: dict[int, np.ndarray] | None = None


@dataclass
class Directory:
    """Schemas, channels and per-channel message counts of one storage file."""

    schemas: dict[int, SchemaRec] = field(default_factory=dict)
    channels: dict[int, ChannelRec] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)


def _string(buf: bytes | memoryview, pos: int) -> tuple[str, int]:
    (size,) = _U32.unpack_from(buf, pos)
    end = pos + 4 + size
    if end > len(buf):
        raise ValueError("string runs past its record")
    return bytes(buf[pos + 4:end]).decode("utf-8"), end


def parse_schema(rec: bytes | memoryview) -> SchemaRec:
    (sid,) = _U16.unpack_from(rec, 0)
    name, pos = _string(rec, 2)
    encoding, pos = _string(rec, pos)
    data, _ = _string(rec, pos)
    return SchemaRec(sid, name, encoding, data)


def parse_channel(rec: bytes | memoryview) -> ChannelRec:
    cid, sid = struct.unpack_from("<HH", rec, 0)
    topic, pos = _string(rec, 4)
    encoding, _ = _string(rec, pos)
    return ChannelRec(cid, sid, topic, encoding)


def decompress(data: bytes | memoryview, compression: str, size: int, crc: int) -> bytes:
    """Uncompressed chunk records; ValueError if the size or the CRC (when set) is wrong."""
    if compression == "":
        raw = bytes(data)
    elif compression == "zstd":
        raw = zstd.decompress(data)
    elif compression == "lz4":
        raw = _lz4_decompress(data)
    else:
        raise ValueError(f"unsupported chunk compression {compression!r}")
    if len(raw) != size:
        raise ValueError(f"chunk holds {len(raw)} bytes after decompression, its header says {size}")
    if crc and crc32(raw) != crc:
        raise ValueError("chunk CRC mismatch (damaged data)")
    return raw


def parse_chunk(rec: bytes | memoryview) -> bytes:
    """The records of one chunk record's content (after its opcode and length)."""
    _start, _end, size, crc = _CHUNK_HEAD.unpack_from(rec, 0)
    compression, pos = _string(rec, _CHUNK_HEAD.size)
    (clen,) = _U64.unpack_from(rec, pos)
    pos += 8
    if pos + clen > len(rec):
        raise ValueError("chunk data runs past its record")
    return decompress(memoryview(rec)[pos:pos + clen], compression, size, crc)


def walk(data: bytes, directory: Directory | None = None) -> dict[int, np.ndarray]:
    """Offsets of the message records in a block of records, per channel.

    Schema and channel records found on the way go into ``directory`` (rosbags writes
    them inside the chunks). ValueError if a record runs past the block.
    """
    found: dict[int, list[int]] = {}
    pos, end = 0, len(data)
    unpack, unpack16 = _OPLEN.unpack_from, _U16.unpack_from
    while pos < end:
        if pos + 9 > end:
            raise ValueError(f"record head at byte {pos} runs past the end of the block")
        op, size = unpack(data, pos)
        nxt = pos + 9 + size
        if nxt > end:
            raise ValueError(f"record at byte {pos} (opcode 0x{op:02x}, {size} bytes) runs past the block")
        if op == OP_MESSAGE:
            if size < MESSAGE_FIXED:
                raise ValueError(f"message record at byte {pos} is {size} bytes, shorter than its head")
            cid = unpack16(data, pos + 9)[0]
            lst = found.get(cid)
            if lst is None:
                found[cid] = [pos]
            else:
                lst.append(pos)
        elif directory is not None and op == OP_SCHEMA:
            rec = parse_schema(memoryview(data)[pos + 9:nxt])
            directory.schemas[rec.id] = rec
        elif directory is not None and op == OP_CHANNEL:
            rec = parse_channel(memoryview(data)[pos + 9:nxt])
            directory.channels[rec.id] = rec
        pos = nxt
    return {cid: np.asarray(offs, dtype=np.int64) for cid, offs in found.items()}


def check_structure(path: Path) -> None:
    """Raise a clear BagError if the file is empty, not MCAP, or lacks its footer."""
    try:
        size = path.stat().st_size
        with path.open("rb") as f:
            head = f.read(len(MAGIC))
            if size >= len(MAGIC) * 2:
                f.seek(size - len(MAGIC))
            tail = f.read(len(MAGIC))
    except OSError as err:
        raise BagCorruptError(path, f"cannot read: {err.strerror}") from err
    if size == 0:
        raise BagEmptyError(path, "is empty (0 bytes): nothing was recorded")
    if head != MAGIC[:len(head)]:
        raise BagCorruptError(path, "is not an MCAP file (bad magic at byte 0)")
    if size < 2 * len(MAGIC) + FOOTER_SIZE or tail != MAGIC:
        raise BagTruncatedError(path, f"ends at byte {size} without the MCAP footer: the recording "
                                "was interrupted (logger killed?) or the file was cut")


def read_directory(path: Path, f: BinaryIO) -> tuple[Directory, list[ChunkRef]]:
    """Schemas, channels, counts and chunk list from the summary of a complete file."""
    size = f.seek(0, 2)
    f.seek(size - FOOTER_SIZE)
    footer = f.read(FOOTER_SIZE)
    op, length = _OPLEN.unpack_from(footer, 0)
    if op != OP_FOOTER or length != 20:
        raise BagCorruptError(path, "has an invalid MCAP footer record")
    summary_start, _summary_offsets = struct.unpack_from("<QQ", footer, 9)
    if summary_start == 0:
        raise BagCorruptError(path, "has no MCAP summary section (unindexed file)")
    footer_start = size - FOOTER_SIZE
    if not 8 <= summary_start <= footer_start:
        raise BagCorruptError(path, f"has an MCAP summary offset {summary_start} outside the file")
    f.seek(summary_start)
    summary = f.read(footer_start - summary_start)
    directory, chunks, stats = Directory(), [], None
    pos = 0
    try:
        while pos < len(summary):
            op, length = _OPLEN.unpack_from(summary, pos)
            rec = memoryview(summary)[pos + 9:pos + 9 + length]
            if len(rec) != length:
                raise ValueError(f"summary record at byte {summary_start + pos} runs past the footer")
            if op == OP_SCHEMA:
                schema = parse_schema(rec)
                directory.schemas[schema.id] = schema
            elif op == OP_CHANNEL:
                channel = parse_channel(rec)
                directory.channels[channel.id] = channel
            elif op == OP_CHUNK_INDEX:
                chunks.append(_parse_chunk_index(rec))
            elif op == OP_STATISTICS:
                stats = _parse_statistics(rec)
            pos += 9 + length
    except (struct.error, ValueError, UnicodeDecodeError) as err:
        raise BagCorruptError(path, f"has a damaged MCAP summary: {err}") from err
    if stats is None:
        raise BagCorruptError(path, "has no MCAP statistics record (message counts unknown)")
    directory.counts = stats
    for ref in chunks:
        if ref.offset + ref.length + ref.index_length > summary_start:
            raise BagCorruptError(path, f"chunk index points past the data section (byte {ref.offset})")
    return directory, sorted(chunks, key=lambda c: c.offset)


def _parse_chunk_index(rec: memoryview) -> ChunkRef:
    _start, _end, offset, length = _CHUNK_INDEX_HEAD.unpack_from(rec, 0)
    pos = _CHUNK_INDEX_HEAD.size
    (map_len,) = _U32.unpack_from(rec, pos)
    pos += 4 + map_len
    (index_length,) = _U64.unpack_from(rec, pos)
    compression, pos = _string(rec, pos + 8)
    _compressed, uncompressed = struct.unpack_from("<QQ", rec, pos)
    return ChunkRef(offset, length, index_length, compression, uncompressed)


def _parse_statistics(rec: memoryview) -> dict[int, int]:
    pos = _STATS_HEAD.size
    (map_len,) = _U32.unpack_from(rec, pos)
    pairs = struct.iter_unpack("<HQ", rec[pos + 4:pos + 4 + map_len])
    return {cid: count for cid, count in pairs}


def read_chunk(path: Path, f: BinaryIO, ref: ChunkRef) -> RawChunk:
    """One chunk's records, with per-channel offsets from its message index records."""
    f.seek(ref.offset)
    block = f.read(ref.length + ref.index_length)
    if len(block) != ref.length + ref.index_length:
        raise BagTruncatedError(path, f"chunk at byte {ref.offset} runs past the end of the file")
    try:
        op, length = _OPLEN.unpack_from(block, 0)
        if op != OP_CHUNK or 9 + length != ref.length:
            raise ValueError(f"no chunk record where the index says (opcode 0x{op:02x})")
        data = parse_chunk(memoryview(block)[9:ref.length])
        offsets = _message_index(memoryview(block)[ref.length:]) if ref.index_length else None
    except (struct.error, ValueError, UnicodeDecodeError) as err:
        raise BagCorruptError(path, f"chunk at byte {ref.offset}: {err}") from err
    return RawChunk(data, offsets)


def _message_index(block: memoryview) -> dict[int, np.ndarray]:
    offsets: dict[int, np.ndarray] = {}
    pos = 0
    while pos < len(block):
        op, length = _OPLEN.unpack_from(block, pos)
        if op == OP_MESSAGE_INDEX:
            cid, size = struct.unpack_from("<HI", block, pos + 9)
            if 6 + size > length:
                raise ValueError("message index record runs past its length")
            pairs = np.frombuffer(block, dtype="<u8", count=size // 8, offset=pos + 15)
            offsets[cid] = np.sort(pairs[1::2].astype(np.int64))
        pos += 9 + length
    return offsets
