"""One study case: a car with a setup, on the rig test, with one aero model -> its objectives.

A case is the core's offline linear car (``vehicle.CarSimulator``: exact ZOH, run mode by
mode, aero closed inside without the loop's sample delay) driven by the test's post
displacements (``rigtest.post_channels``, the signals the road_post nodes play). The
quarter car is the same code (``VehicleConfig.from_rig_params``), so both rigs take one
path. Objectives are measured over the test's full-level window: from the signal's start
plus its taper to the end minus the taper (the ramps would dilute a standard deviation).

A case fails, recorded with its reason and the study goes on, when the setup is unstable
(a pole in the right half plane), when a tyre lifts off (total load below zero anywhere:
the linear model has no lift-off, its numbers past that point would be wrong), or when the
setup is outside the parameters' physical bounds (a DE or LHS point never is; a
hand-made table may be).

Deterministic: the same case gives the same bits wherever it runs (no randomness beyond
the test's seeded road; the posts are cached per process, keyed by the test).
"""
from __future__ import annotations

import functools
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from aero_rig_nodes.physics import ParameterError, PhysicsError, RigParams
from aero_rig_nodes.physics.effects.holds import sample_road_velocity
from aero_rig_nodes.physics.rigtest import TestSpec, TestSpecError, post_channels
from aero_rig_nodes.physics.vehicle import CarParams, CarSimulator, VehicleConfig, static_tire_load_N

from .spec import StudySpec

__all__ = ["evaluate_case", "evaluate_setup", "case_outputs", "objectives_of", "config_of", "full_level_window",
           "FAILED", "OK"]

OK, FAILED = "ok", "failed"
TAPERED_SIGNALS = ("sine", "sweep_lin", "sweep_log", "random")


def config_of(car: RigParams | CarParams) -> VehicleConfig:
    if isinstance(car, RigParams):
        return VehicleConfig.from_rig_params(car)
    return VehicleConfig.from_car_params(car)


@functools.lru_cache(maxsize=8)
def _posts(test: TestSpec, n_samples: int, dt_s: float, n_corners: int, wheelbase_m: float,
           track_m: float) -> NDArray[np.float64]:
    t = np.arange(n_samples) * dt_s
    posts = post_channels(test, t, n_corners, wheelbase_m if n_corners == 4 else None,
                          track_m=track_m if n_corners == 4 else None)
    posts.setflags(write=False)
    return posts


def full_level_window(test: TestSpec, n_samples: int, dt_s: float) -> slice:
    taper = test.taper_s if any(test.signal.startswith(s) for s in TAPERED_SIGNALS) else 0.0
    start = int(np.ceil((test.start_s + taper) / dt_s))
    stop = int(np.floor((test.duration_s - taper) / dt_s))
    return slice(start, max(stop, start + 2))


def case_outputs(config: VehicleConfig, test: TestSpec, dt_s: float, aero: str
                 ) -> tuple[dict[str, NDArray[np.float64]], CarSimulator]:
    """The car's outputs over the test (full-level window), by output label, at each sample as the
    rig reports it: the left limit, the post's new sample not yet applied (CornerState k holds
    the car at t_k under the post sample held over the tick that ended there). The simulator's
    y_k = C x_k + D u_k is the right limit; the left one is y_k - D (u_k - u_k-1). The two differ
    where the input feeds straight through (the tyre load: k_t times the post's step; 2.9 % of
    the quarter car's load variation at 500 Hz, measured against the node graph)."""
    n = int(round(test.duration_s / dt_s))
    track = float(np.ptp(config.corner_y_m)) if config.n_corners == 4 else 0.0
    wheelbase = float(np.ptp(config.corner_x_m)) if config.n_corners == 4 else 0.0
    road = _posts(test, n, dt_s, config.n_corners, wheelbase, track)
    sim = CarSimulator(config, dt_s, aero)
    inputs = {f"road_m[{c}]": road[:, i] for i, c in enumerate(config.corner_names)}
    inputs.update({f"road_vel_mps[{c}]": sample_road_velocity(road[:, i], dt_s)
                   for i, c in enumerate(config.corner_names)})
    y = sim.run(inputs, n)
    u = np.zeros((n, len(sim.inputs)))
    for name, values in inputs.items():
        u[:, sim.inputs.index(name)] = values
    y -= np.diff(u, axis=0, prepend=np.zeros((1, u.shape[1]))) @ sim.feedthrough.T
    window = full_level_window(test, n, dt_s)
    return {label: y[window, j] for j, label in enumerate(sim.outputs)}, sim


