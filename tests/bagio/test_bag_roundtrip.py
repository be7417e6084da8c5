"""Round trips: what BagWriter writes, BagReader's numpy decoder reads back exactly as
rosbags' own AnyReader + deserialize_cdr (and rclpy, and the mcap library) see it."""
from __future__ import annotations

import math

import numpy as np
import pytest
from bagio.bagdata import NS, TYPES, assert_rows_match, reference, write_random_bag
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from aero_rig_nodes.bagio import BagReader, BagWriter, read_arrays, read_frames, rig_typestore


@pytest.fixture(scope="module")
def random_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("rt") / "random"
    written = write_random_bag(path, 1500, seed=1, compression="zstd")
    return path, written


@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_numpy_decoder_matches_rosbags_deserialize_field_by_field(tmp_path, compression):
    path = tmp_path / "bag"
    write_random_bag(path, 800, seed=7, compression=compression, chunk_size_bytes=4096)
    ref = reference(path)
    arrays = read_arrays(path)
    assert set(arrays) == set(TYPES)
    for topic, expected in ref.items():
        assert_rows_match(arrays[topic], expected)


def test_frame_ids_of_every_length_mod_8_exercise_each_alignment_class(random_bag):
    path, written = random_bag
    lengths = {len(msg.header.frame_id) % 8 for _, msg in written["/corner_state"]}
    assert lengths == set(range(8))  # all 8 residue classes occur, mixed within chunks
    with BagReader(path) as bag:
        info = bag.topics
        arrays = bag.arrays()
    assert info["/corner_state"].fixed and info["/post_state"].fixed and info["/clock"].fixed
    assert not info["/rig_events"].fixed  # strings: per-message fallback
    for topic, expected in written.items():
        assert_rows_match(arrays[topic], expected)


def test_written_values_survive_unchanged(random_bag):
    """Against the generator's own objects, not a reader: seq, stamps, extreme floats."""
    path, written = random_bag
    corner = read_arrays(path, ["corner_state"])["/corner_state"]
    want = written["/corner_state"]
    assert corner["seq"].tolist() == list(range(len(want)))
    assert corner["tire_load_n"].tolist() == [m.tire_load_n for _, m in want]
    assert corner["stamp_ns"].tolist() == [m.header.stamp.sec * NS + m.header.stamp.nanosec for _, m in want]
    assert corner["log_time_ns"].tolist() == [t for t, _ in want]


@pytest.mark.ros
def test_rclpy_serialized_messages_decode_identically(tmp_path):
    from aero_rig_msgs.msg import AeroLoad, CornerState, PostState
    from rclpy.serialization import serialize_message

    rng = np.random.default_rng(3)
    msgs = []
    path = tmp_path / "rclpy"
    with BagWriter(path, topics={"/post_state": TYPES["/post_state"],
                                 "/corner_state": TYPES["/corner_state"],
                                 "/aero_load": TYPES["/aero_load"]}) as bag:
        for k in range(300):
            post = PostState(seq=k, corner=k % 4, mode=k % 2, displacement_m=float(rng.normal()),
                             velocity_mps=float(rng.normal()), acceleration_mps2=math.inf if k == 5 else 1.0,
                             command_m=math.nan if k == 7 else float(rng.normal()))
            post.header.frame_id = "x" * (k % 11)
            post.header.stamp.sec, post.header.stamp.nanosec = k, 999_999_999 - k
            corner = CornerState(seq=k, corner=3, sprung_disp_m=float(rng.normal()), tire_load_n=-float(k))
            corner.header.frame_id = "corner" * (k % 3)
            aero = AeroLoad(seq=k, loader=2, total_force_n=float(rng.normal()), air_speed_mps=50.0)
            for topic, msg in (("/post_state", post), ("/corner_state", corner), ("/aero_load", aero)):
                bag.write_raw(topic, 10 * k + 1, serialize_message(msg))
            msgs.append((post, corner, aero))
    arrays = read_arrays(path)
    post, corner, aero = arrays["/post_state"], arrays["/corner_state"], arrays["/aero_load"]
    for k, (p, c, a) in enumerate(msgs):
        assert post["stamp_ns"][k] == p.header.stamp.sec * NS + p.header.stamp.nanosec
        for name in ("seq", "corner", "mode", "displacement_m", "velocity_mps", "acceleration_mps2"):
            assert post[name][k] == getattr(p, name), (k, name)
        assert (math.isnan(post["command_m"][k]) if k == 7 else post["command_m"][k] == p.command_m)
        assert corner["sprung_disp_m"][k] == c.sprung_disp_m and corner["tire_load_n"][k] == c.tire_load_n
        assert aero["total_force_n"][k] == a.total_force_n and aero["loader"][k] == 2
    assert_rows_match(post, reference(path)["/post_state"])


def test_big_endian_cdr_takes_the_per_message_path_and_decodes(tmp_path):
    store = rig_typestore()
    path = tmp_path / "be"
    written = write_random_bag(tmp_path / "le", 50, seed=4, topics={"/corner_state": TYPES["/corner_state"]})
    with BagWriter(path, topics={"/corner_state": TYPES["/corner_state"]}) as bag:
        for t, msg in written["/corner_state"]:
            bag.write_raw("/corner_state", t, bytes(store.serialize_cdr(msg, TYPES["/corner_state"],
                                                                        little_endian=False)))
    assert_rows_match(read_arrays(path)["/corner_state"], written["/corner_state"])


