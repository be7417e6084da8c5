"""One or two 7-post runs (e.g. without and with transient aero) -> the report folder a race engineer reads.

``write_car_report(records, out_dir, labels, params)`` writes PNG figures, ``summary.md``
and ``summary.json`` (SI units) and returns the summary dict (its ``headline`` is what the
CLI prints). Per run (``analyse_car_run``; a ``CarRecord``, optionally cut to a track
section with ``CarRecord.window`` first):

1. grip per corner (contact-patch load), platform (ride heights, floor strikes, body
   motion), aero load and balance, damper and body velocities (``metrics``);
2. the test windows (``excitations``) and per test mode the FRFs with coherence, both
   models overlaid, data minus model, and the modes identified against the car's (``frf``);
3. the contact-patch load variation against frequency per corner, per mm of the mode's
   input and as a share of the static load (the grip figures);
4. per test mode, the grip, platform and body figures of that test's window alone
   (``by_mode``): what two runs are compared on mode by mode (``differences``).

The model is the physics core's car of the run's parameters (``model.CarModel``): with
the loaders' aero model when the run had loaders, without aero when it had none.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from aero_rig_nodes.physics.vehicle import CarParams, VehicleConfig

from ..errors import AnalysisError
from .excitations import find_tests
from .frf import CPL_OUTPUTS, ModeFrf, mode_frfs
from .markdown import car_headline, car_summary_markdown
from .metrics import aero_metrics, body_metrics, damper_metrics, grip_metrics, map_floor_m, ride_height_metrics
from .model import CarModel
from .results import CarReportOptions, CarRunAnalysis
from .record import CORNER_NAMES, CarRecord
from . import plots
from ..report_files import write_summary

__all__ = ["CarRunAnalysis", "CarReportOptions", "analyse_car_run", "write_car_report"]

Progress = Callable[[str], None]
HIGH_SPEED_NOTE = 0.05     # share of time above a damper knee worth a note when the car's dampers are curves
RUN_META = ("stamp0_ns", "road_differs_from_post_ticks", "messages", "hold_from_s", "window_s", "plant_nonlinear",
            "recorded_static_tire_load_N")


def analyse_car_run(record: CarRecord, label: str, params: CarParams, *,
                    options: CarReportOptions = CarReportOptions()) -> CarRunAnalysis:
    """Metrics, test windows, FRFs and modes of one run (no files written)."""
    try:
        config = VehicleConfig.from_car_params(params, record.meta.get("car_name", "car"))
        model = CarModel.for_run(config, aero_loaders=record.has_aero, dt_s=record.dt_s,
                                 aero=record.meta.get("aero_model"))
        minimum = options.min_ride_height_m or map_floor_m(params)
        tests = find_tests(record)
        frf, notes = mode_frfs(record, model, tests, min_coherence=options.min_coherence,
                               resolution_hz=options.resolution_hz)
        run = CarRunAnalysis(
            label, record, params, model, tests,
            grip=grip_metrics(record, model.static_tire_load_N, threshold_fraction=options.threshold_fraction),
            ride_height=ride_height_metrics(record, trim_m=tuple(config.trim_ride_height_m), minimum_m=minimum,
                                            plank_height_m=options.plank_height_m),
            body=body_metrics(record), aero=aero_metrics(record, model.config),
            dampers=damper_metrics(record, params), frf=frf, notes=notes)
        run.by_mode = {mode: window_metrics(record.slice(f.test.start, f.test.stop), model, config, minimum, options)
                       for mode, f in frf.items()}
    except AnalysisError as err:
        if record.source and record.source not in str(err):
            raise type(err)(f"{record.source}: {err}") from err
        raise
    late = record.meta.get("road_differs_from_post_ticks")
    if late:
        run.notes.append(f"the plant held a late or rejected post sample on {late} tick(s) (real-time run?)")
    if not tests:
        run.notes.append("no sweep or random excitation of the posts: no FRF")
    if record.meta.get("plant_nonlinear"):
        run.notes.append("the plant ran its nonlinear corners (nonlinear:=true): the FRFs are compared with the "
                         "linear car, so they differ where the dampers pass their knees or the tyres lift off")
    fast = max(d.bump_high_fraction + d.rebound_high_fraction for d in run.dampers.values())
    if params.nonlinear.damper_curves and fast > HIGH_SPEED_NOTE:
        run.notes.append(f"the dampers ran above their knees up to {100 * fast:.0f} % of the time: the models are "
                         "linear (the mean low-speed slope); a plant run with nonlinear:=true follows the car's "
                         "digressive curves there, and its FRFs leave the models'")
    return run


def window_metrics(window: CarRecord, model: CarModel, config: VehicleConfig, minimum_m: tuple[float, float],
                   options: CarReportOptions) -> dict:
    """Grip, ride heights and body motion over one test's window (the rows the mode's FRF used)."""
    return {"window_s": [float(window.time_s[0]), float(window.time_s[-1] + window.dt_s)],
            "grip": grip_metrics(window, model.static_tire_load_N, threshold_fraction=options.threshold_fraction),
            "ride_height": ride_height_metrics(window, trim_m=tuple(config.trim_ride_height_m), minimum_m=minimum_m,
                                               plank_height_m=options.plank_height_m),
            "body": body_metrics(window)}


# ---- the summary ---------------------------------------------------------------------------------
def _clean(value):
    """JSON-ready: arrays -> lists, NaN/inf -> None, numpy scalars -> Python, records -> dicts."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if hasattr(value, "_asdict"):
        return _clean(value._asdict())
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return _clean(vars(value))
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    return value


