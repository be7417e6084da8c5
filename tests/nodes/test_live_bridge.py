"""The live bridge: a WebSocket client (the Foxglove protocol, ``foxglove.sdk.v1``) connects,
subscribes to the rig's corner channel and receives its messages during a lockstep run;
each one decodes (rclpy's CDR) to the CornerState the plant published, field for field.

Also: the server listens on loopback only, the layout file names only fields the rig's
messages have.
"""
from __future__ import annotations

import json
import os
import re
import signal
import struct
import threading
from pathlib import Path

import psutil
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message

from support.rig import IDEAL_POST

pytestmark = [pytest.mark.ros, pytest.mark.timeout(180)]
N = 1500
LAYOUT = Path(__file__).resolve().parents[2] / "src" / "aero_rig_nodes" / "config" / "foxglove" / "aero_rig_layout.json"


class Viewer(threading.Thread):
    """A Foxglove WebSocket client: advertise -> subscribe to ``topic`` -> collect binary messages."""

    def __init__(self, port: int, topic: str) -> None:
        super().__init__(daemon=True)
        self.port, self.topic = port, topic
        self.channel: dict | None = None
        self.payloads: list[bytes] = []
        self.subscribed = threading.Event()
        self.stop = threading.Event()
        self.error: BaseException | None = None

    def run(self) -> None:
        from websockets.sync.client import connect

        try:
            with connect(f"ws://127.0.0.1:{self.port}", subprotocols=["foxglove.sdk.v1"], open_timeout=10) as ws:
                while not self.stop.is_set():
                    try:
                        frame = ws.recv(timeout=0.2)
                    except TimeoutError:
                        continue
                    if isinstance(frame, str):
                        self._control(ws, json.loads(frame))
                    elif frame[0] == 0x01 and struct.unpack_from("<I", frame, 1)[0] == 7:
                        self.payloads.append(bytes(frame[13:]))   # op, subscription id, log time, payload
        except BaseException as err:  # surfaced by the test
            self.error = err

    def _control(self, ws, msg: dict) -> None:
        if msg.get("op") == "advertise":
            for ch in msg["channels"]:
                if ch["topic"] == self.topic:
                    self.channel = ch
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": ch["id"]}]}))
                    self.subscribed.set()


def test_a_viewer_receives_the_corner_states_of_a_lockstep_run(rig_graph, ros_context):
    from aero_rig_msgs.msg import CornerState

    from aero_rig_nodes.nodes.live_bridge import LiveBridge

    post = {**IDEAL_POST, "test.signal": "sine", "test.amplitude_m": 0.004, "test.frequency_hz": 3.0,
            "test.duration_s": N * 1e-3, "test.taper_s": 0.0}
    graph = rig_graph(aero=True, post=post)
    bridge = LiveBridge("live_bridge", context=ros_context,
                        parameter_overrides=[Parameter("port", value=0), Parameter("message_backlog", value=100000)])
    graph.executor.add_node(bridge)
    graph.nodes.append(bridge)
    assert (("127.0.0.1", bridge.port)) in _listening_ports()
    assert all(ip in ("127.0.0.1", "::1") for ip, _ in _listening_ports())
    viewer = Viewer(bridge.port, "/corner_state")
    viewer.start()
    try:
        assert viewer.subscribed.wait(15), viewer.error
        # The bridge's subscription has matched the plant's writer before the run starts.
        assert graph.spin_until(lambda: bridge.count_publishers("/corner_state") > 0, 10)
        assert graph.run_ticks(N + 1, 120)
        assert graph.spin_until(lambda: len(graph.corners) >= N + 1 and len(viewer.payloads) >= N // 2, 30), \
            (len(viewer.payloads), bridge.forwarded, viewer.error)
    finally:
        viewer.stop.set()
        viewer.join(5)
    assert viewer.channel["encoding"] == "cdr" and viewer.channel["schemaEncoding"] == "ros2msg"
    assert viewer.channel["schemaName"] == "aero_rig_msgs/msg/CornerState"
    published = {c.seq: c for c in graph.corners}
    received = [deserialize_message(raw, CornerState) for raw in viewer.payloads]
    seqs = [m.seq for m in received]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)     # in order, none twice
    for msg in received:
        assert msg == published[msg.seq]                              # what the plant published, field for field
    assert max(m.sprung_disp_m for m in received) > 1e-4               # a moving car, not zeros


