"""One or two runs (e.g. without and with the wing) -> a report folder a rig engineer reads.

``write_report(records, out_dir, labels, rig_params)`` writes PNG figures, a markdown
summary (``summary.md``) and the same numbers as JSON (``summary.json``), and returns
them as a dict (the demo prints its ``headline``). Per run it:

1. splits the road into steps and excitations (``segments``);
2. step (first one): the physics core's step metrics of the sprung displacement and
   the tyre compression (Figs. 27-28), measured and for the model driven by the
   measured road (``physics.simulate``; zero-order hold for a bag's held road);
3. the longest excitation: ride, grip and aero metrics; H1 of sprung and unsprung
   against the road with coherence, compared with the model's F1 / F2 where the
   coherence is at least ``min_coherence`` and the road is excited (input PSD within
   30 dB of its peak). A bag's road is a zero-order hold of the stamped samples, so the
   continuous model is delayed by half a tick (``bode`` module docstring);
4. the whole run: ride, grip, aero metrics and an overview plot.

The model is the physics core's quarter car, with the wing when the run has an aero
force (``record.meta["aero"]`` for a bag, an ``aero_force_N`` column for a CSV).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from aero_rig_nodes.physics import RigParams, TimeDomainModel, quarter_car_ss, road_transfer_functions, simulate

from . import plots
from .bode import BodeData, h1_bode, model_frf
from .errors import AnalysisError, InsufficientDataError
from .markdown import headline, summary_markdown
from .measured import MeasuredRecord
from .metrics import (DEFAULT_THRESHOLD_FRACTION, aero_metrics, grip_metrics, ride_metrics, step_index,
                      step_metrics_of, tire_compression_of, total_tire_load_N)
from .segments import Segment, find_segments, first_step, main_excitation
from .report_files import write_summary

__all__ = ["RunAnalysis", "analyse_run", "write_report"]

Progress = Callable[[str], None]
DEFAULT_MIN_COHERENCE = 0.99
EXCITED_FLOOR_DB = -30.0
BODE_OUTPUTS = (("sprung_m", "F1 = sprung / road"), ("unsprung_m", "F2 = unsprung / road"))
STEP_SIGNALS = ("sprung_m", "tire_compression_m")  # the paper's Figs. 27 and 28
RUN_META = ("stamp0_ns", "trim_downforce_N", "zero_shift_m", "road_differs_from_post_ticks", "messages")


@dataclass
class RunAnalysis:
    """Everything the report shows about one run (numbers in SI units)."""

    label: str
    record: MeasuredRecord
    aero: bool
    segments: list[Segment]
    step: dict[str, dict] | None = None           # signal -> {"measured": StepMetrics, "model": StepMetrics}
    step_traces: dict[str, plots.StepTrace] = field(default_factory=dict)
    excitation: dict[str, object] | None = None   # ride/grip/aero metrics over the main excitation
    whole: dict[str, object] = field(default_factory=dict)
    bode: dict[str, BodeData] = field(default_factory=dict)
    bode_model: dict[str, np.ndarray] = field(default_factory=dict)
    bode_compare: dict[str, dict] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _is_aero(record: MeasuredRecord) -> bool:
    return bool(record.meta.get("aero", record.has("aero_force_N")))


def _hold_s(record: MeasuredRecord) -> float:
    return float(record.meta.get("road_hold_s", 0.0))


def _metric_set(record: MeasuredRecord, rig: RigParams, threshold_fraction: float) -> dict[str, object]:
    out: dict[str, object] = {"ride": ride_metrics(record).as_dict(), "grip": None, "aero": None}
    if record.has("tire_force_N"):
        out["grip"] = grip_metrics(record, rig, threshold_fraction=threshold_fraction).as_dict()
    aero = aero_metrics(record)
    out["aero"] = aero.as_dict() if aero is not None else None
    return out


def _analyse_step(run: RunAnalysis, seg: Segment, rig: RigParams, model: TimeDomainModel) -> None:
    """Step metrics and traces, measured and for the model driven by the window's road from rest."""
    window = seg.of(run.record)
    sys = quarter_car_ss(rig.quarter_car, rig.wing if run.aero else None, model)
    road = window["road_m"]
    sim = simulate(sys, window.time_s - window.time_s[0], {"road_m": road - road[0]},
                   hold="zoh" if _hold_s(run.record) else "foh", outputs=["sprung_disp_m", "unsprung_disp_m"])
    model_window = MeasuredRecord(window.time_s, {"road_m": road,
                                                  "sprung_m": window["sprung_m"][0] + sim["sprung_disp_m"],
                                                  "unsprung_m": window["unsprung_m"][0] + sim["unsprung_disp_m"]},
                                  "model")
    run.step = {name: {"measured": step_metrics_of(window, name), "model": step_metrics_of(model_window, name)}
                for name in STEP_SIGNALS}
    k = step_index(road)  # traces from the sample before the step, time from the step
    t = window.time_s[k - 1:] - window.time_s[k]
    for name in STEP_SIGNALS:
        meas, mod = (_signal(w, name)[k - 1:] for w in (window, model_window))
        run.step_traces[name] = plots.StepTrace(run.label, t, meas - meas[0], mod - mod[0])


