"""road_post: the wheel-post actuator (a displacement-controlled post under one tyre).

The test comes from ``physics.rigtest``: one description for the whole rig (``test.*``,
or ``test.segments`` one line per segment: "pitch sweep_log f0_hz=1 f1_hz=20
velocity_mps=0.1 duration_s=30"), the same in every post's parameters (a params file's
``/**`` section, or bringup's ``--post``); each post computes its own corner's channel
(the mode's sign, its wheel track on a road). The actuator model is ``physics.road``'s
``PostActuator``. This node turns them into PostState ticks. Lockstep: tick k goes out once the plant has reported (plant_progress)
tick k - window_ticks (the post runs ahead within a bounded window, so no node runs away
and the plant never waits for the post). Real time: one tick per wall-clock period.

When it starts (the supervisor's RUN, or its peers listening when unsupervised) the
post announces its plan (``test_plan``: value = ticks); after the profile's last tick
it publishes ``profile_complete`` (value = ticks it spent in HOLD, limit = ticks) and
stops. Any TRIP event of its run on ``rig_events`` (its own interlocks included) puts
the post in HOLD: it stays where it is, mode MODE_HOLD, until the node is restarted.
A STOP from the supervisor ends the profile early.

Flow control trusts only a plausible plant: a ChassisState of another run, or with a
seq the plant cannot have reached (beyond the last post tick sent), is rejected and
reported, never used. Waiting longer than ``input_timeout_s`` for the
plant is an ``input_timeout`` fault naming it.
"""
from __future__ import annotations

import sys
import time

import numpy as np
from aero_rig_msgs.msg import ChassisState, PostState, RigEvent
from rclpy.qos import QoSProfile

from aero_rig_nodes.nodes import declarations
from aero_rig_nodes.nodes.common import (
    TICK_INPUT_QOS, TOPIC_PLANT_PROGRESS, TOPIC_POST_STATE, TOPIC_RIG_EVENTS,
)
from aero_rig_nodes.nodes.conversions import CHASSIS, encode_post, tick_time, view_time
from aero_rig_nodes.nodes import drive  # noqa: F401  (registers the bag reader for replays)
from aero_rig_nodes.nodes.gate import OutputGate
from aero_rig_nodes.nodes.lifecycle import run_node
from aero_rig_nodes.nodes.rig_node import RigNode
from aero_rig_nodes.nodes.safety import EVENT_QOS_DEPTH, InputGuard, Interlock
from aero_rig_nodes.nodes.vehicle_params import declare_car_params
from aero_rig_nodes.physics import road
from aero_rig_nodes.physics.rigtest import TestDrive, specs_from_params

# The paper's road step is an ideal step: 10 mm in one tick is 10 m/s, far beyond a
# real post's limits. This preset moves the limits and interlocks out of the way.
IDEAL_POST = {"velocity_limit_mps": 100.0, "acceleration_limit_mps2": 1e5, "interlock_velocity_mps": 100.0,
              "stroke_limit_m": 0.5, "interlock_stroke_m": 0.5}

TEST_PARAMS, PARAMS = declarations.TEST_PARAMS, declarations.ROAD_POST_PARAMS


