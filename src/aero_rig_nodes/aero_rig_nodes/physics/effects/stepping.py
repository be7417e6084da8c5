"""Stepping kernels for the held nonlinear effect forces (``feedback_loop``, which the simulator calls).

The force-driven part of the state steps as one fused map per (sub)step,

    x(k+1) = M_k [x(k); f(k)],    M_k = [Ad_k | Bf],

with f(k) the effects' forces (``Effect.force``, the one definition of each effect's
physics) at the signals base(k) + x(k)[:4] (``base``: the road's response of the four
mechanical states). ``Ad_k`` is ``first`` on every ``period``-th step, ``step`` otherwise.

The arithmetic is tiny (n ~ 6 states); the cost is Python's and numpy's overhead per
step, so the kernels keep the per-step calls few and allocate nothing per step that
they can avoid:

* ``_step_one`` (a single variant): numpy scalars, one matrix-vector product per step,
  about 2.4 times faster than stepping (1,) arrays. The signals are ``np.float64``, not
  Python floats: an effect sees numpy's semantics as on arrays (an overflowing ``c ** 3``
  is inf with a RuntimeWarning, not an OverflowError).
* ``_step_batch`` (K >= 2 variants): (K,) arrays, the signals written in place into one
  preallocated buffer; a step costs about 1.4 times a single variant's, whatever K
  (variant by variant would cost K times).

Both keep a chunk of steps in one buffer (``_Chunk``: row j = [x(k); f(k)]), with the
per-row views made once: the map writes x(k+1) straight into the next row, the forces
accumulate in place, and the forces and snapshots leave a chunk at a time.

Quiet stretches: an effect's force is often exactly zero for long stretches (a bump stop
out of contact). After a few steps without any force, the kernels step on with the force
zero (the map only) and evaluate the effects once on the whole stretch (arrays), keeping
it up to the first step with a force. The states are stepped by the same maps either way,
so this changes no result; a quiet step costs about a quarter of a step.

Both kernels do the same arithmetic, except that numpy rounds some functions differently
on a scalar and on an array (``x ** 3``: ~1e-16 relative), so a variant alone and the same
variant in a batch can differ in the last bits.
"""

from __future__ import annotations

from functools import partial
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from .base import Effect, Forces, Signals

__all__ = ["held_forces", "feedback_loop"]

_N_MECH = 4
_ZERO = Forces._field_defaults["suspension_N"]  # the default "no force" of every Forces field
_CHUNK = 4096  # steps per buffer (and rows converted to Python objects at a time: bounded memory)
_F64 = np.float64
# Quiet stretches: tried after _QUIET_STEPS steps without a force (a batch looks back every
# _QUIET_BATCH steps: its test, an array reduction, costs a third of a step), _SPAN_MIN steps
# long, doubled up to _SPAN_MAX while they stay quiet.
_QUIET_STEPS, _QUIET_BATCH, _SPAN_MIN, _SPAN_MAX = 4, 16, 16, 256

EffectParams = Sequence[tuple[Effect, Mapping[str, Any]]]
Map = Callable[[NDArray[np.float64], NDArray[np.float64]], Any]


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
    if any(effect.stick_slip for effect, _ in effects[0]):
        _step_stick(effects, step, first, base, road, rvel, columns, period, forces,
                    None if snaps is None else snaps)
        return forces, snaps
    if k_var == 1:
        _step_one(effects[0], step[0], first[0], base[0], road, rvel, columns, period, forces[0],
                  None if snaps is None else snaps[0])
    else:
        batched = [(effect, {name: np.array([variant[j][1][name] for variant in effects]) for name in p0})
                   for j, (effect, p0) in enumerate(effects[0])]
        _step_batch(batched, step, first, base, road, rvel, columns, period, forces.transpose(1, 0, 2),
                    None if snaps is None else snaps.transpose(1, 0, 2))
    return forces, snaps


