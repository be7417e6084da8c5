"""The ros2 stand-in's verbs that talk to running nodes: param, topic hz/info/pub, node info.

Each opens one short-lived node (``graph._Graph``), waits for discovery and asks
the graph or the node's parameter services (``rclpy.parameter_client``), printing what
ros2cli prints where that is useful. Differences, on purpose: a refused ``param set`` exits 1
(ros2cli exits 0), ``param set`` of a whole number on a double parameter sends a double (the
rig's parameters are floats; ros2cli would say "wrong type"), ``topic hz`` stops after
``--count`` reports when given.
"""
from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import yaml

from aero_rig_nodes.physics.yaml_text import load_yaml
__all__ = ["cmd_param", "cmd_topic_hz", "cmd_topic_info", "cmd_topic_pub", "cmd_node_info", "add_parsers"]

_TYPE_WORDS = {1: ("Boolean", "bool_value"), 2: ("Integer", "integer_value"), 3: ("Double", "double_value"),
               4: ("String", "string_value"), 5: ("Byte", "byte_array_value"), 6: ("Boolean", "bool_array_value"),
               7: ("Integer", "integer_array_value"), 8: ("Double", "double_array_value"),
               9: ("String", "string_array_value")}


def _graph(spin_s: float):
    from aero_rig_nodes.ros2cli.graph import _Graph

    return _Graph(spin_s)


def _wait(graph, future, timeout_s: float):
    graph.rclpy.spin_until_future_complete(graph.node, future, timeout_sec=timeout_s)
    if not future.done():
        raise TimeoutError("no answer")
    return future.result()


def _value(pv) -> Any:
    if pv.type == 0:
        return None
    value = getattr(pv, _TYPE_WORDS[pv.type][1])
    return list(value) if pv.type >= 5 else value


def _describe(pv) -> str:
    word, _ = _TYPE_WORDS.get(pv.type, ("Unknown", ""))
    value = _value(pv)
    return f"{word} values are: {value}" if pv.type >= 5 else f"{word} value is: {value}"


