"""DDS stays on loopback: a packet watcher sees RTPS on lo and none elsewhere.

The suite-wide watcher in tests/conftest.py does the same for the whole run; this
test adds the positive control (the watcher does see RTPS where it flows).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

from support.netwatch import RtpsWatch, interfaces

pytestmark = [pytest.mark.ros, pytest.mark.timeout(60),
              pytest.mark.skipif(not RtpsWatch.available(), reason="raw sockets need CAP_NET_RAW")]
HERE = Path(__file__).resolve().parent


def test_rtps_seen_on_loopback_and_not_elsewhere(procs):
    with RtpsWatch(interfaces(include_loopback=True)) as watch:
        pub = procs.start([sys.executable, str(HERE / "publisher_process.py"), "/test_loopback"])
        time.sleep(4.0)
        assert procs.stop(pub) == 0
    assert watch.counts["lo"] > 0, "the watcher must see DDS traffic where it flows"
    off_loopback = {k: v for k, v in watch.counts.items() if k != "lo"}
    assert sum(off_loopback.values()) == 0, off_loopback
