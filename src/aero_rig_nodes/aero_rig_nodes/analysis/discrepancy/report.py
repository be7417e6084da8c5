"""The discrepancy report: a human summary, the JSON, and the corrected ROS 2 params file.

JSON keys (all per-channel numbers keyed by channel name: sprung, unsprung, tire_load,
aero_force, sprung_acc as present; NRMSE = RMS(residual) / std(measured)):

* ``aero_loop``: how every model was simulated (``loop``: continuous | sampled | none;
  for sampled its ``rate_hz``, ``discretisation``, ``prewarp_hz``); ``input_hold``: the
  road between samples (``zoh`` held, ``foh`` joined by lines); ``zero_unknown``: the
  columns that got a fitted offset (every other channel is compared from the contract's zero);
* ``status``: "no significant effect" | "effects found" | "effects found; unexplained
  residual remains" | "unexplained residual";
* ``baseline`` / ``final``: ``nrmse``, ``rms`` (after the warm-up), ``fit`` and
  ``holdout`` {``nrmse``, ``rms``}, ``holdout_excess_ratio``, ``bic_fit`` and
  ``residual`` (per channel: whiteness, cross-correlation, spectrum, state-space bins);
* ``effects``: [{``name``, ``description``, ``parameters``, ``units``, ``bounds``,
  ``stderr`` (statistical, inflated for correlated residuals), ``ci99`` (value -/+ 2.58 times
  the s.e. combined with the model's own precision, ``MODEL_PRECISION`` of the value),
  ``evidence`` (``explained_fraction_of_baseline_excess``: the share of the baseline's
  held-out excess this term removes beside the others)}], empty unless claimed;
* ``candidates`` (every refined model with its held-out cost and the verdicts),
  ``screen`` (the linearised screen), ``decisions``, ``selection_rule``, ``noise_sigma``,
  ``segments``, ``corrected_model`` (what ``--params-out`` writes), ``signature`` (where
  the remaining residual lives, when it is not noise-like).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from ...physics.effects import REGISTRY, EffectSet, write_params_yaml
from ...physics.effects.parameter_errors import ParameterErrorEffect
from .problem import Identification, ModelFit, corrected_model, describe_aero_loop, describe_input
from .residual import ChannelResidual, nrmse, rms

__all__ = ["to_json_dict", "write_json", "summary_text", "write_corrected_params", "signature", "CI_Z"]

CI_Z = float(stats.norm.isf(0.005))  # a two-sided 99 % interval from a standard error
# The model's own precision, relative to a parameter: the held-force integration and the road's
# interpolation bias a fit by up to ~0.2 % on an independent continuous-time simulator's records
# (tests/discrepancy/test_independent_records.py); the interval adds it to the statistical s.e.
MODEL_PRECISION = 0.002


def _segment_scores(ident: Identification, model: ModelFit) -> dict[str, Any]:
    p = ident.problem
    out = p.predict(model.added) if model.added else p.predict(EffectSet())
    r = p.weighted_residual(out) * p.sigma
    after = np.zeros(len(p.road), bool)
    after[p.start:] = True
    res: dict[str, Any] = {}
    for label, mask in (("all", after), ("fit", p.fit), ("holdout", p.hold)):
        res[label] = {"nrmse": {c.name: nrmse(r[mask, i], p.y[mask, i]) for i, c in enumerate(p.channels)},
                      "rms": {c.name: rms(r[mask, i]) for i, c in enumerate(p.channels)}}
    infl = p.inflation(out)
    n_eff = p.n_fit / infl
    return {"nrmse": res["all"]["nrmse"], "rms": res["all"]["rms"], "fit": res["fit"], "holdout": res["holdout"],
            "holdout_excess_ratio": p.excess(model.j_hold), "j_fit": model.j_fit, "j_holdout": model.j_hold,
            "bic_fit": model.j_fit / infl + model.n_params * math.log(n_eff), "inflation": infl}


def _effect_entries(ident: Identification) -> list[dict[str, Any]]:
    if not ident.status.startswith("effects found"):
        return []
    p, sel, base = ident.problem, ident.selected, ident.baseline
    infl0 = p.inflation(p.predict(EffectSet()))
    excess0 = max(base.j_hold - p.n_hold, 1e-12)
    entries = []
    for effect, values in sel.added:
        others = sel.added.without(effect.name)
        without = next((c for c in ident.candidates if set(c.names) == set(others.names)), None)
        j_without = without.j_hold if without is not None else (base.j_hold if not others else float("nan"))
        gain = j_without - sel.j_hold
        k = sum(1 for q in effect.parameters if q.fit)
        evidence = {"held_out_gain": gain, "explained_fraction_of_baseline_excess": gain / excess0,
                    "p_value": float(stats.chi2.sf(max(gain, 0.0) / infl0, k)) if math.isfinite(gain) else None,
                    "model_explains_fraction": (base.j_hold - sel.j_hold) / excess0,
                    "screen": next((r for r in ident.screen if r["name"] == effect.name), None),
                    "notes": sel.notes}
        se = sel.stderr.get(effect.name, {})
        entry = {"name": effect.name, "description": effect.description, "parameters": values,
                 "units": {q.name: q.unit for q in effect.parameters},
                 "bounds": {k2: list(v) for k2, v in effect.bounds(p.rig).items()},
                 "stderr": se, "ci99": {k2: _interval(values[k2], v) for k2, v in se.items()},
                 "evidence": evidence}
        if isinstance(effect, ParameterErrorEffect):
            entry["nominal"] = {effect.field: getattr(p.rig.quarter_car, effect.field)}
            entry["corrected"] = {effect.field: effect.corrected(p.rig, values)}
        entries.append(entry)
    return entries


def _interval(value: float, se: float) -> list[float]:
    """99 % interval: the statistical s.e. and the model's precision (``MODEL_PRECISION``) combined."""
    half = CI_Z * math.hypot(se, MODEL_PRECISION * abs(value))
    return [value - half, value + half]