def cpl_per_mm(frf: ModeFrf, static_N: np.ndarray) -> dict[str, dict]:
    """Per corner: CPL variation per mm of the mode's input [N/mm and % of static per mm] against frequency."""
    out = {}
    for c, (name, output) in enumerate(zip(CORNER_NAMES, CPL_OUTPUTS)):
        if output not in frf.bode:
            continue
        b = frf.bode[output]
        lo, hi = frf.excited_band_hz
        band = (b.freq_hz >= lo) & (b.freq_hz <= hi)
        gain = np.abs(b.response) * 1e-3
        pct = 100.0 * gain / float(static_N[c])
        i = int(np.argmax(np.where(band, pct, -np.inf)))
        out[name] = {"freq_hz": b.freq_hz, "N_per_mm": gain, "pct_of_static_per_mm": pct, "coherence": b.coherence,
                     "model_pct_of_static_per_mm": 100.0 * np.abs(frf.model_of(output)) * 1e-3 / float(static_N[c]),
                     "peak_hz": float(b.freq_hz[i]), "peak_pct_of_static_per_mm": float(pct[i])}
    return out


def _frf_summary(frf: ModeFrf, static_N: np.ndarray) -> dict:
    bode = {o: {"freq_hz": b.freq_hz, "gain_db": b.magnitude_db, "phase_deg": b.phase_deg, "coherence": b.coherence,
                "rig_model_db": 20 * np.log10(np.abs(frf.rig_model[o])) if o in frf.rig_model else None,
                "car_model_db": 20 * np.log10(np.abs(frf.car_model[o]))} for o, b in frf.bode.items()}
    return {"mode": frf.mode, "inputs": list(frf.inputs), "shape": frf.test.shape,
            "window_s": [frf.test.t_start_s, frf.test.t_stop_s], "excited_band_hz": list(frf.excited_band_hz),
            "post_velocity": frf.post_velocity, "compare_rig": frf.compare_rig, "compare_car": frf.compare_car,
            "identified": [m._asdict() | {"pole": None} for m in frf.identified], "fit_rms_error": frf.fit_rms_error,
            "matches": [vars(m) for m in frf.matches], "cpl_per_mm": cpl_per_mm(frf, static_N), "bode": bode,
            "notes": frf.notes}


def run_summary(run: CarRunAnalysis) -> dict:
    rec, model = run.record, run.model
    return _clean({
        "label": run.label, "source": rec.source, "aero": rec.has_aero, "aero_model": model.aero,
        "car": model.config.name, "samples": len(rec), "rate_hz": rec.rate_hz, "duration_s": rec.duration_s,
        "t_start_s": float(rec.time_s[0]), "road_hold_s": rec.dt_s,
        "static_tire_load_N": model.static_tire_load_N,
        "tests": [{"modes": list(t.modes), "shape": t.shape, "t_start_s": t.t_start_s, "t_stop_s": t.t_stop_s,
                   "input_rms_m": t.input_rms_m} for t in run.tests],
        "grip": {k: v.as_dict() for k, v in run.grip.items()},
        "ride_height": {k: v.as_dict() for k, v in run.ride_height.items()},
        "body": run.body.as_dict(), "aero_load": run.aero.as_dict() if run.aero is not None else None,
        "dampers": {k: v.as_dict() for k, v in run.dampers.items()},
        "frf": {mode: _frf_summary(f, model.static_tire_load_N) for mode, f in run.frf.items()},
        "by_mode": {mode: {"window_s": m["window_s"], "grip": {k: v.as_dict() for k, v in m["grip"].items()},
                           "ride_height": {k: v.as_dict() for k, v in m["ride_height"].items()},
                           "body": m["body"].as_dict()} for mode, m in run.by_mode.items()},
        "model_modes": [{"label": m.label, "freq_hz": m.freq_hz, "damping_ratio": m.damping_ratio}
                        for m in model.modes()],
        "rig_modes": [{"freq_hz": f, "damping_ratio": z} for f, z in model.rig_modes()],
        "notes": run.notes, "meta": {k: v for k, v in rec.meta.items() if k in RUN_META},
    })


def _pct(a, b) -> float | None:
    if a is None or b is None or a == 0:
        return None
    return 100.0 * (b / a - 1.0)


