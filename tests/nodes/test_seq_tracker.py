"""The recorder's sequence bookkeeping: losses counted, strays told apart from losses."""
from __future__ import annotations

from aero_rig_nodes.nodes.seq_tracker import SeqTracker
from aero_rig_nodes.run import RunSummary, decide


def test_a_gap_is_a_loss_and_a_late_head_is_its_lost_start():
    seqs = SeqTracker()
    for k in (0, 1, 2, 5, 6):
        seqs.see("/corner_state", 0, k)
    for k in (3, 4):
        seqs.see("/corner_state", 1, k)
    assert seqs.missing_by_topic() == {"/corner_state": 2 + 3}


def test_a_repeated_seq_or_one_beyond_the_plan_is_a_stray_not_a_loss():
    seqs = SeqTracker()
    for k in range(10):
        assert not seqs.is_stray("/corner_state", 0, k, ticks_planned=100)
        seqs.see("/corner_state", 0, k)
    assert seqs.is_stray("/corner_state", 0, 0, ticks_planned=100)       # tick 0 again: another writer
    assert seqs.is_stray("/corner_state", 0, 9, ticks_planned=100)
    assert seqs.is_stray("/corner_state", 3, 10**15, ticks_planned=100)  # beyond any plan, any stream
    assert not seqs.is_stray("/corner_state", 0, 10**15, ticks_planned=0)  # no plan known: a gap, as before
    assert not seqs.is_stray("/corner_state", 0, 101, ticks_planned=100)   # one tick of slack
    assert seqs.missing_by_topic() == {"/corner_state": 0}


def test_a_realtime_plant_ticking_past_its_plan_until_the_stop_is_not_a_stray():
    seqs = SeqTracker()
    for k in range(100 + 700):          # a 14 s plan ran ~670 ticks over in real time: so does this
        assert not seqs.is_stray("/corner_state", 0, k, ticks_planned=100, realtime=True), k
        seqs.see("/corner_state", 0, k)
    assert seqs.is_stray("/corner_state", 0, 5, ticks_planned=100, realtime=True)      # repeats still are
    assert seqs.is_stray("/corner_state", 0, 10**15, ticks_planned=100, realtime=True)  # and absurd seqs
    assert seqs.is_stray("/corner_state", 0, 801, ticks_planned=100)                  # in lockstep, beyond


def test_strays_fail_a_run_that_had_passed_and_are_named_with_their_topic():
    s = decide(RunSummary(run_id=1, ticks_planned=100, ticks_completed=100, strays={"/corner_state": 5}))
    assert s.verdict == "fail"
    assert s.reason.startswith("stray messages with this run's id that no rig node sent") and s.reason.endswith(
        "/corner_state 5"), s.reason
    assert decide(RunSummary.from_json(s.to_json())).reason == s.reason     # stored, read back, the same
