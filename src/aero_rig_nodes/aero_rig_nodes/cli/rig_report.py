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
import re
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
import tempfile

import yaml

from aero_rig_nodes.analysis import AnalysisError, BagRecordBuilder, MeasuredRecord, load_csv, write_report
from aero_rig_nodes.analysis.car import (CAR_NEEDED_TOPICS, CarRecord, CarRecordBuilder, CarReportOptions,
                                         corners_in_bag, write_car_report)
from aero_rig_nodes.analysis.from_bag import NEEDED_TOPICS
from aero_rig_nodes.bagio import BagError, BagMetadataError, BagReader, BagTruncatedError, read_run_summary
from aero_rig_nodes.cli.progress import Progress, add_progress_arguments
from aero_rig_nodes.physics import ParameterError, RigParams
from aero_rig_nodes.physics.vehicle import AERO_MODELS, CarParams, VehicleConfig
from aero_rig_nodes.run import RunRefused, require_passed
from aero_rig_nodes.run.gate import ALLOW_FLAG

__all__ = ["main", "load_input", "load_car_input", "input_kind", "InputError"]

PROG = "rig_report"
PROGRESS_MIN_MESSAGES = 100_000  # below this a bag reads in well under a second: no progress lines
PROGRESS_STEP = 0.1
PARAMS_KEY = "aero_rig.params"   # bag metadata custom_data: the run's car (ROS 2 params YAML text)
AERO_IN_TEST = re.compile(r"\baero (" + "|".join(AERO_MODELS) + r")\b")   # bring-up's test line


class InputError(Exception):
    """An input that cannot be used; the message names the file. Exit code 2."""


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


def _stream(path: Path, make_builder, needed: Sequence[str], *, recover: bool, say: Callable[[str], None],
            gate: Callable[[], None]):
    """Read the bag's topics batch by batch into ``make_builder(counts, types)``; ``gate`` runs once the
    bag opened and has the needed topics (the verdict)."""
    with BagReader(path, recover=recover) as bag:
        topics = bag.topics
        for topic in needed:
            if topic not in topics:
                next(iter(bag.batches([topic])), None)  # bagio names the problem (missing, or undecodable type)
        gate()
        builder = make_builder({t: i.count for t, i in topics.items()}, {t: i.msgtype for t, i in topics.items()})
        total = sum(topics[t].count for t in builder.topics)
        done, shown = 0, 0.0
        for topic, batch in bag.batches(builder.topics):
            builder.add(topic, batch)
            done += len(batch)
            if total >= PROGRESS_MIN_MESSAGES and done / total >= shown + PROGRESS_STEP:
                shown = done / total
                getattr(say, "progress", say)(f"reading {path}: {100 * shown:.0f} % ({done} / {total} messages)")
        if bag.recovered_messages is not None:
            say(f"{path}: interrupted recording, read the {bag.recovered_messages} messages of its complete chunks")
    return builder


def _read_bag(path: Path, rig: RigParams, *, recover: bool, corner: int | None,
              say: Callable[[str], None], gate: Callable[[], None] = lambda: None) -> MeasuredRecord:
    """The bag's quarter-car record (one corner)."""
    builder = _stream(path, lambda counts, types: BagRecordBuilder(counts, str(path), corner=corner, types=types),
                      NEEDED_TOPICS, recover=recover, say=say, gate=gate)
    return builder.build(rig)


def _gated(path: Path, read: Callable[[Callable[[], None]], object], *, recover: bool, allow_failed: bool,
           say: Callable[[str], None]):
    """``read(gate)`` with the run's verdict checked first; the record's meta gets the verdict and banner.

    A bag must hold a passed run (``RunRefused`` otherwise) unless ``allow_failed``; a
    recovered bag holding less than its recorder wrote is not the run that passed either.
    """
    verdict: dict = {}

    def gate():  # the bag is a bag: does it hold a run that passed?
        verdict["summary"] = summary = read_run_summary(path, recover=recover)
        verdict["banner"] = require_passed(summary, str(path), allow=allow_failed)
        return summary

    with _recover_hint(recover):
        record = read(gate)
    summary, banner = verdict["summary"], verdict["banner"]
    record.meta["run_verdict"] = summary.headline() if summary is not None else "no run summary"
    if banner is None and summary is not None:
        banner = _short_of_summary(record, summary, str(path), allow_failed)
    if banner:
        record.meta["run_banner"] = banner
        say(banner)
    return record


class _recover_hint:
    """A truncated or stale bag's error names the CLI's own flag (``--recover``)."""

    def __init__(self, recover: bool) -> None:
        self.recover = recover

    def __enter__(self) -> None:
        return None

    def __exit__(self, exc_type, err, tb) -> bool:
        if exc_type is not None and issubclass(exc_type, (BagTruncatedError, BagMetadataError)):
            if not self.recover and "recover=True" in str(err):
                raise InputError(f"{err} ({PROG} --recover does that)") from err
        return False