class _Chunk:
    """Up to ``size`` steps in one buffer: row j = [x(k); f(k)] of the chunk's j-th step,
    (n + nf,) for one variant, (K, n + nf) for K; row ``size`` takes the state after them.

    ``maps[k % period == 0]`` writes x(k+1) from row j into row j + 1 (``operands[j]`` to
    ``heads[j + 1]``). The views are made once: a view costs about what a step's product does.
    """

    def __init__(self, size: int, n_var: int | None, nx: int, nf: int, maps: tuple[Map, Map], period: int) -> None:
        self.nx, self.maps, self.period = nx, maps, period
        if n_var is None:
            self.rows = np.zeros((size + 1, nx + nf))
            self.operands = list(self.rows)
            self.heads = [r[:nx] for r in self.rows]
        else:
            self.rows = np.zeros((size + 1, n_var, nx + nf))
            self.operands = list(self.rows[..., None])        # (K, n + nf, 1): matmul's column vectors
            self.heads = [op[:, :nx] for op in self.operands]

    def is_quiet(self, j: int, steps: int) -> bool:
        """Whether the ``steps`` steps before row j had no force."""
        return j >= steps and not self.rows[j - steps:j, ..., self.nx:].any()

    def quiet_stretch(self, effects: EffectParams, columns: list[tuple[int, int]], j: int, span: int,
                      start: int, base: NDArray[np.float64], road: NDArray[np.float64],
                      rvel: NDArray[np.float64]) -> int:
        """How many of the ``span`` steps from row j (step ``start + j``) have no force, the
        states stepped with the force zero (the rows after the first with a force are to be
        stepped again). ``base``, ``road``, ``rvel``: the chunk's rows of them."""
        maps, period, operands, heads = self.maps, self.period, self.operands, self.heads
        for i in range(j, j + span):
            maps[(start + i) % period == 0](operands[i], heads[i + 1])
        mech = self.rows[j:j + span, ..., :_N_MECH] + base[j:j + span]      # (span, [K,] 4)
        n_var = 1 if mech.ndim == 2 else mech.shape[1]
        # One call per effect on the stretch, as 1-D arrays (step-major, the variants within).
        sig = Signals(*mech.reshape(span * n_var, _N_MECH).T, np.repeat(road[j:j + span], n_var),
                      np.repeat(rvel[j:j + span], n_var))
        zero = span
        for effect, p in effects:
            out = effect.force(sig, {name: np.tile(v, span) if np.ndim(v) else v for name, v in p.items()})
            for _, field_i in columns:
                value = out[field_i]
                if value is not _ZERO:
                    hit = np.flatnonzero(np.broadcast_to(value, (span * n_var,))[:zero * n_var])
                    if hit.size:
                        zero = int(hit[0]) // n_var
        return zero

    def flush(self, start: int, stop: int, forces: NDArray[np.float64], snaps: NDArray[np.float64] | None) -> None:
        """Steps ``start:stop`` are done: out go their forces and the states at their
        ``period``-th steps (``forces``, ``snaps`` step-major), the next state moves to row 0
        and the forces are zeroed."""
        n, nx = stop - start, self.nx
        forces[start:stop] = self.rows[:n, ..., nx:]
        if snaps is not None:
            ks = np.arange(start + -start % self.period, stop, self.period)
            snaps[ks // self.period] = self.rows[ks - start, ..., :nx]
        self.rows[0] = self.rows[n]
        self.rows[..., nx:] = 0.0


def _step_one(effects: EffectParams, step: NDArray[np.float64], first: NDArray[np.float64],
              base: NDArray[np.float64], road: NDArray[np.float64], rvel: NDArray[np.float64],
              columns: list[tuple[int, int]], period: int, forces: NDArray[np.float64],
              snaps: NDArray[np.float64] | None) -> None:
    """One variant: ``forces`` (N, nf) and ``snaps`` (N // period, n) filled in place."""
    n_steps = base.shape[0]
    nx = step.shape[0]
    size = max(min(_CHUNK, n_steps), 1)
    # Bound methods: a little faster than np.dot, the same product.
    buf = _Chunk(size, None, nx, len(columns), (step.dot, first.dot), period)
    rows, heads, maps = buf.operands, buf.heads, buf.maps
    mechs = [r[:_N_MECH] for r in rows]
    tail = [(nx + col, field_i) for col, field_i in columns]
    quiet, span = 0, _SPAN_MIN
    for start in range(0, n_steps, size):
        stop = min(start + size, n_steps)
        base_c, road_c, rvel_c = base[start:stop], road[start:stop], rvel[start:stop]
        skip_to = 0
        for j, (b0, b1, b2, b3), r, rv in zip(range(size), base_c.tolist(), list(road_c), list(rvel_c)):
            if j < skip_to:
                continue
            if quiet >= _QUIET_STEPS:
                tried = min(span, stop - start - j)
                zero = buf.quiet_stretch(effects, columns, j, tried, start, base_c, road_c, rvel_c)
                skip_to = j + zero
                if zero == tried:  # quiet throughout: on, trying longer stretches
                    span = min(2 * span, _SPAN_MAX)
                    continue
                quiet, span = 0, _SPAN_MIN
                if zero:
                    continue
            row = rows[j]
            m0, m1, m2, m3 = mechs[j].tolist()
            sig = Signals(_F64(b0 + m0), _F64(b1 + m1), _F64(b2 + m2), _F64(b3 + m3), r, rv)
            quiet += 1
            for effect, p in effects:
                out = effect.force(sig, p)
                for i, field_i in tail:
                    value = out[field_i]
                    if value is not _ZERO:
                        row[i] += value
                        if value:
                            quiet = 0
            maps[(start + j) % period == 0](row, heads[j + 1])
        buf.flush(start, stop, forces, snaps)


def _step_batch(effects: EffectParams, step: NDArray[np.float64], first: NDArray[np.float64],
                base: NDArray[np.float64], road: NDArray[np.float64], rvel: NDArray[np.float64],
                columns: list[tuple[int, int]], period: int, forces: NDArray[np.float64],
                snaps: NDArray[np.float64] | None) -> None:
    """K variants together (``effects``' parameters as (K,) arrays): ``forces`` (N, K, nf)
    and ``snaps`` (N // period, K, n) filled in place."""
    k_var, n_steps, _ = base.shape
    nx, nw = step.shape[1], step.shape[2]
    size = max(min(_CHUNK, n_steps), 1)
    buf = _Chunk(size, k_var, nx, nw - nx, (_product(step), _product(first)), period)
    rows, operands, heads, maps = list(buf.rows), buf.operands, buf.heads, buf.maps
    tails = [[r[:, nx + col] for col, _ in columns] for r in buf.rows]
    # The signals: a whole row plus the road's response laid out as a row (one contiguous add;
    # a (4, K) view of the rows would make it twice as slow), into one buffer, whose columns
    # the Signals view (the effects are memoryless: their forces are taken before the next
    # step overwrites it).
    base_rows = np.zeros((size, k_var, nw))
    sig_buf = np.empty((k_var, nw))
    sig_cols = tuple(sig_buf[:, i] for i in range(_N_MECH))
    span = _SPAN_MIN
    for start in range(0, n_steps, size):
        stop = min(start + size, n_steps)
        base_rows[:stop - start, :, :_N_MECH] = base[:, start:stop].transpose(1, 0, 2)
        road_c, rvel_c = road[start:stop], rvel[start:stop]
        skip_to = 0
        for j, r, rv in zip(range(size), list(road_c), list(rvel_c)):
            if j < skip_to:
                continue
            if j % _QUIET_BATCH == 0 and buf.is_quiet(j, _QUIET_BATCH):
                tried = min(span, stop - start - j)
                zero = buf.quiet_stretch(effects, columns, j, tried, start, base_rows[..., :_N_MECH], road_c,
                                         rvel_c)
                skip_to = j + zero
                span = min(2 * span, _SPAN_MAX) if zero == tried else _SPAN_MIN
                if zero:
                    continue
            np.add(base_rows[j], rows[j], out=sig_buf)
            sig = Signals(*sig_cols, r, rv)
            tail = tails[j]
            for effect, p in effects:
                out = effect.force(sig, p)
                for col, field_i in columns:
                    value = out[field_i]
                    if value is not _ZERO:
                        tail[col] += value
            maps[(start + j) % period == 0](operands[j], heads[j + 1])
        buf.flush(start, stop, forces, snaps)


def _step_stick(effects: Sequence[EffectParams], step: NDArray[np.float64], first: NDArray[np.float64],
                base: NDArray[np.float64], road: NDArray[np.float64], rvel: NDArray[np.float64],
                columns: list[tuple[int, int]], period: int, forces: NDArray[np.float64],
                snaps: NDArray[np.float64] | None) -> None:
    """K variants with stick-slip friction (``stiction``): ``forces`` (K, N, nf), ``snaps``
    (K, N // period, n) in place, variant by variant (``_stick_one``)."""
    for i, variant in enumerate(effects):
        _stick_one(variant, step[i], first[i], base[i], road, rvel, columns, period, forces[i],
                   None if snaps is None else snaps[i])


def _stick_one(effects: EffectParams, step: NDArray[np.float64], first: NDArray[np.float64],
               base: NDArray[np.float64], road: NDArray[np.float64], rvel: NDArray[np.float64],
               columns: list[tuple[int, int]], period: int, forces: NDArray[np.float64],
               snaps: NDArray[np.float64] | None) -> None:
    """One variant with stick-slip friction. The other effects' forces are held as elsewhere;
    then the contacts' forces are solved over the step (``stiction.Contacts``): their sliding
    velocities at the step's end are affine in the forces, v = v_free + G f. Per step two
    small products in numpy, the rest on Python floats (no quiet stretches: friction is
    seldom zero)."""
    from .base import FORCE_FIELDS
    from .stiction import Contacts

    n_steps, nx = base.shape[0], step.shape[0]
    contacts = Contacts(effects, {FORCE_FIELDS[field_i]: nx + col for col, field_i in columns})
    explicit = [(e, p) for e, p in effects if not e.stick_slip]
    (rows_step, gains_step), (rows_first, gains_first) = (contacts.velocity_map(m) for m in (step, first))
    rows, gains = (rows_step, rows_first), (gains_step, gains_first)   # v(k+1) from [x; f]
    v_road = np.vstack([base[1:], base[-1:]]) @ contacts.selector       # (N, ne): the road's part at k+1
    cols = contacts.columns
    x = np.zeros(nx)
    z = np.zeros(nx + len(columns))
    for k in range(n_steps):
        if snaps is not None and k % period == 0:
            snaps[k // period] = x
        z[:nx] = x
        z[nx:] = 0.0
        if explicit:
            m0, m1, m2, m3 = (base[k] + x[:_N_MECH]).tolist()
            sig = Signals(_F64(m0), _F64(m1), _F64(m2), _F64(m3), road[k], rvel[k])
            for effect, p in explicit:
                out = effect.force(sig, p)
                for col, field_i in columns:
                    if out[field_i] is not _ZERO:
                        z[nx + col] += out[field_i]
        which = 1 if k % period == 0 else 0
        held = contacts.solve((rows[which] @ z + v_road[k]).tolist(), gains[which])
        for col, f in zip(cols, held):
            z[col] += f
        forces[k] = z[nx:]
        x = (first if which else step) @ z


def _product(m: NDArray[np.float64]) -> Map:
    """(x, out) -> out = m @ x for stacked m (K, n, n + nf) and x (K, n + nf, 1)."""
    return partial(np.matmul, m)  # out passed by position: a little faster than a lambda


def feedback_loop(sims: Sequence["EffectSimulator"], base: NDArray[np.float64], road: NDArray[np.float64],
                   rvel: NDArray[np.float64], matrices: tuple[NDArray[np.float64], ...] | None = None,
                   period: int = 1) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """The nonlinear forces step by step: x_f(k+1) = Ad x_f(k) + Bf f(k), x = x_lin + x_f.

    Only the force-driven part x_f is stepped here (the road response ``base`` came
    from the modal simulator), by ``stepping.held_forces``; all variants advance together.
    ``matrices = (Ad, Ad_first, Bf)`` (each stacked over the variants) make the step
    periodic: ``Ad_first`` on every ``period``-th step (the sampled aero loop's tick
    boundary); then the state at those steps is returned too, (K, N / period, n).
    Returns the forces (K, N, nf) in the order of ``sims[0]._used``.
    """
    used = sims[0]._used
    if matrices is None:
        ad = np.stack([s._ad for s in sims])                               # (K, n, n)
        bf = np.stack([s._bd[:, [2 + j for j in used]] for s in sims])     # (K, n, nf)
        ad_first = ad
    else:
        ad, ad_first, bf = matrices
    step = np.concatenate([ad, bf], axis=2)                                # (K, n, n + nf): [Ad | Bf]
    first = step if ad_first is ad else np.concatenate([ad_first, bf], axis=2)
    return held_forces([s._nonlinear for s in sims], step, first, base, road, rvel, used, period,
                       snapshots=matrices is not None)
