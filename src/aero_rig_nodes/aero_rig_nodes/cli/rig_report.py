"""rig_report: one or two rig runs (bags or measured-data CSVs) -> a report folder.

    rig_report BAG [BAG2] --out DIR [--labels no_aero aero] [--params params.yaml] [--window T0 T1]

Each input is a rosbag2 bag folder recorded by the rig (read through
``aero_rig_nodes.bagio``, in constant memory per chunk) or a CSV in the measured-data
contract (README). The bag says which rig recorded it: one corner per tick is the
quarter car (today's report, ``analysis.write_report``), four the 7-post rig (the car
report, ``analysis.car.write_car_report``: grip per corner, platform, aero balance, FRFs
per test mode with the modes identified, dampers). ``--corner`` analyses one corner of a
7-post bag as a quarter car. Two runs must come from the same rig.

Parameters. Quarter car: ``--params`` (RigParams YAML), else a YAML beside the first CSV
(``<name>.yaml`` or ``params.yaml``), else the paper's quarter car. 7-post: ``--params``
(the car's ROS 2 params YAML), else the car the bring-up stored with each bag
(metadata ``custom_data["aero_rig.params"]``); a bag with neither is refused.
``--window T0 T1`` analyses the part of each run from T0 to T1 s (a track section). The
7-post run's aero model (none, steady, quasi_steady, transient) is ``--aero-model`` if
given, else the one its run summary names (the bring-up's test line), else it follows from
the loaders (none without /aero_load).

A bag is analysed only if the run it holds passed (the run summary its recorder
stored: every planned tick, no trip, no fault, nothing lost); any other run is refused
with one line and exit 2, unless ``--allow-failed-run``, and then every report says
so at the top. A post in HOLD is never analysed: the record ends where HOLD began.

Bad input (a missing, empty, truncated or corrupt bag, a bag without the topics the
analysis needs, a CSV with missing columns, NaNs or a non-monotonic time column, a bad
parameter file) prints ONE line naming the file and the problem on stderr and exits 2:
never a traceback, never a report from data that cannot be trusted. A bug of the
report itself exits 1 with one line (RIG_REPORT_DEBUG=1 shows the traceback).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

from aero_rig_nodes.analysis import AnalysisError, write_report
from aero_rig_nodes.analysis.car import CarRecord, CarReportOptions, write_car_report
from aero_rig_nodes.bagio import BagError
from aero_rig_nodes.cli.progress import Progress, add_progress_arguments
from aero_rig_nodes.physics import ParameterError, RigParams
from aero_rig_nodes.physics.vehicle import AERO_MODELS
from aero_rig_nodes.records import InputError, car_params_of, input_kind, load_car_input, load_input
from aero_rig_nodes.run import RunRefused
from aero_rig_nodes.run.gate import ALLOW_FLAG

__all__ = ["main"]

PROG = "rig_report"


class _Say:
    """Notes on what the report assumed (the car it used, a recovered bag): on stderr unless
    ``--quiet``, wherever it goes. ``progress`` (reading, analysing, plotting) follows
    ``cli.progress``: on a terminal only, or with ``--verbose``."""

    def __init__(self, args) -> None:
        self.quiet = args.quiet
        self.progress = Progress.from_args(PROG, args)

    def __call__(self, msg: str) -> None:
        if not self.quiet:
            print(f"{PROG}: {msg}", file=sys.stderr, flush=True)


def _params(arg: str | None, inputs: Sequence[Path], say: Callable[[str], None]) -> RigParams:
    if arg:
        path = Path(arg)
    else:
        beside = [c for p in inputs if p.suffix.lower() == ".csv"
                  for c in (p.with_suffix(".yaml"), p.parent / "params.yaml") if c.is_file()]
        if not beside:
            say("no --params: using the paper's quarter car (config/quarter_car_paper.yaml)")
            return RigParams.paper()
        path = beside[0]
        say(f"parameters from {path}")
    try:
        return RigParams.from_yaml(path)
    except ParameterError as err:
        raise InputError(err if str(path) in str(err) else f"{path}: {err}") from err
    except OSError as err:
        raise InputError(f"{path}: cannot read the parameter file: {err.strerror or err}") from err


def _window(record, window: Sequence[float] | None):
    """The record cut to [T0, T1) s (a track section); a quarter-car record by its time column too."""
    if not window:
        return record
    if isinstance(record, CarRecord):
        return record.window(*window)
    t = record.time_s
    lo, hi = int(t.searchsorted(window[0])), int(t.searchsorted(window[1]))
    if hi - lo < 3:
        raise InputError(f"{record.source}: window {window[0]:g}-{window[1]:g} s holds {max(hi - lo, 0)} "
                         f"sample(s) of {t[0]:.3f}-{t[-1]:.3f} s; need at least 3")
    return record.slice(lo, hi)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="Turn one or two rig runs (bag folders or measured-data "
                                "CSVs) into a report folder: PNG plots and a markdown summary of the metrics. "
                                "A 7-post bag (four corners) gives the car report.")
    p.add_argument("inputs", nargs="+", metavar="BAG_OR_CSV", help="one or two runs (e.g. without and with aero)")
    p.add_argument("--out", required=True, help="report folder (created; report files in it are replaced)")
    p.add_argument("--labels", nargs="+", help="one label per run (default: the input names)")
    p.add_argument("--params", help="parameter YAML: RigParams (quarter car) or the car's ROS 2 params (7-post; "
                                    "default: the one stored with the bag)")
    p.add_argument("--threshold", type=float, default=0.5,
                   help="grip: count the time the tyre load is below this fraction of static (default 0.5)")
    p.add_argument("--min-coherence", type=float, default=0.99,
                   help="compare measured and model FRF where the coherence is at least this (default 0.99)")
    p.add_argument("--window", type=float, nargs=2, metavar=("T0_S", "T1_S"),
                   help="analyse only this time range of each run [s from its start] (a track section)")
    p.add_argument("--plank-height", type=float, default=0.0, metavar="M",
                   help="7-post: ride height [m] below which the floor strikes (default 0)")
    p.add_argument("--min-ride-height", type=float, nargs=2, metavar=("FRONT_M", "REAR_M"),
                   help="7-post: count the time below these ride heights [m] (default: the aero map's lowest)")
    p.add_argument("--resolution", type=float, default=0.15, metavar="HZ",
                   help="7-post: FRF frequency resolution [Hz] (default 0.15)")
    p.add_argument("--aero-model", choices=AERO_MODELS,
                   help="7-post: the aero the run had (default: what its run summary says, else from the loaders)")
    p.add_argument("--corner", type=int, help="corner id to analyse as a quarter car when a bag holds several")
    p.add_argument("--recover", action="store_true",
                   help="read an interrupted recording up to its last complete chunk")
    p.add_argument(ALLOW_FLAG, dest="allow_failed", action="store_true",
                   help="analyse a bag whose run did not pass (tripped, faulted, lost messages, no summary); "
                        "every report then says so at the top")
    add_progress_arguments(p)
    return p


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split())


def _guarded(path: Path, load: Callable[[], object]):
    """``load()``; a reader failure nobody foresaw is still this file's problem (one line, exit 2)."""
    try:
        return load()
    except (BagError, AnalysisError, InputError, ParameterError, RunRefused):
        raise
    except Exception as err:
        raise InputError(f"{path}: cannot be read: {type(err).__name__}: {err}") from err


