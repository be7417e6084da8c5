"""A thin ``ros2`` command for machines without ros2cli (it is not on PyPI).

It is not ros2cli: no daemon, no plugins, no verbs beyond these, and graph queries
wait a fixed discovery time instead of asking a daemon. What it does support behaves
like the real verbs:

    ros2 run <package> <executable> [args ...]     exec lib/<package>/<executable> from the ament index
    ros2 pkg list | ros2 pkg executables [<package>]
    ros2 topic list [-t] | ros2 topic echo <topic> [--once] [-n N] [--timeout S]
    ros2 node list
    ros2 topic hz <topic> | ros2 topic info <topic> | ros2 topic pub --once <topic> <type> '<yaml>'
    ros2 node info <node>
    ros2 param list|dump <node> | ros2 param get <node> <name> | ros2 param set <node> <name> <value>
    ros2 interface list | ros2 interface show <package>/msg/<Type>
    ros2 bag info <bag folder>                        (with the run's verdict, if the rig stored one)
    ros2 bag play <bag folder> [-r RATE] [--clock [HZ]] [--topics T ...]   (RATE 0: as fast as possible)
    ros2 bag record [-o DIR] [--run-id N] [topics ...] (the rig's bag_logger)

DDS stays on loopback: ROS_AUTOMATIC_DISCOVERY_RANGE defaults to LOCALHOST here too.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from aero_rig_nodes.ros2cli.graph import _Graph, _import_type  # noqa: E402


def _executables(package: str) -> list[str]:
    from ament_index_python.packages import get_package_prefix

    libdir = Path(get_package_prefix(package)) / "lib" / package
    if not libdir.is_dir():
        return []
    return sorted(p.name for p in libdir.iterdir() if p.is_file() and os.access(p, os.X_OK))


def cmd_run(args: argparse.Namespace) -> int:
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = Path(get_package_prefix(args.package))
    except PackageNotFoundError:
        print(f"Package '{args.package}' not found", file=sys.stderr)
        return 1
    exe = prefix / "lib" / args.package / args.executable
    if not (exe.is_file() and os.access(exe, os.X_OK)):
        print(f"No executable found: {args.package} {args.executable}", file=sys.stderr)
        return 1
    sys.stdout.flush()
    os.execv(str(exe), [str(exe), *args.argv])
    return 0  # not reached


def cmd_pkg(args: argparse.Namespace) -> int:
    from ament_index_python.packages import get_packages_with_prefixes

    packages = sorted(get_packages_with_prefixes())
    if args.verb == "list":
        print("\n".join(packages))
        return 0
    for pkg in [args.package] if args.package else packages:
        for exe in _executables(pkg):
            print(f"{pkg} {exe}")
    return 0


def cmd_topic_list(args: argparse.Namespace) -> int:
    graph = _Graph(args.spin_time)
    try:
        for name, types in sorted(graph.node.get_topic_names_and_types()):
            print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    finally:
        graph.close()
    return 0


def cmd_node_list(args: argparse.Namespace) -> int:
    graph = _Graph(args.spin_time)
    try:
        own = graph.node.get_name()
        for name, ns in sorted(graph.node.get_node_names_and_namespaces()):
            if name != own:
                print(f"{ns.rstrip('/')}/{name}")
    finally:
        graph.close()
    return 0


def to_yaml(msg, indent: int = 0) -> str:
    """Render a message like ros2cli's echo (the rosidl_runtime_py wheel is missing)."""
    pad = "  " * indent
    lines = []
    for field in msg.get_fields_and_field_types():
        value = getattr(msg, field)
        if hasattr(value, "get_fields_and_field_types"):
            lines.append(f"{pad}{field}:\n{to_yaml(value, indent + 1)}")
        elif isinstance(value, str):
            lines.append(f"{pad}{field}: {value!r}")
        elif hasattr(value, "__len__") and not isinstance(value, bytes):
            lines.append(f"{pad}{field}: {list(value)}")
        else:
            lines.append(f"{pad}{field}: {value}")
    return "\n".join(lines)


