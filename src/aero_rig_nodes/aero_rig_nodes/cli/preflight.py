"""What bringup checks from its arguments alone, before the first process starts.

Everything a node would refuse at its start, and that bringup can know from the command
line, is refused here: one line, exit 2, no process, nothing created. The arguments
themselves (timeout, rate, overrides); the params file (it reads as the rig's car, every
section is a node's, every key of a shared section is a rig parameter); the test (it
parses, every drive file it names reads back, no segment is at or above the posts'
Nyquist frequency, no post is asked beyond its stroke); the bag folder (new, and its
parent writable).

The posts' stroke is the smaller of the end stop (``stroke_limit_m``: the actuator clips,
the car sees another road) and the stroke interlock (``interlock_stroke_m``: the run
trips), as the posts will have them: their declared defaults, then the params file's
sections for them, then ``--post``. The check is on the command (what the test asks);
a servo lag or a velocity limit can only make the motion smaller. A random road's segments
are not evaluated here (a sum of thousands of cosines: 14 s for a 70 s road on four posts,
more than the posts spend on it in the run); their size is the road class's, and the
stroke interlock still trips a run whose road is beyond it.
"""
from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["UsageError", "preflight", "check_test", "OVERRIDE_GROUPS"]

OVERRIDE_GROUPS = ("post", "plant", "aero")   # --post NAME:=VALUE ... for those nodes


class UsageError(ValueError):
    """A bad argument or file: one line, exit 2, nothing started."""


def default_params_file(rig: str) -> str:
    from aero_rig_nodes.nodes.vehicle_params import DEFAULT_CAR
    from aero_rig_nodes.physics.params import default_params_path
    from aero_rig_nodes.physics.vehicle.params import config_path

    return str(default_params_path() if rig == "quarter_car" else config_path(f"{DEFAULT_CAR}.yaml"))


def preflight(args: argparse.Namespace) -> str:
    """Check the arguments and files; the params file to use. ``UsageError`` otherwise."""
    if not args.timeout > 0:
        raise UsageError(f"--timeout {args.timeout:g}: must be > 0 s")
    if not args.rate_hz > 0:
        raise UsageError(f"--rate-hz {args.rate_hz:g}: must be > 0 Hz")
    for group in OVERRIDE_GROUPS:
        for item in getattr(args, group):
            if ":=" not in item:
                raise UsageError(f"--{group} {item!r}: expected NAME:=VALUE")
    params_file = args.params or default_params_file(args.rig)
    car = _check_params_file(args.rig, params_file)
    specs = check_test(args)
    _check_strokes(args, params_file, specs, car)
    if args.bag:
        _check_bag_folder(Path(args.bag))
    if args.no_aero:
        args.aero_model = "none"
    return params_file


def _check_params_file(rig: str, params_file: str):
    """The car (None for the quarter car) of a params file that every rig node can take."""
    from aero_rig_nodes.nodes.common import NodeConfigError
    from aero_rig_nodes.nodes.param_check import Override, check_overrides, overrides_from_args
    from aero_rig_nodes.nodes.registry import physics_sections, rig_parameter_names
    from aero_rig_nodes.physics.errors import ParameterError
    from aero_rig_nodes.physics.params import RigParams
    from aero_rig_nodes.physics.vehicle import CarParams

    if not Path(params_file).is_file():
        raise UsageError(f"--params {params_file}: no such file")
    try:
        if rig == "quarter_car":
            RigParams.from_yaml(params_file)
            car = None
        else:
            car = CarParams.from_yaml(params_file)
    except ParameterError as err:
        raise UsageError(f"--params {params_file}: {err}") from err
    try:   # the nodes' own check, every key taken as one any rig node may declare
        shared = [Override(o.name, o.value, o.source, True)
                  for o in overrides_from_args(["--ros-args", "--params-file", params_file], "")]
        check_overrides(shared, {}, rig_parameter_names(), physics_sections())
    except NodeConfigError as err:
        raise UsageError(" ".join(str(err).split())) from err
    return car