def _listening_ports() -> set[tuple[str, int]]:
    me = psutil.Process()
    return {(c.laddr.ip, c.laddr.port) for c in me.net_connections(kind="tcp") if c.status == psutil.CONN_LISTEN}


def test_layout_names_only_fields_of_the_rig_messages():
    from aero_rig_nodes.bagio.typestore import rig_typestore

    store = rig_typestore()
    topics = {"/post_state": "PostState", "/corner_state": "CornerState", "/chassis_state": "ChassisState",
              "/aero_load": "AeroLoad", "/rig_events": "RigEvent"}
    text = LAYOUT.read_text()
    paths = set(re.findall(r'"(/[a-z_]+(?:\{[^}]*\})?\.[a-z_.]+)"', text))
    assert len(paths) >= 10, paths
    for path in paths:
        topic, rest = re.match(r"(/[a-z_]+)(?:\{[^}]*\})?\.(.+)", path).groups()
        fields = dict(store.fielddefs[f"aero_rig_msgs/msg/{topics[topic]}"][1])
        assert rest.split(".")[0] in fields, path
    json.loads(text)


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_bringup_live_serves_the_run_to_a_viewer():
    """`bringup --live PORT`: the bridge is one of the run's processes; a viewer sees its ticks."""
    import time

    from support.procs import ProcessGroup
    from support.rig import private_domain_env

    port = _free_port()
    group = ProcessGroup()
    try:
        # Real time at 500 Hz: the run lasts its 20 s of wall either way (time for a viewer to
        # connect on a loaded machine) at half the 1 kHz ticks' CPU (the wing's filter is exact
        # enough from about 300 Hz: the aero loader refuses less). The timing limits are lifted:
        # this run is about the viewer, its deadline misses the real-time benchmark's to measure.
        rig = group.start(["ros2", "run", "aero_rig_nodes", "bringup", "--live", str(port), "--timing", "realtime",
                           "--max-deadline-misses", "1", "--max-stale-inputs", "1", "--rate-hz", "500",
                           "--test", "heave sine amplitude_m=0.002 frequency_hz=2 taper_s=0 duration_s=20"],
                          env=private_domain_env())
        end = time.monotonic() + 90
        viewer = None
        while viewer is None or not viewer.subscribed.wait(0.5):
            assert rig.poll() is None and time.monotonic() < end, "the run ended before a viewer could connect"
            if viewer is None or viewer.error is not None:
                viewer = Viewer(port, "/chassis_state")
                viewer.start()
        assert _wait(lambda: len(viewer.payloads) >= 200, 60), (len(viewer.payloads), viewer.error)
        viewer.stop.set()
        # The bridge is best effort: killed mid-run, it is warned of and the run still passes
        # (it failed the run, though nothing of the run depends on a viewer).
        os.kill(_child_named(rig.pid, "live_bridge"), signal.SIGKILL)
        out, err = rig.communicate(timeout=120)
    finally:
        group.close()
    assert rig.returncode == 0, out + err
    assert "[bringup] warning: live_bridge exited (code -9); it is best effort" in err, err[-2000:]
    assert "PASS" in out and "1 warning(s)" in out, out[-2000:]
    from aero_rig_msgs.msg import ChassisState

    seqs = [deserialize_message(raw, ChassisState).seq for raw in viewer.payloads]
    assert seqs == sorted(seqs) and seqs[-1] > seqs[0]


def _child_named(parent: int, name: str) -> int:
    """The pid of a process under ``parent`` whose command line runs ``name``."""
    for child in psutil.Process(parent).children(recursive=True):
        if any(name in part for part in child.cmdline()):
            return child.pid
    raise AssertionError(f"no {name} under pid {parent}")


def _wait(condition, timeout_s: float) -> bool:
    import time

    end = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > end:
            return False
        time.sleep(0.05)
    return True