def signature(ident: Identification) -> dict[str, Any]:
    """Where the final residual lives: the worst channel, its spectrum and state-space bins."""
    res = ident.final_residuals
    worst = max(res.values(), key=lambda c: c.excess_ratio)
    bins = {}
    for key, rows in worst.bins.items():
        if rows:
            top = max(rows, key=lambda b: b["rms"])
            bins[key] = {"worst_bin": [top["low"], top["high"]], "rms": top["rms"],
                         "rms_ratio_to_median": top["rms"] / max(float(np.median([b["rms"] for b in rows])), 1e-300)}
    return {"channel": worst.channel, "excess_ratio": worst.excess_ratio, "spectrum": worst.spectrum,
            "ljung_box_p": worst.ljung_box_p, "road_xcorr": worst.road_xcorr, "road_xcorr_lag": worst.road_xcorr_lag,
            "bins": bins,
            "channels_excess_ratio": {c.channel: c.excess_ratio for c in res.values()}}


def _model_dict(ident: Identification) -> dict[str, Any]:
    rig, effects = corrected_model(ident.problem.rig, ident.problem.base, ident.selected.added)
    out = rig.to_dict()
    if effects:
        out["effects"] = effects.to_dict()
    return out


def to_json_dict(ident: Identification) -> dict[str, Any]:
    p = ident.problem
    data: dict[str, Any] = {
        "source": p.record.source, "status": ident.status, "rate_hz": p.record.rate_hz, "n_samples": len(p.record),
        "channels": [c.name for c in p.channels], "aero_loop": dict(p.aero_loop), "input_hold": p.input_hold,
        "zero_unknown": list(p.zero_unknown),
        "segments": {"warmup_s": p.start * p.dt_s, "fit_s": [p.start * p.dt_s, p.split * p.dt_s],
                     "holdout_s": [p.split * p.dt_s, len(p.road) * p.dt_s]},
        "noise_sigma": {c.name: float(s) for c, s in zip(p.channels, p.sigma)},
        "nominal_effects": p.base.to_dict(),
        "baseline": {**_segment_scores(ident, ident.baseline),
                     "residual": {k: v.to_dict() for k, v in ident.baseline_residuals.items()}},
        "effects": _effect_entries(ident),
        "final": {**_segment_scores(ident, ident.selected), "effects": ident.selected.added.to_dict(),
                  "residual": {k: v.to_dict() for k, v in ident.final_residuals.items()}},
        "candidates": [{"effects": c.added.to_dict(), "j_fit": c.j_fit, "j_holdout": c.j_hold,
                        "holdout_excess_ratio": p.excess(c.j_hold), "n_params": c.n_params,
                        "explained_fraction": (ident.baseline.j_hold - c.j_hold)
                        / max(ident.baseline.j_hold - p.n_hold, 1e-12),
                        "stderr": c.stderr, "at_bound": c.at_bound, "verdicts": c.notes} for c in ident.candidates],
        "screen": ident.screen, "decisions": ident.decisions,
        "selection_rule": dataclasses.asdict(ident.rule), "corrected_model": _model_dict(ident),
        "simulations": p.n_sims,
    }
    if ident.status != "no significant effect" and ident.status != "effects found":
        data["signature"] = signature(ident)
    return data


def _clean(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, ChannelResidual):
        return _clean(value.to_dict())
    return value


