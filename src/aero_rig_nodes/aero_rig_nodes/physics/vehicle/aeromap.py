"""Steady aero map: downforce per axle from front and rear ride height, speed and density.

    F_axle(rh_f, rh_r, V, rho) = table_axle(clip(rh_f), clip(rh_r)) * (V / V_ref)^2 * rho / rho_ref

* The table is interpolated by ``scipy.interpolate.RectBivariateSpline`` (cubic by
  default, degree lowered where the grid has too few points); ride heights outside the
  grid are **clipped to its edges**, as rig software does, so the force is flat there.
  At one point (``table_at``, the loaders' per-tick path) the same spline is evaluated as
  its polynomial on the point's knot cell (``_CellPolynomials``): one small product for
  both axles, equal to fitpack's evaluation to rounding (tested).
* Ride height = height of the body at the axle line (on the centre line) minus the road
  under that axle, which on the rig is the mean of that axle's two posts.
* Forces act at the axle lines on the centre line; aero balance = front / total.
* What the map contains (no double counting with the wings): the whole car's steady
  downforce (floor, body and both wings, wings at their trim incidence, with the
  wings' own ride-height sensitivity), measured at fixed wing incidence. The change of
  wing incidence with body pitch is not in it: that comes from the wings' Theodorsen
  circulatory term (``wings``), whose zero-frequency limit is the quasi-steady
  incidence stiffness. A map measured by pitching the whole car (wings included) must
  have the wings' quasi-steady incidence term (lift slope * q * S * delta-pitch per wing,
  split to the axles by the lever rule) taken out first; the packaged maps are built that way.

Linearised about trim it gives the aero stiffness dF_axle / d rh [N/m] (ground effect:
negative when downforce grows as the car goes down, i.e. a destabilising spring).
"""

from __future__ import annotations

from bisect import bisect_right
from functools import cached_property
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .params import AeroMapParams

if TYPE_CHECKING:  # scipy.interpolate is loaded by the maps that use it (a post needs none)
    from scipy.interpolate import RectBivariateSpline

__all__ = ["AeroMap", "AeroMapLinear"]


class AeroMapLinear(NamedTuple):
    """The map at one point: forces [N], balance [-], stiffness [[dFf/drhf, dFf/drhr], [dFr/.., ..]] [N/m]."""

    front_N: float
    rear_N: float
    balance_front: float
    stiffness_Npm: NDArray[np.float64]


def _basis_pieces(knots: NDArray[np.float64], degree: int) -> tuple[list[float], NDArray[np.float64]]:
    """(starts, coefficients): each knot interval's left end and, on it, every B-spline of the
    basis as a polynomial in (x - start), highest power first: (n_intervals, degree + 1, n_basis)."""
    from scipy.interpolate import BSpline, PPoly

    unit = np.eye(knots.size - degree - 1)
    pieces = [PPoly.from_spline(BSpline(knots, row, degree)) for row in unit]
    keep = np.flatnonzero(np.diff(pieces[0].x) > 0)          # the intervals of non-zero length
    coeffs = np.stack([p.c[:, keep] for p in pieces], axis=-1)  # (degree + 1, n_intervals, n_basis)
    return pieces[0].x[keep].tolist(), coeffs.transpose(1, 0, 2)


class _CellPolynomials:
    """Both axles' splines (same knots: the same grid and degrees) as one polynomial per knot
    cell: S(f, r) = sum_mn a_mn (f - f_i)^m (r - r_j)^n, a from the B-spline coefficients."""

    def __init__(self, splines: list["RectBivariateSpline"]) -> None:
        (tx, ty), (kx, ky) = splines[0].get_knots(), splines[0].degrees
        self.degrees = (kx, ky)
        self.starts_f, px = _basis_pieces(tx, kx)
        self.starts_r, py = _basis_pieces(ty, ky)
        c = np.stack([s.get_coeffs().reshape(px.shape[-1], py.shape[-1]) for s in splines])  # (2, n_bf, n_br)
        cells = np.einsum("amx,sxy,bny->abmns", px, c, py)       # (n_cells_f, n_cells_r, kx+1, ky+1, 2)
        self._cells = cells.reshape(cells.shape[0], cells.shape[1], -1, 2)

    def at(self, f: float, r: float) -> tuple[float, float]:
        """Both splines at a point inside the grid."""
        i, j = bisect_right(self.starts_f, f) - 1, bisect_right(self.starts_r, r) - 1
        pf, pr = _powers(f - self.starts_f[i], self.degrees[0]), _powers(r - self.starts_r[j], self.degrees[1])
        front, rear = (np.array([a * b for a in pf for b in pr]) @ self._cells[i, j]).tolist()
        return front, rear


