"""live_bridge: the rig's topics, live, in Foxglove (the foxglove-sdk WebSocket server).

Subscribes raw to the rig's topics and hands each message's CDR bytes, undecoded, to a
Foxglove channel of the same name whose schema is the message's ROS 2 definition
(``ros2msg``, the text the bags carry): Foxglove decodes them as it decodes the bags, so
one layout (``config/foxglove/aero_rig_layout.json``) serves the live rig and its bags.
The log time of a message is the receive time at the bridge (system clock).

The server binds to ``host`` (127.0.0.1 by default: the rig's traffic stays on this
machine; anything else is the operator's explicit choice, said in a WARN event) on
``port`` (0: a free port, announced in the ``live_bridge_listening`` event and the log).
A slow viewer loses the oldest messages beyond ``message_backlog`` per client, never
blocks the rig: the bridge only reads the rig's topics. Connect Foxglove to
``ws://127.0.0.1:8765``.
"""
from __future__ import annotations

import sys
import time

from aero_rig_msgs.msg import RigEvent
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aero_rig_nodes.nodes.bag_logger import DEFAULT_TOPICS, KNOWN_TYPES, message_class
from aero_rig_nodes.nodes.common import NodeConfigError, ParamSpec
from aero_rig_nodes.nodes.lifecycle import run_node
from aero_rig_nodes.nodes.rig_node import RigNode

__all__ = ["LiveBridge", "LOOPBACK_HOSTS"]

LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")
PARAMS = (
    ParamSpec("host", "127.0.0.1", "address the WebSocket server binds to (loopback unless you mean otherwise)"),
    ParamSpec("port", 8765, "WebSocket port (0: any free port)", "", 0, 65535),
    ParamSpec("topics", DEFAULT_TOPICS, "rig topics to show (rig message types and /clock)"),
    ParamSpec("message_backlog", 4096, "messages buffered per viewer before its oldest are dropped", "", 16,
              10_000_000),
)


def ros2msg_schema(msgtype: str):
    """The Foxglove schema of a ROS 2 message type: its definition as the bags store it."""
    import foxglove

    from aero_rig_nodes.bagio.typestore import rig_typestore

    text, _md5 = rig_typestore().generate_msgdef(msgtype, ros_version=2)
    return foxglove.Schema(name=msgtype, encoding="ros2msg", data=text.encode())


class LiveBridge(RigNode):
    """Forwards ``topics`` to a Foxglove WebSocket server on ``host``:``port``."""

    PARAMS = PARAMS

    def __init__(self, node_name: str = "live_bridge", **node_kwargs) -> None:
        super().__init__(node_name, **node_kwargs)
        import foxglove

        p = self.settings
        self.fox = foxglove.Context()   # its own: two bridges in one process do not mix channels
        self.channels = {}
        for topic in dict.fromkeys(self.resolve_topic_name(t) for t in p["topics"] if t.strip()):
            msgtype = KNOWN_TYPES.get(topic.rsplit("/", 1)[-1])
            if msgtype is None:
                raise NodeConfigError(f"parameter topics: {topic!r} is not a rig topic "
                                      f"(known: {', '.join(sorted(KNOWN_TYPES))})")
            self.channels[topic] = foxglove.Channel(topic, schema=ros2msg_schema(msgtype), message_encoding="cdr",
                                                    context=self.fox)
            # Best effort: a viewer is never a reason for the rig's writers to wait.
            self.create_subscription(message_class(msgtype), topic, self._forwarder(topic),
                                     QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT), raw=True)
        try:
            self.server = foxglove.start_server(name="aero_rig", host=p["host"], port=p["port"],
                                                message_backlog_size=p["message_backlog"], context=self.fox)
        except Exception as err:  # the SDK raises its own error for a port in use or a bad host
            raise NodeConfigError(f"parameter port = {p['port']} (host {p['host']!r}): cannot listen: {err}") from err
        self.port = self.server.port
        self.forwarded = {topic: 0 for topic in self.channels}
        if p["host"] not in LOOPBACK_HOSTS:
            self.events.publish(RigEvent.SEVERITY_WARN, "live_bridge_exposed",
                                f"the live bridge listens on {p['host']}: off this machine")
        self.events.publish(RigEvent.SEVERITY_INFO, "live_bridge_listening",
                            f"Foxglove: ws://{p['host']}:{self.port} ({len(self.channels)} topics)",
                            value=float(self.port))

    def _forwarder(self, topic: str):
        channel = self.channels[topic]

        def forward(raw: bytes) -> None:
            channel.log(raw, log_time=time.time_ns())
            self.forwarded[topic] += 1
        return forward

    def shutdown(self, executor=None) -> None:
        self.close_server()
        super().shutdown(executor)

    def close_server(self) -> None:
        server, self.server = getattr(self, "server", None), None
        if server is not None:
            server.stop()

    def destroy_node(self) -> None:
        self.close_server()
        super().destroy_node()


def help_text() -> str:
    from aero_rig_nodes.nodes.node_help import node_help

    return node_help("live_bridge", __doc__, LiveBridge.PARAMS)


def main(args=None) -> int:
    return run_node(LiveBridge, args, help_text)


if __name__ == "__main__":
    sys.exit(main())
