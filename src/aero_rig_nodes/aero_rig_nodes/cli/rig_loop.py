"""The discrepancy loop closed on the 7-post rig: a hidden-effect car in, the effect found, the rig re-run on the fix.

    rig_loop --truth TRUTH.yaml [--car CAR.yaml] [--test "..."] [--rate-hz 500] [--out DIR] [--seed 0]

1. runs the 7-post test (``bringup --rig seven_post``, every node its own process) on the
   car of ``--car`` with the effects of ``--truth`` in its plant (``car_plant
   car_effects_file:=``: effects at named corners, car terms; ``physics.effects.placed``):
   the car as it is, which the nominal model does not know; its bag is ``<out>/truth``;
2. reads the bag into the 7-post measured-data contract (``analysis.car.contract``) through a
   DAQ (``measured_car.DAQ_NOISE``, seeded: an emulated rig's channels are exact, a real
   rig's are not), writes it as ``<out>/record.csv`` and puts it through the whole-car loop
   (``discrepancy record.csv --car CAR.yaml --outputs-at previous --linear`` gives the same:
   the plant's outputs are its ticks' left limits, and it ran the linear car, the bag says;
   the CSV does not): ``<out>/loop.md``, ``loop.json``;
3. writes what the loop found that is physics (not a sensor's fault) as the corrected model,
   ``<out>/corrected_effects.yaml`` beside the car file, and re-runs the same test on the
   nominal car (``<out>/nominal``) and on the corrected one (``<out>/corrected``);
4. prints the rig's record against both re-runs, channel by channel (noise-free bags: the
   difference is the model's error alone), and writes it to ``<out>/before_after.md``.

Exit 0 when the loop named every effect of the truth file at its place (the loop's own
test), 1 when it did not or a run failed, 2 on a usage error (checked before anything starts).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from aero_rig_nodes.cli.demo import DemoFailed, Run, record_run  # noqa: E402  (after the environment)
from aero_rig_nodes.cli.progress import Progress, add_progress_arguments  # noqa: E402

# Default test: a class B road at the car's trim speed, 8 s at 500 Hz: every post on its own
# wheel track (heave, pitch, roll and warp all in it), the loaders following the body.
DEFAULT_TEST = "road random road_class=B speed_mps=50 duration_s=8 taper_s=0.5 seed=3"
DEFAULT_RATE_HZ = 500.0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rig_loop", description=__doc__.split("\n\n")[0])
    p.add_argument("--truth", required=True, type=Path, help="car_effects YAML: what the car on the rig has "
                   "beyond its car file (hidden from the loop)")
    p.add_argument("--car", type=Path, help="the nominal car's params file (default: the packaged F4 single-seater)")
    p.add_argument("--test", default=DEFAULT_TEST, help=f"the 7-post test (bringup --test; default {DEFAULT_TEST!r})")
    p.add_argument("--rate-hz", type=float, default=DEFAULT_RATE_HZ)
    p.add_argument("--out", type=Path, default=Path("bags") / time.strftime("rig_loop_%Y_%m_%d-%H_%M_%S"))
    p.add_argument("--seed", type=int, default=0, help="the DAQ noise's seed")
    p.add_argument("--timeout-s", type=float, default=900.0, help="wall-clock limit of each run, s")
    add_progress_arguments(p)
    return p


def _check(args: argparse.Namespace):
    """Everything the arguments say, before a process starts: (car params, config, truth)."""
    from aero_rig_nodes.physics.effects.placed import PlacedEffects
    from aero_rig_nodes.physics.rigtest import parse_test
    from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig
    from aero_rig_nodes.physics.vehicle.params import config_path

    if args.out.exists():
        raise ValueError(f"{args.out} exists already")
    if not args.rate_hz > 0:
        raise ValueError(f"--rate-hz {args.rate_hz:g}: must be > 0")
    args.car = args.car or Path(config_path("f4_single_seater.yaml"))
    params = CarParams.from_yaml(args.car)
    config = VehicleConfig.from_car_params(params, Path(args.car).stem)
    truth = PlacedEffects.from_yaml(args.truth)
    if not truth:
        raise ValueError(f"{args.truth}: no effects: the car on the rig would be the nominal")
    truth.on(config)
    parse_test(args.test)
    return params, config, truth


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        params, config, truth = _check(args)
    except (ValueError, OSError) as err:        # ParameterError and TestSpecError are ValueErrors
        print(f"[rig_loop] error: {err}", file=sys.stderr)
        return 2
    progress = Progress.from_args("rig_loop", args)
    args.out.mkdir(parents=True)
    t0 = time.monotonic()
    try:
        found, ok = _close_the_loop(args, params, config, truth, progress)
    except DemoFailed as err:
        print(f"[rig_loop] error: {err}", file=sys.stderr)
        return 1
    print(f"[rig_loop] {'the loop found the truth' if ok else 'the loop did NOT find the truth'}: truth "
          f"{', '.join(truth.labels)}; found {', '.join(found.labels) or 'nothing'} "
          f"({time.monotonic() - t0:.0f} s wall; {args.out})")
    return 0 if ok else 1


def _run(args: argparse.Namespace, name: str, effects: Path | None) -> Path:
    bag = args.out / name
    argv = ("--rig", "seven_post", "--params", str(args.car), "--test", args.test,
            *(("--plant", f"car_effects_file:={effects}") if effects else ()))
    record_run(Run(name, f"the {name} car", argv), bag, args, prog="rig_loop")
    return bag


def _close_the_loop(args, params, config, truth, progress):
    from aero_rig_nodes.analysis.car.contract import contract_from_car_record, plant_car
    from aero_rig_nodes.analysis.discrepancy.car_refine import find_car_effect
    from aero_rig_nodes.analysis.discrepancy.car_report import car_report, car_summary_text, rerun_table, rerun_text
    from aero_rig_nodes.analysis.measured_car import with_daq_noise, write_car_csv
    from aero_rig_nodes.physics.effects.placed import PlacedEffects
    from aero_rig_nodes.records import load_car_input

    def record_of(bag: Path):
        rec = load_car_input(bag, params)
        return contract_from_car_record(rec, plant_car(config, rec.meta))

    truth_bag = _run(args, "truth", args.truth.resolve())
    exact = record_of(truth_bag)
    record = with_daq_noise(exact, args.seed)
    write_car_csv(record, args.out / "record.csv")
    progress("the whole-car discrepancy loop on the rig's record")
    model = plant_car(config, exact.meta)
    finding = find_car_effect(record, model)
    report = car_report(record, model, finding)
    (args.out / "loop.json").write_text(json.dumps(report, indent=2, default=float))
    (args.out / "loop.md").write_text(car_summary_text(report))
    print(car_summary_text(report), flush=True)
    physical = [e for e in report["effects"] if not e["name"].startswith("sensor_")]
    found = PlacedEffects.from_list([{"name": e["name"], "at": e["where"], **e["params"]} for e in physical])
    corrected = args.out / "corrected_effects.yaml"
    found.to_yaml(corrected, f"The corrected model: {args.car.name} with what the discrepancy loop found in "
                             f"{args.out / 'record.csv'} ({report['status']}).")
    reruns = {"nominal": record_of(_run(args, "nominal", None))}
    reruns["corrected"] = record_of(_run(args, "corrected", corrected.resolve())) if found \
        else reruns["nominal"]
    table = rerun_text(rerun_table(exact, reruns))
    head = (f"The rig's record of the car as it is ({', '.join(truth.labels)}) against the same test re-run on "
            f"the nominal car and on the corrected one ({', '.join(found.labels) or 'nothing found'}): RMS of the "
            "difference per channel, noise-free bags.\n\n")
    (args.out / "before_after.md").write_text(head + table)
    print(head + table, flush=True)
    return found, _same_places(truth, found)


def _same_places(truth, found) -> bool:
    """The loop's test: every effect of the truth named at its place, nothing else."""
    return sorted(truth.labels) == sorted(found.labels)


if __name__ == "__main__":
    sys.exit(main())
