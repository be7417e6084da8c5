"""Unsteady heave aerodynamics of a thin wing: Theodorsen with Jones' C(k).

Sign convention (the one used everywhere in ``physics``): heave ``y`` is
positive UP; the aerodynamic force increment ``L`` of paper Eq. 13,

    L = (pi/4) rho c^2 span * y'' + pi rho c U span * C(k) * y'      [N],

is positive DOWN (downforce direction). It opposes the motion: a wing moving
up sees the flow from above, its effective incidence falls, and so does its
lift, i.e. the downforce grows. Hence ``H_p(s) = L/Y`` (Eq. 24) is
"downforce increment per metre of upward heave": an added mass
``m_a = pi/4 rho c^2 span`` and a circulatory damper ``c_a C(s)`` with
``c_a = pi rho c U span`` acting on the absolute heave velocity.

The paper's Bode plots (Table 5, Figs. 14-15, 21-22) show ``-H_p``: lift
positive up per upward heave, phase -90 deg at low frequency rising towards
0 deg at high frequency. ``paper_bode`` returns that convention explicitly.

C(k) (Eqs. 18-22) is R.T. Jones' two-lag approximation
``1 - 0.165/(1 - j a1/k) - 0.335/(1 - j a2/k)`` with k = omega c / (2 U)
(Eq. 17). The extracted text lost the comparison signs; the standard
assignment is used: a1 = 0.045, a2 = 0.30 for k <= 0.5 and a1 = 0.041,
a2 = 0.32 for k > 0.5. Switching sets with frequency is not LTI, so time-domain
models use ONE set (default: the k <= 0.5 set, since a quarter car's modes at
50 m/s sit at k ~ 0.003-0.1); frequency responses may use the piecewise one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ParameterError
from .params import WingParams

if TYPE_CHECKING:  # python-control and scipy.special are imported where used (process start-up)
    import control

__all__ = [
    "JonesCoefficients", "JONES_LOW_K", "JONES_HIGH_K", "K_SWITCH", "JONES_WEIGHTS", "JONES_FEEDTHROUGH", "TheodorsenModel",
    "TimeDomainModel", "time_domain_coefficients", "reduced_frequency", "reduced_time_s", "added_mass_kg",
    "added_mass_downforce_N", "circulatory_damping_Nspm", "jones_polynomials", "theodorsen_exact", "theodorsen_jones",
    "theodorsen", "theodorsen_tf", "circulatory_ss", "heave_position_frf",
    "heave_acceleration_frf", "paper_bode", "steady_downforce_N", "lift_coefficient_from_downforce",
]


class JonesCoefficients(NamedTuple):
    """Lag coefficients of Jones' C(k) (Eq. 18); the numerators 0.165/0.335 are fixed."""

    a1: float
    a2: float


JONES_LOW_K = JonesCoefficients(0.045, 0.30)
JONES_HIGH_K = JonesCoefficients(0.041, 0.32)
K_SWITCH = 0.5
# C = 0.5 + 0.165 a1/(x + a1) + 0.335 a2/(x + a2): the wake lags' weights and the feedthrough.
JONES_WEIGHTS = (0.165, 0.335)
JONES_FEEDTHROUGH = 0.5

TheodorsenModel = Literal["jones_low_k", "jones_high_k", "jones_piecewise", "exact", "quasi_steady"]
TimeDomainModel = Literal["jones_low_k", "jones_high_k", "quasi_steady"]
_TIME_DOMAIN = {"jones_low_k": JONES_LOW_K, "jones_high_k": JONES_HIGH_K, "quasi_steady": None}


def reduced_time_s(wing: WingParams) -> float:
    """k_r = c / (2U) [s]: the half-chord transit time; k = k_r * omega (Eq. 17)."""
    return wing.chord_m / (2.0 * wing.air_speed_mps)