def _powers(d: float, degree: int) -> list[float]:
    """[d^degree, ..., d, 1]."""
    out = [1.0]
    for _ in range(degree):
        out.append(out[-1] * d)
    return out[::-1]


class AeroMap:
    """Evaluable steady map (forces in N, ride heights in m, positive down / up)."""

    def __init__(self, params: AeroMapParams) -> None:
        from scipy.interpolate import RectBivariateSpline

        self.params = params
        self.front_grid_m = np.asarray(params.front_ride_height_m, float)
        self.rear_grid_m = np.asarray(params.rear_ride_height_m, float)
        shape = (self.front_grid_m.size, self.rear_grid_m.size)
        degree = 3 if params.interpolation == "cubic" else 1
        kx, ky = min(degree, shape[0] - 1), min(degree, shape[1] - 1)
        self._splines = [RectBivariateSpline(self.front_grid_m, self.rear_grid_m,
                                             np.asarray(values, float).reshape(shape), kx=kx, ky=ky, s=0)
                         for values in (params.front_downforce_N, params.rear_downforce_N)]
        self._lo = (float(self.front_grid_m[0]), float(self.rear_grid_m[0]))
        self._hi = (float(self.front_grid_m[-1]), float(self.rear_grid_m[-1]))

    def scale(self, speed_mps: float, density_kgpm3: float) -> float:
        """(V / V_ref)^2 rho / rho_ref: the dynamic-pressure ratio to the table's."""
        p = self.params
        return (speed_mps / p.reference_speed_mps) ** 2 * density_kgpm3 / p.reference_density_kgpm3

    def clip(self, front_m: ArrayLike, rear_m: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return (np.clip(np.asarray(front_m, float), self._lo[0], self._hi[0]),
                np.clip(np.asarray(rear_m, float), self._lo[1], self._hi[1]))

    def downforce_N(self, front_m: ArrayLike, rear_m: ArrayLike, speed_mps: float,
                    density_kgpm3: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(front, rear) axle downforce [N] at the given ride heights (clipped to the grid)."""
        f, r = self.clip(front_m, rear_m)
        k = self.scale(speed_mps, density_kgpm3)
        return k * self._splines[0].ev(f, r), k * self._splines[1].ev(f, r)

    def downforce_at(self, front_m: float, rear_m: float, speed_mps: float,
                     density_kgpm3: float) -> tuple[float, float]:
        """``downforce_N`` at one point, as floats (no array work)."""
        k = self.scale(speed_mps, density_kgpm3)
        front, rear = self.table_at(front_m, rear_m)
        return k * front, k * rear

    def table_at(self, front_m: float, rear_m: float) -> tuple[float, float]:
        """The table's (front, rear) [N] at one point (clipped to the grid), at its reference
        speed and density: the loaders' per-tick path, which keeps the scale of its speed."""
        f = min(max(float(front_m), self._lo[0]), self._hi[0])
        r = min(max(float(rear_m), self._lo[1]), self._hi[1])
        return self._cell_polynomials.at(f, r)

    @cached_property
    def _cell_polynomials(self) -> _CellPolynomials:
        return _CellPolynomials(self._splines)

    def linearise(self, front_m: float, rear_m: float, speed_mps: float, density_kgpm3: float) -> AeroMapLinear:
        """Forces, balance and the 2x2 stiffness (spline derivatives) at one point.

        On the grid edge the clipped map is flat outward; the one-sided derivative of the
        spline is used there (the linear model does not see the clip).
        """
        f, r = (float(v) for v in self.clip(front_m, rear_m))
        k = self.scale(speed_mps, density_kgpm3)
        forces = [k * float(s.ev(f, r)) for s in self._splines]
        stiff = k * np.array([[self._slope(s, f, r, 0), self._slope(s, f, r, 1)] for s in self._splines])
        total = forces[0] + forces[1]
        return AeroMapLinear(forces[0], forces[1], forces[0] / total if total else float("nan"), stiff)

    def _slope(self, spline: RectBivariateSpline, f: float, r: float, axis: int) -> float:
        """dF/d rh along ``axis``: the spline's derivative (cubic), or a central difference
        inside the grid (linear: fitpack has no derivative of a degree-1 spline)."""
        if spline.degrees[axis] > 1:
            return float(spline.ev(f, r, dx=1 - axis, dy=axis))
        h = 1e-6
        p = np.array([f, r])
        lo, hi = p.copy(), p.copy()
        lo[axis], hi[axis] = max(p[axis] - h, self._lo[axis]), min(p[axis] + h, self._hi[axis])
        return float((spline.ev(*hi) - spline.ev(*lo)) / (hi[axis] - lo[axis]))

    def spline_tck(self, axle: int) -> tuple:
        """(tx, ty, c, kx, ky) of one axle's spline, for allocation-light evaluation."""
        s = self._splines[axle]
        return (*s.tck, *s.degrees)
