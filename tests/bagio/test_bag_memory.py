"""Reading streams through the file: memory beyond the result does not grow with the bag."""
from __future__ import annotations

import tracemalloc

from bagio.bagdata import TYPES, write_random_bag

from aero_rig_nodes.bagio import BagReader

NUMERIC = {t: TYPES[t] for t in ("/post_state", "/corner_state", "/aero_load", "/clock")}


def traced_peak(fn) -> tuple[int, object]:
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        start = tracemalloc.get_traced_memory()[0]
        result = fn()
        return tracemalloc.get_traced_memory()[1] - start, result
    finally:
        tracemalloc.stop()


def test_streaming_and_array_reads_use_memory_bounded_by_chunks_not_by_bag(tmp_path):
    small, large = tmp_path / "small", tmp_path / "large"
    write_random_bag(small, 1000, seed=1, topics=NUMERIC, chunk_size_bytes=64 * 1024)
    write_random_bag(large, 8000, seed=2, topics=NUMERIC, chunk_size_bytes=64 * 1024)
    peaks, extra = {}, {}
    for path in (small, large):
        with BagReader(path) as bag:
            bag.arrays(["/clock"])  # warm-up: typestore, decoders
            peaks[path.name], _ = traced_peak(lambda: sum(len(a) for _, a in bag.batches()))
            peak, arrays = traced_peak(bag.arrays)
            extra[path.name] = peak - sum(a.nbytes for a in arrays.values())
    # 8x the messages: the streaming peak stays within a chunk's worth, not 8x
    assert peaks["large"] < 1.5 * peaks["small"] + 256 * 1024, peaks
    assert peaks["large"] < 4 * 1024 * 1024, peaks
    # arrays(): the result plus a bounded working set (chunk, temporaries)
    assert extra["large"] < 1.5 * extra["small"] + 256 * 1024 and extra["large"] < 4 * 1024 * 1024, extra
