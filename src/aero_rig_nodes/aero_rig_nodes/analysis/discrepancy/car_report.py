"""The whole-car finding as a report: the effect and its corner, and every channel before and after.

Before: the nominal car on the record; after: the nominal car with the effect found, at
its corner, with its fitted parameters. Per channel the residual RMS over the held-out end
of the record (the part no fit saw) against that channel's noise (``residual.noise_sigma``),
so "after" at the noise is a residual explained.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from aero_rig_nodes.physics.effects import REGISTRY
from aero_rig_nodes.physics.effects.car_terms import CAR_TERMS, apply_car_term
from aero_rig_nodes.physics.effects.on_car import CarEffect
from aero_rig_nodes.physics.vehicle.config import VehicleConfig

from ..measured import MeasuredRecord
from ..measured_car import UNITS
from .car import predict_car
from .car_refine import CarFinding
from .car_screen import FIT_FRACTION, SENSOR_FAULTS, sensor_model
from .residual import noise_sigma

__all__ = ["car_report", "car_summary_text"]


def _held_out_rms(record: MeasuredRecord, predicted: dict[str, np.ndarray]) -> dict[str, float]:
    start = int(FIT_FRACTION * len(record))
    return {ch: float(np.sqrt(np.mean((record[ch][start:] - model[start:]) ** 2))) for ch, model in predicted.items()}


def car_report(record: MeasuredRecord, config: VehicleConfig, finding: CarFinding) -> dict[str, Any]:
    """The finding and the per-channel table (JSON-ready)."""
    before = predict_car(record, config)
    rows_before = _held_out_rms(record, before)
    best = finding.best
    if best is None:
        after = before
    elif best.effect in SENSOR_FAULTS:       # the car is right; one channel reads it wrong
        after = dict(before)
        after[best.where] = sensor_model(best.effect, next(iter(best.params.values())), before[best.where])
    elif best.effect in CAR_TERMS:            # the car itself changed: an axle's bar, the body
        after = predict_car(record, apply_car_term(config, best.effect, best.where, next(iter(best.params.values()))))
    else:
        after = predict_car(record, config, [CarEffect(REGISTRY[best.effect], best.where, dict(best.params))])
    rows_after = _held_out_rms(record, after)
    channels = []
    for ch, model in before.items():
        sigma = noise_sigma(record[ch] - model, record.rate_hz)
        channels.append({"channel": ch, "unit": UNITS[ch], "noise": sigma, "before_rms": rows_before[ch],
                         "after_rms": rows_after[ch]})
    return {
        "source": record.source, "status": finding.status,
        "effect": None if best is None else {"name": best.effect, "where": best.where, "params": dict(best.params)},
        "indistinguishable": [{"name": t.effect, "where": t.where, "params": dict(t.params)}
                              for t in finding.indistinguishable],
        "screened": [{"name": c.effect, "where": c.where, "gain_hold": c.gain_hold, "significant": c.significant}
                     for c in finding.screened[:5]],
        "channels": channels,
        "model": {"car": config.name, "linear": True, "not_modelled": list(config.nonlinear)},
    }


def car_summary_text(report: dict[str, Any]) -> str:
    """Markdown: the verdict line, then the per-channel table."""
    effect = report["effect"]
    if effect is None:
        lines = [f"**{report['status']}** in {report['source']}"]
    else:
        params = ", ".join(f"{k} = {v:.6g}" for k, v in effect["params"].items())
        lines = [f"**{report['status']}**: {effect['name']} at {effect['where']} ({params}) in {report['source']}"]
        for twin in report["indistinguishable"]:
            lines.append(f"- indistinguishable in this record: {twin['name']} at {twin['where']}")
    left_out = report["model"]["not_modelled"]
    if left_out:
        lines.append(f"- the nominal is the linear car: the file's nonlinear parts ({', '.join(left_out)}) "
                     "are not modelled in this pass")
    lines += ["", "Held-out residual RMS per channel (the last "
              f"{100 * (1 - FIT_FRACTION):.0f} % of the record, which no fit saw):", "",
              "| channel | unit | noise | before | after | after / noise |", "|---|---|---:|---:|---:|---:|"]
    for row in report["channels"]:
        ratio = row["after_rms"] / row["noise"] if row["noise"] > 0 else float("inf")
        lines.append(f"| {row['channel']} | {row['unit']} | {row['noise']:.3g} | {row['before_rms']:.3g} | "
                     f"{row['after_rms']:.3g} | {ratio:.2f} |")
    return "\n".join(lines) + "\n"