def test_record_times_out_of_order_come_back_sorted_like_rosbags(tmp_path):
    store = rig_typestore()
    path = tmp_path / "unordered"
    rng = np.random.default_rng(5)
    times = rng.permutation(400) * 1000 + 17
    times[10] = times[11]  # a tie: rosbags keeps file order, so must we
    clock = store.types["rosgraph_msgs/msg/Clock"]
    stamp = store.types["builtin_interfaces/msg/Time"]
    with BagWriter(path, topics={"/clock": TYPES["/clock"]}, chunk_size_bytes=1024) as bag:
        for k, t in enumerate(times):
            bag.write("/clock", int(t), clock(clock=stamp(sec=k, nanosec=0)))
    arr = read_arrays(path)["/clock"]
    assert np.all(np.diff(arr["log_time_ns"]) >= 0)
    assert_rows_match(arr, reference(path)["/clock"])


def test_batches_stream_the_same_rows_and_frames_have_the_same_columns(random_bag):
    path, written = random_bag
    with BagReader(path) as bag:
        arrays = bag.arrays()
        parts: dict[str, list] = {}
        for topic, part in bag.batches(["/corner_state", "clock"]):
            parts.setdefault(topic, []).append(part)
        frames = bag.frames(["/post_state"])
        events = list(bag.messages(["/rig_events"]))
    assert set(parts) == {"/corner_state", "/clock"} and len(parts["/corner_state"]) > 5
    for topic, chunks in parts.items():
        assert np.array_equal(np.concatenate(chunks), arrays[topic])
    frame = frames["/post_state"]
    assert list(frame.columns) == list(arrays["/post_state"].dtype.names)
    assert np.array_equal(frame["displacement_m"].to_numpy(), arrays["/post_state"]["displacement_m"])
    assert [m.text for _, _, m in events] == [m.text for _, m in written["/rig_events"]]
    assert [t for _, t, _ in events] == [t for t, _ in written["/rig_events"]]


def test_read_frames_one_call(random_bag):
    path, _ = random_bag
    frames = read_frames(path, ["/aero_load"])
    assert list(frames) == ["/aero_load"] and len(frames["/aero_load"]) == 1500


def test_a_second_mcap_implementation_reads_the_bag(random_bag):
    """The mcap library (the one Foxglove-style tools use) with CRC checks and ROS 2 decoding."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path, written = random_bag
    with (path / f"{path.name}.mcap").open("rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count == sum(len(v) for v in written.values())
        assert summary.chunk_indexes and all(c.compression == "zstd" for c in summary.chunk_indexes)
        seqs = [m.seq for _, channel, _, m in reader.iter_decoded_messages(topics=["/aero_load"])]
    assert seqs == list(range(1500))


def test_empty_bag_reads_as_empty_arrays(tmp_path):
    path = tmp_path / "empty"
    with BagWriter(path, topics={"/corner_state": TYPES["/corner_state"]}):
        pass
    arr = read_arrays(path)["/corner_state"]
    assert len(arr) == 0 and "tire_load_n" in arr.dtype.names


def test_bag_recorded_with_another_message_version_decodes_with_its_own_definition(tmp_path):
    """A PostState with an extra field, as an older/newer package might have recorded it."""
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg("std_msgs/Header header\nuint64 seq\nfloat32 gain\nfloat64 displacement_m\n",
                                      "aero_rig_msgs/msg/PostState"))
    cls = store.types["aero_rig_msgs/msg/PostState"]
    header, stamp = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    path = tmp_path / "other_version"
    with BagWriter(path, topics={"/post_state": "aero_rig_msgs/msg/PostState"}, typestore=store) as bag:
        for k in range(20):
            bag.write("/post_state", k + 1, cls(header=header(stamp=stamp(sec=k, nanosec=0), frame_id="ab"),
                                                seq=k, gain=0.5 * k, displacement_m=-1.0 * k))
    with BagReader(path) as bag:
        assert bag.topics["/post_state"].definition == "bag"
        arr = bag.arrays()["/post_state"]
    assert arr["gain"].tolist() == [0.5 * k for k in range(20)]
    assert arr["displacement_m"].tolist() == [-1.0 * k for k in range(20)]
    assert "velocity_mps" not in arr.dtype.names


@pytest.mark.parametrize("msgtype", ["aero_rig_msgs/msg/PostState", "aero_rig_msgs/msg/CornerState",
                                     "aero_rig_msgs/msg/AeroLoad", "aero_rig_msgs/msg/ChassisState",
                                     "rosgraph_msgs/msg/Clock"])
def test_rows_encode_to_rosbags_bytes_and_decode_back(msgtype):
    """``bagio.encode``: a batch of rows is, message by message, rosbags' serialize_cdr of the same
    message (empty frame_id, as the nodes send it), and the bag decoder reads the rows back."""
    import numpy as np

    from aero_rig_nodes.bagio import rig_typestore
    from aero_rig_nodes.bagio.encode import encode_rows
    from aero_rig_nodes.bagio.layout import make_decoder

    from .bagdata import random_message

    store, rng = rig_typestore(), np.random.default_rng(5)
    msgs = [random_message(store, msgtype, rng, k) for k in range(40)]
    for msg in msgs:
        if hasattr(msg, "header"):
            msg.header.frame_id = ""
    want = [bytes(store.serialize_cdr(m, msgtype)) for m in msgs]
    dec = make_decoder(store, msgtype)
    buf = np.frombuffer(b"".join(want), np.uint8)
    lens = np.array([len(w) for w in want])
    rows = dec.decode(buf, np.concatenate([[0], np.cumsum(lens)[:-1]]), lens, np.zeros(len(want), np.int64))
    got = encode_rows(store, msgtype, rows)
    assert got == want
