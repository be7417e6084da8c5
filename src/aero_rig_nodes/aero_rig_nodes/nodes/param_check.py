"""No parameter is silently ignored: every override a node is given must mean something.

rcl merges ``--params-file`` and ``-p`` before rclpy sees them and drops what does
not fit: a ``-p`` value of the wrong type for a key the file also sets is lost, the
file's value is used, and nothing is said. So a node checks what it was given itself,
from its own argument list, against what the rig's nodes declare:

* a key in a section for this node (``/**``, its name) or a ``-p`` must be a rig
  parameter: declared by this node, or (for a ``/**`` section, which every node
  reads) by another rig node; a misspelt key is an error with the nearest names;
* the value must have the declared type (a double is a number with a decimal point
  or an exponent, as rclpy reads it; ``30`` is an integer);
* ``quarter_car.*``/``wing.*``/``effects.*`` keys are the physics core's, checked
  the way ``RigParams`` checks a file (``<key> = <value>: unknown key (expected ...)``).

Errors are ``NodeConfigError``: the node exits 2 with one line naming key and value.
"""
from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from aero_rig_nodes.nodes.common import NodeConfigError
from aero_rig_nodes.physics.yaml_text import load_yaml

__all__ = ["Override", "overrides_from_args", "check_overrides", "ROS_BUILTIN_PARAMS"]

# Parameters rclpy itself declares on every node (or reads from overrides).
ROS_BUILTIN_PARAMS = ("use_sim_time", "start_type_description_service")


class Override:
    """One value given to a node: its name, value, where it came from, and whether it was
    aimed at this node alone (a ``-p`` or the node's own section) or at every node."""

    __slots__ = ("name", "value", "source", "shared")

    def __init__(self, name: str, value: Any, source: str, shared: bool) -> None:
        self.name, self.value, self.source, self.shared = name, value, source, shared


def _flatten(data: Mapping[str, Any], prefix: str = "") -> Iterable[tuple[str, Any]]:
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            yield from _flatten(value, f"{name}.")
        else:
            yield name, value


def _read_params_file(path: str) -> Mapping[str, Any]:
    p = Path(path)
    if not p.is_file():
        raise NodeConfigError(f"--params-file {path}: no such file")
    try:
        data = load_yaml(p.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise NodeConfigError(f"--params-file {path}: not valid YAML ({first})") from err
    if not isinstance(data, Mapping):
        raise NodeConfigError(f"--params-file {path}: top level must be a mapping of node names")
    return data


def _file_overrides(path: str, node_name: str) -> list[Override]:
    out = []
    for section, body in _read_params_file(path).items():
        if not isinstance(body, Mapping) or "ros__parameters" not in body:
            raise NodeConfigError(f"--params-file {path}: section {section!r} has no ros__parameters")
        shared = section in ("/**", "**", "/*")
        if not shared and str(section).lstrip("/") != node_name:
            continue  # another node's section
        params = body["ros__parameters"]
        if not isinstance(params, Mapping):
            raise NodeConfigError(f"--params-file {path}: {section}.ros__parameters must be a mapping")
        out += [Override(name, value, f"--params-file {path}", shared) for name, value in _flatten(params)]
    return out


def overrides_from_args(args: Iterable[str], node_name: str) -> list[Override]:
    """The ``-p`` values and params-file keys for ``node_name`` in a ROS argument list."""
    args, out, in_ros = list(args), [], False
    i = 0
    while i < len(args):
        arg = args[i]
        if arg == "--ros-args":
            in_ros = True
        elif arg == "--":
            in_ros = False
        elif in_ros and arg in ("-p", "--param") and i + 1 < len(args):
            i += 1
            name, sep, text = args[i].partition(":=")
            if not sep:
                raise NodeConfigError(f"-p {args[i]!r}: expected NAME:=VALUE")
            try:
                value = load_yaml(text) if text else ""
            except yaml.YAMLError:
                value = text
            out.append(Override(name, value, "-p", shared=False))
        elif in_ros and arg == "--params-file" and i + 1 < len(args):
            i += 1
            out += _file_overrides(args[i], node_name)
        i += 1
    return out


_TYPES = {bool: "BOOL", int: "INTEGER", float: "DOUBLE", str: "STRING"}


def _type_name(value: Any) -> str:
    if isinstance(value, list):
        inner = {_type_name(v) for v in value}
        return (inner.pop() + "_ARRAY") if len(inner) == 1 else "ARRAY"
    return _TYPES.get(type(value), type(value).__name__)


def _fits(declared: Any, value: Any) -> bool:
    if isinstance(declared, bool) or isinstance(value, bool):
        return isinstance(declared, bool) and isinstance(value, bool)
    if isinstance(declared, list):
        return isinstance(value, list) and (not value or not declared or
                                            all(_fits(declared[0], v) for v in value))
    return type(declared) is type(value)


def check_overrides(overrides: Iterable[Override], declared: Mapping[str, Any],
                    known_elsewhere: Iterable[str], sections: Mapping[str, Iterable[str]]) -> None:
    """Raise ``NodeConfigError`` for the first override that would be ignored or mistyped.

    ``declared``: this node's parameters and their current (default-typed) values;
    ``known_elsewhere``: parameters other rig nodes declare; ``sections``: the physics
    core's sections and their keys (``quarter_car`` -> field names).
    """
    elsewhere = set(known_elsewhere) | set(ROS_BUILTIN_PARAMS)
    everything = sorted(set(declared) | elsewhere)
    for o in overrides:
        section, dot, key = o.name.partition(".")
        if dot and section in sections and o.name not in declared and o.name not in elsewhere:
            known = list(sections[section])
            raise NodeConfigError(f"{o.name} = {o.value!r}: unknown key (expected one of {', '.join(known)}) "
                                  f"[{o.source}]")
        if o.name in declared:
            if not _fits(declared[o.name], o.value):
                raise NodeConfigError(f"parameter {o.name} = {o.value!r}: must be {_type_name(declared[o.name])}, "
                                      f"got {_type_name(o.value)} [{o.source}]")
            continue
        if o.shared and o.name in elsewhere:
            continue  # a /** key for another rig node
        near = difflib.get_close_matches(o.name, everything, n=3)
        hint = f" (did you mean {', '.join(near)}?)" if near else ""
        where = "no rig node declares it" if o.name not in elsewhere else "this node does not declare it"
        raise NodeConfigError(f"parameter {o.name} = {o.value!r}: unknown, {where}{hint} [{o.source}]")