def reduced_frequency(freq_hz: ArrayLike, wing: WingParams) -> NDArray[np.float64]:
    """Reduced frequency k = omega c / (2U) [-] at ``freq_hz`` [Hz]."""
    return 2.0 * np.pi * np.asarray(freq_hz, dtype=float) * reduced_time_s(wing)


def added_mass_kg(wing: WingParams) -> float:
    """Non-circulatory added mass m_a = pi/4 rho c^2 span [kg] (s^2 term of Eq. 24)."""
    return np.pi / 4.0 * wing.air_density_kgpm3 * wing.chord_m**2 * wing.span_m


def added_mass_downforce_N(wing: WingParams, heave_acc_mps2: ArrayLike) -> NDArray[np.float64]:
    """Non-circulatory force m_a y'' [N, positive down] for reporting; the plant carries it as mass."""
    return added_mass_kg(wing) * np.asarray(heave_acc_mps2, dtype=float)


def circulatory_damping_Nspm(wing: WingParams) -> float:
    """Quasi-steady circulatory damping c_a = pi rho c U span [N s/m] (C = 1 limit)."""
    return np.pi * wing.air_density_kgpm3 * wing.chord_m * wing.air_speed_mps * wing.span_m


def jones_polynomials(coeffs: JonesCoefficients) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Numerator and denominator of C in x = k_r s, highest power first (Eq. 20).

    C = (0.5 x^2 + (0.665 a1 + 0.835 a2) x + a1 a2) / (x^2 + (a1 + a2) x + a1 a2).
    """
    a1, a2 = coeffs
    num = np.array([0.5, 0.665 * a1 + 0.835 * a2, a1 * a2])
    den = np.array([1.0, a1 + a2, a1 * a2])
    return num, den


def theodorsen_exact(k: ArrayLike) -> NDArray[np.complex128]:
    """Exact Theodorsen function C(k) = H1(k) / (H1(k) + i H0(k)), Hankel 2nd kind.

    Time convention exp(+i omega t), so Im C < 0 (lift lags). C(0) = 1 (limit).
    """
    from scipy.special import hankel2

    k = np.atleast_1d(np.asarray(k, dtype=float))
    out = np.ones(k.shape, dtype=complex)
    pos = k > 0
    h1, h0 = hankel2(1, k[pos]), hankel2(0, k[pos])
    out[pos] = h1 / (h1 + 1j * h0)
    return out


def theodorsen_jones(k: ArrayLike, coeffs: JonesCoefficients) -> NDArray[np.complex128]:
    """Jones' C(k) with one coefficient set, evaluated as Eq. 20 at x = j k (finite at k = 0)."""
    num, den = jones_polynomials(coeffs)
    x = 1j * np.atleast_1d(np.asarray(k, dtype=float))
    return np.polyval(num, x) / np.polyval(den, x)


def theodorsen(k: ArrayLike, model: TheodorsenModel = "jones_piecewise") -> NDArray[np.complex128]:
    """C(k) under ``model``: a Jones set, the piecewise Jones (switch at k = 0.5), exact, or 1."""
    k = np.atleast_1d(np.asarray(k, dtype=float))
    if model == "exact":
        return theodorsen_exact(k)
    if model == "jones_piecewise":
        return np.where(k <= K_SWITCH, theodorsen_jones(k, JONES_LOW_K), theodorsen_jones(k, JONES_HIGH_K))
    coeffs = time_domain_coefficients(model)
    return np.ones(k.shape, dtype=complex) if coeffs is None else theodorsen_jones(k, coeffs)


def time_domain_coefficients(model: str) -> JonesCoefficients | None:
    if model not in _TIME_DOMAIN:
        raise ParameterError(f"theodorsen model = {model!r}: must be one of {', '.join(_TIME_DOMAIN)} "
                             "(a frequency-switched C(k) is not LTI)")
    return _TIME_DOMAIN[model]