def load_input(path: str | Path, rig: RigParams, *, recover: bool = False, corner: int | None = None,
               say: Callable[[str], None] = lambda _m: None, allow_failed: bool = False) -> MeasuredRecord:
    """A bag folder or a contract CSV as a ``MeasuredRecord`` (the quarter car's); errors name the file.

    A bag must hold a passed run (``RunRefused`` otherwise) unless ``allow_failed``;
    the record's meta then carries the verdict and the warning banner for the report.
    """
    path = Path(path)
    if path.suffix.lower() == ".csv" and not path.is_dir():
        return load_csv(path)
    return _gated(path, lambda gate: _read_bag(path, rig, recover=recover, corner=corner, say=say, gate=gate),
                  recover=recover, allow_failed=allow_failed, say=say)


def input_kind(path: str | Path, *, recover: bool = False) -> str:
    """"csv", "quarter_car" (one corner per tick) or "seven_post" (four), from the bag's topic counts."""
    path = Path(path)
    if path.suffix.lower() == ".csv" and not path.is_dir():
        return "csv"
    with _recover_hint(recover), BagReader(path, recover=recover) as bag:
        counts = {t: i.count for t, i in bag.topics.items()}
    return "seven_post" if corners_in_bag(counts, str(path)) == 4 else "quarter_car"


def aero_model_of(summary) -> str | None:
    """The aero model the run's plant said it ran (``RunSummary.models``), else the one its test
    line names ("7-post rig, aero quasi_steady, lockstep, ...": records older than node_model)."""
    if summary is not None and summary.aero_model:
        return summary.aero_model
    found = AERO_IN_TEST.search(summary.test) if summary is not None and summary.test else None
    return found.group(1) if found else None


def load_car_input(path: str | Path, params: CarParams, *, recover: bool = False,
                   say: Callable[[str], None] = lambda _m: None, allow_failed: bool = False,
                   aero_model: str | None = None) -> CarRecord:
    """A 7-post bag folder as a ``CarRecord`` of the car ``params``; the verdict gate as ``load_input``.

    ``aero_model``: the aero the run had; None: the one its run summary names, else from the
    loaders (``analysis.car.model``).
    """
    path = Path(path)
    config = VehicleConfig.from_car_params(params)
    seen: dict = {}

    def read(gate) -> CarRecord:
        builder = _stream(path, lambda counts, types: CarRecordBuilder(counts, str(path), types=types),
                          CAR_NEEDED_TOPICS, recover=recover, say=say, gate=lambda: seen.update(summary=gate()))
        summary = seen.get("summary")
        record = builder.build(config, aero_model or aero_model_of(summary))
        plant = next((m for name, m in (summary.models.items() if summary else ()) if "plant" in name), {})
        record.meta["plant_nonlinear"] = plant.get("nonlinear")   # None: the record does not say
        return record

    return _gated(path, read, recover=recover, allow_failed=allow_failed, say=say)


def _short_of_summary(record: MeasuredRecord, summary, source: str, allow: bool) -> str | None:
    """A recovered bag holding fewer messages than its recorder wrote is not the run that passed."""
    read = record.meta.get("messages", {})
    short = {t: (n, summary.recorded[t]) for t, n in read.items() if summary.recorded.get(t, 0) > n}
    if not short:
        return None
    topic, (n, wrote) = next(iter(short.items()))
    why = f"holds {n} of the {wrote} {topic} messages its recorder wrote (truncated)"
    if not allow:
        raise RunRefused(f"{source}: {why}; not analysed (pass {ALLOW_FLAG} to analyse what is left)")
    return f"WARNING: this is not the whole run ({source} {why}); analysed on request ({ALLOW_FLAG})"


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


def _custom_data(path: Path) -> dict:
    """The bag's metadata ``custom_data`` ({} when metadata.yaml is missing, e.g. a killed recording)."""
    meta = path / "metadata.yaml"
    if not meta.is_file():
        return {}
    try:
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        return dict(info.get("custom_data") or {})
    except (OSError, yaml.YAMLError, KeyError, TypeError, AttributeError) as err:
        raise InputError(f"{meta}: is not rosbag2 metadata: {err}") from err


def _car_params(arg: str | None, bag: Path, say: Callable[[str], None]) -> CarParams:
    """``--params``, else the car the bring-up stored with the bag."""
    if arg:
        path = Path(arg)
        try:
            return CarParams.from_yaml(path)
        except ParameterError as err:
            raise InputError(err if str(path) in str(err) else f"{path}: {err}") from err
    text = _custom_data(bag).get(PARAMS_KEY)
    if not text:
        raise InputError(f"{bag}: holds no car parameters (metadata custom_data {PARAMS_KEY}); give the run's "
                         "params file with --params")
    say(f"{bag}: the car from its metadata ({PARAMS_KEY})")
    with tempfile.TemporaryDirectory(prefix="rig_report_") as tmp:
        file = Path(tmp) / "params.yaml"
        file.write_text(str(text), encoding="utf-8")
        try:
            return CarParams.from_yaml(file)
        except ParameterError as err:
            raise InputError(f"{bag}: custom_data {PARAMS_KEY}: {str(err).replace(str(file) + ': ', '')}") from err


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
    params = [_car_params(args.params, path, say) for path in inputs]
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