def _std(x: NDArray[np.float64]) -> float:
    return float(np.std(x))


def objectives_of(out: Mapping[str, NDArray[np.float64]], config: VehicleConfig) -> dict[str, float]:
    """Every objective the rig has (``spec.OBJECTIVES``), from the outputs."""
    corners, axles = config.corner_names, config.axle_names
    cpl = {c: _std(out[f"tire_load_change_N[{c}]"]) for c in corners}
    rh = {a: _std(out[f"ride_height_change_m[{a}]"]) for a in axles}
    res = {"cpl_variation_N": float(np.sqrt(np.mean(np.square(list(cpl.values()))))),
           "ride_height_variation_m": float(np.sqrt(np.mean(np.square(list(rh.values()))))),
           "body_acc_rms_mps2": float(np.sqrt(np.mean(np.square(out["heave_acc_mps2"]))))}
    if config.n_corners == 4:
        res["cpl_variation_front_N"] = float(np.sqrt((cpl["FL"] ** 2 + cpl["FR"] ** 2) / 2))
        res["cpl_variation_rear_N"] = float(np.sqrt((cpl["RL"] ** 2 + cpl["RR"] ** 2) / 2))
        res["ride_height_variation_front_m"] = rh["front"]
        res["ride_height_variation_rear_m"] = rh["rear"]
        res["aero_balance_variation_pct"] = _balance_std_pct(out, config)
    return res


def _balance_std_pct(out: Mapping[str, NDArray[np.float64]], config: VehicleConfig) -> float:
    """Std of the front share of the total downforce (trim + map change + circulatory) [%]."""
    front = config.trim_downforce_N[0] + out.get("map_downforce_change_N[front]", 0.0)
    rear = config.trim_downforce_N[1] + out.get("map_downforce_change_N[rear]", 0.0)
    for label, x in out.items():
        if label.startswith("circulatory_downforce_N["):
            if "front" in label:
                front = front + x
            else:
                rear = rear + x
    total = front + rear
    share = np.divide(front, total, out=np.full(np.shape(total), np.nan), where=np.abs(total) > 1e-9)
    return float(np.nanstd(share) * 100.0)


def _failure(sim: CarSimulator, out: Mapping[str, NDArray[np.float64]], config: VehicleConfig,
             t0_s: float, dt_s: float) -> str:
    poles = np.linalg.eigvals(np.asarray(sim.sysc.A))
    worst = float(np.max(poles.real))
    if worst > 0:
        return f"unstable setup: a pole at {worst:+.4g} rad/s real part"
    static = np.asarray(static_tire_load_N(config), float)
    for i, c in enumerate(config.corner_names):
        total = static[i] + out[f"tire_load_change_N[{c}]"]
        below = np.flatnonzero(total < 0)
        if below.size:
            return (f"tyre lift-off at {c}, t = {t0_s + below[0] * dt_s:.3f} s (load {total[below[0]]:.1f} N): "
                    "the linear car cannot take it")
    return ""


def evaluate_setup(car: RigParams | CarParams, test: TestSpec, dt_s: float, aero: str,
                   objectives: tuple[str, ...]) -> dict[str, Any]:
    """``{"status", "reason", <objective>: value}`` of one setup (NaN objectives when failed)."""
    row: dict[str, Any] = {"status": OK, "reason": ""}
    try:
        config = config_of(car)
        out, sim = case_outputs(config, test, dt_s, aero)
        window = full_level_window(test, int(round(test.duration_s / dt_s)), dt_s)
        reason = _failure(sim, out, config, window.start * dt_s, dt_s)
        values = objectives_of(out, config)
    except (ParameterError, PhysicsError, TestSpecError, np.linalg.LinAlgError, FloatingPointError) as err:
        reason, values = f"{type(err).__name__}: {err}", {}
    if reason:
        row.update(status=FAILED, reason=reason)
    for name in objectives:
        row[name] = float("nan") if reason else values[name]
    return row


def evaluate_case(spec: StudySpec, values: Mapping[str, float], aero: str) -> dict[str, Any]:
    """One case of a study: its parameter values -> the row (status, reason, objectives)."""
    try:
        car, test = spec.with_values(values)
    except (ParameterError, TestSpecError) as err:
        row: dict[str, Any] = {"status": FAILED, "reason": f"outside the physical bounds: {err}"}
        row.update({name: float("nan") for name in spec.objectives})
        return row
    return evaluate_setup(car, test, spec.dt_s, aero, spec.objectives)
