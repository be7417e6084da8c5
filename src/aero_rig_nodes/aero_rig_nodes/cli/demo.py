"""The README's main job: the full car on the 7-post rig, without and with transient aero.

    ./rig demo [--out bags/demo_<stamp>] [--sweep-s 15] [--rate-hz 1000] [--rig seven_post|quarter_car]

``--rig seven_post`` (the default):

1. brings up the 7-post rig as separate processes (`bringup --rig seven_post`: bag_logger,
   car_plant, four road_post, three aero_load) twice, with the packaged F4 single-seater:
   once with the steady aero map only (``--aero-model steady``: what the loaders apply when
   downforce follows ride height at once) and once with transient aero (``transient``: the
   wings' Theodorsen added mass and circulatory lag on heave and pitch as well);
2. each run is one test sequence: heave, pitch and roll log sweeps, 1-20 Hz at a constant
   0.1 m/s velocity amplitude (displacement capped at 5 mm), tapered in and out, each
   followed by a rest so it rings down;
3. records both runs as bags (`<out>/steady`, `<out>/transient`), writes the 7-post report
   (`<out>/report`: PNGs, summary.md, summary.json) and prints the headline numbers: per
   mode, how much transient aero changes contact-patch load variation, ride-height
   variation and the body modes.

``--rig quarter_car``: the paper's quarter car without and with the wing (0.5 s rest, a
10 mm road step, a 2 mm log sweep 0.5-30 Hz, a hold), as the quarter-car report.

Every run has the supervisor's verdict; a run that does not pass stops the demo (exit 1)
with the run's one-line reason, and no report is written from it.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from aero_rig_nodes.cli.progress import Progress, add_progress_arguments

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

# (imported after the environment is set: it brings rclpy in)

from aero_rig_nodes.nodes.road_post import IDEAL_POST

SEVEN_POST_MODES = ("heave", "pitch", "roll")
# The 7-post sweep: constant velocity amplitude as rigs run it, so the displacement falls as
# 1/f (0.1 m/s is 16 mm at 1 Hz: capped at 5 mm below ~3.2 Hz, 0.8 mm at 20 Hz).
SWEEP = "sweep_log f0_hz=1 f1_hz=20 velocity_mps=0.1 max_amplitude_m=0.005 taper_s=0.5"
REST_S = 2.0        # after each sweep: the body modes (1-10 Hz, zeta ~0.3) ring down in < 1 s


@dataclass(frozen=True)
class Run:
    """One bring-up of the demo: its name (the bag's folder) and the bringup arguments."""

    name: str
    title: str
    argv: tuple[str, ...]


def seven_post_sequence(sweep_s: float) -> str:
    """heave, pitch, roll sweeps with rests between: one ``--test`` line."""
    lines = ["heave rest duration_s=0.5"]
    for mode in SEVEN_POST_MODES:
        lines += [f"{mode} {SWEEP} duration_s={sweep_s:g}", f"{mode} rest duration_s={REST_S:g}"]
    return "; ".join(lines)


def quarter_car_sequence(sweep_s: float) -> list[str]:
    return ["rest duration_s=0.5",  # at rest first, so the step stands out
            "step amplitude_m=0.01 duration_s=3.0",
            f"sweep_log amplitude_m=0.002 f0_hz=0.5 f1_hz=30.0 taper_s=0 duration_s={sweep_s:g}",
            "rest duration_s=2.5"]


def seven_post_runs(sweep_s: float) -> list[Run]:
    test = seven_post_sequence(sweep_s)
    return [Run(model, f"aero {model}", ("--rig", "seven_post", "--aero-model", model, "--test", test))
            for model in ("steady", "transient")]


def quarter_car_runs(sweep_s: float) -> list[Run]:
    segments = "[" + ",".join(f"'{s}'" for s in quarter_car_sequence(sweep_s)) + "]"
    post = ("--post", f"test.segments:={segments}", *(f"{k}:={v}" for k, v in IDEAL_POST.items()))
    return [Run("no_aero", "without the wing", ("--no-aero", *post)),
            Run("aero", "with the wing", post)]


def record_run(run: Run, bag: Path, args: argparse.Namespace, prog: str = "demo") -> None:
    argv = ["ros2", "run", "aero_rig_nodes", "bringup", "--bag", str(bag), "--rate-hz", f"{args.rate_hz:g}",
            "--timeout", f"{args.timeout_s:g}", *run.argv]
    t0 = time.monotonic()
    Progress.from_args(prog, args).phase(f"{run.title} -> {bag} (bringup, nine processes or three)")
    done = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if done.returncode != 0:
        print(done.stdout[-4000:], file=sys.stderr)
        raise DemoFailed(f"bring-up {run.title} failed (exit {done.returncode}): {_last_error(done.stdout)}")
    verdict = [line for line in done.stdout.splitlines() if line.startswith("[bringup]")]  # its last: the verdict
    print(f"[{prog}]   {verdict[-1].split('] ', 1)[-1] if verdict else 'done'} "
          f"({time.monotonic() - t0:.1f} s wall)", flush=True)


class DemoFailed(Exception):
    """A run of the demo did not pass: the message is its one line."""


def _last_error(output: str) -> str:
    """bringup's last line is the run's verdict (or its error)."""
    lines = [line for line in output.splitlines() if line.strip()]
    return (lines or ["no output"])[-1].strip()


def seven_post_report(bags: dict[str, Path], out: Path, progress) -> dict:
    """rig_report as from the shell (the car and aero model from each bag), its headline kept for the end."""
    from aero_rig_nodes.cli.rig_report import main as rig_report
    progress("the report (rig_report)")
    argv = [*map(str, bags.values()), "--labels", *bags, "--out", str(out), "--quiet"]
    with contextlib.redirect_stdout(io.StringIO()):
        code = rig_report(argv)
    if code != 0:
        raise DemoFailed(f"rig_report {' '.join(argv)} failed (exit {code})")
    return json.loads((out / "summary.json").read_text())


def quarter_car_report(bags: dict[str, Path], out: Path, progress) -> dict:
    from aero_rig_nodes.analysis.report import write_report
    from aero_rig_nodes.records import load_input
    from aero_rig_nodes.physics.params import RigParams
    rig = RigParams.paper()
    records = [load_input(path, rig) for path in bags.values()]
    return write_report(records, out, list(bags), rig, progress=progress)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.split("\n\n")[0])
    parser.add_argument("--rig", default="seven_post", choices=["seven_post", "quarter_car"],
                        help="the full car on the 7-post rig (default), or the paper's quarter car")
    parser.add_argument("--out", type=Path, default=Path("bags") / time.strftime("demo_%Y_%m_%d-%H_%M_%S"))
    parser.add_argument("--sweep-s", type=float, default=None,
                        help="each sweep's length, s (default 15 on the 7-post rig, 30 on the quarter car)")
    parser.add_argument("--rate-hz", type=float, default=1000.0)
    parser.add_argument("--timeout-s", type=float, default=600.0, help="wall-clock limit of each run, s")
    add_progress_arguments(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.out.exists():
        print(f"[demo] error: {args.out} exists already", file=sys.stderr)
        return 2
    seven = args.rig == "seven_post"
    sweep_s = args.sweep_s if args.sweep_s is not None else (15.0 if seven else 30.0)
    if not sweep_s > 0:
        print(f"[demo] error: --sweep-s {sweep_s:g}: must be > 0", file=sys.stderr)
        return 2
    runs = seven_post_runs(sweep_s) if seven else quarter_car_runs(sweep_s)
    args.out.mkdir(parents=True)
    bags = {run.name: args.out / run.name for run in runs}
    try:
        for run in runs:
            record_run(run, bags[run.name], args)
        summary = (seven_post_report if seven else quarter_car_report)(bags, args.out / "report",
                                                                        Progress.from_args("demo", args))
    except DemoFailed as err:
        print(f"[demo] error: {err}", file=sys.stderr)
        return 1
    print(f"[demo] report: {args.out / 'report' / 'summary.md'}")
    headline = summary["headline"]
    print("\n".join(headline) if isinstance(headline, list) else headline)
    return 0


if __name__ == "__main__":
    sys.exit(main())
