"""The same study gives the same table wherever it runs, and picks up where it stopped.

A real Dask cluster on loopback: ``dask scheduler`` and two ``dask worker`` processes
started by the test (by PID, stopped by PID), against the embedded LocalCluster and
against this process alone. Then a study whose table lost cases (an interrupted run)
resumes: it runs only the missing ones and ends with the same table. A case that
cannot run (an unstable setup) is recorded with its reason and the study goes on.
"""
from __future__ import annotations

import json
import signal
import sys
from pathlib import Path

import pandas as pd
import pytest

from aero_rig_nodes.analysis.study import RESULTS, read_results, run_study, study_client, study_from_dict
from aero_rig_nodes.analysis.study import execute

from support.procs import wait_for

from .common import small_grid

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]
DASK = str(Path(sys.executable).with_name("dask"))


def _close(client) -> None:
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


@pytest.fixture
def scheduler(procs, tmp_path):
    """tcp://127.0.0.1:<port> of a scheduler with two single-thread workers, all three our processes."""
    info = tmp_path / "scheduler.json"
    sched = procs.start([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--dashboard-address", "127.0.0.1:0",
                         "--scheduler-file", str(info)])
    assert wait_for(lambda: info.is_file() and info.stat().st_size > 0, 60), sched.stderr and sched.poll()
    address = json.loads(info.read_text())["address"]
    workers = [procs.start([DASK, "worker", address, "--nthreads", "1", "--nworkers", "1", "--host", "127.0.0.1",
                            "--no-dashboard", "--name", f"rig-worker-{i}"]) for i in range(2)]
    client = study_client(address)
    try:
        client.wait_for_workers(2, timeout=60)
    finally:
        client.close()
    yield address
    for proc in workers + [sched]:
        procs.stop(proc, signal.SIGTERM, timeout_s=15.0)


def test_cluster_localcluster_and_serial_give_identical_tables(scheduler, tmp_path):
    spec = study_from_dict(small_grid(points=4))
    serial = run_study(spec, tmp_path / "serial", client=None)
    tables = {}
    for name, make in (("cluster", lambda: study_client(scheduler)), ("local", lambda: study_client(n_workers=2))):
        client = make()
        try:
            if name == "cluster":   # the cases really ran on the two worker processes
                assert len(client.scheduler_info()["workers"]) == 2
            tables[name] = run_study(spec, tmp_path / name, client=client)
        finally:
            _close(client)
    assert len(serial) == 2 * 2 * 4 and (serial["status"] == "ok").all()
    for name, table in tables.items():
        pd.testing.assert_frame_equal(table, serial, check_exact=True)
        pd.testing.assert_frame_equal(read_results(tmp_path / name), serial, check_exact=True)
    assert (tmp_path / "local" / "results.csv").is_file()


def test_an_interrupted_study_resumes_with_only_the_missing_cases(tmp_path, monkeypatch):
    spec = study_from_dict(small_grid(points=3))
    full = run_study(spec, tmp_path / "full", client=None)
    out = tmp_path / "resumed"
    run_study(spec, out, client=None)
    kept = full.iloc[::2]
    kept.to_parquet(out / RESULTS, index=False)          # as if the run had stopped with half its batches
    evaluated = []
    real = execute.evaluate_batch
    monkeypatch.setattr(execute, "evaluate_batch",
                        lambda s, batch: evaluated.extend(c["case_id"] for c in batch) or real(s, batch))
    resumed = run_study(spec, out, client=None)
    assert sorted(evaluated) == sorted(set(full["case_id"]) - set(kept["case_id"]))
    pd.testing.assert_frame_equal(resumed, full, check_exact=True)


def test_a_folder_of_another_study_is_refused(tmp_path):
    run_study(study_from_dict(small_grid(points=2)), tmp_path / "out", client=None)
    other = study_from_dict(small_grid(points=3))
    with pytest.raises(execute.StudyRunError, match="holds the results of another study"):
        run_study(other, tmp_path / "out", client=None)


def test_a_case_that_cannot_run_is_recorded_failed_and_the_study_goes_on(tmp_path):
    study = small_grid(points=3)
    # a stiff damper on the class C road: the tyre leaves the ground, which the linear car cannot take
    study["parameters"]["damping_Nspm"]["range"] = [150.0, 6000.0]
    table = run_study(study_from_dict(study), tmp_path / "out", client=None)
    assert len(table) == 2 * 2 * 3                       # every case ran
    failed, ok = table[table["status"] == "failed"], table[table["status"] == "ok"]
    assert len(failed) >= 1 and len(ok) >= 1
    assert failed["reason"].str.contains("tyre lift-off at corner, t = ").all()
    assert failed["cpl_variation_N"].isna().all() and ok["cpl_variation_N"].notna().all()


def test_the_embedded_cluster_listens_on_loopback_only():
    import psutil

    client = study_client(n_workers=2)
    try:
        me = psutil.Process()
        procs = [me] + me.children(recursive=True)
        listening = [c.laddr for p in procs for c in p.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
    finally:
        _close(client)
    assert len(listening) >= 3                               # the scheduler and two workers at least
    assert {addr.ip for addr in listening} == {"127.0.0.1"}, listening
