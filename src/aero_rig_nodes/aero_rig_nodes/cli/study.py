"""study: sweep or optimise a car's setup on a rig test, with and without transient aero, on Dask.

    ros2 run aero_rig_nodes study run STUDY.yaml --out DIR [--scheduler tcp://HOST:8786]
        [--workers N] [--serial] [--quiet | --verbose]
    ros2 run aero_rig_nodes study report DIR
    ros2 run aero_rig_nodes study verify DIR [--cases 1] [--tolerance 0.01]

STUDY.yaml (``analysis.study.spec``; an example: ``config/studies/quarter_car_damping.yaml``)
names the car, the rig test, the parameters and their ranges, the objectives and the
method (grid, lhs, differential_evolution). Each case is the core's offline car over the
test (``analysis.study.cases``). By default the cases run on an embedded Dask
LocalCluster of this machine's cores (loopback, no dashboard); ``--scheduler`` (or Dask's
``scheduler-address`` config, ``DASK_SCHEDULER_ADDRESS``) runs them on an existing cluster,
whose workers need this workspace's environment; ``--serial`` runs them in this process.
The table is identical whichever runs it. DIR gets results.parquet/.csv (every case, its
parameters, status, reason and objectives), then report.md/.json and plots. Run again
with the same DIR, a study resumes: only the cases the table lacks are run.

Exit code: 0 done (failed cases are recorded, with their reasons, and reported); 2 a bad
study file or folder, or a scheduler that cannot be reached (one line, before any case
runs); 130 / 143 stopped by SIGINT / SIGTERM (run it again to resume).

``verify`` re-runs the best ``--cases`` of each aero model (by the study's first objective)
on the rig's node graph in this process (lockstep, ideal posts: ``apps.study_graph``) and
compares the objectives the graph measures; it writes verify.json and exits 1 when any
differs by more than ``--tolerance`` (relative).
"""
from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from aero_rig_nodes.cli.progress import Progress, add_progress_arguments

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="study", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="verb", required=True)
    run = sub.add_parser("run", help="run (or resume) a study")
    run.add_argument("study", help="the study YAML")
    run.add_argument("--out", required=True, help="results folder (resumes if it holds this study)")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="an existing Dask scheduler, e.g. tcp://127.0.0.1:8786")
    where.add_argument("--serial", action="store_true", help="run the cases in this process (no Dask)")
    run.add_argument("--workers", type=int, help="LocalCluster worker processes (default: the cores)")
    add_progress_arguments(run)
    rep = sub.add_parser("report", help="write report.md/.json and plots of a study folder")
    rep.add_argument("dir", help="the study's results folder")
    rep.add_argument("--quiet", action="store_true", help="no summary lines")
    ver = sub.add_parser("verify", help="re-run the best cases on the node graph and compare")
    ver.add_argument("dir", help="the study's results folder")
    ver.add_argument("--cases", type=int, default=1, help="best cases per aero model (default 1)")
    ver.add_argument("--tolerance", type=float, default=0.01, help="largest relative difference (default 0.01)")
    return p


def _progress(args: argparse.Namespace, spec):
    """(update(done, total), close) of the cases' bar (``cli.progress``: a terminal only)."""
    bar = Progress.from_args("study", args).bar(f"study {spec.name}: cases", unit="case")

    def update(done: int, total: int) -> None:
        if total >= 0:
            bar.set_total(total)
        bar.to(done)
    return update, bar.close


def _run(args: argparse.Namespace) -> int:
    from aero_rig_nodes.analysis.study import load_study, run_study, study_client, write_study_report

    spec = load_study(args.study)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers {args.workers}: must be >= 1")
    client = None if args.serial else study_client(args.scheduler, args.workers)
    update, close = _progress(args, spec)
    try:
        table = run_study(spec, args.out, client, update)
    finally:
        close()
        if client is not None:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    summary = write_study_report(args.out, table)
    if not args.quiet:
        print(f"study {spec.name}: {summary['cases']} cases ({summary['failed']} failed) in {args.out}; "
              f"report {Path(args.out) / 'report.md'}")
        for move in summary["moves"][:len(spec.parameters) * 1]:
            print(f"  best {move['parameter']} for {move['objective']}: {move['reference']} "
                  f"{move['reference_best']:.4g}, transient {move['transient_best']:.4g} "
                  f"({(move['ratio'] - 1) * 100:+.1f} %)")
    return 0


def _report(args: argparse.Namespace) -> int:
    from aero_rig_nodes.analysis.study import write_study_report

    summary = write_study_report(args.dir)
    if not args.quiet:
        print(f"{Path(args.dir) / 'report.md'}: {summary['cases']} cases, {summary['failed']} failed")
    return 0


def _verify(args: argparse.Namespace) -> int:
    import json
    import os

    from aero_rig_nodes.analysis.study import read_results, study_from_dict
    from aero_rig_nodes.analysis.study.cases import OK
    from aero_rig_nodes.apps.study_graph import GRAPH_OBJECTIVES, compare, graph_case
    from aero_rig_nodes.physics.yaml_text import load_yaml

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    out = Path(args.dir)
    meta = json.loads((out / "study.json").read_text())
    data = load_yaml((out / "study.yaml").read_text())
    spec = study_from_dict({**data, "car": meta["car"]})
    table = read_results(out)
    objective = next((o for o in spec.objectives if o in GRAPH_OBJECTIVES), None)
    if objective is None:
        raise ValueError(f"{out}: none of the study's objectives is measured on the graph ({', '.join(GRAPH_OBJECTIVES)})")
    names = spec.condition_names + [p.name for p in spec.parameters]
    cases, worst = [], 0.0
    for aero, group in table[table["status"] == OK].groupby("aero", sort=False):
        for row in group.nsmallest(args.cases, objective).to_dict("records"):
            diff = compare(row, graph_case(spec, {n: row[n] for n in names}, aero))
            case_worst = max(d["relative_difference"] for d in diff.values())
            worst = max(worst, case_worst)
            cases.append({"case_id": row["case_id"], "aero": aero, "objectives": diff,
                          "worst_relative_difference": case_worst})
            print(f"{row['case_id']}: " + ", ".join(f"{k} study {d['study']:.5g} graph {d['graph']:.5g} "
                                                   f"({d['relative_difference'] * 100:.3f} %)" for k, d in diff.items()))
    passed = worst <= args.tolerance
    (out / "verify.json").write_text(json.dumps({"tolerance": args.tolerance, "passed": passed,
                                                 "worst_relative_difference": worst, "cases": cases}, indent=2))
    print(f"{len(cases)} cases on the node graph: {'agree' if passed else 'DISAGREE'} with the study "
          f"(worst {worst * 100:.3f} %, tolerance {args.tolerance * 100:g} %)")
    return 0 if passed else 1


def _stop(signum, _frame) -> None:
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from aero_rig_nodes.analysis.errors import AnalysisError
    from aero_rig_nodes.physics.errors import ParameterError

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _stop)
    try:
        return {"run": _run, "report": _report, "verify": _verify}[args.verb](args)
    except (AnalysisError, ParameterError, ValueError) as err:
        print(f"study: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
