"""7-post "bags" from the physics core's lockstep loop, mapped onto the topics as the nodes record them.

The node graph is not written yet; this is what it will record (msg/*.msg), tick k = 0..n:

* /chassis_state k: ``DiscreteCar.current`` at t_k: chassis_disp/vel/acc, ride heights
  ABSOLUTE = the config's trim ride height + ride_height_change_m;
* /corner_state k (corners 0..3): ``CarState`` per corner; road_disp_m = the post
  displacement held over the tick that ended at t_k (post tick k-1; 0 at k = 0);
* /aero_load k (loaders 0..2): ``LoaderModel.step_state`` of CarState k; the plant applies
  its ``applied_change_N`` (delivered - trim) over [t_k, t_k+1); total = delivered + added mass;
* /post_state k (k < n): displacement, velocity (held by the plant for tyre damping), command;
  mode RUN (HOLD from ``hold_from``).

Every stamp is t_k = k dt; the record time (log_time_ns) a little later, as a logger's. The
loop is the reference ``run_car_loop`` written out so every loader field is kept (a test
checks they agree). ``write_car_bag`` writes the same arrays into a real rosbag2 MCAP bag
with the run summary and the params YAML in its metadata, as the bring-up's recorder will
(the messages' CDR from ``bagio.encode``, with the nodes' empty frame_id).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aero_rig_nodes.physics.vehicle import CarParams, DiscreteCar, LoaderModel, NonlinearCar, VehicleConfig
from aero_rig_nodes.physics.vehicle.geometry import BODY_ACC, BODY_DOF, BODY_VEL
from aero_rig_nodes.physics.vehicle.loader import LoaderLoad
from aero_rig_nodes.physics.vehicle.statespace import output_labels

NS = 1_000_000_000
T0_NS = 7_000_000_000
HEADER = [("log_time_ns", "i8"), ("stamp_ns", "i8"), ("seq", "u8"), ("run_id", "u4")]
CHASSIS_FIELDS = ("heave_m", "pitch_rad", "roll_rad", "heave_vel_mps", "pitch_rate_radps", "roll_rate_radps",
                  "heave_acc_mps2", "pitch_acc_radps2", "roll_acc_radps2")
CHASSIS = HEADER + [(n, "f8") for n in CHASSIS_FIELDS + ("front_ride_height_m", "rear_ride_height_m")]
CORNER_FIELDS = ("road_disp_m", "sprung_disp_m", "sprung_vel_mps", "sprung_acc_mps2", "unsprung_disp_m",
                 "unsprung_vel_mps", "unsprung_acc_mps2", "suspension_compression_m", "tire_compression_m",
                 "tire_load_change_n", "tire_load_n", "aero_force_applied_n")
CORNER = HEADER + [("corner", "u1")] + [(n, "f8") for n in CORNER_FIELDS]
POST = HEADER + [("corner", "u1"), ("mode", "u1")] + [(n, "f8") for n in (
    "displacement_m", "velocity_mps", "acceleration_mps2", "command_m")]
AERO_FIELDS = ("total_force_n", "steady_force_n", "circulatory_force_n", "added_mass_force_n",
               "unsteady_velocity_force_n", "inertial_force_n", "demand_force_n", "delivered_force_n",
               "force_error_n", "air_speed_mps", "longitudinal_acc_mps2", "lateral_acc_mps2")
AERO = HEADER + [("loader", "u1")] + [(n, "f8") for n in AERO_FIELDS]
TYPES = {"/chassis_state": "aero_rig_msgs/msg/ChassisState", "/corner_state": "aero_rig_msgs/msg/CornerState",
         "/post_state": "aero_rig_msgs/msg/PostState", "/aero_load": "aero_rig_msgs/msg/AeroLoad"}
STATE_FROM_CAR = {"sprung_disp_m": "sprung_disp_m", "sprung_vel_mps": "sprung_vel_mps",
                  "sprung_acc_mps2": "sprung_acc_mps2", "unsprung_disp_m": "unsprung_disp_m",
                  "unsprung_vel_mps": "unsprung_vel_mps", "unsprung_acc_mps2": "unsprung_acc_mps2",
                  "suspension_compression_m": "suspension_compression_m", "tire_compression_m": "tire_compression_m",
                  "tire_load_change_n": "tire_load_change_N", "tire_load_n": "tire_load_N"}


def config_of(name: str) -> tuple[CarParams, VehicleConfig]:
    params = CarParams.named(name)
    return params, VehicleConfig.from_car_params(params, name)


@dataclass
class Run:
    """One lockstep run: the topics as bagio returns them, and the drive."""

    arrays: dict[str, np.ndarray]
    road_m: np.ndarray            # (n, 4), PostState k displacement
    road_vel_mps: np.ndarray
    dt_s: float
    config: VehicleConfig         # the parameters' car (before ``with_aero``)
    aero_model: str


def lockstep_run(config: VehicleConfig, road_m: np.ndarray, dt_s: float, *, road_vel_mps: np.ndarray | None = None,
                 aero_model: str = "transient", speed_mps: np.ndarray | None = None,
                 hold_from: int | None = None, nonlinear: bool = False) -> Run:
    """Step the plant and the three loaders (none for ``aero_model`` none) as the lockstep graph does.

    The car is ``config.with_aero(aero_model)``, as every node builds it (nodes/vehicle_params.py);
    ``nonlinear``: the plant steps ``NonlinearCar`` (its file's own parts), as ``nonlinear:=true``.
    The tick loop keeps the streaming objects' values (the car's outputs, the loaders' parts);
    the topics' arrays are filled from them column by column afterwards.
    """
    road = np.asarray(road_m, float)
    n = road.shape[0]
    rvel = np.zeros_like(road) if road_vel_mps is None else np.asarray(road_vel_mps, float)
    rig_config = config.with_aero(aero_model)
    plant = NonlinearCar(rig_config, dt_s) if nonlinear else DiscreteCar(rig_config, dt_s)
    models = [LoaderModel(j, rig_config, dt_s) for j in range(3)] if aero_model != "none" else []
    speed = np.full(n + 1, config.air_speed_mps) if speed_mps is None else np.asarray(speed_mps, float)
    car = np.empty((n + 1, plant.output_vector.size + 4))       # the car at t_k, then its total tyre loads
    loads = np.empty((n + 1, len(models), len(LoaderLoad._fields)))
    applied = np.zeros(3)
    for k in range(n + 1):
        state = plant.current
        car[k, :-4], car[k, -4:] = plant.output_vector, state.tire_load_N
        for j, ld in enumerate(models):
            loads[k, j] = ld.step_state(state, float(speed[k]))
            applied[j] = loads[k, j, -1]                           # applied_change_N
        if k < n:
            plant.step(road[k], applied, rvel[k])
    arrays = {"/chassis_state": _chassis_rows(car, rig_config, config.trim_ride_height_m),
              "/corner_state": _corner_rows(car, rig_config, road).reshape(-1),
              "/post_state": _post_rows(road, rvel, hold_from).reshape(-1)}
    if models:
        arrays["/aero_load"] = _aero_rows(loads, speed).reshape(-1)
    for topic, arr in arrays.items():
        ticks = np.arange(arr.size) // (arr.size // (n + (0 if topic == "/post_state" else 1)))
        arr["seq"], arr["stamp_ns"] = ticks, T0_NS + ticks * int(round(dt_s * NS))
        arr["log_time_ns"] = arr["stamp_ns"] + 40_000 + 1000 * list(TYPES).index(topic)
    return Run(arrays, road, rvel, dt_s, config, aero_model)


def _columns(config: VehicleConfig) -> dict[str, int]:
    return {label: i for i, label in enumerate(output_labels(config))}


def _chassis_rows(car: np.ndarray, config: VehicleConfig, trim_rh: np.ndarray) -> np.ndarray:
    col, out = _columns(config), np.zeros(car.shape[0], CHASSIS)
    for field, label in zip(CHASSIS_FIELDS, BODY_DOF + BODY_VEL + BODY_ACC):
        out[field] = car[:, col[label]]
    for a, axle in enumerate(config.axle_names):
        out[f"{axle}_ride_height_m"] = trim_rh[a] + car[:, col[f"ride_height_change_m[{axle}]"]]
    return out


def _corner_rows(car: np.ndarray, config: VehicleConfig, road: np.ndarray) -> np.ndarray:
    """(n + 1, 4): CornerState k per corner; the road held over the tick that ended at t_k."""
    col, out = _columns(config), np.zeros((car.shape[0], 4), CORNER)
    out["corner"] = np.arange(4)
    out["road_disp_m"][1:] = road
    for c, name in enumerate(config.corner_names):
        for field, quantity in STATE_FROM_CAR.items():
            out[field][:, c] = car[:, -4 + c] if field == "tire_load_n" else car[:, col[f"{quantity}[{name}]"]]
    return out


def _post_rows(road: np.ndarray, rvel: np.ndarray, hold_from: int | None) -> np.ndarray:
    out = np.zeros(road.shape, POST)
    out["corner"] = np.arange(4)
    out["mode"] = (np.arange(road.shape[0]) >= hold_from)[:, None] if hold_from is not None else 0
    out["displacement_m"], out["velocity_mps"], out["command_m"] = road, rvel, road
    return out


def _aero_rows(loads: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """(n + 1, 3): AeroLoad k per loader from the loaders' parts (``LoaderLoad`` fields)."""
    part = {name: loads[..., i] for i, name in enumerate(LoaderLoad._fields)}
    out = np.zeros(loads.shape[:2], AERO)
    out["loader"] = part["loader"]
    for field, name in (("steady_force_n", "steady_N"), ("circulatory_force_n", "circulatory_N"),
                        ("added_mass_force_n", "added_mass_N"), ("unsteady_velocity_force_n", "unsteady_velocity_N"),
                        ("inertial_force_n", "inertial_N"), ("demand_force_n", "demand_N"),
                        ("delivered_force_n", "delivered_N"), ("force_error_n", "force_error_N")):
        out[field] = part[name]
    out["total_force_n"] = part["delivered_N"] + part["added_mass_N"]
    out["air_speed_mps"] = speed[:, None]
    return out


# ---- drives ------------------------------------------------------------------------------------------
def log_sweep(dt_s: float, amplitude_m: float, f0_hz: float, f1_hz: float, duration_s: float, *,
              rest_s: float = 1.0, tail_s: float = 3.0) -> tuple[np.ndarray, np.ndarray]:
    """(displacement, velocity) of a log sine sweep from rest to rest, faded in and out over a cycle.

    The fades keep the displacement and velocity continuous (a post cannot jump).
    """
    t = np.arange(int(round((rest_s + duration_s + tail_s) / dt_s))) * dt_s - rest_s
    inside = (t >= 0) & (t <= duration_s)
    k = duration_s / np.log(f1_hz / f0_hz)
    phase = 2 * np.pi * f0_hz * k * (np.exp(np.clip(t, 0, duration_s) / k) - 1.0)
    freq = f0_hz * np.exp(np.clip(t, 0, duration_s) / k)
    fade_in, fade_out = 1.0 / f0_hz, 1.0 / f1_hz * 4
    env = np.clip(t / fade_in, 0, 1) * np.clip((duration_s - t) / fade_out, 0, 1)
    env = np.where(inside, 0.5 - 0.5 * np.cos(np.pi * env), 0.0)
    denv = np.gradient(env, dt_s)
    x = amplitude_m * env * np.sin(phase)
    v = amplitude_m * (denv * np.sin(phase) + env * 2 * np.pi * freq * np.cos(phase))
    return np.where(inside, x, 0.0), np.where(inside, v, 0.0)


def mode_drive(mode_signs, x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = np.asarray(mode_signs, float)
    return x[:, None] * s, v[:, None] * s


# ---- a real bag --------------------------------------------------------------------------------------
def write_car_bag(path, run: Run, *, params: CarParams | None = None, summary: str | None = "passed",
                  chunk_size_bytes: int = 256 * 1024, drop: tuple[str, int] | None = None) -> None:
    """The run as the logger records it (rosbag2 MCAP via bagio), with its run summary and params."""
    from aero_rig_nodes.bagio import BagWriter, rig_typestore
    from aero_rig_nodes.bagio.encode import encode_rows
    from aero_rig_nodes.run import SUMMARY_KEY, RunSummary, decide

    store = rig_typestore()
    topics = {t: TYPES[t] for t in run.arrays}
    n = run.road_m.shape[0]
    with BagWriter(path, topics=topics, chunk_size_bytes=chunk_size_bytes, compression="zstd") as bag:
        if summary == "passed":
            counts = {t: len(a) - (1 if drop and drop[0] == t else 0) for t, a in run.arrays.items()}
            summary = decide(RunSummary(run_id=0, rig="seven_post", ticks_planned=n, ticks_completed=n,
                                        test=f"7-post rig, aero {run.aero_model}, lockstep, {1 / run.dt_s:g} Hz: sweep",
                                        recorded=counts,
                                        models={"/car_plant": {"nonlinear": False}})).to_json()   # DiscreteCar
        if summary is not None:
            bag.set_custom_data(SUMMARY_KEY, summary)
        if params is not None:
            import tempfile
            from pathlib import Path
            with tempfile.TemporaryDirectory() as tmp:
                params.to_yaml(Path(tmp) / "p.yaml")
                bag.set_custom_data("aero_rig.params", (Path(tmp) / "p.yaml").read_text())
        raw = {t: encode_rows(store, TYPES[t], a) for t, a in run.arrays.items()}   # as the nodes send them
        rows = sorted(((int(a["log_time_ns"][i]), t, i) for t, a in run.arrays.items() for i in range(len(a))))
        for log_ns, topic, i in rows:
            if drop is not None and (topic, i) == drop:
                continue
            bag.write_raw(topic, log_ns, raw[topic][i])
