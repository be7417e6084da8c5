"""The rosbags typestore of the rig: ROS 2 Jazzy types plus aero_rig_msgs from its .msg text.

No ROS install is needed to read a bag: the .msg files are found through the ament
index (``share/aero_rig_msgs/msg``) when one is set up, else in the source tree next
to this package (``src/aero_rig_msgs/msg``).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

from rosbags.typesys import Stores, TypesysError, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from .errors import BagTypeError

__all__ = ["RIG_PACKAGE", "msg_dir", "rig_typestore", "rig_msgtypes", "normalize_msgtype",
           "typestore_for"]

RIG_PACKAGE = "aero_rig_msgs"
_SOURCE_MSG_DIR = Path(__file__).resolve().parents[3] / RIG_PACKAGE / "msg"


def msg_dir() -> Path:
    """Folder holding the aero_rig_msgs .msg files (ament index first, then source tree)."""
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory(RIG_PACKAGE)) / "msg"
        if any(share.glob("*.msg")):
            return share
    except (ImportError, LookupError, ValueError, OSError):
        pass  # no ROS environment: fall back to the source tree
    if any(_SOURCE_MSG_DIR.glob("*.msg")):
        return _SOURCE_MSG_DIR
    raise BagTypeError(_SOURCE_MSG_DIR, f"no {RIG_PACKAGE} .msg files found (ament index "
                       f"AMENT_PREFIX_PATH={os.environ.get('AMENT_PREFIX_PATH', '')!r} or source tree)")


@functools.cache
def rig_typestore() -> Typestore:
    """Stores.ROS2_JAZZY plus every aero_rig_msgs message (built once per process)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(msg_dir().glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(encoding="utf-8"),
                                        f"{RIG_PACKAGE}/msg/{path.stem}"))
    store.register(types)
    return store


def rig_msgtypes() -> tuple[str, ...]:
    """Full names of the aero_rig_msgs types, e.g. ``aero_rig_msgs/msg/CornerState``."""
    return tuple(sorted(name for name in rig_typestore().fielddefs
                        if name.startswith(f"{RIG_PACKAGE}/")))


def normalize_msgtype(name: str) -> str:
    """``pkg/Name`` or ``pkg/msg/Name`` -> ``pkg/msg/Name`` (the form bags store)."""
    parts = name.strip().split("/")
    if len(parts) == 2 and all(parts):
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and all(parts):
        return name.strip()
    raise BagTypeError(None, f"message type {name!r} is not of the form pkg/msg/Name")


@functools.lru_cache(maxsize=128)
def typestore_for(msgtype: str, msgdef: str = "", encoding: str = "ros2msg") -> tuple[Typestore, bool]:
    """The store to decode ``msgtype`` recorded with definition ``msgdef``; (store, from_bag).

    The package's store when the bag holds no definition or the same one (field for
    field); otherwise a store built from the bag's own definition, so a bag recorded
    with an older message version still decodes as it was written.
    """
    rig = rig_typestore()
    if not msgdef.strip():
        if msgtype in rig.fielddefs:
            return rig, False
        raise BagTypeError(None, f"message type {msgtype} is not known and the bag holds no definition")
    try:
        if encoding == "ros2idl":
            types = get_types_from_idl(msgdef)
        else:
            types = get_types_from_msg(msgdef, msgtype)
    except Exception as err:  # the rosbags parsers raise assorted errors
        raise BagTypeError(None, f"the definition of {msgtype} stored in the bag does not parse: {err}") from err
    if msgtype not in types:
        raise BagTypeError(None, f"the definition stored for {msgtype} does not define it")
    if all(rig.fielddefs.get(name) == fields for name, fields in types.items()):
        return rig, False
    for base in (Stores.ROS2_JAZZY, Stores.EMPTY):
        store = get_typestore(base)
        try:
            store.register(types)
        except TypesysError:
            continue  # conflicts with a Jazzy type: use the bag's definitions alone
        if msgtype in store.fielddefs:
            return store, True
    raise BagTypeError(None, f"the definition of {msgtype} stored in the bag is incomplete")
