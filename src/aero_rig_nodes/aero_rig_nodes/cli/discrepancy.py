"""discrepancy: measured data -> residual -> missing effect -> corrected model.

    discrepancy RECORD --nominal params.yaml --json out.json [--params-out corrected.yaml] [--text out.md]
                [--aero-loop sampled|continuous|none] [--input-hold zoh|foh|cubic] [--zero-unknown COLUMN,...]
    discrepancy FRF.csv --frequency [--json out.json]       # frequency_hz, magnitude_db, phase_deg[, group]
    discrepancy paper-cfd --frequency                         # the paper's CFD points against Theodorsen
    discrepancy --write-example example.csv                   # the docs' worked-example record
    discrepancy SEVEN_POST.csv|BAG_DIR --car car.yaml [--linear] [--json out.json] [--text out.md]   # the whole car

RECORD is a CSV following the measured-data contract (``analysis.measured``) or a
rosbag2 folder recorded by the rig (``/corner_state`` and, with aero, ``/aero_load``),
converted to that contract by ``analysis.from_bag`` (``records.load_input``).
Models are simulated with the record's aero loop: a rig bag's is the node graph's
sampled loop, a CSV's the continuous one; ``--aero-loop`` says otherwise. The road
between samples: a rig bag's is held over each tick (its posts hold it), a CSV's goes through
its samples by cubic segments (samples of a continuous road); ``--input-hold`` says otherwise. Channels
are compared from the contract's zero (static sag and mean forces are evidence); a channel
whose zero is not known gets a fitted offset with ``--zero-unknown``.
With ``--car`` (a car params file, ``config/f4_single_seater.yaml`` format) the record is a
7-post CSV (``analysis.measured_car``) or a 7-post rig bag (converted to that contract,
``analysis.car.contract``): the effect the car lacks and the corner it sits at
(``analysis.discrepancy.car_refine``), and every channel's held-out residual before and after.
The nominal car has the nonlinear parts its file switches on (``nonlinear``: damper curves,
bump stops, tyre lift-off) or, with ``--linear``, none; a rig bag's is the car its plant ran
(the bag's ``nonlinear`` parameter: false, the linear car whatever the file says).
``--nominal`` is a rig params file (plain or ROS 2; an ``effects`` section is the
nominal's own effects); default: the paper's parameters. The summary goes to stdout,
progress to stderr on a terminal (``cli.progress``: ``--quiet`` none, ``--verbose`` in a
log too). Any error: one line on stderr, exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aero_rig_nodes.cli.progress import Progress, add_progress_arguments

import numpy as np

__all__ = ["main", "write_example"]


def _parser() -> argparse.ArgumentParser:
    # No abbreviations: "--params FILE" once meant --params-out and overwrote the nominal it named.
    p = argparse.ArgumentParser(prog="discrepancy", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, allow_abbrev=False)
    p.add_argument("input", nargs="?", help="measured CSV, rig bag folder, FRF CSV (--frequency) or 'paper-cfd'")
    p.add_argument("--write-example", metavar="CSV", help="write the worked-example record (docs/discrepancy.md) "
                   "and exit: 40 s at 1 kHz, a car with a bump stop and ground effect the nominal lacks, noise")
    p.add_argument("--nominal", help="nominal params YAML (default: the paper's)")
    p.add_argument("--car", metavar="YAML", help="the input is a 7-post record and this the nominal car's params file")
    p.add_argument("--linear", action="store_true",
                   help="with --car: the nominal without the nonlinear parts its file switches on (the linear car)")
    p.add_argument("--json", dest="json_out", help="write the JSON report here")
    p.add_argument("--params-out", help="write the corrected model as a ROS 2 params YAML")
    p.add_argument("--text", help="write the markdown summary here too")
    p.add_argument("--frequency", action="store_true", help="input is frequency-response data")
    p.add_argument("--fit-fraction", type=float, default=0.6, help="fraction of the record to fit on (default 0.6)")
    p.add_argument("--warmup", type=float, default=1.0, help="seconds ignored at the start (default 1)")
    p.add_argument("--aero-loop", choices=("sampled", "continuous", "none"),
                   help="how the aero force reached the car: 'sampled' (the rig graph's loader, force held over "
                        "each tick from the heave velocity at its start; a bag's default), 'continuous' "
                        "(Theodorsen at every instant; a CSV's default) or 'none' (no wing)")
    p.add_argument("--input-hold", choices=("zoh", "foh", "cubic"),
                   help="the road between samples: 'zoh' held over each sample (a rig bag's default: its posts "
                        "hold each tick), 'foh' joined by straight lines, or 'cubic' through them by cubic "
                        "segments (a CSV's default: a DAQ samples a continuous road)")
    p.add_argument("--zero-unknown", metavar="COLUMNS", default="",
                   help="comma-separated record columns whose zero is not the contract's (e.g. sprung_m,"
                        "unsprung_m): a constant offset is fitted for those alone")
    p.add_argument("--outputs-at", choices=("sample", "previous"),
                   help="with --car: when a record's tyre loads, accelerations and ride heights were taken: "
                        "'sample', with the inputs of their own sample (a DAQ's; a CSV's default), or "
                        "'previous', as the left limits of a rig plant's tick (a rig bag's, and rig_loop's record.csv)")
    p.add_argument("--allow-failed-run", dest="allow_failed", action="store_true",
                   help="analyse a rig bag whose run did not pass (the report then says so at the top)")
    add_progress_arguments(p)
    return p


EXAMPLE_EFFECTS = {"bump_stop": {"gap_m": 0.006, "stiffness_Npm": 20000.0},
                   "ground_effect": {"aero_stiffness_Npm": 600.0}}
EXAMPLE_NOISE = {"sprung_m": 50e-6, "unsprung_m": 50e-6, "tire_force_N": 3.0, "aero_force_N": 0.5}


def write_example(path: str | Path, duration_s: float = 40.0, seed: int = 1) -> None:
    """A measured-like CSV: the paper's car plus ``EXAMPLE_EFFECTS`` on an ISO 8608 class C road
    at 20 m/s, 1 kHz, white sensor noise ``EXAMPLE_NOISE``; positions from the rig's zero
    (static sag under the steady downforce included), nothing in the file names the effects."""
    from aero_rig_nodes.analysis.measured import MeasuredRecord, write_csv
    from aero_rig_nodes.physics import RigParams
    from aero_rig_nodes.physics.effects import MODEL_OUTPUTS, EffectSet, EffectSimulator, static_outputs
    from aero_rig_nodes.physics.road import RandomRoad

    rig, dt = RigParams.paper(), 1e-3
    t = np.arange(int(round(duration_s / dt))) * dt
    road = RandomRoad("C", 20.0, seed=seed).displacement(t)
    effects = EffectSet.from_dict(EXAMPLE_EFFECTS)
    res = EffectSimulator(rig, effects, dt, input_hold="cubic").run(road)  # the road smooth between samples
    static = dict(zip(MODEL_OUTPUTS, static_outputs(rig, effects)))
    channels = {"road_m": road}
    for column, output in (("sprung_m", "sprung_disp_m"), ("unsprung_m", "unsprung_disp_m"),
                           ("tire_force_N", "tire_load_change_N"), ("aero_force_N", "aero_force_N")):
        channels[column] = res[output] + static[output]
    rng = np.random.default_rng(seed + 1000)
    for name, sigma in EXAMPLE_NOISE.items():
        channels[name] = channels[name] + rng.normal(0.0, sigma, t.size)
    write_csv(MeasuredRecord(t, channels, "example"), path)


def _run(args: argparse.Namespace) -> int:
    from aero_rig_nodes.physics import RigParams
    from aero_rig_nodes.physics.effects import load_model

    if args.write_example:
        write_example(args.write_example)
        return 0
    if not args.input:
        raise ValueError("give an input (CSV, bag folder, FRF CSV or paper-cfd) or --write-example")

    if args.car:
        return _run_car(args)
    for flag, on in (("--outputs-at", args.outputs_at), ("--linear", args.linear)):
        if on:
            raise ValueError(f"{flag}: an option of the whole-car pass (--car)")
    rig, base = (load_model(args.nominal) if args.nominal else (RigParams.paper(), None))
    progress = Progress.from_args("discrepancy", args)

    if args.frequency:
        import json

        from aero_rig_nodes.analysis.discrepancy.frequency import (frf_summary_text, identify_frf,
                                                                    load_frf_csv, paper_cfd_frf)
        if args.params_out:
            raise ValueError("--params-out applies to time records (an FRF fit does not change the rig model)")
        if args.aero_loop or args.input_hold or args.zero_unknown:
            raise ValueError("--aero-loop, --input-hold and --zero-unknown apply to time records, not an FRF")
        data = paper_cfd_frf() if args.input == "paper-cfd" else load_frf_csv(args.input)
        progress(f"fitting {len(FRF_NAMES())} modifications and their pairs to {data.freq_hz.size} FRF points")
        res = identify_frf(data, rig.wing)
        text = frf_summary_text(res)
        if args.json_out:
            from aero_rig_nodes.analysis.discrepancy.report import _clean
            Path(args.json_out).write_text(json.dumps(_clean(res.to_dict()), indent=2) + "\n", encoding="utf-8")
    else:
        from aero_rig_nodes.analysis.discrepancy import identify
        from aero_rig_nodes.analysis.discrepancy.report import (summary_text, to_json_dict, write_corrected_params,
                                                                write_json)
        from aero_rig_nodes.analysis.measured import load_csv
        from aero_rig_nodes.records import load_input
        path = Path(args.input)
        record = load_input(path, rig, allow_failed=args.allow_failed) if path.is_dir() else load_csv(path)
        if not 0.2 <= args.fit_fraction <= 0.9:
            raise ValueError(f"--fit-fraction {args.fit_fraction}: must be in [0.2, 0.9]")
        zero_unknown = [c.strip() for c in args.zero_unknown.split(",") if c.strip()] or None
        ident = identify(record, rig, base, fit_fraction=args.fit_fraction, warmup_s=args.warmup, progress=progress,
                         aero_loop=args.aero_loop, input_hold=args.input_hold, zero_unknown=zero_unknown)
        progress(f"{ident.status}: {ident.selected.added.describe()} ({ident.problem.n_sims} simulations)")
        data = to_json_dict(ident)
        text = summary_text(ident, data)
        banner = record.meta.get("run_banner")
        if banner:  # a run that did not pass: every report says so first
            data["warnings"] = [banner]
            text = f"{banner}\n\n{text}"
        if args.json_out:
            write_json(ident, args.json_out, data)
        if args.params_out:
            write_corrected_params(ident, args.params_out)
    if args.text:
        Path(args.text).write_text(text, encoding="utf-8")
    print(text, end="")
    progress("done")
    return 0


def _run_car(args: argparse.Namespace) -> int:
    """A 7-post record against a car: the effect, its corner, the channels before and after."""
    import json

    from aero_rig_nodes.analysis.discrepancy.car_refine import find_car_effect
    from aero_rig_nodes.analysis.discrepancy.car_report import car_report, car_summary_text
    from aero_rig_nodes.analysis.discrepancy.report import _clean
    from aero_rig_nodes.analysis.measured_car import OUTPUT_CHANNELS, load_car_csv
    from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig

    unused = [flag for flag, on in (("--nominal", args.nominal), ("--frequency", args.frequency),
                                    ("--params-out", args.params_out), ("--aero-loop", args.aero_loop),
                                    ("--input-hold", args.input_hold))
              if on]
    if unused:  # an option the whole-car pass would ignore is refused, not dropped
        raise ValueError(f"{', '.join(unused)}: not options of the whole-car pass (--car)")
    if not args.input:
        raise ValueError("give a 7-post record (CSV) with --car")
    progress = Progress.from_args("discrepancy", args)
    params = CarParams.from_yaml(args.car)
    config = VehicleConfig.from_car_params(params, Path(args.car).stem)
    path = Path(args.input)
    if path.is_dir():       # a 7-post rig bag: its record in the contract (analysis.car.contract)
        from aero_rig_nodes.analysis.car.contract import contract_from_car_record, plant_car
        from aero_rig_nodes.records import load_car_input

        bag = load_car_input(path, params, allow_failed=args.allow_failed)
        if bag.meta.get("plant_nonlinear") and args.linear:
            raise ValueError(f"--linear: the plant of {path} ran its nonlinear car; the model is the plant's")
        config = plant_car(config, bag.meta)
        config = config.with_(nonlinear=()) if args.linear else config
        record = contract_from_car_record(bag, config)
        if args.outputs_at and args.outputs_at != record.meta["outputs_at"]:
            raise ValueError(f"--outputs-at {args.outputs_at}: a rig bag's outputs are its plant's left limits "
                             "('previous')")
    else:
        record = load_car_csv(path)
        record.meta["outputs_at"] = args.outputs_at or "sample"
        config = config.with_(nonlinear=()) if args.linear else config
    unknown = [c.strip() for c in args.zero_unknown.split(",") if c.strip()]
    missing = [c for c in unknown if c not in OUTPUT_CHANNELS or not record.has(c)]
    if missing:
        raise ValueError(f"--zero-unknown {', '.join(missing)}: not output channels of {record.source}")
    record.meta["zero_unknown"] = tuple(unknown)
    progress(f"{record.source}: {len(record)} samples at {record.rate_hz:g} Hz; screening every effect at "
             f"every corner of {config.name}")
    report = car_report(record, config, find_car_effect(record, config))
    text = car_summary_text(report)
    if args.json_out:
        Path(args.json_out).write_text(json.dumps(_clean(report), indent=2) + "\n", encoding="utf-8")
    if args.text:
        Path(args.text).write_text(text, encoding="utf-8")
    print(text, end="")
    progress("done")
    return 0


def FRF_NAMES() -> list[str]:
    from aero_rig_nodes.analysis.discrepancy.frequency import FRF_EFFECTS
    return list(FRF_EFFECTS)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return _run(args)
    except KeyboardInterrupt:
        print("discrepancy: interrupted", file=sys.stderr)
        return 2
    except Exception as err:  # every failure is one line and exit 2 (the message names file / key)
        msg = " ".join(str(err).split()) or type(err).__name__
        print(f"discrepancy: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