def _nest(flat: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in sorted(flat):
        node = out
        *head, last = name.split(".")
        for part in head:
            node = node.setdefault(part, {})
        node[last] = flat[name]
    return out


def cmd_param(args: argparse.Namespace) -> int:
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    graph = _graph(0.0)
    try:
        client = AsyncParameterClient(graph.node, args.node)
        if not client.wait_for_services(timeout_sec=args.timeout):
            print(f"Node not found: {args.node} (no parameter services within {args.timeout:g} s)", file=sys.stderr)
            return 1
        if args.verb == "list":
            names = sorted(_wait(graph, client.list_parameters(), args.timeout).result.names)
            print(f"{args.node}:")
            print("\n".join(f"  {n}" for n in names))
            return 0
        if args.verb == "dump":
            names = sorted(_wait(graph, client.list_parameters(), args.timeout).result.names)
            values = _wait(graph, client.get_parameters(names), args.timeout).values
            doc = {args.node: {"ros__parameters": _nest({n: _value(v) for n, v in zip(names, values)})}}
            sys.stdout.write(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
            return 0
        current = _wait(graph, client.get_parameters([args.name]), args.timeout).values
        if not current or current[0].type == 0:
            print(f"Parameter not set: {args.name}", file=sys.stderr)
            return 1
        if args.verb == "get":
            print(_describe(current[0]))
            return 0
        value = _value_for(current[0].type, args.value)
        result = _wait(graph, client.set_parameters([Parameter(args.name, value=value)]), args.timeout).results[0]
        if result.successful:
            print("Set parameter successful")
            return 0
        print(f"Setting parameter failed: {result.reason}")
        return 1
    except TimeoutError:
        print(f"{args.node}: no answer from its parameter services within {args.timeout:g} s", file=sys.stderr)
        return 1
    finally:
        graph.close()


def _value_for(param_type: int, text: str):
    """The command line's value, as YAML (ros2 param's reading); a number where the parameter is
    one: YAML 1.1 reads ``1.0e30`` (no sign in its exponent) as a string, and an integer for a
    double is that double."""
    value = load_yaml(text)
    if param_type == 3 and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if param_type in (2, 3) and isinstance(value, str):
        try:
            return int(text) if param_type == 2 else float(text)
        except ValueError:
            return value          # not a number: refused by the node, as a string
    return value


def _topic_type(graph, topic: str, timeout_s: float) -> str | None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        types = dict(graph.node.get_topic_names_and_types()).get(topic)
        if types:
            return types[0]
        graph._spin(0.1)
    return None


# A query about one name waits this much longer for it (there is no daemon whose cache would
# know it already: on a loaded machine discovery can take seconds more than --spin-time).
NAME_WAIT_S = 5.0


def _settled(graph, read, wait_s: float = NAME_WAIT_S, quiet_s: float = 0.5):
    """Spin until ``read()`` is truthy and has not changed for ``quiet_s`` (its endpoints are
    still being discovered until then), at most ``wait_s``; its last value."""
    deadline = time.monotonic() + wait_s
    value, since = read(), time.monotonic()
    while time.monotonic() < deadline and not (value and time.monotonic() - since >= quiet_s):
        graph._spin(0.1)
        now = read()
        if now != value:
            value, since = now, time.monotonic()
    return value


def cmd_topic_info(args: argparse.Namespace) -> int:
    graph = _graph(args.spin_time)
    try:
        msgtype = _topic_type(graph, args.topic, NAME_WAIT_S)
        if msgtype is None:
            print(f"Unknown topic '{args.topic}'", file=sys.stderr)
            return 1
        print(f"Type: {msgtype}")
        print(f"Publisher count: {graph.node.count_publishers(args.topic)}")
        print(f"Subscription count: {graph.node.count_subscribers(args.topic)}")
        return 0
    finally:
        graph.close()


def cmd_topic_hz(args: argparse.Namespace) -> int:
    import numpy as np
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from aero_rig_nodes.ros2cli.graph import _import_type

    graph = _graph(0.0)
    try:
        msgtype = _topic_type(graph, args.topic, args.timeout)
        if msgtype is None:
            print(f"Could not determine the type for the passed topic '{args.topic}'", file=sys.stderr)
            return 1
        stamps: list[float] = []
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        graph.node.create_subscription(_import_type(msgtype), args.topic, lambda _m: stamps.append(time.monotonic()),
                                       qos)
        reports, next_report = 0, time.monotonic() + 1.0
        while args.count is None or reports < args.count:
            graph.rclpy.spin_once(graph.node, timeout_sec=0.05)
            if time.monotonic() < next_report:
                continue
            next_report += 1.0
            window = np.diff(stamps[-(args.window + 1):])
            if window.size == 0:
                print("no new messages")
            else:
                print(f"average rate: {1.0 / window.mean():.3f}\n\tmin: {window.min():.3f}s max: "
                      f"{window.max():.3f}s std dev: {window.std():.5f}s window: {window.size + 1}", flush=True)
            reports += 1
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        graph.close()


def _fill(msg, values: dict[str, Any], where: str = "") -> None:
    for key, value in values.items():
        if not hasattr(msg, key):
            raise ValueError(f"{where}{key}: not a field of {type(msg).__name__}")
        if isinstance(value, dict):
            _fill(getattr(msg, key), value, f"{where}{key}.")
        else:
            current = getattr(msg, key)
            setattr(msg, key, float(value) if isinstance(current, float) and isinstance(value, int) else value)


def cmd_topic_pub(args: argparse.Namespace) -> int:
    from aero_rig_nodes.ros2cli.graph import _import_type

    try:
        cls = _import_type(args.type)
        msg = cls()
        values = load_yaml(args.values) if args.values else {}
        _fill(msg, values or {})
    except (ValueError, TypeError, AttributeError, ImportError, AssertionError, yaml.YAMLError) as err:
        print(f"Failed to populate field: {err}", file=sys.stderr)
        return 1
    graph = _graph(0.0)
    try:
        pub = graph.node.create_publisher(cls, args.topic, 10)
        deadline = time.monotonic() + args.wait_matching
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            graph._spin(0.05)
        print(f"publisher: beginning loop\npublishing #1: {msg}")
        pub.publish(msg)
        graph._spin(0.5)   # let a reliable subscriber take it before the publisher goes
        return 0
    finally:
        graph.close()


def cmd_node_info(args: argparse.Namespace) -> int:
    graph = _graph(args.spin_time)
    try:
        ns, _, name = args.node.rpartition("/")
        ns = ns or "/"
        node = graph.node

        def endpoints():
            if (name, ns) not in set(node.get_node_names_and_namespaces()):
                return None
            return (("Subscribers", node.get_subscriber_names_and_types_by_node(name, ns)),
                    ("Publishers", node.get_publisher_names_and_types_by_node(name, ns)),
                    ("Service Servers", node.get_service_names_and_types_by_node(name, ns)),
                    ("Service Clients", node.get_client_names_and_types_by_node(name, ns)))

        sections = _settled(graph, endpoints)
        if sections is None:
            print(f"Unable to find node '{args.node}'", file=sys.stderr)
            return 1
        print(args.node)
        for title, items in sections:
            print(f"  {title}:")
            for topic, types in sorted(items):
                print(f"    {topic}: {', '.join(types)}")
        return 0
    finally:
        graph.close()


def add_parsers(verbs, topic) -> None:
    """The verbs above on the shim's parser (``verbs``: top level; ``topic``: its topic verbs)."""
    param = verbs.add_parser("param", help="parameters of running nodes").add_subparsers(dest="verb", required=True)
    for verb, extra in (("list", ()), ("dump", ()), ("get", ("name",)), ("set", ("name", "value"))):
        p = param.add_parser(verb)
        p.add_argument("node", help="node name, e.g. /road_post")
        for arg in extra:
            p.add_argument(arg)
        p.add_argument("--timeout", type=float, default=5.0, help="wait for the node's services, s")
        p.set_defaults(func=cmd_param)
    hz = topic.add_parser("hz")
    hz.add_argument("topic")
    hz.add_argument("--window", "-w", type=int, default=10000, help="messages the rate is averaged over")
    hz.add_argument("--count", type=int, default=None, help="stop after N reports (one a second)")
    hz.add_argument("--timeout", type=float, default=5.0, help="type discovery wait, s")
    hz.set_defaults(func=cmd_topic_hz)
    info = topic.add_parser("info")
    info.add_argument("topic")
    info.add_argument("--spin-time", type=float, default=1.5, help="discovery wait, s")
    info.set_defaults(func=cmd_topic_info)
    pub = topic.add_parser("pub")
    pub.add_argument("topic")
    pub.add_argument("type", help="<package>/msg/<Type>")
    pub.add_argument("values", nargs="?", default="", help="YAML mapping of field values")
    pub.add_argument("--once", "-1", action="store_true", help="publish one message and exit (the only mode here)")
    pub.add_argument("--wait-matching", type=float, default=3.0, help="wait this long for a subscriber, s")
    pub.set_defaults(func=cmd_topic_pub)
