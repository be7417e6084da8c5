"""Encode rows of a structured array as CDR messages of one fixed-layout type, many at a time.

The inverse of ``layout.Decoder`` for the types it decodes without per-message Python
(a Header and fixed-size primitives: every rig message but RigEvent), with an empty
``frame_id``, as the rig's nodes send them. Columns as the decoder returns them:
``stamp_ns`` (folded into ``header.stamp`` or ``clock``) and every field by its dotted
path; a field the rows lack is zero. The bytes are rosbags' ``serialize_cdr`` of the
same message (tested), without building a message object per row: ~30 us a message
with rosbags, well under a microsecond here.
"""
from __future__ import annotations

import numpy as np
from rosbags.typesys.store import Typestore

from .layout import NS, LayoutError, make_decoder

__all__ = ["encode_rows"]


def encode_rows(store: Typestore, msgtype: str, rows: np.ndarray) -> list[bytes]:
    """CDR bytes (little-endian) of each row of ``rows`` as a ``msgtype`` message."""
    dec = make_decoder(store, msgtype)
    if not dec.fixed:
        raise LayoutError(0, f"{msgtype} has no fixed layout: write its messages one at a time")
    n = len(rows)
    head_end = 4 + dec.head.itemsize
    if dec.string_at is None:
        tail, tail_at, size = None, 0, head_end
    else:
        after = dec.string_at + 4 + 1                      # an empty string: its length word and the NUL
        tail = dec.tails[after & 7]
        tail_at, size = 4 + after, 4 + after + tail.itemsize
    buf = np.zeros((n, size), np.uint8)
    buf[:, 1] = 1                                           # encapsulation 00 01 00 00: CDR little-endian
    _fill(np.ndarray((n,), dec.head, buffer=buf, offset=4, strides=(size,)), rows, dec)
    if tail is not None:
        _fill(np.ndarray((n,), tail, buffer=buf, offset=tail_at, strides=(size,)), rows, dec)
    return [row.tobytes() for row in buf]


def _fill(dst: np.ndarray, rows: np.ndarray, dec) -> None:
    stamp = {} if dec.stamp is None else dict(zip((".".join(p) for p in dec.stamp), divmod(rows["stamp_ns"], NS)))
    for name in dst.dtype.names:
        if name == "_strlen":
            dst[name] = 1
        elif name in stamp:
            dst[name] = stamp[name]
        elif name in rows.dtype.names:
            dst[name] = rows[name]
