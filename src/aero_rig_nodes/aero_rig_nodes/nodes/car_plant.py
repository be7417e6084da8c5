"""car_plant: the car on the rig, stepped from its posts' and loaders' inputs.

One node for both rigs (parameter ``rig``): ``quarter_car`` (one corner, heave only, the
paper's car from ``quarter_car.*``/``wing.*``; optional truth mode ``effects.*``) and
``seven_post`` (the full car from ``car.*``: four corners, heave/pitch/roll, three
loaders). The model is the physics core's ``vehicle.DiscreteCar`` (exact ZOH of the
linear car; ``nonlinear:=true`` steps ``vehicle.NonlinearCar``, the car's damper curves,
bump stops and tyre lift-off held per sub-step); this node wires it to topics, times it
and guards it.

Tick semantics (lockstep): ChassisState k and CornerState k (one per corner) are the car
at t_k = k dt. The node publishes tick 0 (the car at rest) once its peers listen (and,
with ``wait_for_start``, on the supervisor's RUN); then for every k >= 1 it waits for
PostState k-1 of every corner and, with aero, AeroLoad k-1 of every loader (their answer
to ChassisState k-1), holds them over [t_(k-1), t_k) and publishes tick k. So the aero
force over a tick comes from the body's state at its start: the graph's one-sample loop
delay (``physics.vehicle.loop`` computes exactly this loop).

The wings' apparent mass is in the car's mass matrix (an added-mass force from the
acceleration would be an algebraic loop); the loaders' ``delivered_force_n`` is applied
as a change from the trim load (the static equilibrium already carries it).

Inputs are checked before they fill a tick: a message of another run, corner or loader,
or with a seq outside the plant's input window, is rejected and reported, never stored
(in real time the window slides to the newest tick instead: the plant holds the newest input).
Waiting longer than ``input_timeout_s`` is an ``input_timeout`` fault naming the topic,
the tick and the publisher; a silence the plant caused itself is not.

Interlocks: suspension travel and tyre lift-off per corner, and the floor: a ride height
below ``min_ride_height_m`` is a plank strike (TRIP, posts to HOLD).

Run-time changes (``ros2 param set``): the springs, anti-roll bars and dampers
(``RUNTIME_CAR_KEYS``; not in truth mode; the damper's high-speed slopes and knees only with
``nonlinear:=true``, the linear car refuses them with the reason). The core validates the new car; the plant builds
its model and swaps it in before the next tick it computes: the state (deviations from trim)
carries over, the interval that ends at tick k is the new car's, and a
``parameter_changed`` event (INFO, stamped t_(k-1), value = the new value) says so in the
run's record. Assumption: the trim (ride heights, loads) is the car's as set up, not re-solved
for the new spring, as on a rig where the perch is re-set after a spring change.
"""
from __future__ import annotations

import sys
import time

import numpy as np
from aero_rig_msgs.msg import AeroLoad, ChassisState, CornerState, PostState, RigEvent
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock

from aero_rig_nodes.nodes import declarations
from aero_rig_nodes.nodes.common import (
    TICK_INPUT_QOS, TOPIC_AERO_LOAD, TOPIC_CHASSIS_STATE, TOPIC_CORNER_STATE,
    TOPIC_PLANT_PROGRESS, TOPIC_POST_STATE, TOPIC_RIG_EVENTS,
)
from aero_rig_nodes.nodes.conversions import AERO, POST, encode_car_corner, encode_chassis, tick_time, view_time
from aero_rig_nodes.nodes.gate import Gates, OutputGate
from aero_rig_nodes.nodes.lifecycle import run_node
from aero_rig_nodes.nodes.rig_layout import role_names
from aero_rig_nodes.nodes.rig_node import RigNode
from aero_rig_nodes.nodes.safety import EVENT_QOS_DEPTH, InputGuard, Interlock
from aero_rig_nodes.nodes.timing import TickBuffer
from aero_rig_nodes.nodes.vehicle_params import RUNTIME_CAR_KEYS, declare_vehicle
from aero_rig_nodes.physics.errors import ParameterError

