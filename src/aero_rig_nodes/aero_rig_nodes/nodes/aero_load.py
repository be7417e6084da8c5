"""aero_load: one aero loader, running its share of the car's aerodynamics once per tick.

The same node for both rigs (``rig``): the quarter car's one loader (the paper's wing on
the corner), or one of the 7-post rig's three (``loader:=0`` front-left, ``1``
front-right: the front wing's halves; ``2`` rear: the rear wing). The model is the
physics core's ``vehicle.LoaderModel``: from ChassisState k (body displacement, rates,
accelerations, ride heights) and the air speed, ax and ay of tick k it gives this
loader's steady map share, the wings' discrete Theodorsen circulatory lift (heave +
pitch), the apparent-mass part (for the record: the plant carries it as mass), the
active-CG inertial share, the demand, what the force-controlled actuator delivers
(force limit, force-loop bandwidth) and the force error; AeroLoad k says all of it.

Data-driven in both timing modes: each ChassisState k it receives gives one AeroLoad k.
Only the next tick of its own run is taken: another run's message, a repeat, or a seq
that skips ahead is rejected and reported (the wake filter steps once per tick, in
order); a message with NaN/Inf or beyond a physical range is rejected and its tick
holds the last valid body state.

Speed and accelerations come from the rig's test (``test.*``, ``physics.rigtest``, the
same description the posts run): a speed trace (``test.speed_source`` ramp or file) sets
the air speed tick by tick, a constant-speed test flies at the car's trim speed
(``wing.air_speed_mps`` / ``car.aero.air_speed_mps``; the test's speed is then the posts'
road speed only), and ax, ay (constant or from the drive file) load the chassis through
the CG height (active CG). The air speed may also be set at run time (that speed
parameter, or the ``air_speed`` topic, std_msgs/Float64 in m/s), which overrides the trace
from then on: the filter is rescheduled and keeps its wake state (assumption: exact only
for slow speed changes, which is what a rig's speed trace is). A speed outside
0 < U <= 150 m/s is refused and reported. ``load_gain`` (the loader gain: the demand's
variation about trim is scaled by it, ``LoaderModel.variation_gain``) changes at run time too.
A parameter change applies from the next ChassisState the loader answers, tick k, and a
``parameter_changed`` event (INFO, stamped t_k, value = the new value) records it.
"""
from __future__ import annotations

import math
import sys

import numpy as np
from aero_rig_msgs.msg import AeroLoad, ChassisState, RigEvent
from std_msgs.msg import Float64

from aero_rig_nodes.nodes import declarations
from aero_rig_nodes.nodes.common import (
    TICK_INPUT_QOS, TOPIC_AERO_LOAD, TOPIC_AIR_SPEED, TOPIC_CHASSIS_STATE,
)
from aero_rig_nodes.nodes.conversions import CHASSIS, encode_load, tick_time, view_time
from aero_rig_nodes.nodes.gate import OutputGate
from aero_rig_nodes.nodes.lifecycle import run_node
from aero_rig_nodes.nodes.rig_node import RigNode
from aero_rig_nodes.nodes.safety import InputGuard, Interlock
from aero_rig_nodes.nodes.vehicle_params import declare_vehicle
from aero_rig_nodes.physics.errors import ParameterError
from aero_rig_nodes.physics.rigtest import TestDrive, specs_from_params

MAX_AIR_SPEED_MPS = 150.0  # Theodorsen is incompressible: beyond ~Mach 0.45 this is not the model
LOADER_PARAMS, PARAMS = declarations.LOADER_PARAMS, declarations.AERO_LOAD_PARAMS
BLOCK = 1000  # trace samples computed at a time
SPEED_PARAM = {"quarter_car": "wing.air_speed_mps", "seven_post": "car.aero.air_speed_mps"}
VEL_FIELDS = ("heave_vel_mps", "pitch_rate_radps", "roll_rate_radps")
ACC_FIELDS = ("heave_acc_mps2", "pitch_acc_radps2", "roll_acc_radps2")


