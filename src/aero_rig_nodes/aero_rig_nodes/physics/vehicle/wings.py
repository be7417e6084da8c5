"""Wings on the chassis: Theodorsen's heave + pitch thin-plate theory on an inverted wing.

Classical form (Theodorsen 1935; Bisplinghoff, Ashley & Halfman 1955 ch. 5; Fung 1955
ch. 6), per span, h plunge positive DOWN, alpha pitch positive nose UP about an axis at
``a`` semichords aft of mid-chord, b = c/2, lift L positive UP:

    L = pi rho b^2 (h'' + U alpha' - b a alpha'') + 2 pi rho U b C(k) Q,
    Q = h' + U alpha + b (1/2 - a) alpha'                    (downwash at 3/4 chord)
    M = pi rho b^2 (b a h'' - U b (1/2 - a) alpha' - b^2 (1/8 + a^2) alpha'')
        + 2 pi rho U b^2 (a + 1/2) C(k) Q                    (about the axis, nose up)

**Mapping onto the inverted wing.** An inverted wing is the classical aerofoil mirrored
in the horizontal plane (inviscid flow is mirror-symmetric). Under the mirror the
classical "up" is our "down", the chord and flow directions stay: classical h (down)
= our heave z_w (up); classical L (up) = our downforce D (down); classical alpha (leading
edge up) = leading edge down = our nose-down pitch theta; classical M (nose up) = our
moment in the theta (nose-down) sense. So, with every term the same:

    D = pi rho b^2 (z_w'' + U theta' - b a theta'') + 2 pi rho U b C(k) [z_w' + U theta + b (1/2 - a) theta']

Checks: pitch held at zero gives D = (pi/4) rho c^2 z'' + pi rho c U C(k) z', the paper's
H_p(s) (Eq. 13, ``aero.heave_position_frf``); nose down raises the inverted wing's
downforce (theta > 0 -> D > 0), as it should.

**As forces at points** (what the chassis model and the loaders use), exactly equivalent:
circulatory force at the quarter chord x_qc = x_w + b (a + 1/2); apparent-mass force
m_a z_mid'' at mid-chord x_mid = x_w + a b (m_a = pi rho b^2 span); the U theta' force
m_a U theta' at the 3/4 chord x_34 = x_w - b (1/2 - a); a pure moment -m_a b^2/8 theta''.
The downwash Q is the 3/4-chord heave velocity plus U theta. The circulatory terms are
scaled by lift_slope / (2 pi) (2 pi: thin plate).

**Decisions.** (1) The wing's own pitching moment acts on the body: the three loaders
reproduce it exactly as a front/rear couple (``geometry.LoaderSplit``), like the lift's
moment about the CG. Its size is reported (physics report: wing moment / lift moment).
(2) Acceleration terms (apparent mass, symmetric matrix m_a g_mid g_mid^T + m_a b^2/8
e_theta e_theta^T) go into the plant's mass matrix: as a force computed from a sampled
acceleration they would close an algebraic loop in the node graph. Velocity and
displacement terms (circulatory, m_a U theta') go through the loaders.
(3) A heave-only wing (``incidence_from_pitch = false``, the paper's) feels the heave of
its point z - x_w theta + y_w phi and nothing else: all forces at x_w, no moment.
(4) Strip theory: each strip is lumped at its spanwise centroid (the front wing split in
halves at y = +-span/4, so roll makes opposite heave at each half: roll damping, and
the halves map onto the two front loaders). No 3-D (induced) lag, no ground effect in
the unsteady part (ground effect on the steady load is in the aero map).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..aero import TheodorsenModel, theodorsen
from .geometry import body_row
from .params import WingParams

__all__ = ["WingStrip", "strips_from_params", "strip_loads_frf"]


@dataclass(frozen=True)
class WingStrip:
    """One wing strip (a whole wing, or half of one), lumped at (x_m, y_m) from the CG."""

    name: str
    x_m: float
    y_m: float
    chord_m: float
    span_m: float
    elastic_axis_a: float = -0.5
    lift_slope_per_rad: float = 2.0 * np.pi
    lift_coefficient: float = 0.0
    incidence_from_pitch: bool = False

    @property
    def semichord_m(self) -> float:
        return 0.5 * self.chord_m

    @property
    def lift_slope_ratio(self) -> float:
        """kappa = lift slope / 2 pi: scales the circulatory terms."""
        return self.lift_slope_per_rad / (2.0 * np.pi)

    def _offset(self, forward_semichords: float) -> float:
        return self.x_m + (forward_semichords * self.semichord_m if self.incidence_from_pitch else 0.0)

    @property
    def x_quarter_chord_m(self) -> float:
        """Where the circulatory force acts (x_w for a heave-only wing)."""
        return self._offset(self.elastic_axis_a + 0.5)

    @property
    def x_three_quarter_chord_m(self) -> float:
        """Where the downwash is taken and the m_a U theta' force acts."""
        return self._offset(self.elastic_axis_a - 0.5)

    @property
    def x_mid_chord_m(self) -> float:
        """Where the apparent-mass force acts."""
        return self._offset(self.elastic_axis_a)

    def added_mass_kg(self, density_kgpm3: float) -> float:
        """m_a = pi rho b^2 span [kg] (= pi/4 rho c^2 span of the paper)."""
        return np.pi * density_kgpm3 * self.semichord_m**2 * self.span_m

    def circulatory_gain_Nspm(self, density_kgpm3: float, speed_mps: float) -> float:
        """kappa pi rho c U span [N s/m]: circulatory downforce per m/s of downwash at C = 1."""
        return self.lift_slope_ratio * np.pi * density_kgpm3 * self.chord_m * speed_mps * self.span_m

    def added_mass_matrix(self, density_kgpm3: float, n_body: int) -> NDArray[np.float64]:
        """Symmetric apparent-mass matrix on the body coordinates (n_body x n_body) [kg, kg m, kg m^2]."""
        m_a = self.added_mass_kg(density_kgpm3)
        g = body_row(self.x_mid_chord_m, self.y_m, n_body)
        out = m_a * np.outer(g, g)
        if self.incidence_from_pitch:
            out[1, 1] += m_a * self.semichord_m**2 / 8.0
        return out

    def steady_downforce_N(self, density_kgpm3: float, speed_mps: float) -> float:
        """q c span CL [N]: the wing's share of the map at trim (informational)."""
        return 0.5 * density_kgpm3 * speed_mps**2 * self.chord_m * self.span_m * self.lift_coefficient


