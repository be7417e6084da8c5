"""A writer SIGKILLed mid-recording: the bag is refused as truncated, read with
recover=True up to its last complete chunk (exactly what was flushed), and rewritten
by recover_bag into a valid bag that rosbags and the mcap library read."""
from __future__ import annotations

import signal
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from ruamel.yaml import YAML

from aero_rig_nodes.bagio import (BagReader, BagRecoveryError, BagTruncatedError, BagWriteError,
                                  read_arrays, recover_bag, rig_typestore)

pytestmark = pytest.mark.timeout(120)
HERE = Path(__file__).resolve().parent


def killed_bag(procs, path: Path, phase: str) -> Path:
    proc = procs.start([sys.executable, str(HERE / "killed_writer.py"), str(path), phase])
    line = proc.stdout.readline()
    assert line.strip() == "ready", proc.stderr.read()
    assert procs.stop(proc, signal.SIGKILL) == -signal.SIGKILL
    return path


@pytest.fixture(scope="module")
def flushed_bag(tmp_path_factory):
    from support.procs import ProcessGroup

    group = ProcessGroup()
    try:
        yield killed_bag(group, tmp_path_factory.mktemp("kill") / "killed", "flushed")
    finally:
        group.close()


def check_flushed_contents(arrays: dict) -> None:
    corner, clock, aero = arrays["/corner_state"], arrays["/clock"], arrays["/aero_load"]
    k = np.arange(1000)
    assert corner["seq"].tolist() == k.tolist()  # the 20 pending messages are gone, nothing else
    assert corner["tire_load_n"].tolist() == (0.5 * k).tolist()
    assert corner["stamp_ns"].tolist() == (k * 1_000_000).tolist()
    assert clock["stamp_ns"].tolist() == (k * 1_000_000).tolist()
    assert aero["seq"].tolist() == list(range(700, 1000))
    assert aero["total_force_n"].tolist() == [-float(i) for i in range(700, 1000)]


def test_killed_bag_is_refused_as_truncated(flushed_bag):
    with pytest.raises(BagTruncatedError) as info:
        read_arrays(flushed_bag)
    text = str(info.value)
    assert "killed.mcap" in text and "never finished" in text and "recover=True" in text


def test_killed_bag_reads_up_to_the_last_complete_chunk(flushed_bag):
    with BagReader(flushed_bag, recover=True) as bag:
        arrays = bag.arrays()
        (report,) = bag.recovery
    check_flushed_contents(arrays)
    assert report.messages == 2300 == bag.recovered_messages and not report.complete
    assert report.topics == {"/corner_state": 1000, "/clock": 1000, "/aero_load": 300}
    assert "recovered 2300 messages" in report.summary()


def test_recover_bag_writes_a_valid_bag(flushed_bag, tmp_path):
    out = tmp_path / "repaired"
    (report,) = recover_bag(flushed_bag, out)
    assert report.messages == 2300
    check_flushed_contents(read_arrays(out))  # a strict read: summary, footer and metadata are valid
    meta = YAML(typ="safe").load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 2300 and meta["custom_data"]["aero_rig.recording"] == "complete"
    with AnyReader([out], default_typestore=rig_typestore()) as reader:
        seqs = [reader.deserialize(raw, c.msgtype).seq
                for c, _, raw in reader.messages([c for c in reader.connections if c.topic == "/corner_state"])]
    assert seqs == list(range(1000))
    with pytest.raises(BagWriteError, match="exists already"):
        recover_bag(flushed_bag, out)


def test_default_destination_is_beside_the_bag(procs, tmp_path):
    bag = killed_bag(procs, tmp_path / "second", "flushed")
    recover_bag(bag)
    check_flushed_contents(read_arrays(tmp_path / "second_recovered"))


def test_killed_before_the_first_chunk_recovers_nothing_and_says_so(procs, tmp_path):
    bag = killed_bag(procs, tmp_path / "early", "early")
    with pytest.raises(BagRecoveryError) as info:
        read_arrays(bag, recover=True)
    assert str(bag) in str(info.value) and "no complete chunk" in str(info.value)
    with pytest.raises(BagRecoveryError):
        recover_bag(bag)