PLANT_PARAMS, PARAMS = declarations.PLANT_PARAMS, declarations.CAR_PLANT_PARAMS
# Damper keys only the nonlinear car reads (the linear one uses the low-speed slopes).
NONLINEAR_ONLY = ("high_speed_Nspm", "knee_mps")


class CarPlant(RigNode):
    PARAMS = PARAMS

    def __init__(self, node_name: str = "car_plant", **node_kwargs) -> None:
        super().__init__(node_name, **node_kwargs)
        p = self.settings
        if p["timing"] not in ("lockstep", "realtime"):
            raise ValueError(f"parameter timing = {p['timing']!r}: must be 'lockstep' or 'realtime'")
        self.dt_ns = round(1e9 / p["rate_hz"])
        self.realtime = p["timing"] == "realtime"
        self.aero = bool(p["aero_enabled"])
        self.vehicle = declare_vehicle(self, aero=self.aero, effects=True)
        self.model = self.vehicle.plant(self.dt_ns * 1e-9, nonlinear=p["nonlinear"])
        cfg = self.vehicle.config
        self.n_corners, self.n_loaders = cfg.n_corners, len(cfg.loader_names) if self.aero else 0
        self.trim_load_N = self.vehicle.loader_trim_N(self.dt_ns * 1e-9) if self.aero else np.zeros(0)
        self.trim_ride_height_m = self.vehicle.trim_ride_height_m

        depth = p["queue_depth"]
        self.pub_chassis = self.create_publisher(ChassisState, TOPIC_CHASSIS_STATE, int(p["history_depth"]))
        self.pub_corner = self.create_publisher(CornerState, TOPIC_CORNER_STATE, int(p["history_depth"]))
        self.pub_clock = self.create_publisher(Clock, "/clock", 10)
        self.pub_progress = self.create_publisher(ChassisState, TOPIC_PLANT_PROGRESS, int(p["history_depth"]))
        self._progress_sent, self._last_chassis = -1, b""
        self.create_timer(0.05, self._progress_catch_up)
        self.posts = [TickBuffer(depth) for _ in range(self.n_corners)]
        self.loads = [TickBuffer(depth) for _ in range(self.n_loaders)]
        self.post_guard = InputGuard(TOPIC_POST_STATE, ("displacement_m", "velocity_mps"),
                                     {"displacement_m": p["max_road_disp_m"]})
        self.aero_guard = InputGuard(TOPIC_AERO_LOAD, ("delivered_force_n", "air_speed_mps"),
                                     {"delivered_force_n": p["max_aero_force_n"],
                                      "air_speed_mps": p["max_air_speed_mps"]})
        self.create_subscription(PostState, TOPIC_POST_STATE, self._on_post, TICK_INPUT_QOS, raw=True)
        if self.aero:
            self.create_subscription(AeroLoad, TOPIC_AERO_LOAD, self._on_aero, TICK_INPUT_QOS, raw=True)
        self.create_subscription(RigEvent, TOPIC_RIG_EVENTS, self._on_event, QoSProfile(depth=EVENT_QOS_DEPTH))
        self.completed_posts: set[str] = set()
        self.profile_complete = False
        self.interlocks = self._interlocks(p)
        waits = list(p["wait_for_nodes"]) if self.aero else [n for n in p["wait_for_nodes"]
                                                            if not n.startswith("aero_load")]
        recorders = list(p["wait_for_corner_readers"])  # they read corner_state and /clock too
        self.gate = Gates(OutputGate(self, self.pub_chassis, waits), OutputGate(self, self.pub_corner, recorders),
                          OutputGate(self, self.pub_clock, [n for n in recorders if n == "bag_logger"]))
        self.k = 0                       # next tick to publish
        self.tick_target: tuple[int, object] | None = None  # (k, Future) for in-process runs
        self.held_road_m = np.zeros(self.n_corners)     # last valid inputs (a rejected value holds these)
        self.held_road_vel_mps = np.zeros(self.n_corners)
        self.held_force_n = np.zeros(self.n_loaders)
        self._road, self._road_vel = np.zeros(self.n_corners), np.zeros(self.n_corners)
        self._force = np.zeros(len(cfg.loader_names))  # without aero the model's loader inputs stay 0
        self.last_road_m = np.zeros(self.n_corners)
        self.stale_inputs = 0
        self._progress_wall = time.monotonic()
        self._timeout_reported = False
        self._last_seqs = (np.full(self.n_corners, -1), np.full(self.n_loaders, -1))
        self._pending_model: tuple | None = None   # (vehicle, model, [(name, new, old)]) for the next tick
        if p["timing"] == "lockstep":
            self.create_timer(0.02, self._start_when_ready)
        self.create_timer(max(0.05, p["input_timeout_s"] / 4), self._watchdog)

    def _interlocks(self, p) -> list[tuple[str, int, Interlock]]:
        """(car field, index, interlock): per corner, and the floor per axle."""
        out = []
        for i, name in enumerate(self.vehicle.config.corner_names):
            out.append(("suspension_compression_m", i, Interlock(
                "suspension_travel", f"suspension compression {name} [m]", p["suspension_travel_limit_m"])))
            if p["trip_on_lift_off"]:
                out.append(("tire_load_N", i, Interlock("tire_lift_off", f"total tyre load {name} [N]", 0.0,
                                                        lower_bound=True)))
        if p["min_ride_height_m"] >= 0:
            for j, axle in enumerate(self.vehicle.config.axle_names):
                out.append(("ride_height_m", j, Interlock("plank_strike", f"{axle} ride height [m]",
                                                          p["min_ride_height_m"], lower_bound=True)))
        return out

    # -- inputs ---------------------------------------------------------------------
    # A rejected value still fills its tick, with the last valid value held, so lockstep
    # goes on and nothing non-finite or out of range reaches the model. A message that
    # cannot belong to this run's next ticks fills nothing.
    def _on_post(self, raw: bytes) -> None:
        msg = POST.decode(raw)
        i = msg.corner
        if not self._admitted(msg, i, self.n_corners, self.posts, self.post_guard, "post_state", "corner"):
            return
        if self.post_guard.accept(msg, self.events, lambda: view_time(msg)):
            self.held_road_m[i], self.held_road_vel_mps[i] = msg.displacement_m, msg.velocity_mps
        self.posts[i].put(msg.seq, (self.held_road_m[i], self.held_road_vel_mps[i]))
        self._advance()

    def _on_aero(self, raw: bytes) -> None:
        msg = AERO.decode(raw)
        j = msg.loader
        if not self._admitted(msg, j, self.n_loaders, self.loads, self.aero_guard, "aero_load", "loader"):
            return
        if self.aero_guard.accept(msg, self.events, lambda: view_time(msg)):
            self.held_force_n[j] = msg.delivered_force_n - self.trim_load_N[j]
        self.loads[j].put(msg.seq, self.held_force_n[j])
        self._advance()

    def _admitted(self, msg, i: int, count: int, buffers, guard, topic: str, kind: str) -> bool:
        """Whether a tick input of this run may fill tick ``msg.seq`` of its corner or loader ``i``:
        not one this car does not have, not a tick outside the input window; a refusal is reported."""
        if not self.run.mine(msg.run_id):
            return False
        if i >= count:
            guard.reject(f"{topic} of {kind} {i} (this car has {count})", msg.seq, self.events,
                         lambda: view_time(msg))
            return False
        if self.realtime:
            buffers[i].make_room(msg.seq)
        refused = buffers[i].refusal(msg.seq)
        if refused:
            guard.reject(f"{topic} {kind} {i}: {refused}", msg.seq, self.events, lambda: view_time(msg))
            return False
        return True

    def _on_event(self, msg: RigEvent) -> None:
        if msg.run_id == self.run.run_id and msg.code == "profile_complete":
            self.completed_posts.add(msg.source)
            # No more posts will come once every post finished: stop the input watchdog.
            self.profile_complete = len(self.completed_posts) >= self.n_corners

    # -- lockstep -------------------------------------------------------------------
    def _start_when_ready(self) -> None:
        if self.k == 0 and self.run.started and self.gate.ready():
            self._publish(self.model.current, self._road)
            self._advance()

    def _ready(self, k: int) -> bool:
        return all(b.has(k) for b in self.posts) and all(b.has(k) for b in self.loads)

    def _advance(self) -> None:
        """Compute every tick whose inputs are all here (lockstep)."""
        if self.settings["timing"] != "lockstep" or self.k == 0:
            return
        while self._ready(self.k - 1):
            k = self.k - 1  # inputs of the tick that ends at self.k
            for i, buf in enumerate(self.posts):
                self._road[i], self._road_vel[i] = buf.pop(k)
            for j, buf in enumerate(self.loads):
                self._force[j] = buf.pop(k)
            self._step()

    def _step(self) -> None:
        if self._pending_model is not None:
            self._swap_model()
        car = self.model.step(self._road, self._force, self._road_vel)
        self.last_road_m[:] = self._road
        self._publish(car, self._road)

    # -- run-time parameters ----------------------------------------------------------
    def runtime_parameters(self) -> frozenset[str]:
        return frozenset() if self.vehicle.effects else frozenset(RUNTIME_CAR_KEYS[self.vehicle.rig])

    def apply_runtime_parameters(self, params) -> str | None:
        vehicle, _, taken = self._pending_model or (self.vehicle, None, [])
        changes = list(taken)
        try:
            for param in params:
                if not self.settings["nonlinear"] and param.name.endswith(NONLINEAR_ONLY):
                    # The linear car's damper is the low-speed slopes' mean: taking this would be ignoring it.
                    return (f"{param.name} has no effect on the linear car (nonlinear:=false), whose dampers are "
                            "their low-speed slopes: change those, or run nonlinear:=true")
                old = vehicle.value(param.name)
                vehicle = vehicle.changed(param.name, float(param.value))
                changes.append((param.name, float(param.value), old))
            model = vehicle.plant(self.dt_ns * 1e-9, nonlinear=self.settings["nonlinear"])
        except (ParameterError, ValueError) as err:
            return str(err)
        if changes:
            self._pending_model = (vehicle, model, changes)
        return None

    def _swap_model(self) -> None:
        """The accepted change, from tick k-1 on: the interval that ends at tick k = ``self.k``."""
        vehicle, model, changes = self._pending_model
        self._pending_model = None
        model.reset(self.model.state)
        self.vehicle, self.model = vehicle, model
        start = max(self.k - 1, 0)
        for name, new, old in changes:
            self.events.publish(RigEvent.SEVERITY_INFO, "parameter_changed",
                                f"{name} = {new:g} (was {old:g}) from tick {start}",
                                stamp=tick_time(start, self.dt_ns), value=new)

    def model_description(self) -> dict:
        return {"rig": self.vehicle.rig, "aero_model": self.vehicle.aero_model,
                "nonlinear": bool(self.settings["nonlinear"]), "rate_hz": float(self.settings["rate_hz"])}

    def _publish(self, car, road_m) -> None:
        k, run_id = self.k, self.run.run_id
        if k == 0:
            self.announce_model()
        self._progress_wall = time.monotonic()  # the watchdog measures from the last tick out
        self._timeout_reported = False
        chassis = self._last_chassis = encode_chassis(k, self.dt_ns, run_id, car, self.trim_ride_height_m)
        self.pub_chassis.publish(chassis)
        if k % self.settings["progress_every_ticks"] == 0:
            self.pub_progress.publish(chassis)
            self._progress_sent = k
        aero_n = getattr(self.model, "aero_extra_N", 0.0) + (self._force[0] if self.n_corners == 1 and
                                                              self.n_loaders else 0.0)
        for i in range(self.n_corners):
            self.pub_corner.publish(encode_car_corner(k, self.dt_ns, run_id, i, road_m[i], car, aero_n))
        every = self.settings["clock_every_ticks"]
        if every and k % every == 0:
            self.pub_clock.publish(Clock(clock=tick_time(k, self.dt_ns)))
        self._check_interlocks(car, k)
        self.k += 1
        if self.tick_target is not None and self.k >= self.tick_target[0]:
            self.tick_target[1].set_result(self.k)
            self.tick_target = None

    def _progress_catch_up(self) -> None:
        """The latest tick on plant_progress if it was not sent there (the run's last ticks)."""
        if self.k - 1 > self._progress_sent:
            self.pub_progress.publish(self._last_chassis)
            self._progress_sent = self.k - 1

    def _check_interlocks(self, car, k: int) -> None:
        for field, i, lock in self.interlocks:
            value = (self.trim_ride_height_m[i] + car.ride_height_change_m[i] if field == "ride_height_m"
                     else getattr(car, field)[i])
            lock.check(float(value), self.events, lambda: tick_time(k, self.dt_ns))

    def published(self) -> dict[str, int]:
        return {TOPIC_CHASSIS_STATE: self.k, TOPIC_CORNER_STATE: self.k * self.n_corners}

    # -- real time ------------------------------------------------------------------
    def realtime_tick(self) -> None:
        """One wall-clock tick: newest valid inputs, held if nothing new (counted stale)."""
        if not self.run.started or self.run.stopped:
            return
        last_post, last_load = self._last_seqs
        stale = False
        for i, buf in enumerate(self.posts):
            seq = buf.latest_seq
            stale |= seq == last_post[i]
            if buf.has(seq):
                self._road[i], self._road_vel[i] = buf.pop(seq)
            buf.discard_before(seq)
            last_post[i] = seq
        for j, buf in enumerate(self.loads):
            seq = buf.latest_seq
            stale |= seq == last_load[j]
            if buf.has(seq):
                self._force[j] = buf.pop(seq)
            buf.discard_before(seq)
            last_load[j] = seq
        self.stale_inputs += int(stale)
        self._step()

    # -- supervision ----------------------------------------------------------------
    def _watchdog(self) -> None:
        if self.settings["timing"] != "lockstep" or self._timeout_reported or self.profile_complete:
            return
        if self.run.stopped or (self.k == 0 and not self.run.started):
            return
        # Measured from the last tick out, or from the end of the plant's own stall.
        waited = time.monotonic() - max(self._progress_wall, self.run.stall_ended_at)
        if waited < self.settings["input_timeout_s"]:
            return
        self._timeout_reported = True
        if self.k == 0:  # still starting: peers are slow to come up, nothing is wrong yet
            self.events.publish(RigEvent.SEVERITY_WARN, "waiting_for_peers",
                                f"tick 0 waiting {waited:.1f} s for subscribers {self.gate.missing()} "
                                f"on {TOPIC_CHASSIS_STATE}", stamp=tick_time(0, self.dt_ns))
            return
        self.events.publish(RigEvent.SEVERITY_FAULT, "input_timeout",
                            f"tick {self.k} waiting {waited:.1f} s for {self._missing_inputs()}",
                            stamp=tick_time(self.k, self.dt_ns),
                            value=waited, limit=self.settings["input_timeout_s"])

    def _missing_inputs(self) -> str:
        """'post_state seq 41 of corner RL from /road_post_rl and ...': what tick k waits for, and from whom."""
        k, cfg = self.k - 1, self.vehicle.config
        names = role_names(self.vehicle.rig)
        need = [f"{TOPIC_POST_STATE} seq {k} of corner {cfg.corner_names[i]}"
                + self._sender(TOPIC_POST_STATE, names["post"], i) for i, b in enumerate(self.posts) if not b.has(k)]
        need += [f"{TOPIC_AERO_LOAD} seq {k} of loader {cfg.loader_names[j]}"
                 + self._sender(TOPIC_AERO_LOAD, names["loader"], j) for j, b in enumerate(self.loads) if not b.has(k)]
        return " and ".join(need)

    def _sender(self, topic: str, layout: list[str], index: int) -> str:
        """' from /aero_load_rear': the node the rig's layout has sending that id, when it is on the
        topic (the one gone silent); else every publisher of the topic (a rig named otherwise)."""
        publishers = self.publishers_of(topic)
        mine = f"/{layout[index]}" if index < len(layout) else None
        return f" from {mine}" if mine in publishers.split(", ") else f" (publishers: {publishers})"


def help_text() -> str:
    from aero_rig_nodes.nodes.node_help import node_help

    return node_help("car_plant", __doc__, CarPlant.PARAMS, physics="plant")


def main(args=None) -> int:
    return run_node(CarPlant, args, help_text)


if __name__ == "__main__":
    sys.exit(main())
