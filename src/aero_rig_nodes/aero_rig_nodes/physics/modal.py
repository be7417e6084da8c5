"""Fast exact simulation of a linear discrete-time system by modal decomposition.

Why: an hour of 1 kHz input (3.6 M samples) must run in well under a second.
A Python loop per sample costs ~seconds, ``lsim`` worse. Diagonalising
``x[k+1] = A x[k] + B0 u[k] + B1 u[k+1]`` into decoupled first-order modes
turns it into a handful of ``scipy.signal.lfilter`` calls (C loops), run in
chunks so memory stays bounded whatever the input length.

Exact discretisation of a continuous system (``discretise_exact``): ZOH
(input held between samples, what the node graph does) or FOH (input linear
between samples, what ``control.forced_response`` assumes).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import PhysicsError

if TYPE_CHECKING:
    import control

__all__ = ["Hold", "DiscreteMatrices", "discretise_exact", "ModalSimulator"]

Hold = Literal["zoh", "foh"]
DiscreteMatrices = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def discretise_exact(a: ArrayLike, b: ArrayLike, dt_s: float, hold: Hold = "zoh") -> DiscreteMatrices:
    """(Ad, B0, B1) with x[k+1] = Ad x[k] + B0 u[k] + B1 u[k+1], exact for the hold.

    ZOH: B1 = 0. FOH (input linear between samples): block matrix exponential
    as in ``control.forced_response``.
    """
    a, b = np.atleast_2d(np.asarray(a, float)), np.atleast_2d(np.asarray(b, float))
    n, m = b.shape
    if hold == "zoh":
        from scipy.linalg import expm  # here: a rig node that never discretises does not load it (~0.3 s)

        e = expm(np.block([[a, b], [np.zeros((m, n + m))]]) * dt_s)
        return e[:n, :n], e[:n, n:], np.zeros((n, m))
    if hold != "foh":
        raise PhysicsError(f"hold = {hold!r}: must be 'zoh' or 'foh'")
    blk = np.zeros((n + 2 * m, n + 2 * m))
    blk[:n, :n], blk[:n, n:n + m], blk[n:n + m, n + m:] = a * dt_s, b * dt_s, np.eye(m)
    from scipy.linalg import expm

    e = expm(blk)
    b1 = e[:n, n + m:]
    return e[:n, :n], e[:n, n:n + m] - b1, b1


class ModalSimulator:
    """y[k] = C x[k] + D u[k],  x[k+1] = A x[k] + B0 u[k] + B1 u[k+1], run mode by mode.

    A must be diagonalisable with a reasonably conditioned eigenvector matrix
    (true for any physical quarter car; checked, ``PhysicsError`` otherwise).
    Real eigenvalues give real first-order filters; of each complex-conjugate
    pair only one is filtered (complex) and twice its real part kept.
    """

    def __init__(self, a: ArrayLike, b0: ArrayLike, c: ArrayLike, d: ArrayLike,
                 b1: ArrayLike | None = None, *, max_condition: float = 1e8) -> None:
        a = np.atleast_2d(np.asarray(a, float))
        b0 = np.atleast_2d(np.asarray(b0, float))
        self._c, self._d = np.atleast_2d(np.asarray(c, float)), np.atleast_2d(np.asarray(d, float))
        self._has_b1 = b1 is not None and np.any(np.asarray(b1) != 0.0)
        lam, vec = np.linalg.eig(a)
        cond = np.linalg.cond(vec)
        if not np.isfinite(cond) or cond > max_condition:
            raise PhysicsError(f"modal simulation: eigenvector matrix condition {cond:.3g} "
                               f"> {max_condition:.3g} (repeated or defective modes)")
        vinv = np.linalg.inv(vec)
        lam, keep, weight = self._representatives(lam)
        real_vectors = np.all(vec[:, keep].imag == 0.0, axis=0)
        is_real = (weight == 1.0) & (lam[keep].imag == 0.0) & real_vectors
        # Real modes first, then one member of each complex pair (or a mode that needs complex maths).
        order = np.concatenate([keep[is_real], keep[~is_real]])
        w = np.concatenate([weight[is_real], weight[~is_real]])
        nr = int(is_real.sum())
        self._lam_r, self._lam_c = lam[order[:nr]].real, lam[order[nr:]]
        vinv_k = vinv[order]
        g0 = vinv_k @ b0
        self._g0r, self._g0c = g0[:nr].real.copy(), g0[nr:]
        self._g1 = None
        if self._has_b1:
            g1 = vinv_k @ np.atleast_2d(np.asarray(b1, float))
            self._g1, self._g1r, self._g1c = g1, g1[:nr].real.copy(), g1[nr:]
        h = (self._c @ vec[:, order]) * w
        # Output matrix acting on [q (real modes); Re q, Im q (complex modes)]:
        # Re(h q) = Re(h) Re(q) - Im(h) Im(q).
        cols = [h[:, i].real for i in range(nr)]
        for i in range(nr, order.size):
            cols += [h[:, i].real, -h[:, i].imag]
        self._h_real = np.column_stack(cols) if cols else np.zeros((self._c.shape[0], 0))
        self._vinv = vinv_k
        self.n_inputs, self.n_outputs = b0.shape[1], self._c.shape[0]

    @classmethod
    def from_statespace(cls, sysd: control.StateSpace) -> "ModalSimulator":
        """From a discrete ``control.StateSpace`` (standard y = C x + D u)."""
        return cls(sysd.A, sysd.B, sysd.C, sysd.D)

    @staticmethod
    def _representatives(lam: NDArray[np.complex128]
                         ) -> tuple[NDArray[np.complex128], NDArray[np.intp], NDArray[np.float64]]:
        """Cleaned eigenvalues, indices of real modes and of the Im > 0 member of each pair,
        and each kept mode's output weight (1 real, 2 pair)."""
        scale = max(1.0, float(np.max(np.abs(lam)))) if lam.size else 1.0
        is_real = np.abs(lam.imag) <= 1e-12 * scale
        lam = np.where(is_real, lam.real + 0j, lam)
        keep = np.flatnonzero(is_real | (lam.imag > 0))
        if 2 * keep.size - np.count_nonzero(is_real) != lam.size:
            raise PhysicsError("modal simulation: unpaired complex eigenvalue")
        return lam, keep, np.where(is_real[keep], 1.0, 2.0)

    def run(self, u: ArrayLike, x0: ArrayLike | None = None, *, chunk: int = 1 << 15) -> NDArray[np.float64]:
        """Outputs (N, p) for inputs ``u`` (N, m) [or (N,) if m == 1], from state ``x0``.

        The result is a transposed view of a (p, N) array, so each output column is contiguous.
        """
        u = np.asarray(u, float)
        u = u.reshape(-1, 1) if u.ndim == 1 else u
        if u.shape[1] != self.n_inputs:
            raise PhysicsError(f"modal simulation: input has {u.shape[1]} columns, system {self.n_inputs}")
        n = u.shape[0]
        q = np.zeros(self._vinv.shape[0], complex) if x0 is None else self._vinv @ np.asarray(x0, float)
        y = np.empty((self.n_outputs, n))  # output-major: contiguous writes; returned transposed
        for start in range(0, n, chunk):
            stop = min(start + chunk, n)
            y[:, start:stop], q = self._run_chunk(u, start, stop, q)
        return y.T

    def _run_chunk(self, u: NDArray[np.float64], start: int, stop: int,
                   q0: NDArray[np.complex128]) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
        """Filter each mode over u[start:stop]; outputs = H [real modes; Re, Im of pairs] + D u.

        Mode-major layout (one contiguous row per mode) keeps lfilter from copying.
        """
        from scipy.signal import lfilter  # here, not at import: scipy.signal costs a node ~1 s to load

        ut = np.ascontiguousarray(u[start:stop].T)  # (m, chunk): BLAS-friendly
        wr, wc = _mul(self._g0r, ut), _cmul(self._g0c, ut)
        if self._g1 is not None:
            nxt = u[start + 1:stop + 1]
            if nxt.shape[0] < ut.shape[1]:  # after the last sample: only affects the final state
                nxt = np.vstack([nxt, u[-1:]])
            nxt = np.ascontiguousarray(nxt.T)
            wr += _mul(self._g1r, nxt)
            wc += _cmul(self._g1c, nxt)
        modal = np.empty((self._h_real.shape[1], ut.shape[1]))
        q_end = np.empty_like(q0)
        nr = wr.shape[0]
        for i, lam in enumerate(self._lam_r):
            modal[i], zf = lfilter([0.0, 1.0], [1.0, -lam], wr[i], zi=[q0[i].real])
            q_end[i] = zf[0]
        for j, lam in enumerate(self._lam_c):
            qj, zf = lfilter([0.0, 1.0], [1.0, -lam], wc[j], zi=[q0[nr + j]])
            modal[nr + 2 * j], modal[nr + 2 * j + 1] = qj.real, qj.imag
            q_end[nr + j] = zf[0]
        return _mul(self._h_real, modal) + _mul(self._d, ut), q_end


def _mul(g: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Small (p x m) times long (m x N) product without BLAS.

    The inner dimension is a handful of modes; multithreaded BLAS on a loaded
    2-core machine made these products 3-5x slower than einsum's plain loop.
    """
    return np.einsum("ij,jk->ik", g, u)


def _cmul(g: NDArray[np.complex128], u: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Complex @ real as two real products (numpy's mixed-type matmul is ~100x slower)."""
    out = np.empty((g.shape[0], u.shape[1]), complex)
    out.real, out.imag = _mul(np.ascontiguousarray(g.real), u), _mul(np.ascontiguousarray(g.imag), u)
    return out