def _signal(record: MeasuredRecord, name: str) -> np.ndarray:
    return tire_compression_of(record) if name == "tire_compression_m" else record[name]


def _analyse_excitation(run: RunAnalysis, seg: Segment, rig: RigParams, model: TimeDomainModel,
                        min_coherence: float) -> None:
    window = seg.of(run.record)
    run.excitation = {"t_start_s": seg.t_start_s, "t_stop_s": seg.t_stop_s,
                      **_metric_set(window, rig, run.whole["threshold_fraction"])}
    tfs = dict(zip(("sprung_m", "unsprung_m"),
                   road_transfer_functions(rig.quarter_car, rig.wing if run.aero else None, model)))
    delay = _hold_s(run.record) / 2
    for channel, _ in BODE_OUTPUTS:
        b = h1_bode(window["road_m"], window[channel], window.rate_hz, input_name="road_m", output_name=channel)
        excited = b.excited(EXCITED_FLOOR_DB)
        f_top = float(b.freq_hz[excited].max()) if excited.any() else float(b.freq_hz.max())
        b = b.select(b.freq_hz <= 1.5 * f_top)
        run.bode[channel] = b
        run.bode_model[channel] = model_frf(tfs[channel], b.freq_hz, delay_s=delay)
        used = b.select(b.excited(EXCITED_FLOOR_DB))
        comparison = used.compare(model_frf(tfs[channel], used.freq_hz, delay_s=delay), min_coherence)
        run.bode_compare[channel] = {**comparison._asdict(), "min_coherence": min_coherence,
                                     "model_delay_s": delay, "text": comparison.summary()}


def analyse_run(record: MeasuredRecord, label: str, rig: RigParams, *, model: TimeDomainModel = "jones_low_k",
                threshold_fraction: float = DEFAULT_THRESHOLD_FRACTION,
                min_coherence: float = DEFAULT_MIN_COHERENCE) -> RunAnalysis:
    """Segments, step metrics, excitation metrics and H1 Bode of one run (no files written)."""
    try:
        run = RunAnalysis(label, record, _is_aero(record), find_segments(record.time_s, record["road_m"]))
        run.whole = {"threshold_fraction": threshold_fraction, **_metric_set(record, rig, threshold_fraction)}
        late = record.meta.get("road_differs_from_post_ticks")
        if late:
            run.notes.append(f"the plant held a late or rejected post sample on {late} tick(s): the road used is "
                             "the one the plant held (real-time run?)")
        step = first_step(run.segments)
        if step is not None:
            _skippable(run, "step", lambda: _analyse_step(run, step, rig, model))
        exc = main_excitation(run.segments)
        if exc is not None:
            _skippable(run, "excitation", lambda: _analyse_excitation(run, exc, rig, model, min_coherence))
    except AnalysisError as err:
        if record.source and record.source not in str(err):
            raise type(err)(f"{record.source}: {err}") from err
        raise
    return run


def _skippable(run: RunAnalysis, what: str, work: Callable[[], None]) -> None:
    """A window too short for its estimate is left out of the report with a note, not an error."""
    try:
        work()
    except InsufficientDataError as err:
        run.notes.append(f"{what} not analysed: {err}")


# ---- files -------------------------------------------------------------------------------------
def _figures(runs: list[RunAnalysis], out: Path, rig: RigParams, min_coherence: float) -> list[str]:
    files = []
    overview = [(r.label, r.record.time_s, {"road_m": r.record["road_m"],
                                            "sprung_m": r.record["sprung_m"] - r.record["sprung_m"][0],
                                            **({"tire_load_N": total_tire_load_N(r.record, rig)}
                                               if r.record.has("tire_force_N") else {})}) for r in runs]
    spans = [[(s.kind, s.t_start_s, s.t_stop_s) for s in r.segments] for r in runs]
    files.append(plots.plot_overview(out / "overview.png", overview, spans).name)
    stepped = [r for r in runs if r.step_traces]
    if stepped:
        files.append(plots.plot_step(out / "step_sprung.png", [r.step_traces["sprung_m"] for r in stepped],
                                     title="Road step: sprung mass (cf. paper Fig. 27)",
                                     ylabel="sprung displacement from static [mm]").name)
        files.append(plots.plot_step(out / "step_tire_deflection.png",
                                     [r.step_traces["tire_compression_m"] for r in stepped],
                                     title="Road step: tyre deflection (cf. paper Fig. 28)",
                                     ylabel="tyre compression from static [mm]").name)
    for channel, title in BODE_OUTPUTS:
        traces = [plots.BodeTrace(r.label, r.bode[channel], r.bode_model[channel],
                                  "model" + (" (+ half-tick hold delay)" if _hold_s(r.record) else ""))
                  for r in runs if channel in r.bode]
        if traces:
            files.append(plots.plot_bode(out / f"bode_{channel}.png", traces, title=f"{title} (H1; cf. paper "
                                         "Figs. 21-22)", min_coherence=min_coherence).name)
    graded = [r for r in runs if r.record.has("tire_force_N")]
    if graded:  # over the main excitation when there is one: a long rest would only spike the static load
        windows = [_excitation_window(r) for r in graded]
        loads = [(r.label, total_tire_load_N(w, rig)) for r, w in zip(graded, windows)]
        statics = [(r.excitation or r.whole)["grip"]["static_load_N"] for r in graded]
        files.append(plots.plot_tire_load_histogram(out / "tire_load_histogram.png", loads, static_N=statics,
                                                    threshold_fraction=graded[0].whole["threshold_fraction"]).name)
    return files