def theodorsen_tf(wing: WingParams, model: TimeDomainModel = "jones_low_k") -> control.TransferFunction:
    """C(s) as a proper (bi-proper, C(0) = 1, C(inf) = 0.5) transfer function, x = k_r s."""
    import control

    coeffs = time_domain_coefficients(model)
    if coeffs is None:
        return control.tf([1.0], [1.0])
    kr = reduced_time_s(wing)
    num, den = jones_polynomials(coeffs)
    scale = np.array([kr**2, kr, 1.0])
    return control.tf(num * scale, den * scale)


def circulatory_ss(wing: WingParams, model: TimeDomainModel = "jones_low_k") -> control.StateSpace:
    """c_a C(s) as state space: input heave velocity [m/s], output circulatory downforce [N].

    Uses C = 0.5 + 0.165 a1/(x + a1) + 0.335 a2/(x + a2): each state is the
    heave velocity low-passed with time constant k_r/a_i (the wake's memory),
    so the realisation is diagonal and well conditioned. For ``quasi_steady``
    the model is the static gain c_a (no states).
    """
    import control

    ca = circulatory_damping_Nspm(wing)
    coeffs = time_domain_coefficients(model)
    if coeffs is None:
        return control.ss([], [], [], [[ca]], inputs=["heave_vel_mps"], outputs=["circulatory_downforce_N"])
    kr = reduced_time_s(wing)
    poles = np.array(coeffs) / kr
    a = np.diag(-poles)
    b = poles.reshape(2, 1)
    c = ca * np.array([JONES_WEIGHTS])
    return control.ss(a, b, c, [[JONES_FEEDTHROUGH * ca]], inputs=["heave_vel_mps"],
                      outputs=["circulatory_downforce_N"], states=["wake_lag_1", "wake_lag_2"])


def heave_position_frf(wing: WingParams, freq_hz: ArrayLike,
                       model: TheodorsenModel = "jones_piecewise") -> NDArray[np.complex128]:
    """H_p(j omega) = L/Y [N/m], downforce per upward heave (Eq. 24, this module's sign)."""
    w = 2.0 * np.pi * np.atleast_1d(np.asarray(freq_hz, dtype=float))
    s = 1j * w
    c_k = theodorsen(w * reduced_time_s(wing), model)
    return added_mass_kg(wing) * s**2 + circulatory_damping_Nspm(wing) * s * c_k


def heave_acceleration_frf(wing: WingParams, freq_hz: ArrayLike,
                           model: TheodorsenModel = "jones_piecewise") -> NDArray[np.complex128]:
    """H_a(j omega) = L/(s^2 Y) = m_a + c_a C / s [kg] (Eq. 25); infinite at 0 Hz."""
    s = 2j * np.pi * np.atleast_1d(np.asarray(freq_hz, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        return heave_position_frf(wing, freq_hz, model) / s**2


def paper_bode(frf: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(magnitude dB, phase deg in (-180, 180]) of ``-frf``: the paper's lift-up convention.

    For H_p the phase is -90 deg at low frequency rising towards 0 deg.
    """
    g = -np.asarray(frf, dtype=complex)
    return 20.0 * np.log10(np.abs(g)), np.angle(g, deg=True)


def steady_downforce_N(wing: WingParams) -> float:
    """D0 = 1/2 rho U^2 c span CL [N] (Eq. 14 with the span), positive down."""
    q = 0.5 * wing.air_density_kgpm3 * wing.air_speed_mps**2
    return q * wing.chord_m * wing.span_m * wing.lift_coefficient


def lift_coefficient_from_downforce(downforce_N: ArrayLike, wing: WingParams) -> NDArray[np.float64]:
    """CL = D / (1/2 rho U^2 c span): invert Eq. 14."""
    q = 0.5 * wing.air_density_kgpm3 * wing.air_speed_mps**2
    return np.asarray(downforce_N, dtype=float) / (q * wing.chord_m * wing.span_m)