def write_json(ident: Identification, path: str | Path, data: dict[str, Any] | None = None) -> dict[str, Any]:
    data = _clean(data or to_json_dict(ident))
    Path(path).write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return data


def write_corrected_params(ident: Identification, path: str | Path) -> None:
    """The corrected model as a ROS 2 params file (``/**: ros__parameters:``): parameter
    errors folded into ``quarter_car``, other effects under ``effects``."""
    rig, effects = corrected_model(ident.problem.rig, ident.problem.base, ident.selected.added)
    write_params_yaml(path, rig, effects, ros=True)


def _fmt(v: float, unit: str) -> str:
    if unit == "m":
        return f"{v * 1e3:.4g} mm"
    return f"{v:.4g} {unit}"


def summary_text(ident: Identification, data: dict[str, Any] | None = None) -> str:
    """Markdown summary: status, effects, the before/after table, the decisions."""
    data = data or to_json_dict(ident)
    p = ident.problem
    lines = [f"# Discrepancy report: {p.record.source or 'record'}", "",
             f"{len(p.record)} samples at {p.record.rate_hz:.0f} Hz; fit {data['segments']['fit_s'][0]:.1f}-"
             f"{data['segments']['fit_s'][1]:.1f} s, held out {data['segments']['holdout_s'][0]:.1f}-"
             f"{data['segments']['holdout_s'][1]:.1f} s; nominal effects: {p.base.describe()}; "
             f"models simulated with {describe_aero_loop(p.aero_loop)}; {describe_input(p)}.", "",
             f"**Status: {ident.status}**", ""]
    if data["effects"]:
        lines += ["| effect | share of excess | parameter | value | s.e. | 99 % interval | bounds |",
                  "|---|---|---|---|---|---|---|"]
        for e in data["effects"]:
            share = e["evidence"]["explained_fraction_of_baseline_excess"]
            for k, v in e["parameters"].items():
                q = next(q for q in REGISTRY[e["name"]].parameters if q.name == k)
                se, ci = e["stderr"].get(k), e["ci99"].get(k)
                lines.append(f"| {e['name']} | {share:.1%} | {k} | {v:.5g} {q.unit} | "
                             f"{'fixed' if se is None else f'{se:.2g}'} | "
                             f"{'-' if ci is None else f'[{ci[0]:.5g}, {ci[1]:.5g}]'} | [{e['bounds'][k][0]:.4g}, "
                             f"{e['bounds'][k][1]:.4g}] |")
        lines.append("")
    lines += ["| channel | noise sigma | NRMSE before | NRMSE after | held-out NRMSE before | held-out NRMSE after "
              "| held-out RMS before | held-out RMS after |", "|---|---|---|---|---|---|---|---|"]
    for c, s in zip(p.channels, p.sigma):
        b, f = data["baseline"], data["final"]
        lines.append(f"| {c.name} | {_fmt(s, c.unit)} | {b['nrmse'][c.name]:.4f} | {f['nrmse'][c.name]:.4f} | "
                     f"{b['holdout']['nrmse'][c.name]:.4f} | {f['holdout']['nrmse'][c.name]:.4f} | "
                     f"{_fmt(b['holdout']['rms'][c.name], c.unit)} | {_fmt(f['holdout']['rms'][c.name], c.unit)} |")
    lines += ["", f"Held-out excess ratio (mean (r/sigma)^2 - 1): {data['baseline']['holdout_excess_ratio']:.4g} -> "
              f"{data['final']['holdout_excess_ratio']:.4g}.", ""]
    if "signature" in data:
        sig = data["signature"]
        lines += [f"Remaining residual: largest in {sig['channel']} (excess ratio {sig['excess_ratio']:.3g}), "
                  f"spectral peak {sig['spectrum']['peak_hz']:.3g} Hz (centroid {sig['spectrum']['centroid_hz']:.3g} Hz), "
                  f"Ljung-Box p = {sig['ljung_box_p']:.2g}, max road cross-correlation {sig['road_xcorr']:.2f} at "
                  f"lag {sig['road_xcorr_lag']} samples.", ""]
    lines.append("Decisions:")
    lines += [f"- {d}" for d in ident.decisions]
    ranked = sorted(ident.candidates, key=lambda c: c.j_hold)[:6]
    if ranked:
        lines += ["", "Best candidates (held-out cost J, noise-only expectation "
                  f"{p.n_hold}; baseline {ident.baseline.j_hold:.4g}):"]
        for c in ranked:
            lines.append(f"- {c.added.describe()}: J = {c.j_hold:.4g}; {'; '.join(c.notes) or 'not tested'}")
    return "\n".join(lines) + "\n"
