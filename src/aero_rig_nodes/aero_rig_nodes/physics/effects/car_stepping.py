"""The whole car's held forces stepped: K cars together, one fused map per sub-step.

``CarEffectSimulator`` (``on_car``) steps the car's state where forces depend on it: the
library's nonlinear effects (held over a sub-step at their value at its start) and the car
file's own hinges (``own_parts``: ramped over it, from the start's value to the predicted
end's, one predictor-corrector pass). K cars step together (the same effects and hinges,
each with its own matrices, parameters and inputs: a Jacobian's variants, a screen's car
terms, the load-noise realisations), so a batch costs about what one car's run does.

Per sub-step, for every car at once (x its state, h the hinges' arguments):

    v = G x + p_i,        G = [Ad; R; Hx; Hx Ad],   p_i = [d_i; 0; Hu u_i - o; Hx d_i + Hu u_i - o]
    e = effects(signals = v[R rows], u_i)                      (held: their forces at the start)
    h0 = max(v[Hx rows], 0)                                    (the hinges at the start)
    h1 = max(v[Hx Ad rows] + Hx Bh h0 + Hx Be e, 0)            (at the end predicted with h0)
    x' = v[Ad rows] + Be e + (Bh - Br) h0 + Br h1              (the ramp from h0 to h1)

with ``d_i = Bd u_i`` the drive of sample i (held over its sub-steps), ``Bh`` the hinges'
held-force map and ``Br`` the part a ramp adds (``discretise_exact``'s FOH B1). The maps and
buffers are made once; a sub-step allocates only what the effects return, so its cost is
numpy's call overhead, about the same for K = 1 as for K = 25.
"""

from __future__ import annotations

from typing import Any, Mapping, NamedTuple, Sequence

import numpy as np
from numpy.typing import NDArray

from .base import Effect, Signals

__all__ = ["CarMaps", "EffectPlan", "step_cars"]


class EffectPlan(NamedTuple):
    """One held effect of the batch: its parameters (scalars for one car, (K,) arrays for K),
    the input columns of its corner's road and road velocity, and where its forces go:
    (its ``Forces`` field, the force column, the sign)."""

    effect: Effect
    params: Mapping[str, Any]
    road_columns: tuple[int, int]
    slots: tuple[tuple[int, int, float], ...]


class CarMaps(NamedTuple):
    """The batch's fused maps (K cars, n states, s effect-signal rows, H hinges, F force columns)."""

    g: NDArray[np.float64]        # (K, n + s + 2H, n): [Ad; R; Hx; Hx Ad]
    pre: NDArray[np.float64]      # (N, K, n + s + 2H): each sample's p_i
    inputs: NDArray[np.float64]   # (N, K, n_u): the samples' inputs (the effects' road signals)
    be: NDArray[np.float64]       # (K, n, F): the effects' held forces to the state
    hbe: NDArray[np.float64]      # (K, H, F): ... to the hinges' predicted arguments
    hbh: NDArray[np.float64]      # (K, H, H): the held hinges to their predicted arguments
    b2: NDArray[np.float64]       # (K, n, 2H): [Bh - Br | Br]
    n_signals: int


def step_cars(maps: CarMaps, plan: Sequence[EffectPlan], x0: NDArray[np.float64], substeps: int
              ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The states at every sample (N, K, n), and the effect forces (N, 2, K, F) and hinges (N, 2, K, H)
    of each sample's first and last sub-steps (what its outputs and left limits need), from ``x0`` (K, n).

    One car steps on vectors with ``np.dot`` (about half a stacked product's call cost), K on
    stacks of column vectors with ``np.matmul``; the loop is the same."""
    k_cars, m, n = maps.g.shape
    n_samples, s, n_f = maps.pre.shape[0], maps.n_signals, maps.be.shape[2]
    n_h = (m - n - s) // 2
    one = k_cars == 1
    states = np.empty((n_samples, k_cars, n))
    forces = np.zeros((n_samples, 2, k_cars, n_f))
    hinges = np.zeros((n_samples, 2, k_cars, n_h))
    if one:     # vectors: x (n,), v (m,); the maps 2-D
        mul, lead, col = np.dot, (), ()
        g, be, hbe, hbh, b2 = (a[0] for a in (maps.g, maps.be, maps.hbe, maps.hbh, maps.b2))
        pre = maps.pre[:, 0]
    else:       # stacks of column vectors: x (K, n, 1), v (K, m, 1)
        mul, lead, col = np.matmul, (k_cars,), (1,)
        g, be, hbe, hbh, b2 = maps.g, maps.be, maps.hbe, maps.hbh, maps.b2
        pre = maps.pre[..., None]
    x = x0.reshape(lead + (n,) + col).copy()
    v, dx, pred = (np.empty(lead + (size,) + col) for size in (m, n, n_h))
    hh, e = np.zeros(lead + (2 * n_h,) + col), np.zeros(lead + (n_f,) + col)
    at = (slice(None),) * len(lead)
    v_x, v_h, v_p = v[at + (slice(0, n),)], v[at + (slice(n + s, n + s + n_h),)], v[at + (slice(n + s + n_h, m),)]
    v_s = v[at + (slice(n, n + s),)].reshape(lead + (s,))
    h0, h1 = hh[at + (slice(0, n_h),)], hh[at + (slice(n_h, 2 * n_h),)]
    x_rec, e_rec, h_rec = x.reshape(k_cars, n), e.reshape(k_cars, n_f), h0.reshape(k_cars, n_h)
    last = substeps - 1
    for i in range(n_samples):
        p = pre[i]
        states[i] = x_rec
        u_i = maps.inputs[i]
        for j in range(substeps):
            mul(g, x, out=v)
            v += p
            if plan:
                _effect_forces(plan, v_s, u_i, e, one)
                mul(be, e, out=dx)
                v_x += dx
            if n_h:
                np.maximum(v_h, 0.0, out=h0)
                mul(hbh, h0, out=pred)
                pred += v_p
                if plan:
                    pred += mul(hbe, e)
                np.maximum(pred, 0.0, out=h1)
                mul(b2, hh, out=dx)
                v_x += dx
            x[...] = v_x
            if j == 0:
                forces[i, 0], hinges[i, 0] = e_rec, h_rec
            if j == last:
                forces[i, 1], hinges[i, 1] = e_rec, h_rec
    return states, forces, hinges


def _effect_forces(plan: Sequence[EffectPlan], sig: NDArray[np.float64], u_i: NDArray[np.float64],
                   out: NDArray[np.float64], one: bool) -> None:
    """Each effect's forces at the signals ``sig`` ((K,) 4 per effect) into ``out`` ((F,) or (K, F, 1)):
    numpy scalars for one car (an effect sees numpy's semantics, as on arrays: an overflowing
    ``c ** 3`` is inf with a warning), (K,) arrays for K."""
    acc: list[Any] = [0.0] * out.shape[0 if one else 1]
    rows = sig.tolist() if one else sig.T
    for e, step in enumerate(plan):
        ri, vi = step.road_columns
        if one:
            sd, ud, sv, uv = (np.float64(r) for r in rows[4 * e:4 * e + 4])
            road, rvel = u_i[0, ri], u_i[0, vi]
        else:
            sd, ud, sv, uv = rows[4 * e:4 * e + 4]
            road, rvel = u_i[:, ri], u_i[:, vi]
        force = step.effect.force(Signals(sd, ud, sv, uv, road, rvel), step.params)
        for field_i, slot, sign in step.slots:
            acc[slot] = acc[slot] + sign * force[field_i]
    if one:
        out[:] = acc
    else:
        for slot, value in enumerate(acc):
            out[:, slot, 0] = value
