"""Test-suite wide settings: DDS on loopback, a private domain, no process left behind.

The README's test command (./rig test) exports ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE; the defaults here keep a bare `pytest` safe too.
Under pytest-xdist each worker takes a domain of its own (support/domains.py).
While the suite runs, a packet watcher (in the controlling process) counts DDS packets
sent on every non-loopback interface; any at all fails the run (tests/support/netwatch.py).

Markers (pytest.ini): ``ros`` spins nodes or starts rig processes, ``slow`` is ROS-free
but long, ``realtime`` depends on wall-clock speed and runs alone after the rest
(``./rig test``). With AERO_RIG_TESTS_WITHOUT_ROS=1 (``./rig test --quick``) rclpy cannot
be imported at all, so a test of the quick loop that needs ROS fails instead of passing
for the wrong reason: the quick loop is the ROS-free core, proven at every run.
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from support.domains import suite_domain  # noqa: E402

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ["ROS_DOMAIN_ID"] = str(suite_domain(int(os.environ["ROS_DOMAIN_ID"])))
os.environ.setdefault("ROS_LOG_DIR", tempfile.mkdtemp(prefix="aero_rig_roslog_"))
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy loads: one core per worker (./rig test)
# The rig's Fast DDS profile (./rig and setup.bash set it too): every socket DDS listens on is 127.0.0.1.
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE",
                      str(Path(__file__).resolve().parents[1] / "ros2_ws" / "dds" / "fastdds_loopback.xml"))

from support.netwatch import RtpsWatch, interfaces  # noqa: E402
from support.procs import ProcessGroup  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
_watch: RtpsWatch | None = None


import pytest  # noqa: E402


class _NoRos:
    """Import hook of the quick loop: rclpy and the ROS message packages are not there."""

    BLOCKED = ("rclpy", "aero_rig_msgs", "rosgraph_msgs", "std_msgs", "builtin_interfaces", "rcl_interfaces")

    def find_spec(self, name, path=None, target=None):
        if name.split(".", 1)[0] in self.BLOCKED:
            raise ImportError(f"{name}: the quick loop is ROS-free (mark the test 'ros')")
        return None


WITHOUT_ROS = os.environ.get("AERO_RIG_TESTS_WITHOUT_ROS") == "1"
if WITHOUT_ROS:
    sys.meta_path.insert(0, _NoRos())


def pytest_collection_modifyitems(config, items) -> None:
    """Scheduling for pytest-xdist (``--dist loadgroup``), which changes no test:

    * a module whose tests share a module- or session-scoped fixture (a bring-up, a recorded
      bag) is one group, run on one worker, so the fixture is built once;
    * the tests that start rigs (``ros``) go out first: they are the long ones, and a long
      test handed out last keeps one core busy while the other has nothing left.
    """
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        defs = [] if info is None else [d for name in info.names_closure for d in info.name2fixturedefs.get(name, ())]
        if any(d.scope in ("module", "session", "package") for d in defs) and "xdist_group" not in item.keywords:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
    items.sort(key=lambda item: 0 if item.get_closest_marker("ros") else 1)  # stable: order kept within each


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    """Without ROS, a test module that imports ROS at its top is a ROS module: left out, said so."""
    outcome = yield
    report = outcome.get_result()
    if WITHOUT_ROS and report.failed and "the quick loop is ROS-free" in str(report.longrepr):
        report.outcome, report.longrepr = "skipped", (str(collector.path), 0, "imports ROS: not in the quick loop")


def _is_worker(session) -> bool:
    return hasattr(session.config, "workerinput")


def pytest_sessionstart(session) -> None:
    global _watch
    if os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] != "LOCALHOST":
        raise pytest.UsageError("tests must run with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST")
    if not _is_worker(session) and RtpsWatch.available() and interfaces():
        _watch = RtpsWatch(interfaces()).__enter__()


def pytest_sessionfinish(session, exitstatus) -> None:
    if _is_worker(session):
        return
    if _watch is None:
        print("\nloopback check: skipped (no raw-socket permission)", file=sys.stderr)
        return
    _watch.__exit__(None, None, None)
    leaked = _watch.total()
    where = ", ".join(interfaces())
    print(f"\nloopback check: {leaked} DDS (RTPS) packets sent on {where} during the suite",
          file=sys.stderr)
    if leaked:
        session.exitstatus = 1


def _cpu_s() -> float:
    """CPU seconds of this process and of its children that ended (a rig's nodes, once waited for)."""
    import resource

    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    item._cpu_start = _cpu_s()  # before its fixtures: a shared bring-up counts to the first test using it
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Each test's CPU time (setup to teardown, with the processes it started) goes into its
    report as the ``cpu_s`` property: the JUnit reports carry it to tests/support/slowest.py."""
    if call.when == "teardown" and hasattr(item, "_cpu_start"):
        item.user_properties.append(("cpu_s", round(_cpu_s() - item._cpu_start, 2)))
    yield


@pytest.fixture
def procs():
    """Processes a test starts; all stopped by PID at teardown."""
    group = ProcessGroup()
    yield group
    group.close()


@pytest.fixture
def ros_context():
    """A private rclpy context per test (nodes of one test never see another's)."""
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()


@pytest.fixture
def rig_graph(ros_context):
    """Factory: rig_graph(**RigGraph kwargs), the rig in one process; every graph made is closed."""
    from aero_rig_nodes.apps.graph import RigGraph

    made = []

    def make(**kwargs):
        graph = RigGraph(ros_context, **kwargs)
        made.append(graph)
        return graph

    yield make
    for graph in made:
        graph.close()
