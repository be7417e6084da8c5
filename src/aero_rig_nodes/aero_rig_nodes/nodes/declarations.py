"""Every rig node's parameters, declared as data: names, defaults, descriptions, units, ranges.

One room for them so that what a params file may hold (``registry``) is known without
importing the nodes, and each node module takes its own table from here (``PARAMS``).
Nothing here runs ROS; a node declares its table at construction (``rig_node.declare``).
"""
from __future__ import annotations

from aero_rig_nodes.bagio.constants import DEFAULT_CHUNK_SIZE
from aero_rig_nodes.nodes.common import (
    TICK_PUBLISH_DEPTH, TOPIC_AERO_LOAD, TOPIC_CHASSIS_STATE, TOPIC_CORNER_STATE, TOPIC_POST_STATE, TOPIC_RIG_EVENTS,
    ParamSpec,
)
from aero_rig_nodes.physics.vehicle.config import AERO_MODELS
from aero_rig_nodes.physics.rigtest import TEST_PARAMETERS

__all__ = ["RIGS", "RIG_PARAMS", "TEST_PARAMS", "ROAD_POST_PARAMS", "PLANT_PARAMS", "CAR_PLANT_PARAMS",
           "LOADER_PARAMS", "AERO_LOAD_PARAMS", "DEFAULT_TOPICS", "BAG_LOGGER_PARAMS", "NODE_PARAMS"]

RIGS = ("quarter_car", "seven_post")
# Every rig node: which rig it is part of, and how much aero the run has.
RIG_PARAMS = (
    ParamSpec("rig", "quarter_car", "quarter_car (one corner, quarter_car.* and wing.*) | seven_post (car.*)"),
    ParamSpec("aero_model", "transient", "aero of the run: " + " | ".join(AERO_MODELS)),
)

# ---- the test every post and loader runs (physics.rigtest) ---------------------------------
TEST_PARAMS = tuple(ParamSpec(t.name, t.default, t.description, t.unit, t.low, t.high) for t in TEST_PARAMETERS)

# ---- a wheel post ----------------------------------------------------------------------------
# Every tick writer's history (posts, plant, loaders): what a stalled recorder can still get.
HISTORY_DEPTH = ParamSpec("history_depth", TICK_PUBLISH_DEPTH, "ticks each tick topic's writer keeps for a late "
                          "reader (the recorder): one further behind loses the oldest, which the recorder counts "
                          "and the verdict names", "", 10, 100000)
ROAD_POST_PARAMS = RIG_PARAMS[:1] + TEST_PARAMS + (
    ParamSpec("timing", "lockstep", "lockstep (data-driven, deterministic) | realtime (wall clock)"),
    ParamSpec("rate_hz", 1000.0, "post sample rate", "Hz", 1.0, 20000.0),
    ParamSpec("corner", 0, "corner id: 0 FL, 1 FR, 2 RL, 3 RR", "", 0, 3),
    ParamSpec("stroke_limit_m", 0.1, "actuator end stop (+/-)", "m", 1e-6, 1.0),
    ParamSpec("velocity_limit_mps", 1.0, "actuator velocity limit (below the velocity interlock: the servo "
              "limits, the interlock catches a fault)", "m/s", 1e-6, 100.0),
    ParamSpec("acceleration_limit_mps2", 500.0, "actuator acceleration limit", "m/s^2", 1e-6, 1e5),
    ParamSpec("servo_time_constant_s", 0.0, "first-order servo lag (0: ideal)", "s", 0.0, 10.0),
    ParamSpec("interlock_stroke_m", 0.08, "interlock: |post displacement| trip level", "m", 0.0, 1.0),
    ParamSpec("interlock_velocity_mps", 1.5, "interlock: |post velocity| trip level", "m/s", 0.0, 100.0),
    ParamSpec("window_ticks", 32, "lockstep lead over the plant (more than the plant's progress_every_ticks, "
              "less than its queue_depth)", "", 1, 100000),
    ParamSpec("wait_for_nodes", ["quarter_car_plant"], "nodes that must subscribe to post_state first"),
    # Longer than the plant's (2 s): a post waits on the plant, which waits on the loaders, so a
    # silent loader is named by the plant before the posts name the plant it holds up.
    ParamSpec("input_timeout_s", 3.0, "wall time waiting for the plant before an input_timeout fault (longer "
              "than the plant's, which names a silent loader first)", "s", 0.01, 3600.0),
    HISTORY_DEPTH,
)

