"""ROS domains for the test suite: one per pytest-xdist worker, and a fresh one per rig process run.

``./rig test`` exports a base ``ROS_DOMAIN_ID`` (10-99, from its PID, so two suites on one
machine do not meet). Under pytest-xdist every worker is a process of its own whose
in-process nodes must not see the other worker's, so each worker moves to a domain of
its own in 10-99; rigs started as processes take domains from 100-199, the band split
between the workers so that two rigs never share a domain (a second rig on a domain is
refused, by design). Without xdist the whole band is the one process's.
"""
from __future__ import annotations

import itertools
import os

SUITE_BAND = range(10, 100)     # in-process tests
PROCESS_BAND = range(100, 200)  # rigs started as processes


def worker_slot() -> tuple[int, int]:
    """(this worker's index, the number of workers); (0, 1) without xdist."""
    name = os.environ.get("PYTEST_XDIST_WORKER", "")
    if not name.startswith("gw"):
        return 0, 1
    return int(name[2:]), max(1, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))


def suite_domain(base: int) -> int:
    """This worker's in-process domain: ``base`` shifted by an equal share of the band per worker."""
    index, count = worker_slot()
    width = len(SUITE_BAND)
    return SUITE_BAND.start + (base - SUITE_BAND.start + index * (width // count)) % width


_fresh = itertools.count()


def process_domain() -> int:
    """A new domain for a rig started as processes, from this worker's share of the band."""
    index, count = worker_slot()
    share = len(PROCESS_BAND) // count
    return PROCESS_BAND.start + index * share + (os.getpid() + next(_fresh)) % share
