"""Scoreboard: the whole-car discrepancy loop on 7-post records of the F4 written out for the tests.

    ./rig python tests/discrepancy/car_scoreboard.py [--only NAME[,NAME...]] [--seconds 4] [--nonlinear]
                                                      [--json OUT] [--list]

Each record comes from ``tests/support/f4_truth.py`` (Newton's law per body and wheel, RK4,
none of the project's car classes: 500 Hz, a random road on the four posts, swinging
loaders, DAQ noise) with one truth: a library effect at a named corner, a term of the car,
a misreading sensor, two effects, or something the library does not hold (the chassis
twisting between its axles; a body accelerometer on a resonant bracket). The loop
(``analysis.discrepancy.car_refine.find_car_effect``, the nominal F4) gives its verdict; one
markdown row per record: the truth, the verdict, what was named with its parameters against
the truth, whether that is right ("yes": the truth named at its place and nothing else;
out-of-library truths: "unexplained residual" or nothing named; a term below the practical
resolution, and a nominal car: nothing found; "WRONG" otherwise), and
whether the truth's parameters lie inside the reported 99 % intervals. The car is the linear
F4 (the car file without its ``nonlinear`` parts) in the truth and in the nominal; with
``--nonlinear`` both have the file's own damper curves, bump stops and tyre lift-off (a
nominal record then rides on its front packers), and a nominal's "negligible" counts as
nothing found.
Rows are printed as they finish (progress on stderr); the table is in docs/discrepancy.md.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from support.f4_truth import f4_record  # noqa: E402

from aero_rig_nodes.analysis.discrepancy.car_refine import find_car_effect  # noqa: E402
from aero_rig_nodes.analysis.discrepancy.car_report import interval  # noqa: E402
from aero_rig_nodes.analysis.measured_car import validate_car  # noqa: E402
from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig  # noqa: E402

OUTSIDE = "outside the library"
NEGLIGIBLE = "negligible"
_REAR = CarParams.named("f4_single_seater").rear_axle
REAR_BAR_NPM = _REAR.anti_roll_bar_Nmprad / _REAR.track_m ** 2     # the rear bar's rate at the wheel pair


@dataclass(frozen=True)
class Case:
    name: str
    truth_text: str
    truth: dict = field(default_factory=dict)                  # f4_record keywords
    expected: dict | str = field(default_factory=dict)         # label -> {param: value}, {} nominal, or OUTSIDE
    misread: Callable[[np.ndarray, dict], None] | None = None  # a sensor's fault on the channels
    as_filed: tuple | None = None       # (truth_text, truth, expected) on the car with its own parts instead


def _gain(channel: str, gain: float):
    def apply(t, ch):
        ch[channel] = ch[channel] * (1.0 + gain)
    return apply


def _offset(channel: str, offset: float):
    def apply(t, ch):
        ch[channel] = ch[channel] + offset
    return apply


def _bracket(t, ch):
    """The FL body accelerometer on a bracket with an 18 Hz mount mode (damping ratio 0.05)."""
    from scipy import signal

    wn, zeta = 2 * np.pi * 18.0, 0.05
    b, a = signal.cont2discrete(([wn ** 2], [1.0, 2 * zeta * wn, wn ** 2]), t[1] - t[0], method="bilinear")[:2]
    ch["body_acc_fl_mps2"] = signal.lfilter(np.ravel(b), np.ravel(a), ch["body_acc_fl_mps2"])


CATALOGUE = (
    Case("nominal", "nothing"),
    Case("spring_fr", "wheel rate +4 kN/m at FR", {"wheel_rate_change": (1, 4000.0)},
         {"spring_error[FR]": {"delta_Npm": 4000.0}}),
    Case("nominal_8", "nothing (another road and noise, seed 8)", {"seed": 8}, NEGLIGIBLE),
    Case("spring_fr_tiny", "wheel rate +10 N/m at FR (0.02 % of it)", {"wheel_rate_change": (1, 10.0)}, NEGLIGIBLE),
    Case("spring_rr", "wheel rate -5 kN/m at RR", {"wheel_rate_change": (3, -5000.0)},
         {"spring_error[RR]": {"delta_Npm": -5000.0}}),
    Case("damper_rl", "damper +600 N s/m at RL (at the wheel)", {"damper_rate_change": (2, 600.0)},
         {"damper_error[RL]": {"delta_Nspm": 600.0}}),
    # On the car with its own curves (1.03 kN s/m above its knee in bump at RL) 1.5 kN s/m less would be a negative
    # slope: there the change is 500 N s/m above 0.1 m/s.
    Case("damper_knee_rl", "RL damper 1.5 kN s/m softer above 0.05 m/s (digressive)", {"damper_knee": (2, 0.05, 1500.0)},
         {"damper_knee[RL]": {"slope_reduction_Nspm": 1500.0, "knee_mps": 0.05}},
         as_filed=("RL damper 500 N s/m softer above 0.1 m/s", {"damper_knee": (2, 0.1, 500.0)},
                   {"damper_knee[RL]": {"knee_mps": 0.1, "slope_reduction_Nspm": 500.0}})),
    Case("tyre_fl", "tyre +30 kN/m at FL", {"tire_rate_change": (0, 30000.0)},
         {"tire_stiffness_error[FL]": {"delta_Npm": 30000.0}}),
    Case("unsprung_fr", "wheel +3 kg at FR", {"unsprung_mass_change": (1, 3.0)},
         {"unsprung_mass_error[FR]": {"delta_kg": 3.0}}),
    Case("bump_rl", "bump stop at RL, 3 mm, 100 kN/m", {"bump": (2, 0.003, 100000.0)},
         {"bump_stop[RL]": {"gap_m": 0.003, "stiffness_Npm": 100000.0}}),
    Case("bump_rear", "the same packer at RL and RR, 3 mm, 100 kN/m", {"bump": ((2, 3), 0.003, 100000.0)},
         {"bump_stop[rear]": {"gap_m": 0.003, "stiffness_Npm": 100000.0}}),
    Case("bar_rear", "rear bar +6 kN/m", {"bar_rate_change": (1, 6000.0)},
         {"anti_roll_bar_error[rear]": {"delta_Npm": 6000.0}}),
    Case("bar_lash_rear", "1 mm of lash in the rear bar's links", {"bar_lash": (1, 0.001)},
         {"anti_roll_bar_lash[rear]": {"lash_m": 0.001, "bar_rate_Npm": REAR_BAR_NPM}}),
    Case("ballast", "25 kg at the CG", {"mass_change_kg": 25.0}, {"body_mass_error[body]": {"delta_kg": 25.0}}),
    Case("cg_forward", "CG 20 mm ahead of the car file's", {"cg_shift_m": 0.02},
         {"cg_position_error[body]": {"delta_m": 0.02}}),
    Case("pot_gain", "damper pot FR reads 5 % high", expected={"sensor_gain[damper_fr_m]": {"gain_error": 0.05}},
         misread=_gain("damper_fr_m", 0.05)),
    Case("laser_offset", "front ride-height laser 0.3 mm off",
         expected={"sensor_offset[front_ride_height_m]": {"offset": 3e-4}}, misread=_offset("front_ride_height_m", 3e-4)),
    Case("bump_rl+spring_fr", "bump stop at RL and wheel rate +4 kN/m at FR",
         {"bump": (2, 0.003, 100000.0), "wheel_rate_change": (1, 4000.0)},
         {"bump_stop[RL]": {"gap_m": 0.003, "stiffness_Npm": 100000.0}, "spring_error[FR]": {"delta_Npm": 4000.0}}),
    Case("torsion", "chassis torsion 3 kN m/deg between the axles", {"torsion_Nmprad": 3000.0 * 180.0 / np.pi},
         {"chassis_torsion[chassis]": {"compliance_radpNm": 1.0 / (3000.0 * 180.0 / np.pi)}}),
    Case("torsion_stiff", "chassis torsion 30 kN m/deg", {"torsion_Nmprad": 30000.0 * 180.0 / np.pi},
         {"chassis_torsion[chassis]": {"compliance_radpNm": 1.0 / (30000.0 * 180.0 / np.pi)}}),
    Case("bracket", "FL body accelerometer on an 18 Hz bracket (not in the library)", expected=OUTSIDE,
         misread=_bracket),
)


def verdict_row(case: Case, finding, seconds: float, nothing: tuple[str, ...] = ("no significant effect",)) -> dict:
    """The row; ``nothing``: the verdicts that count as nothing found on a nominal record."""
    found = {e.label: dict(e.params) for e in finding.effects}
    if case.expected == OUTSIDE:
        right = "yes" if not found else "WRONG"
    elif case.expected == NEGLIGIBLE:
        right = "yes" if not found and finding.status in ("negligible effect", "no significant effect") else "WRONG"
    elif not case.expected:
        right = "yes" if finding.status in nothing else "WRONG"
    else:
        right = "yes" if set(found) == set(case.expected) else "WRONG"
    parts, inside = [f"negligible: {e.label}" for e in finding.negligible], []
    for e in finding.effects:
        want = case.expected.get(e.label, {}) if isinstance(case.expected, dict) else {}
        vals = ", ".join(f"{k} {v:.4g}" + (f" ({100 * (v / want[k] - 1):+.1f} %)" if want.get(k) else "")
                         for k, v in e.params.items())
        parts.append(f"{e.label}: {vals}")
        for k, se in e.stderr.items():
            if k in want:
                lo, hi = interval(e.params[k], se)
                inside.append(lo <= want[k] <= hi)
    twins = [t.label for t in finding.indistinguishable]
    return {"record": case.name, "truth": case.truth_text, "status": finding.status, "found": "; ".join(parts) or "-",
            "indistinguishable": twins, "right": right, "seconds": seconds,
            "in_interval": ("-" if not inside else "yes" if all(inside) else f"{sum(inside)} of {len(inside)}"),
            "signature": finding.signature}


def run_case(case: Case, params: CarParams, config: VehicleConfig, seconds: float) -> dict:
    """One record of the car ``config`` (its own nonlinear parts in the truth when it has them)."""
    nonlinear = bool(config.nonlinear)
    if nonlinear and case.as_filed:
        text, truth, expected = case.as_filed
        case = Case(case.name, text, truth, expected, case.misread)
    t, channels = f4_record(params, seconds=seconds, own_nonlinear=nonlinear, **case.truth)
    if case.misread is not None:
        case.misread(t, channels)
    t0 = time.perf_counter()
    finding = find_car_effect(validate_car(t, channels, case.name), config)
    nothing = ("no significant effect", "negligible effect") if nonlinear else ("no significant effect",)
    return verdict_row(case, finding, time.perf_counter() - t0, nothing)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="car_scoreboard", description=__doc__.split("\n\n")[0])
    p.add_argument("--only", help="comma-separated record names")
    p.add_argument("--seconds", type=float, default=4.0, help="record length (the tests' 4 s)")
    p.add_argument("--nonlinear", action="store_true",
                   help="the car with its file's own damper curves, bump stops and lift-off, truth and nominal")
    p.add_argument("--json", help="write the rows here")
    p.add_argument("--list", action="store_true")
    args = p.parse_args(argv)
    if args.list:
        print("\n".join(f"{c.name}: {c.truth_text}" for c in CATALOGUE))
        return 0
    chosen = [c for c in CATALOGUE if not args.only or c.name in args.only.split(",")]
    unknown = set(args.only.split(",")) - {c.name for c in CATALOGUE} if args.only else set()
    if unknown:
        print(f"car_scoreboard: unknown record(s) {', '.join(sorted(unknown))}; --list shows them", file=sys.stderr)
        return 2
    params = CarParams.named("f4_single_seater")
    config = VehicleConfig.from_car_params(params)
    config = config if args.nonlinear else config.with_(nonlinear=())
    print("| record | truth | verdict | named (vs truth) | right | truth in 99 % interval | loop s |\n"
          "|---|---|---|---|---|---|---:|", flush=True)
    rows = []
    for case in chosen:
        print(f"[car_scoreboard] {case.name} ...", file=sys.stderr, flush=True)
        row = run_case(case, params, config, args.seconds)
        rows.append(row)
        twins = f" (indistinguishable: {', '.join(row['indistinguishable'])})" if row["indistinguishable"] else ""
        print(f"| {row['record']} | {row['truth']} | {row['status']} | {row['found']}{twins} | {row['right']} | "
              f"{row['in_interval']} | {row['seconds']:.1f} |", flush=True)
    right = sum(r["right"] == "yes" for r in rows)
    covered = sum(r["in_interval"] in ("yes", "-") for r in rows)
    print(f"\n{right} of {len(rows)} right; the truth inside the 99 % intervals on {covered} of {len(rows)}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2, default=float))
    return 0 if right == covered == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
