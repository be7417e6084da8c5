"""Decode CDR messages of one type into a numpy structured array, many at a time.

A message whose fields are all primitives, fixed arrays of primitives and at most the
header's ``frame_id`` string ("fixed layout": every rig message except RigEvent)
decodes straight from the raw bytes with precomputed dtypes: no per-message Python.
Any other type decodes per message with rosbags' ``deserialize_cdr`` into the same
kind of array (strings and sequences as object fields).

CDR (XCDR1, little-endian) as ROS 2 writes it: a 4-byte encapsulation header
(``00 01 00 00``), then the fields in order, each aligned to its own size (8 at most)
counted from the first byte *after* the encapsulation header; a string is a uint32
length (including the NUL) and the bytes. After the header's frame_id the offsets of
the remaining fields depend on the string length mod 8, so the tail has one dtype
per residue class r = (position after the string) mod 8.

Output columns: ``log_time_ns`` (record time: receive time for the rig's logger),
``stamp_ns`` (``header.stamp``; ``clock`` for rosgraph_msgs/Clock; the record time
for types without either), then every field by its dotted path (``seq``,
``tire_load_n``...). ``header.stamp.*`` is folded into ``stamp_ns``; ``header.frame_id``
is not kept (read messages with ``BagReader.messages`` to see it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys.store import Typestore

__all__ = ["Decoder", "LayoutError", "make_decoder"]

# ROS primitive -> (numpy format, size); CDR aligns each to its size.
PRIMITIVES: dict[str, tuple[str, int]] = {
    "bool": ("?", 1), "byte": ("u1", 1), "char": ("u1", 1), "int8": ("i1", 1), "uint8": ("u1", 1),
    "int16": ("<i2", 2), "uint16": ("<u2", 2), "int32": ("<i4", 4), "uint32": ("<u4", 4),
    "int64": ("<i8", 8), "uint64": ("<u8", 8), "float32": ("<f4", 4), "float64": ("<f8", 8),
}
HEADER_TYPE = "std_msgs/msg/Header"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
NS = 1_000_000_000


class LayoutError(ValueError):
    """A message's bytes do not fit its type; ``index`` is the message's position in the batch."""

    def __init__(self, index: int, problem: str) -> None:
        self.index = index
        super().__init__(problem)


@dataclass(frozen=True)
class Leaf:
    """One field of the flattened message: a primitive (or fixed array of one) or an object."""

    path: tuple[str, ...]
    kind: str  # "prim" | "string" | "object"
    base: str = ""
    count: int = 0  # 0: scalar; n: fixed array of n

    @property
    def name(self) -> str:
        return ".".join(self.path)

    @property
    def size(self) -> int:
        return PRIMITIVES[self.base][1] * max(self.count, 1)

    @property
    def align(self) -> int:
        return PRIMITIVES[self.base][1]

    def format(self) -> Any:
        fmt = PRIMITIVES[self.base][0] if self.kind == "prim" else "O"
        return (fmt, (self.count,)) if self.kind == "prim" and self.count else fmt


def flatten(store: Typestore, msgtype: str, prefix: tuple[str, ...] = ()) -> list[Leaf]:
    """Every leaf field of ``msgtype`` in CDR order (KeyError for an unknown type)."""
    leaves: list[Leaf] = []
    for name, (nodetype, detail) in store.fielddefs[msgtype][1]:
        path = (*prefix, name)
        if nodetype == Nodetype.BASE:
            base = detail[0]
            if base == "string":
                leaves.append(Leaf(path, "string"))
            elif base in PRIMITIVES:
                leaves.append(Leaf(path, "prim", base))
            else:  # wstring, float128...
                leaves.append(Leaf(path, "object"))
        elif nodetype == Nodetype.NAME:
            leaves.extend(flatten(store, detail, path))
        elif (nodetype == Nodetype.ARRAY and detail[0][0] == Nodetype.BASE
              and detail[0][1][0] in PRIMITIVES):
            leaves.append(Leaf(path, "prim", detail[0][1][0], int(detail[1])))
        else:  # sequences, arrays of strings or of messages
            leaves.append(Leaf(path, "object"))
    return leaves


def _stamp_paths(store: Typestore, msgtype: str) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
    fields = dict(store.fielddefs[msgtype][1])
    if msgtype == CLOCK_TYPE:
        return ("clock", "sec"), ("clock", "nanosec")
    if fields.get("header") == (Nodetype.NAME, HEADER_TYPE):
        return ("header", "stamp", "sec"), ("header", "stamp", "nanosec")
    return None


def _align(pos: int, size: int) -> int:
    return (pos + size - 1) & -size


def _segment(leaves: list[tuple[Leaf, int]], itemsize: int) -> np.dtype:
    return np.dtype({"names": [leaf.name for leaf, _ in leaves],
                     "formats": [leaf.format() for leaf, _ in leaves],
                     "offsets": [off for _, off in leaves], "itemsize": itemsize})


def rows(buf: np.ndarray, starts: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """``dtype`` records at byte offsets ``starts`` of ``buf`` (caller checked the bounds).

    Equally spaced records become a strided view (no copy); others are gathered.
    """
    n, width = len(starts), dtype.itemsize
    if n == 0:
        return np.empty(0, dtype)
    first = int(starts[0])
    step = int(starts[1] - starts[0]) if n > 1 else width
    if step >= width and (n < 3 or bool(np.all(np.diff(starts) == step))):
        return np.ndarray((n,), dtype, buffer=buf, offset=first, strides=(step,))
    index = starts[:, None] + np.arange(width, dtype=np.int64)
    return buf[index].view(dtype).reshape(n)


class Decoder:
    """Decodes batches of one message type into structured arrays of ``self.dtype``."""

    def __init__(self, store: Typestore, msgtype: str) -> None:
        self.store = store
        self.msgtype = msgtype
        leaves = flatten(store, msgtype)
        self.stamp = _stamp_paths(store, msgtype)
        dropped = {("header", "frame_id")} if self.stamp and self.stamp[0][0] == "header" else set()
        if self.stamp:
            dropped.update(self.stamp)
        self.leaves = leaves
        self.columns = [leaf for leaf in leaves if leaf.path not in dropped]
        self.dtype = np.dtype([("log_time_ns", "<i8"), ("stamp_ns", "<i8")]
                              + [(leaf.name, leaf.format()) for leaf in self.columns])
        self.fixed = self._compile(leaves, dropped)

    def _compile(self, leaves: list[Leaf], dropped: set[tuple[str, ...]]) -> bool:
        """Precompute segment dtypes; False if the type has no fixed layout."""
        head: list[tuple[Leaf, int]] = []
        tail: list[Leaf] = []
        string_at: int | None = None
        pos = 0
        for leaf in leaves:
            if leaf.kind == "object" or (leaf.kind == "string" and (string_at is not None
                                                                    or leaf.path not in dropped)):
                return False
            if leaf.kind == "string":
                string_at = pos = _align(pos, 4)
                pos += 4
            elif string_at is None:
                pos = _align(pos, leaf.align)
                head.append((leaf, pos))
                pos += leaf.size
            else:
                tail.append(leaf)
        if string_at is not None:
            head.append((Leaf(("_strlen",), "prim", "uint32"), string_at))
        self.head = _segment(head, pos)
        self.string_at = string_at
        self.tails: list[np.dtype] = []
        for r in range(8):
            p, placed = r, []
            for leaf in tail:
                p = _align(p, leaf.align)
                placed.append((leaf, p - r))
                p += leaf.size
            self.tails.append(_segment(placed, p - r))
        self.tail_width = np.array([t.itemsize for t in self.tails], dtype=np.int64)
        return True

    # ---- decoding ------------------------------------------------------------------------
    def decode_into(self, dst: np.ndarray, buf: np.ndarray, starts: np.ndarray,
                    lens: np.ndarray, log_times: np.ndarray) -> None:
        """Fill ``dst`` (len n) from the n CDR payloads at ``buf[starts[i]:starts[i]+lens[i]]``.

        Raises LayoutError naming the first message that does not fit the type.
        """
        dst["log_time_ns"] = log_times
        if not len(starts):
            return
        if self.fixed and self._little_endian(buf, starts):
            self._decode_fixed(dst, buf, starts, lens)
        else:
            self._decode_each(dst, buf, starts, lens)
        if self.stamp is None:
            dst["stamp_ns"] = dst["log_time_ns"]

    def decode(self, buf: np.ndarray, starts: np.ndarray, lens: np.ndarray,
               log_times: np.ndarray) -> np.ndarray:
        out = np.empty(len(starts), self.dtype)
        self.decode_into(out, buf, starts, lens, log_times)
        return out

    @staticmethod
    def _little_endian(buf: np.ndarray, starts: np.ndarray) -> bool:
        return bool(np.all(buf[starts] == 0) and np.all(buf[starts + 1] == 1))

    def _decode_fixed(self, dst: np.ndarray, buf: np.ndarray, starts: np.ndarray,
                      lens: np.ndarray) -> None:
        body = starts + 4
        _check(lens >= 4 + self.head.itemsize, lens, "is shorter than the fixed fields of its type")
        head = rows(buf, body, self.head)
        if self.string_at is None:
            expected = np.full(len(starts), 4 + self.head.itemsize, dtype=np.int64)
        else:
            strlen = head["_strlen"].astype(np.int64)
            _check(strlen >= 1, lens, "has an empty string without its NUL terminator")
            after = self.string_at + 4 + strlen  # position after the string, from the body start
            _check(4 + after <= lens, lens, "has a string longer than the message")
            residue = after & 7
            expected = 4 + after + self.tail_width[residue]
        _check((lens >= expected) & (lens <= (expected + 3) & -4), lens,
               f"does not have the byte length of {self.msgtype}")
        if self.string_at is not None:
            _check(buf[body + after - 1] == 0, lens, "has a string without its NUL terminator")
        for name in self.head.names:
            if name != "_strlen" and name in dst.dtype.names:
                dst[name] = head[name]
        if self.stamp is not None:
            sec, nsec = (".".join(p) for p in self.stamp)
            dst["stamp_ns"] = head[sec].astype(np.int64) * NS + head[nsec]
        if self.string_at is None or not self.tails[0].names:
            return
        present = np.flatnonzero(np.bincount(residue, minlength=8))
        for r in present:
            tail_dtype = self.tails[r]
            if len(present) == 1:
                part = rows(buf, body + after, tail_dtype)
                for name in tail_dtype.names:
                    dst[name] = part[name]
            else:
                sel = residue == r
                part = rows(buf, (body + after)[sel], tail_dtype)
                for name in tail_dtype.names:
                    dst[name][sel] = part[name]

    def _decode_each(self, dst: np.ndarray, buf: np.ndarray, starts: np.ndarray,
                     lens: np.ndarray) -> None:
        """Per-message fallback through rosbags (variable types, big-endian CDR)."""
        data = buf.data
        deserialize = self.store.deserialize_cdr
        paths = [leaf.path for leaf in self.columns]
        log_times = dst["log_time_ns"].tolist()
        for i, (start, size) in enumerate(zip(starts.tolist(), lens.tolist())):
            try:
                msg = deserialize(bytes(data[start:start + size]), self.msgtype)
            except Exception as err:  # rosbags raises assorted errors on bad bytes
                raise LayoutError(i, f"({size} bytes) does not deserialise as {self.msgtype}: {err}") from err
            stamp_ns = 0
            if self.stamp is not None:
                stamp = _get(msg, self.stamp[0][:-1])
                stamp_ns = int(stamp.sec) * NS + int(stamp.nanosec)
            dst[i] = (log_times[i], stamp_ns, *(_get(msg, path) for path in paths))


def _get(msg: Any, path: tuple[str, ...]) -> Any:
    for name in path:
        msg = getattr(msg, name)
    return msg


def _check(ok: np.ndarray, lens: np.ndarray, problem: str) -> None:
    if not bool(np.all(ok)):
        index = int(np.flatnonzero(~ok)[0])
        raise LayoutError(index, f"({int(lens[index])} bytes) {problem}")


def make_decoder(store: Typestore, msgtype: str) -> Decoder:
    return Decoder(store, msgtype)