class RoadPost(RigNode):
    PARAMS = PARAMS
    BLOCK = 1000  # profile samples computed at a time (constant memory for long runs)

    def __init__(self, node_name: str = "road_post", **node_kwargs) -> None:
        super().__init__(node_name, **node_kwargs)
        p = self.settings
        self.dt_ns = round(1e9 / p["rate_hz"])
        self.dt_s = self.dt_ns * 1e-9
        self.specs = specs_from_params(p)
        geometry = self._geometry()
        self.test = TestDrive(self.specs, geometry[0], *geometry[1:])
        self.description = "; ".join(f"{sp.mode} {sp.signal} {sp.duration_s:g} s" for sp in self.specs)
        self.n_ticks = int(round(self.test.duration_s / self.dt_s))
        self.actuator = road.PostActuator(self.dt_s, p["stroke_limit_m"], p["velocity_limit_mps"],
                                          p["acceleration_limit_mps2"], p["servo_time_constant_s"])
        self.pub = self.create_publisher(PostState, TOPIC_POST_STATE, int(p["history_depth"]))
        self.gate = OutputGate(self, self.pub, list(p["wait_for_nodes"]))
        self.interlocks = (Interlock("post_stroke", "post displacement [m]", p["interlock_stroke_m"]),
                           Interlock("post_velocity", "post velocity [m/s]", p["interlock_velocity_mps"]))
        self.chassis_guard = InputGuard(TOPIC_PLANT_PROGRESS, ())
        # Flow control needs only the plant's tick index, every few ticks: take raw CDR of the
        # plant's progress (every N-th ChassisState), decode the seq alone.
        self.create_subscription(ChassisState, TOPIC_PLANT_PROGRESS, self._on_chassis, TICK_INPUT_QOS, raw=True)
        self.create_subscription(RigEvent, TOPIC_RIG_EVENTS, self._on_event, QoSProfile(depth=EVENT_QOS_DEPTH))
        self.corner_id = p["corner"]
        self.k = 0
        self.plant_seq = -1
        self.hold = False
        self.announced = False
        self.hold_ticks = 0
        self.saturated_ticks = 0
        self._block_start, self._block = -1, np.empty(0)
        self._waiting_since = time.monotonic()
        self._timeout_reported = False
        if p["timing"] == "lockstep":
            self.create_timer(0.02, self._pump)
            self.create_timer(0.25, self._watchdog)

    def _geometry(self) -> tuple[int, float | None, float | None]:
        """(posts on the rig, wheelbase, track) of the car, for the test's road mode."""
        if self.settings["rig"] == "quarter_car":
            return 1, None, None
        car = declare_car_params(self)  # validated by the core; the car itself is the plant's to build
        return 4, car.wheelbase_m, car.front_axle.track_m

    def command(self, k: int) -> float:
        if not self._block_start <= k < self._block_start + self._block.size:
            self._block_start = k
            corner = self.corner_id if self.test.n_corners == 4 else 0
            self._block = self.test.post(np.arange(k, k + self.BLOCK) * self.dt_s, corner)
        return float(self._block[k - self._block_start])

    # -- ticks --------------------------------------------------------------------------
    def _publish_tick(self) -> None:
        k = self.k
        cmd = self.command(k)
        if self.hold:
            disp, vel, acc = self.actuator.disp_m, 0.0, 0.0
            self.hold_ticks += 1
        else:
            disp, vel, acc, saturated = self.actuator.step(cmd)
            self.saturated_ticks += saturated
        mode = PostState.MODE_HOLD if self.hold else PostState.MODE_RUN
        self.pub.publish(encode_post(k, self.dt_ns, self.run.run_id, self.corner_id, mode, disp, vel, acc, cmd))
        for lock, value in zip(self.interlocks, (disp, vel)):
            if lock.check(value, self.events, lambda: tick_time(k, self.dt_ns)):
                self.hold = True
        self.k += 1
        if self.k == self.n_ticks:
            self._finish(f"{self.description} complete after {self.n_ticks} ticks")

    def _finish(self, text: str) -> None:
        if self.saturated_ticks:
            self.events.publish(RigEvent.SEVERITY_INFO, "actuator_saturation",
                                f"{self.saturated_ticks} of {self.n_ticks} post ticks at an actuator limit "
                                "(the post could not follow its command there)", stamp=tick_time(self.k, self.dt_ns),
                                value=float(self.saturated_ticks), limit=float(self.n_ticks))
        self.events.publish(RigEvent.SEVERITY_INFO, "profile_complete",
                            f"{text} ({self.hold_ticks} in HOLD, {self.saturated_ticks} at an actuator limit)",
                            stamp=tick_time(self.k, self.dt_ns), value=float(self.hold_ticks),
                            limit=float(self.n_ticks))

    def _may_tick(self) -> bool:
        """Started (RUN heard, or unsupervised) and the readers listen; announce the plan once."""
        if not (self.run.started and self.gate.ready()):
            return False
        if not self.announced:
            self.announced = True
            self.events.publish(RigEvent.SEVERITY_INFO, "test_plan",
                                f"{self.description}: {self.n_ticks} ticks at {self.settings['rate_hz']:g} Hz",
                                stamp=tick_time(0, self.dt_ns), value=float(self.n_ticks))
        return True

    def _pump(self) -> None:
        """Lockstep: publish every tick the window allows."""
        if self.run.stopped or not self._may_tick():
            return
        limit = min(self.n_ticks, self.plant_seq + 1 + self.settings["window_ticks"])
        if self.k < limit:
            self._waiting_since, self._timeout_reported = time.monotonic(), False
        while self.k < limit:
            self._publish_tick()

    def realtime_tick(self) -> None:
        if self.k < self.n_ticks and not self.run.stopped and self._may_tick():
            self._publish_tick()

    def done(self) -> bool:
        return self.k >= self.n_ticks

    def published(self) -> dict[str, int]:
        return {TOPIC_POST_STATE: self.k}

    def on_run_stop(self) -> None:
        """The supervisor ended the run: no more ticks."""
        if self.k < self.n_ticks:
            self.n_ticks = self.k
            self._finish(f"{self.description} stopped by the supervisor after {self.k} ticks")

    # -- inputs -------------------------------------------------------------------------
    def _on_chassis(self, raw: bytes) -> None:
        seq, run_id = CHASSIS.lead(raw)  # flow control needs the tick index alone
        if not self.run.mine(run_id):
            return
        # Lockstep: tick k+1 needs post tick k, the plant cannot be past the posts sent. In real
        # time it can (it holds the last post input, counted stale by the plant).
        if seq > self.k and self.settings["timing"] == "lockstep":
            msg = CHASSIS.decode(raw)
            self.chassis_guard.reject(f"plant_progress seq {seq} ahead of the last post tick sent ({self.k - 1})",
                                      seq, self.events, lambda: view_time(msg))
            return
        if seq > self.plant_seq:
            self.plant_seq = seq
            self._waiting_since, self._timeout_reported = time.monotonic(), False
        if self.settings["timing"] == "lockstep":
            self._pump()

    def _on_event(self, msg: RigEvent) -> None:
        if msg.run_id != self.run.run_id:
            return
        if msg.severity >= RigEvent.SEVERITY_TRIP and not self.hold:
            self.hold = True
            self.get_logger().error(f"HOLD: {msg.source} {msg.code}: {msg.text}")

    def _watchdog(self) -> None:
        """Blocked on the plant (the window is full) for too long: say so, naming the plant."""
        if self.done() or self._timeout_reported or not self.announced or self.run.stopped:
            return
        if self.k < self.plant_seq + 1 + self.settings["window_ticks"]:
            return  # not blocked on the plant
        waited = time.monotonic() - max(self._waiting_since, self.run.stall_ended_at)
        if waited >= self.settings["input_timeout_s"]:
            self._timeout_reported = True
            self.events.publish(RigEvent.SEVERITY_FAULT, "input_timeout",
                                f"waiting {waited:.1f} s for the plant past tick {self.plant_seq} (from "
                                f"{self.publishers_of(TOPIC_PLANT_PROGRESS)} on {TOPIC_PLANT_PROGRESS}; post tick "
                                f"{self.k}, window full)",
                                stamp=tick_time(self.k, self.dt_ns),
                                value=waited, limit=self.settings["input_timeout_s"])


def help_text() -> str:
    from aero_rig_nodes.nodes.node_help import node_help

    return node_help("road_post", __doc__, RoadPost.PARAMS)


def main(args=None) -> int:
    return run_node(RoadPost, args, help_text)


if __name__ == "__main__":
    sys.exit(main())