def strips_from_params(front: WingParams, rear: WingParams) -> tuple[WingStrip, ...]:
    """The car's strips in loader order: front-left and front-right halves (or one front), rear."""
    strips: list[WingStrip] = []
    for name, w in (("front", front), ("rear", rear)):
        common = dict(chord_m=w.chord_m, elastic_axis_a=w.elastic_axis_a, lift_slope_per_rad=w.lift_slope_per_rad,
                      lift_coefficient=w.lift_coefficient, incidence_from_pitch=w.incidence_from_pitch)
        if w.halves:
            strips += [WingStrip(f"{name}_left", w.x_m, 0.25 * w.span_m, span_m=0.5 * w.span_m, **common),
                       WingStrip(f"{name}_right", w.x_m, -0.25 * w.span_m, span_m=0.5 * w.span_m, **common)]
        else:
            strips.append(WingStrip(name, w.x_m, 0.0, span_m=w.span_m, **common))
    return tuple(strips)


def strip_loads_frf(strip: WingStrip, density_kgpm3: float, speed_mps: float, freq_hz: ArrayLike,
                    model: TheodorsenModel = "exact") -> NDArray[np.complex128]:
    """(4, n_freq): downforce and moment (theta sense, about the axis) per heave and per pitch.

    Rows: D/z_w [N/m], D/theta [N/rad], M/z_w [N], M/theta [N m/rad], for harmonic heave of
    the axis z_w (up) and wing pitch theta (nose down), built from the point forces above.
    """
    w = 2.0 * np.pi * np.atleast_1d(np.asarray(freq_hz, float))
    s = 1j * w
    b, inc = strip.semichord_m, float(strip.incidence_from_pitch)
    c_k = theodorsen(w * b / speed_mps, model)
    m_a, c_a = strip.added_mass_kg(density_kgpm3), strip.circulatory_gain_Nspm(density_kgpm3, speed_mps)
    lever = {p: getattr(strip, p) - strip.x_m for p in ("x_quarter_chord_m", "x_mid_chord_m",
                                                        "x_three_quarter_chord_m")}
    out = np.zeros((4, w.size), complex)
    for col, (z, th) in enumerate(((1.0, 0.0), (0.0, 1.0))):
        if th and not inc:
            continue
        z34 = z - lever["x_three_quarter_chord_m"] * th   # rigid: z(x) = z_w - (x - x_w) theta
        zmid = z - lever["x_mid_chord_m"] * th
        circ = c_a * c_k * (s * z34 + inc * speed_mps * th)
        mass = m_a * s**2 * zmid
        vel = inc * m_a * speed_mps * s * th
        out[col] = circ + mass + vel
        out[2 + col] = (lever["x_quarter_chord_m"] * circ + lever["x_mid_chord_m"] * mass
                        + lever["x_three_quarter_chord_m"] * vel - inc * m_a * b**2 / 8.0 * s**2 * th)
    return out
