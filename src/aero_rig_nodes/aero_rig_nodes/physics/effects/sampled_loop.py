"""The rig's sampled aero loop for the effect simulator (``EffectSimulator(aero="sampled")``).

The node graph's loop (``physics.loop``): the aero loader's force over [t_k, t_k+1) is the
discrete Theodorsen filter (``discretise.sample_circulatory``, as the aero node runs it) on
the heave velocity sampled at t_k, held by the plant over the tick, with the wing's added
mass in the sprung mass. Without nonlinear effects the car's ZOH map and the filter form
one discrete closed loop (``node_loop_ss``'s form, with the linear effects), run modally;
with them the filter steps once per tick and the held forces per sub-step. The outputs
follow the rig's recording (``analysis.from_bag``): accelerations, and the added-mass part
m_a y1'' of ``aero_force_N``, are left limits at t_k (the inputs held over the tick before,
as CornerState k and AeroLoad k carry them); the tyre load is the right limit.
"""

from __future__ import annotations

from typing import Sequence

import control
import numpy as np
from numpy.typing import NDArray

from ..aero import added_mass_kg
from ..modal import ModalSimulator, discretise_exact
from ..quarter_car import SPRUNG_VEL
from .base import FORCE_FIELDS
from .lti import ACC_ROWS, AERO_ROW, DOWNFORCE_IN, N_MECH, SimResult
from .stepping import feedback_loop

__all__ = ["SampledLoop", "run_sampled"]


class SampledLoop:
    """The car (ZOH at the tick, linear effects in) closed with the discrete aero filter.

    State [x (the car's, ``effect_ss(..., "external")``), z (filter)]; over tick k the
    loader's force F_k = Cf z_k + Df v1(t_k) is held (``DiscreteAeroFilter``'s
    same-tick output), then z_k+1 = Af z_k + Bf v1(t_k): ``physics.loop.node_loop_ss``
    with the effects' car. Inputs [road, road velocity, FORCE_FIELDS] held over the
    tick; outputs MODEL_OUTPUTS (right limits) + F_k.
    """

    def __init__(self, sim: EffectSimulator, filt: control.StateSpace) -> None:
        nx = sim.sysc.nstates
        nz = filt.nstates
        af = np.asarray(filt.A, float).reshape(nz, nz)
        bfz = np.asarray(filt.B, float).reshape(nz)
        cf = np.asarray(filt.C, float).reshape(nz)
        df = float(np.asarray(filt.D, float).reshape(()))
        self.nx, self.nz = nx, nz
        sel = np.zeros(nx)
        sel[SPRUNG_VEL] = 1.0
        self.force_row = np.concatenate([df * sel, cf])                       # F_k = force_row @ [x; z]
        ad, bd, _ = discretise_exact(sim.sysc.A, sim.sysc.B, sim.dt_s, "zoh")
        c, d = sim._c, sim._d
        na = nx + nz
        a = np.zeros((na, na))
        a[:nx, :nx] = ad
        a[:nx] += np.outer(bd[:, DOWNFORCE_IN], self.force_row)
        a[nx:, :nx], a[nx:, nx:] = np.outer(bfz, sel), af
        self.a = a
        self.b = np.vstack([bd[:, :DOWNFORCE_IN], np.zeros((nz, DOWNFORCE_IN))])
        self.c = np.vstack([np.hstack([c, np.zeros((c.shape[0], nz))]) + np.outer(d[:, DOWNFORCE_IN], self.force_row),
                            self.force_row])
        self.d = np.vstack([d[:, :DOWNFORCE_IN], np.zeros((1, DOWNFORCE_IN))])
        self._d_acc = d[ACC_ROWS]                                              # (2, 8)
        self._m_a = added_mass_kg(sim.rig.wing)
        self._force_sim: ModalSimulator | None = None
        if sim._nonlinear:
            self._substep_matrices(sim, af, bfz, sel)

    def _substep_matrices(self, sim: EffectSimulator, af: NDArray[np.float64], bfz: NDArray[np.float64],
                          sel: NDArray[np.float64]) -> None:
        """Sub-step maps: the car's state at sub-step j of a tick from its start (``phi``,
        ``gam`` on [road, road velocity, F]) and the periodic step of the force-driven
        part, state [x, z, F held]: ``first`` (tick boundary: F and z update, then a
        sub-step) and ``step`` (a sub-step: x only)."""
        nx, nz, ns = self.nx, self.nz, sim.substeps
        ad_h, bd_h = sim._ad, sim._bd
        cols = [0, 1, DOWNFORCE_IN]
        self.phi, self.gam = [], []
        power, acc = np.eye(nx), np.zeros((nx, 3))
        for _ in range(ns):
            self.phi.append(power[:N_MECH].copy())
            self.gam.append(acc[:N_MECH].copy())
            acc = ad_h @ acc + bd_h[:, cols]
            power = ad_h @ power
        m = nx + nz + 1
        step = np.eye(m)
        step[:nx, :nx], step[:nx, -1] = ad_h, bd_h[:, DOWNFORCE_IN]
        tick = np.eye(m)
        tick[nx:nx + nz] = 0.0
        tick[nx:nx + nz, :nx], tick[nx:nx + nz, nx:nx + nz] = np.outer(bfz, sel), af
        tick[-1] = 0.0
        tick[-1, :nx + nz] = self.force_row
        self.step, self.first = step, step @ tick
        self.bf = np.vstack([bd_h[:, [2 + j for j in sim._used]], np.zeros((nz + 1, len(sim._used)))])

    def rig_outputs(self, y: NDArray[np.float64], u_first: NDArray[np.float64],
                    u_last: NDArray[np.float64]) -> NDArray[np.float64]:
        """Right-limit outputs ``y`` (N, MODEL_OUTPUTS) at t_k from the inputs held over tick k
        (``u_first``: its first sub-step, [road, road vel, FORCE_FIELDS, F]) -> the rig's
        convention: accelerations and the added-mass force with tick k-1's last inputs."""
        prev = np.vstack([np.zeros((1, u_last.shape[1])), u_last[:-1]])
        jump = (u_first - prev) @ self._d_acc.T
        y[:, ACC_ROWS] -= jump
        y[:, AERO_ROW] -= self._m_a * jump[:, 0]
        return y

    def inputs(self, road: NDArray[np.float64], rvel: NDArray[np.float64], forces: NDArray[np.float64] | None,
               applied: NDArray[np.float64]) -> NDArray[np.float64]:
        u = np.zeros((applied.size, DOWNFORCE_IN + 1))
        u[:, 0], u[:, 1], u[:, -1] = road, rvel, applied
        if forces is not None:
            u[:, 2:DOWNFORCE_IN] = forces
        return u

    def force_response(self, forces: NDArray[np.float64]) -> NDArray[np.float64]:
        if self._force_sim is None:
            self._force_sim = ModalSimulator(self.a, self.b[:, 2:], self.c, self.d[:, 2:])
        y = np.array(self._force_sim.run(forces))
        zero = np.zeros(forces.shape[0])
        u = self.inputs(zero, zero, forces, y[:, -1])
        return self.rig_outputs(np.ascontiguousarray(y[:, :-1]), u, u)