def _excitation_window(run: RunAnalysis) -> MeasuredRecord:
    seg = main_excitation(run.segments)
    return seg.of(run.record) if seg is not None else run.record


def _clean(value):
    """JSON-ready: NaN/inf -> None, numpy scalars -> Python, NamedTuples/dataclasses -> dicts."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)) and not hasattr(value, "_asdict"):
        return [_clean(v) for v in value]
    if hasattr(value, "_asdict"):
        return _clean(value._asdict())
    if hasattr(value, "__dataclass_fields__"):
        return _clean(asdict(value))
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _run_summary(run: RunAnalysis) -> dict:
    rec = run.record
    return _clean({
        "label": run.label, "source": rec.source, "aero": run.aero, "samples": len(rec), "rate_hz": rec.rate_hz,
        "duration_s": float(rec.time_s[-1] - rec.time_s[0] + rec.dt_s), "road_hold_s": _hold_s(rec),
        "segments": [{"kind": s.kind, "t_start_s": s.t_start_s, "t_stop_s": s.t_stop_s} for s in run.segments],
        "step": run.step, "excitation": run.excitation, "whole": run.whole, "bode": run.bode_compare,
        "notes": run.notes, "meta": {k: v for k, v in rec.meta.items() if k in RUN_META},
    })


def _pct(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or a == 0:
        return None
    return 100.0 * (b / a - 1.0)


def _differences(a: dict, b: dict) -> dict:
    """Run b against run a, in % (e.g. with wing vs without)."""
    out: dict[str, float | None] = {}
    if a["step"] and b["step"]:
        sa, sb = a["step"]["sprung_m"]["measured"], b["step"]["sprung_m"]["measured"]
        out["sprung_peak_pct"] = _pct(sa["peak"], sb["peak"])
        out["period_between_peaks_pct"] = _pct(sa["period_between_peaks_s"], sb["period_between_peaks_s"])
        ta, tb = a["step"]["tire_compression_m"]["measured"], b["step"]["tire_compression_m"]["measured"]
        out["tire_rebound_peak_pct"] = _pct(abs(ta["peak"]), abs(tb["peak"]))
    if a["excitation"] and b["excitation"] and a["excitation"]["grip"] and b["excitation"]["grip"]:
        ga, gb = a["excitation"]["grip"], b["excitation"]["grip"]
        out["tire_load_rms_pct"] = _pct(ga["load_variation_rms_N"], gb["load_variation_rms_N"])
        out["dynamic_load_coefficient_pct"] = _pct(ga["dynamic_load_coefficient"], gb["dynamic_load_coefficient"])
        ra, rb = a["excitation"]["ride"], b["excitation"]["ride"]
        out["sprung_rms_pct"] = _pct(ra["sprung_rms_m"], rb["sprung_rms_m"])
    return out


def write_report(records: Sequence[MeasuredRecord], out_dir: str | Path, labels: Sequence[str] | None = None,
                 rig_params: RigParams | None = None, *, model: TimeDomainModel = "jones_low_k",
                 threshold_fraction: float = DEFAULT_THRESHOLD_FRACTION,
                 min_coherence: float = DEFAULT_MIN_COHERENCE, progress: Progress | None = None) -> dict:
    """Analyse one or two runs and write the report folder; return the summary dict.

    The folder is created if needed; files in it with the report's names are replaced.
    """
    if not 1 <= len(records) <= 2:
        raise AnalysisError(f"a report compares one or two runs, got {len(records)}")
    labels = list(labels) if labels else [f"run{i + 1}" for i in range(len(records))]
    if len(labels) != len(records):
        raise AnalysisError(f"{len(labels)} label(s) for {len(records)} run(s)")
    rig = rig_params or RigParams.paper()
    say = progress or (lambda _msg: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = []
    for record, label in zip(records, labels):
        say(f"analysing {label} ({len(record)} samples, {record.source})")
        runs.append(analyse_run(record, label, rig, model=model, threshold_fraction=threshold_fraction,
                                min_coherence=min_coherence))
    say("plotting")
    files = _figures(runs, out, rig, min_coherence)
    summary = {"runs": [_run_summary(r) for r in runs], "model": model,
               "rig": _clean(rig.to_dict()), "files": files + ["summary.md", "summary.json"]}
    if len(runs) == 2:
        summary["differences"] = _clean(_differences(*summary["runs"]))
    summary["headline"] = headline(summary)
    return write_summary(out, summary, records, labels, summary_markdown, say)