def check_test(args: argparse.Namespace) -> list:
    """The test's description (``--test`` and ``--post test.*``) parses, before any node starts,
    and asks nothing of the posts at or above their Nyquist frequency (sampled at the rig's
    rate a 2 kHz sine on a 1 kHz rig is a constant: it ran and passed with posts that never
    moved); its segments go into the run's record (``args.segments``). The specs."""
    import yaml

    from aero_rig_nodes.physics.rigtest import TestSpecError, parse_sequence, specs_from_params
    from aero_rig_nodes.physics.yaml_text import load_yaml

    try:
        given = {}
        for item in args.post:
            name, _, text = item.partition(":=")
            if name.startswith("test."):
                given[name] = load_yaml(text)
        specs = specs_from_params(given)
        if args.test is not None and not args.test.strip():
            raise UsageError("--test is empty: name a test, or leave --test out for the posts' default")
        if args.test:
            specs = parse_sequence(args.test, specs[0])
    except (TestSpecError, yaml.YAMLError) as err:
        raise UsageError(f"the test: {err}") from err
    nyquist = 0.5 * args.rate_hz
    for i, spec in enumerate(specs, 1):
        top = spec.highest_frequency_hz
        if top is not None and top >= nyquist:
            what = f"{spec.signal} at {top:g} Hz" if spec.signal == "sine" else f"{spec.signal} to {top:g} Hz"
            raise UsageError(f"the test: segment {i}: {what} is at or above the posts' Nyquist frequency "
                             f"({nyquist:g} Hz at {args.rate_hz:g} Hz): the posts cannot play it")
    args.segments = [spec.to_dict() for spec in specs]
    return list(specs)


def _check_strokes(args: argparse.Namespace, params_file: str, specs: list, car) -> None:
    """Compile the test as the posts will (drive files read, the car's wheelbase and track) and
    refuse a command beyond the posts' stroke (module docstring)."""
    from aero_rig_nodes.nodes.rig_layout import role_names
    from aero_rig_nodes.physics.rigtest import DriveFileError, TestDrive, TestSpecError

    seven = args.rig == "seven_post"
    try:
        drive = (TestDrive(specs, 4, car.wheelbase_m, car.front_axle.track_m) if seven else TestDrive(specs, 1))
    except (TestSpecError, DriveFileError) as err:
        raise UsageError(f"the test: {' '.join(str(err).split())}") from err
    dt_s = 1.0 / args.rate_hz
    t_s = np.arange(int(round(drive.duration_s / dt_s))) * dt_s
    segment = np.clip(np.searchsorted(drive.starts_s, t_s, side="right") - 1, 0, len(specs) - 1)
    t_s = t_s[np.array([spec.signal != "random" for spec in specs])[segment]]   # see the module docstring
    for corner, name in enumerate(role_names(args.rig)["post"]):
        stroke_m, which = _post_stroke(args, params_file, name)
        command = np.abs(drive.post(t_s, corner))
        k = int(np.argmax(command)) if command.size else 0
        if command.size and command[k] > stroke_m:
            raise UsageError(f"the test: post {name} is asked {command[k]:.4g} m at t = {t_s[k]:.3f} s, beyond its "
                             f"{which} ({stroke_m:g} m): the run would {'trip' if 'interlock' in which else 'clip'}")


def _post_stroke(args: argparse.Namespace, params_file: str, node_name: str) -> tuple[float, str]:
    """(stroke [m], which limit) a post of that name will have."""
    from aero_rig_nodes.nodes.declarations import ROAD_POST_PARAMS
    from aero_rig_nodes.nodes.param_check import overrides_from_args

    values = {spec.name: spec.default for spec in ROAD_POST_PARAMS}
    argv = ["--ros-args", "--params-file", params_file] + [a for item in args.post for a in ("-p", item)]
    values.update({o.name: o.value for o in overrides_from_args(argv, node_name)})
    end_stop, interlock = float(values["stroke_limit_m"]), float(values["interlock_stroke_m"])
    if interlock < end_stop:
        return interlock, "stroke interlock (interlock_stroke_m)"
    return end_stop, "end stop (stroke_limit_m)"


def _check_bag_folder(bag: Path) -> None:
    """A new folder whose nearest existing parent takes a new folder (tried, and removed)."""
    if bag.exists():
        raise UsageError(f"bag folder {bag} exists already (a bag is never overwritten)")
    parent = bag.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"--bag {bag}: {parent} is not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".bag_probe_", dir=parent))
    except OSError as err:
        raise UsageError(f"--bag {bag}: cannot create a folder in {parent} ({err.strerror})") from err