def run_sampled(sims: Sequence[EffectSimulator], road: NDArray[np.float64], rvel: NDArray[np.float64],
                 ns: int) -> list[SimResult]:
    """``run_batch`` with the rig's sampled aero loop (``SampledLoop``)."""
    n = road.size
    u_road = np.column_stack([road, rvel])
    first = sims[0]
    results: list[SimResult] = []
    if not first._nonlinear:
        for s in sims:
            loop = s._loop
            y = np.array(ModalSimulator(loop.a, loop.b[:, :2], loop.c, loop.d[:, :2]).run(u_road))
            u = loop.inputs(road, rvel, None, y[:, -1])
            out = loop.rig_outputs(np.ascontiguousarray(y[:, :-1]), u, u)
            results.append(SimResult(out, np.zeros((n, len(FORCE_FIELDS))), 1))
        return results
    ticks, bases = [], []
    for s in sims:
        loop = s._loop
        na = loop.nx + loop.nz
        xt = np.array(ModalSimulator(loop.a, loop.b[:, :2], np.vstack([np.eye(na), loop.force_row]),
                                     np.zeros((na + 1, 2))).run(u_road))            # [x, z, F] at each tick
        w = np.column_stack([road, rvel, xt[:, -1]])
        sub = np.empty((n, ns, N_MECH))
        for j in range(ns):
            sub[:, j] = xt[:, :loop.nx] @ loop.phi[j].T + w @ loop.gam[j].T
        ticks.append(xt)
        bases.append(sub.reshape(n * ns, N_MECH))
    matrices = tuple(np.stack([getattr(s._loop, name) for s in sims]) for name in ("step", "first", "bf"))
    forces, snaps = feedback_loop(sims, np.stack(bases), np.repeat(road, ns), np.repeat(rvel, ns), matrices, ns)
    for i, s in enumerate(sims):
        loop, xt = s._loop, ticks[i]
        na = loop.nx + loop.nz
        state = xt[:, :na] + snaps[i][:, :na]
        applied = xt[:, -1] + snaps[i][:, :na] @ loop.force_row
        f5_first, f5_last = (np.zeros((n, len(FORCE_FIELDS))) for _ in range(2))
        f5_first[:, s._used], f5_last[:, s._used] = forces[i, ::ns], forces[i, ns - 1::ns]
        u_first, u_last = loop.inputs(road, rvel, f5_first, applied), loop.inputs(road, rvel, f5_last, applied)
        y = state[:, :loop.nx] @ s._c.T + u_first @ s._d.T
        results.append(SimResult(loop.rig_outputs(y, u_first, u_last), f5_first, ns))
    return results
