"""Loaders of measured data: a rig bag or a contract CSV into the analysis' records.

``load_input`` gives the quarter car's ``MeasuredRecord`` (a CSV, or one corner of a bag),
``load_car_input`` the 7-post ``CarRecord`` of a bag, ``input_kind`` says which a path
holds, ``car_params_of`` the car a bag's bring-up stored with it. A bag is read only if
the run it holds passed (its stored verdict, ``run.require_passed``) unless the caller
allows a failed run; then the record's meta carries the verdict and a banner for every
report. Errors name the file (``InputError``, bagio's ``BagError``, ``RunRefused``); the
commands turn them into one line and exit 2. Here, between the analysis (which reads no
bags) and the commands: the one room that knows both a bag and a record.
"""

from __future__ import annotations

import re
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import yaml

from aero_rig_nodes.analysis import BagRecordBuilder, MeasuredRecord, load_csv
from aero_rig_nodes.analysis.car import CAR_NEEDED_TOPICS, CarRecord, CarRecordBuilder, corners_in_bag
from aero_rig_nodes.analysis.from_bag import NEEDED_TOPICS
from aero_rig_nodes.bagio import BagMetadataError, BagReader, BagTruncatedError, read_run_summary
from aero_rig_nodes.bagio.constants import PARAMS_KEY
from aero_rig_nodes.physics import ParameterError, RigParams
from aero_rig_nodes.physics.vehicle import AERO_MODELS, CarParams, VehicleConfig
from aero_rig_nodes.physics.yaml_text import load_yaml
from aero_rig_nodes.run import RunRefused, require_passed
from aero_rig_nodes.run.gate import ALLOW_FLAG

__all__ = ["InputError", "load_input", "load_car_input", "input_kind", "aero_model_of", "car_params_of",
           "PARAMS_KEY"]

PROGRESS_MIN_MESSAGES = 100_000  # below this a bag reads in well under a second: no progress lines
PROGRESS_STEP = 0.1
AERO_IN_TEST = re.compile(r"\baero (" + "|".join(AERO_MODELS) + r")\b")   # bring-up's test line


class InputError(Exception):
    """An input that cannot be used; the message names the file. Exit code 2."""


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
                raise InputError(f"{err} (--recover does that)") from err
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


def _custom_data(path: Path) -> dict:
    """The bag's metadata ``custom_data`` ({} when metadata.yaml is missing, e.g. a killed recording)."""
    meta = path / "metadata.yaml"
    if not meta.is_file():
        return {}
    try:
        info = load_yaml(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        return dict(info.get("custom_data") or {})
    except (OSError, yaml.YAMLError, KeyError, TypeError, AttributeError) as err:
        raise InputError(f"{meta}: is not rosbag2 metadata: {err}") from err


def car_params_of(arg: str | None, bag: Path, say: Callable[[str], None]) -> CarParams:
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
    with tempfile.TemporaryDirectory(prefix="aero_rig_params_") as tmp:
        file = Path(tmp) / "params.yaml"
        file.write_text(str(text), encoding="utf-8")
        try:
            return CarParams.from_yaml(file)
        except ParameterError as err:
            raise InputError(f"{bag}: custom_data {PARAMS_KEY}: {str(err).replace(str(file) + ': ', '')}") from err