def _quarter_report(args, inputs: list[Path], labels: list[str], say) -> dict:
    rig = _params(args.params, inputs, say)
    records = [_window(_guarded(path, lambda: load_input(path, rig, recover=args.recover, corner=args.corner,
                                                         say=say, allow_failed=args.allow_failed)), args.window)
               for path in inputs]
    return write_report(records, args.out, labels, rig, threshold_fraction=args.threshold,
                        min_coherence=args.min_coherence, progress=say.progress)


def _car_report(args, inputs: list[Path], labels: list[str], say) -> dict:
    params = [car_params_of(args.params, path, say) for path in inputs]
    records = [_window(_guarded(path, lambda: load_car_input(path, car, recover=args.recover, say=say,
                                                             allow_failed=args.allow_failed,
                                                             aero_model=args.aero_model)), args.window)
               for path, car in zip(inputs, params)]
    options = CarReportOptions(threshold_fraction=args.threshold, min_coherence=args.min_coherence,
                               resolution_hz=args.resolution, plank_height_m=args.plank_height,
                               min_ride_height_m=tuple(args.min_ride_height) if args.min_ride_height else None)
    return write_car_report(records, args.out, labels, params, options=options, progress=say.progress)


def _rig_of(inputs: list[Path], args) -> str:
    """"seven_post" when every input is a 7-post bag (and no --corner), else the quarter car's report."""
    kinds = [_guarded(path, lambda: input_kind(path, recover=args.recover)) for path in inputs]
    car = [k == "seven_post" for k in kinds]
    if args.corner is not None or not any(car):
        return "quarter_car"
    if not all(car):
        other = inputs[car.index(False)]
        raise InputError(f"{other}: is a {kinds[car.index(False)].replace('_', ' ')} run, {inputs[car.index(True)]} "
                         "a 7-post run: a report compares runs of one rig (--corner N reads one corner of a 7-post "
                         "bag as a quarter car)")
    return "seven_post"


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if len(args.inputs) > 2:
        print(f"{PROG}: error: give one or two runs, got {len(args.inputs)}", file=sys.stderr)
        return 2
    if args.labels and len(args.labels) != len(args.inputs):
        print(f"{PROG}: error: {len(args.labels)} label(s) for {len(args.inputs)} run(s)", file=sys.stderr)
        return 2
    say = _Say(args)
    inputs = [Path(p) for p in args.inputs]
    labels = args.labels or [p.stem if p.suffix.lower() == ".csv" else p.name for p in inputs]
    try:
        report = _car_report if _rig_of(inputs, args) == "seven_post" else _quarter_report
        summary = report(args, inputs, labels, say)
    except (BagError, AnalysisError, InputError, ParameterError, RunRefused) as err:
        print(f"{PROG}: {_one_line(err)}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"{PROG}: {err.filename or args.out}: {err.strerror or _one_line(err)}", file=sys.stderr)
        return 2
    except Exception as err:  # a bug of the report: still one line, but not blamed on the input
        if os.environ.get("RIG_REPORT_DEBUG"):
            traceback.print_exc()
        print(f"{PROG}: internal error: {type(err).__name__}: {_one_line(err)} "
              "(RIG_REPORT_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 1
    for line in summary["headline"]:
        print(line)
    print(f"report: {Path(args.out) / 'summary.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
