"""Bad input: every broken bag gives one clear BagError naming the file and the problem,
never a wrong result; with recover=True a cut bag gives an exact prefix of the data."""
from __future__ import annotations

import shutil

import numpy as np
import pytest
from bagio.bagdata import TYPES, write_random_bag

from aero_rig_nodes.bagio import (BagCorruptError, BagEmptyError, BagError, BagMetadataError,
                                  BagNotFoundError, BagReader, BagRecoveryError, BagTopicError,
                                  BagTruncatedError, BagWriteError, BagWriter, read_arrays, rig_typestore)

N = 400


@pytest.fixture(scope="module")
def good_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("err") / "good"
    write_random_bag(path, N, seed=11, compression="zstd", chunk_size_bytes=8192)
    return path, read_arrays(path)


def copy_bag(src, dst):
    shutil.copytree(src, dst)
    (dst / f"{src.name}.mcap").rename(dst / f"{dst.name}.mcap")
    meta = dst / "metadata.yaml"
    meta.write_text(meta.read_text().replace(f"{src.name}.mcap", f"{dst.name}.mcap"))
    return dst


def one_line(err: BagError, path) -> str:
    text = str(err)
    assert "\n" not in text and str(path) in text, text
    return text


def same_rows(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal field by field (NaN equal to NaN; object fields by value)."""
    if a.dtype != b.dtype or len(a) != len(b):
        return False
    for name in a.dtype.names:
        if a.dtype[name] == object:
            if a[name].tolist() != b[name].tolist():
                return False
        elif not np.array_equal(a[name], b[name], equal_nan=a.dtype[name].kind == "f"):
            return False
    return True


def chunk_offsets(mcap):
    from mcap.reader import make_reader

    with mcap.open("rb") as f:
        return [c.chunk_start_offset for c in make_reader(f).get_summary().chunk_indexes]


@pytest.mark.parametrize("where", ["header", "first_chunk", "mid_chunk", "chunk_boundary",
                                   "summary", "footer", "last_byte"])
def test_cut_bag_is_refused_then_read_as_an_exact_prefix_with_recover(tmp_path, good_bag, where):
    src, full = good_bag
    bag = copy_bag(src, tmp_path / f"cut_{where}")
    mcap = bag / f"{bag.name}.mcap"
    size = mcap.stat().st_size
    starts = chunk_offsets(mcap)
    cut = {"header": 20, "first_chunk": starts[0] + 100, "mid_chunk": (starts[5] + starts[6]) // 2,
           "chunk_boundary": starts[7], "summary": size - 600, "footer": size - 20,
           "last_byte": size - 1}[where]
    with mcap.open("r+b") as f:
        f.truncate(cut)

    with pytest.raises(BagTruncatedError) as info:
        read_arrays(bag)
    text = one_line(info.value, mcap)
    assert "without the MCAP footer" in text and "recover=True" in text

    if where in ("header", "first_chunk"):
        with pytest.raises(BagRecoveryError) as info:
            read_arrays(bag, recover=True)
        one_line(info.value, bag)
        return
    with BagReader(bag, recover=True) as reader:
        got = reader.arrays()
        (report,) = reader.recovery
    assert not report.complete and report.bytes_total == cut and report.messages == sum(map(len, got.values()))
    assert reader.recovered_messages == report.messages
    for topic, arr in got.items():
        assert same_rows(arr, full[topic][:len(arr)]), topic
    if where in ("summary", "footer", "last_byte"):  # every chunk is intact
        assert {t: len(a) for t, a in got.items()} == {t: len(a) for t, a in full.items()}
    else:
        assert 0 < len(got["/corner_state"]) < N


def test_empty_storage_file(tmp_path, good_bag):
    bag = copy_bag(good_bag[0], tmp_path / "empty")
    mcap = bag / "empty.mcap"
    mcap.write_bytes(b"")
    for recover in (False, True):
        with pytest.raises(BagEmptyError) as info:
            read_arrays(bag, recover=recover)
        assert "is empty (0 bytes)" in one_line(info.value, mcap)


def test_not_an_mcap_file(tmp_path, good_bag):
    bag = copy_bag(good_bag[0], tmp_path / "garbage")
    mcap = bag / "garbage.mcap"
    mcap.write_bytes(np.random.default_rng(0).bytes(5000))
    for recover in (False, True):
        with pytest.raises(BagCorruptError) as info:
            read_arrays(bag, recover=recover)
        assert "not an MCAP file" in one_line(info.value, mcap)


@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_damaged_chunk_data_is_detected_not_decoded(tmp_path, compression):
    path = tmp_path / "damaged"
    write_random_bag(path, 300, seed=2, compression=compression, chunk_size_bytes=8192)
    full = read_arrays(path)
    mcap = path / "damaged.mcap"
    starts = chunk_offsets(mcap)
    data = bytearray(mcap.read_bytes())
    data[(starts[3] + starts[4]) // 2] ^= 0x40  # one bit inside the 4th chunk's data
    mcap.write_bytes(bytes(data))
    with pytest.raises(BagCorruptError) as info:
        read_arrays(path)
    assert f"chunk at byte {starts[3]}" in one_line(info.value, mcap)
    # recovery keeps the three chunks before the damage and says where it stopped
    with BagReader(path, recover=True) as bag:
        got = bag.arrays()
        (report,) = bag.recovery
    assert report.chunks == 3 and "damaged" in report.problem and not report.complete
    assert 0 < len(got["/corner_state"]) < 300
    for topic, arr in got.items():
        assert arr["log_time_ns"].tolist() == full[topic]["log_time_ns"][:len(arr)].tolist()


def test_damaged_summary_is_detected(tmp_path, good_bag):
    bag = copy_bag(good_bag[0], tmp_path / "summary")
    mcap = bag / "summary.mcap"
    data = bytearray(mcap.read_bytes())
    summary_start = int.from_bytes(data[-37 + 9:-37 + 17], "little")
    data[summary_start + 1:summary_start + 9] = (10**9).to_bytes(8, "little")  # absurd record length
    mcap.write_bytes(bytes(data))
    with pytest.raises(BagCorruptError) as info:
        read_arrays(bag)
    one_line(info.value, bag)


def test_missing_metadata_is_refused_and_recover_reads_the_storage(tmp_path, good_bag):
    src, full = good_bag
    bag = copy_bag(src, tmp_path / "nometa")
    (bag / "metadata.yaml").unlink()
    with pytest.raises(BagMetadataError) as info:
        read_arrays(bag)
    text = one_line(info.value, bag)
    assert "no metadata.yaml" in text and "nometa.mcap" in text and "recover=True" in text
    got = read_arrays(bag, recover=True)
    assert got.keys() == full.keys() and all(same_rows(got[t], full[t]) for t in full)


def test_stale_metadata_is_refused(tmp_path, good_bag):
    """metadata.yaml of a recording in progress (counts 0) beside a complete MCAP file."""
    src, _ = good_bag
    bag = copy_bag(src, tmp_path / "stale")
    early = tmp_path / "early"
    with BagWriter(early, topics=TYPES) as writer:
        early_meta = (early / "metadata.yaml").read_text()
        writer.abort()
    (bag / "metadata.yaml").write_text(early_meta.replace("early.mcap", "stale.mcap"))
    with pytest.raises(BagMetadataError) as info:
        read_arrays(bag)
    assert "is stale" in one_line(info.value, bag)
    assert len(read_arrays(bag, recover=True)["/corner_state"]) == N


@pytest.mark.parametrize("text", ["{not yaml: [", "rosbag2_bagfile_information: 3\n", "just: text\n"])
def test_unreadable_metadata(tmp_path, good_bag, text):
    bag = copy_bag(good_bag[0], tmp_path / "badmeta")
    (bag / "metadata.yaml").write_text(text)
    with pytest.raises(BagMetadataError) as info:
        read_arrays(bag)
    one_line(info.value, bag)


def test_metadata_naming_a_missing_storage_file(tmp_path, good_bag):
    bag = copy_bag(good_bag[0], tmp_path / "nofile")
    (bag / "nofile.mcap").rename(bag / "other.mcap")
    with pytest.raises(BagMetadataError) as info:
        read_arrays(bag)
    assert "nofile.mcap" in one_line(info.value, bag)


def test_bag_without_the_needed_topic(good_bag):
    path, _ = good_bag
    with pytest.raises(BagTopicError) as info:
        read_arrays(path, ["/corner_state", "/fl/corner_state"])
    text = one_line(info.value, path)
    assert "/fl/corner_state" in text and "/corner_state (400)" in text


def test_not_a_bag(tmp_path, good_bag):
    with pytest.raises(BagNotFoundError) as info:
        read_arrays(tmp_path / "nothing_here")
    one_line(info.value, tmp_path / "nothing_here")
    mcap = good_bag[0] / f"{good_bag[0].name}.mcap"
    with pytest.raises(BagNotFoundError) as info:
        read_arrays(mcap)
    assert "give its folder" in one_line(info.value, mcap)
    (tmp_path / "plain").mkdir()
    with pytest.raises(BagNotFoundError):
        read_arrays(tmp_path / "plain")


def test_payload_of_the_wrong_type_is_an_error_not_a_value(tmp_path):
    """PostState bytes recorded on a CornerState topic: refused with topic and message index."""
    store = rig_typestore()
    written = write_random_bag(tmp_path / "src", 30, seed=9, topics={"/post_state": TYPES["/post_state"]})
    path = tmp_path / "mixed"
    corner_written = write_random_bag(tmp_path / "src2", 30, seed=9,
                                      topics={"/corner_state": TYPES["/corner_state"]})
    with BagWriter(path, topics={"/corner_state": TYPES["/corner_state"]}) as bag:
        for k, ((t, corner), (_, post)) in enumerate(zip(corner_written["/corner_state"], written["/post_state"])):
            msg, msgtype = (post, TYPES["/post_state"]) if k == 17 else (corner, TYPES["/corner_state"])
            bag.write_raw("/corner_state", t, bytes(store.serialize_cdr(msg, msgtype)))
    with pytest.raises(BagCorruptError) as info:
        read_arrays(path)
    text = one_line(info.value, path)
    assert "/corner_state message 17" in text and "byte length" in text


def test_writer_refuses_what_it_cannot_write(tmp_path):
    (tmp_path / "exists").mkdir()
    with pytest.raises(BagWriteError, match="exists already"):
        BagWriter(tmp_path / "exists")
    with pytest.raises(BagWriteError, match="compression"):
        BagWriter(tmp_path / "a", compression="lz77")
    with pytest.raises(BagWriteError, match="not an absolute ROS name"):
        BagWriter(tmp_path / "b", topics={"corner_state": TYPES["/corner_state"]}).open()
    with pytest.raises(BagWriteError, match="not in the typestore"):
        BagWriter(tmp_path / "c", topics={"/x": "no_pkg/msg/Nothing"}).open()
    with BagWriter(tmp_path / "d", topics={"/clock": TYPES["/clock"]}) as bag:
        with pytest.raises(BagWriteError, match="was not added"):
            bag.write_raw("/other", 1, b"\x00\x01\x00\x00")
        with pytest.raises(BagWriteError, match="already has type"):
            bag.add_topic("/clock", TYPES["/corner_state"])
    with pytest.raises(BagWriteError, match="not open"):
        bag.write_raw("/clock", 1, b"")