class AeroLoader(RigNode):
    PARAMS = PARAMS

    def __init__(self, node_name: str = "aero_load", **node_kwargs) -> None:
        super().__init__(node_name, **node_kwargs)
        p = self.settings
        self.dt_ns = round(1e9 / p["rate_hz"])
        self.dt_s = self.dt_ns * 1e-9
        self.vehicle = declare_vehicle(self)
        self.loader_id = p["loader"]
        prewarp = p["prewarp_hz"] or None
        accuracy = (p["accuracy_max_db"], p["accuracy_max_deg"], p["accuracy_f_max_hz"])
        self.model = self.vehicle.loader(self.loader_id, self.dt_s, p["discretisation"], prewarp, accuracy)
        self.model.variation_gain = float(p["load_gain"])
        self.air_speed_mps = self.vehicle.config.air_speed_mps
        self.speed_param = SPEED_PARAM[self.vehicle.rig]
        specs = specs_from_params(p)
        self.traced = any(sp.speed_source != "constant" for sp in specs)  # the test sets the speed
        self.test = TestDrive(specs, 1)
        self._block_start, self._block = -1, np.zeros((3, 0))
        self.trim_ride_height_m = self.vehicle.trim_ride_height_m
        self.n_body = self.vehicle.config.n_body

        self.pub = self.create_publisher(AeroLoad, TOPIC_AERO_LOAD, int(p["history_depth"]))
        self.gate = OutputGate(self, self.pub, list(p["wait_for_nodes"]))
        self.guard = InputGuard(TOPIC_CHASSIS_STATE, VEL_FIELDS + ACC_FIELDS + ("heave_m", "pitch_rad", "roll_rad"),
                                {**{f: p["max_heave_vel_mps"] for f in VEL_FIELDS},
                                 **{f: p["max_heave_acc_mps2"] for f in ACC_FIELDS}})
        self.speed_guard = InputGuard(TOPIC_AIR_SPEED, ())
        self.interlock = Interlock("aero_force", "demanded aero force [N]", p["aero_force_limit_n"])
        self.create_subscription(ChassisState, TOPIC_CHASSIS_STATE, self._on_chassis, TICK_INPUT_QOS, raw=True)
        self.create_subscription(Float64, TOPIC_AIR_SPEED, self._on_air_speed, 10)
        self.last_seq = -1
        nb = self.n_body
        self.held = (np.zeros(nb), np.zeros(nb), np.zeros(nb), np.zeros(self.trim_ride_height_m.size))
        self.pending: list[bytes] = []
        self._flush_timer = self.create_timer(0.02, self._flush)  # only until the gate opens

    # -- ticks ----------------------------------------------------------------------
    def _body(self, msg) -> tuple[np.ndarray, ...]:
        """(displacement, velocity, acceleration, ride-height change) of the body from ChassisState."""
        nb = self.n_body
        q = np.array((msg.heave_m, msg.pitch_rad, msg.roll_rad)[:nb])
        v = np.array((msg.heave_vel_mps, msg.pitch_rate_radps, msg.roll_rate_radps)[:nb])
        a = np.array((msg.heave_acc_mps2, msg.pitch_acc_radps2, msg.roll_acc_radps2)[:nb])
        rh = np.array((msg.front_ride_height_m, msg.rear_ride_height_m)[:self.trim_ride_height_m.size])
        return q, v, a, rh - self.trim_ride_height_m

    def model_description(self) -> dict:
        p = self.settings
        return {"rig": self.vehicle.rig, "loader": int(self.loader_id), "aero_model": self.vehicle.aero_model,
                "discretisation": p["discretisation"], "prewarp_hz": float(p["prewarp_hz"]),
                "rate_hz": float(p["rate_hz"])}

    def _on_chassis(self, raw: bytes) -> None:
        msg = CHASSIS.decode(raw)
        if not self.run.mine(msg.run_id):
            return
        k = msg.seq
        if k == 0:
            self.announce_model()
        if k != self.last_seq + 1:  # the filter steps once per tick, in order
            self.guard.reject(f"chassis_state seq {k} out of sequence (expected {self.last_seq + 1})", k,
                              self.events, lambda: view_time(msg))
            return
        self.last_seq = k
        if self.guard.accept(msg, self.events, lambda: view_time(msg)):
            self.held = self._body(msg)
        speed, ax, ay = self._inputs(k)
        load = self.model.step(*self.held, speed, ax, ay)  # a rejected tick holds the last valid body
        self.pending.append(encode_load(k, self.dt_ns, self.run.run_id, load, speed, ax, ay))
        self.interlock.check(load.demand_N, self.events, lambda: tick_time(k, self.dt_ns))
        self._flush()

    def _inputs(self, k: int) -> tuple[float, float, float]:
        """(air speed, ax, ay) of tick k: the test's traces, evaluated a block at a time."""
        if not self._block_start <= k < self._block_start + self._block.shape[1]:
            self._block_start = k
            self._block = np.array(self.test.loaders(np.arange(k, k + BLOCK) * self.dt_s))
        i = k - self._block_start
        speed = float(self._block[0, i]) if self.traced else self.air_speed_mps
        return speed, float(self._block[1, i]), float(self._block[2, i])

    def published(self) -> dict[str, int]:
        return {TOPIC_AERO_LOAD: self.last_seq + 1 - len(self.pending)}

    def _flush(self) -> None:
        if not self.gate.ready():
            return
        if self._flush_timer is not None:
            self._flush_timer.cancel()
            self._flush_timer = None
        for out in self.pending:
            self.pub.publish(out)
        self.pending.clear()

    # -- run-time air speed -----------------------------------------------------------
    @property
    def steady_n(self) -> float:
        """This loader's steady load at trim ride heights and the present air speed [N]."""
        loads = self.model.loads
        loads.reschedule(self.air_speed_mps)
        return float((loads.share_axle @ loads.axle_downforce_N(np.zeros(self.trim_ride_height_m.size)))[
            self.loader_id])

    def set_air_speed(self, speed_mps: float) -> None:
        """New air speed for the next ticks (0 < U <= 150 m/s, else ``ParameterError``)."""
        value = float(speed_mps)
        if not (math.isfinite(value) and 0.0 < value <= MAX_AIR_SPEED_MPS):
            raise ParameterError(f"{self.speed_param} = {value!r}: must be > 0 and <= {MAX_AIR_SPEED_MPS:g}")
        self.air_speed_mps = value
        self.traced = False  # the operator's speed holds from now on

    def _on_air_speed(self, msg: Float64) -> None:
        try:
            self.set_air_speed(msg.data)
        except (ValueError, OverflowError) as err:
            self.speed_guard.reject(f"{TOPIC_AIR_SPEED} = {msg.data!r}: {err}", "-", self.events, None)

    def runtime_parameters(self) -> frozenset[str]:
        return frozenset({self.speed_param, "load_gain"})

    def apply_runtime_parameters(self, params) -> str | None:
        for param in params:
            if param.name == self.speed_param:
                old = self.air_speed_mps
                try:
                    self.set_air_speed(param.value)
                except (ValueError, OverflowError) as err:
                    return str(err)
            else:
                old, self.model.variation_gain = self.model.variation_gain, float(param.value)
            k = self.last_seq + 1
            self.events.publish(RigEvent.SEVERITY_INFO, "parameter_changed",
                                f"{param.name} = {float(param.value):g} (was {old:g}) from tick {k}",
                                stamp=tick_time(k, self.dt_ns), value=float(param.value))
        return None


def help_text() -> str:
    from aero_rig_nodes.nodes.node_help import node_help

    return node_help("aero_load", __doc__, AeroLoader.PARAMS, physics="vehicle")


def main(args=None) -> int:
    return run_node(AeroLoader, args, help_text)


if __name__ == "__main__":
    sys.exit(main())
