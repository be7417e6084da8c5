"""Stepping kernels for the held nonlinear effect forces (``simulate._feedback_loop``).

The force-driven part of the state steps as one fused map per (sub)step,

    [x(k+1)] = M_k [x(k); f(k)],    M_k = [Ad_k | Bf],

with f(k) the effects' forces (``Effect.force``, the one definition of each effect's
physics) at the signals base(k) + x(k)[:4] (``base``: the road's response of the four
mechanical states). ``Ad_k`` is ``first`` on every ``period``-th step, ``step`` otherwise.

The arithmetic is tiny (n ~ 6 states); the cost is Python's and numpy's overhead per
step, so the kernels keep the per-step calls few and allocate nothing per step that
they can avoid:

* ``_step_one`` (a single variant): numpy scalars, one ``np.dot`` per step, about 2.3 times
  faster than stepping (1,) arrays. The signals are ``np.float64``, not Python floats: an
  effect sees numpy's semantics as on arrays (an overflowing ``c ** 3`` is inf with a
  RuntimeWarning, not an OverflowError).
* ``_step_batch`` (K >= 2 variants): (K,) arrays, the signals written in place into one
  preallocated buffer; a step costs about 1.3 times a single variant's, whatever K
  (variant by variant would cost K times).

Both do the same arithmetic, except that numpy rounds some functions differently on a
scalar and on an array (``x ** 3``: ~1e-16 relative), so a variant alone and the same
variant in a batch can differ in the last bits.

Both keep a chunk of steps in one buffer (row j = [x(k); f(k)]), with the per-row views
made once: the map writes x(k+1) straight into the next row, the forces accumulate in
place, and the forces and snapshots leave a chunk at a time.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from .base import Effect, Forces, Signals

__all__ = ["held_forces"]

_N_MECH = 4
_ZERO = Forces._field_defaults["suspension_N"]  # the default "no force" of every Forces field
_CHUNK = 4096  # steps per buffer (and rows converted to Python objects at a time: bounded memory)
_F64 = np.float64

EffectParams = Sequence[tuple[Effect, Mapping[str, Any]]]


def held_forces(effects: Sequence[EffectParams], step: NDArray[np.float64], first: NDArray[np.float64],
                base: NDArray[np.float64], road: NDArray[np.float64], rvel: NDArray[np.float64],
                fields: Sequence[int], period: int = 1, snapshots: bool = False
                ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """The held forces of K variants stepped over N (sub)steps from rest.

    ``effects[i]``: variant i's nonlinear effects with their parameters (the same effects
    in every variant); ``step``, ``first`` (K, n, n + nf): the fused maps [Ad | Bf];
    ``base`` (K, N, 4): the mechanical states' response to the road; ``road``, ``rvel`` (N,);
    ``fields``: the ``Forces`` field of each of the nf force columns. Returns the forces
    (K, N, nf) and, with ``snapshots``, the state (K, N // period, n) at the start of every
    ``period``-th step (before its map).
    """
    k_var, n_steps, _ = base.shape
    nx = step.shape[1]
    forces = np.zeros((k_var, n_steps, len(fields)))
    snaps = np.zeros((k_var, n_steps // period, nx)) if snapshots else None
    columns = list(enumerate(fields))
    if k_var == 1:
        _step_one(effects[0], step[0], first[0], base[0], road, rvel, columns, period, forces[0],
                  None if snaps is None else snaps[0])
    else:
        batched = [(effect, {name: np.array([variant[j][1][name] for variant in effects]) for name in p0})
                   for j, (effect, p0) in enumerate(effects[0])]
        _step_batch(batched, step, first, base, road, rvel, columns, period, forces, snaps)
    return forces, snaps


def _step_one(effects: EffectParams, step: NDArray[np.float64], first: NDArray[np.float64],
              base: NDArray[np.float64], road: NDArray[np.float64], rvel: NDArray[np.float64],
              columns: list[tuple[int, int]], period: int, forces: NDArray[np.float64],
              snaps: NDArray[np.float64] | None) -> None:
    """One variant: ``forces`` (N, nf) and ``snaps`` (N // period, n) filled in place."""
    n_steps = base.shape[0]
    nx = step.shape[0]
    chunk = max(min(_CHUNK, n_steps), 1)
    rows = np.zeros((chunk + 1, step.shape[1]))
    row_v = list(rows)
    head_v = [r[:nx] for r in rows]
    mech_v = [r[:_N_MECH] for r in rows]
    tail = [(nx + col, field_i) for col, field_i in columns]
    for start in range(0, n_steps, chunk):
        stop = min(start + chunk, n_steps)
        for j, (b0, b1, b2, b3), r, rv in zip(range(chunk), base[start:stop].tolist(), list(road[start:stop]),
                                              list(rvel[start:stop])):
            row = row_v[j]
            m0, m1, m2, m3 = mech_v[j].tolist()
            sig = Signals(_F64(b0 + m0), _F64(b1 + m1), _F64(b2 + m2), _F64(b3 + m3), r, rv)
            for effect, p in effects:
                out = effect.force(sig, p)
                for i, field_i in tail:
                    value = out[field_i]
                    if value is not _ZERO:
                        row[i] += value
            np.dot(first if (start + j) % period == 0 else step, row, out=head_v[j + 1])
        _chunk_done(rows, nx, start, stop, period, forces, snaps)


def _chunk_done(rows: NDArray[np.float64], nx: int, start: int, stop: int, period: int,
                forces: NDArray[np.float64], snaps: NDArray[np.float64] | None) -> None:
    """Steps ``start:stop`` are in the chunk buffer ``rows`` (axis 0 the step, the last axis
    [x; f]): out go their forces and the states at their ``period``-th steps (``forces``,
    ``snaps`` step-major), then the next state moves to row 0 and the forces are zeroed."""
    n = stop - start
    forces[start:stop] = rows[:n, ..., nx:]
    if snaps is not None:
        ks = np.arange(start + -start % period, stop, period)
        snaps[ks // period] = rows[ks - start, ..., :nx]
    rows[0] = rows[n]
    rows[..., nx:] = 0.0


def _step_batch(effects: EffectParams, step: NDArray[np.float64], first: NDArray[np.float64],
                base: NDArray[np.float64], road: NDArray[np.float64], rvel: NDArray[np.float64],
                columns: list[tuple[int, int]], period: int, forces: NDArray[np.float64],
                snaps: NDArray[np.float64] | None) -> None:
    """K variants together (``effects``' parameters as (K,) arrays): ``forces`` (K, N, nf)
    and ``snaps`` (K, N // period, n) filled in place."""
    k_var, n_steps, _ = base.shape
    nx = step.shape[1]
    # Row j of the chunk buffer (K, n + nf): [x(k); f(k)] of each variant.
    chunk = max(min(_CHUNK, n_steps), 1)
    rows = np.zeros((chunk + 1, k_var, step.shape[2]))
    cols = rows[..., None]                                   # (chunk + 1, K, n + nf, 1) for matmul
    row_v = list(cols)
    head_v = [c[:, :nx] for c in cols]
    tail_v = [[r[:, nx + col] for col, _ in columns] for r in rows]
    # The signals: whole rows plus the road's response laid out as a row (one contiguous add, as
    # fast as a 1-D one; a (4, K) view of the rows would be an add twice as slow), written in
    # place each step into one buffer, whose columns the Signals view (the effects are memoryless:
    # their forces are taken before the next step overwrites it).
    base_rows = np.zeros((chunk, k_var, step.shape[2]))
    sig_buf = np.empty((k_var, step.shape[2]))
    sig_cols = tuple(sig_buf[:, i] for i in range(_N_MECH))
    forces_t = forces.transpose(1, 0, 2)
    snaps_t = None if snaps is None else snaps.transpose(1, 0, 2)
    for start in range(0, n_steps, chunk):
        stop = min(start + chunk, n_steps)
        base_rows[:stop - start, :, :_N_MECH] = base[:, start:stop].transpose(1, 0, 2)
        for j, r, rv in zip(range(chunk), list(road[start:stop]), list(rvel[start:stop])):
            np.add(base_rows[j], rows[j], out=sig_buf)
            sig = Signals(*sig_cols, r, rv)
            tails = tail_v[j]
            for effect, p in effects:
                out = effect.force(sig, p)
                for col, field_i in columns:
                    value = out[field_i]
                    if value is not _ZERO:
                        tails[col] += value
            np.matmul(first if (start + j) % period == 0 else step, row_v[j], out=head_v[j + 1])
        _chunk_done(rows, nx, start, stop, period, forces_t, snaps_t)