# a mode's own body motion: what its sweep moves (warp moves the body little: its tyres' loads)
MODE_MOTION = {"heave": "heave_rms_m", "pitch": "pitch_rms_rad", "roll": "roll_rms_rad", "warp": "roll_rms_rad"}


def _motion_differences(a: dict, b: dict) -> dict:
    """CPL variation per corner, ride height per axle and body motion of run b against run a, in %."""
    return {"cpl_rms_pct": {c: _pct(a["grip"][c]["load_variation_rms_N"], b["grip"][c]["load_variation_rms_N"])
                            for c in CORNER_NAMES},
            "ride_height_rms_pct": {x: _pct(a["ride_height"][x]["rms_m"], b["ride_height"][x]["rms_m"])
                                    for x in ("front", "rear")},
            "ride_height_rms_m": {x: [a["ride_height"][x]["rms_m"], b["ride_height"][x]["rms_m"]]
                                  for x in ("front", "rear")},
            **{f"{name}_rms_pct": _pct(a["body"][f"{name}_{unit}"], b["body"][f"{name}_{unit}"])
               for name, unit in (("heave", "rms_m"), ("pitch", "rms_rad"), ("roll", "rms_rad"))}}


def _mode_shifts(a: dict, b: dict) -> dict:
    """Per model mode a test shows in both runs: identified frequency and damping ratio, a -> b."""
    ma = {m["label"]: m for m in a["matches"]}
    mb = {m["label"]: m for m in b["matches"]}
    return {label: {"freq_hz": [ma[label]["identified_freq_hz"], mb[label]["identified_freq_hz"]],
                    "freq_pct": _pct(ma[label]["identified_freq_hz"], mb[label]["identified_freq_hz"]),
                    "damping_ratio": [ma[label]["identified_damping_ratio"], mb[label]["identified_damping_ratio"]]}
            for label in sorted(set(ma) & set(mb), key=lambda x: ma[x]["model_freq_hz"])}


def differences(a: dict, b: dict) -> dict:
    """Run b against run a (e.g. with transient aero against without): the whole runs, and mode by mode."""
    out: dict[str, object] = _motion_differences(a, b)
    out["identified_freq_pct"] = {mode: {label: d["freq_pct"] for label, d in
                                         _mode_shifts(a["frf"][mode], b["frf"][mode]).items()}
                                  for mode in set(a["frf"]) & set(b["frf"])}
    out["by_mode"] = {mode: {**_motion_differences(a["by_mode"][mode], b["by_mode"][mode]),
                             "own_motion_rms_pct": _pct(a["by_mode"][mode]["body"][MODE_MOTION[mode]],
                                                        b["by_mode"][mode]["body"][MODE_MOTION[mode]])
                             if mode in MODE_MOTION else None,
                             "modes": _mode_shifts(a["frf"][mode], b["frf"][mode])}
                      for mode in a["by_mode"] if mode in b["by_mode"]}
    return out


def write_car_report(records: Sequence[CarRecord], out_dir: str | Path, labels: Sequence[str] | None = None,
                     params: CarParams | Sequence[CarParams] | None = None, *,
                     options: CarReportOptions = CarReportOptions(), progress: Progress | None = None) -> dict:
    """Analyse one or two 7-post runs and write the report folder; return the summary dict.

    ``params``: the run's car, one for all runs or one per run (two runs may be two cars,
    e.g. ``theodorsen_model: quasi_steady`` for the run without transient aero).
    """
    if not 1 <= len(records) <= 2:
        raise AnalysisError(f"a report compares one or two runs, got {len(records)}")
    labels = list(labels) if labels else [f"run{i + 1}" for i in range(len(records))]
    if len(labels) != len(records):
        raise AnalysisError(f"{len(labels)} label(s) for {len(records)} run(s)")
    if params is None:
        raise AnalysisError("the 7-post report needs the run's car parameters (CarParams)")
    per_run = [params] * len(records) if isinstance(params, CarParams) else list(params)
    if len(per_run) != len(records):
        raise AnalysisError(f"{len(per_run)} parameter set(s) for {len(records)} run(s)")
    say = progress or (lambda _msg: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = []
    for record, label, car in zip(records, labels, per_run):
        say(f"analysing {label} ({len(record)} ticks, {record.source})")
        runs.append(analyse_car_run(record, label, car, options=options))
    say("plotting")
    files = plots.car_figures(runs, out, options)
    summary = {"kind": "seven_post", "runs": [run_summary(r) for r in runs],
               "options": _clean(vars(options)), "params": {r.label: _clean(r.params.to_dict()) for r in runs},
               "files": files + ["summary.md", "summary.json"]}
    if len(runs) == 2:
        summary["differences"] = _clean(differences(*summary["runs"]))
    summary["headline"] = car_headline(summary)
    return write_summary(out, summary, records, labels, car_summary_markdown, say)