# ---- the car plant ---------------------------------------------------------------------------
PLANT_PARAMS = (
    ParamSpec("timing", "lockstep", "lockstep (data-driven, deterministic) | realtime (wall clock)"),
    ParamSpec("rate_hz", 1000.0, "tick rate", "Hz", 1.0, 20000.0),
    ParamSpec("aero_enabled", True, "wait for and apply the aero loaders' forces (false: aero_model none)"),
    ParamSpec("nonlinear", False, "step the car with its nonlinear corner forces (car.nonlinear.*)"),
    ParamSpec("car_effects_file", "", "seven_post truth mode: a car_effects YAML of effects at named corners and "
              "car terms the car has beyond car.* (physics.effects.placed; empty: none)"),
    ParamSpec("wait_for_nodes", ["aero_load"], "nodes that must subscribe to chassis_state before tick 0"),
    ParamSpec("wait_for_corner_readers", [""], "nodes that must subscribe to corner_state before tick 0 (the recorder)"),
    ParamSpec("input_timeout_s", 2.0, "wall time without an awaited input before a fault event", "s", 0.01, 3600.0),
    ParamSpec("clock_every_ticks", 10, "publish /clock every N ticks (0: never)", "", 0, 1000000),
    ParamSpec("progress_every_ticks", 8, "publish plant_progress every N ticks (and the last tick within 50 ms)",
              "", 1, 100000),
    ParamSpec("queue_depth", 64, "input window per topic: ticks a post may run ahead of the plant", "", 2, 100000),
    ParamSpec("max_road_disp_m", 0.5, "reject post displacement beyond +/- this", "m", 0.0, 10.0),
    ParamSpec("max_aero_force_n", 1e5, "reject aero force beyond +/- this", "N", 0.0, 1e9),
    ParamSpec("max_air_speed_mps", 150.0, "reject an AeroLoad whose air speed is beyond this", "m/s", 0.0, 1e3),
    ParamSpec("suspension_travel_limit_m", 0.1, "interlock: |suspension compression| limit, per corner", "m",
              0.0, 10.0),
    ParamSpec("trip_on_lift_off", True, "interlock: trip when a total tyre load < 0"),
    ParamSpec("min_ride_height_m", -1.0, "interlock: a ride height below this is a plank strike (< 0: off)", "m",
              -1.0, 1.0),
    HISTORY_DEPTH,
)
CAR_PLANT_PARAMS = RIG_PARAMS + PLANT_PARAMS

# ---- an aero loader ------------------------------------------------------------------------
LOADER_PARAMS = (
    ParamSpec("rate_hz", 1000.0, "tick rate (must equal the plant's)", "Hz", 1.0, 20000.0),
    ParamSpec("loader", 0, "loader id: 0 front-left, 1 front-right, 2 rear", "", 0, 2),
    ParamSpec("discretisation", "tustin", "tustin | zoh"),
    ParamSpec("prewarp_hz", 0.0, "Tustin pre-warp frequency (0: none)", "Hz", 0.0, 10000.0),
    ParamSpec("accuracy_f_max_hz", 30.0, "refuse a rate whose filter error up to here exceeds the limits", "Hz",
              0.1, 10000.0),
    ParamSpec("accuracy_max_db", 0.1, "max filter magnitude error up to accuracy_f_max_hz", "dB", 1e-6, 20.0),
    ParamSpec("accuracy_max_deg", 1.0, "max filter phase error up to accuracy_f_max_hz", "deg", 1e-6, 90.0),
    ParamSpec("wait_for_nodes", ["quarter_car_plant"], "nodes that must subscribe to aero_load first"),
    ParamSpec("load_gain", 1.0, "loader gain: scale on the aero load's variation about trim (1: the model, "
              "0: trim load only); changeable while running", "", 0.0, 2.0),
    ParamSpec("aero_force_limit_n", 5000.0, "interlock: |demanded force| limit", "N", 0.0, 1e7),
    ParamSpec("max_heave_vel_mps", 20.0, "reject body velocities beyond +/- this (m/s, rad/s)", "m/s", 0.0, 1000.0),
    ParamSpec("max_heave_acc_mps2", 1e4, "reject body accelerations beyond +/- this (1000 g; rad/s^2)", "m/s^2",
              0.0, 1e7),
    HISTORY_DEPTH,
)
AERO_LOAD_PARAMS = RIG_PARAMS + TEST_PARAMS + LOADER_PARAMS

# ---- the recorder ----------------------------------------------------------------------------
DEFAULT_TOPICS = [TOPIC_POST_STATE, TOPIC_CHASSIS_STATE, TOPIC_CORNER_STATE, TOPIC_AERO_LOAD, TOPIC_RIG_EVENTS,
                  "/clock"]
BAG_LOGGER_PARAMS = (
    ParamSpec("output_dir", "", "bag folder to create (must not exist); empty: "
              "bags/rig_<YYYY_MM_DD-HH_MM_SS> under the working directory"),
    ParamSpec("topics", DEFAULT_TOPICS, "topics to record; relative names resolve in the node's namespace"),
    ParamSpec("compression", "zstd", "MCAP chunk compression: none | zstd"),
    ParamSpec("chunk_size_bytes", DEFAULT_CHUNK_SIZE, "records per MCAP chunk before it is written "
              "(bounds the loss after SIGKILL)", "B", 4096, 64 * 1024 * 1024),
    ParamSpec("flush_period_s", 0.5, "write the pending chunk at least this often "
              "(bounds the loss after SIGKILL in time)", "s", 0.05, 60.0),
    ParamSpec("queue_depth", 10000, "subscription queue depth (reliable, keep last; ~3 s at 1 kHz lockstep)", "", 1, 100000),
    ParamSpec("discovery_period_s", 0.5, "graph poll period for topics whose type is not known yet",
              "s", 0.05, 10.0),
    ParamSpec("fsync", False, "fsync the file after each chunk (survives power loss, costs I/O)"),
    ParamSpec("params_file", "", "the run's params file, stored in the bag's metadata (custom_data "
              "aero_rig.params) so the analysis has the car the run had"),
    ParamSpec("timing", "lockstep", "the run's timing, for telling strays: in lockstep no tick lies beyond the "
              "plan; in realtime the plant ticks on past it until the stop reaches it"),
)

# Executable -> its table (the quarter-car plant is the car plant's configuration).
NODE_PARAMS = {"road_post": ROAD_POST_PARAMS, "car_plant": CAR_PLANT_PARAMS, "aero_load": AERO_LOAD_PARAMS,
               "bag_logger": BAG_LOGGER_PARAMS}
