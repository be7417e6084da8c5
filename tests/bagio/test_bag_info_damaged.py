"""``ros2 bag info`` tells a damaged bag from a whole one: a storage cut short or garbled under a
finished metadata.yaml, and a killed recorder's bag (metadata still "in progress"), are said to
be damaged, with the messages their complete chunks hold, never the metadata's full counts and
stored verdict as if the file held them."""
from __future__ import annotations

import shutil

import pytest

from aero_rig_nodes.bagio import BagReader, BagWriter
from aero_rig_nodes.bagio.info import bag_info, format_bag_info
from aero_rig_nodes.run import SUMMARY_KEY, RunSummary, decide

from .bagdata import write_random_bag
from .test_bag_recover import killed_bag

N = 400


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    """A finished bag with a stored PASS, and its true count (read independently)."""
    path = tmp_path_factory.mktemp("info") / "whole"
    written = write_random_bag(path, N, compression="zstd", chunk_size_bytes=8 * 1024)
    passed = decide(RunSummary(run_id=1, ticks_planned=N, ticks_completed=N))
    _set_summary(path, passed)
    return path, sum(len(v) for v in written.values()), passed


def _set_summary(path, summary) -> None:
    """The recorder's custom_data summary, as its close writes it (metadata.yaml rewritten)."""
    import yaml

    meta = path / "metadata.yaml"
    data = yaml.safe_load(meta.read_text())
    data["rosbag2_bagfile_information"].setdefault("custom_data", {})[SUMMARY_KEY] = summary.to_json()
    meta.write_text(yaml.safe_dump(data))


def _copy(src, dst, cut=None, garble_at=None):
    shutil.copytree(src, dst)
    mcap = next(dst.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    if cut is not None:
        data = data[:int(len(data) * cut)]
    if garble_at is not None:
        i = int(len(data) * garble_at)
        data[i:i + 64] = b"\xff" * 64
    mcap.write_bytes(bytes(data))
    return dst


def test_a_whole_bag_is_not_damaged(whole):
    path, count, passed = whole
    info = bag_info(path)
    assert info.damage is None and info.message_count == count
    assert info.verdict == passed.headline() and "Damaged" not in format_bag_info(info)


@pytest.mark.parametrize("how", [{"cut": 0.5}, {"garble_at": 0.4}], ids=["half cut", "garbled"])
def test_a_damaged_storage_says_so_with_what_its_complete_chunks_hold(whole, tmp_path, how):
    """It printed the metadata's full counts and 'Run verdict: PASS' from the metadata."""
    path, count, passed = whole
    bad = _copy(path, tmp_path / "bad", **how)
    info = bag_info(bad)
    assert info.damage, info
    with BagReader(bad, recover=True) as reader:          # what the file holds, read apart
        readable = sum(1 for _ in reader.messages())
    assert info.message_count == readable < count
    text = format_bag_info(info)
    assert f"Messages:          {readable}" in text and f"Damaged:           {info.damage}" in text
    assert f"Run verdict:       {passed.headline()} (as stored; the storage is damaged: see below)" in text


def test_a_killed_recorders_bag_counts_its_recoverable_messages_and_points_at_recover(tmp_path):
    """Its metadata, written at the start, says 0 messages: the info said 'Messages: 0'."""
    from support.procs import ProcessGroup

    group = ProcessGroup()
    try:
        path = killed_bag(group, tmp_path / "killed", "flushed")
    finally:
        group.close()
    info = bag_info(path)
    with BagReader(path, recover=True) as reader:
        readable = sum(1 for _ in reader.messages())
    assert readable > 1000 and info.message_count == readable and info.damage
    text = format_bag_info(info)
    assert "rig_report --recover" in text and f"Messages:          {readable}" in text


def test_bag_info_exits_1_for_a_damaged_bag(whole, tmp_path, capsys):
    import argparse

    from aero_rig_nodes.ros2cli.bag import cmd_bag_info

    path, _count, _ = whole
    assert cmd_bag_info(argparse.Namespace(bag=str(path))) == 0
    assert cmd_bag_info(argparse.Namespace(bag=str(_copy(path, tmp_path / "cut", cut=0.6)))) == 1
    assert "Damaged:" in capsys.readouterr().out
