"""The plant <-> aero-load loop of the node graph, with its sample delay, in closed form.

Message timing the node graph implements (lockstep, one message each way per tick):

* plant tick 0 publishes the corner at t_0 (velocity v_0);
* aero tick k receives v_k and publishes F_k = filter.step(v_k);
* plant tick k+1 receives F_(k-d) and road r_k, holds them over [t_k, t_k+1)
  (``DiscreteQuarterCar.step``) and publishes the corner at t_k+1.

So the circulatory force acting over [t_k, t_k+1) comes from the velocity
sampled at t_k (d = 0: "sent at tick k, applied at tick k+1") or d ticks
earlier if the plant does not wait for the aero node. Against the continuous
loop (force from the velocity at every instant) this is a sample-and-hold
of the feedback, roughly a dt/2 + d dt delay.

``node_loop_ss`` writes that loop as one discrete state space so its response
is computed exactly and fast (``simulate_node_loop``); ``run_node_loop`` runs
the two streaming objects exactly as the nodes do. Both give the same numbers
(to ~1e-12), which node integration tests can compare against.
"""

from __future__ import annotations

from collections import deque

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .aero import TimeDomainModel
from .discretise import DiscreteAeroFilter, Method
from .errors import ParameterError
from .modal import ModalSimulator
from .params import RigParams
from .plant import CORNER_FIELDS, DiscreteQuarterCar
from .quarter_car import OUTPUTS, SPRUNG_VEL
from .response import static_tire_load_N

__all__ = ["LOOP_FIELDS", "node_loop_ss", "simulate_node_loop", "run_node_loop", "equivalent_modes"]

LOOP_FIELDS = CORNER_FIELDS + ("applied_downforce_N",)


def _parts(rig: RigParams, dt_s: float, method: Method, prewarp_hz: float | None,
           model: TimeDomainModel) -> tuple[DiscreteQuarterCar, DiscreteAeroFilter]:
    return (DiscreteQuarterCar.from_params(rig, dt_s),
            DiscreteAeroFilter.from_params(rig.wing, dt_s, method, prewarp_hz, model))


def node_loop_ss(rig: RigParams, dt_s: float, method: Method = "tustin", prewarp_hz: float | None = None,
                 model: TimeDomainModel = "jones_low_k", delay_samples: int = 0) -> control.StateSpace:
    """Closed plant + aero-filter loop; input road [m], outputs ``OUTPUTS`` + applied downforce.

    State [x (4), filter state, the last ``delay_samples`` filter outputs];
    output row k is the corner returned by the plant's k-th step (at t_k+1).
    """
    if delay_samples < 0 or int(delay_samples) != delay_samples:
        raise ParameterError(f"delay_samples = {delay_samples!r}: must be an integer >= 0")
    plant, filt = _parts(rig, dt_s, method, prewarp_hz, model)
    ad, bd, cy, dy = plant.matrices
    af, bf = np.atleast_2d(filt.sysd.A), np.asarray(filt.sysd.B, float).reshape(-1, 1)
    cf, df = np.asarray(filt.sysd.C, float).reshape(1, -1), float(np.asarray(filt.sysd.D).reshape(()))
    nx, nz, nd = 4, af.shape[0] if filt.sysd.nstates else 0, int(delay_samples)
    n = nx + nz + nd
    sel_v = np.zeros((1, nx))
    sel_v[0, SPRUNG_VEL] = 1.0
    force = np.zeros((1, n))  # F_k = Cf z + Df v_k
    force[:, :nx], force[:, nx:nx + nz] = df * sel_v, cf
    applied = force if nd == 0 else np.eye(n)[[n - 1]]
    a = np.zeros((n, n))
    a[:nx, :nx] = ad
    a[:nx] += bd[:, 1:2] @ applied
    if nz:
        a[nx:nx + nz, :nx], a[nx:nx + nz, nx:nx + nz] = bf @ sel_v, af
    if nd:
        a[nx + nz] = force[0]
        for i in range(1, nd):
            a[nx + nz + i, nx + nz + i - 1] = 1.0
    b = np.zeros((n, 1))
    b[:nx] = bd[:, 0:1]
    c = np.vstack([np.hstack([cy, np.zeros((len(OUTPUTS), n - nx))]) + dy[:, 1:2] @ applied, applied])
    d = np.vstack([dy[:, 0:1], [[0.0]]])
    return control.ss(a, b, c, d, dt_s, inputs=["road_m"], outputs=list(OUTPUTS) + ["applied_downforce_N"])


def simulate_node_loop(rig: RigParams, road_m: ArrayLike, dt_s: float, method: Method = "tustin",
                       prewarp_hz: float | None = None, model: TimeDomainModel = "jones_low_k",
                       delay_samples: int = 0) -> NDArray[np.float64]:
    """Vectorised loop response from rest: (N, len(LOOP_FIELDS)), row k = plant step k.

    Modal simulation needs a diagonalisable loop matrix; a physical filter couples the
    delay line and keeps it so (condition ~1e4 at d = 6). A zero-gain filter with
    ``delay_samples >= 2`` would leave a defective shift register: ``PhysicsError``.
    """
    sysd = node_loop_ss(rig, dt_s, method, prewarp_hz, model, delay_samples)
    y = ModalSimulator.from_statespace(sysd).run(np.asarray(road_m, float))
    static = static_tire_load_N(rig)
    return np.column_stack([y[:, :-1], y[:, len(OUTPUTS) - 1] + static, y[:, -1]])


def run_node_loop(plant: DiscreteQuarterCar, aero: DiscreteAeroFilter, road_m: ArrayLike,
                  delay_samples: int = 0) -> NDArray[np.float64]:
    """Reference tick loop using the streaming objects exactly as the node graph does."""
    road = np.asarray(road_m, float)
    out = np.empty((road.size, len(LOOP_FIELDS)))
    pending: deque[float] = deque([0.0] * int(delay_samples))
    for k, r in enumerate(road):
        force = aero.step(plant.sprung_velocity_mps)
        if delay_samples:
            pending.append(force)
            force = pending.popleft()
        out[k, :-1] = plant.step(r, force)
        out[k, -1] = force
    return out


def equivalent_modes(poles: ArrayLike, dt_s: float | None = None) -> list[tuple[float, float]]:
    """(natural frequency Hz, damping ratio) of each oscillatory pole pair, lowest first.

    Discrete poles (``dt_s`` given) are mapped to s = ln(z) / dt first.
    """
    p = np.asarray(poles, complex)
    if dt_s is not None:
        p = np.log(p) / dt_s
    pairs = p[p.imag > 1e-9 * np.maximum(1.0, np.abs(p))]
    modes = [(abs(s) / (2 * np.pi), -s.real / abs(s)) for s in pairs]
    return sorted(modes)