def cmd_topic_echo(args: argparse.Namespace) -> int:
    import time

    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    graph = _Graph(0.0)
    node, count = graph.node, [0]
    try:
        deadline = time.monotonic() + args.timeout
        types = []
        while not types and time.monotonic() < deadline:
            types = dict(node.get_topic_names_and_types()).get(args.topic, [])
            graph._spin(0.1)
        if not types:
            print(f"Could not determine the type for the passed topic '{args.topic}'", file=sys.stderr)
            return 1
        limit = 1 if args.once else args.n

        def show(msg) -> None:
            count[0] += 1
            print(to_yaml(msg) + "\n---", flush=True)

        # Best effort matches both reliable and best-effort publishers.
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_subscription(_import_type(types[0]), args.topic, show, qos)
        while limit is None or count[0] < limit:
            graph.rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    except ExternalShutdownException:  # SIGTERM (rclpy's handler shut the context down)
        pass
    finally:
        graph.close()
    return 0


def _interface_dirs() -> dict[str, Path]:
    """package -> its share/<package>/msg folder, for every package of the ament index that has one."""
    from ament_index_python.packages import get_packages_with_prefixes

    out = {}
    for pkg, prefix in get_packages_with_prefixes().items():
        folder = Path(prefix) / "share" / pkg / "msg"
        if folder.is_dir() and any(folder.glob("*.msg")):
            out[pkg] = folder
    return out


def cmd_interface(args: argparse.Namespace) -> int:
    dirs = _interface_dirs()
    if args.verb == "list":
        print("Messages:")
        for pkg in sorted(dirs):
            for msg in sorted(dirs[pkg].glob("*.msg")):
                print(f"    {pkg}/msg/{msg.stem}")
        return 0
    parts = args.type.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        print(f"Invalid interface type '{args.type}': expected <package>/msg/<Type>", file=sys.stderr)
        return 1
    path = dirs.get(parts[0], Path("/nonexistent")) / f"{parts[2]}.msg"
    if not path.is_file():
        print(f"Unknown interface '{args.type}'", file=sys.stderr)
        return 1
    sys.stdout.write(path.read_text(encoding="utf-8"))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ros2", description=__doc__.split("\n\n")[0])
    verbs = parser.add_subparsers(dest="command", required=True)

    run = verbs.add_parser("run", help="run an executable of a package")
    run.add_argument("package")
    run.add_argument("executable")
    run.add_argument("argv", nargs=argparse.REMAINDER)
    run.set_defaults(func=cmd_run)

    pkg = verbs.add_parser("pkg", help="package queries").add_subparsers(dest="verb", required=True)
    pkg.add_parser("list").set_defaults(func=cmd_pkg, package=None)
    exe = pkg.add_parser("executables")
    exe.add_argument("package", nargs="?")
    exe.set_defaults(func=cmd_pkg)

    topic = verbs.add_parser("topic", help="topic queries").add_subparsers(dest="verb", required=True)
    tlist = topic.add_parser("list")
    tlist.add_argument("-t", "--show-types", action="store_true")
    tlist.add_argument("--spin-time", type=float, default=1.5, help="discovery wait, s")
    tlist.set_defaults(func=cmd_topic_list)
    echo = topic.add_parser("echo")
    echo.add_argument("topic")
    echo.add_argument("--once", action="store_true")
    echo.add_argument("-n", type=int, default=None, help="stop after N messages")
    echo.add_argument("--timeout", type=float, default=5.0, help="type discovery wait, s")
    echo.set_defaults(func=cmd_topic_echo)

    node = verbs.add_parser("node", help="node queries").add_subparsers(dest="verb", required=True)
    nlist = node.add_parser("list")
    nlist.add_argument("--spin-time", type=float, default=1.5, help="discovery wait, s")
    nlist.set_defaults(func=cmd_node_list)
    from aero_rig_nodes.ros2cli import graph_verbs

    ninfo = node.add_parser("info")
    ninfo.add_argument("node", help="e.g. /road_post")
    ninfo.add_argument("--spin-time", type=float, default=1.5, help="discovery wait, s")
    ninfo.set_defaults(func=graph_verbs.cmd_node_info)
    graph_verbs.add_parsers(verbs, topic)

    iface = verbs.add_parser("interface", help="message definitions").add_subparsers(dest="verb", required=True)
    iface.add_parser("list").set_defaults(func=cmd_interface)
    show = iface.add_parser("show")
    show.add_argument("type", help="<package>/msg/<Type>")
    show.set_defaults(func=cmd_interface)

    from aero_rig_nodes.ros2cli import bag as ros2_bag

    ros2_bag.add_parsers(verbs)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
