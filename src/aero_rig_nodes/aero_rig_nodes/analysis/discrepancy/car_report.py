"""The whole-car finding as a report: the effect and its corner, and every channel before and after.

Before: the nominal car on the record; after: the nominal car with the effect found, at
its corner, with its fitted parameters. Per channel the residual RMS over the held-out end
of the record (the part no fit saw) against that channel's noise (``residual.noise_sigma``),
so "after" at the noise is a residual explained.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from aero_rig_nodes.physics.vehicle.config import VehicleConfig

from ..measured import MeasuredDataError, MeasuredRecord
from ..measured_car import DAQ_NOISE, OUTPUT_CHANNELS, UNITS
from .car_refine import CarFinding, explain
from .car_resolution import CAR_MODEL_PRECISION, NEGLIGIBLE_SHARE, RESOLUTION
from .car_screen import FIT_FRACTION, CarResidual, Explained
from .report import CI_Z

__all__ = ["car_report", "car_summary_text", "rerun_table", "rerun_text", "interval", "CAR_MODEL_PRECISION"]


def _held_out_rms(record: MeasuredRecord, res: CarResidual) -> dict[str, float]:
    """Record minus model over the held-out end (a zero-unknown channel about its own mean)."""
    r = res.w0[res.hold] * res.sigma
    return {ch: float(np.sqrt(np.mean(r[:, j] ** 2))) for j, ch in enumerate(res.channels)}


def interval(value: float, se: float) -> list[float]:
    """99 % interval: the s.e. and ``CAR_MODEL_PRECISION`` combined."""
    half = CI_Z * math.hypot(se, CAR_MODEL_PRECISION * abs(value))
    return [value - half, value + half]


def _place(r) -> dict[str, Any]:
    return {"name": r.effect, "where": r.where, "params": dict(r.params), "stderr": dict(r.stderr),
            "ci99": {k: interval(r.params[k], se) for k, se in r.stderr.items()}}


def car_report(record: MeasuredRecord, config: VehicleConfig, finding: CarFinding) -> dict[str, Any]:
    """The finding and the per-channel table (JSON-ready)."""
    before = CarResidual(record, config)
    explained = Explained()
    for found in finding.effects:
        explained = explain(config, explained, found)
    after = CarResidual(record, config, explained, sigma=before.sigma) if finding.effects else before
    rows_before, rows_after = _held_out_rms(record, before), _held_out_rms(record, after)
    channels = [{"channel": ch, "unit": UNITS[ch], "noise": float(before.sigma[j]), "before_rms": rows_before[ch],
                 "after_rms": rows_after[ch]} for j, ch in enumerate(before.channels)]
    return {
        "source": record.source, "status": finding.status,
        "effect": None if finding.best is None else _place(finding.best),
        "effects": [_place(r) for r in finding.effects],
        "indistinguishable": [_place(t) for t in finding.indistinguishable],
        "negligible": [_place(t) for t in finding.negligible],
        "screened": [{"name": c.effect, "where": c.where, "gain_hold": c.gain_hold, "significant": c.significant}
                     for c in finding.screened[:5]],
        "explained_share": finding.explained_share,
        "signature": finding.signature,
        "channels": channels,
        "model": {"car": config.name, "linear": not config.nonlinear, "nonlinear_parts": list(config.nonlinear)},
        "zero_unknown": after.zero_offsets,
    }


def _value(entry: dict[str, Any], key: str) -> str:
    v, ci = entry["params"][key], entry.get("ci99", {}).get(key)
    return f"{key} = {v:.6g}" + (f" [{ci[0]:.4g}, {ci[1]:.4g}]" if ci else "")


def car_summary_text(report: dict[str, Any]) -> str:
    """Markdown: the verdict line, then the per-channel table."""
    if report["effect"] is None:
        lines = [f"**{report['status']}** in {report['source']}"]

        sig = report.get("signature")
        if sig:
            where = ", ".join(f"{c['channel']} ({c['excess']:.3g} noise powers)" for c in sig["channels"])
            lines.append(f"- where it lives: {where}; its excess power peaks at {sig['peak_hz']:.3g} Hz "
                         "(nothing in the library explains most of it: no effect is named)")
    else:
        found = "; ".join(f"{e['name']} at {e['where']} ({', '.join(_value(e, k) for k in e['params'])})"
                          for e in report["effects"])
        lines = [f"**{report['status']}**: {found} in {report['source']}", "- [99 % intervals: the fit's standard "
                 f"error and the model's precision, {100 * CAR_MODEL_PRECISION:g} %, combined]"]
        for twin in report["indistinguishable"]:
            lines.append(f"- indistinguishable in this record: {twin['name']} at {twin['where']}")
    for small in report.get("negligible", []):
        values = ", ".join(_value(small, k) for k in small["params"])
        lines.append(f"- negligible: {small['name']} at {small['where']} ({values}): held, but below the practical "
                     f"resolution ({100 * RESOLUTION:g} % of the quantity it corrects, or no channel changed by "
                     f"{NEGLIGIBLE_SHARE:g} of its noise)")
    for channel, offset in report.get("zero_unknown", {}).items():
        lines.append(f"- {channel}: its zero not the contract's, an offset fitted ({offset:.4g} {UNITS[channel]}); "
                     "its static level is no evidence")
    parts = report["model"]["nonlinear_parts"]
    lines.append(f"- the nominal: {report['model']['car']} with its own {', '.join(parts)}" if parts else
                 f"- the nominal: {report['model']['car']}, its linear car")
    lines += ["", "Held-out residual RMS per channel (the last "
              f"{100 * (1 - FIT_FRACTION):.0f} % of the record, which no fit saw):", "",
              "| channel | unit | noise | before | after | after / noise |", "|---|---|---:|---:|---:|---:|"]
    for row in report["channels"]:
        ratio = row["after_rms"] / row["noise"] if row["noise"] > 0 else float("inf")
        lines.append(f"| {row['channel']} | {row['unit']} | {row['noise']:.3g} | {row['before_rms']:.3g} | "
                     f"{row['after_rms']:.3g} | {ratio:.2f} |")
    return "\n".join(lines) + "\n"


def rerun_table(truth: MeasuredRecord, reruns: Mapping[str, MeasuredRecord]) -> list[dict[str, Any]]:
    """The loop closed on the rig: per output channel of ``truth`` (the rig's record of the car
    as it is), the RMS of its difference from each re-run of the same test (``reruns``: e.g. the
    nominal car and the corrected one, same rate and ticks), and the DAQ noise of that channel."""
    rows = []
    for name, rerun in reruns.items():
        if len(rerun) != len(truth) or abs(rerun.dt_s - truth.dt_s) > 1e-12:
            raise MeasuredDataError(f"{rerun.source}: {len(rerun)} samples at {rerun.rate_hz:g} Hz, the record "
                                    f"{len(truth)} at {truth.rate_hz:g} Hz: not a re-run of the same test ({name})")
    for ch in (c for c in OUTPUT_CHANNELS if truth.has(c) and all(r.has(c) for r in reruns.values())):
        row: dict[str, Any] = {"channel": ch, "unit": UNITS[ch], "daq_noise": DAQ_NOISE[ch.rsplit("_", 1)[1]]}
        for name, rerun in reruns.items():
            row[name] = float(np.sqrt(np.mean((truth[ch] - rerun[ch]) ** 2)))
        rows.append(row)
    return rows


def rerun_text(rows: list[dict[str, Any]], names: tuple[str, str] = ("nominal", "corrected")) -> str:
    """Markdown: the rig's record against the re-runs, channel by channel."""
    before, after = names
    lines = [f"| channel | unit | DAQ noise | rig - {before} | rig - {after} | {after} / {before} |",
             "|---|---|---:|---:|---:|---:|"]
    for r in rows:
        share = r[after] / r[before] if r[before] > 0 else float("nan")
        lines.append(f"| {r['channel']} | {r['unit']} | {r['daq_noise']:.3g} | {r[before]:.3g} | {r[after]:.3g} | "
                     f"{share:.3f} |")
    return "\n".join(lines) + "\n"
